"""OfficeEnv: the Gymnasium contract, determinism, action semantics, errors, and the reflexes' reach."""

import math
import subprocess
import sys
import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import teseo_bullet
from teseo_bullet.envs.cli import run_trial
from teseo_bullet.envs.office import OfficeEnv
from teseo_bullet.errors import ConfigError, WorldError
from teseo_bullet.task.reinforcement import b_estimate

INFO_KEYS = {
    "x", "y", "heading", "odo_x", "odo_y", "odo_heading", "goal_x", "goal_y", "goal_distance", "t",
    "collision", "emergency", "bumpers", "min_range", "facing_range", "reflex_action", "reflex_action_deg", "reflex",
    "b_estimate", "reached",
}


@pytest.fixture(scope="module")
def env():
    e = OfficeEnv()
    yield e
    e.close()


def drive(env, seed, n=25, actions=None):
    """(true x, y before each step and after the last, observations), reflex-driven by default."""
    obs, info = env.reset(seed=seed)
    poses, out = [(info["x"], info["y"])], [obs]
    for i in range(n):
        a = [info["reflex_action"]] if actions is None else [actions[i]]
        obs, z, term, trunc, info = env.step(a)
        poses.append((info["x"], info["y"]))
        out.append(obs)
        if term:
            break
    return np.asarray(poses), np.stack(out)


def rollout(env, seed, n=25, actions=None):
    return drive(env, seed, n, actions)[1]


@pytest.mark.parametrize("render_mode", [None, "rgb_array"])
def test_check_env_passes_without_warnings(render_mode):
    # The render check is skipped: it would also open render_mode="human", which needs a
    # display this machine lacks (and raises a clear error); rgb_array is tested below.
    e = OfficeEnv(render_mode=render_mode)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            check_env(e.unwrapped, skip_render_check=True)
    finally:
        e.close()


def test_registered_env_passes_check_env_and_the_passive_checker():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        e = gymnasium.make(teseo_bullet.ENV_ID)
        try:
            assert e.spec.max_episode_steps == 300
            check_env(e.unwrapped, skip_render_check=True)
            obs, info = e.reset(seed=1)  # the passive checker wrapper warns on any contract breach
            for _ in range(3):
                obs, z, term, trunc, info = e.step(np.array([info["reflex_action"]], dtype=np.float32))
        finally:
            e.close()


def test_spaces_and_info(env):
    assert env.observation_space.shape == (40,) and env.observation_space.dtype == np.float32
    assert env.action_space.shape == (1,) and env.action_space.low[0] == -1 and env.action_space.high[0] == 1
    obs, info = env.reset(seed=0)
    assert set(info) == INFO_KEYS and obs.dtype == np.float32 and env.observation_space.contains(obs)
    obs, z, term, trunc, info = env.step([0.0])
    assert set(info) == INFO_KEYS and -3.0 <= z <= 0.0 and trunc is False
    assert info["reflex_action"] == pytest.approx(info["reflex_action_deg"] / 180.0)
    assert info["reflex"] in ("avoid_collision", "move_to_goal", "track_boundary")
    assert info["b_estimate"] == pytest.approx(b_estimate(info["goal_distance"], float(obs[16])), abs=1e-12)
    assert info["goal_distance"] == pytest.approx(math.hypot(info["goal_x"] - info["odo_x"], info["goal_y"] - info["odo_y"]))


def test_without_noise_the_seed_does_not_matter():
    e = OfficeEnv(sensor_noise=0.0, odometry_noise=0.0)
    try:
        assert rollout(e, 1, 10).tobytes() == rollout(e, 2, 10).tobytes()
    finally:
        e.close()


def test_the_ir_reading_changes_the_ir_components_only_and_not_the_reflexes():
    """The intensity reading is the linear one's ranges re-coded; the reflexes decode the
    ranges back, so they drive the same route (noise off, 40 reflex steps)."""
    from teseo_bullet.envs.office import OfficeEnvConfig
    from teseo_bullet.task.situation import ir_component, ranges_m

    cfg = OfficeEnvConfig(ir_reading="intensity")
    lin = OfficeEnv(sensor_noise=0.0, odometry_noise=0.0)
    inten = OfficeEnv(sensor_noise=0.0, odometry_noise=0.0, config=cfg)
    try:
        a, b = rollout(lin, 0, 40), rollout(inten, 0, 40)
    finally:
        lin.close()
        inten.close()
    assert a.shape == b.shape
    np.testing.assert_array_equal(a[:, 16:], b[:, 16:])
    seen = a[:, :16] < 1.0
    assert seen.any() and not np.array_equal(a[:, :16], b[:, :16])
    for xa, xb in zip(a, b):
        ir_m, _ = ranges_m(xa)
        np.testing.assert_allclose(xb[:16], ir_component(ir_m, cfg.situation), atol=1e-6)
    np.testing.assert_array_equal(b[:, :16] < 1.0, seen)


