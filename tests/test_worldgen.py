"""Generated office worlds: determinism, validity over 200 seeds, the family's properties,
``gen:N`` loading and ``teseo-bullet world generate``."""

from __future__ import annotations

import hashlib
import math
import os
import subprocess
import sys
from collections import Counter

import numpy as np
import pytest

from teseo_bullet import worldgen
from teseo_bullet.cli import main as cli_main
from teseo_bullet.errors import ConfigError, WorldError
from teseo_bullet.planning import free_mask, point_free, shortest_path
from teseo_bullet.world import ROBOT_RADIUS, World, load_world, load_world_text
from teseo_bullet.worldgen import IR_RING_HEIGHT, GeneratorConfig, generate_toml, generate_world, narrow_gaps, piece_of

SEEDS = range(200)
CELL = 0.1  # the generator's planner cell
ROUTE_RADIUS = ROBOT_RADIUS + 0.15  # the robot plus the safety distance on each side
IR_HEIGHT = IR_RING_HEIGHT  # 0.67 m above the floor (docs/robot.md)
SONAR_HEIGHT = 0.73  # m, the sonar ring (docs/robot.md)


@pytest.fixture(scope="module")
def draws() -> dict[int, tuple[str, int]]:
    """Seed -> (world file, the number of draws it took; 0 for the fallback world)."""
    return {seed: worldgen._generate(seed, GeneratorConfig()) for seed in SEEDS}


@pytest.fixture(scope="module")
def family(draws) -> dict[int, tuple[str, World]]:
    return {seed: (text, load_world_text(text, f"gen-{seed}")) for seed, (text, _) in draws.items()}


# -- determinism -------------------------------------------------------------------------------

def test_same_seed_same_bytes(family):
    for seed in range(0, 200, 40):
        assert generate_toml(seed) == family[seed][0]
    assert len({text for text, _ in family.values()}) == len(SEEDS)  # and different seeds differ


def test_same_bytes_in_another_process_with_another_hash_seed(family):
    code = ("import hashlib, sys; from teseo_bullet.worldgen import generate_toml; "
            "sys.stdout.write(hashlib.sha256(generate_toml(17).encode()).hexdigest())")
    env = dict(os.environ, PYTHONHASHSEED="12345")
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True).stdout
    assert out == hashlib.sha256(family[17][0].encode()).hexdigest()


def test_coordinates_are_millimetres(family):
    text = family[3][0]
    for line in text.splitlines():
        if line.startswith(("center", "size", "bounds", "diameter", "x =", "y =")) or "= [" in line:
            for tok in line.split("=", 1)[1].strip(" []").split(","):
                v = float(tok)
                assert abs(v * 1000 - round(v * 1000)) < 1e-6, line


# -- validity -------------------------------------------------------------------------------------

def test_every_world_is_valid(family):
    for seed, (_, w) in family.items():
        assert w.name == f"gen-{seed}" and w.description.startswith("Generated ")
        assert set(w.regions) in ({"office", "corridor", "probe"}, {"office", "room2", "probe"})
        start, goal = np.array([w.start[:2]]), np.array([w.goal])
        # the start: in the office, 0.3 m of free space round the robot
        x0, y0, x1, y1 = w.regions["office"]
        assert x0 < w.start[0] < x1 and y0 < w.start[1] < y1, seed
        assert w.signed_distance(start)[0] >= ROBOT_RADIUS + 0.3 - 1e-9, seed
        assert point_free(w, goal)[0], seed
        # every path is at least the straight line, and that is >= 6 m
        assert math.dist(w.start[:2], w.goal) >= 6.0, seed
        # a route for the robot plus the safety distance on both sides, on the planner's grid
        assert free_mask(w, goal[:, 0], goal[:, 1], ROUTE_RADIUS, reachable=True, cell=CELL)[0, 0], seed


def test_the_planner_finds_the_route(family):
    for seed in range(0, 200, 10):
        w = family[seed][1]
        wide = shortest_path(w, w.start[:2], w.goal, robot_radius=ROUTE_RADIUS, cell=CELL)
        assert wide.length >= 6.0, seed
    for seed in range(0, 200, 40):
        w = family[seed][1]
        assert shortest_path(w, w.start[:2], w.goal, cell=CELL).length >= 6.0, seed


