"""Does the learner learn? The paper's targets over seeds and over offices it has never seen.

``teseo-bullet bench learning`` runs the paper experiment (runs × trials in a world, the
default `office`) for each of several seeds, and the same on generated offices (``gen:N``,
each from its own start), then prints every target of the learner (docs/learner.md,
"Targets") beside its measured value, and which hold:

* every trial reaches the goal; in ≥ 13/15 runs no collision after trial 5;
* in ≥ 13/15 runs the mean steps of trials 10–15 are ≤ 0.8 × trial 1's;
* trial 15's steps, mean over runs, ≤ 1.15 × the shortest path in steps, std ≤ 3 steps;
* exemplars, modules and total reinforcement at trial 15 within ±35 % of the paper's
  Table 1 (88.6, 47.6, −6.52);
* the curve's shape: the run-mean steps fall over the first ten trials (trials 8–10 ≤ 0.85 ×
  trial 1) and then level off (trials 11–15 within 10 % of trials 8–10);
* over the generated offices: ≥ 95 % of all trials reach the goal, and in ≥ 70 % of the
  worlds the mean steps of trials 10–15 are ≤ 1.25 × the shortest path or ≤ 0.85 × trial 1's.

The run of seed s is run r of ``teseo-bullet run --seed s``: the same trials, bit for bit.
Figures are measured, never asserted by a test.
"""

from __future__ import annotations

import argparse
import io
import math
import time
from dataclasses import dataclass
from typing import Any

from teseo_bullet.world import WORLD_CHOICES

#: the paper's Table 1 means (teseo_bullet.paper.PAPER_TABLE1) and the tolerance the targets allow
TABLE1_TOLERANCE = 0.35
#: what ``--plot`` writes, and the columns a ``--csv`` file must have to be redrawn
PLOT_SUFFIXES = (".png", ".pdf", ".svg")
CSV_COLUMNS = ("label", "run", "trial", "steps", "reached", "world")


@dataclass(frozen=True)
class Task:
    """One run of one experiment: ``label`` names the seed or the world it belongs to."""

    label: str
    tree: Any  # TeseoConfig
    run: int
    texts: dict[str, dict[str, str]]


def run_task(task: Task) -> list[dict[str, Any]]:
    """The trial rows of one run (worker processes call this)."""
    import pyarrow.parquet as pq

    from teseo_bullet.experiments.rollout import compute_run

    result = compute_run(task.tree, task.run, task.texts)
    rows = pq.read_table(io.BytesIO(result.trials)).to_pylist()
    keep = ("run", "trial", "steps", "reached", "total_reinforcement", "collisions", "emergencies",
            "n_exemplars", "n_modules", "reflex_share", "lent_share", "world")
    return [{"label": task.label, **{k: row[k] for k in keep}} for row in rows]


def shortest_steps(world_name: str, step_m: float) -> float:
    """The planner's shortest path from the world's start to its goal, in decision steps."""
    from teseo_bullet.planning import shortest_path
    from teseo_bullet.world import load_world

    world = load_world(world_name)
    return shortest_path(world, world.start, world.goal).length / step_m


def reflex_trial(job: tuple[str, Any, int, int]) -> tuple[int, bool]:
    """(steps, reached) of the reflexes alone from ``world``'s start with one noise seed, with
    the learner's env config: what trial 1 would be if the network never acted."""
    from teseo_bullet.envs.cli import run_trial
    from teseo_bullet.envs.office import OfficeEnv

    world, env_config, max_steps, noise_seed = job
    env = OfficeEnv(world=world, config=env_config)
    try:
        rec = run_trial(env, seed=noise_seed, max_steps=max_steps, random_start=False)
    finally:
        env.close()
    return int(rec["steps"]), bool(rec["reached"])