def test_same_seed_same_observations_bit_for_bit(env):
    a = rollout(env, 7)
    b = rollout(env, 7)
    other = OfficeEnv()
    try:
        c = rollout(other, 7)
    finally:
        other.close()
    assert a.tobytes() == b.tobytes() == c.tobytes()
    assert rollout(env, 8).tobytes() != a.tobytes()  # sensor noise differs by seed


def test_nan_and_inf_actions_raise(env):
    env.reset(seed=0)
    with pytest.raises(ValueError, match="finite"):
        env.step([float("nan")])
    with pytest.raises(ValueError, match="finite"):
        env.step(np.array([np.inf], dtype=np.float32))


def test_out_of_range_actions_are_clipped(env):
    actions = [3.0, -7.0, 0.2]
    clipped = [1.0, -1.0, 0.2]
    assert rollout(env, 3, 3, actions).tobytes() == rollout(env, 3, 3, clipped).tobytes()


def test_action_is_relative_to_the_goal_direction_and_the_turret_faces_the_goal():
    # Exact sensing and odometry, in the open corridor, goal due east: α = +90° (action 0.5)
    # moves 0.25 m north; afterwards the turret points at the goal. The distances below are
    # of the first office's corridor (no door frame above that point), kept as office-v1.
    e = OfficeEnv(world="office-v1", sensor_noise=0.0, odometry_noise=0.0)
    try:
        gx, gy = e.world.goal
        obs, info = e.reset(seed=0, options={"start": (gx - 3.0, gy, 1.0)})
        assert (info["x"], info["y"]) == pytest.approx((gx - 3.0, gy))
        obs, z, term, trunc, info = e.step([0.5])
        assert info["x"] == pytest.approx(gx - 3.0, abs=2e-3)
        assert info["y"] == pytest.approx(gy + 0.25, abs=2e-3)
        assert info["odo_y"] == pytest.approx(info["y"], abs=2e-3)
        bearing = math.atan2(gy - info["y"], gx - info["x"])
        assert math.remainder(e._sim.turret_angle() - bearing, 2 * math.pi) == pytest.approx(0.0, abs=1e-3)
        # The corridor's north wall face is at y = 5.40: 5.40 - 4.75 - 0.23 = 0.42 m ahead of the
        # move, beyond the 0.3 m clearance, so z = -|α|/180° = -0.5 exactly.
        assert info["facing_range"] == pytest.approx(0.42, abs=3e-3)
        assert z == -0.5
        # Again α = +90° (the goal now lies 4.8° south of east, so the move heads 85° north):
        # y = 5.0, the surface 0.17 m from the wall, read ≈ 0.175 m along the nearest facing
        # beam (80.5°); under the clearance, so proximity (0.3 - r) / (0.3 - 0.15) joins the turn cost.
        obs, z, term, trunc, info = e.step([0.5])
        assert info["y"] == pytest.approx(gy + 0.499, abs=3e-3) and not info["emergency"]
        assert info["facing_range"] == pytest.approx(0.175, abs=0.01)
        assert z == pytest.approx(-0.5 - (0.3 - info["facing_range"]) / 0.15, abs=1e-12)
    finally:
        e.close()


def test_terminated_at_the_goal():
    e = OfficeEnv(sensor_noise=0.0, odometry_noise=0.0)
    try:
        gx, gy = e.world.goal
        obs, info = e.reset(seed=0, options={"start": (gx - 0.4, gy, 0.0)})
        assert not info["reached"]
        obs, z, term, trunc, info = e.step([0.0])
        assert term and info["reached"] and not trunc
    finally:
        e.close()


def test_random_start_and_goal_options(env):
    _, a = env.reset(seed=11, options={"random_start": True})
    _, b = env.reset(seed=11, options={"random_start": True})
    _, c = env.reset(seed=12, options={"random_start": True})
    xmin, ymin, xmax, ymax = env.world.region("office")
    assert (a["x"], a["y"]) == (b["x"], b["y"]) != (c["x"], c["y"])
    assert xmin <= a["x"] <= xmax and ymin <= a["y"] <= ymax
    _, d = env.reset(seed=0, options={"goal": (2.0, 2.9)})
    assert (d["goal_x"], d["goal_y"]) == (2.0, 2.9)
    with pytest.raises(ConfigError, match="unknown option 'strat'"):
        env.reset(seed=0, options={"strat": (1, 1, 0)})


