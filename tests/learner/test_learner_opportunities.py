"""The four learning opportunities (§6.1–6.4) change exactly what the chapter says."""

from __future__ import annotations

import math

import numpy as np
import pytest

from teseo_bullet.learner import Controller, LearnerConfig
from tests.learner.helpers import FAR, build, config


# --------------------------------------------------------------------- 6.1 / 5.2 growth
def test_first_situation_founds_a_module_with_the_papers_initial_values():
    ctl = Controller(config(), np.random.default_rng(0))
    d = ctl.decide([0.2, 0.3], 67.5, "track_boundary", -4.25)
    assert (d.source, d.module, d.reflex, d.action_deg, d.prototype_deg) == ("reflex", -1, "track_boundary",
                                                                            67.5, 67.5)
    assert d.exploration_deg == 0.0 and np.isnan(d.mu) and np.isnan(d.sigma) and np.isnan(d.l)
    assert d.b_value == -4.25
    t = ctl.tables()
    np.testing.assert_array_equal(t["modules"]["b"], [-4.25])
    np.testing.assert_array_equal(t["modules"]["d"], [0.4])        # k_d
    np.testing.assert_array_equal(t["modules"]["c"], [0])
    np.testing.assert_array_equal(t["modules"]["pa_deg"], [67.5])  # the reflex
    np.testing.assert_array_equal(t["exemplars"]["centre"], [[0.2, 0.3]])
    np.testing.assert_array_equal(t["exemplars"]["weight"], [0.0])
    np.testing.assert_array_equal(t["exemplars"]["module"], [0])


def one_module(pa=0.0, d=0.5):
    return build([[0.0, 0.0]], [0], [3.0], b=[-1.0], d=[d], c=[2], pa_deg=[pa])


@pytest.mark.parametrize("x, reflex_deg, joins", [
    ([0.85, 0.0], 0.0, True),      # ‖x − v‖ = 0.85 < k_d + d_j = 0.9 and reflex = pa: joins
    ([0.85, 0.0], 22.5, False),    # overlaps but another action: new module
    ([0.95, 0.0], 0.0, False),     # same action but no overlap: new module
])
def test_growth_joins_only_when_fields_overlap_and_reflex_equals_prototype(x, reflex_deg, joins):
    ctl = one_module()
    d = ctl.decide(x, reflex_deg, "move_to_goal", -2.5)
    assert d.source == "reflex" and ctl.n_exemplars == 2
    if joins:
        assert ctl.n_modules == 1 and ctl.exemplar_module[1] == 0
        assert ctl.radius[1] == 0.5 and d.b_value == -1.0       # the module's width and value
        np.testing.assert_array_equal(ctl.c, [2])               # the joined module is otherwise untouched
    else:
        assert ctl.n_modules == 2 and ctl.exemplar_module[1] == 1
        assert (ctl.b[1], ctl.d[1], ctl.c[1], ctl.pa_deg[1]) == (-2.5, 0.4, 0, reflex_deg)
        assert d.b_value == -2.5
    assert ctl.weights[1] == 0.0


def test_centre_overlap_test_is_stricter():
    ctl = build([[0.0, 0.0]], [0], [0.0], b=[-1.0], d=[0.5], c=[0], pa_deg=[0.0], growth_overlap="centre")
    ctl.decide([0.85, 0.0], 0.0, None, -2.0)   # 0.85 ≥ d_j: under 'centre' it does not overlap
    assert ctl.n_modules == 2


@pytest.mark.parametrize("overlap, x, joins", [
    # Module 0 holds exemplars at (0, 0) and (0.9, 0), width 0.4 (L1); a new field of width 0.4
    # meets an exemplar's iff r < 0.8. From (1.6, 0): 0.7 from the second, 1.6 from the first.
    ("spheres", [1.6, 0.0], True),
    ("every", [1.6, 0.0], False),
    ("every", [0.5, 0.1], True),       # 0.6 and 0.5: it meets both
    ("centre", [0.5, 0.1], False),     # neither holds its centre (r < 0.4)
])
def test_overlap_with_one_or_every_field_of_the_module(overlap, x, joins):
    ctl = build([[0.0, 0.0], [0.9, 0.0]], [0, 0], [0.0, 0.0], b=[-1.0], d=[0.4], c=[0], pa_deg=[0.0],
                growth_overlap=overlap)
    d = ctl.decide(x, 0.0, None, -2.0)
    assert d.source == "reflex" and ctl.n_exemplars == 3
    assert (ctl.n_modules == 1) is joins


