"""``teseo-bullet race``: Teseo's default learner beside PPO and SAC on the same task (docs/race.md).

Needs the ``baselines`` extra (Stable-Baselines3 and CPU torch). Every input is checked, and
the extra imported, before any file is created.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from teseo_bullet import checks
from teseo_bullet.checks import MAX_STEPS, MAX_WORKERS
from teseo_bullet.errors import ConfigError
from teseo_bullet.experiments.cli_run import add_resume_options
from teseo_bullet.world import WORLD_CHOICES

DEFAULT_OUT = Path("datasets/race")
MAX_ENV_STEPS = 100_000_000
MAX_SEEDS = 100


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--algo", action="append", default=None, metavar="ALGO",
                        help="ppo or sac (repeatable; default both), Stable-Baselines3 with its default "
                             "hyper-parameters")
    parser.add_argument("--env-steps", type=int, default=200_000,
                        help=f"training environment steps per algorithm and seed, 1 to {MAX_ENV_STEPS:,} "
                             "(default 200,000)")
    parser.add_argument("--seeds", type=int, default=3, help=f"seeds 0..K-1, K from 1 to {MAX_SEEDS} (default 3)")
    parser.add_argument("--world", default="office", help=f"{WORLD_CHOICES} (default: office)")
    parser.add_argument("--eval-every", type=int, default=None,
                        help="one deterministic evaluation episode every M training env steps, 1 to --env-steps "
                             "(default: --env-steps / 20)")
    parser.add_argument("--teseo-trials", type=int, default=15,
                        help="trials of the Teseo run per seed, 1 to 99 (default 15, the chapter's)")
    parser.add_argument("--max-steps", type=int, default=None,
                        help=f"episode step limit, 1 to {MAX_STEPS:,} (default 300, the env's own; "
                             "smaller only for quick checks)")
    parser.add_argument("--workers", type=int, default=1,
                        help=f"worker processes over (method, seed) units, 1 to {MAX_WORKERS} "
                             "(default 1 = in this process)")
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT, help="race folder (default: datasets/race)")
    add_resume_options(parser, "race", "keep its finished (method, seed) units")


def build(args: argparse.Namespace):
    """(RaceConfig, world) from the arguments; checks them, creates nothing."""
    from teseo_bullet import MAX_EPISODE_STEPS
    from teseo_bullet.experiments.race import ALGOS, RaceConfig
    from teseo_bullet.planning import shortest_path
    from teseo_bullet.world import load_world

    algos = tuple(dict.fromkeys(args.algo or ALGOS))
    for a in algos:
        if a not in ALGOS:
            raise ConfigError(f"--algo: expected one of {', '.join(ALGOS)}, got {a!r}")
    checks.integer("--env-steps", args.env_steps, 1, MAX_ENV_STEPS)
    checks.integer("--seeds", args.seeds, 1, MAX_SEEDS)
    eval_every = max(1, args.env_steps // 20) if args.eval_every is None else args.eval_every
    checks.integer("--eval-every", eval_every, 1, args.env_steps)
    checks.integer("--teseo-trials", args.teseo_trials, 1, 99)
    max_steps = MAX_EPISODE_STEPS if args.max_steps is None else args.max_steps
    checks.integer("--max-steps", max_steps, 1, MAX_STEPS)
    checks.integer("--workers", args.workers, 1, MAX_WORKERS)
    world = load_world(args.world)
    path = shortest_path(world, world.start, world.goal)  # NoPathError (one line) if they are not connected
    from teseo_bullet.envs.office import OfficeEnvConfig

    cfg = RaceConfig(algos=algos, env_steps=args.env_steps, seeds=args.seeds, world=args.world,
                     eval_every=eval_every, max_steps=max_steps, teseo_trials=args.teseo_trials,
                     shortest_path_steps=round(float(path.length) / OfficeEnvConfig().step_m, 4))
    return cfg, world


def main(args: argparse.Namespace) -> int:
    from teseo_bullet.experiments.race import execute_race, format_table, import_baselines, plan_race

    cfg, world = build(args)
    import_baselines()
    plan = plan_race(cfg, world, args.out, resume=args.resume, overwrite=args.overwrite)
    if not plan.todo:
        print(f"{args.out}: all {len(cfg.units())} units already complete")
    manifest, rows = execute_race(plan, workers=args.workers, show_progress=not args.quiet)
    timing = manifest["timing"]
    steps = sum(v["env_steps"] for v in timing["units"].values())
    secs = sum(v["seconds"] for v in timing["units"].values())
    print(f"{args.out}: {len(cfg.units())} units, {steps:,} training env steps in {secs:.1f} s of unit time "
          f"({timing['total_seconds']:.1f} s this call, {args.workers} worker(s))")
    print(format_table(rows, cfg))
    return 0
