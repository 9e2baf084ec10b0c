"""``teseo-bullet run [EXPERIMENT]``: run an experiment into a Parquet dataset.

With no arguments: the paper's experiment (15 runs x 15 trials in the office, seed 0) into
``datasets/paper/``. Every input is checked before any file is created.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from teseo_bullet import checks
from teseo_bullet.checks import MAX_SEED, MAX_STEPS, MAX_WORKERS
from teseo_bullet.errors import ConfigError
from teseo_bullet.world import WORLD_CHOICES

DEFAULT_OUT = Path("datasets")


def add_override_options(parser: argparse.ArgumentParser) -> None:
    """``--learner-set`` and ``--env-set`` (shared with ``bench learning``)."""
    parser.add_argument("--learner-set", action="append", default=None, metavar="KEY=VALUE",
                        help="override one field of the learner preset, e.g. k_z=-1 or growth_overlap=centre "
                             "(repeatable; fields in docs/learner.md)")
    add_env_set_option(parser)


def add_env_set_option(parser: argparse.ArgumentParser) -> None:
    """``--env-set`` alone (also on ``trial`` and ``route-probe``, which drive no learner)."""
    parser.add_argument("--env-set", action="append", default=None, metavar="PATH=VALUE",
                        help="override one field of the environment's config, e.g. reinforcement.clearance_m=0.2 "
                             "(repeatable; docs/env.md)")


def env_config(args: argparse.Namespace):
    """The environment's config with ``--env-set`` applied (checked; creates nothing)."""
    from teseo_bullet.envs.office import OfficeEnvConfig
    from teseo_bullet.experiments.overrides import apply

    return apply(OfficeEnvConfig(), args.env_set, "--env-set")


def add_resume_options(parser: argparse.ArgumentParser, what: str, kept: str) -> None:
    """``--resume`` / ``--overwrite`` (exclusive) and ``--quiet`` (shared with ``race``)."""
    group = parser.add_mutually_exclusive_group()
    group.add_argument("--resume", action="store_true",
                       help=f"continue an interrupted {what} in --out (which must hold one): {kept}")
    group.add_argument("--overwrite", action="store_true", help=f"replace an existing {what}")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")


def configured(args: argparse.Namespace) -> tuple:
    """(env config, learner config) from --learner, --learner-set and --env-set (checked; creates nothing)."""
    from teseo_bullet.experiments.overrides import apply
    from teseo_bullet.learner import learner_preset

    try:
        learner = learner_preset(args.learner)
    except ConfigError as exc:
        raise ConfigError(f"--learner: {exc}") from None
    learner = apply(learner, args.learner_set, "--learner-set")
    return env_config(args), learner


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("experiment", nargs="?", default="paper",
                        help="paper (default), obstacle or goal-change")
    parser.add_argument("--runs", type=int, default=None, help="number of runs, 1 to 999 (default 15)")
    parser.add_argument("--trials", type=int, default=None,
                        help="trials of the 'learn' phase (default: paper 15, obstacle/goal-change 10); "
                             "at most 99 trials per run in all")
    parser.add_argument("--seed", type=int, default=0, help=f"experiment seed, 0 to {MAX_SEED} (default 0)")
    parser.add_argument("--world", default=None,
                        help=f"{WORLD_CHOICES}, for the learning phases (default: office); "
                             "it needs a 'probe' region")
    parser.add_argument("--max-steps", type=int, default=None,
                        help=f"decision steps after which a trial is truncated, 1 to {MAX_STEPS:,} (default 300)")
    parser.add_argument("--learner", default="paper",
                        help="learner settings: paper (default: the chapter's constants) or ours "
                             "(tuned for this simulation; docs/learner.md)")
    add_override_options(parser)
    parser.add_argument("--out", type=Path, default=None,
                        help="dataset folder, existing or creatable (default: datasets/EXPERIMENT)")
    parser.add_argument("--snapshots", default="replay",
                        help="the learner's snapshot after every trial: replay (default: the manifest keeps the "
                             "sha256 of each, and the loader recomputes it from the steps) or files (also written "
                             "as controller/run-NNN/trial-NN.npz)")
    parser.add_argument("--workers", type=int, default=None,
                        help=f"local worker processes, 1 to {MAX_WORKERS} (default: min(runs, CPU count)); "
                             "1 = in this process; "
                             "with --backend ray and no --ray-address, the CPUs of the local Ray")
    parser.add_argument("--backend", default="local", help="local (process pool, default) or ray")
    parser.add_argument("--ray-address", default=None, help="Ray cluster address (default: start a local Ray)")
    add_resume_options(parser, "dataset", "skip complete runs")


