"""settle_factor (ours, off by default): a trial that reaches the goal well settles its path's modules."""

from __future__ import annotations

import numpy as np
import pytest

from teseo_bullet.errors import ConfigError
from teseo_bullet.learner import LearnerConfig

from .helpers import FAR, build

X0, X1 = np.array([0.0, 0.0]), np.array([1.0, 0.0])


def _two_module_trial(ctl, z, b_hat0=-1.0):
    """m0 at X0 → m1 at X1 → the goal, each move costing z; the first situation's b̂ is b_hat0."""
    assert ctl.decide(X0, 0.0, None, b_hat0).module == 0
    ctl.learn(z, X1, -1.0)
    assert ctl.decide(X1, 0.0, None, -1.0).module == 1
    ctl.learn(z, FAR, 0.0)
    ctl.end_trial(True)


@pytest.mark.parametrize("z, settles", [(-1.0, True), (-1.5, True), (-1.6, False)])
def test_a_trial_settles_its_path_when_its_return_is_at_least_kappa_times_b_hat0(z, settles):
    # return 2z against κ·b̂₀ = 3 · (−1) = −3: −2 and −3 (the boundary) settle, −3.2 does not
    ctl = build([X0, X1], [0, 1], [0.0, 0.0], b=[-2.0, -1.0], d=[0.4, 0.4], c=[2, 1], pa_deg=[0.0, 90.0],
                sigma_per_c_deg=0.0, k_z=-5.0, settle_factor=3.0)
    _two_module_trial(ctl, z)
    assert ctl.settled.tolist() == [settles, settles]
    if settles:
        assert ctl.c.tolist() == [0, 0]


def test_off_by_default_and_a_missed_goal_settles_nothing():
    for factor, reached in ((0.0, True), (3.0, False)):
        ctl = build([X0], [0], [0.0], b=[-2.0], d=[0.4], c=[0], pa_deg=[0.0], sigma_per_c_deg=0.0,
                    settle_factor=factor)
        ctl.decide(X0, 0.0, None, -1.0)
        ctl.learn(-0.1, FAR, -1.0)
        ctl.end_trial(reached)
        assert not ctl.settled.any()
    assert LearnerConfig().settle_factor == 0.0


@pytest.mark.parametrize("settled", [False, True])
def test_a_settled_module_keeps_prototype_width_exemplars_and_c_and_only_b_learns(settled):
    # m0 wins at x = (0.1, 0); m1 (exemplar 0.2 away, b −1 better than m0's −2) is active too.
    # c_0 = 3 = k_exp: unsettled, m0 borrows m1's 90°; settled, it keeps its own 0°.
    ctl = build([X0, [0.3, 0.0]], [0, 1], [0.0, 0.0], b=[-2.0, -1.0], d=[0.4, 0.4], c=[3, 0],
                pa_deg=[0.0, 90.0], sigma_per_c_deg=0.0, settle_factor=3.0, settled=[settled, False])
    x = np.array([0.1, 0.0])
    d = ctl.decide(x, 0.0, None, -1.0)
    assert d.module == 0 and d.prototype_deg == (0.0 if settled else 90.0)
    assert d.prototype_module == (0 if settled else 1)                  # whose pa was used
    before = ctl.centres.copy()
    lr = ctl.learn(-0.2, FAR, -1.0)       # δ = −0.2 + (−1) − (−2) = 0.8 > 0: a reward
    assert lr.td_error == pytest.approx(0.8) and lr.opportunity == "within"
    assert float(ctl.b[0]) == pytest.approx(-2.0 + 0.75 * 0.8)          # eq. 6.5 either way
    if settled:
        np.testing.assert_array_equal(ctl.centres, before)             # no tuning (eq. 6.6)
        assert (float(ctl.d[0]), int(ctl.c[0]), float(ctl.pa_deg[0])) == (0.4, 3, 0.0)
    else:
        assert not np.array_equal(ctl.centres[0], before[0])
        assert float(ctl.d[0]) == pytest.approx(0.5) and int(ctl.c[0]) == 0
        assert float(ctl.pa_deg[0]) == 90.0                             # α = 90° moved pa (§6.2)


def test_rather_badly_first_unsettles_then_leaves_an_exemplar_of_no_module():
    ctl = build([X0], [0], [0.0], b=[-2.0], d=[0.4], c=[0], pa_deg=[0.0], sigma_per_c_deg=0.0,
                settle_factor=3.0, settled=[True])
    ctl.decide(X0, 0.0, None, -1.0)
    lr = ctl.learn(-2.0, FAR, -1.0)       # δ = −2 + (−1) − (−2) = −1 < k_z = −0.5
    assert lr.opportunity == "badly" and not ctl.settled[0]
    assert ctl.n_exemplars == 1 and float(ctl.d[0]) == 0.4 and float(ctl.b[0]) == -2.0
    ctl.decide(X0, 0.0, None, -1.0)
    assert ctl.learn(-2.0, FAR, -1.0).opportunity == "badly"     # now §6.3
    assert ctl.n_exemplars == 2 and int(ctl.exemplar_module[1]) == -1
    assert float(ctl.d[0]) == pytest.approx(0.3)


@pytest.mark.parametrize("settled", [False, True])
def test_the_goal_replay_leaves_a_settled_modules_prototype(settled):
    # w = 30° on the only exemplar: σ = 0, so the action is pa + 30° = 30°, nearer 22.5° than 0°.
    ctl = build([X0], [0], [30.0], b=[-2.0], d=[0.4], c=[0], pa_deg=[0.0], sigma_per_c_deg=0.0,
                k_z=-5.0, settle_factor=3.0, settled=[settled])
    assert ctl.decide(X0, 0.0, None, -1.0).action_deg == 30.0
    ctl.learn(-3.0, FAR, 0.0)             # δ = −3 + 0 − (−2) = −1: a penalty, pa kept by §6.2
    assert float(ctl.pa_deg[0]) == 0.0
    ctl.end_trial(True)                   # replay: δ = −3 − b_0 ≥ k_z, so §6.4 would move pa
    assert float(ctl.pa_deg[0]) == (0.0 if settled else 22.5)


@pytest.mark.parametrize("bad", [-1.0, float("nan"), float("inf"), True, "3"])
def test_settle_factor_is_validated(bad):
    with pytest.raises(ConfigError, match="settle_factor"):
        LearnerConfig(settle_factor=bad)


def test_from_arrays_checks_settled():
    with pytest.raises(ConfigError, match="settled must be 1 booleans"):
        build([X0], [0], [0.0], b=[-2.0], d=[0.4], c=[0], pa_deg=[0.0], settled=[1.0])
