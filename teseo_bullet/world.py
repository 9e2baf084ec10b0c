"""Worlds as data: TOML world files, their validation, 2-D footprints and 3-D export.

A world is a flat floor with static obstacles (walls, door frames, furniture, boxes), each
a box or an upright cylinder, plus a start pose, a goal point and named rectangular regions.
The file format is documented in ``docs/worlds.md``. Everything here is pure Python/numpy;
the simulation layer turns a :class:`World` into PyBullet bodies.

Every mistake in a file raises :class:`~teseo_bullet.errors.WorldError` with one line that
names the file and the key, e.g.
``office.toml: obstacle[3] "desk".size: expected two positive numbers, got [1.2, -0.6]``.
"""

from __future__ import annotations

import dataclasses
import difflib
import functools
import hashlib
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from teseo_bullet.errors import WorldError
from teseo_bullet.nomad import ROBOT_RADIUS_M

if TYPE_CHECKING:  # trimesh is imported lazily: only the 3-D export needs it
    import trimesh

KINDS = ("wall", "door_frame", "furniture", "box")
SHAPES = ("box", "cylinder")

ROBOT_RADIUS = ROBOT_RADIUS_M  # m; start/goal must fit a disc this size
DEFAULT_GOAL_RADIUS = 0.25  # m, SPEC §1
# Default obstacle heights by kind (m). All exceed the robot's 0.76 m so that every range
# sensor on the turret sees every obstacle; a file can set `height` per obstacle.
DEFAULT_HEIGHT = {"wall": 1.2, "door_frame": 1.2, "furniture": 0.9, "box": 0.8}
CYLINDER_SEGMENTS = 32  # vertices of a cylinder's footprint polygon (plots only; planning is exact)

_TOP_KEYS = ("name", "description", "extends", "bounds", "start", "goal", "goal_radius",
             "regions", "obstacle", "remove")
_START_KEYS = ("x", "y", "heading_deg")
_GOAL_KEYS = ("x", "y")
_OBSTACLE_KEYS = ("name", "kind", "shape", "center", "size", "diameter", "height", "yaw_deg")
_TOL = 1e-9  # m, geometric slack for "inside the bounds" so touching the bound is allowed

# Limits of a world file (docs/worlds.md, "Limits"). Beyond them the numbers stop meaning
# anything for a 0.46 m robot, or the float arithmetic and the memory of the planner and the
# simulator stop coping with them; a file outside them is refused on load.
MAX_COORDINATE = 10_000.0  # m, |x| and |y| of every bound, centre, region, start and goal
MIN_SIZE = 0.001  # m, the smallest length, width, diameter or height of an obstacle
MAX_HEIGHT = 100.0  # m, the tallest obstacle
MIN_GOAL_RADIUS, MAX_GOAL_RADIUS = 0.01, 100.0  # m
MAX_ANGLE_DEG = 3600.0  # |heading_deg| and |yaw_deg|: ten turns either way
MAX_OBSTACLES = 100_000  # per world, after `extends`
MAX_FILE_BYTES = 64 * 2**20  # one world file
MAX_NAME_CHARS = 200  # names of worlds, obstacles and regions
MAX_DESCRIPTION_CHARS = 2000


@dataclass(frozen=True)
class Obstacle:
    """One static obstacle: a box or an upright cylinder standing on the floor."""

    name: str  # unique within the world, e.g. "desk", "wall_north"
    kind: str  # "wall" | "door_frame" | "furniture" | "box"
    shape: str  # "box" | "cylinder"
    center: tuple[float, float]  # m
    size: tuple[float, float]  # box: (length along yaw, width) m; cylinder: (diameter, diameter)
    height: float  # m
    yaw: float  # rad (TOML gives yaw_deg)

    def footprint(self) -> np.ndarray:
        """The obstacle's outline on the floor, an (N, 2) polygon in counter-clockwise order."""
        cx, cy = self.center
        if self.shape == "cylinder":
            a = np.linspace(0.0, 2.0 * math.pi, CYLINDER_SEGMENTS, endpoint=False)
            r = 0.5 * self.size[0]
            return np.column_stack([cx + r * np.cos(a), cy + r * np.sin(a)])
        hx, hy = 0.5 * self.size[0], 0.5 * self.size[1]
        local = np.array([[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]])
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        rot = np.array([[c, -s], [s, c]])
        return local @ rot.T + np.array([cx, cy])

    def signed_distance(self, points: np.ndarray) -> np.ndarray:
        """Signed distance (m) from each of the (N, 2) points to this obstacle: < 0 inside.

        Exact for both shapes (the cylinder is a true circle here, not its polygon), so the
        planner and the start/goal checks agree with the simulated bodies.
        """
        p = np.asarray(points, dtype=float).reshape(-1, 2) - np.asarray(self.center)
        if self.shape == "cylinder":
            return _circle_distance(p[:, 0], p[:, 1], 0.5 * self.size[0])
        return _box_distance(p[:, 0], p[:, 1], math.cos(self.yaw), math.sin(self.yaw),
                             0.5 * self.size[0], 0.5 * self.size[1])


def _box_distance(dx: Any, dy: Any, c: Any, s: Any, hx: Any, hy: Any) -> np.ndarray:
    """Exact signed distance to a box of half-sizes (hx, hy) turned by (cos, sin) = (c, s),
    from points at offset (dx, dy) from its centre; every argument broadcasts.

    The one formula behind every distance to a box (an obstacle's, a world's, a planner
    grid's), so they agree bit for bit.
    """
    # rotate the points into the box's frame (inverse rotation)
    lx = np.abs(c * dx + s * dy) - hx
    ly = np.abs(-s * dx + c * dy) - hy
    outside = np.hypot(np.maximum(lx, 0.0), np.maximum(ly, 0.0))
    inside = np.minimum(np.maximum(lx, ly), 0.0)
    return outside + inside


