"""Snapshots (one .npz, no pickle), determinism, from_arrays validation, tables, greedy maps."""

from __future__ import annotations

import dataclasses
import json
import subprocess
import sys
import textwrap
from dataclasses import astuple

import numpy as np
import pytest

from teseo_bullet.errors import ConfigError, DatasetError
from teseo_bullet.learner import Controller, LearnerConfig
from teseo_bullet.learner.config import learner_preset
from teseo_bullet.learner.synthetic import SyntheticTask
from tests.learner.helpers import FAR, build


def drive(ctl: Controller, task: SyntheticTask, steps: int, log: list, *, state=None):
    """Run ``steps`` decision steps of the synthetic task, logging every record; return the state."""
    x, info, reached = state if state is not None else (*task.reset(), False)
    for _ in range(steps):
        if reached:
            ctl.end_trial(True)
            x, info = task.reset()
        reflex_deg, behaviour = task.reflex()
        d = ctl.decide(x, reflex_deg, behaviour, info["b_estimate"])
        x, z, reached, info = task.step(d.action_deg)
        lr = ctl.learn(z, x, info["b_estimate"])
        log.append((astuple(d), astuple(lr)))
    return x, info, reached


def arrays(ctl: Controller) -> dict[str, np.ndarray]:
    t = ctl.tables()
    return {**{f"m_{k}": v for k, v in t["modules"].items()}, **{f"e_{k}": v for k, v in t["exemplars"].items()}}


def assert_same(a: Controller, b: Controller):
    A, B = arrays(a), arrays(b)
    assert A.keys() == B.keys()
    for k in A:
        assert A[k].dtype == B[k].dtype and A[k].tobytes() == B[k].tobytes(), k
    assert a.rng.bit_generator.state == b.rng.bit_generator.state


def records_equal(x: list, y: list) -> bool:
    # NaN-aware, bit-exact comparison of the logged records
    return json.dumps(x, allow_nan=True) == json.dumps(y, allow_nan=True)


def test_same_seed_gives_identical_runs():
    logs = []
    for _ in range(2):
        ctl = Controller(LearnerConfig(), np.random.default_rng(123))
        log: list = []
        drive(ctl, SyntheticTask(), 400, log)
        logs.append((log, ctl))
    assert records_equal(logs[0][0], logs[1][0])
    assert_same(logs[0][1], logs[1][1])
    other: list = []
    drive(Controller(LearnerConfig(), np.random.default_rng(124)), SyntheticTask(), 400, other)
    assert not records_equal(logs[0][0], other)   # the seed matters (exploration)


def first_goal_step(config: LearnerConfig, seed: int) -> int:
    """How many decision steps trial 1 of the synthetic task takes for this learner."""
    ctl, task, state = Controller(config, np.random.default_rng(seed)), SyntheticTask(), None
    for n in range(1, 301):
        state = drive(ctl, task, 1, [], state=state)
        if state[2]:
            return n
    raise AssertionError("trial 1 did not reach the goal")


@pytest.mark.parametrize("td_mode", ["step", "module", "ours"])
@pytest.mark.parametrize("where", ["at_goal", "mid_trial"])
def test_save_load_continue_equals_never_saving(tmp_path, where, td_mode):
    # At the goal: trial 1 has just ended before end_trial (the replay path is in the snapshot);
    # mid-trial: 20 steps into trial 2 (with td_mode 'module', z may be carried as well; with
    # the 'ours' preset, modules have settled and the trial's b̂₀ is held).
    # A decision pending its learning step is covered below.
    if td_mode == "ours":   # settle_factor 10: trial 1 of the cup world (return ≈ −25 against b̂₀ ≈ −4.5) settles
        config = dataclasses.replace(learner_preset("ours"), settle_factor=10.0)
    else:
        config = LearnerConfig(td_mode=td_mode)
    goal = first_goal_step(config, 9)
    split, at_goal = (goal, True) if where == "at_goal" else (goal + 20, False)
    ref = Controller(config, np.random.default_rng(9))
    ref_log: list = []
    drive(ref, SyntheticTask(), 400, ref_log)

    ctl = Controller(config, np.random.default_rng(9))
    log: list = []
    task = SyntheticTask()
    state = drive(ctl, task, split, log)
    assert state[2] is at_goal and (ctl.path_length > 0)
    if td_mode == "ours" and not at_goal:
        assert ctl.settled.any()
    path = tmp_path / "snap.npz"
    ctl.save(path)
    loaded = Controller.load(path)
    assert_same(ctl, loaded)
    assert loaded.path_length == ctl.path_length
    drive(loaded, task, 400 - split, log, state=state)
    assert records_equal(log, ref_log)
    assert_same(loaded, ref)


