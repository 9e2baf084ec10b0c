"""td_mode 'module': a module's consecutive steps are one TD transition (hand-computed numbers)."""

from __future__ import annotations

import pytest

from teseo_bullet.errors import ConfigError
from teseo_bullet.learner import LearnerConfig
from tests.learner.helpers import FAR, build


def one_module(td_mode: str, c: int = 0):
    # One module (b = −1, pa = 0°, w = 0) whose exemplar at the origin covers |x| < 0.4.
    return build([[0.0, 0.0]], [0], [0.0], b=[-1.0], d=[0.4], c=[c], pa_deg=[0.0], td_mode=td_mode)


def test_step_mode_penalises_a_module_for_continuing():
    ctl = one_module("step")
    ctl.decide([0.0, 0.0], 0.0, None, -9.0)
    lr = ctl.learn(-0.2, [0.1, 0.0], -9.0)        # the next situation is still the module's own
    assert lr.opportunity == "within" and lr.td_error == pytest.approx(-0.2)   # δ = z + b_j − b_j
    assert ctl.c[0] == 1 and ctl.d[0] == pytest.approx(0.3)
    assert ctl.b[0] == pytest.approx(-1.0 + 0.075 * -0.2)


def test_module_mode_carries_z_and_learns_once_when_another_takes_over():
    ctl = one_module("module")
    ctl.decide([0.0, 0.0], 0.0, None, -9.0)
    lr = ctl.learn(-0.2, [0.1, 0.0], -9.0)        # continues: nothing learns yet
    assert lr.opportunity == "continued" and lr.module == 0
    assert ctl.c[0] == 0 and ctl.d[0] == pytest.approx(0.4) and ctl.b[0] == -1.0
    ctl.decide([0.1, 0.0], 0.0, None, -9.0)
    lr = ctl.learn(-0.1, [0.2, 0.0], -9.0)        # continues again
    assert lr.opportunity == "continued"
    ctl.decide([0.2, 0.0], 0.0, None, -9.0)
    lr = ctl.learn(0.0, FAR, 0.2)                 # no module wins FAR: b̂ = 0.2 ends the transition
    # δ = (−0.2 − 0.1 + 0) + 0.2 − (−1) = 0.9 > 0: a reward, once.
    assert lr.opportunity == "within" and lr.td_error == pytest.approx(0.9)
    assert ctl.b[0] == pytest.approx(-1.0 + 0.75 * 0.9)
    assert ctl.c[0] == 0 and ctl.d[0] == pytest.approx(0.5)
    j, alpha, z = ctl.path()                      # the replay path still holds every step
    assert j.tolist() == [0, 0, 0] and z.tolist() == [-0.2, -0.1, 0.0]


def test_module_mode_ends_the_transition_on_a_step_worse_than_k_z():
    ctl = one_module("module")
    ctl.decide([0.0, 0.0], 0.0, None, -9.0)
    ctl.learn(-0.2, [0.0, 0.0], -9.0)             # carried
    ctl.decide([0.0, 0.0], 0.0, None, -9.0)
    lr = ctl.learn(-3.0, [0.0, 0.0], -9.0)        # an emergency stop: judged now, though j continues
    # δ = (−0.2 − 3) + b_j − b_j = −3.2 < k_z = −0.5: rather badly.
    assert lr.opportunity == "badly" and lr.td_error == pytest.approx(-3.2)
    assert ctl.n_exemplars == 2 and ctl.exemplar_module[1] == -1


def test_module_mode_replay_groups_a_module_s_run_of_steps():
    ctl = build([[0.0, 0.0], [1.0, 0.0]], [0, 1], [0.0, 0.0], b=[-1.0, -0.5], d=[0.4, 0.4], c=[1, 1],
                pa_deg=[0.0, 0.0], td_mode="module")
    for x, z, nxt in (([0.0, 0.0], -0.2, [0.1, 0.0]), ([0.1, 0.0], -0.3, [1.0, 0.0]), ([1.0, 0.0], -0.1, FAR)):
        ctl.decide(x, 0.0, None, -9.0)
        ctl.learn(z, nxt, -0.4)
    # online: module 0 δ = −0.5 + (−0.5) − (−1) = 0: a reward (b unchanged); module 1 δ = −0.1 − 0.4 + 0.5 = 0.
    assert ctl.b.tolist() == pytest.approx([-1.0, -0.5])
    ctl.end_trial(True)
    # replay, last run first: module 1: δ = −0.1 + 0 − (−0.5) = 0.4 → b1 = −0.5 + 0.75·0.4 = −0.2;
    # module 0's two steps as one: δ = (−0.2 − 0.3) + (−0.2) − (−1) = 0.3 → b0 = −1 + 0.75·0.3.
    assert ctl.b[1] == pytest.approx(-0.2, abs=1e-12)
    assert ctl.b[0] == pytest.approx(-1.0 + 0.75 * 0.3, abs=1e-12)


def test_td_mode_is_validated():
    with pytest.raises(ConfigError, match="td_mode"):
        LearnerConfig(td_mode="episode")


def test_learner_presets():
    from teseo_bullet.learner import LEARNER_PRESETS, learner_preset

    assert learner_preset("paper") == LearnerConfig()
    ours = learner_preset("ours")
    assert ours == LearnerConfig(**LEARNER_PRESETS["ours"])
    assert (ours.k_d, ours.k_exp, ours.sigma_per_c_deg, ours.defer_new_exemplars) == (0.7, 5, 0.0, True)
    assert (ours.settle_factor, ours.settle_anchor, ours.bridge_reflexes, ours.reflexes_after) == (3.0, 0.6, True, 100)
    assert ours.veto_blocked is True and LearnerConfig().veto_blocked is False
    with pytest.raises(ConfigError, match="unknown learner preset 'x' .known: paper, ours"):
        learner_preset("x")