def test_unreachable_ground_is_solid(family):
    # a grid unlike the generator's (offset, 0.13 m): every point of the bounds where the robot
    # could stand with the probe grid's clearance (0.25 m) lies in the probe region and is reachable
    for seed, (_, w) in family.items():
        bx0, by0, bx1, by1 = w.bounds
        xs, ys = np.arange(bx0 + 0.07, bx1, 0.13), np.arange(by0 + 0.07, by1, 0.13)
        gx, gy = np.meshgrid(xs, ys)
        pts = np.column_stack([gx.ravel(), gy.ravel()])
        free = point_free(w, pts, 0.25)
        px0, py0, px1, py1 = w.regions["probe"]
        inside = (pts[:, 0] >= px0) & (pts[:, 0] <= px1) & (pts[:, 1] >= py0) & (pts[:, 1] <= py1)
        assert not (free & ~inside).any(), (seed, pts[free & ~inside][:3])
        reach = free_mask(w, xs, ys, ROBOT_RADIUS, reachable=True, cell=CELL).ravel()
        assert not (free & ~reach).any(), (seed, pts[free & ~reach][:3])


def test_no_world_needs_the_fallback(draws):
    attempts = Counter(n for _, n in draws.values())
    assert 0 not in attempts and max(attempts) <= 20  # measured: at most 11 draws


def test_the_fallback_world_is_valid(monkeypatch):
    cfg = GeneratorConfig()
    draw = worldgen._draw_layout
    # every draw of the seed fails; the fallback's own draws (a 5 m office) go through
    monkeypatch.setattr(worldgen, "_draw_layout",
                        lambda rng, c, traits: draw(rng, c, traits) if c.office_length == (5.0, 5.0) else None)
    text, attempts = worldgen._generate(5, cfg)
    assert attempts == 0
    w = load_world_text(text, "fallback")
    assert worldgen._valid(w, cfg)
    assert len({piece_of(o.name) for o in w.obstacles} - {""}) >= cfg.pieces[0]


# -- the family ---------------------------------------------------------------------------------

def test_office_door_and_beyond(family):
    for seed, (_, w) in family.items():
        x0, y0, x1, y1 = w.regions["office"]
        posts = [o for o in w.obstacles if o.kind == "door_frame"]
        assert len(posts) == 2
        horizontal = posts[0].center[1] == posts[1].center[1]  # the door is in a north or south wall
        along, across = (x1 - x0, y1 - y0) if horizontal else (y1 - y0, x1 - x0)
        assert 4.0 <= along <= 6.0 and 3.0 <= across <= 5.0, seed
        walls = [o for o in w.obstacles if o.name.startswith(("office_wall", "door_wall"))]
        assert len(walls) == 5 and all(min(o.size) == pytest.approx(0.1) for o in walls), seed
        assert all(sorted(o.size) == pytest.approx([0.05, 0.16]) for o in posts), seed
        axis = 0 if horizontal else 1
        clear = abs(posts[0].center[axis] - posts[1].center[axis]) - 0.05
        assert 0.85 - 1e-9 <= clear <= 1.1 + 1e-9, seed
        if "corridor" in w.regions:
            cx0, cy0, cx1, cy1 = w.regions["corridor"]
            width, length = (cy1 - cy0, cx1 - cx0) if horizontal else (cx1 - cx0, cy1 - cy0)
            assert 1.5 <= width <= 2.2 and 5.0 <= length <= 10.0, seed
            # the goal: 0.5 m before the end farther from the door
            door = 0.5 * (posts[0].center[axis] + posts[1].center[axis])
            lo, hi = (cx0, cx1) if horizontal else (cy0, cy1)
            far = hi if abs(hi - door) > abs(lo - door) else lo
            assert abs(far - w.goal[axis]) == pytest.approx(0.5), seed


