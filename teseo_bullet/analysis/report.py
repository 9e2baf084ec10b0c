"""The dataset report: PNG figures, ``report.md`` and a self-contained ``report.html``.

``build_report(dataset, out)`` loads what each figure needs, reduces it with
:mod:`~teseo_bullet.analysis.transforms` and :mod:`~teseo_bullet.analysis.maps`, draws it with
:mod:`~teseo_bullet.analysis.plots`, and writes one PNG per figure. Figures whose data the
dataset lacks (no probe grid, no obstacle phase, ...) are left out with a note saying why.
Nothing here imports pybullet.
"""

from __future__ import annotations

import base64
import html
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from teseo_bullet.analysis import maps, plots, transforms
from teseo_bullet.analysis.load import dataset_worlds, experiment_name, has_probe, open_dataset, snapshot_trials

#: Trials whose paths the paper shows (figs 5 and 6); the report adds the run's last trial.
TRAJECTORY_TRIALS: tuple[int, ...] = (1, 10)
#: How many snapshots the module-territory figure shows side by side, at most.
MAX_TERRITORY_PANELS = 4
DPI = 110
_TRAJECTORY_COLUMNS = ["run", "trial", "step", "x", "y", "source", "collision", "emergency"]


@dataclass
class Section:
    """One part of the report: a title, paragraphs, an optional figure and an optional table."""

    title: str
    text: list[str] = field(default_factory=list)
    figure: str | None = None  # PNG file name, relative to the report folder
    table: pd.DataFrame | None = None


@dataclass
class Report:
    """What :func:`build_report` wrote."""

    out: Path
    markdown: Path
    html: Path
    figures: dict[str, Path]
    notes: list[str]
    table1: pd.DataFrame


def _fmt(value: float, digits: int = 2) -> str:
    return "–" if value is None or (isinstance(value, float) and math.isnan(value)) else f"{value:.{digits}f}"


def table1_display(table: pd.DataFrame) -> pd.DataFrame:
    """Table 1 as strings, "mean (std)", ours beside the paper's."""
    rows = []
    for r in table.itertuples(index=False):
        digits = 3 if r.metric in ("path_efficiency", "reflex_share", "mean_clearance", "min_clearance") else 2
        ours = f"{_fmt(r.mean, digits)} ({_fmt(r.std, digits)})"
        paper = "–" if math.isnan(r.paper_mean) else f"{_fmt(r.paper_mean)} ({_fmt(r.paper_std, 4)})"
        rows.append({"quantity": r.label, "ours: mean (std)": ours, "runs": str(r.n_runs), "paper: mean (std)": paper})
    return pd.DataFrame(rows, columns=["quantity", "ours: mean (std)", "runs", "paper: mean (std)"])


def _markdown_table(df: pd.DataFrame) -> str:
    head = "| " + " | ".join(str(c) for c in df.columns) + " |"
    rule = "| " + " | ".join("---" for _ in df.columns) + " |"
    body = ["| " + " | ".join(str(v) for v in row) + " |" for row in df.itertuples(index=False)]
    return "\n".join([head, rule, *body])


def _html_table(df: pd.DataFrame) -> str:
    head = "".join(f"<th>{html.escape(str(c))}</th>" for c in df.columns)
    body = "".join("<tr>" + "".join(f"<td>{html.escape(str(v))}</td>" for v in row) + "</tr>" for row in df.itertuples(index=False))
    return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def _save(fig: Any, out: Path, name: str, figures: dict[str, Path], dpi: int) -> str:
    path = out / name
    # Fixed metadata so the same data gives the same PNG bytes on every rerun.
    fig.savefig(path, dpi=dpi, metadata={"Software": None})
    figures[path.stem] = path
    return name


def _pick_territory_trials(available: list[int], last: int) -> list[int]:
    """Up to MAX_TERRITORY_PANELS snapshots spread from the first to ``last`` trial."""
    candidates = [t for t in available if t <= last]
    if len(candidates) <= MAX_TERRITORY_PANELS:
        return candidates
    idx = np.linspace(0, len(candidates) - 1, MAX_TERRITORY_PANELS).round().astype(int)
    return [candidates[i] for i in dict.fromkeys(idx.tolist())]


