"""Small hand-built controllers in a 2-D input space, so every number can be worked by hand."""

from __future__ import annotations

import numpy as np

from teseo_bullet.learner import Controller, LearnerConfig

FAR = np.array([50.0, 50.0])  # a situation no exemplar covers


def config(**overrides) -> LearnerConfig:
    """The paper's constants in a 2-D input space; angle unit 1° so eq. 6.8 reads in degrees, and
    linear activations (a = 1 − r/d) so the hand-computed numbers stay short."""
    base = dict(n_inputs=2, angle_unit_deg=1.0, sigma_per_c_deg=10.0, activation="linear")
    base.update(overrides)
    return LearnerConfig(**base)


def build(centres, module, weights, b, d, c, pa_deg, *, seed: int = 7, settled=None, **overrides) -> Controller:
    return Controller.from_arrays(
        config(**overrides), centres=np.asarray(centres, dtype=float), exemplar_module=np.asarray(module),
        weights=np.asarray(weights, dtype=float), b=np.asarray(b, dtype=float), d=np.asarray(d, dtype=float),
        c=np.asarray(c, dtype=np.int64), pa_deg=np.asarray(pa_deg, dtype=float),
        settled=None if settled is None else np.asarray(settled), rng=np.random.default_rng(seed))


def first_normal(seed: int = 7) -> float:
    """The first standard normal the controller's generator will draw."""
    return float(np.random.default_rng(seed).standard_normal())
