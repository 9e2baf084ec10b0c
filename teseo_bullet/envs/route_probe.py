"""The route probe: hold one deviation for a few decisions, then let the reflexes finish.

It measures what SPEC §1 asks of a layout ("What the layout must allow"): from the reflexes'
route there must be small, local changes of direction that each shorten the trip, so that
the chapter's local exploration (±45° around a prototypical action) can find them. One probe
is one trial from the world's start in which the robot follows the reflexes for its first
``at_step`` decisions, then takes the action α (relative to the goal direction, as every
action is) for ``hold`` consecutive decisions, then follows the reflexes to the goal or the
step limit. A grid of (α, hold, at_step) probes, each with the same seed (the same noise),
shows whether the trip shortens gradually with the deviation or only past a cliff.

``follow_path`` drives the planner's shortest path in the env (the route's clearances and the
share of decisions in which the IR sees anything). ``teseo-bullet route-probe`` prints both.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from teseo_bullet import checks
from teseo_bullet.angles import DIRECTION_STEP_DEG, wrap_deg
from teseo_bullet.envs.cli import run_trial
from teseo_bullet.errors import ConfigError
from teseo_bullet.nomad import ROBOT_RADIUS_M
from teseo_bullet.world import WORLD_CHOICES

if TYPE_CHECKING:
    import pandas as pd

    from teseo_bullet.envs.office import OfficeEnv

COLUMNS = ("deviation_deg", "hold", "at_step", "steps", "reached", "collisions", "emergencies",
           "total_reinforcement", "path_length_m", "ir_share")
DEFAULT_DEVIATIONS = tuple(-90.0 + DIRECTION_STEP_DEG * k for k in range(9))  # −90° … 90°
DEFAULT_HOLDS = tuple(range(1, 13))
MAX_STEPS = 300  # the env's registered time limit
LOOKAHEAD_M = 0.4  # follow_path aims this far ahead along the path (more than a step, less than a gap)
# The planner's path grazes every corner (clearance 0): driven as it is, the emergency routine
# (0.15 m ahead) stops it at each one. The path the probe drives keeps this much more.
PATH_CLEARANCE_M = 0.2


@dataclass(frozen=True)
class TrialFigures:
    """One trial's outcome as the probe tables it."""

    steps: int
    reached: bool
    collisions: int
    emergencies: int
    total_reinforcement: float
    path_length_m: float
    ir_share: float  # share of decisions taken with any IR component < 1

    @classmethod
    def of(cls, rec: dict[str, Any]) -> TrialFigures:
        return cls(int(rec["steps"]), bool(rec["reached"]), int(rec["collisions"]), int(rec["emergencies"]),
                   float(rec["total_reinforcement"]), float(rec["path_length"]),
                   rec["ir_steps"] / rec["steps"] if rec["steps"] else 0.0)


def _hold(alpha_deg: float, at_step: int, hold: int):  # noqa: ANN202 - an Override
    def override(k: int, info: dict[str, Any]) -> float | None:
        return alpha_deg if at_step <= k < at_step + hold else None

    return override


def probe_once(env: OfficeEnv, alpha_deg: float, hold: int, at_step: int = 0, *, seed: int = 0,
               max_steps: int = MAX_STEPS) -> TrialFigures:
    """One probe: reflexes for ``at_step`` decisions, α for ``hold``, then reflexes."""
    return TrialFigures.of(run_trial(env, seed=seed, max_steps=max_steps, random_start=False,
                                     override=_hold(alpha_deg, at_step, hold)))


def reflex_trial(env: OfficeEnv, *, seed: int = 0, max_steps: int = MAX_STEPS) -> TrialFigures:
    """The reflexes' own trial from the world's start (what every probe is compared with)."""
    return TrialFigures.of(run_trial(env, seed=seed, max_steps=max_steps, random_start=False))


