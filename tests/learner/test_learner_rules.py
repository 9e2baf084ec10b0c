"""The chapter's rules as pure functions (teseo_bullet.learner.rules) on hand-computed numbers,
and the extensions as parts: which a config runs, and that each hook a part defines is called."""

from __future__ import annotations

import inspect

import numpy as np
import pytest

from teseo_bullet.errors import ConfigError
from teseo_bullet.learner import LearnerConfig, learner_preset, rules
from teseo_bullet.learner import controller as controller_module
from teseo_bullet.learner import extensions

from .helpers import build

CFG = LearnerConfig()


def test_distances_in_the_three_readings():
    v = np.array([[0.0, 0.0], [1.0, 1.0]])
    x = np.array([0.3, 0.4])
    assert rules.distances(v, x, "l1").tolist() == pytest.approx([0.7, 1.3])
    assert rules.distances(v, x, "euclidean").tolist() == pytest.approx([0.5, (0.49 + 0.36) ** 0.5])
    assert rules.distances(v, x, "squared").tolist() == pytest.approx([0.25, 0.85])


def test_activation_shapes_and_the_newest_wins_a_tie():
    r, d = np.array([0.0, 0.2, 0.4, 0.5]), np.full(4, 0.4)
    assert rules.activation(r.copy(), d, "linear").tolist() == pytest.approx([1.0, 0.5, 0.0, 0.0])
    assert rules.activation(r.copy(), d, "quadratic").tolist() == pytest.approx([1.0, 0.75, 0.0, 0.0])
    assert rules.most_active(np.array([0.2, 0.9, 0.9, 0.1])) == 2


def test_reach_is_the_sum_of_widths_or_of_their_roots():
    assert rules.reach(0.4, 0.4, "l1") == pytest.approx(0.8)
    assert rules.reach(0.4, 0.0, "l1") == 0.4
    assert rules.reach(0.25, 0.04, "squared") == pytest.approx((0.5 + 0.2) ** 2)


def test_the_k_exp_prototype_rule():
    b, pa = np.array([-2.0, -1.0, -1.0]), np.array([0, 4, 8])
    active = np.array([0, 1, 2, -1])

    def prototype(c_j, j, config=CFG):   # the pa index the winner uses: that of the lending module
        return pa[rules.prototype_module(c_j, j, active, b, config)]

    assert prototype(1, 0) == 0       # 1 is not divisible by 3: pa_j
    assert prototype(3, 0) == 4       # best b: modules 1 and 2 tie, lowest id
    assert prototype(0, 0) == 4       # 0 is divisible by 3 (the text)
    assert prototype(0, 0, LearnerConfig(k_exp_at_zero=False)) == 0
    assert prototype(3, 2) == 8       # the winner among the best keeps its own
    # the module lending the prototype, for the same cases
    assert [rules.prototype_module(c, j, active, b, CFG) for c, j in ((1, 0), (3, 0), (0, 0), (3, 2))] == [0, 1, 1, 2]
    assert rules.prototype_module(0, 0, active, b, LearnerConfig(k_exp_at_zero=False)) == 0


def test_the_output_unit_eqs_6_1_to_6_3():
    assert rules.output_mean(np.array([10.0, -20.0]), np.array([0.5, 0.25])) == pytest.approx(0.0)
    rng = np.random.default_rng(3)
    expected = 5.0 + 2.0 * float(np.random.default_rng(3).standard_normal())
    assert rules.sample_l(5.0, 2.0, rng) == expected
    assert rules.sample_l(5.0, 0.0, rng) == 5.0                # σ = 0: no draw
    assert rules.deviation(60.0, 45.0) == 45.0 and rules.deviation(-50.0, 45.0) == -45.0
    assert rules.action(170.0, 20.0) == -170.0


def test_td_error_critic_and_its_rates():
    delta = rules.td_error(-0.5, -3.0, -4.0)                   # −0.5 + (−3) − (−4) = 0.5
    assert delta == pytest.approx(0.5)
    assert rules.critic_rate(delta, CFG) == 0.75 and rules.critic_rate(-0.1, CFG) == 0.075
    assert rules.critic_rate(0.0, CFG) == 0.75                 # δ = 0 is on β's reward side
    assert rules.critic(-4.0, 0.5, 0.75) == pytest.approx(-3.625)


