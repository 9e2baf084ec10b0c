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

if TYPE_CHECKING:  # trimesh is imported lazily: only the 3-D export needs it
    import trimesh

KINDS = ("wall", "door_frame", "furniture", "box")
SHAPES = ("box", "cylinder")

ROBOT_RADIUS = 0.23  # m, Nomad 200 base (SPEC §2: 0.46 m diameter); start/goal must fit a disc this size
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
            return np.hypot(p[:, 0], p[:, 1]) - 0.5 * self.size[0]
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        # rotate the points into the box's frame (inverse rotation)
        lx = np.abs(c * p[:, 0] + s * p[:, 1]) - 0.5 * self.size[0]
        ly = np.abs(-s * p[:, 0] + c * p[:, 1]) - 0.5 * self.size[1]
        outside = np.hypot(np.maximum(lx, 0.0), np.maximum(ly, 0.0))
        inside = np.minimum(np.maximum(lx, ly), 0.0)
        return outside + inside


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

    def signed_distance(self, points: np.ndarray) -> np.ndarray:
        """Distance (m) from each (N, 2) point to the nearest obstacle, negative inside one.

        ``inf`` everywhere for a world without obstacles.
        """
        pts = np.asarray(points, dtype=float).reshape(-1, 2)
        d = np.full(len(pts), np.inf)
        box_c, box_half, box_cs, cyl_c, cyl_r = self._distance_arrays
        if len(box_c):  # every box at once: (N, B) in the boxes' own frames
            dx = pts[:, None, 0] - box_c[None, :, 0]
            dy = pts[:, None, 1] - box_c[None, :, 1]
            lx = np.abs(box_cs[:, 0] * dx + box_cs[:, 1] * dy) - box_half[:, 0]
            ly = np.abs(-box_cs[:, 1] * dx + box_cs[:, 0] * dy) - box_half[:, 1]
            sd = np.hypot(np.maximum(lx, 0.0), np.maximum(ly, 0.0)) + np.minimum(np.maximum(lx, ly), 0.0)
            np.minimum(d, sd.min(axis=1), out=d)
        if len(cyl_c):
            sd = np.hypot(pts[:, None, 0] - cyl_c[None, :, 0], pts[:, None, 1] - cyl_c[None, :, 1]) - cyl_r
            np.minimum(d, sd.min(axis=1), out=d)
        return d

    @functools.cached_property
    def _distance_arrays(self) -> tuple[np.ndarray, ...]:
        # the obstacles as flat arrays, built once per World, for the vectorised distance
        boxes = [o for o in self.obstacles if o.shape == "box"]
        cyls = [o for o in self.obstacles if o.shape == "cylinder"]
        box_c = np.array([o.center for o in boxes], dtype=float).reshape(-1, 2)
        box_half = 0.5 * np.array([o.size for o in boxes], dtype=float).reshape(-1, 2)
        box_cs = np.array([(math.cos(o.yaw), math.sin(o.yaw)) for o in boxes], dtype=float).reshape(-1, 2)
        cyl_c = np.array([o.center for o in cyls], dtype=float).reshape(-1, 2)
        cyl_r = 0.5 * np.array([o.size[0] for o in cyls], dtype=float)
        return box_c, box_half, box_cs, cyl_c, cyl_r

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
        _check_pose_free(self.source, "goal", g, self.bounds, self.obstacles)
        return dataclasses.replace(self, goal=g)

    def with_start(self, start: tuple[float, float, float]) -> World:
        """The same world with another start pose (x, y, heading rad), checked like a file's start."""
        s = (float(start[0]), float(start[1]), float(start[2]))
        if not all(math.isfinite(v) for v in s):
            raise WorldError(f"{self.source}: start: expected finite numbers, got {list(s)}")
        _check_pose_free(self.source, "start", s[:2], self.bounds, self.obstacles)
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
    try:
        raw = tomllib.loads(data.decode("utf-8"))
    except UnicodeDecodeError as exc:
        raise WorldError(f"{label}: not UTF-8 text ({exc.reason} at byte {exc.start})") from None
    except tomllib.TOMLDecodeError as exc:
        raise WorldError(f"{label}: TOML syntax error: {exc}") from None
    _check_keys(label, "", raw, _TOP_KEYS)
    layer = _Layer(label, data, raw, default_name)
    if "extends" not in raw:
        return [layer]
    ext = raw["extends"]
    if not isinstance(ext, str) or not ext:
        raise WorldError(f"{label}: extends: expected a built-in world name or a path, got {ext!r}")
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

    for layer in layers:
        raw, lab = layer.raw, layer.label
        # name and description describe one file: a variant does not inherit its base's
        if "name" in raw:
            checked = _string(lab, "name", raw["name"])
            if layer is top:
                name = checked
        if "description" in raw:
            checked = _string(lab, "description", raw["description"], allow_empty=True)
            if layer is top:
                description = checked
        if "bounds" in raw:
            bounds = _rect(lab, "bounds", raw["bounds"])
            where["bounds"] = lab
        if "goal_radius" in raw:
            goal_radius = _number(lab, "goal_radius", raw["goal_radius"], positive=True)
        if "start" in raw:
            t = _table(lab, "start", raw["start"], _START_KEYS, required=_START_KEYS)
            start = (_number(lab, "start.x", t["x"]), _number(lab, "start.y", t["y"]),
                     math.radians(_number(lab, "start.heading_deg", t["heading_deg"])))
            where["start"] = lab
        if "goal" in raw:
            t = _table(lab, "goal", raw["goal"], _GOAL_KEYS, required=_GOAL_KEYS)
            goal = (_number(lab, "goal.x", t["x"]), _number(lab, "goal.y", t["y"]))
            where["goal"] = lab
        if "regions" in raw:
            regs = raw["regions"]
            if not isinstance(regs, dict):
                raise WorldError(f"{lab}: regions: expected a table of name = [xmin, ymin, xmax, ymax], got {regs!r}")
            for rname, rect in regs.items():
                regions[rname] = _rect(lab, f"regions.{rname}", rect)
                region_where[rname] = lab
        if "remove" in raw:
            rem = raw["remove"]
            if not isinstance(rem, list) or not all(isinstance(r, str) for r in rem):
                raise WorldError(f"{lab}: remove: expected a list of obstacle names, got {rem!r}")
            names = [o.name for o, _, _ in obstacles]
            for r in rem:
                if r not in names:
                    raise WorldError(f"{lab}: remove: no obstacle {r!r} in the base world{_suggest(r, names)}")
            obstacles = [t for t in obstacles if t[0].name not in rem]
        if "obstacle" in raw:
            obs = raw["obstacle"]
            if not isinstance(obs, list):
                raise WorldError(f"{lab}: obstacle: expected an array of tables ([[obstacle]]), got {obs!r}")
            for i, ob_raw in enumerate(obs):
                ob = _obstacle(lab, i, ob_raw)
                for other, olab, oi in obstacles:
                    if other.name == ob.name:
                        raise WorldError(f"{lab}: obstacle[{i}].name: duplicate name {ob.name!r}"
                                         f" (also obstacle[{oi}] of {olab})")
                obstacles.append((ob, lab, i))

    for key, value in (("bounds", bounds), ("start", start), ("goal", goal)):
        if value is None:
            raise WorldError(f"{top.label}: {key}: missing (required, here or in the world it extends)")
    assert bounds is not None and start is not None and goal is not None
    xmin, ymin, xmax, ymax = bounds
    for ob, lab, i in obstacles:
        fp = ob.footprint()
        if (fp[:, 0].min() < xmin - _TOL or fp[:, 0].max() > xmax + _TOL
                or fp[:, 1].min() < ymin - _TOL or fp[:, 1].max() > ymax + _TOL):
            raise WorldError(f"{lab}: obstacle[{i}] \"{ob.name}\": footprint x∈[{fp[:, 0].min():.3g}, "
                             f"{fp[:, 0].max():.3g}], y∈[{fp[:, 1].min():.3g}, {fp[:, 1].max():.3g}] "
                             f"is outside the bounds {list(bounds)} (set in {where['bounds']})")
    for rname, rect in regions.items():
        if rect[0] < xmin - _TOL or rect[1] < ymin - _TOL or rect[2] > xmax + _TOL or rect[3] > ymax + _TOL:
            raise WorldError(f"{region_where[rname]}: regions.{rname}: {list(rect)} is outside the bounds {list(bounds)}")
    obstacle_tuple = tuple(o for o, _, _ in obstacles)
    _check_pose_free(where["start"], "start", start[:2], bounds, obstacle_tuple)
    _check_pose_free(where["goal"], "goal", goal, bounds, obstacle_tuple)
    return World(name=name, source=source, sha256=digest, bounds=bounds, obstacles=obstacle_tuple,
                 start=start, goal=goal, goal_radius=goal_radius, regions=regions, description=description)


