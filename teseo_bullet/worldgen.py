"""Generated office worlds: a seeded family of offices like the paper's (issue #13, item 1).

``generate_toml(seed)`` writes a world file (the format of ``docs/worlds.md``) and
``generate_world(seed)`` loads it; ``load_world("gen:N")`` is the same world. Every world is
an office of random size with 0.1 m walls and a door with a thin frame, opening on a corridor
(goal near its far end) or on a second room (goal at a random point), with 3–8 pieces of
furniture: boxes, cylinders, L- and U-shaped groups, in about half of the worlds a dead-end
pocket facing the start on the straight line to the goal, gaps narrower than the robot, and
obstacles lower than the turret's sensors. The family and its parameters are documented in
``docs/worlds.md`` ("Generated worlds").

Determinism: one ``numpy.random.default_rng(seed)`` draws everything, in a fixed order, and
every coordinate is rounded to the millimetre, so the same seed (and configuration) gives
the same bytes on any machine.

Validity is guaranteed by construction plus rejection: each piece is drawn at most
``piece_attempts`` times, each world at most ``world_attempts`` times, and a world is kept
only when it loads, when the start reaches the goal on the planner's grid for a disc of the
robot's radius plus twice the safety distance, and when every free point of its regions is
reachable. If no draw passes, a fixed fallback world (tested valid) is returned.

Pure Python/numpy: no simulator import.
"""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from teseo_bullet.errors import ConfigError, WorldError
from teseo_bullet.world import ROBOT_RADIUS, Obstacle, World, load_world_text

#: the prefix of a generated world's spec in ``load_world`` (``gen:N``, N the seed)
SPEC_PREFIX = "gen:"

_FLUSH = 1e-3  # m: a piece this close to a wall (or closer) counts as standing against it
_COMPASS = ("east", "north", "west", "south")  # direction names at 0°, 90°, 180°, 270°


@dataclass(frozen=True)
class GeneratorConfig:
    """Parameters of the family of generated offices. Ranges are ``(low, high)``, drawn uniformly.

    Lengths in metres, probabilities in [0, 1]. The office is described with its door in
    the "door wall"; the generated world is then turned by a random multiple of 90° and
    mirrored at random, so the door may be in any wall.
    """

    office_length: tuple[float, float] = (4.0, 6.0)  # m, interior along the door wall (issue: ~4–6 m)
    office_depth: tuple[float, float] = (3.0, 5.0)  # m, interior across the door wall (issue: ~3–5 m)
    wall_thickness: float = 0.1  # m, every wall (issue: 0.1 m)
    door_clear: tuple[float, float] = (0.85, 1.1)  # m, free width between the two frame posts
    door_post: float = 0.05  # m, thickness of each frame post along the wall (issue: 5 cm)
    door_post_proud: float = 0.03  # m, how far the posts stand out of each wall face (office.toml)
    room2_probability: float = 0.3  # the door opens on a second room instead of a corridor
    corridor_width: tuple[float, float] = (1.5, 2.2)  # m (issue: 1.5–2.2 m; the paper's is 1.8 m)
    corridor_length: tuple[float, float] = (5.0, 10.0)  # m (issue: 5–10 m)
    room2_length: tuple[float, float] = (4.0, 7.0)  # m, second room along the door wall
    room2_depth: tuple[float, float] = (3.0, 5.0)  # m, second room across the door wall
    goal_end_margin: float = 0.5  # m, the corridor goal lies this far before the corridor's far end
    min_goal_distance: float = 6.0  # m, straight-line start-goal distance (so every path is at least this long)
    pieces: tuple[int, int] = (3, 8)  # pieces of furniture in the office (a group counts as one)
    pocket_probability: float = 0.5  # a U-shaped dead-end pocket on the straight line to the goal
    narrow_gap: tuple[float, float] = (0.4, 0.7)  # m, gaps made on purpose: traps for a boundary follower
    narrow_gap_probability: float = 0.85  # a world gets 1–2 pieces placed at a narrow gap
    min_gap: float = 0.4  # m, pieces are flush with a wall or at least this far from walls and each other
    low_obstacle_probability: float = 0.8  # a world gets 1–2 obstacles lower than the turret's sensors
    low_height: tuple[float, float] = (0.3, 0.6)  # m, below the IR ring (0.67 m): felt only by the bumpers
    start_clearance: float = 0.3  # m, free space round the robot's disc at the start
    robot_radius: float = ROBOT_RADIUS  # m, the Nomad 200 (docs/robot.md)
    safety_distance: float = 0.15  # m, one route must be as wide as the robot plus this on each side (SPEC §3)
    planner_cell: float = 0.1  # m, the planner grid used for the route and reachability checks
    piece_attempts: int = 60  # draws of one piece before it is dropped
    world_attempts: int = 40  # draws of a whole world before the fallback world is used

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if isinstance(value, tuple):
                _check_range(f.name, value, integer=f.name == "pieces")
            elif f.name.endswith("probability"):
                _check_number(f.name, value, 0.0, 1.0)
            elif f.name.endswith("attempts"):
                if not (isinstance(value, int) and not isinstance(value, bool) and value >= 1):
                    raise ConfigError(f"GeneratorConfig.{f.name}: expected an integer >= 1, got {value!r}")
            else:
                _check_number(f.name, value, 0.0, math.inf, open_low=f.name not in ("door_post_proud",))
        if self.pieces[0] < 1:
            raise ConfigError(f"GeneratorConfig.pieces: expected at least 1 piece, got {list(self.pieces)}")
        opening = self.door_clear[1] + 2 * self.door_post
        if self.office_length[0] < opening + 0.4:
            raise ConfigError(f"GeneratorConfig.office_length: {self.office_length[0]} m cannot hold a "
                              f"{opening:.2f} m door opening with 0.2 m either side")
        if self.door_clear[0] < 2 * self.route_radius:
            raise ConfigError(f"GeneratorConfig.door_clear: {self.door_clear[0]} m is narrower than the route's "
                              f"{2 * self.route_radius:.2f} m (the robot plus safety_distance on each side)")

    @property
    def route_radius(self) -> float:
        """Radius (m) of the disc that must find a route from the start to the goal: the
        route is as wide as the robot plus the safety distance on both sides."""
        return self.robot_radius + self.safety_distance


