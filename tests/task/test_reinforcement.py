"""z (SPEC §5) and b̂ (SPEC §7) on hand-computed numbers."""

import pytest
from hypothesis import given
from hypothesis import strategies as st

from teseo_bullet.errors import ConfigError
from teseo_bullet.task.reinforcement import ReinforcementConfig, b_estimate, proximity, reinforcement


def test_straight_to_goal_with_nothing_near_costs_nothing():
    assert reinforcement(0.0, 2.0, False, False) == 0.0


def test_turn_cost_is_abs_alpha_over_180():
    assert reinforcement(90.0, 1.0, False, False) == pytest.approx(-0.5)
    assert reinforcement(-45.0, 0.5, False, False) == pytest.approx(-0.25)


def test_proximity_is_linear_between_clearance_and_safety():
    # 0.325 m is half-way between 0.5 m and 0.15 m.
    assert proximity(0.325) == pytest.approx(0.5)
    assert proximity(0.15) == pytest.approx(1.0)
    assert proximity(0.6) == 0.0
    assert reinforcement(45.0, 0.325, False, False) == pytest.approx(-0.75)
    assert reinforcement(-180.0, 0.15, False, False) == pytest.approx(-2.0)


def test_worst_reinforcement():
    assert reinforcement(0.0, 2.0, True, False) == -3.0
    assert reinforcement(0.0, 2.0, False, True) == -3.0
    assert reinforcement(0.0, 0.1499, False, False) == -3.0


def test_b_estimate():
    # -0.15 * 10 / 0.25 - (1 - 1) = -6 (SPEC §7: about -6 from 10 m).
    assert b_estimate(10.0, 1.0) == pytest.approx(-6.0)
    assert b_estimate(2.5, 0.4) == pytest.approx(-1.5 - 0.6)
    assert b_estimate(0.0, 0.0) == pytest.approx(-1.0)


def test_config_validation():
    with pytest.raises(ConfigError, match="clearance_m"):
        ReinforcementConfig(clearance_m=0.1)
    with pytest.raises(ConfigError, match="step_m"):
        ReinforcementConfig(step_m=0.0)
    with pytest.raises(ValueError):
        reinforcement(float("nan"), 1.0, False, False)


@given(a=st.floats(-180, 180), r=st.floats(0, 10), c=st.booleans(), e=st.booleans())
def test_z_always_in_range(a, r, c, e):
    z = reinforcement(a, r, c, e)
    assert -3.0 <= z <= 0.0
    assert (z == -3.0) == (c or e or r < 0.15)