def build_report(
    dataset: str | Path,
    out: str | Path | None = None,
    *,
    run: int | None = None,
    robot_radius: float = 0.23,
    dpi: int = DPI,
) -> Report:
    """Write the report of ``dataset`` into ``out`` (default ``DATASET/report``).

    ``run`` is the run whose trajectories and maps are drawn (default: the first complete run);
    ``robot_radius`` (m) is the disc the shortest-path planner clears, for path efficiency.
    """
    ds = open_dataset(dataset)
    out_dir = Path(out) if out is not None else Path(dataset) / "report"
    out_dir.mkdir(parents=True, exist_ok=True)
    from teseo_bullet.errors import DatasetError

    runs = ds.runs
    if not runs:
        raise DatasetError(f"{ds.path}: no complete run to report on")
    chosen = runs[0] if run is None else int(run)
    if chosen not in runs:
        raise DatasetError(f"{ds.path}: no complete run {chosen} (complete runs: {runs}); check --run")

    trials = ds.trials()
    worlds = dataset_worlds(ds)
    base = worlds[ds.manifest["world"]["name"]]
    phases = list(dict.fromkeys(trials.sort_values(["run", "trial"])["phase"].astype(str)))
    figures: dict[str, Path] = {}
    notes: list[str] = []
    sections: list[Section] = []

    learn = transforms.select_phase(trials, "learn")
    if learn.empty:  # a dataset without a learn phase: treat its first phase as learning
        learn = transforms.select_phase(trials, phases[0])
    learn_phase = str(learn["phase"].iloc[0])
    run_learn = learn[learn["run"] == chosen].sort_values("trial")
    last_trial = int(run_learn["trial"].max())

    # Trajectories (figs 5-6).
    wanted = [t for t in TRAJECTORY_TRIALS if t in set(run_learn["trial"])] + [last_trial]
    wanted = list(dict.fromkeys(wanted))
    steps_sel = ds.steps(runs=[chosen], trials=wanted, columns=_TRAJECTORY_COLUMNS)
    paths = {f"run {chosen}, trial {t}": transforms.trajectory(steps_sel, trials, chosen, t) for t in wanted}
    fig = plots.plot_trajectories(paths, worlds.get(str(run_learn["world"].iloc[0]), base))
    sections.append(
        Section(
            "Trajectories (figs 5–6)",
            [
                f"Trials {', '.join(map(str, wanted))} of run {chosen}. Blue dots: the network chose the move; "
                "orange triangles: a reflex acted; red crosses: the move from there collided; purple squares: "
                "the emergency routine stopped it."
            ],
            _save(fig, out_dir, "trajectories.png", figures, dpi),
        )
    )

    # Learning curves (figs 7-9).
    curves = transforms.learning_curves(trials, phase=learn_phase)
    fig = plots.plot_learning_curves(curves, one_run=run_learn, one_run_label=f"run {chosen}")
    n_runs = int(learn["run"].nunique())
    sections.append(
        Section(
            "Learning curves (figs 7–9)",
            [
                f"Mean over {n_runs} run(s) with a ±1 std band (population std, as the paper's Table 1), "
                f"run {chosen} drawn thin; the green diamond is the paper's final value (Table 1)."
            ],
            _save(fig, out_dir, "learning_curves.png", figures, dpi),
        )
    )

    # Reflex share per trial (beyond the paper).
    share = transforms.per_trial_summary(trials, "reflex_share", phase=learn_phase)
    fig = plots.plot_per_trial(share, ylabel="share of steps where a reflex acted", title="Reflex share per trial", ylim=(0, 1))
    sections.append(
        Section("Reflex share per trial", ["How much the reflexes still drive the robot as the network grows."], _save(fig, out_dir, "reflex_share.png", figures, dpi))
    )

    # Situation-action and module-territory maps (fig 10 and beyond).
    available = snapshot_trials(ds, chosen)
    if not has_probe(ds):
        notes.append("no probe.parquet: the situation-action and module-territory maps are left out")
    elif not available:
        notes.append(f"no controller snapshots for run {chosen}: the maps are left out")
    else:
        probe = ds.probe()
        map_trial = max(t for t in available if t <= last_trial) if min(available) <= last_trial else available[-1]
        sa = maps.situation_action_map(ds.controller(chosen, map_trial), probe, goal_id=0)
        fig = plots.plot_situation_action_map(sa, base, title=f"Situation-action map, run {chosen} after trial {map_trial}")
        sections.append(
            Section(
                "Situation-action map (fig 10)",
                [
                    f"The greedy move (prototype + μ) of the controller after trial {map_trial} at each of the "
                    f"{len(sa)} probe locations, sensed with the turret facing the goal; orange where no module "
                    f"wins and the reflexes would act ({int(sa['reflex'].sum())} locations)."
                ],
                _save(fig, out_dir, "situation_action_map.png", figures, dpi),
            )
        )
        chosen_trials = _pick_territory_trials(available, last_trial)
        territories = maps.module_territories({t: ds.controller(chosen, t) for t in chosen_trials}, probe, goal_id=0)
        fig = plots.plot_module_territories(territories, base)
        shares = maps.territory_shares(territories)
        shares_txt = ", ".join(f"trial {r.trial}: {100 * r.network_share:.0f}%" for r in shares.itertuples())
        sections.append(
            Section(
                "Module territories",
                [f"Which module wins at each probe location (one colour per module, grey: reflexes). Share of locations the network covers: {shares_txt}."],
                _save(fig, out_dir, "module_territories.png", figures, dpi),
            )
        )

    # Unexpected obstacle (fig 11).
    if "obstacle" in phases:
        obstacle = trials[trials["phase"].astype(str) == "obstacle"]
        after = trials[trials["phase"].astype(str) == "after"]
        mine = [(f"last learning trial {last_trial}", last_trial)]
        ob = obstacle[obstacle["run"] == chosen].sort_values("trial")
        if len(ob):
            mine.append((f"obstacle, trial {int(ob['trial'].iloc[0])}", int(ob["trial"].iloc[0])))
        af = after[after["run"] == chosen].sort_values("trial")
        if len(af):
            mine.append((f"after, trial {int(af['trial'].iloc[0])}", int(af["trial"].iloc[0])))
        steps_ob = ds.steps(runs=[chosen], trials=[t for _, t in mine], columns=_TRAJECTORY_COLUMNS)
        ob_world = worlds.get(str(ob["world"].iloc[0]), base) if len(ob) else base
        paths = {label: transforms.trajectory(steps_ob, trials, chosen, t) for label, t in mine}
        fig = plots.plot_trajectories(paths, ob_world)
        sections.append(
            Section(
                "Unexpected obstacle (fig 11)",
                [f"Run {chosen}: the learned path, the first trial with the box ({ob_world.name}) on it, and the first trial after it is removed."],
                _save(fig, out_dir, "obstacle.png", figures, dpi),
            )
        )
        summary = transforms.phase_summary(trials)
        fig = plots.plot_phase_curves(summary)
        sections.append(Section("Obstacle phases", ["Total reinforcement and steps per trial, by phase."], _save(fig, out_dir, "obstacle_curves.png", figures, dpi)))

    # Goal change.
    if "goal2" in phases:
        summary = transforms.phase_summary(trials)
        fig = plots.plot_phase_curves(summary)
        sections.append(
            Section(
                "Goal change",
                ["Total reinforcement and steps per trial while learning the first goal, then the second (goal2), then the first again (goal1)."],
                _save(fig, out_dir, "goal_change.png", figures, dpi),
            )
        )

    # Table 1 with path efficiency and clearance.
    eff = transforms.path_efficiency(trials, worlds, robot_radius=robot_radius)
    clear_steps = ds.steps(columns=["run", "trial", "min_range"])
    table = transforms.table1(eff, clear_steps, phase=learn_phase)
    shortest = eff.loc[eff["phase"].astype(str) == learn_phase, "shortest_path"]
    sections.append(
        Section(
            "Table 1: final performance",
            [
                f"The last {learn_phase!r} trial of each of {n_runs} run(s): mean (population std). "
                f"Path efficiency = path length / shortest collision-free path for a disc of radius {robot_radius} m "
                f"(grid planner on the world file; shortest path {_fmt(float(shortest.iloc[0]) if len(shortest) else float('nan'))} m). "
                "Clearance is the smallest range reading after each move, in m from the robot's surface."
            ],
            None,
            table1_display(table),
        )
    )

    title = f"teseo_bullet report: {ds.path.name} ({experiment_name(ds)})"
    intro = f"Experiment {experiment_name(ds)!r}, world {base.name!r}, {len(runs)} complete run(s), phases {', '.join(phases)}."
    md_path = out_dir / "report.md"
    html_path = out_dir / "report.html"
    md_path.write_text(_markdown(title, intro, sections, notes), encoding="utf-8")
    html_path.write_text(_html(title, intro, sections, notes, out_dir), encoding="utf-8")
    table.to_csv(out_dir / "table1.csv", index=False)
    return Report(out_dir, md_path, html_path, figures, notes, table)