def build(args: argparse.Namespace):
    """The configuration tree and output folder from the arguments (checks them; creates nothing)."""
    from teseo_bullet import MAX_EPISODE_STEPS
    from teseo_bullet.experiments.backends import BACKENDS
    from teseo_bullet.experiments.config import DEFAULT_RUNS, TeseoConfig, experiment_config
    from teseo_bullet.experiments.snapshots import SNAPSHOT_MODES

    if args.snapshots not in SNAPSHOT_MODES:
        raise ConfigError(f"--snapshots must be one of {', '.join(SNAPSHOT_MODES)}, got {args.snapshots!r}")
    if args.backend not in BACKENDS:
        raise ConfigError(f"--backend must be one of {', '.join(BACKENDS)}, got {args.backend!r}")
    if args.workers is not None:
        checks.integer("--workers", args.workers, 1, MAX_WORKERS)
    if args.runs is not None:
        checks.integer("--runs", args.runs, 1, 999)
    if args.trials is not None:
        checks.integer("--trials", args.trials, 1, 99)
    checks.seed("--seed", args.seed)
    if args.max_steps is not None:
        checks.integer("--max-steps", args.max_steps, 1, MAX_STEPS)
    if args.ray_address is not None and args.backend != "ray":
        raise ConfigError("--ray-address needs --backend ray")
    env, learner = configured(args)
    exp = experiment_config(
        args.experiment,
        runs=DEFAULT_RUNS if args.runs is None else args.runs,
        trials=args.trials,
        seed=args.seed,
        world=args.world,
        max_steps=MAX_EPISODE_STEPS if args.max_steps is None else args.max_steps,
    )
    out = args.out if args.out is not None else DEFAULT_OUT / args.experiment
    return TeseoConfig(experiment=exp, env=env, learner=learner), out


def main(args: argparse.Namespace) -> int:
    from teseo_bullet.experiments import backends
    from teseo_bullet.experiments.config import total_trials
    from teseo_bullet.experiments.dataset import Dataset
    from teseo_bullet.analysis.transforms import table1, table1_text
    from teseo_bullet.experiments.runner import execute_plan, plan_experiment

    tree, out = build(args)
    if args.backend == "ray":
        backends.import_ray()
    plan = plan_experiment(tree, out, resume=args.resume, overwrite=args.overwrite, snapshots=args.snapshots)
    exp = tree.experiment
    if not plan.todo_runs and not plan.need_probe:
        print(f"{out}: all {exp.runs} runs already complete")
    manifest = execute_plan(tree, plan, workers=args.workers, backend=args.backend,
                            ray_address=args.ray_address, show_progress=not args.quiet)
    trials = Dataset(out).trials()
    n_steps = int(trials["steps"].sum())
    n_bytes = sum(e["bytes"] for r in manifest["runs"] for e in r["files"].values()) + sum(
        e["bytes"] for e in manifest["files"].values()) + (out / "manifest.json").stat().st_size
    steps_bytes = sum(e["bytes"] for r in manifest["runs"] for p, e in r["files"].items() if p.startswith("steps/"))
    reached = int(trials["reached"].sum())
    per = max(1, n_steps)
    print(f"{out}: {exp.runs} runs x {total_trials(exp)} trials, {reached}/{len(trials)} reached the goal, "
          f"{n_steps} steps; steps files {steps_bytes / per:.1f} bytes/step, whole dataset {n_bytes / per:.1f} "
          f"bytes/step; {manifest['timing']['total_seconds']:.1f} s")
    learn = [p for p in exp.phases if p.name == "learn"]
    if learn:
        print(table1_text(table1(trials, phase="learn"), learn[0].trials))
    return 0
