"""Hypothesis properties of the controller under arbitrary situations, reflexes and reinforcements."""

from __future__ import annotations

import math
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from teseo_bullet.learner import Controller, LearnerConfig, wrap_deg

unit = st.floats(0.0, 1.0, allow_nan=False)
step = st.tuples(
    st.lists(unit, min_size=4, max_size=4),          # a 4-D situation
    st.integers(-8, 8),                               # reflex direction index (8 → 180° = −180°)
    st.floats(-3.0, 0.0, allow_nan=False),            # z
    st.floats(-20.0, 0.0, allow_nan=False),           # b̂
)


@settings(max_examples=60, deadline=None)
@given(steps=st.lists(step, min_size=1, max_size=60), seed=st.integers(0, 2**32 - 1),
       k_d=st.sampled_from([0.2, 0.4, 0.8]), sigma=st.sampled_from([0.0, 7.5, 40.0]),
       activation=st.sampled_from(["linear", "quadratic"]), reached=st.booleans())
def test_invariants_hold_along_any_sequence(steps, seed, k_d, sigma, activation, reached):
    cfg = LearnerConfig(n_inputs=4, k_d=k_d, sigma_per_c_deg=sigma, activation=activation)
    ctl = Controller(cfg, np.random.default_rng(seed))
    for i, (x, k, z, b_hat) in enumerate(steps):
        x = np.asarray(x)
        a = ctl.activations(x)
        assert np.all((a >= 0.0) & (a <= 1.0))
        d = ctl.decide(x, 22.5 * k, "move_to_goal", b_hat)
        assert -180.0 <= d.action_deg < 180.0
        assert -45.0 <= d.exploration_deg <= 45.0
        assert d.prototype_deg % 22.5 == 0.0 and -180.0 <= d.prototype_deg < 180.0
        # the action is the prototype plus s on the circle: s stays within ±45° of pa
        assert abs(wrap_deg(d.action_deg - d.prototype_deg) - d.exploration_deg) < 1e-9
        assert math.isfinite(d.b_value)
        if d.source == "network":
            assert all(math.isfinite(v) for v in (d.mu, d.sigma, d.l))
        x_next = np.asarray(steps[(i + 1) % len(steps)][0])
        lr = ctl.learn(z, x_next, b_hat)
        assert math.isfinite(lr.td_error) and math.isfinite(lr.b_value)
        assert np.all(ctl.d >= cfg.d_floor - 1e-12)
        assert np.all(ctl.radius >= cfg.d_floor - 1e-12)
    ctl.end_trial(reached)
    t = ctl.tables()
    for table in t.values():
        for name, col in table.items():
            assert np.all(np.isfinite(col)), name
    assert np.all(ctl.d >= cfg.d_floor - 1e-12)
    assert np.all(np.isin(ctl.pa_deg, 22.5 * np.arange(-8, 8)))


@settings(max_examples=30, deadline=None)
@given(X=st.lists(st.lists(unit, min_size=4, max_size=4), min_size=1, max_size=30), seed=st.integers(0, 1000))
def test_greedy_answers_are_in_range(X, seed):
    rng = np.random.default_rng(seed)
    n, m = 12, 5
    ctl = Controller.from_arrays(LearnerConfig(n_inputs=4), centres=rng.random((n, 4)),
                                 exemplar_module=rng.integers(-1, m, n), weights=rng.normal(0, 100, n),
                                 b=rng.normal(-3, 1, m), d=rng.uniform(0.2, 1.0, m), c=rng.integers(0, 5, m),
                                 pa_deg=22.5 * rng.integers(-8, 8, m))
    g = ctl.greedy(np.asarray(X))
    ok = g.module >= 0
    assert np.all((g.action_deg[ok] >= -180) & (g.action_deg[ok] < 180))
    assert np.all(np.isnan(g.action_deg[~ok]))


def test_learner_imports_neither_pybullet_nor_gymnasium():
    # Load teseo_bullet.learner under a bare parent package (the real teseo_bullet/__init__
    # registers the Gymnasium env) while any import of pybullet or gymnasium fails.
    package_dir = Path(__file__).resolve().parents[2] / "teseo_bullet"
    code = textwrap.dedent(f"""
        import importlib.abc, sys, types
        class Block(importlib.abc.MetaPathFinder):
            def find_spec(self, name, path=None, target=None):
                if name.split(".")[0] in ("pybullet", "pybullet_data", "gymnasium"):
                    raise ImportError("blocked: " + name)
                return None
        sys.meta_path.insert(0, Block())
        parent = types.ModuleType("teseo_bullet")
        parent.__path__ = [{str(package_dir)!r}]
        sys.modules["teseo_bullet"] = parent
        import teseo_bullet.learner, teseo_bullet.learner.bench, teseo_bullet.learner.synthetic
        from teseo_bullet.learner import Controller
        c = Controller()
        assert not any(m.split(".")[0] in ("pybullet", "gymnasium") for m in sys.modules)
        print("ok")
    """)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "ok"