def test_growth_joins_the_module_of_the_nearest_qualifying_exemplar():
    ctl = build([[0.0, 0.0], [1.5, 0.0]], [0, 1], [0.0, 0.0], b=[-1.0, -1.0], d=[0.4, 0.4], c=[0, 0],
                pa_deg=[0.0, 0.0])
    ctl.decide([0.7, 0.0], 0.0, None, -2.0)    # 0.7 from module 0, 0.8 from module 1: both overlap
    assert ctl.exemplar_module[2] == 0


def test_reflex_step_updates_b_of_the_module_growth_chose():
    ctl = one_module()
    ctl.decide([0.85, 0.0], 22.5, "track_boundary", -2.5)      # founds module 1 with b = −2.5
    lr = ctl.learn(-0.4, FAR, -2.0)
    delta = -0.4 + (-2.0) - (-2.5)                               # 0.1
    assert lr.opportunity == "unexperienced" and lr.module == 1
    assert lr.td_error == pytest.approx(delta)
    assert ctl.b[1] == pytest.approx(-2.5 + 0.75 * delta)
    assert ctl.b[0] == -1.0 and ctl.weights[0] == 3.0 and ctl.c[0] == 2   # nothing else learns
    np.testing.assert_array_equal(ctl.centres, [[0.0, 0.0], [0.85, 0.0]])


# --------------------------------------------------------------------- 6.2 within expectations
def network_step(ctl, x, z, b_next, reflex_deg=0.0):
    d = ctl.decide(x, reflex_deg, None, -9.0)
    return d, ctl.learn(z, FAR, b_next)


def test_reward_widens_resets_counter_and_moves_prototype_when_closer_to_another():
    ctl = build([[0.0, 0.0]], [0], [20.0], b=[-1.0], d=[0.4], c=[0], pa_deg=[0.0])
    d, lr = network_step(ctl, [0.0, 0.0], -0.1, -0.5)          # δ = −0.1 − 0.5 + 1 = 0.4 > 0
    assert d.action_deg == 20.0 and lr.opportunity == "within" and lr.td_error > 0
    assert ctl.d[0] == pytest.approx(0.5) and ctl.c[0] == 0
    assert ctl.pa_deg[0] == 22.5                               # 20° is closer to 22.5° than to 0°
    assert ctl.radius[0] == pytest.approx(0.5)                 # exemplars follow their module's width


def test_reward_keeps_prototype_when_action_is_nearest_to_it():
    ctl = build([[0.0, 0.0]], [0], [11.0], b=[-1.0], d=[0.4], c=[0], pa_deg=[0.0])
    network_step(ctl, [0.0, 0.0], -0.1, -0.5)
    assert ctl.pa_deg[0] == 0.0


def test_reward_resets_a_positive_counter():
    ctl = build([[0.0, 0.0]], [0], [0.0], b=[-1.0], d=[0.4], c=[4], pa_deg=[0.0])
    network_step(ctl, [0.0, 0.0], 0.0, 0.0)
    assert ctl.c[0] == 0


def test_reward_width_is_capped_by_d_max():
    ctl = build([[0.0, 0.0]], [0], [0.0], b=[-1.0], d=[0.45], c=[0], pa_deg=[0.0], d_max=0.5)
    network_step(ctl, [0.0, 0.0], 0.0, 0.0)
    assert ctl.d[0] == 0.5


def test_width_grows_without_cap_by_default_and_none_caps_it_at_one_and_a_half_k_d():
    widths = {}
    for d_max in (None, math.inf):
        ctl = build([[0.0, 0.0]], [0], [0.0], b=[-1.0], d=[0.4], c=[0], pa_deg=[0.0], d_max=d_max)
        for _ in range(4):                                     # four rewards (δ > 0), +0.1 each
            network_step(ctl, [0.0, 0.0], 0.0, 0.0)
        widths[d_max] = float(ctl.d[0])
    assert widths[None] == pytest.approx(0.6)                  # 1.5 · k_d, k_d = 0.4
    assert widths[math.inf] == pytest.approx(0.8)
    assert LearnerConfig(k_d=0.8, d_max=None).d_cap == pytest.approx(1.2)
    assert LearnerConfig().d_cap == math.inf                   # the chapter: "d_j is increased by 0.1"


