"""The distance reading of §4.1 (`metric`): 'euclidean', 'squared' and 'l1' on hand-computed numbers."""

from __future__ import annotations

import math

import numpy as np
import pytest

from teseo_bullet.errors import ConfigError
from teseo_bullet.learner import Controller, LearnerConfig
from tests.learner.helpers import build


def lone_exemplar(metric: str, d: float = 0.4, **kw):
    # One module, one exemplar at the origin of a 2-D space, width d, prototype 0°.
    return build([[0.0, 0.0]], [0], [0.0], b=[-1.0], d=[d], c=[1], pa_deg=[0.0], metric=metric, **kw)


@pytest.mark.parametrize("metric, expected", [
    # x = (0.1, 0.2): ‖x‖ = √0.05, ‖x‖² = 0.05, Σ|x| = 0.3; a = 1 − r / 0.4
    ("euclidean", 1.0 - math.sqrt(0.05) / 0.4),
    ("squared", 1.0 - 0.05 / 0.4),
    ("l1", 1.0 - 0.3 / 0.4),
])
def test_activation_reads_r_in_the_chosen_metric(metric, expected):
    ctl = lone_exemplar(metric)
    assert ctl.activations([0.1, 0.2])[0] == pytest.approx(expected, abs=1e-15)


def test_the_squared_reading_is_a_euclidean_ball_of_radius_root_d():
    ctl = lone_exemplar("squared")
    edge = math.sqrt(0.4)
    assert ctl.activations([edge * 0.999, 0.0])[0] > 0.0
    assert ctl.activations([edge * 1.001, 0.0])[0] == 0.0
    # The same point lies outside the Euclidean and the L1 fields of width 0.4.
    assert lone_exemplar("euclidean").activations([0.6, 0.0])[0] == 0.0
    assert lone_exemplar("l1").activations([0.3, 0.2])[0] == 0.0   # Σ|x| = 0.5 > 0.4


@pytest.mark.parametrize("metric, x, joins", [
    # A reflex at 0° (= pa_0) from x with ‖x‖ = 1.2: the new field (width k_d = 0.4) meets module 0's
    # (width 0.4) iff r < the metric's reach: Euclidean 0.8, squared (√0.4 + √0.4)² = 1.6 (r = 1.44).
    ("euclidean", [1.2, 0.0], False),
    ("squared", [1.2, 0.0], True),
    ("squared", [1.3, 0.0], False),          # r = 1.69 > 1.6
    ("l1", [0.5, 0.25], True),               # r = 0.75 < 0.8
    ("l1", [0.5, 0.35], False),              # r = 0.85 > 0.8 (its Euclidean norm is only 0.61)
])
def test_growth_overlap_uses_the_metrics_reach(metric, x, joins):
    ctl = lone_exemplar(metric)
    d = ctl.decide(x, 0.0, "move_to_goal", -2.0)
    assert d.source == "reflex" and ctl.n_exemplars == 2
    assert (ctl.n_modules == 1) is joins


@pytest.mark.parametrize("metric", ["squared", "l1"])
def test_screened_path_greedy_and_decide_agree_with_brute_force(metric, monkeypatch):
    # Past DIRECT_MAX exemplars Store.near screens by the squared Euclidean distance; the screen
    # must keep every exemplar the metric makes active, and greedy must classify like decide.
    import teseo_bullet.learner.store as store_module

    rng = np.random.default_rng(11)
    n, m = 400, 40
    centres = rng.random((n, 40))
    radius = 5.0 if metric == "squared" else 11.5   # several active exemplars per situation, many not
    ctl = Controller.from_arrays(LearnerConfig(metric=metric, activation="linear"), centres=centres,
                                 exemplar_module=np.arange(n) % m,
                                 weights=rng.normal(0, 10, n), b=rng.normal(-3, 1, m), d=np.full(m, radius),
                                 c=np.zeros(m, dtype=np.int64), pa_deg=22.5 * rng.integers(-8, 8, m))
    X = centres[rng.integers(0, n, 30)] + rng.normal(0, 0.06, (30, 40))
    diff = X[:, None, :] - centres[None, :, :]
    r = (diff**2).sum(axis=2) if metric == "squared" else np.abs(diff).sum(axis=2)
    brute = np.maximum(0.0, 1.0 - r / radius)
    assert (brute > 0).sum(axis=1).min() >= 3 and (brute == 0).sum(axis=1).min() >= 200
    monkeypatch.setattr(store_module, "DIRECT_MAX", 0)
    g = ctl.greedy(X)
    for k in range(X.shape[0]):
        np.testing.assert_allclose(ctl.activations(X[k]), brute[k], rtol=0, atol=1e-12)
        dec = ctl.decide(X[k], 0.0, "move_to_goal", -3.0)
        ctl._pending = None
        assert dec.module == g.module[k] == ctl.exemplar_module[int(np.argmax(brute[k]))]


def test_metric_is_checked_and_saved():
    with pytest.raises(ConfigError, match="metric must be one of") as info:
        LearnerConfig(metric="cosine")
    assert "\n" not in str(info.value)
    cfg = LearnerConfig(metric="squared")
    assert LearnerConfig.from_dict(cfg.to_dict()) == cfg
    # A config saved before `metric` existed was made with Euclidean fields, not today's default.
    old = {k: v for k, v in LearnerConfig().to_dict().items() if k != "metric"}
    assert LearnerConfig.from_dict(old) == LearnerConfig(metric="euclidean")
    # Likewise a config saved without d_max and k_exp_at_zero had the cap at 1.5 k_d and pa_j at c_j = 0.
    old = {k: v for k, v in LearnerConfig().to_dict().items() if k not in ("d_max", "k_exp_at_zero")}
    assert LearnerConfig.from_dict(old) == LearnerConfig(d_max=None, k_exp_at_zero=False)
    # ... and one saved without reclassify_elsewhere let an e_u rejoin the module that left it.
    old = {k: v for k, v in LearnerConfig().to_dict().items() if k != "reclassify_elsewhere"}
    assert LearnerConfig.from_dict(old) == LearnerConfig(reclassify_elsewhere=False)
    # ... and one saved without activation had linear ones.
    old = {k: v for k, v in LearnerConfig().to_dict().items() if k != "activation"}
    assert LearnerConfig.from_dict(old) == LearnerConfig(activation="linear")
    assert LearnerConfig.from_dict(LearnerConfig().to_dict()) == LearnerConfig()  # inf saved as "inf"


@pytest.mark.parametrize("metric, x, width, expected", [
    ("l1", [5.0, 0.0], 11.5, 1.0 - 5.0 / 11.5),        # ‖x‖² = 25 > 11.5: the screen must use reach²
    ("l1", [3.0, 4.0], 7.5, 1.0 - 7.0 / 7.5),
    ("squared", [2.0, 0.0], 5.0, 1.0 - 4.0 / 5.0),     # ‖x‖² = 4 < 5
])
def test_the_screen_keeps_every_active_exemplar(metric, x, width, expected, monkeypatch):
    import teseo_bullet.learner.store as store_module

    monkeypatch.setattr(store_module, "DIRECT_MAX", 0)   # force the screened path
    ctl = lone_exemplar(metric, d=width)
    assert ctl.activations(x)[0] == pytest.approx(expected, abs=1e-15)
    assert ctl.greedy(np.asarray([x])).module.tolist() == [0]