def test_save_load_with_a_decision_pending(tmp_path):
    a = build([[0.0, 0.0], [0.3, 0.0]], [0, 0], [10.0, -20.0], b=[-2.0], d=[0.5], c=[1], pa_deg=[45.0])
    b = build([[0.0, 0.0], [0.3, 0.0]], [0, 0], [10.0, -20.0], b=[-2.0], d=[0.5], c=[1], pa_deg=[45.0])
    a.decide([0.1, 0.0], 0.0, None, -1.0)
    b.decide([0.1, 0.0], 0.0, None, -1.0)
    a.save(tmp_path / "p.npz")
    a2 = Controller.load(tmp_path / "p.npz")
    la, lb = a2.learn(-0.3, [0.2, 0.0], -1.0), b.learn(-0.3, [0.2, 0.0], -1.0)
    assert la == lb
    assert_same(a2, b)


def test_snapshot_keeps_which_module_left_each_unassigned_exemplar(tmp_path):
    a = build([[0.0, 0.0]], [0], [0.0], b=[-1.0], d=[0.4], c=[1], pa_deg=[0.0])
    a.decide([0.1, 0.0], 0.0, None, -9.0)
    a.learn(-2.0, FAR, -1.0)                          # badly: e_u left by module 0
    a.save(tmp_path / "u.npz")
    b = Controller.load(tmp_path / "u.npz")
    for ctl in (a, b):                                # both found a new module for the e_u
        ctl.decide([0.1, 0.0], 0.0, "move_to_goal", -2.0)
        assert ctl.n_modules == 2 and ctl.exemplar_module[1] == 1
    with np.load(tmp_path / "u.npz", allow_pickle=False) as data:
        arrays = {k: data[k] for k in data.files}
    np.testing.assert_array_equal(arrays["exemplar_judged"], [-1, 0])
    arrays["exemplar_judged"] = np.array([-1, 3])     # a module that does not exist
    np.savez(tmp_path / "bad.npz", **arrays)
    with pytest.raises(DatasetError, match="bad.npz: exemplar_judged"):
        Controller.load(tmp_path / "bad.npz")


def test_snapshot_is_one_npz_loadable_without_pickle(tmp_path):
    ctl = build([[0.0, 0.0]], [0], [1.0], b=[-1.0], d=[0.4], c=[0], pa_deg=[22.5])
    ctl.save(tmp_path / "s.npz")
    assert [p.name for p in tmp_path.iterdir()] == ["s.npz"]
    with np.load(tmp_path / "s.npz", allow_pickle=False) as data:
        meta = json.loads(str(data["meta"]))
        assert meta["config"]["n_inputs"] == 2 and meta["rng"]["bit_generator"] == "PCG64"
        np.testing.assert_array_equal(data["pa_deg"], [22.5])


def test_loading_bad_snapshots_names_the_file(tmp_path):
    with pytest.raises(DatasetError, match="no such file"):
        Controller.load(tmp_path / "missing.npz")
    (tmp_path / "junk.npz").write_bytes(b"not a zip")
    with pytest.raises(DatasetError, match="junk.npz"):
        Controller.load(tmp_path / "junk.npz")
    np.savez(tmp_path / "partial.npz", b=np.zeros(1))
    with pytest.raises(DatasetError, match="missing array 'meta'"):
        Controller.load(tmp_path / "partial.npz")


def test_snapshot_loads_in_a_process_that_never_imports_the_simulator(tmp_path):
    ctl = build([[0.0, 0.0]], [0], [1.0], b=[-1.0], d=[0.4], c=[0], pa_deg=[22.5])
    ctl.save(tmp_path / "s.npz")
    code = textwrap.dedent(f"""
        import sys
        from teseo_bullet.learner import Controller
        c = Controller.load({str(tmp_path / 's.npz')!r})
        assert c.n_modules == 1 and c.greedy(c.centres).module.tolist() == [0]
        assert "pybullet" not in sys.modules
    """)
    subprocess.run([sys.executable, "-c", code], check=True)


# --------------------------------------------------------------------- from_arrays, tables, greedy
def test_from_arrays_validates_every_argument():
    good = dict(centres=np.zeros((1, 2)), exemplar_module=[0], weights=[0.0], b=[0.0], d=[0.4], c=[0],
                pa_deg=[0.0])
    cfg = LearnerConfig(n_inputs=2)
    Controller.from_arrays(cfg, **good)
    bad = [
        ("centres", np.zeros((1, 3)), "columns"),
        ("exemplar_module", [1], "exemplar_module"),
        ("exemplar_module", [-2], "exemplar_module"),
        ("weights", [np.nan], "weights"),
        ("d", [0.0], "d must be > 0"),
        ("c", [-1], "c must be"),
        ("c", [0.5], "c must be a 1-D integer"),
        ("pa_deg", [10.0], "multiples of 22.5"),
        ("b", [0.0, 1.0], "length"),
    ]
    for key, value, message in bad:
        with pytest.raises(ConfigError, match=message):
            Controller.from_arrays(cfg, **{**good, key: value})