def _check_number(name: str, value: object, low: float, high: float, *, open_low: bool = False) -> None:
    ok = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value) \
        and (value > low if open_low else value >= low) and value <= high
    if not ok:
        bound = f"> {low:g}" if open_low else f"in [{low:g}, {high:g}]" if math.isfinite(high) else f">= {low:g}"
        raise ConfigError(f"GeneratorConfig.{name}: expected a finite number {bound}, got {value!r}")


def _check_range(name: str, value: tuple, *, integer: bool) -> None:
    kind = int if integer else (int, float)
    ok = len(value) == 2 and all(isinstance(v, kind) and not isinstance(v, bool) and math.isfinite(v) and v > 0
                                 for v in value) and value[0] <= value[1]
    if not ok:
        what = "integers" if integer else "positive numbers"
        raise ConfigError(f"GeneratorConfig.{name}: expected (low, high) {what} with low <= high, got {value!r}")


# -- the pieces: parts in the canonical frame ---------------------------------------------------
#
# Canonical frame: office interior x in [0, A], y in [0, B]; the door in the north wall; the
# corridor (or second room) north of it; the goal east of the door. The final world is this
# frame mirrored (x -> -x) or not, turned by k x 90°, and shifted so the office starts at (0, 0).

def _mm(v: float) -> float:
    return round(float(v), 3) + 0.0  # + 0.0 turns -0.0 into 0.0


def _even(v: float) -> float:
    """A length or a wall's corner rounded to 2 mm: a box between two such corners, or of such a
    size round a millimetre centre, then has its centre and its edges on whole millimetres."""
    return _mm(2 * round(float(v) * 500.0) / 1000.0)


def _box(name: str, kind: str, cx: float, cy: float, sx: float, sy: float, height: float | None = None,
         yaw_deg: float = 0.0) -> Obstacle:
    return Obstacle(name=name, kind=kind, shape="box", center=(_mm(cx), _mm(cy)), size=(_even(sx), _even(sy)),
                    height=_mm(height) if height is not None else 0.0, yaw=math.radians(round(yaw_deg, 1)))


def _cyl(name: str, kind: str, cx: float, cy: float, d: float, height: float | None = None) -> Obstacle:
    d = _even(d)
    return Obstacle(name=name, kind=kind, shape="cylinder", center=(_mm(cx), _mm(cy)), size=(d, d),
                    height=_mm(height) if height is not None else 0.0, yaw=0.0)
    # height 0.0 means "the kind's default" (written without a height key)


def _rect_box(name: str, kind: str, x0: float, y0: float, x1: float, y1: float) -> Obstacle:
    """An axis-aligned box from its corners (walls, solid fill), rounded to 2 mm."""
    x0, y0, x1, y1 = _even(x0), _even(y0), _even(x1), _even(y1)
    return _box(name, kind, 0.5 * (x0 + x1), 0.5 * (y0 + y1), x1 - x0, y1 - y0)


def _bbox(ob: Obstacle) -> tuple[float, float, float, float]:
    if ob.shape == "cylinder":
        r = 0.5 * ob.size[0]
        return (ob.center[0] - r, ob.center[1] - r, ob.center[0] + r, ob.center[1] + r)
    fp = ob.footprint()
    return (float(fp[:, 0].min()), float(fp[:, 1].min()), float(fp[:, 0].max()), float(fp[:, 1].max()))


def _group_bbox(parts: list[Obstacle]) -> tuple[float, float, float, float]:
    boxes = np.array([_bbox(p) for p in parts])
    return (boxes[:, 0].min(), boxes[:, 1].min(), boxes[:, 2].max(), boxes[:, 3].max())


def _moved(parts: list[Obstacle], dx: float, dy: float) -> list[Obstacle]:
    return [dataclasses.replace(p, center=(_mm(p.center[0] + dx), _mm(p.center[1] + dy))) for p in parts]


def _overlap_sat(a: Obstacle, b: Obstacle) -> bool:
    """Whether two boxes overlap (separating-axis test on their four edge normals)."""
    pa, pb = a.footprint(), b.footprint()
    for poly in (pa, pb):
        for i in range(4):
            edge = poly[(i + 1) % 4] - poly[i]
            axis = np.array([-edge[1], edge[0]])
            qa, qb = pa @ axis, pb @ axis
            if qa.max() <= qb.min() or qb.max() <= qa.min():
                return False
    return True


def obstacle_gap(a: Obstacle, b: Obstacle) -> float:
    """The free distance (m) between two obstacles' footprints; <= 0 when they touch or overlap.

    Exact for boxes (at any yaw) and circles. An overlap of two boxes gives a negative
    value (its depth only where a vertex lies inside the other box, else -1).
    """
    if a.shape == "cylinder" and b.shape == "cylinder":
        return math.dist(a.center, b.center) - 0.5 * (a.size[0] + b.size[0])
    if a.shape == "cylinder" or b.shape == "cylinder":
        box, cyl = (b, a) if a.shape == "cylinder" else (a, b)
        return float(box.signed_distance(np.array([cyl.center]))[0]) - 0.5 * cyl.size[0]
    # two convex polygons that do not overlap are closest at a vertex of one of them
    d = min(float(a.signed_distance(b.footprint()).min()), float(b.signed_distance(a.footprint()).min()))
    if d > 0 and _overlap_sat(a, b):
        return -1.0
    return d


