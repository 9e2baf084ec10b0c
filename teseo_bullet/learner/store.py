"""The network's memory: exemplars and modules in preallocated numpy arrays (SPEC §7).

* exemplars — centres ``(capacity, n_inputs)`` float64 and their squared norms, the module each
  belongs to (−1 for an exemplar of §6.3 that belongs to no module), the module whose
  "rather badly" step left it (−1 otherwise), the weight of its link to the output unit
  (degrees) and its receptive-field width (its module's d_j, or ``config.u_radius``);
* modules — b_j, d_j, c_j and the prototypical action pa_j (a direction index), plus any
  column an extension adds (:meth:`Store.add_module_column`).

Arrays grow by doubling. Classification (§4.1) is :meth:`Store.classify`, for ``decide``,
``learn`` and the maps alike. Distances are screened with one matrix-vector
product (‖v‖² − 2v·x + ‖x‖²) and then recomputed exactly for the few exemplars that can be
active, so results do not depend on the screening's rounding.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from teseo_bullet.errors import ConfigError
from teseo_bullet.learner import rules
from teseo_bullet.learner.config import LearnerConfig

_SCREEN_SLACK = 1e-9  # absolute slack on squared distances: far above the screening's rounding
DIRECT_MAX = 256  # up to this many exemplars, near() computes every distance without screening
_ARANGE = np.arange(DIRECT_MAX, dtype=np.int64)
_ARANGE.setflags(write=False)

# A mask an extension may apply to activations: (store, candidate exemplars, their activations) → None.
Mask = Callable[["Store", np.ndarray, np.ndarray], None]


@dataclass
class Classified:
    """One situation's classification: the exemplars near it, their distances r and
    activations a, the positions of the active ones, and the most active exemplar (−1: none)."""

    cand: np.ndarray
    dist: np.ndarray
    act: np.ndarray
    pos: np.ndarray
    winner: int


class Store:
    """Exemplars and modules; every learning rule reads and writes these arrays."""

    def __init__(self, config: LearnerConfig) -> None:
        self.config = config
        n_in = config.n_inputs
        self.centres = np.zeros((8, n_in))
        self.sqnorm = np.zeros(8)
        self.ex_module = np.full(8, -1, dtype=np.int64)
        self.ex_judged = np.full(8, -1, dtype=np.int64)
        self.weights = np.zeros(8)
        self.radius = np.zeros(8)
        self.n_e = 0
        self.b = np.zeros(8)
        self.d = np.zeros(8)
        self.c = np.zeros(8, dtype=np.int64)
        self.pa = np.zeros(8, dtype=np.int64)
        self.n_m = 0
        self._module_columns: dict[str, object] = {}   # extra per-module columns: name → fill
        self.masks: list[Mask] = []
        # learn() classifies x_next; decide() is then called with the same situation. With few
        # exemplars (the direct path of near) the distances are kept and only the rows that
        # learn() changed (tuned or new exemplars) are recomputed: the same arithmetic per row.
        self._dist_key: bytes | None = None
        self._dist_cache = np.empty(0)

    # ------------------------------------------------------------------ growth
    def add_module_column(self, name: str, dtype: type, fill: object) -> np.ndarray:
        """A per-module array an extension keeps (grown with the modules); returns it."""
        arr = np.full(self.b.shape[0], fill, dtype=dtype)
        setattr(self, name, arr)
        self._module_columns[name] = fill
        return arr

    def _grow_exemplars(self) -> None:
        cap = 2 * self.centres.shape[0]
        n = self.n_e
        centres = np.zeros((cap, self.config.n_inputs))
        centres[:n] = self.centres[:n]
        self.centres = centres
        for name, fill in (("sqnorm", 0.0), ("weights", 0.0), ("radius", 0.0), ("ex_module", -1),
                           ("ex_judged", -1)):
            old = getattr(self, name)
            new = np.full(cap, fill, dtype=old.dtype)
            new[:n] = old[:n]
            setattr(self, name, new)

    def _grow_modules(self) -> None:
        cap = 2 * self.b.shape[0]
        n = self.n_m
        for name in ("b", "d", "c", "pa", *self._module_columns):
            old = getattr(self, name)
            new = np.zeros(cap, dtype=old.dtype)
            new[:n] = old[:n]
            setattr(self, name, new)

    def add_exemplar(self, v: np.ndarray, module: int, radius: float, judged: int = -1) -> int:
        """A new exemplar centred at v in ``module`` (−1: none) with link weight 0 (§5.2)."""
        if self.n_e == self.centres.shape[0]:
            self._grow_exemplars()
        k = self.n_e
        self.centres[k] = v
        self.sqnorm[k] = float(v @ v)
        self.ex_module[k] = module
        self.ex_judged[k] = judged
        self.weights[k] = 0.0  # §5.2: a new link starts at zero
        self.radius[k] = radius
        self.n_e += 1
        return k

    def add_module(self, b: float, pa_idx: int) -> int:
        """§5.2: a new module with d = k_d, c = 0, the reflex as pa and the estimated b."""
        if self.n_m == self.b.shape[0]:
            self._grow_modules()
        m = self.n_m
        self.b[m] = b
        self.d[m] = self.config.k_d
        self.c[m] = 0
        self.pa[m] = pa_idx
        for name, fill in self._module_columns.items():
            getattr(self, name)[m] = fill
        self.n_m += 1
        return m

    def set_d(self, j: int, value: float) -> None:
        """d_j, and the width of every exemplar of j (exemplars share their module's width)."""
        self.d[j] = value
        n = self.n_e
        self.radius[:n][self.ex_module[:n] == j] = value

    def load(self, centres: np.ndarray, ex_module: np.ndarray, weights: np.ndarray, b: np.ndarray,
             d: np.ndarray, c: np.ndarray, pa: np.ndarray) -> None:
        """Replace the contents with checked arrays (capacities: the next powers of two, ≥ 8)."""
        n, n_m = centres.shape[0], b.shape[0]
        cap_e, cap_m = max(8, 1 << max(n - 1, 0).bit_length()), max(8, 1 << max(n_m - 1, 0).bit_length())
        self.centres = np.zeros((cap_e, self.config.n_inputs))
        self.centres[:n] = centres
        self.sqnorm = np.zeros(cap_e)
        self.sqnorm[:n] = np.einsum("ij,ij->i", centres, centres)
        self.ex_module = np.full(cap_e, -1, dtype=np.int64)
        self.ex_module[:n] = ex_module
        self.ex_judged = np.full(cap_e, -1, dtype=np.int64)
        self.weights = np.zeros(cap_e)
        self.weights[:n] = weights
        self.b, self.d = np.zeros(cap_m), np.zeros(cap_m)
        self.c, self.pa = np.zeros(cap_m, dtype=np.int64), np.zeros(cap_m, dtype=np.int64)
        self.b[:n_m], self.d[:n_m], self.c[:n_m], self.pa[:n_m] = b, d, c, pa
        for name, fill in self._module_columns.items():
            setattr(self, name, np.full(cap_m, fill, dtype=getattr(self, name).dtype))
        self.radius = np.zeros(cap_e)
        self.radius[:n] = np.where(ex_module >= 0, d[np.maximum(ex_module, 0)] if n_m else 0.0, self.config.u_radius)
        self.n_e, self.n_m = n, n_m
        self._dist_key = None

    def load_checked(self, centres: Any, exemplar_module: Any, weights: Any, b: Any, d: Any, c: Any, pa_deg: Any,
                     *, where: str) -> None:
        """Replace the contents with the given arrays, checked (shapes, finiteness, module ids in
        [−1, n_modules), d > 0, integer c ≥ 0, pa_deg multiples of 360/n_directions); raises
        ``ConfigError`` naming the argument."""
        cfg = self.config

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
        self.load(V, em, w, bb, dd, cc, idx.astype(np.int64) % cfg.n_directions)

    # ------------------------------------------------------------------ §4.1 classification
    def distances(self, centres: np.ndarray, x: np.ndarray) -> np.ndarray:
        return rules.distances(centres, x, self.config.metric)

    def member_distances(self, j: int, x: np.ndarray) -> np.ndarray:
        """Distances r of x from every exemplar of module j."""
        return self.distances(self.centres[: self.n_e][self.ex_module[: self.n_e] == j], x)

    def screen_bound(self, radius: np.ndarray, extra: float) -> np.ndarray:
        """Bound on the squared Euclidean distance that keeps every exemplar within reach."""
        reach = rules.reach(radius, extra, self.config.metric)
        if self.config.metric == "squared":
            return reach
        return reach * reach   # l1: Σ|x − v| < reach implies ‖x − v‖² < reach²

    def near(self, x: np.ndarray, extra: float) -> tuple[np.ndarray, np.ndarray]:
        """Exemplars within reach of x (``rules.reach(radius, extra)``), with their exact
        distances r in the configured metric (index order)."""
        n = self.n_e
        if n == 0:
            return np.empty(0, dtype=np.int64), np.empty(0)
        if n <= DIRECT_MAX:
            # Few exemplars: exact distances to all of them cost less than screening. Those
            # beyond reach are harmless: their activation is 0 and growth's overlap test
            # rejects them by the same bound.
            return _ARANGE[:n], self.distances(self.centres[:n], x)
        approx = self.centres[:n] @ x
        approx *= -2.0
        approx += self.sqnorm[:n]
        approx += float(x @ x)
        cand = (approx < self.screen_bound(self.radius[:n], extra) + _SCREEN_SLACK).nonzero()[0]
        return cand, self.distances(self.centres[cand], x)

    def _cached_near(self, x: np.ndarray, extra: float) -> tuple[np.ndarray, np.ndarray]:
        """near(), reusing the distances kept for this very situation when it can."""
        n = self.n_e
        key, self._dist_key = self._dist_key, None
        if key is None or n > DIRECT_MAX or x.tobytes() != key:
            return self.near(x, extra)
        dist = self._dist_cache
        m = dist.shape[0]
        if m < n:  # exemplars added since (an e_u): their distances, row by row alike
            dist = np.concatenate([dist, self.distances(self.centres[m:n], x)])
        return _ARANGE[:n], dist

    def refresh_distances(self, x: np.ndarray | None, rows: np.ndarray, centres: np.ndarray) -> None:
        """Exemplars ``rows`` just moved to ``centres``: recompute their kept distances from x
        (x None: forget the kept distances)."""
        if x is None:
            self._dist_key = None
        elif self._dist_key is not None and rows.size:
            self._dist_cache[rows] = self.distances(centres, x)

    def classify(self, x: np.ndarray, extra: float = 0.0, *, cached: bool = False, keep: bool = False) -> Classified:
        """§4.1 for one situation: activations of the exemplars near x (screened ``extra``
        wider, for growth's overlap test) and the most active one.

        ``keep`` keeps the distances for the next call with the same x and ``cached``; the
        extensions' masks apply.
        """
        cand, dist = self._cached_near(x, extra) if cached else self.near(x, extra)
        n = self.n_e
        if keep and n <= DIRECT_MAX:
            self._dist_key, self._dist_cache = x.tobytes(), dist
        act = rules.activation(dist, self.radius[:n] if n <= DIRECT_MAX else self.radius[cand], self.config.activation)
        for mask in self.masks:
            mask(self, cand, act)
        pos = (act > 0.0).nonzero()[0]
        if pos.size == 0:
            return Classified(cand, dist, act, pos, -1)
        return Classified(cand, dist, act, pos, int(cand[pos[rules.most_active(act[pos])]]))

    def members(self, cl: Classified, j: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """§4.2's inputs for module j: the modules of all active exemplars, and j's active
        exemplars with their activations."""
        active_ex = cl.cand[cl.pos]
        active_mod = self.ex_module[active_ex]
        in_j = active_mod == j
        return active_mod, active_ex[in_j], cl.act[cl.pos[in_j]]