@pytest.mark.parametrize("zero_is_reward", [False, True])
def test_a_zero_td_error_is_a_penalty_unless_zero_is_reward(zero_is_reward):
    # §5.4: a reward is "when Teseo behaves better than expected", δ > 0; δ = 0 is not.
    ctl = build([[0.0, 0.0]], [0], [20.0], b=[-1.0], d=[0.4], c=[1], pa_deg=[0.0],
                zero_is_reward=zero_is_reward)
    _, lr = network_step(ctl, [0.0, 0.0], -0.25, -0.75)        # δ = −0.25 − 0.75 + 1 = 0 exactly
    assert lr.opportunity == "within" and lr.td_error == 0.0
    assert ctl.b[0] == -1.0                                    # β · 0: no change either way
    if zero_is_reward:
        assert (ctl.c[0], ctl.d[0], ctl.pa_deg[0]) == (0, pytest.approx(0.5), 22.5)
    else:
        assert (ctl.c[0], ctl.d[0], ctl.pa_deg[0]) == (2, pytest.approx(0.3), 0.0)


def test_penalty_counts_and_narrows_down_to_half_k_d():
    ctl = build([[0.0, 0.0]], [0], [0.0], b=[-1.0], d=[0.45], c=[0], pa_deg=[0.0])
    widths = []
    for _ in range(4):
        _, lr = network_step(ctl, [0.0, 0.0], -0.2, -1.0)      # δ = −0.2 + b_next − b_j, small and < 0
        assert lr.opportunity == "within" and lr.td_error < 0
        widths.append(float(ctl.d[0]))
    np.testing.assert_allclose(widths, [0.35, 0.25, 0.2, 0.2])  # floor k_d/2 = 0.2
    assert ctl.c[0] == 4
    assert ctl.pa_deg[0] == 0.0


# --------------------------------------------------------------------- 6.3 rather badly
def test_rather_badly_narrows_and_leaves_an_unassigned_exemplar_then_growth_assigns_it():
    ctl = build([[0.0, 0.0]], [0], [4.0], b=[-1.0], d=[0.4], c=[1], pa_deg=[0.0])
    x = np.array([0.1, 0.0])
    before_w, before_b, before_c = ctl.weights.copy(), ctl.b.copy(), ctl.c.copy()
    d = ctl.decide(x, 90.0, None, -9.0)
    lr = ctl.learn(-2.0, FAR, -1.0)                            # δ = −2 < k_z = −0.5
    assert d.module == 0 and lr.opportunity == "badly"
    assert ctl.d[0] == pytest.approx(0.3)
    np.testing.assert_array_equal(ctl.weights[:1], before_w)   # no weight, value or counter change
    np.testing.assert_array_equal(ctl.b, before_b)
    np.testing.assert_array_equal(ctl.c, before_c)
    np.testing.assert_array_equal(ctl.centres[0], [0.0, 0.0])  # no tuning
    assert ctl.n_exemplars == 2 and ctl.exemplar_module[1] == -1
    np.testing.assert_array_equal(ctl.centres[1], x)
    assert ctl.weights[1] == 0.0 and ctl.radius[1] == 0.4      # u_radius = k_d
    # A similar situation: e_u is the most active exemplar, so the reflexes act ...
    d2 = ctl.decide([0.12, 0.0], 90.0, "avoid_collision", -1.7)
    assert d2.source == "reflex" and d2.reflex == "avoid_collision"
    # ... and growth assigns e_u itself (no new exemplar) — here to a new module (90° ≠ pa_0).
    assert ctl.n_exemplars == 2 and ctl.n_modules == 2
    assert ctl.exemplar_module[1] == 1
    assert (ctl.b[1], ctl.d[1], ctl.c[1], ctl.pa_deg[1]) == (-1.7, 0.4, 0, 90.0)
    ctl.learn(-0.1, FAR, -1.7)
    # From now on the situation belongs to the new module.
    assert ctl.decide([0.12, 0.0], 0.0, None, -1.0).module == 1


