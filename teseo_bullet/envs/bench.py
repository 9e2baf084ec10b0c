"""Reflex quality over a family of worlds: success, path length against the shortest, contacts.

``teseo-bullet bench reflexes`` drives reflex-only trials (the env's own proposals, as
``teseo-bullet trial`` does) in generated worlds (``gen:N``) or in named ones, from each
world's start and from random free starts, and prints what the reflexes must hold (issue
targets in docs/env.md, "Reflex quality"): the share of trials that reach the goal within the
step limit, the distribution of (steps × 0.25 m) / shortest path, the trials with a bumper
contact, the longest run of consecutive emergency stops, the reflexes' own compute time as a
share of the engine's, the worst worlds with the command that replays each, and, with
``--noise-seeds N``, how many worlds' own-start routes change length with the sensor and
odometry noise alone (the learner falls back on the reflexes wherever it leaves its route, so a
route that doubles with the noise is one it cannot keep).
Figures are measured, never asserted by a test.
"""

from __future__ import annotations

import argparse
import math
import time
from dataclasses import asdict, dataclass
from typing import Any

MAX_STEPS = 300  # the env's registered time limit


@dataclass(frozen=True)
class TrialCase:
    """One reflex-only trial: a world, and a start (0: the world's own; k > 0: random, seed k).

    ``noise`` is the noise seed of a trial from the world's own start (a random start's seed is
    its ``start``).
    """

    world: str
    start: int
    noise: int = 0
    env_set: tuple[str, ...] = ()  # ``--env-set PATH=VALUE`` items, applied to the default env config

    @property
    def seed(self) -> int:
        return self.start if self.start else self.noise

    @property
    def replay(self) -> str:
        """The command that replays this trial."""
        extra = f" --seed {self.start} --random-start" if self.start else f" --seed {self.noise}"
        extra += "".join(f" --env-set {item}" for item in self.env_set)
        return f"teseo-bullet trial --world {self.world}{extra}"


@dataclass(frozen=True)
class TrialResult:
    world: str
    start: int
    noise: int
    reached: bool
    steps: int
    shortest_m: float
    ratio: float  # steps × step length / shortest path (inf when not reached)
    collisions: int  # steps with a bumper pressed
    low_collisions: int  # of which every obstacle touched is lower than the range sensors (felt only by the bumpers)
    post_collisions: int  # of the others, those where every obstacle touched is a door frame's post or low
    emergencies: int
    longest_emergency_run: int
    reflex_s: float  # wall time inside Reflexes.propose
    engine_s: float  # wall time inside PyBullet calls


def nearest_obstacle_index(world: Any, x: float, y: float) -> int:
    """Index of the obstacle whose surface is nearest to the point (x, y) (a contact point on it)."""
    import numpy as np

    p = np.array([[x, y]])
    return int(np.argmin([abs(float(ob.signed_distance(p)[0])) for ob in world.obstacles]))


def run_case(case: TrialCase) -> TrialResult:
    """Drive one reflex-only trial and measure it (in a fresh env: worker processes call this)."""
    from teseo_bullet.envs.cli import run_trial
    from teseo_bullet.envs.office import OfficeEnv, OfficeEnvConfig
    from teseo_bullet.experiments.overrides import apply
    from teseo_bullet.planning import shortest_path
    from teseo_bullet.sim.simulation import EngineTimer

    env = OfficeEnv(world=case.world, config=apply(OfficeEnvConfig(), list(case.env_set), "--env-set"))
    timer = EngineTimer()
    env._sim._engine.instrument(timer)
    reflexes = env._reflexes
    propose = reflexes.propose
    spent = [0.0]

    def timed_propose(*a: Any, **k: Any) -> Any:
        t0 = time.perf_counter()
        try:
            return propose(*a, **k)
        finally:
            spent[0] += time.perf_counter() - t0

    reflexes.propose = timed_propose  # type: ignore[method-assign]
    geometry = env._sim.robot.geometry
    sensor_z = min(geometry.ir.z, geometry.sonar.z)
    touched: set[str] = set()  # obstacles touched since the last step
    sim = env._sim
    bumpers = sim._bumpers
    tolerance = sim.config.sensing.bumper_contact_tolerance

    def recorded_bumpers(x: float, y: float) -> int:
        # What a pressed bumper touched: the obstacle nearest to each contact's point on the
        # obstacle (positionOnB), not the one nearest to the robot after the move, which the
        # emergency routine's retraction may have carried 0.25 m back towards a wall.
        mask = bumpers(x, y)
        if mask:
            for c in sim._engine.getContactPoints(bodyA=sim.robot.body, linkIndexA=sim._base) or ():
                if c[8] <= tolerance:
                    touched.add(env.world.obstacles[nearest_obstacle_index(env.world, c[6][0], c[6][1])].name)
        return mask

    sim._bumpers = recorded_bumpers  # type: ignore[method-assign]
    heights = {ob.name: ob.height for ob in env.world.obstacles}
    posts = {ob.name for ob in env.world.obstacles if ob.kind == "door_frame"}
    counts = [0, 0]  # contact steps touching low obstacles only; door posts (and low obstacles) only

    def on_step(info: dict[str, Any]) -> None:
        if info["collision"] and touched:
            unseen = {n for n in touched if heights[n] < sensor_z}
            if unseen == touched:
                counts[0] += 1
            elif touched - unseen <= posts:
                counts[1] += 1
        touched.clear()

    try:
        rec = run_trial(env, seed=case.seed, max_steps=MAX_STEPS, random_start=case.start > 0, on_step=on_step)
        start_xy = tuple(rec["xy"][0])
        shortest = shortest_path(env.world, start_xy, env.world.goal).length
    finally:
        env.close()
    step = env.config.step_m
    ratio = rec["steps"] * step / shortest if rec["reached"] and shortest > 0 else math.inf
    return TrialResult(case.world, case.start, case.noise, bool(rec["reached"]), int(rec["steps"]), float(shortest), float(ratio),
                       int(rec["collisions"]), counts[0], counts[1], int(rec["emergencies"]), int(rec["longest_emergency_run"]),
                       spent[0], timer.seconds)


