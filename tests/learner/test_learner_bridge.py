"""bridge_reflexes and settle_anchor (ours, both off by default), on hand-computed numbers."""

from __future__ import annotations

import math

import numpy as np
import pytest

from teseo_bullet.errors import ConfigError
from teseo_bullet.learner import Controller, LearnerConfig
from teseo_bullet.learner.config import learner_preset
from teseo_bullet.learner.extensions import BridgeReflexes, SettledRoutes
from teseo_bullet.learner.synthetic import SyntheticTask, SyntheticWorld

from .helpers import FAR, build
from .test_learner_snapshot import assert_same, drive, records_equal

X0 = np.array([0.0, 0.0])
FAR2 = np.array([-50.0, 50.0])   # another situation no exemplar covers


def _one_module(c: int = 0, **overrides) -> Controller:
    return build([X0], [0], [0.0], b=[-2.0], d=[0.4], c=[c], pa_deg=[0.0], sigma_per_c_deg=0.0, **overrides)


def test_read_literally_a_move_into_unknown_ground_is_judged_at_once_by_the_estimate():
    ctl = _one_module()
    ctl.decide(X0, 0.0, None, -1.0)
    lr = ctl.learn(-0.2, FAR, -9.0)          # δ = −0.2 + (−9) − (−2) = −7.2 < k_z = −0.5
    assert lr.opportunity == "badly" and lr.td_error == pytest.approx(-7.2)
    assert LearnerConfig().bridge_reflexes is False


def test_a_bridged_transition_is_judged_when_the_reflexes_hand_back_to_a_module():
    ctl = _one_module(bridge_reflexes=True)
    ctl.decide(X0, 0.0, None, -1.0)
    lr = ctl.learn(-0.2, FAR, -9.0)          # FAR: no module wins → wait
    assert lr.opportunity == "bridged" and math.isnan(lr.td_error)
    assert (float(ctl.b[0]), float(ctl.d[0]), int(ctl.c[0])) == (-2.0, 0.4, 0)
    d = ctl.decide(FAR, 90.0, "track_boundary", -9.0)   # the reflex acts; growth founds m1 (b = −9)
    assert d.source == "reflex" and ctl.n_modules == 2
    lr = ctl.learn(-0.1, X0, -1.0)           # back at X0, which m0 wins: the bridge closes
    # m0: δ = (−0.2 − 0.1) + b_0 − b_0 = −0.3 ≥ k_z: within, a penalty (eq. 6.5 with β = 0.075)
    assert float(ctl.b[0]) == pytest.approx(-2.0 + 0.075 * -0.3)
    assert int(ctl.c[0]) == 1 and float(ctl.d[0]) == pytest.approx(0.3)
    # the reflex step learns as before, against b_0 as it was when the step was taken
    assert lr.opportunity == "unexperienced" and lr.td_error == pytest.approx(-0.1 + -2.0 - -9.0)
    assert float(ctl.b[1]) == pytest.approx(-9.0 + 0.75 * 6.9)
    assert ctl.n_exemplars == 2              # no exemplar of no module was left at X0


@pytest.mark.parametrize("reached", [True, False])
def test_the_goal_closes_a_bridge_with_nothing_beyond_and_a_cut_trial_drops_it(reached):
    ctl = _one_module(c=2, bridge_reflexes=True)
    ctl.decide(X0, 0.0, None, -1.0)
    assert ctl.learn(-0.2, FAR, -9.0).opportunity == "bridged"
    ctl.decide(FAR, 90.0, "track_boundary", -9.0)
    ctl.learn(-0.1, FAR2, -9.0)              # still nobody's: the bridge carries −0.3
    ctl.end_trial(reached)
    if reached:                              # δ = −0.3 + 0 − (−2) = 1.7 > 0: a reward
        assert int(ctl.c[0]) == 0 and float(ctl.d[0]) == pytest.approx(0.5)
    else:
        assert int(ctl.c[0]) == 2 and float(ctl.d[0]) == 0.4 and float(ctl.b[0]) == -2.0


@pytest.mark.parametrize("x, anchored", [([0.2, 0.0], True), ([0.1, 0.0], False)])
def test_a_settling_trial_anchors_the_steps_its_winners_held_weakly(x, anchored):
    # activation at x: 1 − 0.2/0.4 = 0.5 < 0.6 (anchored) or 1 − 0.1/0.4 = 0.75 (not)
    ctl = build([X0], [0], [0.0], b=[-1.0], d=[0.4], c=[0], pa_deg=[0.0], sigma_per_c_deg=0.0,
                settle_factor=3.0, settle_anchor=0.6)
    x = np.array(x)
    ctl.decide(x, 0.0, None, -1.0)
    ctl.learn(-0.1, FAR, 0.0)                # δ = −0.1 + 0 − (−1) = 0.9: a reward, d_0 → 0.5
    ctl.end_trial(True)                      # return −0.1 ≥ 3 · (−1): the path settles
    assert bool(ctl.settled[0])
    if anchored:
        assert ctl.n_exemplars == 2 and int(ctl.exemplar_module[1]) == 0
        np.testing.assert_array_equal(ctl.centres[1], x)
        assert float(ctl.radius[1]) == pytest.approx(0.5) == float(ctl.d[0])
    else:
        assert ctl.n_exemplars == 1


def test_no_anchor_without_settling():
    ctl = build([X0], [0], [0.0], b=[-1.0], d=[0.4], c=[0], pa_deg=[0.0], sigma_per_c_deg=0.0,
                settle_factor=3.0, settle_anchor=0.6, k_z=-5.0)
    ctl.decide(np.array([0.2, 0.0]), 0.0, None, -1.0)
    ctl.learn(-3.5, FAR, 0.0)                # return −3.5 < 3 · (−1)
    ctl.end_trial(True)
    assert not ctl.settled.any() and ctl.n_exemplars == 1