@pytest.mark.parametrize("radius, width, reflexes_act", [
    (None, 0.4, False),       # k_d: at y, a_u = 1 − 0.1/0.4 = 0.75 < a_m = 1 − 0.2/0.9 = 0.778, the module wins
    ("module", 0.9, True),    # d_j after the decrease: a_u = 1 − 0.1/0.9 = 0.889 > 0.778, e_u is the closest
])
def test_unassigned_exemplar_width_k_d_or_the_judging_modules(radius, width, reflexes_act):
    ctl = build([[0.0, 0.0]], [0], [0.0], b=[-1.0], d=[1.0], c=[0], pa_deg=[0.0], unassigned_radius=radius)
    assert ctl.decide([0.3, 0.0], 90.0, None, -9.0).module == 0
    assert ctl.learn(-2.0, FAR, -1.0).opportunity == "badly"    # δ = −2 + (−1) − (−1) = −2 < k_z
    assert ctl.d[0] == pytest.approx(0.9)
    assert ctl.exemplar_module[1] == -1 and ctl.radius[1] == pytest.approx(width)
    d = ctl.decide([0.2, 0.0], 90.0, "avoid_collision", -1.5)   # 0.1 from e_u, 0.2 from the module's exemplar
    assert (d.source == "reflex") == reflexes_act


def test_unassigned_radius_is_a_positive_number_none_or_module():
    for bad in (0.0, -0.4, "modules"):
        with pytest.raises(Exception, match="unassigned_radius"):
            LearnerConfig(unassigned_radius=bad)
    assert LearnerConfig(unassigned_radius="module").u_radius == 0.4


def test_unassigned_exemplar_joins_an_overlapping_module_with_the_same_prototype():
    ctl = build([[0.0, 0.0], [0.6, 0.0]], [0, 1], [0.0, 0.0], b=[-1.0, -3.0], d=[0.4, 0.4], c=[1, 0],
                pa_deg=[0.0, 45.0])
    ctl.decide([0.1, 0.0], 0.0, None, -9.0)
    ctl.learn(-2.0, FAR, -1.0)                                 # badly: e_u at (0.1, 0)
    ctl.decide([0.1, 0.0], 45.0, "track_boundary", -2.0)       # reflex 45° = pa_1, and e_u overlaps module 1
    assert ctl.exemplar_module[2] == 1 and ctl.n_modules == 2 and ctl.radius[2] == 0.4


@pytest.mark.parametrize("elsewhere", [True, False])
def test_unassigned_exemplar_never_rejoins_the_module_that_judged_it_badly(elsewhere):
    # Module 0 (pa 0°) acts rather badly at (0.1, 0); the reflex then proposes 0° there again.
    # §6.3: the situation "needs to be classified into a different module", so by default
    # growth founds a new module for the e_u; reclassify_elsewhere=False lets it rejoin module 0.
    ctl = build([[0.0, 0.0]], [0], [0.0], b=[-1.0], d=[0.4], c=[1], pa_deg=[0.0],
                reclassify_elsewhere=elsewhere)
    ctl.decide([0.1, 0.0], 0.0, None, -9.0)
    assert ctl.learn(-2.0, FAR, -1.0).opportunity == "badly"   # e_u 1 at (0.1, 0), left by module 0
    d = ctl.decide([0.1, 0.0], 0.0, "move_to_goal", -2.0)      # reflex 0° = pa_0, fields overlap
    assert d.source == "reflex" and ctl.n_exemplars == 2
    if elsewhere:
        assert ctl.n_modules == 2 and ctl.exemplar_module[1] == 1
        assert (ctl.b[1], ctl.d[1], ctl.pa_deg[1]) == (-2.0, 0.4, 0.0)   # founded with b̂, k_d, the reflex
    else:
        assert ctl.n_modules == 1 and ctl.exemplar_module[1] == 0


def test_an_unassigned_exemplar_may_join_another_module_with_the_same_prototype():
    # Left by module 0's badly step, e_u overlaps module 0 and module 1, both with pa 0°:
    # it joins module 1 though module 0's exemplar is nearer.
    ctl = build([[0.0, 0.0], [0.5, 0.0]], [0, 1], [0.0, 0.0], b=[-1.0, -3.0], d=[0.4, 0.4], c=[1, 0],
                pa_deg=[0.0, 0.0])
    ctl.decide([0.1, 0.0], 0.0, None, -9.0)
    assert ctl.learn(-2.0, FAR, -1.0).opportunity == "badly"
    ctl.decide([0.1, 0.0], 0.0, "move_to_goal", -2.0)
    assert ctl.n_modules == 2 and ctl.exemplar_module[2] == 1


