"""The situation: the 40-vector in [0, 1] the learner and the reflexes see (SPEC §4).

Components 0–15 are the 16 infrared readings, 16–31 the 16 sonar readings, each ring
starting with the sensor that points at the goal (the turret front, because the turret
is kept facing the goal) and going counter-clockwise; 32–39 code the odometric distance
to the goal over 8 overlapping triangular units.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from teseo_bullet.errors import ConfigError

N_IR = 16
N_SONAR = 16
N_GOAL_UNITS = 8
N_SITUATION = N_IR + N_SONAR + N_GOAL_UNITS  # 40 (paper)

IR_SLICE = slice(0, N_IR)
SONAR_SLICE = slice(N_IR, N_IR + N_SONAR)
GOAL_SLICE = slice(N_IR + N_SONAR, N_SITUATION)
IR_READINGS = ("linear", "intensity")


@dataclass(frozen=True)
class SituationConfig:
    """How raw readings and the goal distance become the 40-vector.

    Attributes:
        ir_max_range_m: infrared maximum range, m; an IR reading is range / this, clipped
            to [0, 1] (paper: IR sees 0–0.6 m).
        sonar_max_range_m: sonar maximum range, m (paper: Polaroid 6500, 6.5 m).
        goal_decay_m: length scale of the inverse exponential of the goal distance,
            g = exp(−d / goal_decay_m) (ours: 3 m).
        ir_reading: how an IR range r becomes a component (ours): ``"linear"``, r / max range;
            ``"intensity"``, one minus the reflected intensity, which falls as 1 / (r + r0)²,
            scaled to 0 at contact and 1 at the maximum range (:func:`ir_component`).
        ir_falloff_m: r0 of the ``"intensity"`` reading, m (ours: 0.1 m).
    """

    ir_max_range_m: float = 0.6
    sonar_max_range_m: float = 6.5
    goal_decay_m: float = 3.0
    ir_reading: str = "linear"
    ir_falloff_m: float = 0.1

    def __post_init__(self) -> None:
        for name in ("ir_max_range_m", "sonar_max_range_m", "goal_decay_m", "ir_falloff_m"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and not isinstance(value, bool)
                    and math.isfinite(value) and value > 0):
                raise ConfigError(f"SituationConfig.{name} must be a finite number > 0, got {value!r}")
        if self.ir_reading not in IR_READINGS:
            raise ConfigError(f"SituationConfig.ir_reading must be one of {', '.join(IR_READINGS)}, "
                              f"got {self.ir_reading!r}")


def goal_coding(goal_distance_m: float, cfg: SituationConfig = SituationConfig()) -> np.ndarray:
    """The goal virtual sensor: 8 triangular units over g = exp(−d / goal_decay_m).

    Unit k has centre k/7 and half-width 1/7, so exactly one unit is non-zero when g sits
    on a centre and exactly two (summing to 1) otherwise. Returns float32 (8,).
    """
    d = float(goal_distance_m)
    if not math.isfinite(d) or d < 0:
        raise ValueError(f"goal distance must be finite and >= 0, got {goal_distance_m!r}")
    g = math.exp(-d / cfg.goal_decay_m)
    scaled = g * (N_GOAL_UNITS - 1)  # distance to unit k, in half-widths, is |scaled − k|
    units = np.maximum(0.0, 1.0 - np.abs(scaled - np.arange(N_GOAL_UNITS, dtype=np.float64)))
    return units.astype(np.float32)


def _checked(readings_m: np.ndarray, name: str) -> np.ndarray:
    r = np.asarray(readings_m, dtype=np.float64)
    if r.shape != (16,):
        raise ValueError(f"{name} readings must have shape (16,), got {r.shape}")
    if not np.all(np.isfinite(r)):
        raise ValueError(f"{name} readings must be finite, got {r}")
    return r


def _ring(readings_m: np.ndarray, max_range_m: float, name: str) -> np.ndarray:
    return np.clip(_checked(readings_m, name) / max_range_m, 0.0, 1.0)


def _falloff(r_m: np.ndarray, cfg: SituationConfig) -> np.ndarray:
    """Reflected intensity relative to contact's: q(r) = (r0 / (r + r0))²."""
    return (cfg.ir_falloff_m / (r_m + cfg.ir_falloff_m)) ** 2


def _falloff_span(cfg: SituationConfig) -> float:
    """1 − q(R): the intensity reading's value at the maximum range before scaling to 1."""
    return 1.0 - float(_falloff(np.float64(cfg.ir_max_range_m), cfg))


def ir_component(ir_m: np.ndarray, cfg: SituationConfig = SituationConfig()) -> np.ndarray:
    """The 16 IR components (float64) of ranges ``ir_m`` in metres, as ``cfg.ir_reading`` says.

    ``"intensity"``: v = (1 − q(r)) / (1 − q(R)), q(r) = (r0 / (r + r0))², R the maximum
    range, r clipped to [0, R]. v is 0 at contact and 1 at R like the linear reading, but its
    slope is 2 r0² / (r + r0)³ / (1 − q(R)): with r0 = 0.1 m and R = 0.6 m, 20 /m at contact,
    2.5 /m at 0.1 m and 0.31 /m at 0.3 m, against the linear reading's 1.67 /m everywhere.
    """
    if cfg.ir_reading == "linear":
        return _ring(ir_m, cfg.ir_max_range_m, "IR")
    r = np.clip(_checked(ir_m, "IR"), 0.0, cfg.ir_max_range_m)
    return np.clip((1.0 - _falloff(r, cfg)) / _falloff_span(cfg), 0.0, 1.0)


def ir_ranges_m(v: np.ndarray, cfg: SituationConfig = SituationConfig()) -> np.ndarray:
    """Inverse of :func:`ir_component`: IR ranges in metres (float64) of components in [0, 1]."""
    v = np.clip(np.asarray(v, dtype=np.float64), 0.0, 1.0)
    if cfg.ir_reading == "linear":
        return v * cfg.ir_max_range_m
    q = np.maximum(1.0 - v * _falloff_span(cfg), 1e-300)
    return np.clip(cfg.ir_falloff_m / np.sqrt(q) - cfg.ir_falloff_m, 0.0, cfg.ir_max_range_m)


def situation(
    ir_m: np.ndarray,
    sonar_m: np.ndarray,
    goal_distance_m: float,
    cfg: SituationConfig = SituationConfig(),
) -> np.ndarray:
    """Build the 40-vector (float32, in [0, 1]) from ranges in metres, goal-relative order.

    ``ir_m`` and ``sonar_m`` are (16,) ranges from the robot's surface, index 0 the sensor
    facing the goal, then counter-clockwise (already noisy: noise is the sensor's business).
    """
    x = np.empty(N_SITUATION, dtype=np.float32)
    x[IR_SLICE] = ir_component(ir_m, cfg)
    x[SONAR_SLICE] = _ring(sonar_m, cfg.sonar_max_range_m, "sonar")
    x[GOAL_SLICE] = goal_coding(goal_distance_m, cfg)
    return x


def ranges_m(x: np.ndarray, cfg: SituationConfig = SituationConfig()) -> tuple[np.ndarray, np.ndarray]:
    """Invert the reading scaling: (IR metres, sonar metres) of a 40-vector, float64 (16,) each."""
    x = np.asarray(x, dtype=np.float64)
    if x.shape != (N_SITUATION,):
        raise ValueError(f"a situation must have shape ({N_SITUATION},), got {x.shape}")
    return ir_ranges_m(x[IR_SLICE], cfg), x[SONAR_SLICE] * cfg.sonar_max_range_m