def run_cases(cases: list[TrialCase], workers: int, progress: bool = True) -> list[TrialResult]:
    """Every case, in order, on ``workers`` processes (1: in this process)."""
    from teseo_bullet.bench import ordered_map

    return ordered_map(run_case, cases, workers, desc="reflex trials", unit="trial", progress=progress)


def cases_for(worlds: list[str], starts: int, noise_seeds: int = 1, env_set: tuple[str, ...] = ()) -> list[TrialCase]:
    """Each world's own start, then ``starts − 1`` random starts (seeds 1, 2, …); then the own
    start again with noise seeds 1 … ``noise_seeds − 1``; each with the ``--env-set`` items."""
    return [TrialCase(w, k, 0, env_set) for w in worlds for k in range(starts)] + \
        [TrialCase(w, 0, n, env_set) for w in worlds for n in range(1, noise_seeds)]


SPREAD_FACTOR = 1.5


def route_varies(steps: list[int] | tuple[int, ...], factor: float = SPREAD_FACTOR) -> bool:
    """Whether one world's own-start trials (one per noise seed) differ by ``factor`` or more:
    the longest at least ``factor`` × the shortest (a trial not reached counts as its steps)."""
    return len(steps) > 1 and max(steps) >= factor * min(steps)


def route_spread(results: list[TrialResult], factor: float = SPREAD_FACTOR) -> list[tuple[str, list[int]]]:
    """Worlds whose own-start trials (one per noise seed) differ in steps by ``factor`` or more
    (the longest over the shortest; a trial not reached counts as its step limit), with the
    steps of each noise seed in order. Worlds benched with a single noise seed are skipped."""
    own: dict[str, dict[int, int]] = {}
    for r in results:
        if r.start == 0:
            own.setdefault(r.world, {})[r.noise] = r.steps
    out = []
    for world, by_noise in own.items():
        steps = [by_noise[k] for k in sorted(by_noise)]
        if route_varies(steps, factor):
            out.append((world, steps))
    return out


def summary(results: list[TrialResult]) -> dict[str, Any]:
    """The figures ``bench reflexes`` prints, as numbers (over the first noise seed's trials;
    ``route_spread`` reads the others)."""
    import numpy as np

    results = [r for r in results if r.noise == 0]
    n = len(results)
    ratios = np.array([r.ratio for r in results if r.reached])
    reflex, engine = sum(r.reflex_s for r in results), sum(r.engine_s for r in results)
    steps = sum(r.steps for r in results)
    return {
        "trials": n,
        "reached": sum(r.reached for r in results),
        "ratio_quantiles": {q: float(np.quantile(ratios, q)) for q in (0.0, 0.25, 0.5, 0.75, 0.9, 1.0)} if len(ratios) else {},
        "trials_with_contact": sum(r.collisions > 0 for r in results),
        "trials_with_seen_contact": sum(r.collisions > r.low_collisions for r in results),
        "trials_with_other_contact": sum(r.collisions > r.low_collisions + r.post_collisions for r in results),
        "longest_emergency_run": max((r.longest_emergency_run for r in results), default=0),
        "reflex_us_per_decision": 1e6 * reflex / max(1, steps),
        "reflex_share_of_engine": reflex / engine if engine > 0 else math.nan,
    }