# --------------------------------------------------------------------- 6.4 goal reached
def two_module_path():
    ctl = build([[0.0, 0.0], [1.0, 0.0]], [0, 1], [20.0, 0.0], b=[-1.0, -0.9], d=[0.4, 0.4], c=[0, 0],
                pa_deg=[0.0, 0.0])
    assert ctl.decide([0.0, 0.0], 0.0, None, -9.0).action_deg == 20.0
    lr1 = ctl.learn(-0.2, [1.0, 0.0], -9.0)         # δ = −0.2 − 0.9 + 1 = −0.1: penalty
    assert ctl.decide([1.0, 0.0], 0.0, None, -9.0).action_deg == 0.0
    lr2 = ctl.learn(-0.1, FAR, -0.2)                # δ = −0.1 − 0.2 + 0.9 = 0.6: reward
    assert (lr1.opportunity, lr2.opportunity) == ("within", "within")
    return ctl


def test_goal_replay_runs_backwards_from_the_goal():
    ctl = two_module_path()
    b0 = -1.0 + 0.075 * -0.1                         # −1.0075 after the online step
    b1 = -0.9 + 0.75 * 0.6                           # −0.45
    assert ctl.b[0] == pytest.approx(b0) and ctl.b[1] == pytest.approx(b1)
    assert ctl.pa_deg[0] == 0.0                      # a penalty does not move the prototype
    j, alpha, z = ctl.path()
    np.testing.assert_array_equal(j, [0, 1])
    np.testing.assert_array_equal(alpha, [20.0, 0.0])
    np.testing.assert_array_equal(z, [-0.2, -0.1])
    ctl.end_trial(True)
    # Last step first: δ = z + 0 (goal) − b_1.
    d1 = -0.1 + 0.0 - b1                             # 0.35
    b1_new = b1 + 0.75 * d1
    # Then the first step, with the *replayed* b_1 (forward order would use −0.45).
    d0 = -0.2 + b1_new - b0                          # 0.62
    assert ctl.b[1] == pytest.approx(b1_new, abs=1e-12)
    assert ctl.b[0] == pytest.approx(b0 + 0.75 * d0, abs=1e-12)
    assert ctl.pa_deg[0] == 22.5                     # δ ≥ k_z and α = 20° is closer to 22.5°
    assert ctl.pa_deg[1] == 0.0
    assert ctl.path_length == 0


def test_goal_replay_updates_prototype_before_value():
    # One step with replay δ = −0.5035 < k_z: the prototype must not move. Had b been replayed
    # first, δ recomputed with the new b would be −0.4657 ≥ k_z and pa would move to 22.5°.
    ctl = build([[0.0, 0.0]], [0], [20.0], b=[0.3], d=[0.4], c=[0], pa_deg=[0.0])
    ctl.decide([0.0, 0.0], 0.0, None, -9.0)
    ctl.learn(-0.22, FAR, 0.3)                       # online δ = −0.22: penalty, b = 0.2835
    b = 0.3 + 0.075 * -0.22
    assert ctl.b[0] == pytest.approx(b)
    ctl.end_trial(True)
    delta = -0.22 + 0.0 - b
    assert delta < -0.5 < (1 - 0.075) * delta
    assert ctl.pa_deg[0] == 0.0
    assert ctl.b[0] == pytest.approx(b + 0.075 * delta, abs=1e-12)


def test_no_replay_when_the_goal_is_not_reached():
    ctl = two_module_path()
    b, pa = ctl.b.copy(), ctl.pa_deg.copy()
    ctl.end_trial(False)
    np.testing.assert_array_equal(ctl.b, b)
    np.testing.assert_array_equal(ctl.pa_deg, pa)
    assert ctl.path_length == 0


def test_call_order_is_enforced():
    ctl = one_module()
    with pytest.raises(RuntimeError):
        ctl.learn(0.0, FAR, 0.0)
    ctl.decide([0.0, 0.0], 0.0, None, -1.0)
    with pytest.raises(RuntimeError):
        ctl.decide([0.0, 0.0], 0.0, None, -1.0)


def test_reflex_direction_must_be_one_of_the_sixteen():
    ctl = Controller(config(), np.random.default_rng(0))
    with pytest.raises(ValueError, match="prototypical directions"):
        ctl.decide([0.0, 0.0], 10.0, "move_to_goal", -1.0)
    ctl.decide([0.0, 0.0], 180.0, "move_to_goal", -1.0)      # 180° is the direction −180°
    assert ctl.pa_deg[0] == -180.0


