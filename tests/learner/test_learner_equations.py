"""Eqs. 6.1–6.8 of the chapter on hand-computed numbers (2-D inputs, SPEC §7)."""

from __future__ import annotations

import numpy as np
import pytest

from tests.learner.helpers import FAR, build, first_normal


def two_exemplar_module(c: int = 1, **kw):
    # Module 0: exemplars at (0, 0) and (0.3, 0), width 0.5, weights 10 and −20 (degrees).
    return build([[0.0, 0.0], [0.3, 0.0]], [0, 0], [10.0, -20.0], b=[-2.0], d=[0.5], c=[c], pa_deg=[45.0], **kw)


def test_activation_is_one_at_the_centre_zero_outside_and_linear_between():
    ctl = two_exemplar_module()
    # x = (0.1, 0): distances 0.1 and 0.2 → a = 1 − r/d = 0.8 and 0.6
    np.testing.assert_allclose(ctl.activations([0.1, 0.0]), [0.8, 0.6], rtol=0, atol=1e-15)
    assert ctl.activations([0.0, 0.0])[0] == 1.0
    assert ctl.activations([0.0, 0.5])[0] == 0.0          # on the sphere: not active
    np.testing.assert_array_equal(ctl.activations(FAR), [0.0, 0.0])


def test_quadratic_activation_shape():
    ctl = two_exemplar_module(activation="quadratic")
    np.testing.assert_allclose(ctl.activations([0.1, 0.0]), [1 - 0.2**2, 1 - 0.4**2], atol=1e-15)


def test_eq_6_1_mu_and_6_2_l_and_6_3_s():
    ctl = two_exemplar_module(c=1)
    d = ctl.decide([0.1, 0.0], 0.0, "move_to_goal", -3.0)
    mu = 10.0 * 0.8 - 20.0 * 0.6                            # eq. 6.1: −4
    sigma = 10.0 * 1                                        # σ = sigma_per_c · c_j
    l = mu + sigma * first_normal()                         # eq. 6.2
    s = min(max(l, -45.0), 45.0)                            # eq. 6.3
    assert d.source == "network" and d.module == 0 and d.reflex is None
    assert d.mu == pytest.approx(mu, abs=1e-12)
    assert d.sigma == sigma
    assert d.l == pytest.approx(l, abs=1e-12)
    assert d.exploration_deg == pytest.approx(s, abs=1e-12)
    assert d.prototype_deg == 45.0
    assert d.action_deg == pytest.approx(45.0 + s, abs=1e-12)
    assert d.b_value == -2.0


@pytest.mark.parametrize("weight, expected_s", [(60.0, 45.0), (-70.0, -45.0), (30.0, 30.0)])
def test_eq_6_3_clips_l_to_45_degrees_and_sigma_zero_is_deterministic(weight, expected_s):
    ctl = build([[0.0, 0.0]], [0], [weight], b=[-1.0], d=[0.4], c=[0], pa_deg=[0.0])
    state = ctl.rng.bit_generator.state
    d = ctl.decide([0.0, 0.0], 0.0, "move_to_goal", -1.0)
    assert d.sigma == 0.0 and d.l == d.mu == weight       # σ = 0: l = μ exactly
    assert d.exploration_deg == expected_s and d.action_deg == expected_s
    assert ctl.rng.bit_generator.state == state           # no random number drawn at σ = 0


def test_action_wraps_to_the_half_open_circle():
    ctl = build([[0.0, 0.0]], [0], [30.0], b=[-1.0], d=[0.4], c=[0], pa_deg=[157.5])
    d = ctl.decide([0.0, 0.0], 0.0, None, -1.0)
    assert d.action_deg == pytest.approx(187.5 - 360.0)   # 157.5 + 30 → −172.5


def test_eq_6_5_td_with_next_module_and_reward_rate():
    # Module 0 at (0,0) with b = −2, module 1 at (1,0) with b = −1.5.
    ctl = build([[0.0, 0.0], [1.0, 0.0]], [0, 1], [0.0, 0.0], b=[-2.0, -1.5], d=[0.4, 0.4], c=[0, 0],
                pa_deg=[0.0, 0.0])
    ctl.decide([0.0, 0.0], 0.0, None, -9.0)
    lr = ctl.learn(-0.3, [1.0, 0.0], -9.0)                # the estimate is ignored: module 1 wins
    delta = -0.3 + (-1.5) - (-2.0)                         # 0.2
    assert lr.td_error == pytest.approx(delta, abs=1e-15)
    assert lr.opportunity == "within"
    assert ctl.b[0] == pytest.approx(-2.0 + 0.75 * delta, abs=1e-15)
    assert lr.b_value == ctl.b[0] and lr.module == 0
    assert ctl.b[1] == -1.5