def piece_of(name: str) -> str:
    """The piece an obstacle of a generated world belongs to: ``"p3"`` for ``"p3_pocket_back"``;
    ``""`` for walls, door posts and solid fill."""
    head = name.split("_", 1)[0]
    return head if len(head) > 1 and head[0] == "p" and head[1:].isdecimal() else ""


def narrow_gaps(world: World, gap_range: tuple[float, float] = GeneratorConfig.narrow_gap) -> list[tuple[str, str, float]]:
    """(name, name, gap) of every pair of obstacles, one of them furniture or a box of a piece,
    whose free distance lies in ``gap_range`` (the traps for a naive boundary follower)."""
    lo, hi = gap_range
    obs = world.obstacles
    out = []
    for i, a in enumerate(obs):
        pa = piece_of(a.name)
        for b in obs[i + 1:]:
            pb = piece_of(b.name)
            if not (pa or pb) or pa == pb:
                continue  # wall against wall, or two parts of one group
            g = obstacle_gap(a, b)
            if lo <= g <= hi:
                out.append((a.name, b.name, round(g, 3)))
    return out


# -- drawing one world --------------------------------------------------------------------------

@dataclass
class _Layout:
    """One drawn world in the canonical frame, before it is turned and written."""

    A: float
    B: float
    obstacles: list[Obstacle]
    start: tuple[float, float, float]  # x, y, heading_deg
    goal: tuple[float, float]
    regions: dict[str, tuple[float, float, float, float]]
    beyond: str  # "corridor" | "room2"
    beyond_size: tuple[float, float]  # along the door wall, across it (m)
    pieces: int = 0
    low: int = 0
    pocket: bool = False
    mirror: bool = False
    turns: int = 0  # k x 90° counter-clockwise
    extra: dict[str, int] = field(default_factory=dict)


def _uniform(rng: np.random.Generator, r: tuple[float, float]) -> float:
    return float(rng.uniform(r[0], r[1]))


def _draw_layout(rng: np.random.Generator, cfg: GeneratorConfig) -> _Layout | None:
    """Draw one world (canonical frame), or None when a stage could not be satisfied."""
    t = cfg.wall_thickness
    A = _even(_uniform(rng, cfg.office_length))
    B = _even(_uniform(rng, cfg.office_depth))
    clear = _even(_uniform(rng, cfg.door_clear))
    opening = _even(clear + 2 * cfg.door_post)
    d0 = _even(rng.uniform(0.2, A - opening - 0.2))
    d1 = _even(d0 + opening)
    r0 = cfg.robot_radius + cfg.start_clearance
    # the start: in the office's half away from the door wall and from the goal's side (west)
    sx = _mm(rng.uniform(r0, max(r0, 0.5 * A)))
    sy = _mm(rng.uniform(r0, max(r0, 0.5 * B)))
    heading = round(float(rng.uniform(-180.0, 180.0)), 1)
    y_in = _even(B + t)  # the inner face of the far side's south wall (= the office's north wall)
    want = cfg.min_goal_distance + 0.01  # a centimetre of slack over the rounding
    if rng.random() < cfg.room2_probability:
        beyond = "room2"
        length = _even(_uniform(rng, cfg.room2_length))
        depth = _even(_uniform(rng, cfg.room2_depth))
        off = _even(rng.uniform(0.3, max(0.3, length - opening - 0.3)))
        x0, x1 = _even(d0 - off), _even(d0 - off + length)
        y1 = _even(y_in + depth)
        m = 0.6  # the goal keeps this far from the room's walls
        for _ in range(100):
            goal = (_mm(rng.uniform(x0 + m, x1 - m)), _mm(rng.uniform(y_in + m, y1 - m)))
            if math.dist(goal, (sx, sy)) >= want:
                break
        else:
            return None
    else:
        beyond = "corridor"
        depth = _even(_uniform(rng, cfg.corridor_width))
        length = _uniform(rng, cfg.corridor_length)
        gy = y_in + 0.5 * depth
        gx_min = sx + math.sqrt(max(0.0, want ** 2 - (gy - sy) ** 2))
        lo = 0.3  # the corridor runs on at least this far west of the door
        # with the goal at the east end, the door must sit in the western half of the corridor
        # and far enough west that the goal is `want` from the start
        hi = min(0.5 * (length - opening), d0 + length - cfg.goal_end_margin - gx_min)
        if hi < lo:
            length = min(cfg.corridor_length[1], max(length, gx_min - d0 + cfg.goal_end_margin + lo))
            hi = min(0.5 * (length - opening), d0 + length - cfg.goal_end_margin - gx_min)
            if hi < lo:
                return None
        length = _even(length)
        off = _even(rng.uniform(lo, hi))
        x0, x1 = _even(d0 - off), _even(d0 - off + length)
        y1 = _even(y_in + depth)
        goal = (_mm(x1 - cfg.goal_end_margin), _mm(gy))
        if math.dist(goal, (sx, sy)) < cfg.min_goal_distance:
            return None

    # walls, door posts, solid fill: the bounds are the box round the office and the far side;
    # the ground of the bounds outside both is filled solid, so all free ground is reachable
    xmin, xmax = _even(min(-t, x0 - t)), _even(max(A + t, x1 + t))
    ymin, ymax = _even(-t), _even(y1 + t)
    obs = [
        _rect_box("office_wall_south", "wall", -t, -t, A + t, 0.0),
        _rect_box("office_wall_west", "wall", -t, 0.0, 0.0, B),
        _rect_box("office_wall_east", "wall", A, 0.0, A + t, B),
        _rect_box("door_wall_west", "wall", xmin, B, d0, y_in),  # the wall shared by both sides
        _rect_box("door_wall_east", "wall", d1, B, xmax, y_in),
        _box("door_frame_west", "door_frame", d0 + 0.5 * cfg.door_post, B + 0.5 * t, cfg.door_post,
             t + 2 * cfg.door_post_proud),
        _box("door_frame_east", "door_frame", d1 - 0.5 * cfg.door_post, B + 0.5 * t, cfg.door_post,
             t + 2 * cfg.door_post_proud),
        _rect_box(f"{beyond}_wall_north", "wall", x0 - t, y1, x1 + t, ymax),
        _rect_box(f"{beyond}_wall_west", "wall", x0 - t, y_in, x0, y1),
        _rect_box(f"{beyond}_wall_east", "wall", x1, y_in, x1 + t, y1),
    ]
    fills = [(xmin, ymin, -t, B), (A + t, ymin, xmax, B), (xmin, y_in, x0 - t, ymax), (x1 + t, y_in, xmax, ymax)]
    for i, (fx0, fy0, fx1, fy1) in enumerate(fills):
        if fx1 - fx0 > 1e-6:
            obs.append(_rect_box(f"solid_{i + 1}", "wall", fx0, fy0, fx1, fy1))

    regions = {"office": (0.0, 0.0, A, B), beyond: (x0, y_in, x1, y1),
               "probe": (_mm(min(0.0, x0)), 0.0, _mm(max(A, x1)), y1)}
    lay = _Layout(A=A, B=B, obstacles=obs, start=(sx, sy, heading), goal=goal, regions=regions,
                  beyond=beyond, beyond_size=(_mm(x1 - x0), depth))
    _furnish(rng, cfg, lay, door=(d0, d1))
    if lay.pieces < cfg.pieces[0]:
        return None
    lay.mirror = bool(rng.random() < 0.5)
    lay.turns = int(rng.integers(0, 4))
    return lay