def test_tuning_and_the_weight_step():
    v = np.array([[0.0, 0.0], [1.0, 1.0]])
    out = rules.tune(v, np.array([1.0, 0.5]), np.array([1.0, 0.0]), 0.1)
    assert out is v
    np.testing.assert_allclose(v, [[0.1, 0.0], [1.0, 0.95]])
    # Δw = u α δ a (l − μ)/u / (σ/u)² with u = 22.5: α 0.2 (δ > 0), a 0.5, l − μ 4.5°, σ 9°.
    step = rules.weight_step(np.array([0.5]), 14.5, 10.0, 9.0, 2.0, CFG)
    assert step[0] == pytest.approx(22.5 * 0.2 * 2.0 * 0.5 * (4.5 / 22.5) / (9.0 / 22.5) ** 2)
    assert rules.weight_step(np.array([0.5]), 14.5, 10.0, 9.0, -2.0, CFG)[0] == pytest.approx(-step[0] / 10)


def test_reward_penalty_and_the_width_of_a_module():
    assert rules.is_reward(0.1, CFG) and not rules.is_reward(0.0, CFG)
    assert rules.is_reward(0.0, LearnerConfig(zero_is_reward=True))
    assert rules.widen(0.4, CFG) == pytest.approx(0.5)
    assert rules.widen(0.6, LearnerConfig(d_max=0.65)) == 0.65
    assert rules.shrink(0.4, CFG) == pytest.approx(0.3)
    assert rules.shrink(0.25, CFG) == 0.2                      # clamped at k_d / 2
    assert rules.shrink(0.2, CFG) == 0.2


def test_prototypes_nearest_and_strictly_closer():
    assert rules.nearest_direction(30.0, CFG) == 1
    assert rules.nearest_direction(-22.5, CFG) == 15
    assert rules.closer_prototype(30.0, 0, CFG) == 1           # 7.5° from 22.5°, 30° from 0°
    assert rules.closer_prototype(11.25, 0, CFG) == 0          # a tie keeps pa_j


def test_growth_joins_the_module_of_the_nearest_overlapping_exemplar_with_the_same_prototype():
    ex_module, d, pa = np.array([0, 1, 1, -1]), np.array([0.4, 0.4]), np.array([2, 2])
    cand, dist = np.arange(4), np.array([0.7, 0.5, 0.9, 0.1])
    one = LearnerConfig(growth_overlap="spheres")
    assert rules.growth_target(cand, dist, ex_module, d, pa, 2, 0.4, one) == 1
    assert rules.growth_target(cand, dist, ex_module, d, pa, 2, 0.4, one, exclude=1) == 0
    assert rules.growth_target(cand, dist, ex_module, d, pa, 3, 0.4, one) == -1   # another prototype
    centre = LearnerConfig(growth_overlap="centre")
    assert rules.growth_target(cand, dist, ex_module, d, pa, 2, 0.4, centre) == -1  # no r < d_j
    every = LearnerConfig(growth_overlap="every")
    members = {0: np.array([0.7]), 1: np.array([0.5, 0.9])}.__getitem__   # module 1's second is 0.9 away
    assert rules.growth_target(cand, dist, ex_module, d, pa, 2, 0.4, every, member_distances=members) == 0
    with pytest.raises(ValueError, match="member_distances"):
        rules.growth_target(cand, dist, ex_module, d, pa, 2, 0.4, every)


def test_paper_runs_no_part_and_ours_runs_every_one():
    from teseo_bullet.learner import Controller

    assert Controller(learner_preset("paper")).parts == ()
    fields = {cls.field for cls in vars(extensions).values()
              if inspect.isclass(cls) and issubclass(cls, extensions.Part) and cls is not extensions.Part}
    ours = Controller(learner_preset("ours")).parts
    assert set(ours) | {"stuck_c"} == fields and "stuck_c" not in ours


def test_every_hook_a_part_defines_is_one_the_controller_calls():
    known = set(controller_module._HOOKS) | {"mask", "take", "replay_rate", "save", "load"}
    for cls in vars(extensions).values():
        if inspect.isclass(cls) and issubclass(cls, extensions.Part):
            public = {n for n, _ in inspect.getmembers(cls) if not n.startswith("_") and n != "field"}
            assert public <= known, (cls.__name__, public - known)


def test_settled_modules_need_a_config_that_settles():
    with pytest.raises(ConfigError, match="settled modules need settle_factor"):
        build([[0.0, 0.0]], [0], [0.0], b=[-2.0], d=[0.4], c=[0], pa_deg=[0.0], settled=[True])
    ctl = build([[0.0, 0.0]], [0], [0.0], b=[-2.0], d=[0.4], c=[0], pa_deg=[0.0], settled=[False])
    assert not ctl.settled.any()
