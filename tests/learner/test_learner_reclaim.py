"""settle_reclaim: a settling trial reclaims the exemplars its own 'rather badly' steps left (hand-computed)."""

from __future__ import annotations

import numpy as np
import pytest

from teseo_bullet.errors import ConfigError
from teseo_bullet.learner import Controller, LearnerConfig
from teseo_bullet.learner.config import learner_preset

from .helpers import FAR, build

X0 = np.array([0.0, 0.0])
X1 = np.array([0.1, 0.0])
FAR2 = np.array([-50.0, 50.0])


def badly_then_goal(z1: float, *, reclaim: bool = True, revisit_deg: float | None = None,
                    save_to=None) -> Controller:
    """Module 0 (pa 0°, b −1, d 0.4) wins X1; its step is judged rather badly and leaves an
    exemplar of no module at X1 (index 1); a reflex step in unknown ground then reaches the goal."""
    ctl = build([X0], [0], [0.0], b=[-1.0], d=[0.4], c=[0], pa_deg=[0.0], sigma_per_c_deg=0.0,
                settle_factor=3.0, settle_reclaim=reclaim)
    ctl.decide(X1, 0.0, None, -1.0)             # b̂₀ = −1: the trial settles if its return ≥ −3
    lr = ctl.learn(z1, FAR, -2.0)               # δ = z1 + (−2) − (−1) < k_z = −0.5
    assert lr.opportunity == "badly"
    assert ctl.n_exemplars == 2 and int(ctl.exemplar_module[1]) == -1
    assert float(ctl.d[0]) == pytest.approx(0.3)                  # §6.3: d_0 − 0.1
    if revisit_deg is not None:
        d = ctl.decide(X1, revisit_deg, "track_boundary", -1.5)    # the e_u wins: the reflexes act
        assert d.source == "reflex"                               # and growth assigns it to a new module
        ctl.learn(-0.1, FAR, -2.0)
    if save_to is not None:
        ctl.save(save_to)
        ctl = Controller.load(save_to)
    ctl.decide(FAR, 45.0, "move_to_goal", -2.0)  # no module: growth founds one (b = −2)
    ctl.learn(-0.1, FAR2, -1.0)
    ctl.end_trial(True)
    return ctl


def test_a_settling_trial_gives_its_badly_exemplar_to_the_module_judged_there():
    ctl = badly_then_goal(-0.6)                 # return −0.7 ≥ 3 · (−1): the path settles
    assert bool(ctl.settled[0])
    assert int(ctl.exemplar_module[1]) == 0
    assert float(ctl.radius[1]) == pytest.approx(0.3) == float(ctl.d[0])
    np.testing.assert_array_equal(ctl.centres[1], X1)


def test_without_the_option_or_without_settling_the_exemplar_stays_nobody_s():
    ctl = badly_then_goal(-0.6, reclaim=False)
    assert bool(ctl.settled[0]) and int(ctl.exemplar_module[1]) == -1
    ctl = badly_then_goal(-3.5)                 # return −3.6 < −3: nothing settles
    assert not ctl.settled.any() and int(ctl.exemplar_module[1]) == -1


def test_an_exemplar_growth_has_claimed_since_stays_with_its_module():
    # Back at X1 the e_u wins, the reflexes act at 90° and growth founds module 1 for it
    # (pa 90° ≠ module 0's 0°); the trial then settles, and module 1 keeps it.
    ctl = badly_then_goal(-0.6, revisit_deg=90.0)
    assert int(ctl.exemplar_module[1]) == 1 and float(ctl.pa_deg[1]) == 90.0
    assert bool(ctl.settled[0])


def test_save_between_the_badly_step_and_the_goal_then_continue_equals_never_saving(tmp_path):
    never = badly_then_goal(-0.6)
    again = badly_then_goal(-0.6, save_to=tmp_path / "mid.npz")
    np.testing.assert_array_equal(again.exemplar_module, never.exemplar_module)
    np.testing.assert_array_equal(again.radius, never.radius)
    np.testing.assert_array_equal(again.b, never.b)
    assert int(again.exemplar_module[1]) == 0


def test_settle_reclaim_is_validated_and_in_the_ours_preset():
    with pytest.raises(ConfigError, match="settle_reclaim"):
        LearnerConfig(settle_reclaim="yes")
    assert learner_preset("ours").settle_reclaim is True and LearnerConfig().settle_reclaim is False