# -- furniture ------------------------------------------------------------------------------------

# what each kind of piece is: (maker, placement modes with their weights)
_Maker = Callable[[np.random.Generator, str], list[Obstacle]]


def _desk(rng: np.random.Generator, p: str) -> list[Obstacle]:
    return [_box(f"{p}_desk", "furniture", 0, 0, rng.uniform(1.2, 1.8), rng.uniform(0.6, 0.8), 0.8)]


def _cabinet(rng: np.random.Generator, p: str) -> list[Obstacle]:
    return [_box(f"{p}_cabinet", "furniture", 0, 0, rng.uniform(0.8, 1.4), rng.uniform(0.4, 0.6), rng.uniform(1.0, 1.6))]


def _shelves(rng: np.random.Generator, p: str) -> list[Obstacle]:
    return [_box(f"{p}_shelves", "furniture", 0, 0, rng.uniform(1.0, 2.2), rng.uniform(0.3, 0.4), 1.8)]


def _table(rng: np.random.Generator, p: str) -> list[Obstacle]:
    return [_cyl(f"{p}_table", "furniture", 0, 0, rng.uniform(0.6, 1.0), 0.8)]


def _planter(rng: np.random.Generator, p: str) -> list[Obstacle]:
    return [_cyl(f"{p}_planter", "furniture", 0, 0, rng.uniform(0.3, 0.45), rng.uniform(0.8, 1.0))]


def _l_desk(rng: np.random.Generator, p: str) -> list[Obstacle]:
    """A desk with a return at one end: an L of two boxes, turned and mirrored at random."""
    length, width = rng.uniform(1.2, 1.6), rng.uniform(0.6, 0.75)
    ret_w, ret_l = rng.uniform(0.5, 0.6), rng.uniform(0.8, 1.2)
    desk = _box(f"{p}_l_desk", "furniture", 0.0, 0.0, length, width, 0.8)
    # the return hangs from the desk's east end, southwards
    ret = _box(f"{p}_l_return", "furniture", 0.5 * length - 0.5 * ret_w, -0.5 * width - 0.5 * ret_l, ret_w, ret_l, 0.8)
    return _turned([desk, ret], int(rng.integers(0, 4)), bool(rng.random() < 0.5))


def _stool(rng: np.random.Generator, p: str, cfg: GeneratorConfig) -> list[Obstacle]:
    return [_cyl(f"{p}_stool", "furniture", 0, 0, rng.uniform(0.35, 0.45), _uniform(rng, cfg.low_height))]


def _low_table(rng: np.random.Generator, p: str, cfg: GeneratorConfig) -> list[Obstacle]:
    h = min(cfg.low_height[1], max(cfg.low_height[0], rng.uniform(0.4, 0.5)))
    return [_box(f"{p}_low_table", "furniture", 0, 0, rng.uniform(0.6, 1.0), rng.uniform(0.4, 0.6), h)]


def _crate(rng: np.random.Generator, p: str, cfg: GeneratorConfig) -> list[Obstacle]:
    return [_box(f"{p}_crate", "box", 0, 0, rng.uniform(0.4, 0.6), rng.uniform(0.4, 0.6), _uniform(rng, cfg.low_height))]


