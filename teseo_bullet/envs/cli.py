"""``teseo-bullet trial``: one reflex-only trial, its outcome printed and its path plotted."""

from __future__ import annotations

import argparse
from collections import Counter
from collections.abc import Callable
from typing import Any

import numpy as np

from teseo_bullet.angles import wrap_deg
from teseo_bullet.task.situation import IR_SLICE
from teseo_bullet.world import WORLD_CHOICES

BEHAVIOUR_MARKS = ("avoid_collision", "move_to_goal", "track_boundary")


def configure(parser: argparse.ArgumentParser) -> None:
    from teseo_bullet.checks import MAX_SEED, MAX_STEPS
    from teseo_bullet.experiments.cli_run import add_env_set_option

    parser.add_argument("--world", default="office", help=f"{WORLD_CHOICES} (default: office)")
    parser.add_argument("--seed", type=int, default=0,
                        help=f"seed of the trial's noise and random start, 0 to {MAX_SEED} (default: 0)")
    parser.add_argument("--max-steps", type=int, default=300,
                        help=f"decision steps before the trial is truncated, 1 to {MAX_STEPS:,} (default: 300)")
    parser.add_argument("--plot", default="trial.png",
                        help="where to write the trajectory plot: .png, .pdf or .svg in an existing folder "
                             "(default: trial.png)")
    add_env_set_option(parser)
    parser.add_argument("--random-start", action="store_true",
                        help="start from a random free pose in the world's 'office' region")


REVISIT_RADIUS_M = 0.25  # one decision step
REVISIT_MIN_GAP = 3  # decisions: the steps just before are the same stretch of the route
REVISIT_ANGLE_DEG = 45.0  # two prototypes apart