def test_tables_and_greedy_on_a_hand_built_controller():
    ctl = build([[0.0, 0.0], [1.0, 0.0], [3.0, 3.0]], [0, 0, -1], [30.0, -60.0, 0.0], b=[-2.0], d=[0.4],
                c=[5], pa_deg=[90.0])
    t = ctl.tables()
    np.testing.assert_array_equal(t["modules"]["n_exemplars"], [2])
    np.testing.assert_array_equal(t["exemplars"]["module"], [0, 0, -1])
    np.testing.assert_array_equal(t["exemplars"]["v_01"], [0.0, 0.0, 3.0])
    state = ctl.rng.bit_generator.state
    before = arrays(ctl)
    X = np.array([[0.0, 0.0], [0.1, 0.0], [1.0, 0.0], [3.0, 3.0], [9.0, 9.0]])
    g = ctl.greedy(X)
    np.testing.assert_array_equal(g.module, [0, 0, 0, -1, -1])   # the unassigned exemplar: reflexes act
    np.testing.assert_allclose(g.mu_deg[:3], [30.0, 30.0 * 0.75, -60.0])
    np.testing.assert_allclose(g.prototype_deg[:3], [90.0, 90.0, 90.0])
    np.testing.assert_allclose(g.action_deg[:3], [120.0, 112.5, 45.0])  # μ = −60 is clipped to −45
    assert np.all(np.isnan(g.action_deg[3:])) and np.all(np.isnan(g.prototype_deg[3:]))
    # no side effects: same state, same generator, and decide agrees with greedy at σ-free rows
    assert ctl.rng.bit_generator.state == state
    after = arrays(ctl)
    assert all(before[k].tobytes() == after[k].tobytes() for k in before)


def test_greedy_matches_decide_when_exploration_is_off():
    rng = np.random.default_rng(3)
    n = 60
    centres = rng.random((n, 40))
    ctl = Controller.from_arrays(LearnerConfig(), centres=centres, exemplar_module=np.arange(n) % 20,
                                 weights=rng.normal(0, 20, n), b=rng.normal(-3, 1, 20), d=np.full(20, 0.9),
                                 c=np.zeros(20, dtype=np.int64), pa_deg=22.5 * rng.integers(-8, 8, 20))
    X = centres[rng.integers(0, n, 50)] + rng.normal(0, 0.1, (50, 40))
    g = ctl.greedy(X)
    for k in range(50):
        d = ctl.decide(X[k], 0.0, "move_to_goal", -3.0)
        ctl._pending = None   # look only: drop the decision instead of learning from it
        assert d.module == g.module[k]
        if d.module >= 0:
            assert d.action_deg == g.action_deg[k] and d.mu == pytest.approx(g.mu_deg[k], abs=1e-9)


def test_config_rejects_bad_values_with_one_line_naming_the_field():
    for kwargs, field in [({"k_d": 0.0}, "k_d"), ({"k_z": 0.1}, "k_z"), ({"beta_reward": 2.0}, "beta_reward"),
                          ({"activation": "gauss"}, "activation"), ({"n_inputs": 0}, "n_inputs"),
                          ({"d_max": 0.1}, "d_max"), ({"zero_is_reward": 1}, "zero_is_reward")]:
        with pytest.raises(ConfigError, match=field) as info:
            LearnerConfig(**kwargs)
        assert "\n" not in str(info.value)
    with pytest.raises(ConfigError, match="unknown key 'kd'"):
        LearnerConfig.from_dict({"kd": 0.4})
    assert LearnerConfig.from_dict(LearnerConfig().to_dict()) == LearnerConfig()


def test_the_direct_distance_path_and_its_cache_match_the_screened_path(monkeypatch):
    # Up to DIRECT_MAX exemplars Store.near skips the screening and decide() reuses the distances
    # learn() computed for the same situation; forcing the screened path everywhere must give
    # the same records and the same state, bit for bit.
    import teseo_bullet.learner.store as store_module

    runs = []
    for direct_max in (store_module.DIRECT_MAX, 0):
        monkeypatch.setattr(store_module, "DIRECT_MAX", direct_max)
        ctl = Controller(LearnerConfig(), np.random.default_rng(5))
        log: list = []
        drive(ctl, SyntheticTask(), 300, log)
        runs.append((log, ctl))
    assert 0 < runs[0][1].n_exemplars <= 256
    assert records_equal(runs[0][0], runs[1][0])
    assert_same(runs[0][1], runs[1][1])