# (maker, weight, {mode: weight}); modes: "wall" flush against a wall, "free" anywhere
_PIECES: tuple[tuple[_Maker, float, dict[str, float]], ...] = (
    (_desk, 3.0, {"wall": 0.5, "free": 0.5}),
    (_cabinet, 2.0, {"wall": 0.8, "free": 0.2}),
    (_shelves, 2.0, {"wall": 1.0}),
    (_table, 1.5, {"free": 1.0}),
    (_planter, 1.0, {"wall": 0.3, "free": 0.7}),
    (_l_desk, 1.5, {"wall": 0.6, "free": 0.4}),
)
_NARROW = (_desk, _cabinet, _shelves)  # the pieces set at a narrow gap on purpose
_LOW = (_stool, _low_table, _crate)


def _turned(parts: list[Obstacle], turns: int, mirror: bool) -> list[Obstacle]:
    """Parts mirrored (x -> -x) then turned by ``turns`` x 90° about the origin (exact)."""
    return [_transform(p, turns, mirror) for p in parts]


def _transform(ob: Obstacle, turns: int, mirror: bool) -> Obstacle:
    x, y = ob.center
    yaw = math.degrees(ob.yaw)
    if mirror:
        x, yaw = -x, -yaw
    for _ in range(turns % 4):
        x, y = -y, x
    yaw_deg = yaw + 90.0 * (turns % 4)
    size = ob.size
    # keep box yaws in [-45°, 45°): a quarter turn is a swap of the sides
    yaw_deg = (yaw_deg + 45.0) % 180.0 - 45.0
    if yaw_deg >= 45.0:
        yaw_deg -= 90.0
        size = (size[1], size[0])
    return dataclasses.replace(ob, center=(_mm(x), _mm(y)), size=(_mm(size[0]), _mm(size[1])),
                               yaw=math.radians(round(yaw_deg, 1)) if ob.shape == "box" else 0.0)


def _furnish(rng: np.random.Generator, cfg: GeneratorConfig, lay: _Layout, door: tuple[float, float]) -> None:
    """Place the office's pieces (rejection sampling, at most ``piece_attempts`` draws each)."""
    A, B = lay.A, lay.B
    d0, d1 = door
    zones = [_rect_box("zone_door", "wall", max(0.0, d0 - 0.3), B - 1.0, min(A, d1 + 0.3), B)]
    placed: list[list[Obstacle]] = []
    n = int(rng.integers(cfg.pieces[0], cfg.pieces[1] + 1))
    n_low = int(rng.integers(1, 3)) if rng.random() < cfg.low_obstacle_probability else 0
    n_low = min(n_low, n - 1)
    pocket = rng.random() < cfg.pocket_probability
    n_narrow = int(rng.integers(1, 3)) if rng.random() < cfg.narrow_gap_probability else 0
    # n pieces; when they are few, the pocket comes first, then the low ones, then the narrow gaps
    special = ((["pocket"] if pocket else []) + ["low"] * n_low + ["narrow"] * n_narrow)[:n]
    # placed in this order: the low obstacles last, in the space the others left
    plan = [k for k in special if k != "low"] + ["ordinary"] * (n - len(special)) + [k for k in special if k == "low"]
    start = np.array([lay.start[:2]])
    r_start = cfg.robot_radius + cfg.start_clearance
    for what in plan:
        p = f"p{len(placed) + 1}"
        for _ in range(cfg.piece_attempts):
            if what == "pocket":
                parts, zone = _pocket(rng, cfg, p, lay)
            else:
                parts, zone = _ordinary(rng, cfg, p, what, lay, placed), None
            if parts and _fits(parts, placed, zones, start, r_start, A, B, cfg):
                placed.append(parts)
                if zone is not None:
                    zones.append(zone)
                if what == "pocket":
                    lay.pocket = True
                if what == "low":
                    lay.low += 1
                break
    lay.pieces = len(placed)
    for parts in placed:
        lay.obstacles.extend(parts)


def _ordinary(rng: np.random.Generator, cfg: GeneratorConfig, p: str, what: str, lay: _Layout,
              placed: list[list[Obstacle]]) -> list[Obstacle]:
    """One piece, drawn and placed: ``what`` is "ordinary", "narrow" or "low"."""
    A, B = lay.A, lay.B
    if what == "low":
        parts = _LOW[int(rng.integers(0, len(_LOW)))](rng, p, cfg)
        mode = "wall" if parts[0].kind == "box" and rng.random() < 0.3 else "free"
    elif what == "narrow":
        parts = _NARROW[int(rng.integers(0, len(_NARROW)))](rng, p)
        mode = "beside" if placed and rng.random() < 0.5 else "slot"
    else:
        weights = np.array([w for _, w, _ in _PIECES])
        maker, _, modes = _PIECES[int(rng.choice(len(_PIECES), p=weights / weights.sum()))]
        parts = maker(rng, p)
        names = list(modes)
        mode = names[int(rng.choice(len(names), p=np.array([modes[m] for m in names]) / sum(modes.values())))]
    if mode == "free":
        if len(parts) == 1 and parts[0].shape == "box" and rng.random() < 0.35:
            parts = [dataclasses.replace(parts[0], yaw=math.radians(round(float(rng.uniform(-40.0, 40.0)), 1)))]
        elif len(parts) == 1 and parts[0].shape == "box" and rng.random() < 0.5:
            parts = _turned(parts, 1, False)
        x0, y0, x1, y1 = _group_bbox(parts)
        if x1 - x0 > A or y1 - y0 > B:
            return []
        return _moved(parts, rng.uniform(-x0, A - x1), rng.uniform(-y0, B - y1))
    if mode == "beside":
        return _beside(rng, cfg, parts, placed[int(rng.integers(0, len(placed)))], A, B)
    # "wall" / "slot": long side along a wall, flush or at a narrow gap from it
    gap = _draw_narrow_gap(rng, cfg) if mode == "slot" else 0.0
    return _against_wall(rng, parts, int(rng.integers(0, 4)), gap, A, B)


