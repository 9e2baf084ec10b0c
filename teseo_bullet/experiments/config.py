"""The one configuration tree of an experiment, written whole into every dataset's manifest.

``TeseoConfig`` nests the experiment's own settings (:class:`ExperimentConfig`: runs, seed,
phases of trials, step limit, probe grid) with the other layers' configuration dataclasses
(the environment's and the learner's), so a dataset records every parameter it was made
with. :func:`config_to_dict` turns the tree into plain JSON values.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from teseo_bullet import MAX_EPISODE_STEPS
from teseo_bullet.errors import ConfigError

if TYPE_CHECKING:   # imported lazily: the loader and the analysis need neither pybullet nor the learner
    from teseo_bullet.envs.office import OfficeEnvConfig
    from teseo_bullet.learner import LearnerConfig

#: the world every experiment learns in unless ``--world`` says otherwise
BASE_WORLD = "office"


@dataclass(frozen=True)
class PhaseConfig:
    """A block of consecutive trials in one world.

    name: what the dataset's ``phase`` column says ("learn", "obstacle", "after", ...).
    trials: how many trials the phase has (> 0).
    world: built-in world name or .toml path used for these trials.
    """

    name: str
    trials: int
    world: str

    def __post_init__(self) -> None:
        if not self.name:
            raise ConfigError("experiment phase: empty name")
        if not isinstance(self.trials, int) or self.trials <= 0:
            raise ConfigError(f"experiment phase {self.name!r}: trials must be a positive integer, got {self.trials!r}")


@dataclass(frozen=True)
class ExperimentConfig:
    """What an experiment is: runs of phases of trials, and how each trial ends.

    name: the experiment's name (one of :data:`EXPERIMENTS`).
    runs: number of independent runs (paper: 15), each with its own seed and learner.
    seed: the experiment seed; run r's seed is ``SeedSequence(seed).spawn(runs)[r]``.
    phases: the trials of every run, in order; the learner keeps learning across them all.
    max_steps: decision steps after which a trial is truncated (ours, SPEC §1: 300).
    probe_spacing: grid step of the probe locations for generalisation maps (ours: 0.25 m).
    probe_clearance: a probe location is kept when the nearest obstacle is at least this far
        from its centre (ours: 0.25 m, the robot's 0.225 m radius plus a margin).
    sensor_noise, odometry_noise: scales of the env's sensor and odometry noise
        (1 = the configured noise, 0 = exact), passed to ``OfficeEnv``.
    """

    name: str
    runs: int
    seed: int
    phases: tuple[PhaseConfig, ...]
    max_steps: int = MAX_EPISODE_STEPS
    probe_spacing: float = 0.25
    probe_clearance: float = 0.25
    sensor_noise: float = 1.0
    odometry_noise: float = 1.0

    def __post_init__(self) -> None:
        if not isinstance(self.runs, int) or self.runs <= 0:
            raise ConfigError(f"--runs must be a positive integer, got {self.runs!r}")
        if not isinstance(self.seed, int) or self.seed < 0:
            raise ConfigError(f"--seed must be a non-negative integer, got {self.seed!r}")
        if not self.phases:
            raise ConfigError(f"experiment {self.name!r}: no phases")
        if not isinstance(self.max_steps, int) or self.max_steps <= 0:
            raise ConfigError(f"experiment max_steps must be a positive integer, got {self.max_steps!r}")
        if not (math.isfinite(self.probe_spacing) and self.probe_spacing > 0):
            raise ConfigError(f"experiment probe_spacing must be > 0 m, got {self.probe_spacing!r}")
        for name in ("sensor_noise", "odometry_noise"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise ConfigError(f"experiment {name} must be a finite number >= 0, got {v!r}")
        if not (math.isfinite(self.probe_clearance) and self.probe_clearance >= 0):
            raise ConfigError(f"experiment probe_clearance must be >= 0 m, got {self.probe_clearance!r}")
        if len({p.name for p in self.phases}) != len(self.phases):
            raise ConfigError(f"experiment {self.name!r}: phase names must be distinct")
        if total_trials(self) > 99:
            # snapshot names are trial-NN
            raise ConfigError(f"experiment {self.name!r}: at most 99 trials per run, got {total_trials(self)}")
        if self.runs > 999:
            raise ConfigError(f"--runs must be at most 999 (run-NNN file names), got {self.runs}")

    @property
    def worlds(self) -> list[str]:
        """The distinct worlds of the phases, in order of first use."""
        return list(dict.fromkeys(p.world for p in self.phases))

    def phase_of_trial(self) -> list[PhaseConfig]:
        """The phase of every trial; index 0 is trial 1."""
        return [p for p in self.phases for _ in range(p.trials)]


def total_trials(cfg: ExperimentConfig) -> int:
    return sum(p.trials for p in cfg.phases)


def total_trials_of_dict(experiment: dict) -> int:
    """Trials per run of an experiment config stored as JSON (a manifest's config)."""
    return sum(int(p["trials"]) for p in experiment["phases"])


# The three experiments (SPEC §8). Default counts are ours except the paper's 15 x 15.
#   paper:       15 "learn" trials in the office.
#   obstacle:    10 "learn", 3 "obstacle" in office-box (a box on the learned path), 2 "after".
#   goal-change: 10 "learn", 5 "goal2" in office-goal2 (another goal), 3 "goal1" (the first again).
# ``--trials`` sets the "learn" count; the other phases keep theirs.
EXPERIMENTS: dict[str, tuple[tuple[str, int, str | None], ...]] = {
    "paper": (("learn", 15, None),),
    "obstacle": (("learn", 10, None), ("obstacle", 3, "office-box"), ("after", 2, None)),
    "goal-change": (("learn", 10, None), ("goal2", 5, "office-goal2"), ("goal1", 3, None)),
}
DEFAULT_RUNS = 15


def experiment_config(
    name: str = "paper",
    *,
    runs: int = DEFAULT_RUNS,
    trials: int | None = None,
    seed: int = 0,
    world: str | None = None,
    max_steps: int = MAX_EPISODE_STEPS,
    probe_spacing: float = 0.25,
) -> ExperimentConfig:
    """The named experiment; ``trials`` overrides the learn phase, ``world`` the base world.

    Phases with no world of their own (None above) use ``world`` (default: the office).
    """
    if name not in EXPERIMENTS:
        close = difflib.get_close_matches(name, list(EXPERIMENTS), n=1)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        raise ConfigError(f"unknown experiment {name!r} (choose from {', '.join(EXPERIMENTS)}){hint}")
    if trials is not None and (not isinstance(trials, int) or trials <= 0):
        raise ConfigError(f"--trials must be a positive integer, got {trials!r}")
    base = world or BASE_WORLD
    phases = tuple(
        PhaseConfig(
            name=ph,
            trials=(trials if (ph == "learn" and trials is not None) else n),
            world=(w or base),
        )
        for ph, n, w in EXPERIMENTS[name]
    )
    return ExperimentConfig(
        name=name, runs=runs, seed=seed, phases=phases, max_steps=max_steps, probe_spacing=probe_spacing
    )


def _default_env_config() -> OfficeEnvConfig:
    from teseo_bullet.envs.office import OfficeEnvConfig

    return OfficeEnvConfig()


def _default_learner_config() -> LearnerConfig:
    from teseo_bullet.learner import LearnerConfig

    return LearnerConfig()


@dataclass(frozen=True)
class TeseoConfig:
    """The whole tree: experiment, environment (world physics, robot, sensing, task), learner."""

    experiment: ExperimentConfig
    env: OfficeEnvConfig = field(default_factory=_default_env_config)
    learner: LearnerConfig = field(default_factory=_default_learner_config)

    def __post_init__(self) -> None:
        if getattr(self.learner, "veto_blocked", False):
            # The veto decodes the ranges from the 40-vector with the default coding (learner/extensions.py).
            from teseo_bullet.task.situation import SituationConfig

            coding, default = getattr(self.env, "situation", SituationConfig()), SituationConfig()
            for name in ("ir_max_range_m", "sonar_max_range_m", "ir_reading", "ir_falloff_m"):
                if getattr(coding, name) != getattr(default, name):
                    raise ConfigError(
                        f"learner veto_blocked decodes the 40-vector's ranges with the default {name} "
                        f"{getattr(default, name)!r}, but this environment codes it with {getattr(coding, name)!r}: "
                        "turn veto_blocked off or leave that setting at its default")


def _plain(value: Any) -> Any:
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: _plain(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if hasattr(value, "item") and callable(value.item):  # numpy scalars
        return value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return repr(value)  # JSON has no inf/nan
    return value


def config_to_dict(cfg: Any) -> Any:
    """The configuration tree as JSON-ready nested dicts (tuples become lists)."""
    return _plain(cfg)
