"""World files: loading, validation messages, extends, built-ins, round trip, exports, CLI."""

from __future__ import annotations

import argparse
import hashlib
import math
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from teseo_bullet.errors import TeseoError, WorldError
from teseo_bullet.planning import free_mask, shortest_path
from teseo_bullet.world import ROBOT_RADIUS, Obstacle, World, load_world, load_world_text

BASE = """\
name = "t"
bounds = [0.0, 0.0, 6.0, 4.0]

[start]
x = 1.0
y = 1.0
heading_deg = 0.0

[goal]
x = 5.0
y = 3.0

[regions]
room = [0.0, 0.0, 6.0, 4.0]

[[obstacle]]
name = "crate"
kind = "box"
center = [3.0, 2.0]
size = [1.0, 0.5]

[[obstacle]]
name = "pillar"
kind = "furniture"
shape = "cylinder"
center = [5.0, 1.0]
diameter = 0.4
"""


def _write(tmp_path, text, name="bad.toml"):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def test_base_text_loads_with_the_values_written():
    w = load_world_text(BASE, "t")
    assert w.name == "t" and w.source == "t.toml"
    assert w.bounds == (0.0, 0.0, 6.0, 4.0)
    assert w.start == (1.0, 1.0, 0.0) and w.goal == (5.0, 3.0)
    assert w.goal_radius == 0.25  # the default, SPEC §1
    assert w.regions == {"room": (0.0, 0.0, 6.0, 4.0)}
    crate, pillar = w.obstacles
    assert crate == Obstacle("crate", "box", "box", (3.0, 2.0), (1.0, 0.5), 0.8, 0.0)
    assert pillar.shape == "cylinder" and pillar.size == (0.4, 0.4) and pillar.height == 0.9
    assert w.sha256 == hashlib.sha256(BASE.encode()).hexdigest()


# (replace this, with that) -> substrings the one-line message must contain
BAD = [
    ('[goal]', '[gaol]', ['gaol: unknown key', "did you mean 'goal'?"]),
    ('name = "crate"\n', 'name = "crate"\nheigth = 1.0\n', ['obstacle[0] "crate".heigth: unknown key', "did you mean 'height'?"]),
    ('[start]\nx = 1.0', '[start]\nxx = 1.0', ['start.xx: unknown key', "did you mean 'x'?"]),
    ('y = 3.0\n', '', ["goal: missing key 'y'"]),
    ('bounds = [0.0, 0.0, 6.0, 4.0]\n', '', ['bounds: missing']),
    ('kind = "box"\n', '', ['obstacle[0] "crate"' + ": missing key 'kind'"]),
    ('size = [1.0, 0.5]', 'size = [1.2, -0.6]', ['obstacle[0] "crate"' + ".size: expected two positive numbers, got [1.2, -0.6]"]),
    ('size = [1.0, 0.5]', 'size = [1.0]', ['obstacle[0] "crate"' + ".size: expected two positive numbers"]),
    ('size = [1.0, 0.5]', 'size = "big"', ['obstacle[0] "crate"' + ".size: expected two positive numbers, got 'big'"]),
    ('center = [3.0, 2.0]', 'center = [nan, 2.0]', ['obstacle[0] "crate"' + ".center: expected two finite numbers"]),
    ('diameter = 0.4', 'diameter = 0.4\nheight = inf', ['obstacle[1] "pillar"' + ".height: expected a positive number, got inf"]),
    ('diameter = 0.4', 'diameter = 0.4\nheight = -1.0', ['obstacle[1] "pillar"' + ".height: expected a positive number, got -1.0"]),
    ('bounds = [0.0, 0.0, 6.0, 4.0]', 'bounds = [0.0, 0.0, 6.0, 4.0]\ngoal_radius = true', ['goal_radius: expected a positive number, got True']),
    ('heading_deg = 0.0', 'heading_deg = "east"', ["start.heading_deg: expected a finite number, got 'east'"]),
    ('kind = "box"', 'kind = "boxx"', ['obstacle[0] "crate"' + ".kind: expected one of wall, door_frame, furniture, box", "did you mean 'box'?"]),
    ('shape = "cylinder"', 'shape = "sphere"', ['obstacle[1] "pillar"' + ".shape: expected one of box, cylinder"]),
    ('diameter = 0.4', 'size = [0.4, 0.4]', ['obstacle[1] "pillar".size: only for shape = "box"']),
    ('size = [1.0, 0.5]', 'diameter = 1.0', ['obstacle[0] "crate".diameter: only for shape = "cylinder"']),
    ('name = "pillar"', 'name = "crate"', ["obstacle[1].name: duplicate name 'crate'"]),
    ('name = "pillar"', 'name = ""', ['obstacle[1].name: expected a non-empty string']),
    ('center = [5.0, 1.0]', 'center = [5.9, 1.0]', ['obstacle[1] "pillar"' + ": footprint", 'is outside the bounds [0.0, 0.0, 6.0, 4.0]']),
    ('[start]\nx = 1.0\ny = 1.0', '[start]\nx = 3.0\ny = 2.1', ["start: (3, 2.1) is inside obstacle 'crate'", 'radius 0.23 m']),
    # 0.1 m from the crate: the centre is free but a 0.23 m robot could not stand there
    ('[start]\nx = 1.0\ny = 1.0', '[start]\nx = 2.4\ny = 2.0', ["start: (2.4, 2) is 0.100 m from obstacle 'crate'"]),
    ('[goal]\nx = 5.0', '[goal]\nx = 6.5', ['goal: (6.5, 3) is outside the bounds']),
    ('room = [0.0, 0.0, 6.0, 4.0]', 'room = [0.0, 0.0, -1.0, 4.0]', ['regions.room: expected [xmin, ymin, xmax, ymax] with xmin < xmax']),
    ('room = [0.0, 0.0, 6.0, 4.0]', 'room = [0.0, 0.0, 7.0, 4.0]', ['regions.room: [0.0, 0.0, 7.0, 4.0] is outside the bounds']),
    ('name = "t"', 'name = "t"\nextends = "offfice"', ["extends: unknown world 'offfice'", "did you mean 'office'?"]),
    ('name = "t"', 'name = "t"\nremove = ["crate"]', ["remove: no obstacle 'crate' in the base world"]),
    ('[regions]', '[regions\n', ['TOML syntax error', 'line 13']),
]