def test_the_sensor_heights_are_the_robot_description_s():
    import pybullet
    from pybullet_utils.bullet_client import BulletClient

    from teseo_bullet._resources import urdf_path

    client = BulletClient(pybullet.DIRECT)
    try:
        body = client.loadURDF(str(urdf_path()))
        z = {client.getJointInfo(body, j)[12].decode(): client.getLinkState(body, j)[4][2]
             for j in range(client.getNumJoints(body))}
    finally:
        client.disconnect()
    assert z["ir_00"] == pytest.approx(IR_RING_HEIGHT, abs=1e-6)
    assert z["sonar_00"] == pytest.approx(SONAR_HEIGHT, abs=1e-6)


def test_furniture(family):
    counts, pockets, narrow, low, room2 = [], 0, 0, 0, 0
    for seed, (_, w) in family.items():
        pieces = Counter(piece_of(o.name) for o in w.obstacles if piece_of(o.name))
        counts.append(len(pieces))
        x0, y0, x1, y1 = w.regions["office"]
        for o in w.obstacles:
            if piece_of(o.name):  # furniture stands in the office
                fp = o.footprint()
                assert fp[:, 0].min() >= x0 - 1e-3 and fp[:, 0].max() <= x1 + 1e-3, (seed, o.name)
                assert fp[:, 1].min() >= y0 - 1e-3 and fp[:, 1].max() <= y1 + 1e-3, (seed, o.name)
                # either seen by both rings or by neither: low ones are felt by the bumpers only
                assert o.height > SONAR_HEIGHT or o.height < IR_HEIGHT, (seed, o.name)
        pockets += any("_pocket_" in o.name for o in w.obstacles)
        narrow += bool(narrow_gaps(w))
        low += any(piece_of(o.name) and o.height < IR_HEIGHT for o in w.obstacles)
        room2 += "room2" in w.regions
        assert f"{len(pieces)} pieces" in w.description, seed
    n = len(SEEDS)
    assert min(counts) >= 3 and max(counts) <= 8
    assert len(set(counts)) == 6  # every count from 3 to 8 occurs
    assert 0.3 * n <= pockets <= 0.7 * n
    assert narrow >= 0.8 * n  # measured: 196 of 200
    assert low >= 0.6 * n  # measured: 167 of 200
    assert 0.15 * n <= room2 <= 0.45 * n


def test_the_pocket_faces_the_start_on_the_line_to_the_goal(family):
    for seed, (_, w) in family.items():
        parts = [o for o in w.obstacles if "_pocket_" in o.name]
        if not parts:
            continue
        assert len(parts) == 3, seed
        back = next(o for o in parts if o.name.endswith("_back"))
        arms = [o for o in parts if "_arm_" in o.name]
        # the straight line from the start to the goal enters the pocket: it has points inside
        # the U's bounding box and outside its three boxes
        x0 = min(o.footprint()[:, 0].min() for o in parts)
        x1 = max(o.footprint()[:, 0].max() for o in parts)
        y0 = min(o.footprint()[:, 1].min() for o in parts)
        y1 = max(o.footprint()[:, 1].max() for o in parts)
        s, g = np.array(w.start[:2]), np.array(w.goal)
        line = s + np.linspace(0.0, 1.0, 2001)[:, None] * (g - s)
        in_box = (line[:, 0] > x0) & (line[:, 0] < x1) & (line[:, 1] > y0) & (line[:, 1] < y1)
        free = np.all([o.signed_distance(line) > 0 for o in parts], axis=0)
        assert (in_box & free).any(), seed
        # and the mouth faces the start: the back is the far side
        mouth = np.mean([a.center for a in arms], axis=0)
        assert math.dist(s, back.center) > math.dist(s, mouth), seed


def test_office_env_takes_a_generated_world():
    from teseo_bullet.envs.office import OfficeEnv

    env = OfficeEnv(world="gen:3")
    try:
        assert env.world.source == "gen:3"
        _, info = env.reset(seed=0, options={"random_start": True})
        x0, y0, x1, y1 = env.world.regions["office"]
        assert x0 < info["x"] < x1 and y0 < info["y"] < y1
    finally:
        env.close()


# -- loading and the command line ------------------------------------------------------------------

def test_load_world_gen_spec(family):
    w = load_world("gen:3")
    assert w.source == "gen:3" and w.name == "gen-3"
    assert w.sha256 == hashlib.sha256(family[3][0].encode()).hexdigest()
    assert w.obstacles == family[3][1].obstacles and w == generate_world(3)
    # what a dataset stores loads back to the same world
    assert load_world_text(w.to_toml(), w.name).obstacles == w.obstacles