def check_grid(deviations: Sequence[float], holds: Sequence[int], at_steps: Sequence[int]) -> None:
    """Raise :class:`ConfigError` unless the grid is one the probe can run."""
    if not deviations or not holds or not at_steps:
        raise ConfigError("route probe: deviations, holds and at-steps must each hold at least one value")
    for a in deviations:
        if not (isinstance(a, (int, float)) and math.isfinite(a) and -180.0 <= a <= 180.0):
            raise ConfigError(f"route probe: a deviation must be a number of degrees in [-180, 180], got {a!r}")
    for name, values, lo in (("hold", holds, 1), ("at-step", at_steps, 0)):
        for v in values:
            if not isinstance(v, (int, np.integer)) or isinstance(v, bool) or not lo <= v < MAX_STEPS:
                raise ConfigError(f"route probe: {name} must be an integer in [{lo}, {MAX_STEPS - 1}], got {v!r}")


def route_probe(env: OfficeEnv, deviations: Sequence[float] = DEFAULT_DEVIATIONS,
                holds: Sequence[int] = DEFAULT_HOLDS, at_steps: Sequence[int] = (0,), *, seed: int = 0,
                max_steps: int = MAX_STEPS, progress: bool = False) -> pd.DataFrame:
    """Every (α, hold, at_step) probe from ``env``'s start, one row each (columns :data:`COLUMNS`).

    An ``at_step`` not before the reflexes' own arrival (their trial with the same seed) has no
    decision to deviate from: :class:`ConfigError`.
    """
    import pandas as pd
    from tqdm import tqdm

    check_grid(deviations, holds, at_steps)
    reference = reflex_trial(env, seed=seed, max_steps=max_steps)
    late = [k for k in at_steps if k >= reference.steps]
    if late:
        raise ConfigError(f"route probe: at-step {late[0]} is not before the reflexes' arrival "
                          f"(step {reference.steps} with seed {seed})")
    grid = [(float(a), int(n), int(k)) for k in at_steps for a in deviations for n in holds]
    rows = []
    for a, n, k in tqdm(grid, desc="route probe", unit="trial", disable=not progress, leave=False):
        f = probe_once(env, a, n, k, seed=seed, max_steps=max_steps)
        rows.append((a, n, k, f.steps, f.reached, f.collisions, f.emergencies, f.total_reinforcement,
                     f.path_length_m, f.ir_share))
    return pd.DataFrame(rows, columns=list(COLUMNS))


def shorter_share(table: pd.DataFrame, reflex_steps: int, shortest_steps: float) -> float:
    """Share of the probes that reach the goal strictly between the shortest path and the reflexes."""
    between = table["reached"] & (table["steps"] < reflex_steps) & (table["steps"] > math.floor(shortest_steps))
    return float(between.mean()) if len(table) else math.nan


def follow_path(env: OfficeEnv, points: np.ndarray, *, seed: int = 0, max_steps: int = MAX_STEPS,
                lookahead_m: float = LOOKAHEAD_M) -> TrialFigures:
    """Drive the polyline ``points`` (e.g. the planner's shortest path) with the env's own steps.

    Each decision aims, by odometry, at the point ``lookahead_m`` further along the path than
    the robot's nearest point on it; the reflexes act only when the path is used up (never,
    unless the robot has strayed).
    """
    pts = np.asarray(points, dtype=float)
    seg = np.diff(pts, axis=0)
    seg_len = np.hypot(seg[:, 0], seg[:, 1])
    cum = np.concatenate([[0.0], np.cumsum(seg_len)])

    def along(p: np.ndarray) -> float:
        t = np.clip(np.einsum("ij,ij->i", p - pts[:-1], seg) / np.maximum(seg_len**2, 1e-12), 0.0, 1.0)
        near = pts[:-1] + t[:, None] * seg
        i = int(np.argmin(np.hypot(*(near - p).T)))
        return float(cum[i] + t[i] * seg_len[i])

    def at(s: float) -> np.ndarray:
        s = min(max(s, 0.0), cum[-1])
        i = min(int(np.searchsorted(cum, s, side="right")) - 1, len(seg) - 1)
        return pts[i] + (s - cum[i]) / max(seg_len[i], 1e-12) * seg[i]

    def override(k: int, info: dict[str, Any]) -> float | None:
        here = np.array([info["odo_x"], info["odo_y"]])
        target = at(along(here) + lookahead_m)
        to_goal = math.atan2(info["goal_y"] - here[1], info["goal_x"] - here[0])
        heading = math.atan2(target[1] - here[1], target[0] - here[0])
        return wrap_deg(math.degrees(heading - to_goal))

    return TrialFigures.of(run_trial(env, seed=seed, max_steps=max_steps, random_start=False, override=override))


