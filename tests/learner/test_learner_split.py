"""split_values: one module, one value — a module whose stretches of a path return very different
values is split before the goal replay (hand-computed numbers)."""

from __future__ import annotations

import numpy as np
import pytest

from teseo_bullet.errors import ConfigError
from teseo_bullet.learner import Controller, LearnerConfig
from teseo_bullet.learner.config import learner_preset

from .helpers import FAR, build

A = np.array([0.0, 0.0])
B = np.array([5.0, 0.0])      # far from A, yet an exemplar of the same module
FAR2 = np.array([-50.0, 50.0])


def two_places(gap: float, *, second=B, save_to=None) -> Controller:
    """Module 0 (pa 0°, b −1) owns exemplars at A and B. The path: A (module 0, z −5), unknown
    ground (a reflex, z −6), ``second`` (module 0 again, z −0.5), unknown ground (a reflex,
    z −0.1), the goal. Returns to the goal: −11.6 from A, −0.6 from ``second``."""
    ctl = build([A, B], [0, 0], [0.0, 0.0], b=[-1.0], d=[0.4], c=[0], pa_deg=[0.0], sigma_per_c_deg=0.0,
                replay_beta=1.0, k_z=-20.0, split_values=gap)
    for x, reflex, z, nxt in ((A, 0.0, -5.0, FAR), (FAR, 90.0, -6.0, second), (second, 0.0, -0.5, FAR2),
                              (FAR2, 45.0, -0.1, FAR2 + 100.0)):
        ctl.decide(x, reflex, "move_to_goal", -1.0)
        ctl.learn(z, nxt, -1.0)
        if save_to is not None and x is second:   # after the stretch the split must find
            ctl.save(save_to)
            ctl = Controller.load(save_to)
    ctl.end_trial(True)
    return ctl


def test_stretches_eleven_apart_split_at_a_gap_of_ten():
    ctl = two_places(10.0)
    # Modules 1 and 2 were founded by the reflex steps; the split founds module 3 for B.
    assert ctl.n_modules == 4
    assert ctl.exemplar_module.tolist()[:2] == [0, 3]
    assert float(ctl.pa_deg[3]) == 0.0 and float(ctl.d[3]) == pytest.approx(float(ctl.d[0]))
    # The replay (rate 1) then gives each its own return: B's −0.5 − 0.1, A's −5 − 6 − 0.6.
    assert float(ctl.b[3]) == pytest.approx(-0.6)
    assert float(ctl.b[0]) == pytest.approx(-11.6)


def test_no_split_below_the_gap_or_when_off():
    for gap in (12.0, 0.0):
        ctl = two_places(gap)
        assert ctl.n_modules == 3 and ctl.exemplar_module.tolist()[:2] == [0, 0]
        # one b for both places: the replay ends at A's return (it goes from the last step back)
        assert float(ctl.b[0]) == pytest.approx(-11.6)


def test_an_exemplar_that_won_both_stretches_stays():
    # Both stretches won by the exemplar at A: nothing to split off.
    ctl = two_places(10.0, second=A + np.array([0.01, 0.0]))
    assert ctl.n_modules == 3 and ctl.exemplar_module.tolist()[:2] == [0, 0]


def test_save_mid_trial_then_continue_splits_as_never_saving(tmp_path):
    never = two_places(10.0)
    again = two_places(10.0, save_to=tmp_path / "mid.npz")
    np.testing.assert_array_equal(again.exemplar_module, never.exemplar_module)
    np.testing.assert_array_equal(again.b, never.b)
    assert again.n_modules == never.n_modules == 4


@pytest.mark.parametrize("bad", [-1.0, float("nan"), float("inf"), True])
def test_split_values_is_validated(bad):
    with pytest.raises(ConfigError, match="split_values"):
        LearnerConfig(split_values=bad)


def test_split_values_in_the_ours_preset():
    assert learner_preset("ours").split_values == 10.0 and LearnerConfig().split_values == 0.0