@dataclass(frozen=True)
class ReflexRoutes:
    """The reflexes' own trials from one world's start, one per noise seed (0, 1, …).

    ``median`` is the lower median of the steps (a trial not reached counts as its steps, the
    limit), so it is one of the trials; ``varies``: ``envs.bench.route_varies``, the longest at
    least 1.5 × the shortest, a route the noise alone changes.
    """

    steps: tuple[int, ...]
    reached: tuple[bool, ...]

    @property
    def median(self) -> int:
        return sorted(self.steps)[(len(self.steps) - 1) // 2]

    @property
    def varies(self) -> bool:
        from teseo_bullet.envs.bench import route_varies

        return route_varies(self.steps)

    def spread(self) -> str:
        """"min–max", with "*" when some trial did not reach the goal."""
        text = f"{min(self.steps)}–{max(self.steps)}"
        return text + ("" if all(self.reached) else "*")


def reflex_routes(worlds: list[str], env_config: Any, max_steps: int, noise_seeds: int, workers: int
                  ) -> dict[str, ReflexRoutes]:
    """Each world's :class:`ReflexRoutes` over noise seeds 0 … ``noise_seeds`` − 1."""
    from teseo_bullet.bench import ordered_map

    jobs = [(w, env_config, max_steps, k) for w in worlds for k in range(noise_seeds)]
    results = ordered_map(reflex_trial, jobs, workers, desc="reflex trials", unit="trial", progress=False)
    out = {}
    for i, w in enumerate(worlds):
        mine = results[i * noise_seeds:(i + 1) * noise_seeds]
        out[w] = ReflexRoutes(tuple(r[0] for r in mine), tuple(r[1] for r in mine))
    return out


def run_tasks(tasks: list[Task], workers: int, progress: bool = True) -> list[dict[str, Any]]:
    """Every task's trial rows, in task order, on ``workers`` processes (1: in this process)."""
    from teseo_bullet.bench import ordered_map

    return [row for rows in ordered_map(run_task, tasks, workers, desc="learning runs", unit="run", progress=progress)
            for row in rows]


def steps_table(rows: list[dict[str, Any]]) -> Any:
    """run × trial steps (a DataFrame) of the rows of one label."""
    import pandas as pd

    return pd.DataFrame(rows).pivot(index="run", columns="trial", values="steps").sort_index(axis=1)


def office_figures(rows: list[dict[str, Any]], shortest: float) -> dict[str, Any]:
    """The targets' quantities for the runs of one seed (rows of one label)."""
    import numpy as np
    import pandas as pd

    df = pd.DataFrame(rows)
    steps = steps_table(rows)
    last_trial = int(df["trial"].max())
    last = df[df["trial"] == last_trial]
    late_cols = [c for c in steps.columns if c >= 10]
    late = steps[late_cols].mean(axis=1) if late_cols else pd.Series(np.nan, index=steps.index)
    curve = steps.mean(axis=0)
    mid = curve[[c for c in curve.index if 8 <= c <= 10]].mean()
    end = curve[[c for c in curve.index if c >= 11]].mean()
    clean = (df[df["trial"] > 5].groupby("run")["collisions"].sum() == 0).reindex(steps.index, fill_value=True)
    return {
        "runs": len(steps),
        "trials": last_trial,
        "reached": int(df["reached"].sum()),
        "total": len(df),
        "clean_after_5": int(clean.sum()),
        "improved": int((late <= 0.8 * steps[1]).sum()),
        "steps_1": float(steps[1].mean()),
        "steps_late": float(late.mean()),
        "steps_last": (float(last["steps"].mean()), float(last["steps"].std(ddof=0))),
        "shortest": shortest,
        "exemplars": float(last["n_exemplars"].mean()),
        "modules": float(last["n_modules"].mean()),
        "reinforcement": float(last["total_reinforcement"].mean()),
        "falls": bool(mid <= 0.85 * curve[1]) if math.isfinite(mid) else False,
        "levels": bool(abs(end - mid) <= 0.10 * mid) if math.isfinite(end) and math.isfinite(mid) else False,
        "curve": [float(v) for v in curve],
        # a diagnostic, not a target: how often §4.2's k_exp rule lent another module's pa
        "lent_after_5": float(df.loc[df["trial"] > 5, "lent_share"].mean()),
    }


def office_checks(f: dict[str, Any]) -> list[tuple[str, str, str, bool]]:
    """(target, wanted, measured, holds) for one seed's figures."""
    from teseo_bullet.paper import PAPER_TABLE1

    runs = f["runs"]
    need = math.ceil(13 * runs / 15)

    def near(value: float, paper: float) -> bool:
        return abs(value - paper) <= TABLE1_TOLERANCE * abs(paper)

    mean_last, std_last = f["steps_last"]
    limit = 1.15 * f["shortest"]
    return [
        ("every trial reaches the goal", f"{f['total']}/{f['total']}", f"{f['reached']}/{f['total']}",
         f["reached"] == f["total"]),
        ("runs without a collision after trial 5", f"≥ {need}/{runs}", f"{f['clean_after_5']}/{runs}",
         f["clean_after_5"] >= need),
        ("runs with trials 10–15 ≤ 0.8 × trial 1", f"≥ {need}/{runs}", f"{f['improved']}/{runs}", f["improved"] >= need),
        (f"trial {f['trials']} steps, mean (std)", f"≤ {limit:.1f} (≤ 3)", f"{mean_last:.1f} ({std_last:.1f})",
         mean_last <= limit and std_last <= 3.0),
        (f"trial {f['trials']} exemplars", f"{PAPER_TABLE1['n_exemplars'][0]} ± 35 %", f"{f['exemplars']:.1f}",
         near(f["exemplars"], PAPER_TABLE1["n_exemplars"][0])),
        (f"trial {f['trials']} modules", f"{PAPER_TABLE1['n_modules'][0]} ± 35 %", f"{f['modules']:.1f}",
         near(f["modules"], PAPER_TABLE1["n_modules"][0])),
        (f"trial {f['trials']} total reinforcement", f"{PAPER_TABLE1['total_reinforcement'][0]} ± 35 %",
         f"{f['reinforcement']:.2f}", near(f["reinforcement"], PAPER_TABLE1["total_reinforcement"][0])),
        ("steps fall (trials 8–10 ≤ 0.85 × trial 1)", "yes", "yes" if f["falls"] else "no", f["falls"]),
        ("then level off (11–15 within 10 % of 8–10)", "yes", "yes" if f["levels"] else "no", f["levels"]),
    ]


def world_figures(rows: list[dict[str, Any]], shortest: float) -> dict[str, Any]:
    """One generated world's figures: reached, trial 1, trials 10–15, and whether it learned."""
    import pandas as pd

    df = pd.DataFrame(rows)
    steps = steps_table(rows)
    late_cols = [c for c in steps.columns if c >= 10]
    late = float(steps[late_cols].mean(axis=1).mean()) if late_cols else math.nan
    first = float(steps[1].mean())
    learned = bool(late <= 1.25 * shortest or late <= 0.85 * first) if math.isfinite(late) else False
    return {"reached": int(df["reached"].sum()), "total": len(df), "steps_1": first, "steps_late": late,
            "shortest": shortest, "learned": learned}


def configure(parser: argparse.ArgumentParser) -> None:
    from teseo_bullet.experiments.cli_run import add_override_options

    parser.add_argument("--learner", default="paper", help="learner preset (default: paper)")
    add_override_options(parser)
    parser.add_argument("--seeds", default="0,1,2", metavar="S,S,...",
                        help="experiment seeds of the office runs (default: 0,1,2; empty: none)")
    parser.add_argument("--world", default="office", help=f"the world of the seeded runs: {WORLD_CHOICES} (default: office)")
    parser.add_argument("--runs", type=int, default=15, help="runs per seed (default: 15)")
    parser.add_argument("--trials", type=int, default=15, help="trials per run (default: 15)")
    parser.add_argument("--generated", type=int, default=20, metavar="N",
                        help="generated offices gen:FIRST .. gen:FIRST+N-1 (default: 20; 0: none)")
    parser.add_argument("--first", type=int, default=1000, metavar="SEED",
                        help="the first generated office's seed (default: 1000)")
    parser.add_argument("--world-runs", type=int, default=5, metavar="R",
                        help="runs per generated office, with the first seed of --seeds (or 0) (default: 5)")
    parser.add_argument("--reflex-seeds", type=int, default=8, metavar="K",
                        help="the reflexes' own trial from each world's start with noise seeds 0..K-1; "
                             "printed as their lower median and range (default: 8)")
    parser.add_argument("--workers", type=int, default=2, metavar="N", help="worker processes (default: 2)")
    parser.add_argument("--csv", default=None, metavar="FILE", help="also write one row per trial to this CSV file")
    parser.add_argument("--plot", default=None, metavar="FILE",
                        help="also draw each seed's and each generated office's steps per trial over its shortest "
                             "path (.png, .pdf or .svg)")


def _seeds(text: str) -> list[int]:
    from teseo_bullet import checks
    from teseo_bullet.errors import ConfigError

    out = []
    for part in (p.strip() for p in text.split(",")):
        if not part:
            continue
        try:
            value = int(part)
        except ValueError:
            raise ConfigError(f"--seeds: expected integers separated by commas, got {text!r}") from None
        out.append(checks.seed("--seeds", value))
    return out


def main(args: argparse.Namespace) -> int:
    import os
    import platform

    from teseo_bullet import checks
    from teseo_bullet.experiments.cli_run import configured
    from teseo_bullet.experiments.config import TeseoConfig, experiment_config
    from teseo_bullet.experiments.runner import world_entries
    from teseo_bullet.sim.bench import cpu_name, pybullet_version
    from teseo_bullet.world import load_world

    seeds = _seeds(args.seeds)
    for name, lo, hi in (("runs", 1, 999), ("trials", 1, 99), ("generated", 0, 10_000), ("world-runs", 1, 999),
                         ("workers", 1, 64), ("first", 0, 2**31 - 1), ("reflex-seeds", 1, 100)):
        checks.integer(f"--{name}", getattr(args, name.replace("-", "_")), lo, hi)
    csv = checks.new_file("--csv", args.csv, (".csv",)) if args.csv else None
    plot = checks.new_file("--plot", args.plot, PLOT_SUFFIXES) if args.plot else None
    env, learner = configured(args)
    load_world(args.world)
    generated = [f"gen:{s}" for s in range(args.first, args.first + args.generated)]

    tasks: list[Task] = []
    for seed in seeds:
        tree = TeseoConfig(experiment=experiment_config("paper", runs=args.runs, trials=args.trials, seed=seed,
                                                        world=args.world), env=env, learner=learner)
        texts = world_entries(tree)
        tasks += [Task(f"seed {seed}", tree, r, texts) for r in range(args.runs)]
    world_seed = seeds[0] if seeds else 0
    for w in generated:
        tree = TeseoConfig(experiment=experiment_config("paper", runs=args.world_runs, trials=args.trials,
                                                        seed=world_seed, world=w), env=env, learner=learner)
        texts = world_entries(tree)
        tasks += [Task(w, tree, r, texts) for r in range(args.world_runs)]
    if not tasks:
        print("teseo-bullet bench learning: nothing to run (no --seeds and --generated 0)")
        return 0

    t0 = time.perf_counter()
    rows = run_tasks(tasks, args.workers)
    reflex_worlds = ([args.world] if seeds else []) + generated
    reflexes = reflex_routes(reflex_worlds, env, tasks[0].tree.experiment.max_steps, args.reflex_seeds, args.workers)
    wall = time.perf_counter() - t0
    by_label: dict[str, list[dict[str, Any]]] = {}
    for row in rows:
        by_label.setdefault(row["label"], []).append(row)
    step_m = env.step_m
    shortest = shortest_steps(args.world, step_m) if seeds else math.nan
    shortest_by_label = {f"seed {s}": shortest for s in seeds}  # one planner call per world
    shortest_by_label.update({w: shortest_steps(w, step_m) for w in generated})

    sets = [f"--learner-set {s}" for s in args.learner_set or []] + [f"--env-set {s}" for s in args.env_set or []]
    print(f"teseo-bullet bench learning: learner {args.learner}{' ' + ' '.join(sets) if sets else ''}; "
          f"{len(tasks)} runs × {args.trials} trials, {wall:.0f} s on {args.workers} workers")
    print(f"  machine  {cpu_name()}, {os.cpu_count()} logical CPUs, Python {platform.python_version()}, "
          f"pybullet {pybullet_version()}")
    if seeds:
        figures = {s: office_figures(by_label[f"seed {s}"], shortest) for s in seeds}
        checks_by_seed = {s: office_checks(f) for s, f in figures.items()}
        own = reflexes[args.world]
        print(f"\n{args.world}: {args.runs} runs × {args.trials} trials per seed; shortest path {shortest:.1f} steps; "
              f"the reflexes alone {own.median} steps ({own.spread()} over {len(own.steps)} noise seeds)")
        head = f"  {'target':46s} {'wanted':>16s}" + "".join(f" {'seed ' + str(s):>16s}" for s in seeds)
        print(head)
        for i, (target, wanted, _, _) in enumerate(checks_by_seed[seeds[0]]):
            cells = "".join(f" {checks_by_seed[s][i][2] + (' ✓' if checks_by_seed[s][i][3] else ' ✗'):>16s}" for s in seeds)
            print(f"  {target:46s} {wanted:>16s}{cells}")
        for s in seeds:
            print(f"  seed {s} steps by trial: " + " ".join(f"{v:.0f}" for v in figures[s]["curve"]))
        print("  network steps on a lent prototype, trials 6–15 (mean of the trials' lent_share): "
              + " / ".join(f"{figures[s]['lent_after_5']:.3f}" for s in seeds))
        held = sum(c[3] for s in seeds for c in checks_by_seed[s])
        print(f"  targets held: {held}/{sum(len(c) for c in checks_by_seed.values())}")
    if generated:
        worlds = {w: world_figures(by_label[w], shortest_by_label[w]) for w in generated}
        reached = sum(f["reached"] for f in worlds.values())
        total = sum(f["total"] for f in worlds.values())
        learned = sum(f["learned"] for f in worlds.values())
        print(f"\ngenerated offices gen:{args.first}–gen:{args.first + args.generated - 1}: "
              f"{args.world_runs} runs × {args.trials} trials each (seed {world_seed})")
        print(f"  {'world':12s} {'reached':>9s} {'shortest':>9s} {'reflexes':>9s} {'spread':>9s} {'trial 1':>8s} "
              f"{'10–15':>7s}  learned")
        for w, f in worlds.items():
            own = reflexes[w]
            print(f"  {w:12s} {f['reached']:>4d}/{f['total']:<4d} {f['shortest']:9.1f} {own.median:9d} "
                  f"{own.spread() + (' ~' if own.varies else ''):>9s} {f['steps_1']:8.1f} "
                  f"{f['steps_late']:7.1f}  {'yes' if f['learned'] else 'no'}")
        if not all(all(reflexes[w].reached) for w in generated):
            print("  * some of the reflexes' own trials did not reach the goal")
        varying = [w for w in generated if reflexes[w].varies]
        if varying:
            lost = sum(worlds[w]["total"] - worlds[w]["reached"] for w in varying)
            print(f"  ~ the noise alone changes the reflexes' route by ≥ 1.5 × in {len(varying)} of {len(generated)} "
                  f"worlds; they hold {lost} of the {total - reached} trials not reached and learned "
                  f"{sum(worlds[w]['learned'] for w in varying)} of {len(varying)}")
        ok_r, ok_l = reached >= 0.95 * total, learned >= 0.70 * len(worlds)
        print(f"  trials reaching the goal   ≥ 95 %   {reached}/{total} ({reached / total:.1%}) {'✓' if ok_r else '✗'}")
        print(f"  worlds that learned        ≥ 70 %   {learned}/{len(worlds)} ({learned / len(worlds):.0%}) "
              f"{'✓' if ok_l else '✗'}   (trials 10–15 ≤ 1.25 × shortest or ≤ 0.85 × trial 1)")
    if csv is not None:
        import pandas as pd

        tmp = csv.with_name(csv.name + ".tmp")
        pd.DataFrame(rows).to_csv(tmp, index=False)
        tmp.replace(csv)
        print(f"  wrote {csv}")
    if plot is not None:
        import pandas as pd

        medians = {f"seed {s}": reflexes[args.world].median for s in seeds}
        medians.update({w: reflexes[w].median for w in generated})
        save_plot(pd.DataFrame(rows), shortest_by_label, plot, medians)
        print(f"  wrote {plot}")
    return 0



def save_plot(trials: Any, shortest_by_label: dict[str, float], path: Any,
              reflexes: dict[str, float] | None = None) -> None:
    """Draw :func:`~teseo_bullet.analysis.plots.plot_learning_by_world` into ``path``, whole or not at all."""
    from teseo_bullet.analysis.plots import plot_learning_by_world

    fig = plot_learning_by_world(trials, shortest_by_label, reflexes=reflexes)
    tmp = path.with_name(path.name + ".tmp")
    fig.savefig(tmp, format=path.suffix[1:], dpi=110)
    tmp.replace(path)



def read_trials_csv(path: Any) -> Any:
    """The rows of a ``bench learning --csv`` file as a DataFrame; a missing or malformed file
    raises ``ConfigError`` naming it."""
    from pathlib import Path

    import pandas as pd

    from teseo_bullet.errors import ConfigError

    p = Path(path)
    if not p.is_file():
        raise ConfigError(f"{str(p)!r}: no such file")
    try:
        trials = pd.read_csv(p)
    except (ValueError, UnicodeDecodeError, pd.errors.ParserError) as exc:
        raise ConfigError(f"{str(p)!r}: not a CSV file ({str(exc).splitlines()[0]})") from None
    missing = [c for c in CSV_COLUMNS if c not in trials.columns]
    if missing:
        raise ConfigError(f"{str(p)!r}: no column {missing[0]!r} (a 'bench learning --csv' file has "
                          f"{', '.join(CSV_COLUMNS)})")
    if trials.empty:
        raise ConfigError(f"{str(p)!r}: no rows")
    for column in ("run", "trial", "steps"):
        if not pd.api.types.is_integer_dtype(trials[column]) or (trials[column] < 0).any():
            raise ConfigError(f"{str(p)!r}: column {column!r} must hold integers ≥ 0")
    if not trials["reached"].isin([True, False]).all():
        raise ConfigError(f"{str(p)!r}: column 'reached' must hold True or False")
    trials["label"] = trials["label"].astype(str)
    return trials


def shortest_for_rows(trials: Any, step_m: float = 0.25) -> dict[str, float]:
    """Each label's shortest path in steps, for the rows of a ``--csv`` file: a generated office's
    label is its world (``gen:N``); a seed's label names its world in the ``world`` column."""
    out: dict[str, float] = {}
    for label, rows in trials.groupby("label", sort=False):
        world = label if str(label).startswith("gen:") else str(rows["world"].iloc[0])
        out[str(label)] = shortest_steps(world, step_m)
    return out
