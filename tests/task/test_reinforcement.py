"""z (SPEC §5) and b̂ (SPEC §7) on hand-computed numbers."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from teseo_bullet.errors import ConfigError
from teseo_bullet.task.reinforcement import ReinforcementConfig, b_estimate, facing_min_range, proximity, reinforcement


def test_straight_to_goal_with_nothing_near_costs_nothing():
    assert reinforcement(0.0, 2.0, False, False) == 0.0


def test_turn_cost_is_abs_alpha_over_180():
    assert reinforcement(90.0, 1.0, False, False) == pytest.approx(-0.5)
    assert reinforcement(-45.0, 0.5, False, False) == pytest.approx(-0.25)


def test_cosine_turn_cost_is_the_progress_given_up():
    # (1 − cos α) / 2: 0.5 at 90°, 1 at 180°, (1 − √2/2) / 2 = 0.14645 at 45°; proximity adds
    # as before (0.225 m: 0.5).
    cos = ReinforcementConfig(angle_cost="cosine")
    assert reinforcement(90.0, 1.0, False, False, cos) == pytest.approx(-0.5)
    assert reinforcement(-180.0, 1.0, False, False, cos) == pytest.approx(-1.0)
    assert reinforcement(45.0, 1.0, False, False, cos) == pytest.approx(-0.146447, abs=1e-6)
    assert reinforcement(-45.0, 0.225, False, False, cos) == pytest.approx(-0.646447, abs=1e-6)
    assert reinforcement(0.0, 1.0, False, False, cos) == 0.0


def test_proximity_is_linear_between_clearance_and_safety():
    # 0.225 m is half-way between 0.3 m and 0.15 m.
    assert proximity(0.225) == pytest.approx(0.5)
    assert proximity(0.15) == pytest.approx(1.0)
    assert proximity(0.3) == 0.0
    assert proximity(0.6) == 0.0
    assert reinforcement(45.0, 0.225, False, False) == pytest.approx(-0.75)
    assert reinforcement(-180.0, 0.15, False, False) == pytest.approx(-2.0)
    # the old threshold as a parameter: 0.325 m is half-way between 0.5 m and 0.15 m
    assert proximity(0.325, ReinforcementConfig(clearance_m=0.5)) == pytest.approx(0.5)


def test_facing_min_range_looks_only_at_the_sensors_facing_the_move():
    ir = np.full(16, 0.6)
    sonar = np.full(16, 6.5)
    ir[4] = 0.05     # sensor 4 points 90° left of the goal
    sonar[12] = 0.2  # sensor 12 points 90° right of it
    # Moving towards the goal (α = 0): sensors 14, 15, 0, 1, 2 face the move (±45°).
    assert facing_min_range(ir, sonar, 0.0) == pytest.approx(0.6)
    # α = 90°: sensors 2..6; the IR at 4 reads 0.05 m, under the safety distance: −3.
    assert facing_min_range(ir, sonar, 90.0) == pytest.approx(0.05)
    assert reinforcement(90.0, facing_min_range(ir, sonar, 90.0), False, False) == -3.0
    # α = −67.5°: sensors 11..15 (−112.5°..−22.5° is 15, 14, 13, 12, 11); the sonar at 12 counts.
    assert facing_min_range(ir, sonar, -67.5) == pytest.approx(0.2)
    # a narrower cone: only the sensor nearest the move
    narrow = ReinforcementConfig(facing_cone_deg=0.0)
    assert facing_min_range(ir, sonar, 80.0, narrow) == pytest.approx(0.05)   # sensor 4 at 90° is nearest
    assert facing_min_range(ir, sonar, 60.0, narrow) == pytest.approx(0.6)    # sensor 3 at 67.5°
    # all 32 sensors
    assert facing_min_range(ir, sonar, 0.0, ReinforcementConfig(facing_cone_deg=180.0)) == pytest.approx(0.05)


def test_worst_reinforcement():
    assert reinforcement(0.0, 2.0, True, False) == -3.0
    assert reinforcement(0.0, 2.0, False, True) == -3.0
    assert reinforcement(0.0, 0.1499, False, False) == -3.0


def test_b_estimate():
    # -0.15 * 10 / 0.25 - (1 - 1) = -6 (SPEC §7: about -6 from 10 m).
    assert b_estimate(10.0, 1.0) == pytest.approx(-6.0)
    assert b_estimate(2.5, 0.4) == pytest.approx(-1.5 - 0.6)
    assert b_estimate(0.0, 0.0) == pytest.approx(-1.0)
    three = ReinforcementConfig(obstacle_cost=3.0)            # the obstacle term weighed 3: −0.6 · 3
    assert b_estimate(2.5, 0.4, three) == pytest.approx(-1.5 - 1.8)


def test_b_estimate_of_a_clear_run_is_zero():
    # The front sonar sees 6.0 m ahead, the goal is 5 m away: the straight run costs z = 0.
    assert b_estimate(5.0, 6.0 / 6.5, front_range_m=6.0) == 0.0
    # An obstacle at 3 m before a goal 5 m away: the per-step charge and the obstacle term.
    assert b_estimate(5.0, 3.0 / 6.5, front_range_m=3.0) == pytest.approx(-3.0 - (1 - 3.0 / 6.5))
    # Switched off, or without the range: SPEC's formula.
    assert b_estimate(5.0, 6.0 / 6.5, ReinforcementConfig(clear_run_is_free=False), front_range_m=6.0) == \
        pytest.approx(-3.0 - (1 - 6.0 / 6.5))
    assert b_estimate(5.0, 6.0 / 6.5) == pytest.approx(-3.0 - (1 - 6.0 / 6.5))


def test_config_validation():
    with pytest.raises(ConfigError, match="clearance_m"):
        ReinforcementConfig(clearance_m=0.1)
    with pytest.raises(ConfigError, match="facing_cone_deg"):
        ReinforcementConfig(facing_cone_deg=200.0)
    with pytest.raises(ConfigError, match="step_m"):
        ReinforcementConfig(step_m=0.0)
    with pytest.raises(ConfigError, match="angle_cost must be one of linear, cosine"):
        ReinforcementConfig(angle_cost="square")
    with pytest.raises(ValueError):
        reinforcement(float("nan"), 1.0, False, False)


@given(a=st.floats(-180, 180), r=st.floats(0, 10), c=st.booleans(), e=st.booleans())
def test_z_always_in_range(a, r, c, e):
    z = reinforcement(a, r, c, e)
    assert -3.0 <= z <= 0.0
    assert (z == -3.0) == (c or e or r < 0.15)