def _circle_distance(dx: Any, dy: Any, r: Any) -> np.ndarray:
    """Exact signed distance to a circle of radius r from points at offset (dx, dy) from its centre."""
    return np.hypot(dx, dy) - r


# Distances are computed in blocks of at most this many (point, obstacle) pairs, so that
# memory stays bounded (a few MB) however many points and obstacles there are.
_PAIRS_PER_BLOCK = 1 << 18
_POINTS_PER_CHUNK = 1 << 16  # points looked up in the bucket index at once
_MAX_BUCKETS = 1 << 22  # cells of a bucket index (see _Buckets)
_MAX_MEMBERS = 1 << 23  # (bucket, obstacle) entries of a bucket index


@dataclass(frozen=True)
class _Buckets:
    """A uniform grid of square buckets over the obstacles, each listing the obstacles whose
    bounding box, grown by a distance w, overlaps it: the obstacles closer than w to a point
    are all listed in the point's bucket."""

    origin: np.ndarray  # (2,) corner of bucket (0, 0)
    size: float  # m, side of a bucket
    nx: int
    ny: int
    start: np.ndarray  # (nx * ny + 1,) bucket k lists members[start[k]:start[k + 1]]
    members: np.ndarray  # obstacle indices, bucket after bucket

    @property
    def last(self) -> np.ndarray:
        return np.array([self.nx - 1, self.ny - 1], dtype=float)

    def of(self, pts: np.ndarray) -> np.ndarray:
        """The bucket of each (N, 2) point; points outside the grid take the nearest edge bucket
        (no obstacle is within w of them, so any bucket gives a value >= w)."""
        # clipped at 0 first, so truncating is flooring (as the members were placed)
        f = np.nan_to_num((pts - self.origin) / self.size, nan=0.0)  # a nan point: nan distances, any bucket
        i = np.minimum(np.maximum(f, 0.0), self.last).astype(np.int64)
        return i[:, 1] * self.nx + i[:, 0]