def test_eq_6_5_penalty_rate_and_no_module_estimate():
    ctl = build([[0.0, 0.0]], [0], [0.0], b=[-2.0], d=[0.4], c=[1], pa_deg=[0.0])
    ctl.decide([0.0, 0.0], 0.0, None, -9.0)
    lr = ctl.learn(-0.5, FAR, -1.8)                        # no module wins: b_i = the estimate
    delta = -0.5 + (-1.8) - (-2.0)                         # −0.3 (≥ k_z = −0.5: within)
    assert lr.td_error == pytest.approx(delta, abs=1e-15)
    assert ctl.b[0] == pytest.approx(-2.0 + 0.075 * delta, abs=1e-15)


def test_eq_6_6_tunes_the_winners_exemplars_towards_x():
    ctl = two_exemplar_module(c=0)
    ctl.decide([0.1, 0.0], 0.0, None, -3.0)
    ctl.learn(0.0, FAR, -2.0)                              # δ = 0: within expectations
    v = ctl.centres
    np.testing.assert_allclose(v[0], [0.0 + 0.1 * 0.8 * 0.1, 0.0], atol=1e-15)     # 0.008
    np.testing.assert_allclose(v[1], [0.3 + 0.1 * 0.6 * (0.1 - 0.3), 0.0], atol=1e-15)  # 0.288


def test_eq_6_7_and_6_8_associative_search_on_reward_and_penalty():
    for target_delta, alpha in ((0.4, 0.2), (-0.2, 0.02)):   # reward: α = 0.2; penalty: α = 0.02
        ctl = two_exemplar_module(c=1)
        d = ctl.decide([0.1, 0.0], 0.0, None, -3.0)
        lr = ctl.learn(target_delta - 0.4, FAR, -1.6)    # δ = z + (−1.6) − (−2) = z + 0.4
        delta = lr.td_error
        assert delta == pytest.approx(target_delta, abs=1e-12)
        eps = np.array([0.8, 0.6]) * (d.l - d.mu) / d.sigma**2          # eq. 6.8 (angle unit 1°)
        np.testing.assert_allclose(ctl.weights, np.array([10.0, -20.0]) + alpha * delta * eps, atol=1e-12)


def test_eq_6_8_in_prototype_units():
    # angle_unit_deg = 22.5: ε = a (l − μ)/u / (σ/u)², Δw (degrees) = u · α δ ε.
    ctl = build([[0.0, 0.0]], [0], [0.0], b=[-2.0], d=[0.4], c=[1], pa_deg=[0.0], angle_unit_deg=22.5)
    d = ctl.decide([0.0, 0.0], 0.0, None, -3.0)
    lr = ctl.learn(-0.1, FAR, -2.0)
    u = 22.5
    expected = u * 0.02 * lr.td_error * 1.0 * ((d.l - d.mu) / u) / (d.sigma / u) ** 2
    assert ctl.weights[0] == pytest.approx(expected, abs=1e-12)
    assert ctl.weights[0] == pytest.approx(0.02 * -0.1 * d.l * (u / d.sigma) ** 2, abs=1e-12)  # μ = 0


def test_eq_6_8_is_zero_when_sigma_is_zero():
    ctl = build([[0.0, 0.0]], [0], [5.0], b=[-2.0], d=[0.4], c=[0], pa_deg=[0.0])
    ctl.decide([0.0, 0.0], 0.0, None, -3.0)
    ctl.learn(1.0, FAR, -2.0)                              # a large reward, but l − μ = 0 and σ = 0
    assert ctl.weights[0] == 5.0 and np.all(np.isfinite(ctl.weights))