def _markdown(title: str, intro: str, sections: list[Section], notes: list[str]) -> str:
    lines = [f"# {title}", "", intro, ""]
    for s in sections:
        lines += [f"## {s.title}", ""]
        for p in s.text:
            lines += [p, ""]
        if s.figure:
            lines += [f"![{s.title}]({s.figure})", ""]
        if s.table is not None:
            lines += [_markdown_table(s.table), ""]
    if notes:
        lines += ["## Left out", ""] + [f"- {n}" for n in notes] + [""]
    return "\n".join(lines)


def _html(title: str, intro: str, sections: list[Section], notes: list[str], out_dir: Path) -> str:
    parts = [
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8">',
        f"<title>{html.escape(title)}</title>",
        "<style>body{font-family:sans-serif;max-width:1100px;margin:2em auto;line-height:1.4}"
        "img{max-width:100%}table{border-collapse:collapse}td,th{border:1px solid #bbb;padding:3px 8px}</style>",
        "</head><body>",
        f"<h1>{html.escape(title)}</h1>",
        f"<p>{html.escape(intro)}</p>",
    ]
    for s in sections:
        parts.append(f"<h2>{html.escape(s.title)}</h2>")
        parts += [f"<p>{html.escape(p)}</p>" for p in s.text]
        if s.figure:
            data = base64.b64encode((out_dir / s.figure).read_bytes()).decode("ascii")
            parts.append(f'<img alt="{html.escape(s.title)}" src="data:image/png;base64,{data}">')
        if s.table is not None:
            parts.append(_html_table(s.table))
    if notes:
        parts.append("<h2>Left out</h2><ul>" + "".join(f"<li>{html.escape(n)}</li>" for n in notes) + "</ul>")
    parts.append("</body></html>")
    return "\n".join(parts) + "\n"
