"""The records the controller returns: one per decision, one per learning step, one per map query."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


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


@dataclass(frozen=True)
class Learning:
    """What one learning step did."""

    td_error: float
    """δ = z(t+1) + b_i(t) − b_j(t) (eq. 6.5's bracket)."""
    opportunity: str
    """'unexperienced' (§6.1), 'within' (§6.2), 'badly' (§6.3), 'stuck' (the ``stuck_c`` option),
    'continued' (``td_mode='module'``: the same module continues, nothing was judged), 'bridged'
    (``bridge_reflexes``: no module wins the next situation; the transition is judged when one
    does, and ``td_error`` is NaN here), 'takeover' (``reflexes_after``: a reflex step forced by
    the trial's length) or 'vetoed' (``veto_blocked``: the network's move was into a sensed
    obstacle), the last two learned as 'unexperienced'."""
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