def test_winner_is_the_module_of_the_most_active_exemplar_not_the_largest_sum():
    # Module 0 has two exemplars at distance 0.2 (a = 0.5 each, sum 1.0); module 1 one at 0.1 (a = 0.75).
    ctl = build([[0.2, 0.0], [-0.2, 0.0], [0.0, 0.1]], [0, 0, 1], [0.0, 0.0, 0.0], b=[-1.0, -1.0],
                d=[0.4, 0.4], c=[0, 0], pa_deg=[0.0, 90.0])
    d = ctl.decide([0.0, 0.0], 0.0, None, -1.0)
    assert d.module == 1 and d.prototype_deg == 90.0


@pytest.mark.parametrize("c, at_zero, expected_pa", [(1, True, 0.0), (2, True, 0.0), (3, True, 135.0),
                                                     (6, True, 135.0), (0, True, 135.0), (0, False, 0.0),
                                                     (3, False, 135.0)])
def test_prototype_switch_every_k_exp_uses(c, at_zero, expected_pa):
    # Module 0 wins (nearer exemplar); module 1 is also activated and has the better b.
    # c = 0 is divisible by k_exp = 3 (the chapter's text, the default); k_exp_at_zero=False keeps pa_j there.
    ctl = build([[0.0, 0.0], [0.3, 0.0]], [0, 1], [0.0, 0.0], b=[-2.0, -1.0], d=[0.4, 0.4], c=[c, 0],
                pa_deg=[0.0, 135.0], k_exp_at_zero=at_zero)
    d = ctl.decide([0.05, 0.0], 0.0, None, -1.0)
    assert d.module == 0 and d.prototype_deg == expected_pa


def test_prototype_switch_keeps_the_winners_own_prototype_on_a_tie():
    # Module 1 wins (its exemplar is nearer); modules 0 and 2 are activated too. b: 0 ties with 1,
    # 2 is worse: nothing is better than the winner, so it keeps 90° (not module 0's 135°).
    ctl = build([[0.0, 0.0], [0.3, 0.0], [0.0, 0.3]], [0, 1, 2], [0.0, 0.0, 0.0], b=[-1.0, -1.0, -4.0],
                d=[0.4, 0.4, 0.4], c=[0, 3, 0], pa_deg=[135.0, 90.0, 45.0])
    d = ctl.decide([0.25, 0.0], 0.0, None, -1.0)
    assert d.module == 1 and d.prototype_deg == 90.0
    # Two others tie above the winner: the lower id is borrowed.
    ctl = build([[0.0, 0.0], [0.3, 0.0], [0.0, 0.3]], [0, 1, 2], [0.0, 0.0, 0.0], b=[-0.5, -1.0, -0.5],
                d=[0.4, 0.4, 0.4], c=[0, 3, 0], pa_deg=[135.0, 90.0, 45.0])
    d = ctl.decide([0.25, 0.0], 0.0, None, -1.0)
    assert d.module == 1 and d.prototype_deg == 135.0


def test_literal_k_exp_reading_switches_at_c_zero_too():
    ctl = build([[0.0, 0.0], [0.3, 0.0]], [0, 1], [0.0, 0.0], b=[-2.0, -1.0], d=[0.4, 0.4], c=[0, 0],
                pa_deg=[0.0, 135.0], k_exp_at_zero=True)
    assert ctl.decide([0.05, 0.0], 0.0, None, -1.0).prototype_deg == 135.0


def test_sigma_grows_with_c():
    for c in (1, 2, 4):
        ctl = build([[0.0, 0.0]], [0], [0.0], b=[-1.0], d=[0.4], c=[c], pa_deg=[0.0], sigma_per_c_deg=7.5)
        assert ctl.decide([0.0, 0.0], 0.0, None, -1.0).sigma == 7.5 * c


def test_variance_reading_makes_sigma_squared_proportional_to_c():
    # sigma_reading 'variance': σ² = 16 c, so σ = 4, 8, 12 for c = 1, 4, 9; l = μ + σ · N(0, 1).
    for c, sigma in ((1, 4.0), (4, 8.0), (9, 12.0)):
        ctl = build([[0.0, 0.0]], [0], [5.0], b=[-1.0], d=[0.4], c=[c], pa_deg=[0.0], sigma_per_c_deg=4.0,
                    sigma_reading="variance")
        step = ctl.decide([0.0, 0.0], 0.0, None, -1.0)
        assert step.sigma == sigma
        assert step.l == 5.0 + sigma * first_normal()
