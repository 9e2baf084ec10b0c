"""Configuration of the modular growing actor-critic (SPEC §7).

Every constant of the chapter is a field whose default is the paper's value; every choice
the chapter leaves open is a field marked *(ours)*. ``docs/learner.md`` explains each.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

from teseo_bullet.errors import ConfigError

ACTIVATIONS = ("linear", "quadratic")
OVERLAP_TESTS = ("spheres", "centre")
TD_MODES = ("step", "module")


@dataclass(frozen=True)
class LearnerConfig:
    """Parameters of the controller; validated on construction (raises ``ConfigError``)."""

    # --- the chapter's constants (paper) ---------------------------------------------------
    n_inputs: int = 40
    """Length of the situation vector x ∈ [0, 1]^n (paper: 16 IR + 16 sonar + 8 goal units)."""
    n_directions: int = 16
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

    # --- choices the chapter leaves open (ours) ---------------------------------------------
    k_z: float = -0.5
    """Negative constant separating 'within expectations' (δ ≥ k_z) from 'rather badly' (ours)."""
    sigma_per_c_deg: float = 7.5
    """σ = sigma_per_c_deg · c_j, degrees (ours: the chapter says only 'proportional to c_j').
    σ = 0 (c_j = 0) means no exploration: l = μ, s = clip(μ), and the eligibility is 0."""
    activation: str = "linear"
    """Exemplar activation shape (ours): 'linear' a = max(0, 1 − r/d); 'quadratic' a = max(0, 1 − (r/d)²)."""
    growth_overlap: str = "spheres"
    """Overlap test of growth (ours): 'spheres' — ‖x − v‖ < k_d + d_j (the new sphere meets an
    exemplar sphere of the module); 'centre' — ‖x − v‖ < d_j (x lies inside an exemplar's field)."""
    unassigned_radius: float | None = None
    """Receptive-field width of an exemplar that belongs to no module (§6.3) (ours; None = k_d)."""
    d_max: float | None = None
    """Upper bound on d_j when it grows on reward (ours; None = 1.5 k_d, 0.6 with the paper's k_d).
    The paper sets none, and math.inf reads it so. Unbounded, a module rewarded at every corridor
    step (z = 0) widens without end, until its 'move to goal' captures open situations inside the
    office and drives the robot back into the dead end; measured in docs/learner.md, "d_max"."""
    k_exp_at_zero: bool = False
    """Whether c_j = 0 counts as 'divisible by k_exp' (ours: False). Read literally, 0 is divisible,
    so a module that has just been rewarded would borrow another module's prototype; we read the
    rule as exploration triggered every k_exp-th use without improvement, so c_j = 0 uses pa_j."""
    zero_is_reward: bool = True
    """Whether δ = 0 exactly adapts the module as a reward (ours: True, as β of eq. 6.5 treats
    δ ≥ 0; a straight move to the goal, z = 0, inside one module is then not a failure)."""
    critic_when_badly: bool = False
    """Whether b_j also learns by TD(0) on a 'rather badly' step (ours; default False, as §6.3
    lists only the topology change; §5.1 states the critic for every classified step, so True
    is the other defensible reading)."""
    stuck_c: int = 0
    """When c_j reaches stuck_c (> 0) on a penalty, the step is also treated as 'rather badly'
    (§6.3: an exemplar of no module is left at x, so the reflexes act there next time) and c_j
    is reset to 0 (ours; 0 = off, the paper's rules). With σ = 0 it is what ends a cycle the
    modules would otherwise repeat forever; see docs/learner.md, "Stuck modules (`stuck_c`)"."""
    td_mode: str = "step"
    """What one TD transition is (ours). 'step' (the chapter read literally): every decision,
    δ = z + b_i − b_j even when the next situation is won by the same module, so a module that
    spans k consecutive steps sees δ = z ≤ 0 on k − 1 of them and is penalised (c_j grows, d_j
    shrinks) for merely continuing. 'module': a module's consecutive steps form one transition
    — z accumulates while the next situation stays with j, and the learning step runs once,
    with δ = Σz + b_i − b_j, when another module (or the reflexes) takes over or when a step
    alone costs less than k_z (a collision or an emergency stop ends it at once); the goal replay
    groups the path the same way. See docs/learner.md, "TD transitions"."""
    bridge_reflexes: bool = False
    """What ends the TD transition of a network decision whose next situation no module wins
    (ours; False = the chapter read literally: δ = z + b̂ at once, with b̂ the caller's
    no-module estimate). True: the transition runs on through the reflex steps that follow,
    their z added to it, until a module wins again; δ = Σz + b_i − b_j then (b_i = 0 if the goal
    ends the trial first; a cut trial drops it). b̂ is the return of a clear straight run, so
    read literally a move into unknown ground always looks good, however long the reflexes
    then take to bring the robot back: a module and the reflexes can hand the robot to each
    other forever, each of the module's steps rewarded (docs/learner.md, "Bridged transitions and anchored routes")."""
    replay_beta: float | None = None
    """Critic rate of the goal replay (§6.4) (ours; None = eq. 6.5's asymmetric β, the chapter
    read literally). With β = 0.75 up and 0.075 down, a replay barely lowers an optimistic b:
    every b along a known path stays near the no-module estimate whatever the path cost, and
    'the activated module with the best b' (k_exp) is then chosen by noise. A number uses that
    rate for both signs in the replay, so b follows the return the successful trial actually got."""
    replay_runs: bool = False
    """How the goal replay (§6.4) judges a module's prototype (ours; False = the chapter read
    literally: pa_j may move towards α(t) when δ ≥ k_z, with b_j as the trial has left it).
    True: each replayed transition is judged as the decision it was. With td_mode 'module' a
    transition is a run of one module's consecutive steps, and their actions may differ (the
    k_exp switch borrows a prototype only where the best-valued module is active); pa_j may then
    move to the prototype nearest the circular mean of the run's actions — the way the module
    actually drove the robot — instead of towards the run's first action. And the test δ ≥ k_z
    compares the run's return with b_j as it was when the run began, not with the value the
    trial's own TD steps have given it since: those steps judge the new way against a b the
    old way earned, and can lift b_j above what the new way then returns, so the replay would
    refuse the very action that made the trial short. b_j itself is still replayed with eq. 6.5's δ
    (docs/learner.md, "Replayed runs")."""
    settle_factor: float = 0.0
    """When a trial reaches the goal with a total reinforcement of at least settle_factor · b̂₀
    (b̂₀: the no-module estimate of the trial's first situation, the return of a clear straight
    run), every module on its path *settles* (ours; 0 = never, the chapter read literally). A
    settled module keeps its prototype and its width, and its exemplars stay where they are
    (growth may still add new ones): no k_exp switch (c_j is reset to 0 and stays), no
    exemplar tuning, no d, c or pa change on reward or penalty, and the goal replay leaves
    its pa; only b_j keeps learning (eq. 6.5). Its first 'rather badly'
    step unsettles it instead of leaving an exemplar of no module; the next one acts as §6.3
    says. A route that reaches the goal well is thus kept as it is, while a blocked one is
    still abandoned. Without it, a route found by the k_exp switch was lost again within a
    few trials: the switch kept firing along it, tuning moved the winners' boundaries, and one
    noisy step left an exemplar that handed control to the reflexes (docs/learner.md,
    "Settled routes")."""
    settle_anchor: float = 0.0
    """When a trial settles its route (settle_factor), each of its network steps whose winner
    was active below settle_anchor at the step's situation (its most active exemplar there)
    gets a new exemplar of that module at that situation (ours; 0 = never). A step at the edge
    of its winner's field is where the route is easiest to take away: the exemplar that growth
    leaves at the next, unclassified, situation (as wide as its module) is nearer to it than the
    winner's own exemplar, so from the next trial on it wins there too and turns the robot
    early. Anchored, the route's winners keep their places (docs/learner.md, "Bridged transitions and anchored routes")."""
    settle_reclaim: bool = False
    """When a trial settles its route (settle_factor), each exemplar of no module that one of its
    own 'rather badly' steps left (§6.3) and that nothing has claimed since is given to the
    module judged at that step, with that module's width (ours; False = never). Such a step is
    a route a little worse than its b expected — often a b set by a trial along a slightly
    different way — and, left as it is, its exemplar hands that place to the reflexes in the
    next trial, which take the robot off the route the trial has just settled
    (docs/learner.md, "Reclaimed steps")."""
    split_values: float = 0.0
    """When a trial reaches the goal, a module that won two separate stretches of its path whose
    returns to the goal differ by more than split_values is split before the replay (ours; 0 =
    never): the exemplars that won the later stretch, and none of the earlier one's, found a
    new module with the same prototype, width and b, and the replay judges that stretch as the
    new module's. One module is one value (§5.1: b_j estimates the reinforcement to come from
    its situations); growth's overlap test can join two places metres apart whose sensor
    patterns are alike — the start and the clear stretch north of the desk, both "goal ahead,
    nothing near" — and then the far place's large positive δ rewards the module every trial,
    its c never grows and the k_exp switch never explores from the start (docs/learner.md,
    "Split values")."""
    reflexes_after: int = 0
    """From the reflexes_after-th decision of a trial on, the reflexes act at every step, whatever
    the network knows (ours; 0 = never, the chapter read literally). Each such step is learned
    as an unexperienced one (§6.1: growth makes its situation a new exemplar of the reflexes'
    action; opportunity 'takeover'). The network can go round in circles — with σ = 0 nothing
    breaks a cycle, and the undiscounted b's along it only sink — while the reflexes cannot be
    trapped (SPEC §6): a trial the network has not finished in that many steps is finished by
    them, and the next trial starts from their way out (docs/learner.md, "Reflex takeover")."""
    veto_blocked: bool = False
    """Whether a network move into a lane the sensors show blocked is vetoed (ours; False = the
    chapter read literally, where the reflexes act only when no module knows the situation).
    True: when an obstacle point sensed in the 40-vector lies in the rectangle one step along
    the chosen action would sweep (the reflexes' lane test, teseo_bullet.task.reflexes, with
    the Nomad's 0.23 m radius, the 0.25 m step and no margins), avoid collision subsumes the
    network as it subsumes the other reflexes: the reflexes act, and the step is learned as an
    unexperienced one (§6.1: growth makes the situation an exemplar of their action;
    opportunity 'vetoed'). Needs the 40-vector (n_inputs = 40). Door posts between the beams
    are still missed, but a post that a beam sees straight ahead is no longer driven into
    (docs/learner.md, "Vetoed moves")."""
    defer_new_exemplars: bool = False
    """Whether an exemplar that growth put into a module during the current trial waits for the
    trial's end before it can win (ours; False = the chapter read literally). The 40-vector
    does not depend on the robot's heading (the turret faces the goal), so where a reflex
    path passes a place twice in different directions (into the office's dead end and back
    out past the start), a memoryless copy of the first decision sends the robot round the
    same loop again; deferred, the first trial is the reflexes' own, as in the paper, and a
    trial's fresh copies are judged by the goal replay before they act. Exemplars of no
    module (§6.3) act at once, as they hand control to the reflexes."""
    angle_unit_deg: float = 22.5
    """Unit (degrees) in which eqs. 6.7–6.8 measure l, μ and σ (ours). The chapter gives no unit;
    in degrees the actor would move μ by ~0.03° per reward, so we use one prototype spacing."""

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
        for name in ("k_exp_at_zero", "zero_is_reward", "critic_when_badly", "defer_new_exemplars",
                     "bridge_reflexes", "veto_blocked", "replay_runs", "settle_reclaim"):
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
        if self.td_mode not in TD_MODES:
            raise ConfigError(f"learner config: td_mode must be one of {TD_MODES}, got {self.td_mode!r}")
        if not (isinstance(self.settle_anchor, (int, float)) and not isinstance(self.settle_anchor, bool)
                and 0.0 <= self.settle_anchor <= 1.0):
            raise ConfigError(f"learner config: settle_anchor must be a number in [0, 1], got {self.settle_anchor!r}")
        for name in ("split_values", "settle_factor"):
            non_negative(name)
        if self.unassigned_radius is not None:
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

    @property
    def u_radius(self) -> float:
        """Width of an unassigned exemplar's receptive field."""
        return self.k_d if self.unassigned_radius is None else float(self.unassigned_radius)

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
        """Inverse of :meth:`to_dict`; an unknown key raises ``ConfigError`` naming it."""
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(data) - known)
        if unknown:
            raise ConfigError(f"{where}: unknown key {unknown[0]!r} (known: {', '.join(sorted(known))})")
        values = dict(data)
        for key, value in values.items():
            if value == "inf":
                values[key] = math.inf
        return cls(**values)