def _check_pose_free(label: str, key: str, xy: tuple[float, float],
                     bounds: tuple[float, float, float, float], obstacles: tuple[Obstacle, ...]) -> None:
    x, y = xy
    xmin, ymin, xmax, ymax = bounds
    if not (xmin <= x <= xmax and ymin <= y <= ymax):
        raise WorldError(f"{label}: {key}: ({x:g}, {y:g}) is outside the bounds {list(bounds)}")
    p = np.array([[x, y]])
    for ob in obstacles:
        d = float(ob.signed_distance(p)[0])
        if d < ROBOT_RADIUS:
            what = "inside" if d < 0 else f"{d:.3f} m from"
            raise WorldError(f"{label}: {key}: ({x:g}, {y:g}) is {what} obstacle {ob.name!r}; "
                             f"the robot (radius {ROBOT_RADIUS} m) could not stand there")


def _obstacle(lab: str, i: int, raw: Any) -> Obstacle:
    if not isinstance(raw, dict):
        raise WorldError(f"{lab}: obstacle[{i}]: expected a table, got {raw!r}")
    where = f"obstacle[{i}]"
    if isinstance(raw.get("name"), str) and raw["name"]:
        where += f' "{raw["name"]}"'
    _check_keys(lab, where, raw, _OBSTACLE_KEYS)
    for key in ("name", "kind", "center"):
        if key not in raw:
            raise WorldError(f"{lab}: {where}: missing key {key!r}")
    name = _string(lab, f"{where}.name", raw["name"])
    kind = _choice(lab, f"{where}.kind", raw["kind"], KINDS)
    shape = _choice(lab, f"{where}.shape", raw.get("shape", "box"), SHAPES)
    center = _pair(lab, f"{where}.center", raw["center"], positive=False)
    if shape == "box":
        if "diameter" in raw:
            raise WorldError(f"{lab}: {where}.diameter: only for shape = \"cylinder\"; a box takes size = [length, width]")
        if "size" not in raw:
            raise WorldError(f"{lab}: {where}: missing key 'size' (a box takes size = [length, width] in m)")
        size = _pair(lab, f"{where}.size", raw["size"], positive=True)
    else:
        if "size" in raw:
            raise WorldError(f"{lab}: {where}.size: only for shape = \"box\"; a cylinder takes diameter = D")
        if "diameter" not in raw:
            raise WorldError(f"{lab}: {where}: missing key 'diameter' (a cylinder takes diameter = D in m)")
        d = _number(lab, f"{where}.diameter", raw["diameter"], positive=True)
        size = (d, d)
    height = _number(lab, f"{where}.height", raw.get("height", DEFAULT_HEIGHT[kind]), positive=True)
    yaw = math.radians(_number(lab, f"{where}.yaw_deg", raw.get("yaw_deg", 0.0)))
    return Obstacle(name=name, kind=kind, shape=shape, center=center, size=size, height=height, yaw=yaw)