@pytest.mark.parametrize(("old", "new", "expected"), BAD, ids=[b[2][0][:40] for b in BAD])
def test_bad_world_file_gives_one_line_naming_file_and_key(tmp_path, old, new, expected):
    assert old in BASE
    path = _write(tmp_path, BASE.replace(old, new, 1))
    with pytest.raises(WorldError) as info:
        load_world(path)
    msg = str(info.value)
    assert "\n" not in msg
    assert msg.startswith(f"{path}: ")
    for part in expected:
        assert part in msg
    assert isinstance(info.value, TeseoError)


def test_unknown_builtin_name_suggests_the_close_one():
    with pytest.raises(WorldError, match=r"no such built-in world; did you mean 'office'\?"):
        load_world("ofice")
    with pytest.raises(WorldError, match="no such world file"):
        load_world("/nonexistent/x.toml")


def test_extends_cycle_is_reported(tmp_path):
    _write(tmp_path, BASE.replace('name = "t"', 'name = "a"\nextends = "b.toml"'), "a.toml")
    _write(tmp_path, 'extends = "a.toml"\n', "b.toml")
    with pytest.raises(WorldError, match=r"b.toml: extends: 'a.toml' makes a cycle"):
        load_world(tmp_path / "a.toml")


def test_extends_adds_removes_and_overrides(tmp_path):
    base = _write(tmp_path, BASE, "base.toml")
    child_text = ('extends = "base.toml"\nremove = ["pillar"]\n[goal]\nx = 5.3\ny = 1.0\n'
                  '[[obstacle]]\nname = "bin"\nkind = "box"\ncenter = [1.0, 3.0]\nsize = [0.3, 0.3]\n')
    child = _write(tmp_path, child_text, "child.toml")
    w = load_world(child)
    assert w.name == "child"  # a variant names itself, it does not inherit the base's name
    assert [o.name for o in w.obstacles] == ["crate", "bin"]
    assert w.goal == (5.3, 1.0) and w.start == (1.0, 1.0, 0.0)
    assert w.sha256 == hashlib.sha256(base.read_bytes() + child.read_bytes()).hexdigest()
    # the same text rebuilt with the folder it came from resolves the same chain
    again = load_world_text(child_text, "child", base_dir=tmp_path)
    assert again.obstacles == w.obstacles and again.sha256 == w.sha256
    # the goal (5.3, 1.0) would be 0.1 m from the removed pillar: without `remove` it is refused
    with pytest.raises(WorldError, match=r"child.toml: goal: \(5.3, 1\) is .* obstacle 'pillar'"):
        _write(tmp_path, child_text.replace('remove = ["pillar"]\n', ""), "child.toml")
        load_world(child)