# Named settings for whole experiments (``teseo-bullet run --learner NAME``).
LEARNER_PRESETS: dict[str, dict[str, Any]] = {
    # The chapter's constants and our literal readings of what it leaves open.
    "paper": {},
    # Ours: what makes the learner find and keep the short route in the simulated office
    # (docs/learner.md, "The `ours` preset"). It departs from the
    # paper in k_d (0.7 for 0.4), k_exp (5 for 3), no k_d/2 floor and no Gaussian exploration
    # (σ = 0: the k_exp switch to the best-valued active module is the only exploration), and
    # a route that reaches the goal within 3 b̂₀ settles and is anchored (docs/learner.md,
    # "Settled routes", "Bridged transitions and anchored routes"), a network step that hands
    # the robot to the reflexes is judged when they hand it back (same section); a
    # trial still running after 100 decisions is finished by the reflexes ("Reflex takeover"),
    # a move into a lane the sensors show blocked is vetoed ("Vetoed moves"), and the goal
    # replay judges each module's run as the decision it was ("Replayed runs"); a settling
    # trial reclaims the exemplars its own 'rather badly' steps left ("Reclaimed steps"), and a
    # module whose stretches of one path return values 10 apart is split ("Split values").
    "ours": {
        "k_d": 0.7, "k_exp": 5, "d_floor_fraction": 1.0, "sigma_per_c_deg": 0.0, "k_z": -1.0,
        "growth_overlap": "centre", "zero_is_reward": False, "replay_beta": 1.0,
        "defer_new_exemplars": True, "td_mode": "module", "settle_factor": 3.0,
        "settle_anchor": 0.6, "bridge_reflexes": True, "reflexes_after": 100, "veto_blocked": True,
        "replay_runs": True, "settle_reclaim": True, "split_values": 10.0,
    },
}


def learner_preset(name: str) -> LearnerConfig:
    """The LearnerConfig of a named preset; an unknown name raises ConfigError listing the known ones."""
    if name not in LEARNER_PRESETS:
        raise ConfigError(f"unknown learner preset {name!r} (known: {', '.join(LEARNER_PRESETS)})")
    return LearnerConfig(**LEARNER_PRESETS[name])