def _against_wall(rng: np.random.Generator, parts: list[Obstacle], wall: int, gap: float, A: float,
                  B: float) -> list[Obstacle]:
    """Parts set against wall 0 south, 1 west, 2 east, 3 north, ``gap`` m from its face."""
    x0, y0, x1, y1 = _group_bbox(parts)
    along_x = wall in (0, 3)
    if len(parts) == 1 and parts[0].shape == "box" and (parts[0].size[0] >= parts[0].size[1]) != along_x:
        parts = _turned(parts, 1, False)  # the long side along the wall
        x0, y0, x1, y1 = _group_bbox(parts)
    w, h = x1 - x0, y1 - y0
    if w > A or h > B:
        return []
    if along_x:
        cx = rng.uniform(0.0, A - w) - x0
        cy = (gap - y0) if wall == 0 else (B - gap - y1)
    else:
        cy = rng.uniform(0.0, B - h) - y0
        cx = (gap - x0) if wall == 1 else (A - gap - x1)
    return _moved(parts, cx, cy)


def _beside(rng: np.random.Generator, cfg: GeneratorConfig, parts: list[Obstacle], other: list[Obstacle],
            A: float, B: float) -> list[Obstacle]:
    """Parts set beside another piece's bounding box, a narrow gap from one of its sides."""
    ox0, oy0, ox1, oy1 = _group_bbox(other)
    x0, y0, x1, y1 = _group_bbox(parts)
    w, h = x1 - x0, y1 - y0
    gap = _draw_narrow_gap(rng, cfg)
    side = int(rng.integers(0, 4))
    if side in (0, 1):  # south / north of the other piece: overlapping it in x
        cx = rng.uniform(ox0 - 0.5 * w, ox1 - 0.5 * w) - x0
        cy = (oy0 - gap - y1) if side == 0 else (oy1 + gap - y0)
    else:  # west / east
        cy = rng.uniform(oy0 - 0.5 * h, oy1 - 0.5 * h) - y0
        cx = (ox0 - gap - x1) if side == 2 else (ox1 + gap - x0)
    return _moved(parts, cx, cy)


def _pocket(rng: np.random.Generator, cfg: GeneratorConfig, p: str,
            lay: _Layout) -> tuple[list[Obstacle], Obstacle | None]:
    """A U of three boxes whose mouth faces the start, on the straight line from the start to
    the goal: heading straight for the goal leads into a dead end (the paper's first trial).

    Returns the parts and a keep-out zone over the pocket's inside and mouth.
    """
    sx, sy, _ = lay.start
    gx, gy = lay.goal
    theta = math.atan2(gy - sy, gx - sx)
    axis = int(round(theta / (0.5 * math.pi))) % 4  # the U's depth axis: nearest of E, N, W, S
    ux, uy = [(1, 0), (0, 1), (-1, 0), (0, -1)][axis]
    vx, vy = -uy, ux
    w_in, d_in = rng.uniform(1.0, 1.4), rng.uniform(0.8, 1.3)
    arm, back = rng.uniform(0.35, 0.5), rng.uniform(0.5, 0.7)
    m = rng.uniform(0.9, 2.5)  # distance from the start to the mouth's centre along the line
    jitter = rng.uniform(-0.15, 0.15)
    mx = sx + m * math.cos(theta) + jitter * vx
    my = sy + m * math.sin(theta) + jitter * vy

    def rect(name: str, u0: float, u1: float, v0: float, v1: float, h: float | None) -> Obstacle:
        # a rectangle given in the pocket's (u along its depth, v across) frame
        xs = [mx + u * ux + v * vx for u in (u0, u1) for v in (v0, v1)]
        ys = [my + u * uy + v * vy for u in (u0, u1) for v in (v0, v1)]
        ob = _rect_box(name, "furniture", min(xs), min(ys), max(xs), max(ys))
        return dataclasses.replace(ob, height=_mm(h)) if h is not None else ob

    half = 0.5 * w_in
    h_arm = rng.uniform(1.0, 1.4)
    parts = [rect(f"{p}_pocket_back", d_in, d_in + back, -half - arm, half + arm, 0.8),
             rect(f"{p}_pocket_arm_a", 0.0, d_in, -half - arm, -half, h_arm),
             rect(f"{p}_pocket_arm_b", 0.0, d_in, half, half + arm, h_arm)]
    zone = rect("zone_pocket", -0.6, d_in, -half, half, None)
    return parts, zone


def _fits(parts: list[Obstacle], placed: list[list[Obstacle]], zones: list[Obstacle], start: np.ndarray,
          r_start: float, A: float, B: float, cfg: GeneratorConfig) -> bool:
    """Whether a candidate piece keeps every rule of the family (see the module docstring)."""
    for ob in parts:
        x0, y0, x1, y1 = _bbox(ob)
        if x0 < -_FLUSH or y0 < -_FLUSH or x1 > A + _FLUSH or y1 > B + _FLUSH:
            return False
        if ob.shape == "box" and ob.yaw != 0.0:
            fp = ob.footprint()
            faces = (fp[:, 0].min(), fp[:, 1].min(), A - fp[:, 0].max(), B - fp[:, 1].max())
        else:
            faces = (x0, y0, A - x1, B - y1)
        if not all(f <= _FLUSH or _gap_allowed(f, cfg) for f in faces):
            return False  # flush against a wall, or a real gap
        if float(ob.signed_distance(start)[0]) < r_start:
            return False
        if any(obstacle_gap(ob, z) <= 0.0 for z in zones):
            return False
        for other in placed:
            if not all(_gap_allowed(obstacle_gap(ob, q), cfg) for q in other):
                return False
    return True