def test_critic_on_badly_steps_is_an_option():
    ctl = build([[0.0, 0.0]], [0], [4.0], b=[-1.0], d=[0.4], c=[1], pa_deg=[0.0], critic_when_badly=True)
    ctl.decide([0.1, 0.0], 90.0, None, -9.0)
    lr = ctl.learn(-2.0, FAR, -1.0)                            # δ = −2
    assert lr.opportunity == "badly"
    assert ctl.b[0] == pytest.approx(-1.0 + 0.075 * -2.0)
    assert ctl.n_exemplars == 2 and ctl.exemplar_module[1] == -1


def test_replay_beta_sets_one_rate_for_both_signs():
    ctl = build([[0.0, 0.0], [1.0, 0.0]], [0, 1], [20.0, 0.0], b=[-1.0, -0.9], d=[0.4, 0.4], c=[0, 0],
                pa_deg=[0.0, 0.0], replay_beta=0.5)
    ctl.decide([0.0, 0.0], 0.0, None, -9.0)
    ctl.learn(-0.2, [1.0, 0.0], -9.0)                # online, as in two_module_path: b0 = −1.0075
    ctl.decide([1.0, 0.0], 0.0, None, -9.0)
    ctl.learn(-0.1, FAR, -0.2)                       # b1 = −0.45
    b0, b1 = -1.0 + 0.075 * -0.1, -0.9 + 0.75 * 0.6
    ctl.end_trial(True)
    b1_new = b1 + 0.5 * (-0.1 + 0.0 - b1)            # δ = 0.35 > 0: 0.5, not 0.75
    b0_new = b0 + 0.5 * (-0.2 + b1_new - b0)
    assert ctl.b[1] == pytest.approx(b1_new, abs=1e-12)
    assert ctl.b[0] == pytest.approx(b0_new, abs=1e-12)
    # a negative replay δ uses 0.5 too (eq. 6.5 would use 0.075)
    ctl2 = build([[0.0, 0.0]], [0], [0.0], b=[0.3], d=[0.4], c=[0], pa_deg=[0.0], replay_beta=0.5)
    ctl2.decide([0.0, 0.0], 0.0, None, -9.0)
    ctl2.learn(-0.22, FAR, 0.3)                      # online δ = −0.22: b = 0.2835
    b = 0.3 + 0.075 * -0.22
    ctl2.end_trial(True)
    assert ctl2.b[0] == pytest.approx(b + 0.5 * (-0.22 - b), abs=1e-12)


def test_deferred_exemplars_wait_for_the_end_of_the_trial():
    ctl = Controller(config(defer_new_exemplars=True), np.random.default_rng(0))
    d1 = ctl.decide([0.0, 0.0], 45.0, "move_to_goal", -2.0)      # nothing known: the reflex, growth
    assert d1.source == "reflex" and ctl.n_exemplars == 1 and ctl.exemplar_module[0] == 0
    ctl.learn(-0.25, [0.0, 0.0], -2.0)
    # The same situation again in the same trial: the new exemplar waits, the reflex acts again
    # (and growth joins the new situation to module 0: it overlaps and 45° = pa_0).
    d2 = ctl.decide([0.0, 0.0], 45.0, "move_to_goal", -2.0)
    assert d2.source == "reflex" and ctl.n_exemplars == 2 and ctl.n_modules == 1
    ctl.learn(-0.25, FAR, -2.0)
    ctl.end_trial(False)
    # Next trial: module 0 wins.
    d3 = ctl.decide([0.0, 0.0], 90.0, "track_boundary", -2.0)
    assert d3.source == "network" and d3.module == 0 and d3.prototype_deg == 45.0
    ctl.learn(-0.25, FAR, -2.0)
    ctl.end_trial(False)
    # Without deferring, the second visit of trial 1 is the network's.
    lit = Controller(config(), np.random.default_rng(0))
    lit.decide([0.0, 0.0], 45.0, "move_to_goal", -2.0)
    lit.learn(-0.25, [0.0, 0.0], -2.0)
    assert lit.decide([0.0, 0.0], 45.0, "move_to_goal", -2.0).source == "network"


def test_deferring_leaves_unassigned_exemplars_active_at_once():
    ctl = build([[0.0, 0.0]], [0], [0.0], b=[-1.0], d=[0.4], c=[0], pa_deg=[0.0], defer_new_exemplars=True)
    ctl.decide([0.1, 0.0], 0.0, None, -9.0)
    assert ctl.learn(-3.0, FAR, -1.0).opportunity == "badly"           # e_u at (0.1, 0)
    assert ctl.decide([0.1, 0.0], 90.0, "avoid_collision", -1.0).source == "reflex"   # e_u acts now