def test_extends_a_builtin_and_errors_name_the_file_that_set_the_key(tmp_path):
    path = _write(tmp_path, 'extends = "office"\n[[obstacle]]\nname = "desk"\nkind = "box"\ncenter = [1.0, 1.0]\nsize = [0.5, 0.5]\n')
    with pytest.raises(WorldError, match=r"obstacle\[0\].name: duplicate name 'desk' \(also obstacle\[\d+\] of office.toml\)"):
        load_world(path)


@pytest.fixture(scope="module")
def builtins() -> dict[str, World]:
    return {name: load_world(name) for name in ("office", "office-box", "office-goal2")}


@pytest.fixture(scope="module")
def office_path(builtins):
    w = builtins["office"]
    return shortest_path(w, w.start[:2], w.goal)


def test_builtins_load_with_descriptions_and_regions(builtins):
    from teseo_bullet._resources import builtin_worlds

    assert builtin_worlds() == ["office", "office-box", "office-corner", "office-goal2", "office-v1", "office-v1-box", "office-v1-goal2"]
    for name, w in builtins.items():
        assert w.name == name and w.description
        assert {"office", "corridor", "probe"} <= set(w.regions)
        assert w.goal_radius == 0.25
    office = builtins["office"]
    assert office.regions["office"] == (0.0, 0.0, 4.5, 3.5)
    corridor = office.regions["corridor"]
    assert corridor[3] - corridor[1] == pytest.approx(1.8)  # SPEC §1: a 1.8 m corridor


@pytest.mark.parametrize("name", ["office", "office-box", "office-goal2"])
def test_builtin_shortest_path_is_9_to_11_m_and_fits_a_075_m_disc(builtins, name):
    w = builtins[name]
    plan = shortest_path(w, w.start[:2], w.goal)
    # SPEC §1's 9–11 m is the office's; office-goal2's goal, 4.3 m west of the door, is nearer (7.8 m)
    lo = 7.5 if name == "office-goal2" else 9.0
    assert lo <= plan.length <= 11.0
    # every gap on the way leaves >= 0.75 m: a disc of 0.75 m diameter still gets through
    wide = shortest_path(w, w.start[:2], w.goal, clearance=0.75 / 2 - ROBOT_RADIUS)
    assert wide.length < plan.length + 1.0


def test_office_door_frame_is_thin_and_the_straight_line_meets_the_desk(builtins, office_path):
    w = builtins["office"]
    frames = [o for o in w.obstacles if o.kind == "door_frame" and o.name.startswith("door_frame")]
    assert len(frames) == 2 and all(o.size[0] == 0.05 for o in frames)
    gap = (frames[1].center[0] - frames[1].size[0] / 2) - (frames[0].center[0] + frames[0].size[0] / 2)
    assert gap == pytest.approx(0.95)
    # heading straight for the goal: the first thing hit is the desk
    s, g = np.array(w.start[:2]), np.array(w.goal)
    t = np.linspace(0.0, 1.0, 4001)[:, None]
    line = s + t * (g - s)
    hit = next(i for i in range(len(line)) if w.signed_distance(line[i:i + 1])[0] < ROBOT_RADIUS)
    nearest = min(w.obstacles, key=lambda o: o.signed_distance(line[hit:hit + 1])[0])
    assert nearest.name == "desk"
    # the strip between the north wall and the cabinet, past the door, is a dead end: from
    # inside it the way to the goal goes back west to the door
    inside = (3.9, 3.1)
    assert free_mask(w, np.array([inside[0]]), np.array([inside[1]]), reachable=True)[0, 0]
    plan = shortest_path(w, inside, w.goal)
    assert plan.points[1][0] < frames[1].center[0]
    # the shortest path from the start goes round the desk's north end and through the door
    assert office_path.points[1][1] > w.obstacle("desk").center[1] + w.obstacle("desk").size[1] / 2


def test_office_v1_door_frame_is_thin_and_the_straight_line_leads_into_the_pocket():
    # facts of the first office, kept as office-v1 for comparison
    w = load_world("office-v1")
    frames = [o for o in w.obstacles if o.kind == "door_frame" and o.name.startswith("door_frame")]
    assert len(frames) == 2 and all(o.size[0] == 0.05 for o in frames)
    gap = (frames[1].center[0] - frames[1].size[0] / 2) - (frames[0].center[0] + frames[0].size[0] / 2)
    assert gap == pytest.approx(0.95)
    # heading straight for the goal: the first thing hit is the furniture pocket
    s, g = np.array(w.start[:2]), np.array(w.goal)
    t = np.linspace(0.0, 1.0, 4001)[:, None]
    line = s + t * (g - s)
    hit = next(i for i in range(len(line)) if w.signed_distance(line[i:i + 1])[0] < ROBOT_RADIUS)
    nearest = min(w.obstacles, key=lambda o: o.signed_distance(line[hit:hit + 1])[0])
    assert nearest.name in {"desk", "cabinet"}
    # the pocket is concave (its inside is blocked towards the goal) yet escapable (reachable)
    inside = (3.45, 1.15)
    assert free_mask(w, np.array([inside[0]]), np.array([inside[1]]), reachable=True)[0, 0]
    plan = shortest_path(w, inside, w.goal)
    assert plan.points[1][0] < 2.9  # the way out first goes back west, past the desk's end