def worst(results: list[TrialResult], k: int = 5) -> list[TrialResult]:
    """The ``k`` worst trials, one per world: not reached first, then by ratio, then contacts."""
    results = [r for r in results if r.noise == 0]
    by_world: dict[str, TrialResult] = {}
    key = lambda r: (r.reached, -r.ratio if r.reached else -r.steps, -r.longest_emergency_run, -r.collisions)  # noqa: E731
    for r in sorted(results, key=key):
        by_world.setdefault(r.world, r)
    return list(by_world.values())[:k]


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--worlds", type=int, default=50, metavar="N",
                        help="generated worlds gen:FIRST .. gen:FIRST+N-1 (default: 50)")
    parser.add_argument("--first", type=int, default=0, metavar="SEED", help="the first generated world's seed (default: 0)")
    parser.add_argument("--world", action="append", default=None, metavar="W",
                        help="bench these worlds instead (repeatable: a built-in name, a .toml path or gen:N)")
    parser.add_argument("--starts", type=int, default=4, metavar="K",
                        help="trials per world: its own start, then K-1 random starts (default: 4)")
    parser.add_argument("--noise-seeds", type=int, default=1, metavar="N",
                        help="also drive each world's own start with noise seeds 1..N-1 and count the worlds "
                             f"whose route changes length by {SPREAD_FACTOR:g}x or more (default: 1, off)")
    parser.add_argument("--workers", type=int, default=2, metavar="N", help="worker processes (default: 2)")
    parser.add_argument("--csv", default=None, metavar="FILE", help="also write one row per trial to this CSV file")
    from teseo_bullet.experiments.cli_run import add_env_set_option

    add_env_set_option(parser)


def main(args: argparse.Namespace) -> int:
    import os
    import platform

    from teseo_bullet import checks
    from teseo_bullet.sim.bench import cpu_name, pybullet_version
    from teseo_bullet.world import load_world

    for name, lo, hi in (("worlds", 1, 10_000), ("starts", 1, 1_000), ("workers", 1, 64), ("first", 0, 2**31 - 1),
                         ("noise_seeds", 1, 1_000)):
        checks.integer(f"--{name.replace('_', '-')}", getattr(args, name), lo, hi)
    csv = checks.new_file("--csv", args.csv, (".csv",)) if args.csv else None
    from teseo_bullet.experiments.cli_run import env_config

    env_config(args)  # every --env-set item checked before any trial
    env_set = tuple(args.env_set or ())
    worlds = args.world or [f"gen:{s}" for s in range(args.first, args.first + args.worlds)]
    for w in worlds:
        load_world(w)  # every world checked before any trial
    cases = cases_for(worlds, args.starts, args.noise_seeds, env_set)
    t0 = time.perf_counter()
    results = run_cases(cases, args.workers)
    wall = time.perf_counter() - t0
    s = summary(results)
    n = s["trials"]
    extra = f" (+ {len(results) - n} from the own starts with other noise seeds)" if len(results) > n else ""
    print(f"teseo-bullet bench reflexes: {len(worlds)} worlds × {args.starts} starts = {n} reflex-only trials{extra} "
          f"(limit {MAX_STEPS} steps), {wall:.0f} s on {args.workers} workers")
    print(f"  machine                  {cpu_name()}, {os.cpu_count()} logical CPUs, "
          f"Python {platform.python_version()}, pybullet {pybullet_version()}")
    if env_set:
        print(f"  env config               the default with {', '.join(env_set)}")
    print(f"  reached the goal         {s['reached']}/{n} ({s['reached'] / n:.1%})")
    q = s["ratio_quantiles"]
    if q:
        print("  path / shortest path     min {0:.2f}  25% {1:.2f}  median {2:.2f}  75% {3:.2f}  90% {4:.2f}  max {5:.2f}"
              .format(*q.values()) + "  (steps × 0.25 m over the planner's shortest path, reached trials)")
    print(f"  trials with a contact    {s['trials_with_contact']}/{n} ({s['trials_with_contact'] / n:.1%}); "
          f"with something the range sensors see: {s['trials_with_seen_contact']}/{n} "
          f"({s['trials_with_seen_contact'] / n:.1%}); with anything but a door post or an obstacle below the "
          f"sensors: {s['trials_with_other_contact']}/{n} ({s['trials_with_other_contact'] / n:.1%})")
    print(f"  longest emergency run    {s['longest_emergency_run']} consecutive stops")
    print(f"  reflexes' compute        {s['reflex_us_per_decision']:.0f} us per decision, "
          f"{s['reflex_share_of_engine']:.1%} of the time inside PyBullet")
    if args.noise_seeds > 1:
        spread = route_spread(results)
        print(f"  route spread             {len(spread)}/{len(worlds)} worlds' own-start routes change length by "
              f"{SPREAD_FACTOR:g}x or more over {args.noise_seeds} noise seeds"
              + "".join(f"\n    {w:12s} steps {', '.join(map(str, st))}" for w, st in spread))
    print("  worst worlds:")
    for r in worst(results):
        outcome = f"{r.ratio:.2f} × shortest" if r.reached else f"not reached in {r.steps} steps"
        print(f"    {r.world:12s} start {r.start}: {outcome}, {r.collisions} contacts, "
              f"longest emergency run {r.longest_emergency_run}   → {TrialCase(r.world, r.start).replay}")
    if csv is not None:
        import pandas as pd

        tmp = csv.with_name(csv.name + ".tmp")
        pd.DataFrame([asdict(r) for r in results]).to_csv(tmp, index=False)
        tmp.replace(csv)
        print(f"  wrote {csv}")
    return 0
