"""Configuration of the modular growing actor-critic (SPEC §7).

Every constant of the chapter is a field whose default is the paper's value; every choice
the chapter leaves open is a field marked *(ours)*. ``docs/learner.md`` explains each.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

from teseo_bullet.angles import N_DIRECTIONS
from teseo_bullet.errors import ConfigError

ACTIVATIONS = ("linear", "quadratic")
OVERLAP_TESTS = ("spheres", "every", "centre")
TD_MODES = ("step", "module")
SIGMA_READINGS = ("std", "variance")
METRICS = ("l1", "euclidean", "squared")


@dataclass(frozen=True)
class LearnerConfig:
    """Parameters of the controller; validated on construction (raises ``ConfigError``)."""

    # --- the chapter's constants (paper) ---------------------------------------------------
    n_inputs: int = 40
    """Length of the situation vector x ∈ [0, 1]^n (paper: 16 IR + 16 sonar + 8 goal units)."""
    n_directions: int = N_DIRECTIONS
    """Number of prototypical actions, evenly spaced on the circle (paper: the 16 sensor directions)."""
    k_d: float = 0.4
    """Initial receptive-field width d of a new module (paper, §5.2)."""
    d_step: float = 0.1
    """Change of d_j on reward (+) and on penalty / rather badly (−) (paper, §6.2, §6.3)."""
    d_floor_fraction: float = 0.5
    """d_j is only decreased while d_j > d_floor_fraction · k_d (paper: k_d / 2)."""
    eta: float = 0.1
    """Exemplar tuning rate η of eq. 6.6 (paper)."""
    beta_reward: float = 0.75
    """Critic rate β of eq. 6.5 when δ ≥ 0 (paper)."""
    beta_penalty: float = 0.075
    """Critic rate β of eq. 6.5 when δ < 0 (paper)."""
    alpha_reward: float = 0.2
    """Actor rate of eq. 6.7 on reward, δ > 0 (paper)."""
    alpha_penalty: float = 0.02
    """Actor rate of eq. 6.7 on penalty, δ ≤ 0 (paper)."""
    k_exp: int = 3
    """When c_j is divisible by k_exp, pa is the best-b activated module's prototype (paper, §4.2)."""
    s_max_deg: float = 45.0
    """Bound of the exploration s of eq. 6.3, degrees (paper)."""

    # --- choices the chapter leaves open (ours); docs/learner.md gives each its reason --------
    k_z: float = -0.5
    """'Within expectations' iff δ ≥ k_z, else 'rather badly' (§6.2, §6.3; negative)."""
    sigma_per_c_deg: float = 1.0
    """κ of eq. 6.2's σ, degrees: σ = κ · c_j ('proportional to c_j', see sigma_reading); σ = 0: l = μ, no draw."""
    activation: str = "quadratic"
    """Exemplar activation: 'linear' a = max(0, 1 − r/d) or 'quadratic' a = max(0, 1 − (r/d)²)."""
    growth_overlap: str = "every"
    """Growth's overlap test: 'spheres' r < k_d + d_j for one of the module's exemplars, 'every' for all of them, or 'centre' r < d_j for one."""
    unassigned_radius: float | str | None = None
    """Field width of an exemplar of no module (§6.3); None = k_d; 'module' = the width d_j of the module whose 'badly' step left it, after its decrease."""
    d_max: float | None = math.inf
    """Cap on d_j's growth on reward; math.inf = none (the chapter's text), None = 1.5 k_d (ours)."""
    k_exp_at_zero: bool = True
    """Whether c_j = 0 counts as 'divisible by k_exp' (True, the chapter's text; False: pa_j at c_j = 0)."""
    zero_is_reward: bool = False
    """Whether δ = 0 adapts the module as a reward (False: a reward is δ > 0, 'better than expected', §5.4)."""
    critic_when_badly: bool = False
    """Whether b_j also learns by TD(0) on a 'rather badly' step (§6.3 lists only the topology change)."""
    reclassify_elsewhere: bool = True
    """Whether growth keeps an e_u out of the module whose 'rather badly' step left it (§6.3: "a different module")."""

    # --- extensions (ours; off in `paper`) ---------------------------------------------------
    stuck_c: int = 0
    """A penalty bringing c_j to stuck_c also leaves an exemplar of no module and resets c_j (0 = off)."""
    td_mode: str = "step"
    """One TD transition: 'step' (every decision, the chapter) or 'module' (a module's consecutive steps)."""
    bridge_reflexes: bool = False
    """A network step into unclassified ground is judged when a module wins again, over the reflex steps between."""
    replay_beta: float | None = None
    """Critic rate of the goal replay for both signs of δ; None = eq. 6.5's β."""
    replay_runs: bool = False
    """The replay judges a run of one module as the decision it was (b_j at its start, its mean action)."""
    settle_factor: float = 0.0
    """A trial whose total reinforcement is ≥ settle_factor · b̂₀ settles its route's modules (0 = off)."""
    settle_anchor: float = 0.0
    """A settling trial's network steps won below this activation get an exemplar of their winner (0 = off)."""
    settle_reclaim: bool = False
    """A settling trial gives the exemplars its 'rather badly' steps left to the modules judged there."""
    split_values: float = 0.0
    """At the goal, split a module whose stretches of the path return values this far apart (0 = off)."""
    reflexes_after: int = 0
    """From this decision of a trial on, the reflexes act at every step (0 = never)."""
    veto_blocked: bool = False
    """A network move into a lane the 40-vector shows blocked goes to the reflexes (needs n_inputs = 40)."""
    defer_new_exemplars: bool = False
    """An exemplar growth put into a module this trial cannot win until the trial ends."""
    # --- open choices again (kept last: the field order is the saved configs' key order) ---
    angle_unit_deg: float = 22.5
    """Unit of l, μ and σ in eqs. 6.7–6.8, degrees (the chapter gives none)."""
    sigma_reading: str = "std"
    """What is proportional to c_j: 'std' σ = κ · c_j, or 'variance' σ² ∝ c_j (σ = κ · √c_j); κ = sigma_per_c_deg."""
    metric: str = "l1"
    """The distance r of x from an exemplar's centre that d bounds: 'l1' Σ|x − v|, 'euclidean' ‖x − v‖, or 'squared' ‖x − v‖²."""

    def __post_init__(self) -> None:
        def positive(name: str) -> None:
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ConfigError(f"learner config: {name} must be a positive finite number, got {value!r}")

        def count(name: str) -> None:
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 0:
                raise ConfigError(f"learner config: {name} must be an integer ≥ 0, got {value!r}")

        def non_negative(name: str) -> None:
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and not isinstance(value, bool)
                    and math.isfinite(value) and value >= 0):
                raise ConfigError(f"learner config: {name} must be a finite number ≥ 0, got {value!r}")

        def rate(name: str) -> None:
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and 0 <= value <= 1):
                raise ConfigError(f"learner config: {name} must be in [0, 1], got {value!r}")

        for name in ("n_inputs", "n_directions", "k_exp"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ConfigError(f"learner config: {name} must be a positive integer, got {value!r}")
        for name in ("k_d", "d_step", "s_max_deg", "angle_unit_deg"):
            positive(name)
        for name in ("eta", "beta_reward", "beta_penalty", "alpha_reward", "alpha_penalty"):
            rate(name)
        if not (isinstance(self.d_floor_fraction, (int, float)) and 0 < self.d_floor_fraction <= 1):
            raise ConfigError(f"learner config: d_floor_fraction must be in (0, 1], got {self.d_floor_fraction!r}")
        if not (isinstance(self.k_z, (int, float)) and math.isfinite(self.k_z) and self.k_z < 0):
            raise ConfigError(f"learner config: k_z must be a negative constant, got {self.k_z!r}")
        if not (isinstance(self.sigma_per_c_deg, (int, float)) and math.isfinite(self.sigma_per_c_deg)
                and self.sigma_per_c_deg >= 0):
            raise ConfigError(f"learner config: sigma_per_c_deg must be ≥ 0, got {self.sigma_per_c_deg!r}")
        for name in ("reflexes_after", "stuck_c"):
            count(name)
        for name in ("k_exp_at_zero", "zero_is_reward", "critic_when_badly", "reclassify_elsewhere",
                     "defer_new_exemplars", "bridge_reflexes", "veto_blocked", "replay_runs", "settle_reclaim"):
            if not isinstance(getattr(self, name), bool):
                raise ConfigError(f"learner config: {name} must be true or false, got {getattr(self, name)!r}")
        if self.veto_blocked and self.n_inputs != 40:
            raise ConfigError(f"learner config: veto_blocked reads the 40-vector's ranges, but n_inputs is {self.n_inputs}")
        if self.activation not in ACTIVATIONS:
            raise ConfigError(f"learner config: activation must be one of {ACTIVATIONS}, got {self.activation!r}")
        if self.growth_overlap not in OVERLAP_TESTS:
            raise ConfigError(
                f"learner config: growth_overlap must be one of {OVERLAP_TESTS}, got {self.growth_overlap!r}")
        if self.replay_beta is not None:
            rate("replay_beta")
        if self.sigma_reading not in SIGMA_READINGS:
            raise ConfigError(
                f"learner config: sigma_reading must be one of {SIGMA_READINGS}, got {self.sigma_reading!r}")
        if self.metric not in METRICS:
            raise ConfigError(f"learner config: metric must be one of {METRICS}, got {self.metric!r}")
        if self.td_mode not in TD_MODES:
            raise ConfigError(f"learner config: td_mode must be one of {TD_MODES}, got {self.td_mode!r}")
        if not (isinstance(self.settle_anchor, (int, float)) and not isinstance(self.settle_anchor, bool)
                and 0.0 <= self.settle_anchor <= 1.0):
            raise ConfigError(f"learner config: settle_anchor must be a number in [0, 1], got {self.settle_anchor!r}")
        for name in ("split_values", "settle_factor"):
            non_negative(name)
        if self.unassigned_radius is not None and self.unassigned_radius != "module":
            positive("unassigned_radius")
        if self.d_max is not None and not (isinstance(self.d_max, (int, float)) and self.d_max >= self.k_d):
            raise ConfigError(f"learner config: d_max must be ≥ k_d = {self.k_d}, got {self.d_max!r}")

    @property
    def d_floor(self) -> float:
        """The width below which d_j is never decreased (paper: k_d / 2)."""
        return self.d_floor_fraction * self.k_d

    @property
    def d_cap(self) -> float:
        """The width d_j never grows beyond (``d_max``, or 1.5 k_d when it is None)."""
        return 1.5 * self.k_d if self.d_max is None else float(self.d_max)

    def sigma_of(self, c: int) -> float:
        """σ of eq. 6.2, degrees, for a module used c times without improving."""
        if self.sigma_reading == "variance":
            return self.sigma_per_c_deg * math.sqrt(c)
        return self.sigma_per_c_deg * float(c)

    @property
    def u_radius(self) -> float:
        """Width of an unassigned exemplar's receptive field."""
        if self.unassigned_radius is None or self.unassigned_radius == "module":
            return self.k_d
        return float(self.unassigned_radius)

    @property
    def direction_step_deg(self) -> float:
        """Spacing of the prototypical actions, degrees (22.5 for 16 directions)."""
        return 360.0 / self.n_directions

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON-able dict (infinities as the string 'inf')."""
        out = dataclasses.asdict(self)
        for key, value in out.items():
            if isinstance(value, float) and math.isinf(value):
                out[key] = "inf"
        return out

    @classmethod
    def from_dict(cls, data: dict[str, Any], *, where: str = "learner config") -> LearnerConfig:
        """Inverse of :meth:`to_dict`; an unknown key raises ``ConfigError`` naming it.

        A key missing from a saved config takes the value the code that saved it had, which is
        the default for every field but ``metric`` (configs saved before it existed were
        Euclidean), ``d_max`` (capped at 1.5 k_d), ``k_exp_at_zero`` and ``reclassify_elsewhere``
        (False) and ``activation`` (linear).
        """
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(data) - known)
        if unknown:
            raise ConfigError(f"{where}: unknown key {unknown[0]!r} (known: {', '.join(sorted(known))})")
        values = {"metric": "euclidean", "d_max": None, "k_exp_at_zero": False, "reclassify_elsewhere": False,
                  "activation": "linear", **data}
        for key, value in values.items():
            if value == "inf":
                values[key] = math.inf
        return cls(**values)


# Named settings for whole experiments (``teseo-bullet run --learner NAME``).
LEARNER_PRESETS: dict[str, dict[str, Any]] = {
    # The chapter's constants and our literal readings of what it leaves open.
    "paper": {},
    # Ours: every extension (learner/extensions.py) with the constants it was tuned with in the
    # first office: k_d 0.7, k_exp 5, no k_d/2 floor, σ = 0, k_z −1, Euclidean fields with linear
    # activations, d capped at 1.5 k_d, pa_j at c_j = 0, an e_u free to rejoin the module that
    # left it (docs/learner.md, "The `ours` preset"). Never the default: it contradicts the text.
    "ours": {
        "k_d": 0.7, "k_exp": 5, "d_floor_fraction": 1.0, "sigma_per_c_deg": 0.0, "k_z": -1.0,
        "growth_overlap": "centre", "zero_is_reward": False, "replay_beta": 1.0,
        "defer_new_exemplars": True, "td_mode": "module", "settle_factor": 3.0,
        "settle_anchor": 0.6, "bridge_reflexes": True, "reflexes_after": 100, "veto_blocked": True,
        "replay_runs": True, "settle_reclaim": True, "split_values": 10.0, "metric": "euclidean",
        "d_max": None, "k_exp_at_zero": False, "reclassify_elsewhere": False, "activation": "linear",
    },
}


def learner_preset(name: str) -> LearnerConfig:
    """The LearnerConfig of a named preset; an unknown name raises ConfigError listing the known ones."""
    if name not in LEARNER_PRESETS:
        raise ConfigError(f"unknown learner preset {name!r} (known: {', '.join(LEARNER_PRESETS)})")
    return LearnerConfig(**LEARNER_PRESETS[name])
