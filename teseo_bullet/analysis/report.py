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

import pandas as pd

from teseo_bullet.analysis import figures, transforms
from teseo_bullet.analysis.load import experiment_name, has_probe, open_dataset, snapshot_trials
from teseo_bullet.nomad import ROBOT_RADIUS_M

DPI = 110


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
    animations: dict[str, Path] = field(default_factory=dict)  # the GIFs, by name (figures: the PNGs)


def _fmt(value: float, digits: int = 2) -> str:
    return "–" if value is None or (isinstance(value, float) and math.isnan(value)) else f"{value:.{digits}f}"


def table1_display(table: pd.DataFrame) -> pd.DataFrame:
    """Table 1 as strings, "mean (std)", ours beside the paper's."""
    rows = []
    for r in table.itertuples(index=False):
        digits = 3 if r.metric in ("path_efficiency", "reflex_share", "mean_clearance", "min_clearance", "shortest_path") else 2
        ours = f"{_fmt(r.mean, digits)} ({_fmt(r.std, digits)})"
        paper = "–" if math.isnan(r.paper_mean) else f"{_fmt(r.paper_mean)} ({_fmt(r.paper_std, 4)})"
        rows.append({"quantity": r.label, "ours: mean (std)": ours, "runs": str(r.n_runs), "paper: mean (std)": paper})
    return pd.DataFrame(rows, columns=["quantity", "ours: mean (std)", "runs", "paper: mean (std)"])


def run_learning_display(learned: pd.DataFrame) -> pd.DataFrame:
    """:func:`teseo_bullet.analysis.transforms.run_learning` as strings."""
    rows = [{"run": str(r.run), "steps, trial 1": f"{r.steps_first:.0f}", "steps, trials 10+": f"{r.steps_late:.1f}",
             "ratio": f"{r.ratio:.2f}", "reached": str(r.reached), "collisions after trial 5": str(r.collisions_after)}
            for r in learned.itertuples(index=False)]
    return pd.DataFrame(rows, columns=["run", "steps, trial 1", "steps, trials 10+", "ratio", "reached",
                                       "collisions after trial 5"])


def _markdown_table(df: pd.DataFrame) -> str:
    head = "| " + " | ".join(str(c) for c in df.columns) + " |"
    rule = "| " + " | ".join("---" for _ in df.columns) + " |"
    body = ["| " + " | ".join(str(v) for v in row) + " |" for row in df.itertuples(index=False)]
    return "\n".join([head, rule, *body])


def table1_markdown(table: pd.DataFrame) -> str:
    """Table 1 (:func:`teseo_bullet.analysis.transforms.table1`) as a markdown table."""
    return _markdown_table(table1_display(table))


def _html_table(df: pd.DataFrame) -> str:
    head = "".join(f"<th>{html.escape(str(c))}</th>" for c in df.columns)
    body = "".join("<tr>" + "".join(f"<td>{html.escape(str(v))}</td>" for v in row) + "</tr>" for row in df.itertuples(index=False))
    return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def _save(fig: Any, out: Path, name: str, saved: dict[str, Path], dpi: int) -> str:
    path = out / name
    # No "Software" stamp, so the same data gives the same PNG bytes on every rerun.
    fig.savefig(path, dpi=dpi, metadata={"Software": None})
    saved[path.stem] = path
    return name


