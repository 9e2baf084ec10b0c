"""Reinforcement z (SPEC §5) and the no-module estimate b̂ of the total future reinforcement (SPEC §7)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from teseo_bullet.angles import wrap_deg
from teseo_bullet.errors import ConfigError

N_RING = 16  # sensors per ring (paper)
RING_STEP_DEG = 360.0 / N_RING
_RING_DEG = np.arange(N_RING) * RING_STEP_DEG  # direction of sensor k, from the goal, CCW

ANGLE_COSTS = ("linear", "cosine")  # ReinforcementConfig.angle_cost
WORST_REINFORCEMENT = -3.0  # paper: z ∈ [−3, 0]; −3 on collision or a too-near obstacle


@dataclass(frozen=True)
class ReinforcementConfig:
    """Parameters of z and b̂.

    Attributes:
        safety_distance_m: a range reading closer than this (m, from the robot's surface)
            after the move gives the worst z (ours: 0.15 m, the emergency routine's distance).
        clearance_m: proximity starts growing from 0 when the smallest facing range falls below
            this (ours: 0.3 m); it reaches 1 at the safety distance.
        step_cost: b̂ charges this much per remaining step to the goal (ours: 0.15).
        step_m: the length of one decision step (paper: 0.25 m), to count the remaining steps.
        facing_cone_deg: z looks at the range sensors whose direction lies within this angle
            of the direction of travel (ours: 45°, the sensors the emergency routine watches):
            a reading under the safety distance among them gives −3, and the smallest of them
            sets the proximity term. 180 looks at all 32 sensors. Walls beside the path (a
            door's jambs, a corridor) then cost nothing, as the paper's final totals imply.
        clear_run_is_free: b̂ = 0 where the front sonar sees nothing nearer than the goal
            (ours: True): the straight run to the goal costs z = 0 at every step, and the
            per-step charge would make b̂ far more pessimistic there than any learned b.
        angle_cost: the shape of z's cost of a move at α from the goal direction, both 0 at
            0° and 1 at 180° (ours: ``linear``, |α| / 180°; ``cosine``, (1 − cos α) / 2, the
            share of the step's progress towards the goal that the move gives up, flat near 0°).
        obstacle_cost: b̂'s charge for an obstacle the front sonar sees between the robot and
            the goal, times (1 − r_front) (ours: 1, SPEC §7): what the way round it will cost.
    """

    safety_distance_m: float = 0.15
    clearance_m: float = 0.3
    step_cost: float = 0.15
    step_m: float = 0.25
    facing_cone_deg: float = 45.0
    clear_run_is_free: bool = True
    angle_cost: str = "linear"
    obstacle_cost: float = 1.0

    def __post_init__(self) -> None:
        for name in ("safety_distance_m", "clearance_m", "step_cost", "step_m", "facing_cone_deg", "obstacle_cost"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
                raise ConfigError(f"ReinforcementConfig.{name} must be a finite number >= 0, got {value!r}")
        if not isinstance(self.clear_run_is_free, bool):
            raise ConfigError(f"ReinforcementConfig.clear_run_is_free must be true or false, got {self.clear_run_is_free!r}")
        if self.angle_cost not in ANGLE_COSTS:
            raise ConfigError(f"ReinforcementConfig.angle_cost must be one of {', '.join(ANGLE_COSTS)}, "
                              f"got {self.angle_cost!r}")
        if self.facing_cone_deg > 180.0:
            raise ConfigError(f"ReinforcementConfig.facing_cone_deg must be in [0, 180], got {self.facing_cone_deg!r}")
        if self.step_m <= 0:
            raise ConfigError(f"ReinforcementConfig.step_m must be > 0, got {self.step_m!r}")
        if not self.clearance_m > self.safety_distance_m:
            raise ConfigError(
                f"ReinforcementConfig.clearance_m ({self.clearance_m}) must exceed safety_distance_m ({self.safety_distance_m})"
            )


def proximity(min_range_m: float, cfg: ReinforcementConfig = ReinforcementConfig()) -> float:
    """0 at or beyond the clearance threshold, rising linearly to 1 at the safety distance."""
    p = (cfg.clearance_m - float(min_range_m)) / (cfg.clearance_m - cfg.safety_distance_m)
    return min(1.0, max(0.0, p))


def facing_min_range(ir_m: np.ndarray, sonar_m: np.ndarray, action_deg: float,
                     cfg: ReinforcementConfig = ReinforcementConfig()) -> float:
    """The smallest range (m) among the sensors within ``facing_cone_deg`` of the move (what z looks at).

    ``ir_m`` and ``sonar_m`` are the two rings in goal-relative order (index k points k·22.5°
    counter-clockwise from the goal); ``action_deg`` is α, the travel direction relative to
    the goal. The sensor nearest to α always counts, so the cone is never empty.
    """
    off = np.abs(wrap_deg(_RING_DEG - float(action_deg)))
    facing = off <= max(float(cfg.facing_cone_deg), float(off.min()))
    return float(min(np.min(np.asarray(ir_m)[facing]), np.min(np.asarray(sonar_m)[facing])))


def reinforcement(
    action_deg: float,
    min_range_m: float,
    collided: bool,
    emergency: bool,
    cfg: ReinforcementConfig = ReinforcementConfig(),
) -> float:
    """z for one decision step (SPEC §5), in [−3, 0].

    ``action_deg`` is α, the direction of travel relative to the goal; ``min_range_m`` the
    smallest range reading (IR or sonar, m from the surface) after the move among the sensors
    facing it (:func:`facing_min_range`), which decides both the safety rule and proximity.
    """
    a = float(action_deg)
    r = float(min_range_m)
    if not (math.isfinite(a) and not math.isnan(r)):
        raise ValueError(f"reinforcement needs a finite action and a range, got {action_deg!r}, {min_range_m!r}")
    if collided or emergency or r < cfg.safety_distance_m:
        return WORST_REINFORCEMENT
    turn = abs(a) / 180.0 if cfg.angle_cost == "linear" else 0.5 * (1.0 - math.cos(math.radians(a)))
    z = -turn - proximity(r, cfg)
    return min(0.0, max(WORST_REINFORCEMENT, z))


def b_estimate(
    goal_distance_m: float,
    front_sonar_reading: float,
    cfg: ReinforcementConfig = ReinforcementConfig(),
    front_range_m: float | None = None,
) -> float:
    """b̂ = −step_cost · d_goal / step_m − obstacle_cost · (1 − r_front) (SPEC §7), or 0 for a clear run.

    The expected total future reinforcement when no module wins: a cost per remaining step
    plus a penalty for an obstacle seen between the robot and the goal; ``front_sonar_reading``
    is the front sonar's component of the 40-vector, in [0, 1]. When ``front_range_m`` (the
    front sonar's range, m) is given and the front sonar sees nothing nearer than the goal,
    and ``cfg.clear_run_is_free`` holds, the way straight to the goal is open: every step of it
    has z = 0, so b̂ = 0 (ours).
    """
    d = float(goal_distance_m)
    r = float(front_sonar_reading)
    if not (math.isfinite(d) and math.isfinite(r)):
        raise ValueError(f"b_estimate needs finite inputs, got {goal_distance_m!r}, {front_sonar_reading!r}")
    if cfg.clear_run_is_free and front_range_m is not None and float(front_range_m) >= d:
        return 0.0
    return -cfg.step_cost * d / cfg.step_m - cfg.obstacle_cost * (1.0 - min(1.0, max(0.0, r)))