def _gap_band(cfg: GeneratorConfig) -> tuple[float, float]:
    """The gaps (m) the family leaves out: wide enough for the robot's disc, but so little wider
    that the planner's grid (step ``planner_cell``) may hold no free cell in them. Such a slot
    would be reachable ground that the reachability check cannot see."""
    return (2.0 * cfg.robot_radius, 2.0 * cfg.robot_radius + cfg.planner_cell + 0.01)


def _gap_allowed(g: float, cfg: GeneratorConfig) -> bool:
    lo, hi = _gap_band(cfg)
    return g >= cfg.min_gap and not lo <= g < hi


def _draw_narrow_gap(rng: np.random.Generator, cfg: GeneratorConfig) -> float:
    """A gap uniform over ``narrow_gap`` without the band of :func:`_gap_band`."""
    lo, hi = cfg.narrow_gap
    b0, b1 = _gap_band(cfg)
    pieces = [(lo, min(hi, b0)), (max(lo, b1), hi)]
    pieces = [(a, b) for a, b in pieces if b > a]
    if not pieces:
        return lo
    widths = np.array([b - a for a, b in pieces])
    a, b = pieces[int(rng.choice(len(pieces), p=widths / widths.sum()))]
    # stay a millimetre inside: the piece's position is rounded to the millimetre
    return float(rng.uniform(a + 0.001, b - 0.001))


# -- checking, writing ------------------------------------------------------------------------

def _final(lay: _Layout) -> _Layout:
    """The layout mirrored, turned and shifted so that the office's interior starts at (0, 0)."""
    k, mir = lay.turns, lay.mirror

    def pt(x: float, y: float) -> tuple[float, float]:
        if mir:
            x = -x
        for _ in range(k):
            x, y = -y, x
        return x, y

    def rect(r: tuple[float, float, float, float]) -> tuple[float, float, float, float]:
        (ax, ay), (bx, by) = pt(r[0], r[1]), pt(r[2], r[3])
        return (min(ax, bx), min(ay, by), max(ax, bx), max(ay, by))

    ox, oy, _, _ = rect(lay.regions["office"])

    def shift(r: tuple[float, ...]) -> tuple[float, ...]:
        return tuple(_mm(v - (ox if i % 2 == 0 else oy)) for i, v in enumerate(r))

    compass = {name: _direction(lay, 90.0 * i) for i, name in enumerate(_COMPASS)}
    obstacles = []
    for ob in lay.obstacles:
        t = _transform(ob, k, mir)
        name = "_".join(compass.get(w, w) for w in ob.name.split("_"))  # wall names by the final compass
        obstacles.append(dataclasses.replace(t, name=name, center=shift(t.center)))
    sx, sy = shift(pt(*lay.start[:2]))
    heading = (180.0 - lay.start[2]) if mir else lay.start[2]
    heading = round((heading + 90.0 * k + 180.0) % 360.0 - 180.0, 1) + 0.0
    goal = shift(pt(*lay.goal))
    regions = {name: shift(rect(r)) for name, r in lay.regions.items()}
    return dataclasses.replace(lay, obstacles=obstacles, start=(sx, sy, heading), goal=goal, regions=regions)


def _direction(lay: _Layout, angle_deg: float) -> str:
    """Compass name of a canonical direction after the layout's mirror and turns."""
    a = (180.0 - angle_deg) if lay.mirror else angle_deg
    return _COMPASS[int(round((a + 90.0 * lay.turns) / 90.0)) % 4]


def _describe(lay: _Layout, world_gaps: int) -> str:
    door = _direction(lay, 90.0)
    along, across = lay.beyond_size
    if lay.beyond == "corridor":
        far = f"a {across:.1f} m wide, {along:.1f} m long corridor (goal near its {_direction(lay, 0.0)} end)"
    else:
        far = f"a second {along:.1f} x {across:.1f} m room (goal inside it)"
    low = f", {lay.low} of them lower than the sensors" if lay.low else ""
    pocket = "a dead-end pocket facing the start" if lay.pocket else "no dead-end pocket"
    gaps = f"{world_gaps} narrow gap{'s' if world_gaps != 1 else ''} (0.4-0.7 m)" if world_gaps else "no narrow gap"
    a, b = (lay.A, lay.B) if door in ("north", "south") else (lay.B, lay.A)
    return (f"Generated {a:.1f} x {b:.1f} m office with its door in the {door} wall, opening on {far}; "
            f"{lay.pieces} pieces of furniture{low}, {pocket}, {gaps}.")


def _toml(seed: int, lay: _Layout, description: str, cfg: GeneratorConfig) -> str:
    def num(v: float) -> str:
        return repr(_mm(v))

    def nums(vs: tuple[float, ...]) -> str:
        return "[" + ", ".join(num(v) for v in vs) + "]"

    lines = [f"# Generated by teseo_bullet.worldgen: `teseo-bullet world generate --seed {seed}`"]
    changed = [f"{f.name}={getattr(cfg, f.name)!r}" for f in dataclasses.fields(cfg)
               if getattr(cfg, f.name) != f.default]
    if changed:
        lines.append("# GeneratorConfig(" + ", ".join(changed) + ")")
    lines += [f"name = \"gen-{seed}\"", f"description = {json.dumps(description, ensure_ascii=False)}",
              f"bounds = {nums(_bounds(lay))}", "goal_radius = 0.25", "",
              "[start]", f"x = {num(lay.start[0])}", f"y = {num(lay.start[1])}", f"heading_deg = {lay.start[2]!r}", "",
              "[goal]", f"x = {num(lay.goal[0])}", f"y = {num(lay.goal[1])}", "", "[regions]"]
    lines += [f"{name} = {nums(r)}" for name, r in lay.regions.items()]
    for ob in lay.obstacles:
        lines += ["", "[[obstacle]]", f"name = \"{ob.name}\"", f"kind = \"{ob.kind}\""]
        if ob.shape == "cylinder":
            lines += ["shape = \"cylinder\"", f"center = {nums(ob.center)}", f"diameter = {num(ob.size[0])}"]
        else:
            lines += [f"center = {nums(ob.center)}", f"size = {nums(ob.size)}"]
        if ob.height > 0.0:
            lines.append(f"height = {num(ob.height)}")
        if ob.shape == "box" and ob.yaw != 0.0:
            lines.append(f"yaw_deg = {round(math.degrees(ob.yaw), 1)!r}")
    return "\n".join(lines) + "\n"