def build_report(
    dataset: str | Path,
    out: str | Path | None = None,
    *,
    run: int | None = None,
    robot_radius: float = ROBOT_RADIUS_M,
    dpi: int = DPI,
    animations: bool = True,
) -> Report:
    """Write the report of ``dataset`` into ``out`` (default ``DATASET/report``).

    ``run`` is the run whose trajectories and maps are drawn (default: the first complete run);
    ``robot_radius`` (m) is the disc the shortest-path planner clears, for path efficiency.
    ``animations``: also the map animations (GIF) of that run's first and last trial, when
    imageio is installed (the ``video`` extra); a note says so when it is not.
    """
    ds = open_dataset(dataset)
    chosen = figures.choose_run(ds, run)
    out_dir = Path(out) if out is not None else Path(dataset) / "report"
    out_dir.mkdir(parents=True, exist_ok=True)
    trials = ds.trials()
    phases = figures.phases_of(trials)
    saved: dict[str, Path] = {}
    notes: list[str] = []
    sections: list[Section] = []

    def add(title: str, name: str, drawn: figures.Drawn) -> None:
        sections.append(Section(title, [drawn.caption], _save(drawn.figure, out_dir, name, saved, dpi)))

    add("Trajectories (figs 5–6)", "trajectories.png", figures.trajectories(ds, chosen))
    animated: dict[str, Path] = {}
    if animations:
        sections.extend(_animations(ds, chosen, trials, out_dir, animated, notes))
    add("Learning curves (figs 7–9)", "learning_curves.png", figures.learning_curves(ds, chosen))
    add("Reflex share per trial", "reflex_share.png", figures.reflex_share(ds))
    if not has_probe(ds):
        notes.append("no probe.parquet: the situation-action and module-territory maps are left out")
    elif not snapshot_trials(ds, chosen):
        notes.append(f"no controller snapshots for run {chosen}: the situation-action and module-territory maps are left out")
    else:
        add("Situation-action map (fig 10)", "situation_action_map.png", figures.situation_action(ds, chosen))
        add("Module territories", "module_territories.png", figures.module_territories(ds, chosen))
    if "obstacle" in phases:
        add("Unexpected obstacle (fig 11)", "obstacle.png", figures.obstacle(ds, chosen))
        add("Obstacle phases", "obstacle_curves.png", figures.phase_curves(ds))
    if "goal2" in phases:
        add("Goal change", "goal_change.png", figures.phase_curves(ds))
        add("Goal change trajectories", "goal_change_trajectories.png", figures.goal_change_trajectories(ds, chosen))
        if has_probe(ds) and snapshot_trials(ds, chosen) and (ds.probe()["goal_id"] == 1).any():
            mine = trials[(trials["run"] == chosen) & (trials["phase"].astype(str) == "goal2")]
            last_goal2 = int(mine["trial"].max())
            if last_goal2 in snapshot_trials(ds, chosen):
                add("Situation-action map for the new goal", "situation_action_map_goal2.png",
                    figures.situation_action(ds, chosen, last_goal2, goal_id=1))

    table = figures.table1(ds, robot_radius=robot_radius)
    rows = table.set_index("metric")
    shortest = float(rows.loc["shortest_path", "mean"]) if "shortest_path" in rows.index else float("nan")
    n_runs = int(table["n_runs"].max()) if len(table) else 0
    sections.append(
        Section(
            "Table 1: final performance",
            [
                f"The last learning trial of each of {n_runs} run(s): mean (population std), beside the paper's. "
                f"Path efficiency = path length / shortest collision-free path for a disc of radius {robot_radius} m "
                f"(grid planner on the world file; shortest path {_fmt(shortest)} m). Clearance is the smallest "
                "range reading after each move, in m from the robot's surface."
            ],
            None,
            table1_display(table),
        )
    )

    learned = transforms.run_learning(trials)
    if len(learned):
        n = len(learned)
        sections.append(
            Section(
                "Per run: did it learn?",
                [
                    f"Steps of trial 1 against the mean of trials 10 on (the paper's runs go from ≈ 60 to 42.8, "
                    f"≈ 0.7): {int((learned['ratio'] <= 0.75).sum())} of {n} run(s) at ≤ 0.75. "
                    f"{int(learned['all_reached'].sum())} of {n} reach the goal in every trial; "
                    f"{int(learned['collision_free_after'].sum())} of {n} have no collision after trial 5."
                ],
                None,
                run_learning_display(learned),
            )
        )

    experiment = experiment_name(ds)
    title = f"teseo_bullet report: {ds.path.name} ({experiment})"
    intro = (
        f"Experiment {experiment!r}, world {ds.manifest['world']['name']!r}, {len(ds.runs)} complete run(s), "
        f"phases {', '.join(phases)}; trajectories and maps of run {chosen}."
    )
    md_path = out_dir / "report.md"
    html_path = out_dir / "report.html"
    md_path.write_text(_markdown(title, intro, sections, notes), encoding="utf-8")
    html_path.write_text(_html(title, intro, sections, notes, out_dir), encoding="utf-8")
    table.to_csv(out_dir / "table1.csv", index=False)
    return Report(out_dir, md_path, html_path, saved, notes, table, animated)


#: the report's trial animations: frame size, rate, and at most this many frames (evenly spread)
ANIMATION_SIZE = (640, 272)
ANIMATION_FPS = 6
ANIMATION_MAX_FRAMES = 90


def _animations(ds: Any, run: int, trials: pd.DataFrame, out_dir: Path, saved: dict[str, Path],
                notes: list[str]) -> list[Section]:
    """Map animations of ``run``'s first and last trial (``teseo-bullet video --map``), as GIFs."""
    try:
        import PIL  # noqa: F401  (the GIF writer; matplotlib brings it)
    except ImportError:  # pragma: no cover
        notes.append("Pillow is not installed: the trial animations are left out")
        return []
    from teseo_bullet.analysis.video import render_trial

    mine = sorted(int(t) for t in trials.loc[trials["run"] == run, "trial"])
    out = []
    for trial in dict.fromkeys([mine[0], mine[-1]]) if mine else []:
        name = f"trial_{run}_{trial}.gif"
        frames, poses = render_trial(ds, run, trial, out_dir / name, use_map=True, fps=ANIMATION_FPS,
                                     size=ANIMATION_SIZE, max_frames=ANIMATION_MAX_FRAMES, progress=False)
        saved[Path(name).stem] = out_dir / name
        n = poses.frames - 1
        every = "" if frames == poses.frames else f" ({frames} of its {poses.frames} poses, evenly spread)"
        out.append(Section(f"Trial {trial} of run {run}, animated", [
            f"The robot's recorded path over {n} decisions{every}, at {ANIMATION_FPS} poses a second: "
            "green points are the network's decisions, blue the reflexes', orange triangles emergency stops "
            f"and red crosses collisions, where the move ended. {'Reached the goal.' if poses.reached else 'Did not reach the goal.'} "
            f"The 3-D replay: teseo-bullet video DATASET --run {run} --trial {trial}."], name))
    return out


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
            mime = "image/gif" if s.figure.endswith(".gif") else "image/png"
            parts.append(f'<img alt="{html.escape(s.title)}" src="data:{mime};base64,{data}">')
        if s.table is not None:
            parts.append(_html_table(s.table))
    if notes:
        parts.append("<h2>Left out</h2><ul>" + "".join(f"<li>{html.escape(n)}</li>" for n in notes) + "</ul>")
    parts.append("</body></html>")
    return "\n".join(parts) + "\n"
