"""Small hand-built worlds for the simulation tests (no world file involved)."""

from __future__ import annotations

import math

from teseo_bullet.world import Obstacle, World

WALL_T = 0.1  # m, wall thickness
WALL_H = 1.2  # m


def wall(name: str, x0: float, y0: float, x1: float, y1: float, t: float = WALL_T, kind: str = "wall") -> Obstacle:
    """A wall whose centre line runs from (x0, y0) to (x1, y1)."""
    length = math.hypot(x1 - x0, y1 - y0)
    return Obstacle(name=name, kind=kind, shape="box", center=(0.5 * (x0 + x1), 0.5 * (y0 + y1)),
                    size=(length, t), height=WALL_H, yaw=math.atan2(y1 - y0, x1 - x0))


def room(width: float = 6.0, depth: float = 4.0, extra: tuple[Obstacle, ...] = (),
         start: tuple[float, float, float] | None = None) -> World:
    """A closed rectangular room, interior [0, width] x [0, depth]; wall inner faces at the bounds."""
    h = 0.5 * WALL_T
    obstacles = (
        wall("wall_south", -WALL_T, -h, width + WALL_T, -h),
        wall("wall_north", -WALL_T, depth + h, width + WALL_T, depth + h),
        wall("wall_west", -h, 0.0, -h, depth),
        wall("wall_east", width + h, 0.0, width + h, depth),
    ) + tuple(extra)
    return World(name="test_room", source="<tests>", sha256="0" * 64,
                 bounds=(-WALL_T, -WALL_T, width + WALL_T, depth + WALL_T), obstacles=obstacles,
                 start=start or (0.5 * width, 0.5 * depth, 0.0), goal=(width - 0.5, depth - 0.5),
                 goal_radius=0.25, regions={})