def _bounds(lay: _Layout) -> tuple[float, float, float, float]:
    boxes = np.array([_bbox(ob) for ob in lay.obstacles if ob.kind == "wall"])
    return (_mm(boxes[:, 0].min()), _mm(boxes[:, 1].min()), _mm(boxes[:, 2].max()), _mm(boxes[:, 3].max()))


def unreachable_points(world: World, region: str, *, spacing: float = 0.1, robot_radius: float = ROBOT_RADIUS,
                       cell: float = 0.1) -> np.ndarray:
    """(N, 2) points of a ``spacing`` grid over ``region`` where a disc of ``robot_radius`` could
    stand but which the planner's grid (step ``cell``) does not connect to the start."""
    from teseo_bullet.planning import free_mask

    x0, y0, x1, y1 = world.region(region)
    xs = np.arange(x0 + 0.5 * spacing, x1, spacing)
    ys = np.arange(y0 + 0.5 * spacing, y1, spacing)
    free = free_mask(world, xs, ys, robot_radius)
    reach = free_mask(world, xs, ys, robot_radius, reachable=True, cell=cell)
    gx, gy = np.meshgrid(xs, ys)
    bad = free & ~reach
    return np.column_stack([gx[bad], gy[bad]])


def _valid(world: World, cfg: GeneratorConfig) -> bool:
    from teseo_bullet.planning import free_mask

    g = world.goal
    if math.dist(world.start[:2], g) < cfg.min_goal_distance:
        return False
    if not free_mask(world, np.array([g[0]]), np.array([g[1]]), cfg.route_radius, reachable=True,
                     cell=cfg.planner_cell)[0, 0]:
        return False
    return all(len(unreachable_points(world, r, robot_radius=cfg.robot_radius, cell=cfg.planner_cell)) == 0
               for r in world.regions)


def _fallback_layout(cfg: GeneratorConfig) -> _Layout:
    """A fixed world of the family (5 x 4 m office, 1.8 m corridor, three pieces against the walls)."""
    rng = np.random.default_rng(0)
    fixed = dataclasses.replace(cfg, office_length=(5.0, 5.0), office_depth=(4.0, 4.0), room2_probability=0.0,
                                corridor_width=(1.8, 1.8), corridor_length=(9.0, 9.0), pieces=(3, 3),
                                pocket_probability=0.0, narrow_gap_probability=0.0, low_obstacle_probability=0.0)
    for _ in range(1000):  # tests check that this finds a valid world
        lay = _draw_layout(rng, fixed)
        if lay is not None and _valid(_text(0, lay, fixed)[1], fixed):
            return lay
    raise RuntimeError("worldgen: the fallback world could not be drawn")  # pragma: no cover


def _text(seed: int, lay: _Layout, cfg: GeneratorConfig) -> tuple[str, World]:
    fin = _final(lay)
    draft = load_world_text(_toml(seed, fin, "", cfg), f"gen-{seed}")
    text = _toml(seed, fin, _describe(fin, len(narrow_gaps(draft, cfg.narrow_gap))), cfg)
    return text, load_world_text(text, f"gen-{seed}")


def _check_seed(seed: object) -> int:
    if not isinstance(seed, (int, np.integer)) or isinstance(seed, bool) or seed < 0:
        raise ConfigError(f"seed: expected a non-negative integer, got {seed!r}")
    return int(seed)


def generate_toml(seed: int, config: GeneratorConfig = GeneratorConfig()) -> str:
    """The world file of generated world ``seed``: same seed and config, same bytes."""
    seed = _check_seed(seed)
    rng = np.random.default_rng(seed)
    for _ in range(config.world_attempts):
        lay = _draw_layout(rng, config)
        if lay is None:
            continue
        try:
            text, world = _text(seed, lay, config)
        except WorldError:
            continue
        if _valid(world, config):
            return text
    return _text(seed, _fallback_layout(config), config)[0]


def generate_world(seed: int, config: GeneratorConfig = GeneratorConfig()) -> World:
    """Generated world ``seed`` (source ``gen:N``), loaded and validated."""
    seed = _check_seed(seed)
    world = load_world_text(generate_toml(seed, config), f"gen-{seed}")
    return dataclasses.replace(world, source=f"{SPEC_PREFIX}{seed}")


def parse_spec(spec: str) -> int:
    """The seed of a ``gen:N`` world spec; WorldError naming the spec otherwise."""
    digits = spec[len(SPEC_PREFIX):] if spec.startswith(SPEC_PREFIX) else ""
    if not (digits.isascii() and digits.isdecimal()):
        raise WorldError(f"world {spec!r}: expected gen:N with N a non-negative integer seed, e.g. gen:3")
    return int(digits)


def load_generated(spec: str) -> World:
    """The world of a ``gen:N`` spec (what ``load_world("gen:N")`` returns)."""
    return generate_world(parse_spec(spec))