# ---- the command line -------------------------------------------------------------------------


def _numbers(text: str, kind: type, option: str) -> list:
    """'a,b,c' or 'a..b' (integers, inclusive) as a list; ConfigError naming the option otherwise."""
    try:
        if kind is int and ".." in text:
            lo, hi = (int(v) for v in text.split(".."))
            if lo > hi:
                raise ValueError
            return list(range(lo, hi + 1))
        return [kind(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise ConfigError(f"{option}: expected comma-separated {'integers' if kind is int else 'numbers'}"
                          f"{' or LO..HI' if kind is int else ''}, got {text!r}") from None


def _waypoints(text: str) -> np.ndarray:
    """'x,y x,y ...' as an (N, 2) array of at least two finite points; ConfigError otherwise."""
    try:
        pts = np.array([[float(v) for v in p.split(",")] for p in text.split()], dtype=float)
    except ValueError:
        pts = np.zeros((0, 0))
    if pts.ndim != 2 or pts.shape[1:] != (2,) or len(pts) < 2 or not np.isfinite(pts).all():
        raise ConfigError(f"--waypoints: expected at least two space-separated x,y points, got {text!r}")
    return pts


def _length(points: np.ndarray) -> float:
    return float(np.hypot(*np.diff(points, axis=0).T).sum())


def configure(parser: argparse.ArgumentParser) -> None:
    from teseo_bullet.experiments.cli_run import add_env_set_option

    parser.add_argument("--world", default="office", help=f"{WORLD_CHOICES} (default: office)")
    parser.add_argument("--deviations", default=",".join(f"{a:g}" for a in DEFAULT_DEVIATIONS), metavar="A,B,...",
                        help="deviations α, degrees relative to the goal direction (default: -90,-67.5,...,90)")
    parser.add_argument("--hold", default=f"{DEFAULT_HOLDS[0]}..{DEFAULT_HOLDS[-1]}", metavar="N..M|N,M,...",
                        help="numbers of consecutive decisions α is held (default: 1..12)")
    parser.add_argument("--at-step", default="0", metavar="K,...",
                        help="reflex decisions before the deviation starts, one table each (default: 0)")
    parser.add_argument("--seed", type=int, default=0, help="seed of every probe's noise (default: 0)")
    parser.add_argument("--path-clearance", type=float, default=PATH_CLEARANCE_M, metavar="M",
                        help=f"extra clearance of the planner's path that is driven (default: {PATH_CLEARANCE_M} m)")
    parser.add_argument("--waypoints", default=None, metavar="X,Y X,Y ...",
                        help="also drive this polyline (m, space-separated points) and report its IR share")
    parser.add_argument("--csv", default=None, metavar="FILE", help="also write one row per probe to this new CSV file")
    add_env_set_option(parser)


def main(args: argparse.Namespace) -> int:
    from teseo_bullet.envs.office import OfficeEnv
    from teseo_bullet.experiments.cli_run import env_config
    from teseo_bullet.planning import NoPathError, shortest_path

    deviations = _numbers(args.deviations, float, "--deviations")
    holds = _numbers(args.hold, int, "--hold")
    at_steps = _numbers(args.at_step, int, "--at-step")
    check_grid(deviations, holds, at_steps)
    if not (math.isfinite(args.path_clearance) and args.path_clearance >= 0):
        raise ConfigError(f"--path-clearance: expected a number of metres >= 0, got {args.path_clearance}")
    waypoints = _waypoints(args.waypoints) if args.waypoints else None
    csv = checks.new_file("--csv", args.csv, (".csv",)) if args.csv else None
    env = OfficeEnv(world=args.world, config=env_config(args))
    try:
        world = env.world
        plan = shortest_path(world, world.start[:2], world.goal)
        step_m = env.config.step_m
        reflex = reflex_trial(env, seed=args.seed)
        table = route_probe(env, deviations, holds, at_steps, seed=args.seed, progress=True)
        try:
            driven = shortest_path(world, world.start[:2], world.goal, clearance=args.path_clearance)
            along_plan = follow_path(env, driven.points, seed=args.seed)
        except NoPathError:
            driven = along_plan = None
        along_route = follow_path(env, waypoints, seed=args.seed) if waypoints is not None else None
    finally:
        env.close()
    shortest_steps = plan.length / step_m
    print(f"route probe, world {world.name}, seed {args.seed}: hold α (relative to the goal direction) "
          f"for n decisions, then the reflexes")
    print(f"  reflexes alone     {reflex.steps} steps{'' if reflex.reached else ' (not reached)'}, "
          f"z {reflex.total_reinforcement:.1f}, IR sees something at {reflex.ir_share:.0%} of decisions")
    print(f"  shortest path      {plan.length:.2f} m = {shortest_steps:.1f} steps of {step_m:g} m (planner, radius {ROBOT_RADIUS_M:g} m)")
    if along_plan is None:
        print(f"  planner's path     none with {args.path_clearance:g} m more clearance (try a smaller --path-clearance)")
    else:
        print(f"  planner's path     with {args.path_clearance:g} m more clearance: {driven.length:.2f} m, driven in "
              f"{along_plan.steps} steps{'' if along_plan.reached else ' (not reached)'}, z {along_plan.total_reinforcement:.1f}, "
              f"{along_plan.collisions} contacts, {along_plan.emergencies} emergencies, "
              f"IR sees something at {along_plan.ir_share:.0%} of decisions")
    if along_route is not None:
        print(f"  given waypoints    {_length(waypoints):.2f} m, driven in {along_route.steps} steps"
              f"{'' if along_route.reached else ' (not reached)'}, z {along_route.total_reinforcement:.1f}, "
              f"{along_route.collisions} contacts, {along_route.emergencies} emergencies, "
              f"IR sees something at {along_route.ir_share:.0%} of decisions")
    for k, part in table.groupby("at_step", sort=True):
        print(f"\n  at step {k}: steps to the goal ('-' not reached in {MAX_STEPS}; '*' shorter than the reflexes'"
              f" {reflex.steps}); {shorter_share(part, reflex.steps, shortest_steps):.0%} of probes shorter")
        print("  " + "α \\ n".rjust(7) + "".join(f"{n:>5d}" for n in holds))
        for a, row in part.groupby("deviation_deg", sort=True):
            cells = []
            for n in holds:
                r = row[row["hold"] == n].iloc[0]
                mark = "*" if r["reached"] and r["steps"] < reflex.steps else " "
                cells.append(f"{int(r['steps']):>4d}{mark}" if r["reached"] else "   - ")
            print("  " + f"{a:+7.1f}" + "".join(cells))
    reached = table[table["reached"]]
    if len(reached):
        best = reached.sort_values(["steps", "total_reinforcement"], ascending=[True, False]).iloc[0]
        print(f"\n  best probe         α {best['deviation_deg']:+g}° for {int(best['hold'])} from step {int(best['at_step'])}: "
              f"{int(best['steps'])} steps, z {best['total_reinforcement']:.1f}, {int(best['collisions'])} contacts, "
              f"IR sees something at {best['ir_share']:.0%} of decisions")
    if csv is not None:
        tmp = csv.with_name(csv.name + ".tmp")
        table.assign(world=world.name, seed=args.seed).to_csv(tmp, index=False)
        tmp.replace(csv)
        print(f"\n  wrote {csv}")
    return 0