@dataclass(frozen=True)
class _ObstacleArrays:
    """A world's obstacles as flat arrays in world order, with their axis-aligned bounding
    boxes, for vectorised distances (bucket indices are built on demand, per distance).

    A cylinder is stored as a box of half-sizes 0 turned by 0, less its radius: that gives
    ``hypot(dx, dy) - r`` bit for bit, so one formula serves both shapes.
    """

    params: np.ndarray  # (n, 7): centre x, y; cos, sin of the yaw; half length, half width; radius
    lo: np.ndarray  # (n, 2) bounding box corners
    hi: np.ndarray
    buckets: dict[float, _Buckets] = field(default_factory=dict, compare=False, hash=False)

    @classmethod
    def of(cls, obstacles: tuple[Obstacle, ...]) -> _ObstacleArrays:
        params = np.zeros((len(obstacles), 7))
        ext = np.zeros((len(obstacles), 2))
        for k, o in enumerate(obstacles):
            if o.shape == "box":
                c, s = math.cos(o.yaw), math.sin(o.yaw)
                hx, hy = 0.5 * o.size[0], 0.5 * o.size[1]
                params[k] = (o.center[0], o.center[1], c, s, hx, hy, 0.0)
                ext[k] = (abs(c) * hx + abs(s) * hy, abs(s) * hx + abs(c) * hy)
            else:
                params[k] = (o.center[0], o.center[1], 1.0, 0.0, 0.0, 0.0, 0.5 * o.size[0])
                ext[k] = 0.5 * o.size[0]
        return cls(params=params, lo=params[:, :2] - ext, hi=params[:, :2] + ext)

    def pairs(self, px: np.ndarray, py: np.ndarray, ob: np.ndarray) -> np.ndarray:
        """Signed distance from each point (px, py) to obstacle ``ob``, element by element."""
        q = self.params[ob]
        return _box_distance(px - q[..., 0], py - q[..., 1], q[..., 2], q[..., 3], q[..., 4], q[..., 5]) - q[..., 6]

    def each(self, point: tuple[float, float]) -> np.ndarray:
        """(n,) signed distance from one point to every obstacle, in world order."""
        return self.pairs(float(point[0]), float(point[1]), np.arange(len(self.lo)))

    def nearest(self, pts: np.ndarray, within: float | None) -> np.ndarray:
        """(N,) distance to the nearest obstacle; see :meth:`World.signed_distance`."""
        d = np.full(len(pts), np.inf)
        if not len(self.lo) or not len(pts):
            return d
        if within is None:  # every obstacle, a block of points at a time
            ob = np.arange(len(self.lo))
            rows = max(1, _PAIRS_PER_BLOCK // len(ob))
            for a in range(0, len(pts), rows):
                p = pts[a:a + rows]
                d[a:a + len(p)] = self.pairs(p[:, 0, None], p[:, 1, None], ob[None, :]).min(axis=1)
            return d
        # only the obstacles listed in each point's bucket, in blocks of pairs
        index = self._buckets(float(within))
        for c in range(0, len(pts), _POINTS_PER_CHUNK):
            chunk = pts[c:c + _POINTS_PER_CHUNK]
            out = d[c:c + len(chunk)]
            bucket = index.of(chunk)
            first, count = index.start[bucket], index.start[bucket + 1] - index.start[bucket]
            ends = np.cumsum(count)
            a = 0
            while a < len(chunk):  # points a..b-1 make at most _PAIRS_PER_BLOCK pairs (or b = a + 1)
                done = int(ends[a - 1]) if a else 0
                b = max(a + 1, int(np.searchsorted(ends, done + _PAIRS_PER_BLOCK, side="right")))
                cnt = count[a:b]
                begin = ends[a:b] - cnt - done  # where each point's pairs begin
                n = int(ends[b - 1]) - done
                if n:
                    point = np.repeat(np.arange(a, b), cnt)
                    ob = index.members[np.arange(n) + np.repeat(first[a:b] - begin, cnt)]
                    sd = self.pairs(chunk[point, 0], chunk[point, 1], ob)
                    has = cnt > 0
                    out[a:b][has] = np.minimum.reduceat(sd, begin[has])
                a = b
        return d

    def _buckets(self, within: float) -> _Buckets:
        if within in self.buckets:
            return self.buckets[within]
        grow = within + 1e-6 * (1.0 + within)  # a hair more, against rounding
        glo, ghi = self.lo - grow, self.hi + grow
        origin = glo.min(axis=0)
        span = np.maximum(ghi.max(axis=0) - origin, 1e-9)
        # about one obstacle per bucket, never smaller than a typical (grown) obstacle
        size = max(float(np.median((ghi - glo).max(axis=1))), math.sqrt(span[0] * span[1] / len(self.lo)))
        while True:
            nx, ny = (int(v) for v in np.floor(span / size) + 1)
            i0 = np.floor((glo - origin) / size).astype(np.int64)
            i1 = np.minimum(np.floor((ghi - origin) / size).astype(np.int64), [nx - 1, ny - 1])
            wide = i1 - i0 + 1
            per = wide[:, 0] * wide[:, 1]
            if nx * ny <= _MAX_BUCKETS and int(per.sum()) <= _MAX_MEMBERS:
                break
            size *= 2.0
        owner = np.repeat(np.arange(len(per)), per)
        k = np.arange(int(per.sum())) - np.repeat(np.cumsum(per) - per, per)
        ix = i0[owner, 0] + k % wide[owner, 0]
        iy = i0[owner, 1] + k // wide[owner, 0]
        cell = iy * nx + ix
        order = np.argsort(cell, kind="stable")
        start = np.concatenate([[0], np.cumsum(np.bincount(cell, minlength=nx * ny))])
        index = _Buckets(origin=origin, size=size, nx=nx, ny=ny, start=start, members=owner[order])
        self.buckets[within] = index
        return index

    def grid(self, xs: np.ndarray, ys: np.ndarray, within: float) -> np.ndarray:
        """(len(ys), len(xs)) distances on ``meshgrid(xs, ys)`` (both ascending) for the points
        closer than ``within`` to an obstacle, exact there; ``inf`` elsewhere.

        Each obstacle is evaluated only on the cells inside its bounding box grown by
        ``within``: time and memory grow with the grid and each obstacle's own footprint.
        """
        d = np.full((len(ys), len(xs)), np.inf)
        grow = within + 1e-6 * (1.0 + within)
        i0 = np.searchsorted(xs, self.lo[:, 0] - grow, side="left")
        i1 = np.searchsorted(xs, self.hi[:, 0] + grow, side="right")
        j0 = np.searchsorted(ys, self.lo[:, 1] - grow, side="left")
        j1 = np.searchsorted(ys, self.hi[:, 1] + grow, side="right")
        for k in np.flatnonzero((i1 > i0) & (j1 > j0)):
            block = d[j0[k]:j1[k], i0[k]:i1[k]]
            np.minimum(block, self.pairs(xs[None, i0[k]:i1[k]], ys[j0[k]:j1[k], None], k), out=block)
        return d


@dataclass(frozen=True)
class World:
    """A validated world: bounds, obstacles, start pose, goal and named regions."""

    name: str
    source: str  # file path it was read from ("<text>" style label when built from text)
    sha256: str  # of the file's bytes; for an `extends` chain, of the bytes of base first .. this file last
    bounds: tuple[float, float, float, float]  # xmin, ymin, xmax, ymax (m)
    obstacles: tuple[Obstacle, ...]
    start: tuple[float, float, float]  # x, y (m), heading (rad)
    goal: tuple[float, float]  # m
    goal_radius: float  # m, SPEC §1: 0.25
    regions: dict[str, tuple[float, float, float, float]] = field(hash=False)  # name -> xmin, ymin, xmax, ymax
    description: str = ""

    def obstacle(self, name: str) -> Obstacle:
        """The obstacle called ``name`` (KeyError if there is none)."""
        for ob in self.obstacles:
            if ob.name == name:
                return ob
        raise KeyError(name)

    def footprints(self) -> list[tuple[str, np.ndarray]]:
        """(kind, CCW polygon) of every obstacle, in file order, for plotting."""
        return [(ob.kind, ob.footprint()) for ob in self.obstacles]

    def signed_distance(self, points: np.ndarray, *, within: float | None = None) -> np.ndarray:
        """Distance (m) from each (N, 2) point to the nearest obstacle, negative inside one.

        ``inf`` everywhere for a world without obstacles. With ``within`` (m), only the
        obstacles closer than that are looked for: a distance below ``within`` is exact, any
        other is reported as some value >= ``within`` (``inf`` when no obstacle's bounding
        box is that close), which is all a free-space test needs and is much faster among
        many obstacles. Memory stays bounded either way (the pairs are taken in blocks).
        """
        pts = np.asarray(points, dtype=float).reshape(-1, 2)
        return self._distance_arrays.nearest(pts, within)

    def signed_distance_grid(self, xs: np.ndarray, ys: np.ndarray, within: float) -> np.ndarray:
        """Distances on the grid ``meshgrid(xs, ys)`` (ascending), (len(ys), len(xs)): exact
        where an obstacle is closer than ``within``, ``inf`` elsewhere.

        The same values as :meth:`signed_distance` with ``within``, bit for bit, at a cost
        that grows with the grid and with each obstacle's own footprint.
        """
        return self._distance_arrays.grid(np.asarray(xs, dtype=float), np.asarray(ys, dtype=float), float(within))

    @functools.cached_property
    def _distance_arrays(self) -> _ObstacleArrays:
        # the obstacles as flat arrays, built once per World, for the vectorised distances
        return _ObstacleArrays.of(self.obstacles)

    def region(self, name: str) -> tuple[float, float, float, float]:
        """The rectangle of region ``name``; a WorldError naming the known regions otherwise."""
        try:
            return self.regions[name]
        except KeyError:
            raise WorldError(f"{self.source}: regions: no region {name!r}{_suggest(name, self.regions)}"
                             f" (regions: {', '.join(sorted(self.regions)) or 'none'})") from None

    def with_goal(self, goal: tuple[float, float]) -> World:
        """The same world with another goal (checked like a goal in a file).

        ``source`` and ``sha256`` still describe the file it was read from; :meth:`to_toml`
        describes the changed world.
        """
        g = (float(goal[0]), float(goal[1]))
        _check_pose_free(self.source, "goal", g, self.bounds, self.obstacles, self._distance_arrays)
        return dataclasses.replace(self, goal=g)

    def with_start(self, start: tuple[float, float, float]) -> World:
        """The same world with another start pose (x, y, heading rad), checked like a file's start."""
        s = (float(start[0]), float(start[1]), float(start[2]))
        if not all(math.isfinite(v) for v in s):
            raise WorldError(f"{self.source}: start: expected finite numbers, got {list(s)}")
        _check_pose_free(self.source, "start", s[:2], self.bounds, self.obstacles, self._distance_arrays)
        return dataclasses.replace(self, start=s)

    # -- exports -------------------------------------------------------------------------

    def to_toml(self) -> str:
        """A self-contained world file (no `extends`) that loads back to an equal World.

        This is the form a dataset stores: rebuild it with ``load_world_text(text, name)``.
        Floats are written with ``repr`` and angles are chosen so that they convert back to
        the very same radians, so the round trip is exact.
        """
        lines = [f"name = {_toml_str(self.name)}"]
        if self.description:
            lines.append(f"description = {_toml_str(self.description)}")
        lines.append(f"bounds = {_toml_floats(self.bounds)}")
        lines.append(f"goal_radius = {_toml_float(self.goal_radius)}")
        lines += ["", "[start]", f"x = {_toml_float(self.start[0])}", f"y = {_toml_float(self.start[1])}",
                  f"heading_deg = {_toml_float(_exact_degrees(self.start[2]))}"]
        lines += ["", "[goal]", f"x = {_toml_float(self.goal[0])}", f"y = {_toml_float(self.goal[1])}"]
        if self.regions:
            lines += ["", "[regions]"]
            lines += [f"{_toml_key(k)} = {_toml_floats(v)}" for k, v in self.regions.items()]
        for ob in self.obstacles:
            lines += ["", "[[obstacle]]", f"name = {_toml_str(ob.name)}", f"kind = {_toml_str(ob.kind)}",
                      f"shape = {_toml_str(ob.shape)}", f"center = {_toml_floats(ob.center)}"]
            if ob.shape == "cylinder":
                lines.append(f"diameter = {_toml_float(ob.size[0])}")
            else:
                lines.append(f"size = {_toml_floats(ob.size)}")
            lines.append(f"height = {_toml_float(ob.height)}")
            if ob.yaw != 0.0:
                lines.append(f"yaw_deg = {_toml_float(_exact_degrees(ob.yaw))}")
        return "\n".join(lines) + "\n"

    def to_trimesh_scene(self) -> trimesh.Scene:
        """A 3-D scene: a thin floor slab under the bounds plus every obstacle extruded to its height."""
        import trimesh

        scene = trimesh.Scene()
        xmin, ymin, xmax, ymax = self.bounds
        floor = trimesh.creation.box(extents=[xmax - xmin, ymax - ymin, 0.01])
        floor.apply_translation([0.5 * (xmin + xmax), 0.5 * (ymin + ymax), -0.005])
        floor.visual.face_colors = (215, 210, 200, 255)
        scene.add_geometry(floor, node_name="floor", geom_name="floor")
        for ob in self.obstacles:
            if ob.shape == "cylinder":
                mesh = trimesh.creation.cylinder(radius=0.5 * ob.size[0], height=ob.height, sections=CYLINDER_SEGMENTS)
            else:
                mesh = trimesh.creation.box(extents=[ob.size[0], ob.size[1], ob.height])
                mesh.apply_transform(trimesh.transformations.rotation_matrix(ob.yaw, [0.0, 0.0, 1.0]))
            mesh.apply_translation([ob.center[0], ob.center[1], 0.5 * ob.height])
            mesh.visual.face_colors = KIND_RGBA[ob.kind]
            scene.add_geometry(mesh, node_name=ob.name, geom_name=ob.name)
        return scene

    def export_glb(self, path: str | Path) -> None:
        """Write :meth:`to_trimesh_scene` as a binary glTF file."""
        data = self.to_trimesh_scene().export(file_type="glb")
        Path(path).write_bytes(data)


# RGBA per kind, shared by the GLB export (the 2-D plots use their own palette)
KIND_RGBA = {"wall": (90, 90, 100, 255), "door_frame": (200, 60, 40, 255),
             "furniture": (160, 120, 70, 255), "box": (220, 170, 40, 255)}


# -- loading ------------------------------------------------------------------------------

#: what a ``--world`` option takes, for every command's help
WORLD_CHOICES = "a built-in world name, gen:N (the generated office of seed N) or a .toml file"


def load_world(name_or_path: str | Path) -> World:
    """Load a built-in world by name (e.g. ``"office"``) or a world file by path.

    A string without a path separator and without the ``.toml`` suffix names a built-in
    world, ``"gen:N"`` the generated world of seed N (:mod:`teseo_bullet.worldgen`); anything
    else is a path. Raises :class:`WorldError` for any problem.
    """
    from teseo_bullet._resources import builtin_worlds, worlds_dir

    text = str(name_or_path)
    if isinstance(name_or_path, str) and text.startswith("gen:"):
        from teseo_bullet.worldgen import load_generated

        return load_generated(text)
    if isinstance(name_or_path, str) and not text.endswith(".toml") and "/" not in text and "\\" not in text:
        path = worlds_dir() / f"{text}.toml"
        if not path.is_file():
            known = builtin_worlds()
            raise WorldError(f"world {text!r}: no such built-in world{_suggest(text, known)}"
                             f" (built-in: {', '.join(known)}; or give a path to a .toml file)")
        return _load_chain(path, label=path.name)
    path = Path(name_or_path)
    if not path.is_file():
        raise WorldError(f"{path}: no such world file")
    return _load_chain(path, label=str(path))


def load_world_text(text: str, name: str, base_dir: str | Path | None = None) -> World:
    """Build a world from the text of a world file (e.g. one stored in a dataset).

    ``name`` is used in error messages and as the world's name when the text has none.
    An ``extends`` in the text is resolved against ``base_dir`` (or the built-ins); a dataset
    should store :meth:`World.to_toml`, which is self-contained.
    """
    label = name if name.endswith(".toml") else f"{name}.toml"
    base = Path(base_dir) if base_dir is not None else None
    layers = _read_layers(text.encode("utf-8"), label, base, default_name=Path(label).stem, seen=())
    return _build(layers, source=label)


def _load_chain(path: Path, label: str) -> World:
    data = path.read_bytes()
    layers = _read_layers(data, label, path.parent, default_name=path.stem, seen=(path.resolve(),))
    return _build(layers, source=str(path))


@dataclass
class _Layer:
    """One file of an `extends` chain, parsed and type-checked but not yet merged."""

    label: str
    data: bytes
    raw: dict[str, Any]
    default_name: str


def _read_layers(data: bytes, label: str, base_dir: Path | None, *, default_name: str,
                 seen: tuple[Path, ...]) -> list[_Layer]:
    """Parse a file and, recursively, the files it extends; returns base first."""
    if len(data) > MAX_FILE_BYTES:
        raise WorldError(f"{label}: {len(data):,} bytes; a world file holds at most {MAX_FILE_BYTES:,}")
    try:
        raw = tomllib.loads(data.decode("utf-8"))
    except UnicodeDecodeError as exc:
        raise WorldError(f"{label}: not UTF-8 text ({exc.reason} at byte {exc.start})") from None
    except tomllib.TOMLDecodeError as exc:
        raise WorldError(f"{label}: TOML syntax error: {exc}") from None
    except RecursionError:
        raise WorldError(f"{label}: TOML syntax error: arrays or tables nested too deeply") from None
    except ValueError as exc:  # an integer literal of more than 4,300 digits
        raise WorldError(f"{label}: TOML value out of range: {exc}".split(";")[0]) from None
    _check_keys(label, "", raw, _TOP_KEYS)
    layer = _Layer(label, data, raw, default_name)
    if "extends" not in raw:
        return [layer]
    ext = raw["extends"]
    if not isinstance(ext, str) or not ext:
        raise WorldError(f"{label}: extends: expected a built-in world name or a path, got {_show(ext)}")
    base_path = _resolve_extends(label, ext, base_dir)
    key = base_path.resolve()
    if key in seen:
        raise WorldError(f"{label}: extends: {ext!r} makes a cycle of extends")
    base_label = base_path.name if _is_builtin(base_path) else str(base_path)
    parents = _read_layers(base_path.read_bytes(), base_label, base_path.parent,
                           default_name=base_path.stem, seen=seen + (key,))
    return parents + [layer]


def _is_builtin(path: Path) -> bool:
    from teseo_bullet._resources import worlds_dir

    return path.resolve().parent == worlds_dir().resolve()


def _resolve_extends(label: str, ext: str, base_dir: Path | None) -> Path:
    from teseo_bullet._resources import builtin_worlds, worlds_dir

    candidates = []
    if base_dir is not None:
        candidates.append(base_dir / ext)
        if not ext.endswith(".toml"):
            candidates.append(base_dir / f"{ext}.toml")
    if "/" not in ext and "\\" not in ext:
        candidates.append(worlds_dir() / (ext if ext.endswith(".toml") else f"{ext}.toml"))
    for c in candidates:
        if c.is_file():
            return c
    known = builtin_worlds()
    raise WorldError(f"{label}: extends: unknown world {ext!r}{_suggest(ext, known)}"
                     f" (built-in: {', '.join(known)}; a path is relative to the file)")


def _build(layers: list[_Layer], source: str) -> World:
    """Merge an extends chain (base first) and validate the result."""
    digest = hashlib.sha256(b"".join(layer.data for layer in layers)).hexdigest()
    top = layers[-1]
    name: str = top.default_name
    description = ""
    bounds = start = goal = None
    goal_radius = DEFAULT_GOAL_RADIUS
    where: dict[str, str] = {}  # key -> label of the file that set it (for error messages)
    regions: dict[str, tuple[float, float, float, float]] = {}
    region_where: dict[str, str] = {}
    obstacles: list[tuple[Obstacle, str, int]] = []  # (obstacle, file label, index in that file)
    seen_names: dict[str, tuple[str, int]] = {}  # obstacle name -> (file label, index in that file)

    for layer in layers:
        raw, lab = layer.raw, layer.label
        # name and description describe one file: a variant does not inherit its base's
        if "name" in raw:
            checked = _string(lab, "name", raw["name"])
            if layer is top:
                name = checked
        if "description" in raw:
            checked = _string(lab, "description", raw["description"], allow_empty=True, limit=MAX_DESCRIPTION_CHARS)
            if layer is top:
                description = checked
        if "bounds" in raw:
            bounds = _rect(lab, "bounds", raw["bounds"])
            where["bounds"] = lab
        if "goal_radius" in raw:
            goal_radius = _number(lab, "goal_radius", raw["goal_radius"], positive=True, least=MIN_GOAL_RADIUS,
                                  limit=MAX_GOAL_RADIUS)
        if "start" in raw:
            t = _table(lab, "start", raw["start"], _START_KEYS, required=_START_KEYS)
            start = (_coordinate(lab, "start.x", t["x"]), _coordinate(lab, "start.y", t["y"]),
                     math.radians(_angle(lab, "start.heading_deg", t["heading_deg"])))
            where["start"] = lab
        if "goal" in raw:
            t = _table(lab, "goal", raw["goal"], _GOAL_KEYS, required=_GOAL_KEYS)
            goal = (_coordinate(lab, "goal.x", t["x"]), _coordinate(lab, "goal.y", t["y"]))
            where["goal"] = lab
        if "regions" in raw:
            regs = raw["regions"]
            if not isinstance(regs, dict):
                raise WorldError(f"{lab}: regions: expected a table of name = [xmin, ymin, xmax, ymax], got {_show(regs)}")
            for rname, rect in regs.items():
                _string(lab, f"regions.{_show(rname)}", rname)  # a name fit for one-line messages
                regions[rname] = _rect(lab, f"regions.{rname}", rect)
                region_where[rname] = lab
        if "remove" in raw:
            rem = raw["remove"]
            if not isinstance(rem, list) or not all(isinstance(r, str) for r in rem):
                raise WorldError(f"{lab}: remove: expected a list of obstacle names, got {_show(rem)}")
            for r in rem:
                if r not in seen_names:
                    raise WorldError(f"{lab}: remove: no obstacle {_show(r)} in the base world{_suggest(r, seen_names)}")
            gone = set(rem)
            obstacles = [t for t in obstacles if t[0].name not in gone]
            seen_names = {n: w for n, w in seen_names.items() if n not in gone}
        if "obstacle" in raw:
            obs = raw["obstacle"]
            if not isinstance(obs, list):
                raise WorldError(f"{lab}: obstacle: expected an array of tables ([[obstacle]]), got {_show(obs)}")
            if len(obstacles) + len(obs) > MAX_OBSTACLES:
                raise WorldError(f"{lab}: obstacle: {len(obstacles) + len(obs):,} obstacles; a world holds at most "
                                 f"{MAX_OBSTACLES:,}")
            for i, ob_raw in enumerate(obs):
                ob = _obstacle(lab, i, ob_raw)
                if ob.name in seen_names:  # a dict: linear in the number of obstacles
                    olab, oi = seen_names[ob.name]
                    raise WorldError(f"{lab}: obstacle[{i}].name: duplicate name {ob.name!r}"
                                     f" (also obstacle[{oi}] of {olab})")
                seen_names[ob.name] = (lab, i)
                obstacles.append((ob, lab, i))

    for key, value in (("bounds", bounds), ("start", start), ("goal", goal)):
        if value is None:
            raise WorldError(f"{top.label}: {key}: missing (required, here or in the world it extends)")
    assert bounds is not None and start is not None and goal is not None
    xmin, ymin, xmax, ymax = bounds
    obstacle_tuple = tuple(o for o, _, _ in obstacles)
    arrays = _ObstacleArrays.of(obstacle_tuple)
    # the exact footprint test only for the obstacles whose bounding box comes near the bounds
    near = ((arrays.lo[:, 0] < xmin + 1e-6) | (arrays.hi[:, 0] > xmax - 1e-6)
            | (arrays.lo[:, 1] < ymin + 1e-6) | (arrays.hi[:, 1] > ymax - 1e-6))
    for k in np.flatnonzero(near):
        ob, lab, i = obstacles[k]
        fp = ob.footprint()
        if (fp[:, 0].min() < xmin - _TOL or fp[:, 0].max() > xmax + _TOL
                or fp[:, 1].min() < ymin - _TOL or fp[:, 1].max() > ymax + _TOL):
            raise WorldError(f"{lab}: obstacle[{i}] \"{ob.name}\": footprint x∈[{fp[:, 0].min():.3g}, "
                             f"{fp[:, 0].max():.3g}], y∈[{fp[:, 1].min():.3g}, {fp[:, 1].max():.3g}] "
                             f"is outside the bounds {list(bounds)} (set in {where['bounds']})")
    for rname, rect in regions.items():
        if rect[0] < xmin - _TOL or rect[1] < ymin - _TOL or rect[2] > xmax + _TOL or rect[3] > ymax + _TOL:
            raise WorldError(f"{region_where[rname]}: regions.{rname}: {list(rect)} is outside the bounds {list(bounds)}")
    _check_pose_free(where["start"], "start", start[:2], bounds, obstacle_tuple, arrays)
    _check_pose_free(where["goal"], "goal", goal, bounds, obstacle_tuple, arrays)
    return World(name=name, source=source, sha256=digest, bounds=bounds, obstacles=obstacle_tuple,
                 start=start, goal=goal, goal_radius=goal_radius, regions=regions, description=description)


def _check_pose_free(label: str, key: str, xy: tuple[float, float], bounds: tuple[float, float, float, float],
                     obstacles: tuple[Obstacle, ...], arrays: _ObstacleArrays) -> None:
    x, y = xy
    xmin, ymin, xmax, ymax = bounds
    if not (xmin <= x <= xmax and ymin <= y <= ymax):
        raise WorldError(f"{label}: {key}: ({x:g}, {y:g}) is outside the bounds {list(bounds)}")
    d = arrays.each((x, y))
    close = np.flatnonzero(d < ROBOT_RADIUS)
    if len(close):  # the first in the file's order, as a reader would look for it
        k = int(close[0])
        what = "inside" if d[k] < 0 else f"{float(d[k]):.3f} m from"
        raise WorldError(f"{label}: {key}: ({x:g}, {y:g}) is {what} obstacle {obstacles[k].name!r}; "
                         f"the robot (radius {ROBOT_RADIUS} m) could not stand there")


def _obstacle(lab: str, i: int, raw: Any) -> Obstacle:
    if not isinstance(raw, dict):
        raise WorldError(f"{lab}: obstacle[{i}]: expected a table, got {_show(raw)}")
    where = f"obstacle[{i}]"
    if _plain_name(raw.get("name")):
        where += f' "{raw["name"]}"'
    _check_keys(lab, where, raw, _OBSTACLE_KEYS)
    for key in ("name", "kind", "center"):
        if key not in raw:
            raise WorldError(f"{lab}: {where}: missing key {key!r}")
    name = _string(lab, f"{where}.name", raw["name"])
    kind = _choice(lab, f"{where}.kind", raw["kind"], KINDS)
    shape = _choice(lab, f"{where}.shape", raw.get("shape", "box"), SHAPES)
    center = _pair(lab, f"{where}.center", raw["center"], positive=False, limit=MAX_COORDINATE)
    if shape == "box":
        if "diameter" in raw:
            raise WorldError(f"{lab}: {where}.diameter: only for shape = \"cylinder\"; a box takes size = [length, width]")
        if "size" not in raw:
            raise WorldError(f"{lab}: {where}: missing key 'size' (a box takes size = [length, width] in m)")
        size = _pair(lab, f"{where}.size", raw["size"], positive=True, least=MIN_SIZE, limit=2 * MAX_COORDINATE)
    else:
        if "size" in raw:
            raise WorldError(f"{lab}: {where}.size: only for shape = \"box\"; a cylinder takes diameter = D")
        if "diameter" not in raw:
            raise WorldError(f"{lab}: {where}: missing key 'diameter' (a cylinder takes diameter = D in m)")
        d = _number(lab, f"{where}.diameter", raw["diameter"], positive=True, least=MIN_SIZE, limit=2 * MAX_COORDINATE)
        size = (d, d)
    height = _number(lab, f"{where}.height", raw.get("height", DEFAULT_HEIGHT[kind]), positive=True,
                     least=MIN_SIZE, limit=MAX_HEIGHT)
    yaw = math.radians(_angle(lab, f"{where}.yaw_deg", raw.get("yaw_deg", 0.0)))
    return Obstacle(name=name, kind=kind, shape=shape, center=center, size=size, height=height, yaw=yaw)


# -- small typed readers: each raises one line naming file and key ------------------------

def _suggest(word: str, choices: Any) -> str:
    close = difflib.get_close_matches(word, list(choices), n=1, cutoff=0.6)
    return f"; did you mean {close[0]!r}?" if close else ""


def _check_keys(lab: str, where: str, table: dict[str, Any], known: tuple[str, ...]) -> None:
    for key in table:
        if key not in known:
            shown = key if _plain_name(key) else _show(key)
            path = f"{where}.{shown}" if where else shown
            raise WorldError(f"{lab}: {path}: unknown key{_suggest(key, known)}")


def _table(lab: str, key: str, value: Any, known: tuple[str, ...], required: tuple[str, ...]) -> dict[str, Any]:
    if not isinstance(value, dict):
        raise WorldError(f"{lab}: {key}: expected a table ({', '.join(known)}), got {_show(value)}")
    _check_keys(lab, key, value, known)
    for r in required:
        if r not in value:
            raise WorldError(f"{lab}: {key}: missing key {r!r}")
    return value


def _plain_name(value: Any, limit: int = MAX_NAME_CHARS) -> bool:
    # a text that fits in a one-line message: no control characters (newlines, tabs, ...)
    return (isinstance(value, str) and 0 < len(value) <= limit
            and not any(ord(c) < 32 or 127 <= ord(c) < 160 for c in value))


def _string(lab: str, key: str, value: Any, *, allow_empty: bool = False, limit: int = MAX_NAME_CHARS) -> str:
    if isinstance(value, str) and not value and allow_empty:
        return value
    if not isinstance(value, str) or not value:
        raise WorldError(f"{lab}: {key}: expected a non-empty string, got {_show(value)}")
    if not _plain_name(value, limit):
        raise WorldError(f"{lab}: {key}: expected at most {limit} characters and no control characters "
                         f"(newlines, tabs), got {_show(value)}")
    return value


def _choice(lab: str, key: str, value: Any, choices: tuple[str, ...]) -> str:
    if not isinstance(value, str) or value not in choices:
        hint = _suggest(value, choices) if isinstance(value, str) else ""
        raise WorldError(f"{lab}: {key}: expected one of {', '.join(choices)}, got {_show(value)}{hint}")
    return value


def _show(value: Any) -> str:
    """``repr`` of a value for a one-line message, shortened when long (a 400-digit integer)."""
    if isinstance(value, int) and not isinstance(value, bool) and value.bit_length() > 64:
        return f"an integer of {len(str(abs(value)))} digits"
    text = repr(value)
    return text if len(text) <= 80 else f"{text[:60]}... ({len(text)} characters)"


def _is_number(v: Any) -> bool:
    # TOML booleans arrive as Python bools, which are ints: refuse them explicitly
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _finite(v: Any) -> float | None:
    """``v`` as a finite float; None for anything else (a string, a bool, nan, inf, or an
    integer too large for a float)."""
    if not _is_number(v):
        return None
    try:
        f = float(v)
    except OverflowError:
        return None
    return f if math.isfinite(f) else None


def _number(lab: str, key: str, value: Any, *, positive: bool = False, least: float = 0.0,
            limit: float = math.inf, unit: str = "m") -> float:
    f = _finite(value)
    if f is None or (positive and f <= 0):
        kind = "a positive number" if positive else "a finite number"
        raise WorldError(f"{lab}: {key}: expected {kind}, got {_show(value)}")
    if positive and not least <= f <= limit:
        raise WorldError(f"{lab}: {key}: expected a number from {least:g} to {limit:g} {unit}, got {_show(value)}")
    if not positive and abs(f) > limit:
        raise WorldError(f"{lab}: {key}: expected a number within ±{limit:g} {unit}, got {_show(value)}")
    return f


def _coordinate(lab: str, key: str, value: Any) -> float:
    return _number(lab, key, value, limit=MAX_COORDINATE)


def _angle(lab: str, key: str, value: Any) -> float:
    return _number(lab, key, value, limit=MAX_ANGLE_DEG, unit="degrees")


def _pair(lab: str, key: str, value: Any, *, positive: bool, least: float = 0.0,
          limit: float = math.inf) -> tuple[float, float]:
    fs = [_finite(v) for v in value] if isinstance(value, list) and len(value) == 2 else None
    if fs is None or None in fs or (positive and not all(f > 0 for f in fs)):
        kind = "two positive numbers" if positive else "two finite numbers"
        raise WorldError(f"{lab}: {key}: expected {kind}, got {_show(value)}")
    if positive and not all(least <= f <= limit for f in fs):
        raise WorldError(f"{lab}: {key}: expected two numbers from {least:g} to {limit:g} m, got {_show(value)}")
    if not positive and not all(abs(f) <= limit for f in fs):
        raise WorldError(f"{lab}: {key}: expected two numbers within ±{limit:g} m, got {_show(value)}")
    return (fs[0], fs[1])


def _rect(lab: str, key: str, value: Any) -> tuple[float, float, float, float]:
    fs = [_finite(v) for v in value] if isinstance(value, list) and len(value) == 4 else None
    if fs is None or None in fs or not (fs[0] < fs[2] and fs[1] < fs[3]):
        raise WorldError(f"{lab}: {key}: expected [xmin, ymin, xmax, ymax] with xmin < xmax and ymin < ymax, "
                         f"got {_show(value)}")
    if not all(abs(f) <= MAX_COORDINATE for f in fs):
        raise WorldError(f"{lab}: {key}: expected coordinates within ±{MAX_COORDINATE:g} m, got {_show(value)}")
    return (fs[0], fs[1], fs[2], fs[3])


# -- TOML writing ---------------------------------------------------------------------------

def _toml_float(v: float) -> str:
    return repr(float(v))


def _toml_floats(vs: Any) -> str:
    return "[" + ", ".join(_toml_float(v) for v in vs) + "]"


def _toml_str(s: str) -> str:
    out = s.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n").replace("\t", "\\t")
    return f'"{out}"'


def _toml_key(k: str) -> str:
    bare = k and all(c.isalnum() or c in "-_" for c in k) and k.isascii()
    return k if bare else _toml_str(k)


def _exact_degrees(rad: float) -> float:
    """A degree value whose ``math.radians`` is exactly ``rad`` (for a bit-exact round trip)."""
    deg = math.degrees(rad)
    if math.radians(deg) == rad:
        return deg
    lo = hi = deg
    for _ in range(64):  # a few ulps either side always suffice in practice
        lo, hi = math.nextafter(lo, -math.inf), math.nextafter(hi, math.inf)
        for cand in (lo, hi):
            if math.radians(cand) == rad:
                return cand
    return deg