def test_office_box_sits_on_the_office_shortest_path(builtins, office_path):
    box = builtins["office-box"].obstacle("box")
    assert box.kind == "box" and box.size == (0.5, 0.5)
    assert builtins["office"].regions["corridor"][1] < box.center[1] < builtins["office"].regions["corridor"][3]
    p = office_path.points
    t = np.linspace(0.0, 1.0, 200)[:, None]
    dense = np.concatenate([a + t * (b - a) for a, b in zip(p[:-1], p[1:])])
    assert box.signed_distance(dense).min() < 0.0  # the old shortest path runs through the box


def test_office_goal2_has_another_goal_same_obstacles(builtins):
    a, b = builtins["office"], builtins["office-goal2"]
    assert b.obstacles == a.obstacles and b.start == a.start
    assert math.dist(a.goal, b.goal) > 5.0


@pytest.mark.parametrize("name", ["office", "office-box", "office-goal2"])
def test_to_toml_round_trip_is_exact(builtins, name):
    w = builtins[name]
    text = w.to_toml()
    assert "extends" not in text
    back = load_world_text(text, w.name)
    assert back.name == w.name and back.description == w.description
    assert back.obstacles == w.obstacles and back.start == w.start and back.goal == w.goal
    assert back.bounds == w.bounds and back.regions == w.regions and back.goal_radius == w.goal_radius
    assert back.to_toml() == text
    assert back.sha256 == hashlib.sha256(text.encode()).hexdigest()


def test_to_toml_round_trip_keeps_awkward_angles_bit_for_bit():
    text = BASE.replace('size = [1.0, 0.5]', 'size = [1.0, 0.5]\nyaw_deg = 33.3').replace("heading_deg = 0.0", "heading_deg = -123.456789")
    w = load_world_text(text, "t")
    w2 = load_world_text(w.to_toml(), "t")
    assert w2.obstacles[0].yaw == w.obstacles[0].yaw == math.radians(33.3)
    assert w2.start[2] == w.start[2]


def test_footprints_are_ccw_polygons_at_the_right_place():
    w = load_world_text(BASE.replace('size = [1.0, 0.5]', 'size = [1.0, 0.5]\nyaw_deg = 90.0'), "t")
    (kind, crate), (kind2, pillar) = w.footprints()
    assert kind == "box" and kind2 == "furniture"
    # turned by 90°, the 1.0 m length lies along y
    np.testing.assert_allclose(crate, [[3.25, 1.5], [3.25, 2.5], [2.75, 2.5], [2.75, 1.5]], atol=1e-12)
    x, y = crate[:, 0], crate[:, 1]
    area = 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)
    assert area == pytest.approx(0.5)  # positive: counter-clockwise
    np.testing.assert_allclose(np.hypot(pillar[:, 0] - 5.0, pillar[:, 1] - 1.0), 0.2)


def test_signed_distance_is_exact_for_boxes_and_cylinders():
    w = load_world_text(BASE, "t")
    crate, pillar = w.obstacles
    pts = np.array([[3.0, 2.0], [4.0, 2.0], [4.5, 2.25 + 0.4], [3.0, 2.1]])
    np.testing.assert_allclose(crate.signed_distance(pts), [-0.25, 0.5, math.hypot(1.0, 0.4), -0.15])
    np.testing.assert_allclose(pillar.signed_distance(np.array([[5.0, 2.0]])), [0.8])


def test_with_goal_and_with_start_are_checked():
    w = load_world_text(BASE, "t")
    assert w.with_goal((1.0, 3.0)).goal == (1.0, 3.0)
    assert w.with_start((2.0, 3.0, 1.0)).start == (2.0, 3.0, 1.0)
    with pytest.raises(WorldError, match="goal: .* obstacle 'crate'"):
        w.with_goal((3.0, 2.0))
    with pytest.raises(WorldError, match="start: expected finite numbers"):
        w.with_start((1.0, float("nan"), 0.0))


