"""The chapter's rules, one pure function each (Millán & Torras, §§4–6; SPEC §7).

Each function names the equation or section it computes and changes nothing it is not
given: the controller (:mod:`teseo_bullet.learner.controller`) holds the state and calls
them in the chapter's order. Angles are degrees; prototypical actions are direction
indices (0 … n_directions − 1, index k at k · 360/n_directions).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from teseo_bullet.angles import wrap_deg
from teseo_bullet.learner.config import LearnerConfig


# ---------------------------------------------------------------- §4.1 classification
def distances(centres: np.ndarray, x: np.ndarray, metric: str) -> np.ndarray:
    """r of situation x from each row of ``centres``: Σ|x − v| ('l1'), ‖x − v‖ ('euclidean')
    or ‖x − v‖² ('squared'). Rows of ``centres`` and ``x`` may also be paired (both 2-D)."""
    diff = centres - x
    if metric == "l1":
        np.abs(diff, out=diff)
        return np.add.reduce(diff, axis=1)
    diff *= diff
    if metric == "squared":
        return np.add.reduce(diff, axis=1)
    return np.sqrt(np.add.reduce(diff, axis=1))


def activation(r: np.ndarray, d: np.ndarray, shape: str) -> np.ndarray:
    """§4.1: a = max(0, 1 − r/d) ('linear') or max(0, 1 − (r/d)²) ('quadratic'): 1 at the
    centre, 0 at and beyond the field's width d."""
    ratio = r / d
    if shape == "quadratic":
        ratio *= ratio
    # In place: the same arithmetic as max(0, 1 − ratio) without two temporaries.
    np.subtract(1.0, ratio, out=ratio)
    return np.maximum(ratio, 0.0, out=ratio)


def most_active(act: np.ndarray) -> int:
    """Position of the highest activation; ties go to the most recent exemplar.

    Preferring the newest exemplar on a tie is what lets an exemplar of §6.3, created at
    exactly a situation an older exemplar is centred on, be "the closest exemplar".
    """
    return act.shape[0] - 1 - int(act[::-1].argmax())


def reach(radius, extra, metric: str):
    """The largest r at which a field of width ``radius`` meets one of width ``extra`` centred
    at x (``extra`` = 0: the field itself). For a metric, radius + extra; for the squared
    reading, whose fields are Euclidean balls of radius √d, (√radius + √extra)²."""
    if metric == "squared":
        return (np.sqrt(radius) + math.sqrt(extra)) ** 2 if extra else radius
    return radius + extra if extra else radius


# ---------------------------------------------------------------- §4.2 the output unit
def prototype_module(c_j: int, j: int, active_modules: np.ndarray, b: np.ndarray, config: LearnerConfig) -> int:
    """§4.2: the module whose prototype the winner j uses: j unless c_j is divisible by k_exp;
    then the module activated by the situation with the best b_m (j itself when it is among
    the best, else the lowest id among those tied). ``active_modules`` are the modules of the
    active exemplars."""
    if c_j % config.k_exp != 0 or (c_j == 0 and not config.k_exp_at_zero):
        return int(j)
    mods = active_modules[active_modules >= 0]
    b_mods = b[mods]
    tied = mods[b_mods == b_mods.max()]
    return int(j) if bool((tied == j).any()) else int(tied.min())


def output_mean(weights: np.ndarray, act: np.ndarray) -> float:
    """Eq. 6.1: μ = Σ_k w_jk a_jk over the winning module's active exemplars."""
    return float(weights @ act)


def sample_l(mu: float, sigma: float, rng: np.random.Generator) -> float:
    """Eq. 6.2: l ~ N(μ, σ); l = μ when σ = 0 (no draw)."""
    return mu + sigma * float(rng.standard_normal()) if sigma > 0.0 else mu


def deviation(l: float, s_max_deg: float) -> float:
    """Eq. 6.3: s = l clipped to [−s_max, s_max] (the two neighbouring prototypes each side)."""
    return min(max(l, -s_max_deg), s_max_deg)


def action(pa_deg: float, s: float) -> float:
    """α = pa + s, wrapped to [−180, 180)."""
    return wrap_deg(pa_deg + s)


# ---------------------------------------------------------------- §5 learning
def td_error(z: float, b_next: float, b_j: float) -> float:
    """Eq. 6.5's bracket: δ = z(t+1) + b_i(t) − b_j(t)."""
    return z + b_next - b_j


def critic_rate(delta: float, config: LearnerConfig) -> float:
    """β of eq. 6.5: 0.75 when Teseo behaves better than expected (δ ≥ 0), else 0.075."""
    return config.beta_reward if delta >= 0.0 else config.beta_penalty