# -- small typed readers: each raises one line naming file and key ------------------------

def _suggest(word: str, choices: Any) -> str:
    close = difflib.get_close_matches(word, list(choices), n=1, cutoff=0.6)
    return f"; did you mean {close[0]!r}?" if close else ""


def _check_keys(lab: str, where: str, table: dict[str, Any], known: tuple[str, ...]) -> None:
    for key in table:
        if key not in known:
            path = f"{where}.{key}" if where else key
            raise WorldError(f"{lab}: {path}: unknown key{_suggest(key, known)}")


def _table(lab: str, key: str, value: Any, known: tuple[str, ...], required: tuple[str, ...]) -> dict[str, Any]:
    if not isinstance(value, dict):
        raise WorldError(f"{lab}: {key}: expected a table ({', '.join(known)}), got {value!r}")
    _check_keys(lab, key, value, known)
    for r in required:
        if r not in value:
            raise WorldError(f"{lab}: {key}: missing key {r!r}")
    return value


def _string(lab: str, key: str, value: Any, *, allow_empty: bool = False) -> str:
    if not isinstance(value, str) or (not value and not allow_empty):
        raise WorldError(f"{lab}: {key}: expected a non-empty string, got {value!r}")
    return value


def _choice(lab: str, key: str, value: Any, choices: tuple[str, ...]) -> str:
    if not isinstance(value, str) or value not in choices:
        hint = _suggest(value, choices) if isinstance(value, str) else ""
        raise WorldError(f"{lab}: {key}: expected one of {', '.join(choices)}, got {value!r}{hint}")
    return value


def _is_number(v: Any) -> bool:
    # TOML booleans arrive as Python bools, which are ints: refuse them explicitly
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _number(lab: str, key: str, value: Any, *, positive: bool = False) -> float:
    if not _is_number(value) or not math.isfinite(value) or (positive and value <= 0):
        kind = "a positive number" if positive else "a finite number"
        raise WorldError(f"{lab}: {key}: expected {kind}, got {value!r}")
    return float(value)


def _pair(lab: str, key: str, value: Any, *, positive: bool) -> tuple[float, float]:
    ok = (isinstance(value, list) and len(value) == 2 and all(_is_number(v) and math.isfinite(v) for v in value)
          and (not positive or all(v > 0 for v in value)))
    if not ok:
        kind = "two positive numbers" if positive else "two finite numbers"
        raise WorldError(f"{lab}: {key}: expected {kind}, got {value!r}")
    return (float(value[0]), float(value[1]))


def _rect(lab: str, key: str, value: Any) -> tuple[float, float, float, float]:
    ok = isinstance(value, list) and len(value) == 4 and all(_is_number(v) and math.isfinite(v) for v in value)
    if not ok or not (value[0] < value[2] and value[1] < value[3]):
        raise WorldError(f"{lab}: {key}: expected [xmin, ymin, xmax, ymax] with xmin < xmax and ymin < ymax, got {value!r}")
    return (float(value[0]), float(value[1]), float(value[2]), float(value[3]))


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
