"""The records the controller returns: one per decision, one per learning step, one per map query."""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum
from typing import Any

import numpy as np


class DecisionKind(StrEnum):
    """Why the pending decision was taken by whom."""

    REFLEX = "reflex"        # no module classifies the situation (§6.1)
    NETWORK = "network"      # the winning module's output unit (§4.2)
    TAKEOVER = "takeover"    # the reflexes, forced by the trial's length (``reflexes_after``)
    VETO = "veto"            # the reflexes, the network's move refused (``veto_blocked``)


class Opportunity(StrEnum):
    """What one learning step was (§6; the dataset's ``opportunity`` column)."""

    UNEXPERIENCED = "unexperienced"   # §6.1
    WITHIN = "within"                 # §6.2
    BADLY = "badly"                   # §6.3
    STUCK = "stuck"                   # ``stuck_c``
    CONTINUED = "continued"           # ``td_mode='module'``: the same module continues
    BRIDGED = "bridged"               # ``bridge_reflexes``: judged when a module wins again
    TAKEOVER = "takeover"             # ``reflexes_after``, learned as unexperienced
    VETOED = "vetoed"                 # ``veto_blocked``, learned as unexperienced


@dataclass(frozen=True)
class Decision:
    """What the controller did in one situation (everything the per-step dataset needs).

    Angles are degrees. On a reflex step ``mu``, ``sigma`` and ``l`` are NaN (the output unit
    did not run), ``exploration_deg`` is 0 and ``prototype_deg`` is the reflex's direction.
    """

    action_deg: float
    """α = pa + s wrapped to [−180, 180): direction of travel relative to the goal direction."""
    prototype_deg: float
    """pa used for this step (a multiple of 360/n_directions)."""
    exploration_deg: float
    """s of eq. 6.3, in [−s_max, s_max]."""
    mu: float
    """μ of eq. 6.1, degrees."""
    sigma: float
    """σ of eq. 6.2, degrees (``LearnerConfig.sigma_of(c_j)``)."""
    l: float
    """l ~ N(μ, σ) of eq. 6.2, degrees."""
    module: int
    """The winning module j, or −1 when a reflex acted."""
    source: str
    """'network' or 'reflex'."""
    reflex: str | None
    """Name of the behaviour that acted, when a reflex acted; else None."""
    b_value: float
    """b of the module responsible for this step (after growth when a reflex acted)."""
    prototype_module: int
    """The module whose pa this step used: the winner j, or, when §4.2's k_exp rule fires, the
    best-valued module the situation activates (j itself when it is the best); −1 when a
    reflex acted."""


@dataclass(frozen=True)
class Learning:
    """What one learning step did."""

    td_error: float
    """δ = z(t+1) + b_i(t) − b_j(t) (eq. 6.5's bracket)."""
    opportunity: Opportunity
    """Which learning opportunity the step was (:class:`Opportunity`; a ``str``): §6.1–6.3's,
    or one of the extensions' ('stuck', 'continued', 'bridged' with ``td_error`` NaN,
    'takeover' and 'vetoed', the last two learned as 'unexperienced')."""
    b_value: float
    """b_j after this step's update."""
    module: int = -1
    """j(t): the module responsible for the step (the one grown or joined when a reflex acted)."""


@dataclass(frozen=True)
class Greedy:
    """The controller's exploration-free answer for N situations (for situation-action maps).

    Rows where the reflexes would act have module −1 and NaN angles.
    """

    module: np.ndarray
    """(N,) int64: winning module, −1 where the reflexes act."""
    prototype_deg: np.ndarray
    """(N,) float64: pa_j."""
    mu_deg: np.ndarray
    """(N,) float64: μ of eq. 6.1."""
    action_deg: np.ndarray
    """(N,) float64: pa_j + clip(μ, ±s_max) wrapped to [−180, 180)."""


@dataclass
class Pending:
    """The decision awaiting its learning step (internal: the controller's and its snapshots')."""

    kind: DecisionKind
    module: int          # j(t)
    action_deg: float    # α(t)
    x: np.ndarray        # the situation of the decision
    members: np.ndarray  # active exemplars of j (network steps)
    act: np.ndarray      # their activations
    l: float
    mu: float
    sigma: float

    def meta(self) -> dict[str, Any]:
        return {"kind": str(self.kind), "module": self.module, "action_deg": self.action_deg,
                "l": self.l, "mu": self.mu, "sigma": self.sigma}

    def arrays(self, prefix: str) -> dict[str, np.ndarray]:
        return {f"{prefix}_x": self.x, f"{prefix}_members": self.members, f"{prefix}_act": self.act}

    @classmethod
    def from_snapshot(cls, meta: dict[str, Any], arrays: dict[str, np.ndarray], prefix: str) -> Pending:
        return cls(DecisionKind(str(meta["kind"])), int(meta["module"]), float(meta["action_deg"]),
                   np.asarray(arrays[f"{prefix}_x"], dtype=np.float64).copy(),
                   np.asarray(arrays[f"{prefix}_members"], dtype=np.int64).copy(),
                   np.asarray(arrays[f"{prefix}_act"], dtype=np.float64).copy(),
                   float(meta["l"]), float(meta["mu"]), float(meta["sigma"]))
