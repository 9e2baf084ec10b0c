"""Decision steps per second of the simulation (sense + move, default settings, in the office).

Prints the rate, the rays cast per decision, the physics substeps per decision and the share
of a decision step's wall time spent inside PyBullet calls (every engine call is timed).
The robot is driven by a small seeded heuristic (steer towards the freest of the 16 sonar
directions, biased to the goal; turret on the goal), so the steps meet walls and furniture
the way a navigating robot does, emergencies included. Speed is never asserted by a test.
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import time

from teseo_bullet.world import WORLD_CHOICES

MAX_BENCH_STEPS = 1_000_000


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--world", default="office", help=f"{WORLD_CHOICES} (default: office)")
    parser.add_argument("--steps", type=int, default=600, help=f"decision steps to time, 10 to {MAX_BENCH_STEPS:,} (default: 600)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the heuristic and the sensor noise (0 to 2**63 - 1)")


def _heuristic_action(readings, pose, turret: float, goal: tuple[float, float], rng) -> tuple[float, float]:
    """(steer delta, turret delta): towards the freest sonar direction, biased to the goal."""
    import numpy as np

    goal_dir = math.atan2(goal[1] - pose.y, goal[0] - pose.x)
    dirs = turret + np.arange(16) * (math.pi / 8)
    off_goal = np.abs((dirs - goal_dir + math.pi) % (2 * math.pi) - math.pi)
    score = np.minimum(readings.sonar, 2.0) - 0.6 * off_goal / math.pi + 0.2 * rng.standard_normal(16)
    score[np.minimum(readings.ir, 0.6) < 0.3] -= 5.0  # something close that way
    k = int(np.argmax(score))
    steer = (dirs[k] - pose.heading + math.pi) % (2 * math.pi) - math.pi
    turn = (goal_dir - turret + math.pi) % (2 * math.pi) - math.pi
    return float(steer), float(turn)


def cpu_name() -> str:
    """The processor's model name (Linux), or what the platform module knows."""
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def pybullet_version() -> str:
    """The installed pybullet distribution's version."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("pybullet")
    except PackageNotFoundError:
        return "unknown"


def main(args: argparse.Namespace) -> int:
    import numpy as np

    from teseo_bullet import checks
    from teseo_bullet.sim.simulation import EngineTimer, Simulation
    from teseo_bullet.world import load_world

    checks.integer("--steps", args.steps, 10, MAX_BENCH_STEPS)
    checks.seed("--seed", args.seed)
    world = load_world(args.world)
    sim = Simulation(world)
    rng = np.random.default_rng(args.seed)
    timer = EngineTimer()
    sim._engine.instrument(timer)
    rays = 0
    timed_ray = sim._engine.rayTestBatch

    def counting(starts, ends, **kw):
        nonlocal rays
        rays += len(starts)
        return timed_ray(starts, ends, **kw)

    sim._engine.rayTestBatch = counting
    substeps = 0
    real_step = sim._step

    def counting_step(n: int) -> None:
        nonlocal substeps
        substeps += n
        real_step(n)

    sim._step = counting_step
    # Warm up (first calls allocate), then time.
    for _ in range(5):
        sim.sense(rng)
        sim.move(0.0, 0.0, 0.0)
    timer.clear()
    rays = substeps = 0
    emergencies = collisions = 0
    readings = sim.sense(rng)
    wall0, cpu0 = time.perf_counter(), time.process_time()
    for _ in range(args.steps):
        readings = sim.sense(rng)
        steer, turn = _heuristic_action(readings, sim.true_pose(), sim.turret_angle(), world.goal, rng)
        out = sim.move(steer, turn, 0.25)
        emergencies += out.emergency
        collisions += out.collision
    wall, cpu = time.perf_counter() - wall0, time.process_time() - cpu0
    n = args.steps
    print(f"teseo-bullet bench sim: world {world.name!r}, {n} decision steps (sense + move 0.25 m), default settings")
    print(f"  machine                     {cpu_name()}, {os.cpu_count()} logical CPUs, Python {platform.python_version()}, "
          f"pybullet {pybullet_version()}")
    print(f"  decision steps per second   {n / wall:8.1f}  (wall clock; {n / cpu:.1f} per second of this process's CPU time,"
          " which other load on the machine does not inflate)")
    print(f"  wall time per decision      {1e3 * wall / n:8.3f} ms")
    print(f"  share inside PyBullet calls {100 * timer.seconds / wall:8.1f} %  ({timer.calls / n:.1f} calls per decision)")
    print(f"  rays per decision           {rays / n:8.1f}  ({sim.rays_per_sense} per sense + emergency checks)")
    print(f"  substeps per decision       {substeps / n:8.1f}  at {sim.config.motion.physics_rate_hz:g} Hz")
    print(f"  emergencies / collisions    {emergencies / n:8.1%} / {collisions / n:.1%} of the steps")
    busiest = sorted(timer.by_name.items(), key=lambda kv: -kv[1][0])
    print("  engine time by call         " + ", ".join(
        f"{name} {1e6 * sec / n:.0f} us ({calls / n:.1f})" for name, (sec, calls) in busiest if calls))
    sim.close()
    return 0
