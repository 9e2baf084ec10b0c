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