def critic(b_j: float, delta: float, beta: float) -> float:
    """Eq. 6.5: b_j(t + 1) = b_j(t) + β δ."""
    return b_j + beta * delta


def tune(v: np.ndarray, act: np.ndarray, x: np.ndarray, eta: float) -> np.ndarray:
    """Eq. 6.6, in place on ``v`` (the winner's active exemplars): v += η a (x − v)."""
    v += eta * act[:, None] * (x - v)
    return v


def weight_step(act: np.ndarray, l: float, mu: float, sigma: float, delta: float,
                config: LearnerConfig) -> np.ndarray:
    """Eqs. 6.7–6.8: Δw_jk = α δ ε_jk with ε_jk = a_jk (l − μ) / σ², in units of
    ``angle_unit_deg`` and returned in degrees; α = 0.2 on reward (δ > 0), else 0.02.
    Only for σ > 0 (with σ = 0, l = μ and ε's limit in mean is 0: no step)."""
    alpha = config.alpha_reward if delta > 0.0 else config.alpha_penalty
    unit = config.angle_unit_deg
    eligibility = act * ((l - mu) / unit) / (sigma / unit) ** 2
    return unit * alpha * delta * eligibility


def is_reward(delta: float, config: LearnerConfig) -> bool:
    """§6.2: a reward is "better than expected" (δ > 0; δ = 0 too with ``zero_is_reward``)."""
    return delta > 0.0 or (delta == 0.0 and config.zero_is_reward)


def widen(d_j: float, config: LearnerConfig) -> float:
    """§6.2, reward: d_j + 0.1 (never beyond ``d_cap``)."""
    return min(d_j + config.d_step, config.d_cap)


def shrink(d_j: float, config: LearnerConfig) -> float:
    """§6.2 penalty and §6.3: d_j − 0.1 while d_j > k_d/2, never below k_d/2."""
    floor = config.d_floor
    if d_j > floor:
        return max(d_j - config.d_step, floor)
    return d_j


def nearest_direction(angle_deg: float, config: LearnerConfig) -> int:
    """Index of the prototypical action nearest to an angle (ties: numpy's round-half-even)."""
    return int(np.rint(angle_deg / config.direction_step_deg)) % config.n_directions


def closer_prototype(action_deg: float, pa_idx: int, config: LearnerConfig) -> int:
    """§6.2 / §6.4: the prototype π the action is strictly closer to than to pa_j (else pa_j)."""
    step = config.direction_step_deg
    pi = nearest_direction(action_deg, config)
    to_pi = abs(wrap_deg(action_deg - pi * step))
    to_pa = abs(wrap_deg(action_deg - pa_idx * step))
    return pi if to_pi < to_pa else pa_idx


# ---------------------------------------------------------------- §5.2 growth
def growth_target(cand: np.ndarray, dist: np.ndarray, ex_module: np.ndarray, d: np.ndarray,
                  pa: np.ndarray, pa_idx: int, new_r: float, config: LearnerConfig,
                  exclude: int = -1, member_distances: Callable[[int], np.ndarray] | None = None) -> int:
    """§5.2: the module a new exemplar joins, or −1 to found a new one.

    It joins a module when its field overlaps the module's exemplar fields and the reflex
    equals the module's prototype; among several, the module owning the nearest overlapping
    exemplar. "Overlaps" is ``config.growth_overlap``: one of the fields (``spheres``), every
    one of them (``every``: ``member_distances(m)`` gives the distances of all of module m's
    exemplars from the new one), or one field holding the new centre (``centre``).
    ``cand``/``dist``: exemplars near the new one and their distances; ``ex_module``, ``d``,
    ``pa``: the store's arrays. Module ``exclude`` (≥ 0) is never joined.
    """
    if cand.size == 0:
        return -1
    mods = ex_module[cand]
    assigned = mods >= 0
    safe = np.where(assigned, mods, 0)
    d_mod = d[safe]
    if config.growth_overlap == "centre":
        overlap = dist < d_mod
    else:
        overlap = dist < reach(d_mod, new_r, config.metric)
    ok = assigned & overlap & (pa[safe] == pa_idx) & (mods != exclude)
    if config.growth_overlap == "every" and np.any(ok):
        if member_distances is None:
            raise ValueError("growth_overlap 'every' needs member_distances")
        for m in np.unique(mods[ok]):
            if not np.all(member_distances(int(m)) < reach(d[m], new_r, config.metric)):
                ok &= mods != m
    if not np.any(ok):
        return -1
    pos = np.flatnonzero(ok)
    return int(mods[pos[np.argmin(dist[pos])]])