def test_glb_export_loads_back_with_the_world_bounds(tmp_path, builtins):
    import trimesh

    w = builtins["office-box"]
    path = tmp_path / "w.glb"
    w.export_glb(path)
    scene = trimesh.load(path)
    assert isinstance(scene, trimesh.Scene)
    assert len(scene.geometry) == len(w.obstacles) + 1  # + the floor
    lo, hi = scene.bounds
    np.testing.assert_allclose(lo[:2], w.bounds[:2], atol=1e-5)
    np.testing.assert_allclose(hi[:2], w.bounds[2:], atol=1e-5)
    assert hi[2] == pytest.approx(max(o.height for o in w.obstacles), abs=1e-5)
    assert lo[2] == pytest.approx(-0.01, abs=1e-6)
    box = scene.geometry["box"] if "box" in scene.geometry else None
    assert box is not None
    np.testing.assert_allclose(box.bounds, [[6.25, 4.0, 0.0], [6.75, 4.5, 0.8]], atol=1e-5)


def _run_cli(argv):
    from teseo_bullet import world_cli

    parser = argparse.ArgumentParser()
    world_cli.configure(parser)
    return world_cli.main(parser.parse_args(argv))


def test_cli_prints_summary_and_writes_files(tmp_path, capsys):
    png, glb, toml = tmp_path / "m.png", tmp_path / "w.glb", tmp_path / "w.toml"
    assert _run_cli(["office", "--map", str(png), "--glb", str(glb), "--toml", str(toml)]) == 0
    out = capsys.readouterr().out
    assert "shortest   10." in out and "obstacles  28" in out
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert glb.read_bytes()[:4] == b"glTF"
    assert load_world(toml).obstacles == load_world("office").obstacles
    assert _run_cli(["--list"]) == 0
    assert "office-goal2" in capsys.readouterr().out


def test_cli_bad_file_raises_world_error(tmp_path):
    path = _write(tmp_path, BASE.replace("[goal]", "[gaol]"))
    with pytest.raises(WorldError, match="did you mean 'goal'"):
        _run_cli([str(path)])
    with pytest.raises(TeseoError, match="does not exist"):
        _run_cli(["office", "--map", str(tmp_path / "nope" / "m.png")])


def test_world_planning_plotting_never_import_pybullet():
    code = ("import sys; import teseo_bullet.world as w, teseo_bullet.planning as p, teseo_bullet.plotting, "
            "teseo_bullet.world_cli; x = w.load_world('office'); p.shortest_path(x, x.start[:2], x.goal); "
            "assert 'pybullet' not in sys.modules and 'matplotlib.pyplot' not in sys.modules, sorted(sys.modules)")
    subprocess.run([sys.executable, "-c", code], check=True)


@pytest.mark.parametrize("name", ["office", "office-box"])
def test_every_free_point_of_the_builtins_is_reachable(builtins, name):
    # what a probe grid relies on: obstacle-free means reachable from the start
    w = builtins[name]
    xs = np.arange(w.bounds[0], w.bounds[2], 0.1)
    ys = np.arange(w.bounds[1], w.bounds[3], 0.1)
    free = free_mask(w, xs, ys)
    assert free.sum() > 1500
    np.testing.assert_array_equal(free_mask(w, xs, ys, reachable=True), free)


_FINITE = {"allow_nan": False, "allow_infinity": False}


@settings(max_examples=60, deadline=None, derandomize=True)
@given(st.lists(st.tuples(st.floats(2.0, 8.0, **_FINITE), st.floats(2.0, 4.0, **_FINITE),
                          st.floats(0.01, 1.5, **_FINITE), st.floats(0.01, 1.5, **_FINITE),
                          st.floats(-720.0, 720.0, **_FINITE), st.booleans()), max_size=5),
       st.floats(-360.0, 360.0, **_FINITE))
def test_to_toml_round_trip_is_exact_for_any_numbers(obs, heading_deg):
    blocks = []
    for k, (x, y, sx, sy, yaw, cyl) in enumerate(obs):
        shape = f'shape = "cylinder"\ndiameter = {sx!r}' if cyl else f"size = [{sx!r}, {sy!r}]\nyaw_deg = {yaw!r}"
        blocks.append(f'[[obstacle]]\nname = "o{k}"\nkind = "box"\ncenter = [{x!r}, {y!r}]\n{shape}\n')
    text = ('bounds = [0.0, 0.0, 10.0, 6.0]\n[start]\nx = 0.5\ny = 0.5\n'
            f'heading_deg = {heading_deg!r}\n[goal]\nx = 9.5\ny = 5.5\n' + "".join(blocks))
    w = load_world_text(text, "p")
    back = load_world_text(w.to_toml(), "p")
    assert back.obstacles == w.obstacles and back.start == w.start and back.goal == w.goal
