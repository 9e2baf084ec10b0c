"""Teseo's controller: a modular, growing actor-critic (Millán & Torras, §§4–6; SPEC §7).

State lives in contiguous numpy arrays grown by doubling:

* exemplars — centres ``(capacity, n_inputs)`` float64, the module each belongs to (−1 for
  an exemplar of §6.3 that belongs to no module), the weight of its link to the output unit
  (degrees) and its receptive-field width (the module's d_j, or ``config.u_radius``);
* modules — b_j, d_j, c_j, the prototypical action pa_j (stored as a direction index) and
  whether the module has settled (``LearnerConfig.settle_factor``).

Per-step work is a few numpy expressions over those arrays; there is no Python loop over
exemplars or modules on the decide/learn path. Distances are screened with one
matrix-vector product (‖v‖² − 2v·x + ‖x‖²) and then recomputed exactly, as ‖x − v‖, for the
few exemplars that can be active, so results do not depend on the screening's rounding.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from teseo_bullet.angles import wrap_deg
from teseo_bullet.errors import ConfigError, DatasetError
from teseo_bullet.learner.config import LearnerConfig
from teseo_bullet.learner.records import Decision, Greedy, Learning
from teseo_bullet.task import reflexes as _reflexes
from teseo_bullet.task.situation import SituationConfig, ranges_m

SNAPSHOT_FORMAT = "teseo_bullet.learner.Controller"
SNAPSHOT_VERSION = 1
_SCREEN_SLACK = 1e-9  # absolute slack on squared distances: far above the screening's rounding
_DIRECT_MAX = 256  # up to this many exemplars, _near computes every distance without screening
_ARANGE = np.arange(_DIRECT_MAX, dtype=np.int64)
_ARANGE.setflags(write=False)
_GREEDY_CHUNK = 1 << 21  # situations × exemplars per block in greedy()


# The opportunity a reflex step is reported as, by the reason the reflexes acted (_Pending.kind).
_REFLEX_OPPORTUNITY = {"reflex": "unexperienced", "takeover": "takeover", "veto": "vetoed"}
# veto_blocked: the reflexes' lane test with their default geometry (the Nomad's radius, one
# step) and no margins, on the 40-vector's ranges.
_LANE_REFLEXES = _reflexes.ReflexConfig(front_margin_m=0.0, side_margin_m=0.0)
_LANE_SITUATION = SituationConfig()


@dataclass
class _Pending:
    """The decision awaiting its learning step."""

    kind: str            # "reflex" | "network" | "takeover" (forced by reflexes_after) | "veto" (veto_blocked)
    module: int          # j(t)
    action_deg: float    # α(t)
    x: np.ndarray        # the situation of the decision
    members: np.ndarray  # active exemplars of j (network steps)
    act: np.ndarray      # their activations
    l: float
    mu: float
    sigma: float


class Controller:
    """The modular growing actor-critic.

    Call order per trial: ``decide`` → ``learn`` for every step, then ``end_trial``.
    """

    def __init__(self, config: LearnerConfig | None = None, rng: np.random.Generator | None = None) -> None:
        self._config = LearnerConfig() if config is None else config
        if not isinstance(self._config, LearnerConfig):
            raise ConfigError(f"Controller: config must be a LearnerConfig, got {type(config).__name__}")
        # None means a fixed seed, never OS entropy: the learner is reproducible by default.
        self._rng = np.random.default_rng(0) if rng is None else rng
        n_in = self._config.n_inputs
        self._centres = np.zeros((8, n_in))
        self._sqnorm = np.zeros(8)
        self._ex_module = np.full(8, -1, dtype=np.int64)
        self._ex_judged = np.full(8, -1, dtype=np.int64)  # the module whose 'rather badly' step left this e_u
        self._weights = np.zeros(8)
        self._radius = np.zeros(8)
        self._n_e = 0
        self._b = np.zeros(8)
        self._d = np.zeros(8)
        self._c = np.zeros(8, dtype=np.int64)
        self._pa = np.zeros(8, dtype=np.int64)  # direction index 0..n_directions-1
        self._settled = np.zeros(8, dtype=bool)
        self._trial_b_hat: float | None = None  # b̂ of the trial's first situation (settle_factor)
        self._n_m = 0
        self._path_module: list[int] = []
        self._path_action: list[float] = []
        self._path_z: list[float] = []
        self._path_b: list[float] = []   # b_j(t) when decision t was taken (replay_runs)
        self._path_winner: list[int] = []  # the exemplar that won decision t (−1: a reflex acted)
        self._pending: _Pending | None = None
        self._carry_z = 0.0  # td_mode 'module': z accumulated while the same module continues
        self._bridge: _Pending | None = None  # bridge_reflexes: a network transition awaiting its end
        self._bridge_z = 0.0                  # z accumulated by it, through the reflex steps
        self._path_anchor: list[tuple[np.ndarray, int]] = []  # settle_anchor: weakly won steps
        self._path_badly: list[tuple[int, int]] = []  # settle_reclaim: (e_u left by §6.3, module judged)
        self._trial_first_e = 0  # exemplars from this index on were made in the current trial
        # learn() classifies x_next; decide() is then called with the same situation. With few
        # exemplars (the direct path of _near) the distances are kept and only the rows that
        # learn() changed (tuned or new exemplars) are recomputed: the same arithmetic per row.
        self._dist_key: bytes | None = None
        self._dist_cache = np.empty(0)
        self._x_shape = (n_in,)

    # ------------------------------------------------------------------ read-only state
    @property
    def config(self) -> LearnerConfig:
        return self._config

    @property
    def rng(self) -> np.random.Generator:
        """The exploration generator (eq. 6.2)."""
        return self._rng

    @property
    def n_exemplars(self) -> int:
        """Number of exemplars, including those that belong to no module."""
        return self._n_e

    @property
    def n_modules(self) -> int:
        return self._n_m

    @staticmethod
    def _ro(a: np.ndarray) -> np.ndarray:
        view = a.view()
        view.flags.writeable = False
        return view

    @property
    def centres(self) -> np.ndarray:
        """(n_exemplars, n_inputs) exemplar centres v_jk (read-only view)."""
        return self._ro(self._centres[: self._n_e])

    @property
    def exemplar_module(self) -> np.ndarray:
        """(n_exemplars,) module of each exemplar, −1 for none (read-only view)."""
        return self._ro(self._ex_module[: self._n_e])

    @property
    def weights(self) -> np.ndarray:
        """(n_exemplars,) weights w_jk, degrees (read-only view)."""
        return self._ro(self._weights[: self._n_e])

    @property
    def radius(self) -> np.ndarray:
        """(n_exemplars,) receptive-field width of each exemplar (read-only view)."""
        return self._ro(self._radius[: self._n_e])

    @property
    def b(self) -> np.ndarray:
        return self._ro(self._b[: self._n_m])

    @property
    def d(self) -> np.ndarray:
        return self._ro(self._d[: self._n_m])

    @property
    def c(self) -> np.ndarray:
        return self._ro(self._c[: self._n_m])

    @property
    def settled(self) -> np.ndarray:
        """(n_modules,) whether each module has settled (``LearnerConfig.settle_factor``; read-only view)."""
        return self._ro(self._settled[: self._n_m])

    @property
    def pa_deg(self) -> np.ndarray:
        """(n_modules,) prototypical actions, degrees in [−180, 180)."""
        return self._idx_to_deg(self._pa[: self._n_m])

    @property
    def path_length(self) -> int:
        """Number of (j, α, z) triples stored for the current trial's replay."""
        return len(self._path_module)

    def path(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The current trial's (j(t), α(t), z(t+1)) triples, oldest first, as copies."""
        return (np.array(self._path_module, dtype=np.int64), np.array(self._path_action, dtype=np.float64),
                np.array(self._path_z, dtype=np.float64))

    def tables(self) -> dict[str, dict[str, np.ndarray]]:
        """Plain copies of the state: ``{"modules": {...}, "exemplars": {...}}`` for DataFrames.

        modules: id, b, d, c, pa_deg, settled, n_exemplars. exemplars: id, module, weight, radius,
        centre (an (n, n_inputs) array) and v_00 … v_{n_inputs−1} (its columns).
        """
        n_e, n_m = self._n_e, self._n_m
        module = self._ex_module[:n_e].copy()
        counts = np.bincount(module[module >= 0], minlength=n_m)[:n_m].astype(np.int64)
        centre = self._centres[:n_e].copy()
        exemplars: dict[str, np.ndarray] = {
            "id": np.arange(n_e, dtype=np.int64),
            "module": module,
            "weight": self._weights[:n_e].copy(),
            "radius": self._radius[:n_e].copy(),
            "centre": centre,
        }
        for k in range(self._config.n_inputs):
            exemplars[f"v_{k:02d}"] = centre[:, k].copy()
        modules = {
            "id": np.arange(n_m, dtype=np.int64),
            "b": self._b[:n_m].copy(),
            "d": self._d[:n_m].copy(),
            "c": self._c[:n_m].copy(),
            "pa_deg": self.pa_deg.copy(),
            "settled": self._settled[:n_m].copy(),
            "n_exemplars": counts,
        }
        return {"modules": modules, "exemplars": exemplars}

    # ------------------------------------------------------------------ angles
    def _idx_to_deg(self, idx: np.ndarray) -> np.ndarray:
        return wrap_deg(idx.astype(np.float64) * self._config.direction_step_deg)

    def _nearest_idx(self, angle_deg: float) -> int:
        """Index of the prototypical action nearest to an angle (ties: numpy's round-half-even)."""
        n = self._config.n_directions
        return int(np.rint(angle_deg / self._config.direction_step_deg)) % n

    def _reflex_idx(self, reflex_action_deg: float) -> int:
        idx = self._nearest_idx(reflex_action_deg)
        off = abs(wrap_deg(reflex_action_deg - idx * self._config.direction_step_deg))
        if not math.isfinite(reflex_action_deg) or off > 1e-6:
            raise ValueError(
                f"reflex_action_deg must be one of the {self._config.n_directions} prototypical directions "
                f"(multiples of {self._config.direction_step_deg}°), got {reflex_action_deg!r}")
        return idx

    def _closer_prototype(self, action_deg: float, current_idx: int) -> int:
        """§6.2/§6.4: the prototype π the action is strictly closer to than to pa_j (else pa_j)."""
        step = self._config.direction_step_deg
        pi = self._nearest_idx(action_deg)
        to_pi = abs(wrap_deg(action_deg - pi * step))
        to_pa = abs(wrap_deg(action_deg - current_idx * step))
        return pi if to_pi < to_pa else current_idx

    # ------------------------------------------------------------------ storage
    def _grow_exemplars(self) -> None:
        cap = 2 * self._centres.shape[0]
        n = self._n_e
        centres = np.zeros((cap, self._config.n_inputs))
        centres[:n] = self._centres[:n]
        self._centres = centres
        for name, fill in (("_sqnorm", 0.0), ("_weights", 0.0), ("_radius", 0.0), ("_ex_module", -1),
                           ("_ex_judged", -1)):
            old = getattr(self, name)
            new = np.full(cap, fill, dtype=old.dtype)
            new[:n] = old[:n]
            setattr(self, name, new)

    def _grow_modules(self) -> None:
        cap = 2 * self._b.shape[0]
        n = self._n_m
        for name in ("_b", "_d", "_c", "_pa", "_settled"):
            old = getattr(self, name)
            new = np.zeros(cap, dtype=old.dtype)
            new[:n] = old[:n]
            setattr(self, name, new)

    def _add_exemplar(self, v: np.ndarray, module: int, radius: float, judged: int = -1) -> int:
        if self._n_e == self._centres.shape[0]:
            self._grow_exemplars()
        k = self._n_e
        self._centres[k] = v
        self._sqnorm[k] = float(v @ v)
        self._ex_module[k] = module
        self._ex_judged[k] = judged
        self._weights[k] = 0.0  # §5.2: a new link starts at zero
        self._radius[k] = radius
        self._n_e += 1
        return k

    def _add_module(self, b: float, pa_idx: int) -> int:
        if self._n_m == self._b.shape[0]:
            self._grow_modules()
        m = self._n_m
        self._b[m] = b
        self._d[m] = self._config.k_d
        self._c[m] = 0
        self._pa[m] = pa_idx
        self._settled[m] = False
        self._n_m += 1
        return m

    def _set_d(self, j: int, value: float) -> None:
        self._d[j] = value
        n = self._n_e
        self._radius[:n][self._ex_module[:n] == j] = value  # exemplars share their module's width

    # ------------------------------------------------------------------ activations
    def _check_x(self, x: Any, name: str) -> np.ndarray:
        arr = np.asarray(x, dtype=np.float64)
        if arr.shape != self._x_shape:
            raise ValueError(f"{name} must have shape ({self._config.n_inputs},), got {arr.shape}")
        if not math.isfinite(float(arr.sum())):  # one reduction catches NaN and infinity
            raise ValueError(f"{name} contains NaN or infinity")
        return arr

    def _near(self, x: np.ndarray, extra: float) -> tuple[np.ndarray, np.ndarray]:
        """Exemplars within reach of x (``_reach(radius, extra)``), with their exact distances r
        in the configured metric (index order)."""
        n = self._n_e
        if n == 0:
            return np.empty(0, dtype=np.int64), np.empty(0)
        if n <= _DIRECT_MAX:
            # Few exemplars: exact distances to all of them cost less than screening. Those
            # beyond reach are harmless: their activation is 0 and growth's overlap test
            # rejects them by the same bound.
            return _ARANGE[:n], self._distances(self._centres[:n], x)
        approx = self._centres[:n] @ x
        approx *= -2.0
        approx += self._sqnorm[:n]
        approx += float(x @ x)
        cand = (approx < self._screen_bound(self._radius[:n], extra) + _SCREEN_SLACK).nonzero()[0]
        return cand, self._distances(self._centres[cand], x)

    def _distances(self, centres: np.ndarray, x: np.ndarray) -> np.ndarray:
        """r of x from each row of centres: ‖x − v‖ ('euclidean'), ‖x − v‖² ('squared'), Σ|x − v| ('l1')."""
        diff = centres - x
        metric = self._config.metric
        if metric == "l1":
            np.abs(diff, out=diff)
            return np.add.reduce(diff, axis=1)
        diff *= diff
        if metric == "squared":
            return np.add.reduce(diff, axis=1)
        return np.sqrt(np.add.reduce(diff, axis=1))

    def _reach(self, radius: Any, extra: Any) -> Any:
        """The largest r at which a field of width ``radius`` meets one of width ``extra`` centred
        at x (``extra`` = 0: the field itself). For a metric, radius + extra; for the squared
        reading, whose fields are Euclidean balls of radius √d, (√radius + √extra)²."""
        if self._config.metric == "squared":
            return (np.sqrt(radius) + math.sqrt(extra)) ** 2 if extra else radius
        return radius + extra if extra else radius

    def _screen_bound(self, radius: np.ndarray, extra: float) -> np.ndarray:
        """Bound on the squared Euclidean distance that keeps every exemplar within reach."""
        reach = self._reach(radius, extra)
        if self._config.metric == "squared":
            return reach
        return reach * reach   # l1: Σ|x − v| < reach implies ‖x − v‖² < reach²

    def _activation(self, dist: np.ndarray, radius: np.ndarray) -> np.ndarray:
        """a = max(0, 1 − r/d) (linear) or max(0, 1 − (r/d)²): 1 at the centre, 0 outside."""
        ratio = dist / radius
        if self._config.activation == "quadratic":
            ratio *= ratio
        # In place: the same arithmetic as max(0, 1 − ratio) without two temporaries.
        np.subtract(1.0, ratio, out=ratio)
        return np.maximum(ratio, 0.0, out=ratio)

    @staticmethod
    def _most_active(act: np.ndarray) -> int:
        """Position of the highest activation; ties go to the most recent exemplar.

        Preferring the newest exemplar on a tie is what lets an exemplar of §6.3, created at
        exactly a situation an older exemplar is centred on, be "the closest exemplar".
        """
        return act.shape[0] - 1 - int(act[::-1].argmax())

    def _cached_near(self, x: np.ndarray, extra: float) -> tuple[np.ndarray, np.ndarray]:
        """_near, reusing the distances learn() kept for this very situation when it can."""
        n = self._n_e
        key, self._dist_key = self._dist_key, None
        if key is None or n > _DIRECT_MAX or x.tobytes() != key:
            return self._near(x, extra)
        dist = self._dist_cache
        m = dist.shape[0]
        if m < n:  # exemplars added since (by learn: an e_u): their distances, row by row alike
            dist = np.concatenate([dist, self._distances(self._centres[m:n], x)])
        return _ARANGE[:n], dist

    def _keep_distances(self, x: np.ndarray, dist: np.ndarray) -> None:
        if self._n_e <= _DIRECT_MAX:
            self._dist_key, self._dist_cache = x.tobytes(), dist

    def _refresh_distances(self, x: np.ndarray, rows: np.ndarray, centres: np.ndarray) -> None:
        """Recompute the kept distances of ``rows``, whose centres just moved to ``centres``."""
        if self._dist_key is not None and rows.size:
            self._dist_cache[rows] = self._distances(centres, x)

    def _classify(self, x: np.ndarray, extra: float = 0.0, *, cached: bool = False, keep: bool = False):
        """Activations of exemplars near x and the most active one (−1 if none is active)."""
        cand, dist = self._cached_near(x, extra) if cached else self._near(x, extra)
        if keep:
            self._keep_distances(x, dist)
        n = self._n_e
        act = self._activation(dist, self._radius[:n] if n <= _DIRECT_MAX else self._radius[cand])
        if self._config.defer_new_exemplars and self._trial_first_e < self._n_e:
            # This trial's growth waits for the trial's end (unassigned exemplars act at once).
            act[(cand >= self._trial_first_e) & (self._ex_module[cand] >= 0)] = 0.0
        pos = (act > 0.0).nonzero()[0]
        if pos.size == 0:
            return cand, dist, act, pos, -1
        return cand, dist, act, pos, int(cand[pos[self._most_active(act[pos])]])

    def activations(self, x: Any) -> np.ndarray:
        """(n_exemplars,) activation a_jk ∈ [0, 1] of every exemplar for situation x (no side effects)."""
        x = self._check_x(x, "x")
        out = np.zeros(self._n_e)
        cand, dist = self._near(x, 0.0)
        out[cand] = self._activation(dist, self._radius[cand])
        return out

    # ------------------------------------------------------------------ decide
    def decide(self, x: Any, reflex_action_deg: float, reflex: str | None, b_estimate: float) -> Decision:
        """Choose the action for situation ``x`` (§4, §6.1).

        ``reflex_action_deg`` and ``reflex`` are the reflexes' proposal for this situation
        (used only when no module classifies it); ``b_estimate`` is the no-module estimate of
        b for it (initialises b of a module founded by growth).
        """
        if self._pending is not None:
            raise RuntimeError("Controller.decide called twice without learn in between")
        x = self._check_x(x, "x")
        cfg = self._config
        if self._trial_b_hat is None:
            self._trial_b_hat = float(b_estimate)
        # Screen wide enough for growth's overlap test too (one pass serves both).
        extra = cfg.k_d if cfg.growth_overlap == "spheres" else 0.0
        cand, dist, act, pos, winner = self._classify(x, extra, cached=True)
        j = int(self._ex_module[winner]) if winner >= 0 else -1
        if 0 < cfg.reflexes_after <= len(self._path_module):
            # A trial this long is going round in circles: the reflexes finish it, and each
            # situation they meet becomes a new exemplar of their action (§6.1).
            return self._reflex_step(x, reflex_action_deg, reflex, b_estimate, cand, dist, -1, kind="takeover")
        if j < 0:
            return self._reflex_step(x, reflex_action_deg, reflex, b_estimate, cand, dist, winner)

        # §4.2: the winner's active exemplars feed the output unit.
        active_ex = cand[pos]
        active_mod = self._ex_module[active_ex]
        in_j = active_mod == j
        members, a_j = active_ex[in_j], act[pos[in_j]]
        # Prototype: pa_j unless c_j is divisible by k_exp; then the best-b activated module's.
        # A settled module never switches (its c_j stays 0; checked too for loaded states).
        c_j = int(self._c[j])
        if c_j % cfg.k_exp != 0 or (c_j == 0 and not cfg.k_exp_at_zero) or self._settled[j]:
            pa_idx = int(self._pa[j])
        else:
            mods = active_mod[active_mod >= 0]
            b_mods = self._b[mods]
            tied = mods[b_mods == b_mods.max()]
            # Ties: j itself when it is among the best (nothing better to borrow), else the lowest id.
            best = j if bool((tied == j).any()) else int(tied.min())
            pa_idx = int(self._pa[best])
        pa_deg = wrap_deg(pa_idx * cfg.direction_step_deg)
        mu = float(self._weights[members] @ a_j)                       # eq. 6.1
        sigma = cfg.sigma_of(int(self._c[j]))                           # σ (or σ²) ∝ c_j
        l = mu + sigma * float(self._rng.standard_normal()) if sigma > 0.0 else mu   # eq. 6.2
        s = min(max(l, -cfg.s_max_deg), cfg.s_max_deg)                 # eq. 6.3
        action = wrap_deg(pa_deg + s)
        if cfg.veto_blocked and not self._lane_free(x, action):
            # The sensed obstacles lie in the lane this move would sweep: avoid collision
            # subsumes the network too; the step is learned as an unexperienced one (§6.1).
            return self._reflex_step(x, reflex_action_deg, reflex, b_estimate, cand, dist, -1, kind="veto")
        self._pending = _Pending("network", j, action, x.copy(), members, a_j, l, mu, sigma)
        return Decision(action_deg=action, prototype_deg=pa_deg, exploration_deg=s, mu=mu, sigma=sigma, l=l,
                        module=j, source="network", reflex=None, b_value=float(self._b[j]))

    def _lane_free(self, x: np.ndarray, action_deg: float) -> bool:
        """veto_blocked: whether no obstacle sensed in x lies in the lane one step along action_deg sweeps.

        The reflexes' own lane test (``teseo_bullet.task.reflexes.free_directions``), with their
        default geometry and no margins: the disc's width, one step plus its radius long.
        """
        ir_m, sonar_m = ranges_m(x, _LANE_SITUATION)
        points = _reflexes.obstacle_points(ir_m, sonar_m, _LANE_SITUATION, _LANE_REFLEXES.robot_radius_m)
        free, _ = _reflexes.free_directions(points, _LANE_REFLEXES)
        return bool(free[_reflexes.direction_index(action_deg)])

    def _reflex_step(self, x: np.ndarray, reflex_action_deg: float, reflex: str | None, b_estimate: float,
                     cand: np.ndarray, dist: np.ndarray, winner: int, kind: str = "reflex") -> Decision:
        """§6.1 / §5.2: the reflex acts and growth puts the situation into a module."""
        cfg = self._config
        reflex_action_deg = float(reflex_action_deg)
        pa_idx = self._reflex_idx(reflex_action_deg)
        if not math.isfinite(float(b_estimate)):
            raise ValueError(f"b_estimate must be finite, got {b_estimate!r}")
        if winner >= 0:
            # The most active exemplar belongs to no module (§6.3): it is the one growth assigns.
            new_v = self._centres[winner].copy()
            new_r = float(self._radius[winner])
            cand, dist = self._near(new_v, new_r if cfg.growth_overlap == "spheres" else 0.0)
        else:
            new_v, new_r = x, cfg.k_d
        # §6.3: an e_u left by module j's 'rather badly' step "needs to be classified into a
        # different module", so growth does not put it back into j (reclassify_elsewhere).
        exclude = int(self._ex_judged[winner]) if winner >= 0 and cfg.reclassify_elsewhere else -1
        m = self._growth_target(cand, dist, pa_idx, new_r, exclude)
        if m < 0:
            m = self._add_module(float(b_estimate), pa_idx)
        if winner >= 0:
            self._ex_module[winner] = m
            self._radius[winner] = self._d[m]
        else:
            self._add_exemplar(new_v, m, float(self._d[m]))
        action = wrap_deg(reflex_action_deg)
        self._pending = _Pending(kind, m, action, x.copy(), np.empty(0, dtype=np.int64), np.empty(0),
                                 math.nan, math.nan, math.nan)
        return Decision(action_deg=action, prototype_deg=wrap_deg(pa_idx * cfg.direction_step_deg),
                        exploration_deg=0.0, mu=math.nan, sigma=math.nan, l=math.nan, module=-1,
                        source="reflex", reflex=reflex, b_value=float(self._b[m]))

    def _growth_target(self, cand: np.ndarray, dist: np.ndarray, pa_idx: int, new_r: float,
                       exclude: int = -1) -> int:
        """§5.2: the module a new exemplar joins, or −1 to found a new one.

        It joins a module when its field overlaps one of the module's exemplar fields and the
        reflex equals the module's prototype; among several, the module owning the nearest
        such exemplar. Module ``exclude`` (≥ 0) is never joined.
        """
        if cand.size == 0:
            return -1
        mods = self._ex_module[cand]
        assigned = mods >= 0
        safe = np.where(assigned, mods, 0)
        d_mod = self._d[safe]
        if self._config.growth_overlap == "spheres":
            overlap = dist < self._reach(d_mod, new_r)
        else:
            overlap = dist < d_mod
        ok = assigned & overlap & (self._pa[safe] == pa_idx) & (mods != exclude)
        if not np.any(ok):
            return -1
        pos = np.flatnonzero(ok)
        return int(mods[pos[np.argmin(dist[pos])]])

    # ------------------------------------------------------------------ learn
    def _winner_value(self, x_next: np.ndarray, b_estimate_next: float) -> tuple[float, int]:
        """(b_i(t), i): b of the module i winning the next situation, else (the caller's estimate, −1)."""
        *_, winner = self._classify(x_next, keep=True)
        i = int(self._ex_module[winner]) if winner >= 0 else -1
        if not math.isfinite(float(b_estimate_next)):
            raise ValueError(f"b_estimate_next must be finite, got {b_estimate_next!r}")
        if i >= 0:
            return float(self._b[i]), i
        return float(b_estimate_next), -1

    def _decrease_d(self, j: int) -> None:
        """§6.2/§6.3: d_j −= d_step while d_j > k_d/2, never below k_d/2."""
        floor = self._config.d_floor
        if self._d[j] > floor:
            self._set_d(j, max(float(self._d[j]) - self._config.d_step, floor))

    def learn(self, z: float, x_next: Any, b_estimate_next: float) -> Learning:
        """Learn from the reinforcement z(t+1) of the last decision and the next situation (§5, §6)."""
        p = self._pending
        if p is None:
            raise RuntimeError("Controller.learn called without a decision to learn from")
        z = float(z)
        if not math.isfinite(z):
            raise ValueError(f"z must be finite, got {z!r}")
        x_next = self._check_x(x_next, "x_next")
        cfg = self._config
        j = p.module
        b_decided = float(self._b[j])   # before this step's learning: b_j(t) as decided (replay_runs)
        b_next, i = self._winner_value(x_next, b_estimate_next)
        if cfg.td_mode == "module" and i == j and z >= cfg.k_z:
            # The same module continues: no transition yet; its z waits for the one that ends it.
            # A step that alone costs less than k_z (a collision, an emergency stop) always
            # ends the transition, so a module cannot keep driving into an obstacle unjudged.
            self._carry_z += z
            return self._close_step(p, z, z, "continued", b_decided)
        z_total = z + self._carry_z
        self._carry_z = 0.0
        if self._bridge is not None:
            # A network transition waiting through reflex steps: they cost it too; it ends
            # when a module wins the next situation (or this step is itself the network's).
            if p.kind == "network":
                self._close_bridge(float(self._b[j]), None)
            else:
                self._bridge_z += z_total
                if i >= 0:
                    self._close_bridge(b_next, x_next)
        if p.kind == "network" and i < 0 and cfg.bridge_reflexes:
            # The next situation is the reflexes': judge j once they hand back to a module.
            self._bridge, self._bridge_z = p, z_total
            return self._close_step(p, z, math.nan, "bridged", b_decided)
        delta = z_total + b_next - float(self._b[j])   # eq. 6.5's bracket
        beta = cfg.beta_reward if delta >= 0.0 else cfg.beta_penalty
        if p.kind != "network":
            # §6.1: the module growth put the situation into is j(t); only its b learns.
            self._b[j] += beta * delta                                                  # eq. 6.5
            opportunity = _REFLEX_OPPORTUNITY[p.kind]
        else:
            opportunity = self._judge(p, delta, x_next)
        return self._close_step(p, z, delta, opportunity, b_decided)

    def _close_bridge(self, b_next: float, x_next: np.ndarray | None) -> None:
        """bridge_reflexes: judge the waiting network transition with δ = Σz + b_next − b_j."""
        q, self._bridge = self._bridge, None
        delta = self._bridge_z + b_next - float(self._b[q.module])
        self._bridge_z = 0.0
        self._judge(q, delta, x_next)

    def _judge(self, p: _Pending, delta: float, x_next: np.ndarray | None) -> str:
        """§6.2 / §6.3 for a network decision p with TD error δ; returns the opportunity."""
        cfg = self._config
        j = p.module
        beta = cfg.beta_reward if delta >= 0.0 else cfg.beta_penalty
        if self._settled[j]:
            # A settled module keeps its route; only its value follows the returns.
            if delta >= cfg.k_z:
                opportunity = "within"
                self._b[j] += beta * delta                                              # eq. 6.5
            else:
                # The first 'rather badly' step unsettles it; the next one is §6.3's.
                opportunity = "badly"
                self._settled[j] = False
        elif delta >= cfg.k_z:
            opportunity = "within"
            members, a = p.members, p.act
            v = self._centres[members]
            v += cfg.eta * a[:, None] * (p.x - v)                                       # eq. 6.6
            self._centres[members] = v
            self._sqnorm[members] = np.add.reduce(v * v, axis=1)
            if x_next is None:
                self._dist_key = None
            else:
                self._refresh_distances(x_next, members, v)
            if p.sigma > 0.0:
                # eq. 6.8 in units of angle_unit_deg, converted back to degrees for w.
                alpha = cfg.alpha_reward if delta > 0.0 else cfg.alpha_penalty
                unit = cfg.angle_unit_deg
                eligibility = a * ((p.l - p.mu) / unit) / (p.sigma / unit) ** 2
                self._weights[members] += unit * alpha * delta * eligibility            # eq. 6.7
            # σ = 0: l = μ, so eq. 6.8's numerator is 0; we take ε = 0 (its limit in mean).
            self._b[j] += beta * delta                                                  # eq. 6.5
            if delta > 0.0 or (delta == 0.0 and cfg.zero_is_reward):   # reward
                self._set_d(j, min(float(self._d[j]) + cfg.d_step, cfg.d_cap))
                self._c[j] = 0
                self._pa[j] = self._closer_prototype(p.action_deg, int(self._pa[j]))
            else:             # penalty
                self._c[j] += 1
                self._decrease_d(j)
                if cfg.stuck_c > 0 and self._c[j] >= cfg.stuck_c:
                    # stuck: stuck_c uses without improvement — hand the situation back to the
                    # reflexes as §6.3 does (an unassigned exemplar at x) and start counting again.
                    self._c[j] = 0
                    self._add_exemplar(p.x, -1, cfg.u_radius)
                    opportunity = "stuck"
        else:
            # §6.3: misclassified — shrink the module and leave an exemplar of no module at x.
            opportunity = "badly"
            if cfg.critic_when_badly:
                self._b[j] += beta * delta                                              # eq. 6.5 (§5.1)
            self._decrease_d(j)
            e = self._add_exemplar(p.x, -1, cfg.u_radius, judged=j)
            if cfg.settle_reclaim:
                self._path_badly.append((e, j))
        return opportunity

    def _close_step(self, p: _Pending, z: float, delta: float, opportunity: str, b_decided: float) -> Learning:
        """Record the step on the replay path, clear the pending decision, report it."""
        j = p.module
        if (self._config.settle_anchor > 0.0 and p.kind == "network" and p.act.size
                and float(p.act.max()) < self._config.settle_anchor):
            self._path_anchor.append((p.x, j))
        self._path_module.append(j)
        self._path_action.append(p.action_deg)
        self._path_z.append(z)
        self._path_b.append(b_decided)
        # split_values only: the exemplar that won (−1 also when the option is off, at no cost)
        self._path_winner.append(int(p.members[self._most_active(p.act)])
                                 if p.act.size and self._config.split_values > 0.0 else -1)
        self._pending = None
        return Learning(td_error=delta, opportunity=opportunity, b_value=float(self._b[j]), module=j)

    # ------------------------------------------------------------------ end of trial
    def end_trial(self, reached: bool) -> None:
        """Close a trial: on reaching the goal replay the path in reverse (§6.4); clear it."""
        if self._bridge is not None:
            # The goal ends the task (b = 0 beyond it); a cut trial judges nothing past its end.
            if reached:
                self._close_bridge(0.0, None)
            self._bridge, self._bridge_z = None, 0.0
        if reached:
            if self._config.split_values > 0.0:
                self._split_values()
            self._replay()
            self._settle_path()
        self._trial_b_hat = None
        self._path_anchor.clear()
        self._path_badly.clear()
        self._path_module.clear()
        self._path_action.clear()
        self._path_z.clear()
        self._path_b.clear()
        self._path_winner.clear()
        self._pending = None
        self._carry_z = 0.0
        self._trial_first_e = self._n_e

    def _settle_path(self) -> None:
        """settle_factor: a trial that reached the goal this well settles the modules of its path."""
        kappa = self._config.settle_factor
        if kappa <= 0.0 or self._trial_b_hat is None or not self._path_module:
            return
        total = 0.0
        for z in self._path_z:   # left to right, as sum() did before Python 3.12's compensated sum
            total += z
        if total >= kappa * self._trial_b_hat:
            for x, j in self._path_anchor:
                self._add_exemplar(x, j, float(self._d[j]))
            for e, j in self._path_badly:
                if self._ex_module[e] < 0:   # not taken by growth since
                    self._ex_module[e] = j
                    self._radius[e] = self._d[j]
            mods = np.unique(np.asarray(self._path_module, dtype=np.int64))
            self._settled[mods] = True
            self._c[mods] = 0

    def _replay(self) -> None:
        """§6.4, from the last step back to the first, pa_j before b_j at every step.

        δ = z(t+1) + b_{j(t+1)} − b_{j(t)} with b_{j(t+1)} already replayed (0 after the last
        step: the goal ends the task). If δ ≥ k_z, pa_j moves to the prototype α(t) is closer
        to; then b_j ← b_j + β δ (eq. 6.5).
        """
        cfg = self._config
        v_next = 0.0
        t = len(self._path_module) - 1
        while t >= 0:
            j = self._path_module[t]
            z = self._path_z[t]
            last = t
            if cfg.td_mode == "module":
                # One transition per run of consecutive steps of j: their z summed; pa follows
                # the action that entered the run (its first step), or with replay_runs the
                # run's mean direction.
                while t > 0 and self._path_module[t - 1] == j:
                    t -= 1
                    z += self._path_z[t]
            delta = z + v_next - float(self._b[j])
            if cfg.replay_runs:
                judged = z + v_next - self._path_b[t]   # against b_j as it was when the run began
                action = self._run_direction(t, last)
            else:
                judged, action = delta, self._path_action[t]
            if judged >= cfg.k_z and not self._settled[j]:
                self._pa[j] = self._closer_prototype(action, int(self._pa[j]))
            if cfg.replay_beta is not None:
                beta = cfg.replay_beta
            else:
                beta = cfg.beta_reward if delta >= 0.0 else cfg.beta_penalty
            self._b[j] += beta * delta
            v_next = float(self._b[j])
            t -= 1

    def _split_values(self) -> None:
        """split_values: split off the later stretches of a module whose returns differ from its
        first stretch's by more than the gap; the path's steps there are relabelled to the new
        module, so the replay that follows judges them as its own. Settled modules stay whole."""
        gap = self._config.split_values
        n = len(self._path_module)
        to_go = np.cumsum(np.asarray(self._path_z[::-1], dtype=np.float64))[::-1]   # G(t) = Σ_{k ≥ t} z
        stretches: dict[int, list[tuple[int, int]]] = {}
        t = 0
        while t < n:
            j, u = self._path_module[t], t
            while u + 1 < n and self._path_module[u + 1] == j:
                u += 1
            stretches.setdefault(j, []).append((t, u))
            t = u + 1
        for j, runs in stretches.items():
            if len(runs) < 2 or self._settled[j]:
                continue
            ref = to_go[runs[0][0]]
            alike = {e for a, b in runs if abs(to_go[a] - ref) <= gap for e in self._path_winner[a:b + 1] if e >= 0}
            for a, b in runs[1:]:
                if abs(to_go[a] - ref) <= gap:
                    continue
                moved = sorted({e for e in self._path_winner[a:b + 1]
                                if e >= 0 and e not in alike and self._ex_module[e] == j})
                if not moved:
                    continue
                m = self._add_module(float(self._b[j]), int(self._pa[j]))
                self._d[m] = self._d[j]
                self._ex_module[np.asarray(moved, dtype=np.int64)] = m
                for k in range(a, b + 1):
                    self._path_module[k] = m
                    self._path_b[k] = float(self._b[j])

    def _run_direction(self, first: int, last: int) -> float:
        """replay_runs: the circular mean of the path's actions first..last (degrees); the first
        action when they cancel out (a run that went back the way it came)."""
        if last == first:
            return self._path_action[first]
        rad = np.deg2rad(np.asarray(self._path_action[first:last + 1], dtype=np.float64))
        c, s = float(np.cos(rad).sum()), float(np.sin(rad).sum())
        if math.hypot(c, s) < 1e-9:
            return self._path_action[first]
        return math.degrees(math.atan2(s, c))

    # ------------------------------------------------------------------ maps
    def greedy(self, X: Any) -> Greedy:
        """Exploration-free answers for N situations (N, n_inputs), without side effects.

        The winner is classified exactly as in ``decide``; the action is pa_j + clip(μ) (the
        k_exp prototype switch and σ are exploration, so they are left out). Rows where the
        reflexes would act get module −1 and NaN angles.
        """
        X = np.asarray(X, dtype=np.float64)
        n_in = self._config.n_inputs
        if X.ndim != 2 or X.shape[1] != n_in:
            raise ValueError(f"X must have shape (N, {n_in}), got {X.shape}")
        N, n = X.shape[0], self._n_e
        module = np.full(N, -1, dtype=np.int64)
        mu = np.full(N, np.nan)
        if n > 0 and N > 0:
            C, r, w, em = self._centres[:n], self._radius[:n], self._weights[:n], self._ex_module[:n]
            rows = max(1, _GREEDY_CHUNK // n)
            for start in range(0, N, rows):
                Xb = X[start:start + rows]
                approx = self._sqnorm[:n][None, :] - 2.0 * (Xb @ C.T) + np.einsum("ij,ij->i", Xb, Xb)[:, None]
                ri, ci = np.nonzero(approx < self._screen_bound(r, 0.0)[None, :] + _SCREEN_SLACK)
                act = np.zeros((Xb.shape[0], n))
                # The same expression as _near, so greedy and decide agree bit for bit.
                act[ri, ci] = self._activation(self._distances(C[ci], Xb[ri]), r[ci])
                win = n - 1 - np.argmax(act[:, ::-1], axis=1)   # ties: most recent exemplar
                has = act[np.arange(Xb.shape[0]), win] > 0.0
                mod = np.where(has, em[win], -1)
                mask = (em[None, :] == mod[:, None]) & (mod[:, None] >= 0)
                module[start:start + rows] = mod
                mu[start:start + rows] = np.where(mod >= 0, (act * w[None, :] * mask).sum(axis=1), np.nan)
        ok = module >= 0
        proto = np.full(N, np.nan)
        proto[ok] = self._idx_to_deg(self._pa[module[ok]])
        s = np.clip(mu, -self._config.s_max_deg, self._config.s_max_deg)
        action = np.where(ok, wrap_deg(proto + s), np.nan)
        return Greedy(module=module, prototype_deg=proto, mu_deg=mu, action_deg=action)

    # ------------------------------------------------------------------ construction from arrays
    @classmethod
    def from_arrays(cls, config: LearnerConfig | None = None, *, centres: Any, exemplar_module: Any, weights: Any,
                    b: Any, d: Any, c: Any, pa_deg: Any, settled: Any = None,
                    rng: np.random.Generator | None = None) -> Controller:
        """A controller with the given exemplars and modules (e.g. for hand-built maps in tests).

        centres (n, n_inputs) in any real values; exemplar_module (n,) ints in [−1, n_modules);
        weights (n,) degrees; b, d, c, pa_deg (n_modules,) with d > 0, c ≥ 0 integers and
        pa_deg multiples of 360/n_directions; settled (n_modules,) booleans, default all False.
        Exemplars of module −1 get width ``u_radius``.
        Raises ``ConfigError`` naming the offending argument.
        """
        ctl = cls(config, rng)
        cfg = ctl._config
        ctl._load_arrays(cfg, centres, exemplar_module, weights, b, d, c, pa_deg, where="Controller.from_arrays")
        if settled is not None:
            ctl._set_settled(settled, where="Controller.from_arrays")
        return ctl

    def _set_settled(self, settled: Any, *, where: str) -> None:
        arr = np.asarray(settled)
        if arr.shape != (self._n_m,) or not (arr.dtype == bool or arr.size == 0):
            raise ConfigError(f"{where}: settled must be {self._n_m} booleans, got shape {arr.shape} dtype {arr.dtype}")
        self._settled[: self._n_m] = arr

    def _load_arrays(self, cfg: LearnerConfig, centres: Any, exemplar_module: Any, weights: Any, b: Any, d: Any,
                     c: Any, pa_deg: Any, *, where: str) -> None:
        def real(name: str, value: Any, ndim: int) -> np.ndarray:
            arr = np.asarray(value)
            if arr.ndim != ndim or not (np.issubdtype(arr.dtype, np.floating) or np.issubdtype(arr.dtype, np.integer)):
                raise ConfigError(f"{where}: {name} must be a {ndim}-D array of numbers, got shape {arr.shape} "
                                  f"dtype {arr.dtype}")
            arr = arr.astype(np.float64)
            if not np.all(np.isfinite(arr)):
                raise ConfigError(f"{where}: {name} contains NaN or infinity")
            return arr

        def integer(name: str, value: Any) -> np.ndarray:
            arr = np.asarray(value)
            if arr.ndim != 1 or not (np.issubdtype(arr.dtype, np.integer) or arr.size == 0):
                raise ConfigError(f"{where}: {name} must be a 1-D integer array, got shape {arr.shape} "
                                  f"dtype {arr.dtype}")
            return arr.astype(np.int64)

        V = real("centres", centres, 2) if np.asarray(centres).size else np.zeros((0, cfg.n_inputs))
        if V.shape[1] != cfg.n_inputs:
            raise ConfigError(f"{where}: centres must have {cfg.n_inputs} columns, got {V.shape[1]}")
        n = V.shape[0]
        em = integer("exemplar_module", exemplar_module)
        w = real("weights", weights, 1)
        bb, dd, pa = real("b", b, 1), real("d", d, 1), real("pa_deg", pa_deg, 1)
        cc = integer("c", c)
        n_m = bb.shape[0]
        for name, arr, size in (("exemplar_module", em, n), ("weights", w, n), ("d", dd, n_m), ("c", cc, n_m),
                                ("pa_deg", pa, n_m)):
            if arr.shape[0] != size:
                raise ConfigError(f"{where}: {name} has length {arr.shape[0]}, expected {size}")
        if n and (em.min() < -1 or em.max() >= n_m):
            raise ConfigError(f"{where}: exemplar_module must be in [-1, {n_m}), got values {em.min()}..{em.max()}")
        if n_m and dd.min() <= 0:
            raise ConfigError(f"{where}: d must be > 0, got {dd.min()}")
        if n_m and cc.min() < 0:
            raise ConfigError(f"{where}: c must be ≥ 0, got {cc.min()}")
        step = cfg.direction_step_deg
        idx = np.rint(pa / step)
        if n_m and np.max(np.abs(pa - idx * step)) > 1e-6:
            raise ConfigError(f"{where}: pa_deg must be multiples of {step}°, got {pa.tolist()}")
        cap_e, cap_m = max(8, 1 << max(n - 1, 0).bit_length()), max(8, 1 << max(n_m - 1, 0).bit_length())
        self._centres = np.zeros((cap_e, cfg.n_inputs))
        self._centres[:n] = V
        self._sqnorm = np.zeros(cap_e)
        self._sqnorm[:n] = np.einsum("ij,ij->i", V, V)
        self._ex_module = np.full(cap_e, -1, dtype=np.int64)
        self._ex_module[:n] = em
        self._ex_judged = np.full(cap_e, -1, dtype=np.int64)
        self._weights = np.zeros(cap_e)
        self._weights[:n] = w
        self._b, self._d = np.zeros(cap_m), np.zeros(cap_m)
        self._c, self._pa = np.zeros(cap_m, dtype=np.int64), np.zeros(cap_m, dtype=np.int64)
        self._b[:n_m], self._d[:n_m], self._c[:n_m] = bb, dd, cc
        self._pa[:n_m] = idx.astype(np.int64) % cfg.n_directions
        self._settled = np.zeros(cap_m, dtype=bool)
        self._radius = np.zeros(cap_e)
        self._radius[:n] = np.where(em >= 0, dd[np.maximum(em, 0)] if n_m else 0.0, cfg.u_radius)
        self._n_e, self._n_m = n, n_m
        self._trial_first_e = n  # given exemplars count as learned before this trial

    # ------------------------------------------------------------------ snapshots
    def save(self, path: str | os.PathLike[str]) -> None:
        """Write the whole learner to one ``.npz`` file (no pickle), atomically.

        Arrays hold the exemplars, modules, the trial's replay path and any decision awaiting
        its learning step; a JSON string holds the config, the generator's state and scalars.
        """
        path = Path(path)
        p, q = self._pending, self._bridge
        meta = {
            "format": SNAPSHOT_FORMAT,
            "version": SNAPSHOT_VERSION,
            "config": self._config.to_dict(),
            "rng": _jsonable(self._rng.bit_generator.state),
            "carry_z": self._carry_z,
            "trial_b_hat": self._trial_b_hat,
            "trial_first_exemplar": self._trial_first_e,
            "pending": None if p is None else {"kind": p.kind, "module": p.module, "action_deg": p.action_deg,
                                               "l": p.l, "mu": p.mu, "sigma": p.sigma},
            "bridge": None if q is None else {"kind": q.kind, "module": q.module, "action_deg": q.action_deg,
                                              "l": q.l, "mu": q.mu, "sigma": q.sigma, "z": self._bridge_z},
        }
        n_e, n_m = self._n_e, self._n_m
        arrays = {
            "meta": np.array(json.dumps(meta, allow_nan=True)),
            "centres": self._centres[:n_e], "exemplar_module": self._ex_module[:n_e],
            "exemplar_judged": self._ex_judged[:n_e],
            "weights": self._weights[:n_e], "radius": self._radius[:n_e],
            "b": self._b[:n_m], "d": self._d[:n_m], "c": self._c[:n_m], "pa_deg": self.pa_deg,
            "settled": self._settled[:n_m],
            "path_module": np.array(self._path_module, dtype=np.int64),
            "path_action_deg": np.array(self._path_action, dtype=np.float64),
            "path_z": np.array(self._path_z, dtype=np.float64),
            "path_b": np.array(self._path_b, dtype=np.float64),
            "path_winner": np.array(self._path_winner, dtype=np.int64),
            "pending_x": np.zeros(0) if p is None else p.x,
            "pending_members": np.zeros(0, dtype=np.int64) if p is None else p.members,
            "pending_act": np.zeros(0) if p is None else p.act,
            "bridge_x": np.zeros(0) if q is None else q.x,
            "bridge_members": np.zeros(0, dtype=np.int64) if q is None else q.members,
            "bridge_act": np.zeros(0) if q is None else q.act,
            "anchor_x": np.array([x for x, _ in self._path_anchor], dtype=np.float64).reshape(-1, self._config.n_inputs),
            "anchor_module": np.array([j for _, j in self._path_anchor], dtype=np.int64),
            "badly": np.array(self._path_badly, dtype=np.int64).reshape(-1, 2),
        }
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=path.name + ".", suffix=".tmp", dir=path.parent)
        try:
            with os.fdopen(fd, "wb") as fh:
                np.savez(fh, **arrays)
            os.replace(tmp, path)
        except BaseException:
            if os.path.exists(tmp):
                os.unlink(tmp)
            raise

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> Controller:
        """Read a snapshot written by :meth:`save`; it continues exactly as the saved one would.

        Raises ``DatasetError`` naming the file when it is missing or malformed.
        """
        path = Path(path)
        try:
            with np.load(path, allow_pickle=False) as data:
                arrays = {key: data[key] for key in data.files}
        except FileNotFoundError:
            raise DatasetError(f"learner snapshot {path}: no such file") from None
        except (OSError, ValueError) as exc:
            raise DatasetError(f"learner snapshot {path}: not a readable .npz file ({exc})") from None
        required = ("meta", "centres", "exemplar_module", "weights", "b", "d", "c", "pa_deg", "path_module",
                    "path_action_deg", "path_z", "pending_x", "pending_members", "pending_act")
        for key in required:
            if key not in arrays:
                raise DatasetError(f"learner snapshot {path}: missing array {key!r}")
        try:
            meta = json.loads(str(arrays["meta"]))
        except json.JSONDecodeError as exc:
            raise DatasetError(f"learner snapshot {path}: metadata is not JSON ({exc})") from None
        if meta.get("format") != SNAPSHOT_FORMAT or meta.get("version") != SNAPSHOT_VERSION:
            raise DatasetError(f"learner snapshot {path}: format {meta.get('format')!r} version "
                               f"{meta.get('version')!r}, expected {SNAPSHOT_FORMAT!r} {SNAPSHOT_VERSION}")
        config = LearnerConfig.from_dict(meta["config"], where=f"learner snapshot {path}: config")
        rng = _generator_from_state(meta["rng"], path)
        ctl = cls(config, rng)
        try:
            ctl._load_arrays(config, arrays["centres"], arrays["exemplar_module"], arrays["weights"], arrays["b"],
                             arrays["d"], arrays["c"], arrays["pa_deg"], where=f"learner snapshot {path}")
        except ConfigError as exc:
            raise DatasetError(str(exc)) from None
        # Widths are stored too: they equal d[module] / u_radius by construction; trust the file's bits.
        radius = np.asarray(arrays["radius"], dtype=np.float64)
        if radius.shape != (ctl._n_e,):
            raise DatasetError(f"learner snapshot {path}: radius has shape {radius.shape}, expected ({ctl._n_e},)")
        ctl._radius[: ctl._n_e] = radius
        if "exemplar_judged" in arrays:   # absent in snapshots written before reclassify_elsewhere: none
            judged = np.asarray(arrays["exemplar_judged"])
            if judged.shape != (ctl._n_e,) or not np.issubdtype(judged.dtype, np.integer) or (judged.size and not (
                    (judged >= -1).all() and (judged < ctl._n_m).all())):
                raise DatasetError(f"learner snapshot {path}: exemplar_judged has shape {judged.shape} "
                                   f"or modules out of range")
            ctl._ex_judged[: ctl._n_e] = judged
        ctl._path_module = [int(v) for v in arrays["path_module"]]
        ctl._path_action = [float(v) for v in arrays["path_action_deg"]]
        ctl._path_z = [float(v) for v in arrays["path_z"]]
        if not (len(ctl._path_module) == len(ctl._path_action) == len(ctl._path_z)):
            raise DatasetError(f"learner snapshot {path}: path arrays differ in length")
        if "path_b" in arrays:
            ctl._path_b = [float(v) for v in arrays["path_b"]]
            if len(ctl._path_b) != len(ctl._path_module):
                raise DatasetError(f"learner snapshot {path}: path arrays differ in length")
        else:   # written before replay_runs: the values as saved stand in for those at decision time
            ctl._path_b = [float(ctl._b[j]) for j in ctl._path_module]
        if "path_winner" in arrays:
            ctl._path_winner = [int(v) for v in arrays["path_winner"]]
            if len(ctl._path_winner) != len(ctl._path_module) or any(
                    not -1 <= e < ctl._n_e for e in ctl._path_winner):
                raise DatasetError(f"learner snapshot {path}: path_winner differs in length or names no exemplar")
        else:   # written before split_values: no stretch can be split this trial
            ctl._path_winner = [-1] * len(ctl._path_module)
        if "settled" in arrays:   # absent in snapshots written before settle_factor: none settled
            try:
                ctl._set_settled(arrays["settled"], where=f"learner snapshot {path}")
            except ConfigError as exc:
                raise DatasetError(str(exc)) from None
        tb = meta.get("trial_b_hat")
        ctl._trial_b_hat = None if tb is None else float(tb)
        ctl._carry_z = float(meta.get("carry_z", 0.0))
        ctl._trial_first_e = int(meta.get("trial_first_exemplar", 0))
        pend = meta.get("pending")
        if pend is not None:
            ctl._pending = _pending_from(pend, arrays, "pending")
        # Absent in snapshots written before bridge_reflexes and settle_anchor: none waiting.
        bridge = meta.get("bridge")
        if bridge is not None:
            if not all(f"bridge_{k}" in arrays for k in ("x", "members", "act")):
                raise DatasetError(f"learner snapshot {path}: a waiting transition without its arrays")
            ctl._bridge, ctl._bridge_z = _pending_from(bridge, arrays, "bridge"), float(bridge["z"])
        if "anchor_x" in arrays and "anchor_module" in arrays:
            ax = np.asarray(arrays["anchor_x"], dtype=np.float64)
            am = np.asarray(arrays["anchor_module"], dtype=np.int64)
            if ax.shape != (am.shape[0], config.n_inputs):
                raise DatasetError(f"learner snapshot {path}: anchor_x has shape {ax.shape}, "
                                   f"expected ({am.shape[0]}, {config.n_inputs})")
            ctl._path_anchor = [(ax[k].copy(), int(am[k])) for k in range(am.shape[0])]
        if "badly" in arrays:   # absent in snapshots written before settle_reclaim: none waiting
            bad = np.asarray(arrays["badly"], dtype=np.int64)
            if bad.ndim != 2 or bad.shape[1] != 2 or (bad.size and not (
                    (bad[:, 0] >= 0).all() and (bad[:, 0] < ctl._n_e).all()
                    and (bad[:, 1] >= 0).all() and (bad[:, 1] < ctl._n_m).all())):
                raise DatasetError(f"learner snapshot {path}: badly has shape {bad.shape} or indices out of range")
            ctl._path_badly = [(int(e), int(j)) for e, j in bad]
        return ctl


def _pending_from(meta: dict[str, Any], arrays: dict[str, np.ndarray], prefix: str) -> _Pending:
    """A decision awaiting its learning (``pending``) or its transition's end (``bridge``) from a snapshot."""
    return _Pending(str(meta["kind"]), int(meta["module"]), float(meta["action_deg"]),
                    np.asarray(arrays[f"{prefix}_x"], dtype=np.float64).copy(),
                    np.asarray(arrays[f"{prefix}_members"], dtype=np.int64).copy(),
                    np.asarray(arrays[f"{prefix}_act"], dtype=np.float64).copy(),
                    float(meta["l"]), float(meta["mu"]), float(meta["sigma"]))


def _jsonable(value: Any) -> Any:
    """Generator states hold Python ints (any size) and, for MT19937, an array: make them JSON."""
    if isinstance(value, dict):
        return {k: _jsonable(v) for k, v in value.items()}
    if isinstance(value, np.ndarray):
        return {"__ndarray__": value.tolist(), "dtype": str(value.dtype)}
    if isinstance(value, np.integer):
        return int(value)
    return value


def _from_jsonable(value: Any) -> Any:
    if isinstance(value, dict):
        if "__ndarray__" in value:
            return np.asarray(value["__ndarray__"], dtype=value["dtype"])
        return {k: _from_jsonable(v) for k, v in value.items()}
    return value


def _generator_from_state(state: Any, path: Path) -> np.random.Generator:
    state = _from_jsonable(state)
    name = state.get("bit_generator") if isinstance(state, dict) else None
    if name not in ("PCG64", "PCG64DXSM", "Philox", "SFC64", "MT19937"):
        raise DatasetError(f"learner snapshot {path}: unknown bit generator {name!r}")
    bit_generator = getattr(np.random, name)()
    bit_generator.state = state
    return np.random.Generator(bit_generator)