def test_rgb_array_render():
    # check_env's render check, for the one mode a headless machine can open (see above).
    from gymnasium.utils.passive_env_checker import env_render_passive_checker

    e = gymnasium.make(teseo_bullet.ENV_ID, render_mode="rgb_array")
    try:
        e.reset(seed=0)
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            env_render_passive_checker(e.unwrapped)
        img = e.render()
        assert img.shape == (e.unwrapped.config.render_height, e.unwrapped.config.render_width, 3)
        assert img.dtype == np.uint8 and img.std() > 0  # a real picture, not a blank frame
    finally:
        e.close()


def test_human_render_without_a_display_is_a_clear_error(monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    with pytest.raises(ConfigError, match="needs a display"):
        OfficeEnv(render_mode="human")


BAD_WORLD = 'name = "bad"\nbounds = [0, 0, 5, 5]\ngoal_radius = 0.25\n[start]\nx = 1\ny = 1\nheading_deg = 0\n[goal]\nx = 4\ny = 4\ncolour = "red"\n'


def test_bad_world_file_is_one_clear_error(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(BAD_WORLD)
    with pytest.raises(WorldError) as exc:
        OfficeEnv(world=bad)
    message = str(exc.value)
    assert "bad.toml" in message and "colour" in message and "\n" not in message
    proc = subprocess.run([sys.executable, "-m", "teseo_bullet.cli", "trial", "--world", str(bad),
                           "--plot", str(tmp_path / "t.png")], capture_output=True, text=True)
    assert proc.returncode == 2
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert lines == [lines[-1]] and "bad.toml" in lines[-1] and "colour" in lines[-1]
    assert not (tmp_path / "t.png").exists()


def test_reflexes_reach_the_goal_from_the_office_start(env):
    rec = run_trial(env, seed=0, max_steps=300, random_start=False)
    assert rec["reached"] and rec["steps"] <= 300
    assert rec["behaviours"]["track_boundary"] > 0  # the straight line leads into the dead end


def test_reflexes_reach_the_goal_from_90_percent_of_random_starts(env):
    reached = [run_trial(env, seed=s, max_steps=300, random_start=True)["reached"] for s in range(50)]
    assert sum(reached) >= 45, f"reached from {sum(reached)} of 50 random starts"


@pytest.mark.parametrize("hidden, cols", [("ir", slice(0, 16)), ("ranges", slice(0, 32))])
def test_hidden_ranges_read_nothing_seen_and_the_reflexes_still_see_them(hidden, cols):
    from teseo_bullet.envs.office import OfficeEnvConfig

    plain = OfficeEnv(sensor_noise=0.0, odometry_noise=0.0)
    blind = OfficeEnv(sensor_noise=0.0, odometry_noise=0.0, config=OfficeEnvConfig(hide_from_agent=hidden))
    try:
        (pa, a), (pb, b) = drive(plain, 0, 30), drive(blind, 0, 30)
    finally:
        plain.close()
        blind.close()
    np.testing.assert_array_equal(pa, pb)          # the same route: the reflexes read every range
    assert (a[:, cols] < 1.0).any()
    np.testing.assert_array_equal(b[:, cols], 1.0)
    rest = np.ones(40, dtype=bool)
    rest[cols] = False
    np.testing.assert_array_equal(a[:, rest], b[:, rest])


def test_noiseless_reflexes_drive_the_noise_free_route_under_sensor_noise():
    from teseo_bullet.envs.office import OfficeEnvConfig

    clean = OfficeEnv(sensor_noise=0.0, odometry_noise=0.0)
    noisy = OfficeEnv(odometry_noise=0.0, config=OfficeEnvConfig(reflexes_noiseless=True))
    plain = OfficeEnv(odometry_noise=0.0)
    try:
        (pc, c), (pn, n), (pp, _) = drive(clean, 3, 40), drive(noisy, 3, 40), drive(plain, 3, 40)
    finally:
        clean.close()
        noisy.close()
        plain.close()
    np.testing.assert_array_equal(pc, pn)
    assert not np.array_equal(c, n)               # the agent's observation keeps the noise
    assert pp.shape != pc.shape or not np.array_equal(pp, pc)   # noisy reflexes part from it


@pytest.mark.parametrize("field, value", [("hide_from_agent", "lidar"), ("hide_from_agent", 1),
                                          ("hide_from_agent", ["ir"]),
                                          ("reflexes_noiseless", "yes")])
def test_the_diagnostic_options_are_checked(field, value):
    from teseo_bullet.envs.office import OfficeEnvConfig
    from teseo_bullet.errors import ConfigError

    with pytest.raises(ConfigError, match=field):
        OfficeEnvConfig(**{field: value})