def revisits(xy: np.ndarray, radius_m: float = REVISIT_RADIUS_M, min_gap: int = REVISIT_MIN_GAP,
             angle_deg: float = REVISIT_ANGLE_DEG) -> int:
    """Decisions taken within ``radius_m`` of an earlier decision of the same trial (at least
    ``min_gap`` decisions before) that moved more than ``angle_deg`` another way.

    ``xy`` is the (n + 1, 2) path: point t is where decision t was taken, t + 1 where it
    ended. The 40-vector does not depend on the robot's heading (the turret faces the goal),
    so at such a place one situation asks for two actions: a network that copies the first
    sends the robot back along it (docs/worlds.md, "Places passed twice").
    """
    pts = np.asarray(xy, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise ValueError(f"a path must have shape (n, 2), got {pts.shape}")
    p, move = pts[:-1], np.diff(pts, axis=0)
    heading = np.degrees(np.arctan2(move[:, 1], move[:, 0]))
    count = 0
    for t in range(min_gap, len(p)):
        earlier = slice(0, t - min_gap + 1)
        near = np.hypot(*(p[earlier] - p[t]).T) < radius_m
        turned = np.abs(wrap_deg(heading[earlier] - heading[t])) > angle_deg
        count += bool(np.any(near & turned))
    return count


# Overrides the reflexes: (decision index from 0, info before it) -> α in degrees, or None to
# take the reflexes' proposal.
Override = Callable[[int, dict[str, Any]], "float | None"]


def run_trial(env: Any, *, seed: int, max_steps: int, random_start: bool,
              override: Override | None = None,
              on_step: Callable[[dict[str, Any]], None] | None = None) -> dict[str, Any]:
    """Drive ``env`` with its own reflex proposals until the goal or ``max_steps``; return the record.

    ``override`` may replace some decisions (the route probe holds a deviation with it); those
    steps are marked ``"override"`` in ``behaviour_per_step``. ``ir_steps`` counts the decisions
    taken in a situation with any IR component below 1 (something within the IR's 0.6 m).
    ``on_step`` is called with each step's info.
    """
    obs, info = env.reset(seed=seed, options={"random_start": True} if random_start else None)
    xy = [(info["x"], info["y"])]
    behaviours: list[str] = []
    total = 0.0
    collisions = emergencies = steps = run = longest = ir_steps = 0
    reached = bool(info["reached"])
    while not reached and steps < max_steps:
        taken = None if override is None else override(steps, info)
        behaviours.append(info["reflex"] if taken is None else "override")
        ir_steps += bool(np.min(obs[IR_SLICE]) < 1.0)
        action = info["reflex_action"] if taken is None else float(taken) / 180.0
        obs, z, terminated, truncated, info = env.step([action])
        steps += 1
        total += z
        collisions += bool(info["collision"])
        emergencies += bool(info["emergency"])
        run = run + 1 if info["emergency"] else 0
        longest = max(longest, run)
        xy.append((info["x"], info["y"]))
        reached = bool(terminated)
        if on_step is not None:
            on_step(info)
    pts = np.asarray(xy)
    return {
        "reached": reached, "steps": steps, "total_reinforcement": total, "collisions": collisions,
        "emergencies": emergencies, "longest_emergency_run": longest, "ir_steps": ir_steps, "path_length": float(np.hypot(*np.diff(pts, axis=0).T).sum()) if steps else 0.0,
        "revisits": revisits(pts) if steps else 0,
        "behaviours": Counter(behaviours), "xy": pts, "behaviour_per_step": behaviours,
    }


def main(args: argparse.Namespace) -> int:
    from teseo_bullet import checks
    from teseo_bullet.world import load_world

    checks.seed("--seed", args.seed)
    checks.integer("--max-steps", args.max_steps, 1, checks.MAX_STEPS)
    checks.output_file("--plot", args.plot, checks.FIGURE_SUFFIXES)
    import matplotlib

    matplotlib.use("Agg")
    from teseo_bullet.envs.office import OfficeEnv
    from teseo_bullet.experiments.cli_run import env_config
    from teseo_bullet.plotting import Trajectory, plot_world

    config = env_config(args)
    world = load_world(args.world)
    if args.random_start:
        world.region(config.start_region)  # where random starts are drawn: the world must have it
    env = OfficeEnv(world=world, config=config)
    try:
        rec = run_trial(env, seed=args.seed, max_steps=args.max_steps, random_start=args.random_start)
        world = env.world
    finally:
        env.close()
    outcome = "reached the goal" if rec["reached"] else "did not reach the goal"
    print(f"world {world.name}: {outcome} in {rec['steps']} steps")
    print(f"total reinforcement {rec['total_reinforcement']:.2f}, collisions {rec['collisions']}, "
          f"emergencies {rec['emergencies']}, path length {rec['path_length']:.2f} m")
    print("behaviours: " + ", ".join(f"{b} {rec['behaviours'].get(b, 0)}" for b in BEHAVIOUR_MARKS))
    print(f"IR sees something at {rec['ir_steps']} decisions; {rec['revisits']} decisions revisit a place the "
          f"trial left another way (within {REVISIT_RADIUS_M} m, turned > {REVISIT_ANGLE_DEG:g}°)")
    # Point i of the path is where the behaviour of step i decided (the last point has none).
    per_step = np.array(rec["behaviour_per_step"] + [""])
    marks = {b: np.flatnonzero(per_step == b) for b in BEHAVIOUR_MARKS}
    traj = Trajectory(rec["xy"], label="reflex-only trial", marks=marks,
                      styles={"avoid_collision": {"color": "tab:red", "marker": "x", "s": 18, "label": "avoid collision"},
                              "move_to_goal": {"color": "tab:green", "marker": "o", "s": 10, "label": "move to goal"},
                              "track_boundary": {"color": "tab:blue", "marker": "s", "s": 10, "label": "track boundary"}})
    fig = plot_world(world, trajectories=[traj], title=f"{world.name}: reflexes alone, seed {args.seed}")
    fig.savefig(args.plot, dpi=120, bbox_inches="tight")
    print(f"wrote {args.plot}")
    return 0