@pytest.mark.parametrize("spec", ["gen:-1", "gen:abc", "gen:", "gen:1.5", "gen: 3", "gen:٣"])
def test_bad_gen_specs(spec):
    with pytest.raises(WorldError, match="expected gen:N with N a non-negative integer") as exc:
        load_world(spec)
    assert repr(spec) in str(exc.value) and "\n" not in str(exc.value)


def test_bad_config_and_seed():
    for kwargs, word in [({"office_length": (6.0, 4.0)}, "office_length"), ({"pocket_probability": 1.5}, "pocket"),
                         ({"pieces": (3.0, 8)}, "pieces"), ({"world_attempts": 0}, "world_attempts"),
                         ({"door_clear": (0.5, 0.6)}, "door_clear"), ({"wall_thickness": -0.1}, "wall_thickness"),
                         ({"low_height": (0.3, 0.7)}, "low_height"), ({"narrow_gap": (0.3, 0.7)}, "narrow_gap"),
                         ({"corridor_length": (1.0, 2.0)}, "corridor_length")]:
        with pytest.raises(ConfigError, match=word) as exc:
            GeneratorConfig(**kwargs)
        assert "\n" not in str(exc.value)
    for seed in (-1, 1.0, True, "3"):
        with pytest.raises(ConfigError, match="seed"):
            generate_toml(seed)


def test_a_config_changes_the_world_and_is_named_in_the_file():
    text = generate_toml(4, GeneratorConfig(pocket_probability=1.0, room2_probability=0.0))
    w = load_world_text(text, "x")
    assert "corridor" in w.regions and any("_pocket_" in o.name for o in w.obstacles)
    assert "# GeneratorConfig(room2_probability=0.0, pocket_probability=1.0)" in text


def test_cli_generate_stdout_and_out(tmp_path, capsys):
    assert cli_main(["world", "generate", "--seed", "5"]) == 0
    assert capsys.readouterr().out == generate_toml(5)
    out = tmp_path / "g5.toml"
    assert cli_main(["world", "generate", "--seed", "5", "--out", str(out)]) == 0
    assert out.read_text(encoding="utf-8") == generate_toml(5)
    capsys.readouterr()
    out.write_text("keep me", encoding="utf-8")
    assert cli_main(["world", "generate", "--seed", "6", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "already exists" in err and err.count("\n") == 1
    assert out.read_text(encoding="utf-8") == "keep me"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["g5.toml"]  # no temporary left behind
    assert cli_main(["world", "generate"]) == 2
    assert "--seed N is required" in capsys.readouterr().err
    assert cli_main(["world", "office", "--seed", "3"]) == 2


def test_cli_world_gen_map(tmp_path, capsys):
    png = tmp_path / "g2.png"
    assert cli_main(["world", "gen:2", "--cell", "0.1", "--map", str(png)]) == 0
    out = capsys.readouterr().out
    assert "gen-2  (gen:2)" in out and "shortest" in out and png.stat().st_size > 0


def test_cli_generate_a_picture_of_several_worlds(tmp_path, capsys):
    png = tmp_path / "family.png"
    assert cli_main(["world", "generate", "--seed", "4", "--count", "2", "--map", str(png), "--cell", "0.1",
                     "--dpi", "40"]) == 0
    assert "gen-4 .. gen-5" in capsys.readouterr().out
    assert png.read_bytes().startswith(b"\x89PNG")
    assert cli_main(["world", "generate", "--seed", "4", "--count", "2"]) == 2
    assert cli_main(["world", "generate", "--seed", "4", "--count", "0", "--map", str(png)]) == 2


def test_the_runner_stores_a_generated_world():
    from teseo_bullet.experiments.config import TeseoConfig, experiment_config
    from teseo_bullet.experiments.runner import world_entries

    tree = TeseoConfig(experiment=experiment_config("paper", runs=1, trials=1, world="gen:3"))
    entry = world_entries(tree)["gen:3"]
    assert entry["name"] == "gen-3"
    assert load_world_text(entry["text"], entry["name"]).obstacles == load_world("gen:3").obstacles
