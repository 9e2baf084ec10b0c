"""The 40-vector (SPEC §4) on hand-computed numbers."""

import math

import numpy as np
import pytest

from teseo_bullet.errors import ConfigError
from teseo_bullet.task.situation import SituationConfig, goal_coding, ranges_m, situation


def test_goal_at_zero_distance_lights_only_the_last_unit():
    np.testing.assert_array_equal(goal_coding(0.0), [0, 0, 0, 0, 0, 0, 0, 1])


def test_goal_half_way_between_centres_splits_evenly():
    # g = exp(-d/3) = 0.5 -> 7g = 3.5, half-way between units 3 and 4.
    units = goal_coding(3.0 * math.log(2.0))
    np.testing.assert_allclose(units, [0, 0, 0, 0.5, 0.5, 0, 0, 0], atol=1e-6)


def test_goal_at_three_metres():
    # g = e^-1 = 0.367879; 7g = 2.575156 -> unit 2: 0.424844, unit 3: 0.575156.
    units = goal_coding(3.0)
    expected = np.zeros(8)
    expected[2], expected[3] = 0.424844, 0.575156
    np.testing.assert_allclose(units, expected, atol=1e-6)
    assert units.dtype == np.float32


@pytest.mark.parametrize("d", [0.0, 0.1, 0.7, 2.0, 5.5, 10.0, 40.0, 1e4])
def test_one_or_two_units_and_they_sum_to_one(d):
    units = goal_coding(d)
    assert 1 <= np.count_nonzero(units) <= 2
    assert units.sum() == pytest.approx(1.0, abs=1e-6)


def test_far_goal_lights_the_first_unit():
    np.testing.assert_allclose(goal_coding(1e4), [1, 0, 0, 0, 0, 0, 0, 0], atol=1e-6)


def test_goal_decay_is_configurable():
    # decay 1 m, d = ln 2 -> g = 0.5 again.
    units = goal_coding(math.log(2.0), SituationConfig(goal_decay_m=1.0))
    np.testing.assert_allclose(units[3:5], [0.5, 0.5], atol=1e-6)


def test_ordering_scaling_and_clipping():
    ir = np.full(16, 0.6)
    ir[0], ir[5] = 0.3, 0.9  # half range; beyond range clips to 1
    sonar = np.full(16, 6.5)
    sonar[0], sonar[15] = 3.25, -0.2  # a negative noisy range clips to 0
    x = situation(ir, sonar, 0.0)
    assert x.shape == (40,) and x.dtype == np.float32
    assert x[0] == pytest.approx(0.5) and x[5] == 1.0 and x[1] == 1.0
    assert x[16] == pytest.approx(0.5) and x[31] == 0.0 and x[17] == 1.0
    np.testing.assert_array_equal(x[32:], [0, 0, 0, 0, 0, 0, 0, 1])
    ir_back, sonar_back = ranges_m(x)
    assert ir_back[0] == pytest.approx(0.3) and sonar_back[0] == pytest.approx(3.25)


def test_bad_inputs_raise():
    with pytest.raises(ValueError, match="shape"):
        situation(np.ones(15), np.ones(16), 1.0)
    with pytest.raises(ValueError, match="finite"):
        situation(np.full(16, np.nan), np.ones(16), 1.0)
    with pytest.raises(ValueError, match="goal distance"):
        goal_coding(-1.0)
    with pytest.raises(ConfigError, match="goal_decay_m"):
        SituationConfig(goal_decay_m=0.0)


def test_intensity_reading_on_hand_computed_ranges():
    # r0 = 0.1, R = 0.6: q(R) = (0.1 / 0.7)^2 = 1/49, so v = (1 - q(r)) * 49/48.
    # r = 0.1: q = 1/4 -> 0.75 * 49/48 = 0.765625; r = 0.3: q = 1/16 -> 0.9570313;
    # r = 0.05: q = 4/9 -> (5/9) * 49/48 = 0.5671296; r = 0 -> 0; r >= R -> 1.
    cfg = SituationConfig(ir_reading="intensity", ir_falloff_m=0.1)
    ir = np.full(16, 0.6)
    ir[:5] = [0.0, 0.05, 0.1, 0.3, 0.9]
    x = situation(ir, np.full(16, 6.5), 10.0, cfg)
    np.testing.assert_allclose(x[:5], [0.0, 0.5671296, 0.765625, 0.9570313, 1.0], atol=1e-6)
    assert x[5] == 1.0
    # The sonar ring and the goal units do not depend on the IR reading.
    np.testing.assert_array_equal(x[16:], situation(ir, np.full(16, 6.5), 10.0)[16:])


def test_intensity_reading_is_inverted_by_ranges_m():
    cfg = SituationConfig(ir_reading="intensity", ir_falloff_m=0.05)
    ir = np.linspace(0.0, 0.6, 16)
    ir_back, _ = ranges_m(situation(ir, np.full(16, 6.5), 1.0, cfg), cfg)
    np.testing.assert_allclose(ir_back, ir, atol=1e-5)
    assert ir_back[-1] == pytest.approx(0.6, abs=1e-9)  # nothing in range reads as the maximum range


def test_intensity_reading_is_flat_far_and_steep_near():
    # Its point: a wall 0.3 m away moving 1 cm changes the component 5x less than the linear
    # reading's 1/60: (q(0.30) - q(0.31)) * 49/48 = (1/16 - 0.01/0.1681) * 49/48 = 0.0030746;
    # at 5 cm, 3x more: (4/9 - 1/2.56) * 49/48 = 0.0549405.
    cfg = SituationConfig(ir_reading="intensity")
    far = situation(np.full(16, 0.31), np.full(16, 6.5), 1.0, cfg)[0] - situation(np.full(16, 0.30), np.full(16, 6.5), 1.0, cfg)[0]
    near = situation(np.full(16, 0.06), np.full(16, 6.5), 1.0, cfg)[0] - situation(np.full(16, 0.05), np.full(16, 6.5), 1.0, cfg)[0]
    assert far == pytest.approx(0.0030746, abs=2e-6)
    assert near == pytest.approx(0.0549405, abs=2e-6)


def test_bad_ir_reading_settings_raise():
    with pytest.raises(ConfigError, match="ir_reading"):
        SituationConfig(ir_reading="log")
    with pytest.raises(ConfigError, match="ir_falloff_m"):
        SituationConfig(ir_falloff_m=0.0)
    with pytest.raises(ConfigError, match="ir_falloff_m"):
        SituationConfig(ir_falloff_m=True)
