"""The probe grid: noiseless situations at free locations, for generalisation maps (SPEC §8, fig 10).

At every grid point of the world's ``probe`` region (the office and the first part of the
corridor) where the robot fits, the robot is placed with its turret facing the goal and
senses without noise; the 40-vector is stored so that any snapshot's situation-action map
can be computed later without PyBullet. One block of rows per distinct goal of the
experiment (goal_id 0 = the base world's goal, 1 = the second goal of goal-change).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import pyarrow as pa

from teseo_bullet.experiments.schema import PROBE_SCHEMA, SITUATION_COLUMNS
from teseo_bullet.experiments.writer import parquet_bytes

#: the region of a world file that the probe grid covers
PROBE_REGION = "probe"
#: the most probe locations per goal (each is sensed in the simulator: ≈ 1 ms apiece)
MAX_PROBE_POINTS = 20_000


@dataclass(frozen=True)
class ProbeResult:
    data: bytes  # probe.parquet
    rows: int


def grid_points(bounds: tuple[float, float, float, float], spacing: float) -> np.ndarray:
    """(N, 2) cell centres of a ``spacing`` grid over ``bounds`` (xmin, ymin, xmax, ymax), row-major in y."""
    xmin, ymin, xmax, ymax = bounds
    nx, ny = grid_size(bounds, spacing)
    xs = xmin + (np.arange(nx) + 0.5) * spacing
    ys = ymin + (np.arange(ny) + 0.5) * spacing
    gx, gy = np.meshgrid(xs, ys)
    return np.column_stack([gx.ravel(), gy.ravel()])


def grid_size(bounds: tuple[float, float, float, float], spacing: float) -> tuple[int, int]:
    """(nx, ny) of :func:`grid_points`."""
    xmin, ymin, xmax, ymax = bounds
    return (max(1, int(math.floor((xmax - xmin) / spacing + 1e-9))),
            max(1, int(math.floor((ymax - ymin) / spacing + 1e-9))))


def check_probe_regions(worlds: dict[str, Any], phase_worlds: list[str], spacing: float) -> None:
    """Raise WorldError, naming the file, unless every world whose goal the probe grid
    covers (as :func:`probe_goals` picks them) has a ``probe`` region of at most
    :data:`MAX_PROBE_POINTS` locations. ``worlds`` maps each key to its loaded World."""
    from teseo_bullet.errors import WorldError

    goals: list[tuple[float, float]] = []
    for key in dict.fromkeys(phase_worlds):
        w = worlds[key]
        if w.goal in goals:
            continue
        goals.append(w.goal)
        if PROBE_REGION not in w.regions:
            raise WorldError(f"{w.source}: regions.{PROBE_REGION}: missing; 'teseo-bullet run' senses its probe grid "
                             f"(the generalisation maps) in this region (regions: {', '.join(w.regions) or 'none'})")
        nx, ny = grid_size(w.regions[PROBE_REGION], spacing)
        if nx * ny > MAX_PROBE_POINTS:
            raise WorldError(f"{w.source}: regions.{PROBE_REGION}: {list(w.regions[PROBE_REGION])} makes {nx * ny:,} probe "
                             f"locations at {spacing:g} m (at most {MAX_PROBE_POINTS:,}); make the region smaller")


def probe_goals(world_texts: dict[str, dict[str, str]], phase_worlds: list[str]) -> list[tuple[str, tuple[float, float]]]:
    """(world key, goal) of every distinct goal, in order of first use by the phases."""
    from teseo_bullet.world import load_world_text

    out: list[tuple[str, tuple[float, float]]] = []
    for key in phase_worlds:
        w = load_world_text(world_texts[key]["text"], world_texts[key]["name"])
        if all(w.goal != g for _, g in out):
            out.append((key, w.goal))
    return out


def sense_situations(world: Any, points: np.ndarray, bearing: np.ndarray, env_config: Any) -> np.ndarray:
    """(N, 40) noiseless situations at ``points``, robot and turret facing ``bearing`` (rad)."""
    from teseo_bullet.sim import Pose, Simulation
    from teseo_bullet.task.situation import situation

    sim = Simulation(world, env_config.sim)
    try:
        out = np.empty((len(points), 40), np.float32)
        for i, ((x, y), b) in enumerate(zip(points, bearing)):
            sim.reset(Pose(float(x), float(y), float(b)), float(b))
            r = sim.sense(None)
            d = math.hypot(world.goal[0] - x, world.goal[1] - y)
            out[i] = situation(r.ir, r.sonar, d, env_config.situation)
        return out
    finally:
        sim.close()


def compute_probe(tree: Any, world_texts: dict[str, dict[str, str]]) -> ProbeResult:
    """Sense the probe grid for every goal of the experiment; return probe.parquet's bytes."""
    from teseo_bullet.world import load_world_text

    exp = tree.experiment
    phase_worlds = [p.world for p in exp.phases]
    blocks = []
    for goal_id, (key, goal) in enumerate(probe_goals(world_texts, list(dict.fromkeys(phase_worlds)))):
        world = load_world_text(world_texts[key]["text"], world_texts[key]["name"])
        points = grid_points(world.region(PROBE_REGION), exp.probe_spacing)
        pts = points[world.signed_distance(points, within=exp.probe_clearance) >= exp.probe_clearance]
        bearing = np.arctan2(goal[1] - pts[:, 1], goal[0] - pts[:, 0])
        xs = sense_situations(world, pts, bearing, tree.env)
        cols: dict[str, Any] = {
            "goal_id": pa.array(np.full(len(pts), goal_id, np.int8)),
            "x": pa.array(pts[:, 0].astype(np.float32)),
            "y": pa.array(pts[:, 1].astype(np.float32)),
            "goal_x": pa.array(np.full(len(pts), goal[0], np.float32)),
            "goal_y": pa.array(np.full(len(pts), goal[1], np.float32)),
            "goal_bearing": pa.array(bearing.astype(np.float32)),
        }
        xs = np.asarray(xs, np.float32)
        for k, name in enumerate(SITUATION_COLUMNS):
            cols[name] = pa.array(xs[:, k])
        blocks.append(pa.Table.from_pydict(cols, schema=PROBE_SCHEMA))
    table = pa.concat_tables(blocks)
    return ProbeResult(data=parquet_bytes(table, PROBE_SCHEMA, "probe"), rows=table.num_rows)
