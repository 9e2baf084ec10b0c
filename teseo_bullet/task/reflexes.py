"""The three basic reflexes, in a subsumption architecture (SPEC §6).

In priority order: **avoid collision**, **move to goal**, **track object boundary**
(after Matarić 1992). Each returns one of the 16 sensor directions, a multiple of 22.5°
relative to the goal direction, in [−180°, 180°). They are pure functions of the 40-vector
and the odometric goal distance, plus the small memory that boundary tracking needs to be
free of traps (the Bug leave rule of Lumelsky and Stepanov):

* *move to goal* takes the goal direction (0°) when the robot is not tracking a boundary
  and the goal direction is free.
* *avoid collision* reacts when the wanted direction is blocked: it takes the free sensor
  direction closest to it. When the goal direction gets blocked (the Bug *hit point*), it
  turns to the free direction nearest the goal, and the side of that turn fixes, once, the
  side on which boundary tracking keeps the obstacle (the side nearer the goal direction;
  ties go to the half with more room, then left). With no free direction at all it takes
  the one with the most room.
* *track object boundary* then follows the obstacle: from the estimated heading it tries the
  direction 90° towards the boundary, then turns away from it 22.5° at a time and takes the
  first free direction, which hugs the boundary round convex corners (even a 5 cm door
  frame) and out of concave pockets alike. It lets go only when the goal direction is free
  **and** the robot is closer to the goal than at the hit point (the Bug leave rule, which
  is what guarantees escape from concave pockets).

The heading is the memory's: the last action taken, corrected for the turn of the goal
bearing during that step. The memory assumes the proposal is what was done; when something
else acted (the learner), :meth:`Reflexes.note_action` tells it.

A direction is *free* when no sensed obstacle point lies in the rectangle the robot's disc
sweeps during one step along it, lengthened by a front margin (so that after the move the
emergency routine, which fires at the safety distance, stays quiet) and widened by a side
margin. Obstacle points come from both rings: the sonar sees far but is specular (it misses
surfaces met at grazing incidence, such as a thin door frame); the infrared sees only
0.6 m but sees those.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from teseo_bullet.errors import ConfigError
from teseo_bullet.task.situation import N_IR, SituationConfig, ranges_m

N_DIRECTIONS = 16
DIRECTION_STEP_DEG = 360.0 / N_DIRECTIONS  # 22.5°, the sensor spacing (paper)
# Sensor k points at k·22.5° CCW from the goal; as an action, wrapped into [−180, 180).
DIRECTIONS_DEG = np.array([((k * DIRECTION_STEP_DEG + 180.0) % 360.0) - 180.0 for k in range(N_DIRECTIONS)])

AVOID_COLLISION = "avoid_collision"
MOVE_TO_GOAL = "move_to_goal"
TRACK_BOUNDARY = "track_boundary"
BEHAVIOURS = (AVOID_COLLISION, MOVE_TO_GOAL, TRACK_BOUNDARY)  # priority order (paper)

LEFT = 1  # the tracked obstacle is kept on the robot's left (the robot goes round it clockwise)
RIGHT = -1  # kept on the right (the robot goes round it counter-clockwise)


def wrap_deg(angle_deg: float | np.ndarray) -> float | np.ndarray:
    """Wrap degrees (a float or an array) into [−180, 180)."""
    return (angle_deg + 180.0) % 360.0 - 180.0


def direction_index(angle_deg: float) -> int:
    """Index of the sensor direction nearest to ``angle_deg`` (relative to the goal)."""
    return int(round(float(angle_deg) / DIRECTION_STEP_DEG)) % N_DIRECTIONS


@dataclass(frozen=True)
class ReflexConfig:
    """Geometry and thresholds of the reflexes (all ours; robot and step from SPEC §2–3).

    Attributes:
        robot_radius_m: the base's radius, m (SPEC §2: ≈ 0.23 m).
        step_m: how far one decision moves, m (paper: 0.25 m).
        front_margin_m: extra length of the swept rectangle beyond the step, m; at least the
            emergency routine's safety distance (0.15 m) so that a free step never ends in an
            emergency (ours: 0.2 m).
        side_margin_m: extra half-width of the swept rectangle, m; small, because the office
            door leaves only ≈ 0.2 m of play (ours: 0.04 m).
        sweep_start_deg: boundary tracking first tries the direction this far from the
            heading towards the boundary, then turns away in 22.5° steps (ours: 90°).
        leave_margin_m: the robot leaves a boundary only when closer to the goal than where
            tracking began by at least this much, m, so odometry noise cannot cause
            chattering (ours: 0.05 m).
    """

    robot_radius_m: float = 0.23
    step_m: float = 0.25
    front_margin_m: float = 0.2
    side_margin_m: float = 0.04
    sweep_start_deg: float = 90.0
    leave_margin_m: float = 0.05

    def __post_init__(self) -> None:
        for name in self.__dataclass_fields__:
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
                raise ConfigError(f"ReflexConfig.{name} must be a finite number >= 0, got {value!r}")
        for name in ("robot_radius_m", "step_m"):
            if getattr(self, name) <= 0:
                raise ConfigError(f"ReflexConfig.{name} must be > 0, got {getattr(self, name)!r}")
        if self.sweep_start_deg > 180:
            raise ConfigError(f"ReflexConfig.sweep_start_deg must be <= 180, got {self.sweep_start_deg!r}")


@dataclass(frozen=True)
class ReflexProposal:
    """What the reflexes would do: α in degrees (a multiple of 22.5°) and the behaviour that decided."""

    action_deg: float
    behaviour: str


@dataclass
class BoundaryMemory:
    """The little state boundary tracking needs (SPEC §6, ours).

    Attributes:
        tracking: a boundary is being tracked.
        side: LEFT or RIGHT, the side the obstacle is kept on; chosen once when tracking starts.
        start_distance_m: the odometric goal distance where tracking began (the Bug hit point).
        steps: decisions since tracking began.
    """

    tracking: bool = False
    side: int = RIGHT
    start_distance_m: float = math.inf
    steps: int = 0


def obstacle_points(ir_m: np.ndarray, sonar_m: np.ndarray, sit: SituationConfig, radius_m: float) -> np.ndarray:
    """(M, 2) positions, in the goal-aligned robot frame (m from the robot's centre), of every hit.

    A reading at (or beyond) its maximum range is no hit. Both rings share the 16 directions.
    """
    angles = np.deg2rad(np.arange(N_IR) * DIRECTION_STEP_DEG)
    ranges = np.concatenate([ir_m, sonar_m])
    hit = np.concatenate([ir_m < sit.ir_max_range_m * (1 - 1e-6), sonar_m < sit.sonar_max_range_m * (1 - 1e-6)])
    a = np.concatenate([angles, angles])[hit]
    r = radius_m + ranges[hit]
    return np.stack([r * np.cos(a), r * np.sin(a)], axis=1)


def free_directions(points: np.ndarray, cfg: ReflexConfig) -> tuple[np.ndarray, np.ndarray]:
    """Which of the 16 directions are free for one step, and the room along each (m, centre to point).

    Returns ``(free, room)``: ``free[k]`` is True when no point lies in the rectangle swept by
    the disc along direction k (length step + front margin beyond the radius, half-width
    radius + side margin); ``room[k]`` is the distance along k to the nearest point inside the
    rectangle's width (inf when none), used when no direction is free.
    """
    phi = np.deg2rad(np.arange(N_DIRECTIONS) * DIRECTION_STEP_DEG)
    u = np.stack([np.cos(phi), np.sin(phi)], axis=1)  # (16, 2)
    if len(points) == 0:
        return np.ones(N_DIRECTIONS, dtype=bool), np.full(N_DIRECTIONS, np.inf)
    along = points @ u.T  # (M, 16)
    across = np.abs(points[:, :1] * u[None, :, 1] - points[:, 1:2] * u[None, :, 0])
    in_lane = (across < cfg.robot_radius_m + cfg.side_margin_m) & (along > 0)
    reach = cfg.robot_radius_m + cfg.step_m + cfg.front_margin_m
    free = ~np.any(in_lane & (along < reach), axis=0)
    room = np.where(in_lane, along, np.inf).min(axis=0)
    return free, room


def closest_free(free: np.ndarray, room: np.ndarray, wanted: int, prefer: int) -> int:
    """The free direction nearest to ``wanted``; ties go to the ``prefer`` side (+1 CCW, −1 CW).

    With no free direction, the direction with the most room (ties: nearest to ``wanted``).
    """
    order = [wanted]
    for n in range(1, N_DIRECTIONS // 2 + 1):
        order += [(wanted + prefer * n) % N_DIRECTIONS, (wanted - prefer * n) % N_DIRECTIONS]
    for k in order:
        if free[k]:
            return k
    best = max(room[k] for k in order)
    return next(k for k in order if room[k] == best)


class Reflexes:
    """The subsumption reflexes with their boundary-tracking memory.

    Call :meth:`reset` at each trial start and :meth:`propose` once per situation. The memory
    assumes the proposal is what the robot does; when something else acts (the learner),
    tell it with :meth:`note_action` so the heading estimate stays right.
    """

    def __init__(self, config: ReflexConfig = ReflexConfig(), situation_config: SituationConfig = SituationConfig()):
        self.config = config
        self.situation_config = situation_config
        self.reset()

    def reset(self) -> None:
        """Forget the boundary and the heading (trial start)."""
        self.memory = BoundaryMemory()
        self._last_action_deg: float | None = None
        self._last_goal_distance_m: float | None = None

    def note_action(self, action_deg: float) -> None:
        """Record the action actually taken after the last proposal (relative to that situation's goal)."""
        self._last_action_deg = float(action_deg)

    def heading_deg(self, goal_distance_m: float) -> float | None:
        """Estimated direction of the last move, relative to the *current* goal direction.

        The goal bearing turns as the robot moves: after a step s at α from a goal d away,
        the goal lies at β = atan2(−s sin α, d − s cos α) from the old goal direction, so the
        last move points at α − β from the new one. None before the first move.
        """
        if self._last_action_deg is None or self._last_goal_distance_m is None:
            return None
        a = math.radians(self._last_action_deg)
        s = self.config.step_m
        d = self._last_goal_distance_m
        beta = math.atan2(-s * math.sin(a), d - s * math.cos(a))
        return float(wrap_deg(math.degrees(a - beta)))

    def propose(self, x: np.ndarray, goal_distance_m: float) -> ReflexProposal:
        """The reflexes' action for situation ``x`` (the 40-vector) at ``goal_distance_m`` (odometric)."""
        cfg = self.config
        d = float(goal_distance_m)
        if not math.isfinite(d):
            raise ValueError(f"goal distance must be finite, got {goal_distance_m!r}")
        ir_m, sonar_m = ranges_m(x, self.situation_config)
        points = obstacle_points(ir_m, sonar_m, self.situation_config, cfg.robot_radius_m)
        free, room = free_directions(points, cfg)
        heading = self.heading_deg(d)
        mem = self.memory

        # Bug leave rule: the goal direction is free and we are closer than at the hit point.
        if mem.tracking and free[0] and d < mem.start_distance_m - cfg.leave_margin_m:
            mem.tracking = False
        if not mem.tracking and not free[0]:
            # The hit point: avoid collision takes the free direction nearest the goal, and
            # that choice fixes, once, the side boundary tracking will keep the obstacle on.
            mem.tracking = True
            mem.side = self._choose_side(free, x)
            mem.start_distance_m = d
            mem.steps = 1
            chosen, behaviour = closest_free(free, room, 0, -mem.side), AVOID_COLLISION
        elif not mem.tracking:
            chosen, behaviour = 0, MOVE_TO_GOAL
        else:
            chosen, behaviour = self._sweep(free, 0.0 if heading is None else heading), TRACK_BOUNDARY
            mem.steps += 1
            if not free[chosen]:  # boxed in: nothing free anywhere
                chosen, behaviour = closest_free(free, room, chosen, -mem.side), AVOID_COLLISION
        action = float(DIRECTIONS_DEG[chosen])
        self._last_action_deg = action
        self._last_goal_distance_m = d
        return ReflexProposal(action_deg=action, behaviour=behaviour)

    def _choose_side(self, free: np.ndarray, x: np.ndarray) -> int:
        """The side nearer the goal direction: go round by the free direction closest to 0°."""
        for n in range(1, N_DIRECTIONS // 2):
            left, right = bool(free[n]), bool(free[-n])
            if left != right:
                return RIGHT if left else LEFT  # turning left keeps the obstacle on the right
            if left and right:
                break
        # A tie: go round by the half with more room (sum of both rings' readings), then left.
        xs = np.asarray(x, dtype=np.float64)
        left_room = xs[1:8].sum() + xs[17:24].sum()
        right_room = xs[9:16].sum() + xs[25:32].sum()
        return LEFT if right_room > left_room else RIGHT

    def _sweep(self, free: np.ndarray, heading: float) -> int:
        """Wall-following sweep: from ``sweep_start_deg`` towards the boundary, turn away from it
        in 22.5° steps and take the first free direction (hugging the boundary through convex
        and concave corners alike). Returns a direction index; the heading if none is free.
        """
        w = self.memory.side
        first = direction_index(heading + w * self.config.sweep_start_deg)
        for n in range(N_DIRECTIONS):
            k = (first - w * n) % N_DIRECTIONS
            if free[k]:
                return k
        return direction_index(heading)