@pytest.mark.parametrize("value", [-0.1, 1.5, math.nan, True, "0.5"])
def test_settle_anchor_is_validated(value):
    with pytest.raises(ConfigError, match="settle_anchor"):
        LearnerConfig(settle_anchor=value)
    with pytest.raises(ConfigError, match="bridge_reflexes"):
        LearnerConfig(bridge_reflexes=1)


@pytest.mark.parametrize("what", ["bridge", "anchors"])
def test_save_with_a_bridge_open_or_anchors_waiting_then_continue_equals_never_saving(tmp_path, what):
    # A deeper cup than the default world's (its arms reach 1 m further towards the start), with
    # the 'ours' preset: the k_exp switch finds a shorter route at trial 7 and routes settle.
    # Save at the first step at which a bridged transition is open, or at which steps wait to be
    # anchored after a route has settled, and continue from the loaded file.
    config = learner_preset("ours")
    world = SyntheticWorld(boxes=((4.3, 1.4, 4.6, 4.6), (1.8, 4.3, 4.6, 4.6), (1.8, 1.4, 4.6, 1.7)))
    total = 1200
    ref = Controller(config, np.random.default_rng(3))
    ref_log: list = []
    drive(ref, SyntheticTask(world), total, ref_log)
    ctl = Controller(config, np.random.default_rng(3))
    log: list = []
    task = SyntheticTask(world)
    state = drive(ctl, task, 1, log)
    # internal state, what this test is about
    found = ((lambda: ctl.part(BridgeReflexes).waiting is not None) if what == "bridge"
             else (lambda: ctl.settled.any() and bool(ctl.part(SettledRoutes).path_anchor)))
    while not found() and len(log) < total - 100:
        state = drive(ctl, task, 1, log, state=state)
    assert found()
    split = len(log)
    ctl.save(tmp_path / "snap.npz")
    loaded = Controller.load(tmp_path / "snap.npz")
    assert_same(ctl, loaded)
    drive(loaded, task, total - split, log, state=state)
    assert records_equal(log, ref_log)
    assert_same(loaded, ref)


def test_reflexes_after_hands_the_rest_of_a_long_trial_to_the_reflexes():
    # m0 (pa 0°) wins X0. With reflexes_after = 2, decisions 0 and 1 are the network's; from
    # decision 2 on the reflexes act although m0 still wins, and growth makes each situation
    # a new exemplar of their action: 90° is not m0's prototype, so a new module (b = b̂ = −9).
    ctl = _one_module(reflexes_after=2)
    for _ in range(2):
        d = ctl.decide(X0, 90.0, "track_boundary", -9.0)
        assert (d.source, d.module, d.action_deg) == ("network", 0, 0.0)
        ctl.learn(-0.1, X0, -9.0)
    d = ctl.decide(X0, 90.0, "track_boundary", -9.0)
    assert (d.source, d.reflex, d.action_deg, d.module) == ("reflex", "track_boundary", 90.0, -1)
    assert ctl.n_exemplars == 2 and ctl.n_modules == 2 and float(ctl.b[1]) == -9.0
    np.testing.assert_array_equal(ctl.centres[1], X0)
    assert float(ctl.pa_deg[1]) == 90.0 and int(ctl.exemplar_module[1]) == 1
    lr = ctl.learn(-0.5, FAR, -9.0)          # learned as §6.1: δ = −0.5 + (−9) − (−9) for m1
    assert lr.opportunity == "takeover" and lr.td_error == pytest.approx(-0.5)
    assert float(ctl.b[1]) == pytest.approx(-9.0 + 0.075 * -0.5)
    ctl.end_trial(False)
    # the next trial starts with the network again (m0's and m1's exemplars both sit at X0)
    d = ctl.decide(X0, 90.0, "track_boundary", -9.0)
    assert d.source == "network"
    assert LearnerConfig().reflexes_after == 0
    with pytest.raises(ConfigError, match="reflexes_after"):
        LearnerConfig(reflexes_after=-1)


def test_veto_blocked_hands_a_move_into_a_sensed_obstacle_to_the_reflexes():
    # A 40-vector with one obstacle: IR 0 (the goal direction) reads 0.12 m, so a point at
    # 0.23 + 0.12 = 0.35 m straight ahead. m0 (pa 0°) wins the situation. The lane along 0°
    # (0.23 m either side, 0.23 + 0.25 m long) holds the point: vetoed. Along 90° the point
    # is 0.35 m to the side of the lane's axis, outside its 0.23 m half-width: free.
    x = np.ones(40)
    x[0] = 0.12 / 0.6
    x[32:] = 0.0
    x[33] = 1.0
    for pa, vetoed in ((0.0, True), (90.0, False)):
        ctl = Controller.from_arrays(LearnerConfig(sigma_per_c_deg=0.0, veto_blocked=True), centres=x[None, :],
                                     exemplar_module=np.array([0]), weights=np.zeros(1), b=np.array([-2.0]),
                                     d=np.array([0.4]), c=np.array([0]), pa_deg=np.array([pa]))
        d = ctl.decide(x, 135.0, "avoid_collision", -9.0)
        if vetoed:
            assert (d.source, d.reflex, d.action_deg, d.module) == ("reflex", "avoid_collision", 135.0, -1)
            assert ctl.n_exemplars == 2 and float(ctl.pa_deg[1]) == 135.0     # growth, as §6.1
            assert ctl.learn(-0.75, x, -9.0).opportunity == "vetoed"
        else:
            assert (d.source, d.action_deg, d.module) == ("network", 90.0, 0)
    with pytest.raises(ConfigError, match="veto_blocked"):
        LearnerConfig(veto_blocked=True, n_inputs=2)
