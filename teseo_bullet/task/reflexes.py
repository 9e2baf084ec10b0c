"""The three basic reflexes, in a subsumption architecture (SPEC §6).

In priority order: **avoid collision**, **move to goal**, **track object boundary**
(after Matarić 1992). Each returns one of the 16 sensor directions, a multiple of 22.5°
relative to the goal direction, in [−180°, 180°). They are pure functions of the 40-vector
and the odometric goal distance, plus the small memory that boundary tracking needs to be
free of traps (the leave rule of Lumelsky and Stepanov's Bug algorithms):

* *move to goal* takes the goal direction (0°) when no boundary is being tracked and the
  goal lane is free.
* *avoid collision* subsumes it. When the goal lane is free but passes close to something it
  sidesteps to the nearest roomy direction within 45°. When the goal lane is blocked — the
  Bug *hit point* — it takes the free direction nearest the goal, and the side of that turn
  fixes, once, the side on which tracking keeps the obstacle (the side nearer the goal
  direction). With nothing free at all it takes the direction with the most room.
* *track object boundary* then hugs the obstacle: from the estimated heading it tries the
  direction 90° towards the boundary and turns away 22.5° at a time, taking the first free
  one; round convex corners (even a 5 cm door frame) and out of concave pockets alike. It
  lets go when the robot is closer to the goal than at the hit point and the goal lane is
  free; closer but blocked is a new hit point. Having gone round a closed boundary (an
  island), it leaves where that boundary came nearest the goal (Bug1). It also lets go, not
  much farther than the hit point, when the goal lane is open far ahead (clear-view leave,
  ours).

Last, a *corner shield* (ours) checks the chosen direction: where one beam sees an obstacle
near and its neighbour sees nothing, the obstacle's edge lies unseen between them, and a
direction whose lane holds such an inferred edge point is turned to the nearest one that
does not (:func:`edge_points`). After three stopped moves in a row, avoid collision *backs out*
the way the robot came, or takes a direction not yet refused in that run.

A direction's *lane* is the rectangle the disc sweeps in one step along it, lengthened by a
front margin (so the emergency routine stays quiet after the move) and widened by a side
margin; it is *free* when no sensed obstacle point lies in it, and *roomy* when none lies in
it with a wider margin that keeps the side readings above the safety distance. The points
come from both rings: the sonar sees far but is specular (it misses surfaces met at grazing
incidence, such as a thin door frame); the infrared sees only 0.6 m, with a narrow beam, but
sees those. ``docs/env.md`` gives the design and every parameter.

The memory's heading is the last action taken, corrected for the turn of the goal bearing
during that step. It assumes the proposal was done; when something else acted (the learner)
or the move was stopped, :meth:`Reflexes.note_action` tells it.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from teseo_bullet.angles import DIRECTION_STEP_DEG, DIRECTIONS_DEG, N_DIRECTIONS, direction_index, wrap_deg
from teseo_bullet.errors import ConfigError
from teseo_bullet.nomad import ROBOT_RADIUS_M
from teseo_bullet.task.situation import N_IR, SituationConfig, ranges_m

AVOID_COLLISION = "avoid_collision"
MOVE_TO_GOAL = "move_to_goal"
TRACK_BOUNDARY = "track_boundary"
BEHAVIOURS = (AVOID_COLLISION, MOVE_TO_GOAL, TRACK_BOUNDARY)  # priority order (paper)

LEFT = 1  # the tracked obstacle is kept on the robot's left (the robot goes round it counter-clockwise)
RIGHT = -1  # kept on the right (the robot goes round it clockwise)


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
        comfort_margin_m: side margin of a *roomy* direction, m: wide enough that the side
            readings stay above the safety distance, so passing gives no −3 (ours: 0.16 m).
            Behaviours prefer a roomy direction to a merely free one when it is nearly as good.
        sweep_start_deg: boundary tracking first tries the direction this far from the
            heading towards the boundary, then turns away in 22.5° steps (ours: 90°).
        lost_turn_deg: the sweep's start instead, when no obstacle within ``track_range_m``
            lies on the tracked side: bend towards the lost boundary rather than spin (ours: 22.5°).
        track_range_m: an obstacle this near (m from the surface) on the tracked side is the
            boundary being hugged (ours: 0.5 m).
        leave_margin_m: the robot leaves a boundary only when closer to the goal than where
            tracking began by at least this much, m, so odometry noise cannot cause
            chattering (ours: 0.05 m).
        loop_radius_m: boundary tracking has gone round a closed boundary (an island such as
            a table) when the dead-reckoned position comes back within this of one it held
            at least ``loop_min_steps`` decisions earlier (ours: 0.2 m); it then leaves at the
            point of that loop nearest the goal, as Bug1 does (ours).
        loop_min_steps: see ``loop_radius_m`` (ours: 12).
        loop_course_deg: *same-course loop* (ours): a return counts as a loop only when the
            robot's course (its last move, in the dead-reckoned frame) differs by less than this
            from its course when it held the earlier position (ours: 90°). Going round a closed
            boundary passes the same place the same way; turning back at the end of a dead-end
            strip and retracing it passes the same places the opposite way, which is no loop
            (180 counts any return, the rule before 2026-12-18).
        edge_near_m: the corner shield's reach (ours: 0.6 m, the IR range; 0 turns it off).
            Where a beam sees an obstacle nearer than this and a neighbouring beam sees
            nothing, or something at least ``edge_gap_m`` farther, the obstacle's edge lies
            between the two beams, unseen; an *edge point* is placed there, at the near
            range, ``edge_fraction`` of the way (22.5°) towards the neighbour. The chosen
            move's lane, without margins, must be clear of the sensed and the edge points;
            if it is not, avoid collision turns to the nearest lane that is (see
            :func:`edge_points` and docs/env.md, "Corner shield").
        edge_gap_m: see ``edge_near_m`` (ours: 0.15 m).
        edge_fraction: see ``edge_near_m``; in (0, 1] (ours: 0.5, halfway, as the edge is
            equally likely anywhere between the beams).
        felt_memory_steps: felt obstacles (ours): where a move was stopped, or a bumper was
            pressed, there is an obstacle the range sensors may not show (a stool below the
            turret, a gap narrower than the emergency routine allows, a post between the
            beams); the reflexes remember a point there, dead-reckoned, for this many
            decisions and treat it as a sensed one (0 turns the memory off; ours: 30).
        felt_stop_range_m: a stopped move's point lies this far beyond the base along the
            move's direction, m (ours: 0.15 m, the emergency routine's safety distance).
        felt_contact_range_m: a pressed bumper arc's point lies this far beyond the base in
            the arc's direction, m (ours: 0.02 m).
        back_out_after: *back out* (ours): after this many stopped moves in a row, take the
            direction opposite the last move that was not stopped (the way in); if that is
            stopped too, the direction nearest the heading whose lane without margins holds no
            sensed or felt point and in which no move of the run was stopped (ours: 3; 0 turns
            it off). Wedged in a gap the emergency routine refuses, felt contact points leave
            no lane free, and the most-room choice returned to refused moves 24 times in a row
            (``gen:68``, start 3).
        clear_leave_m: *clear-view leave* (ours): boundary tracking also lets go when the goal
            lane, widened by ``comfort_margin_m``, holds no sensed or felt point for this far
            beyond the base (or up to the goal, if nearer) and the robot is less than half of
            it farther from the goal than at the hit point (0 turns it off; ours: 4 m). The Bug
            rule alone lets go only closer than the hit point: a robot tracking its way out of a
            dead end whose hit point lies nearer the goal than the way out (``office``'s strip
            and door) follows the next wall away from the goal until it is that near again.
            After a clear-view leave the next hit point is at least half this closer than the
            one before, so the rule cannot cycle; should it not be (a view the sensors got
            wrong), the rule is off for the rest of the trial.
    """

    robot_radius_m: float = ROBOT_RADIUS_M
    step_m: float = 0.25
    front_margin_m: float = 0.2
    side_margin_m: float = 0.04
    comfort_margin_m: float = 0.16
    sweep_start_deg: float = 90.0
    lost_turn_deg: float = 22.5
    track_range_m: float = 0.5
    leave_margin_m: float = 0.05
    loop_radius_m: float = 0.2
    loop_min_steps: int = 12
    loop_course_deg: float = 90.0
    edge_near_m: float = 0.6
    edge_gap_m: float = 0.15
    edge_fraction: float = 0.5
    felt_memory_steps: int = 30
    felt_stop_range_m: float = 0.15
    felt_contact_range_m: float = 0.02
    back_out_after: int = 3
    clear_leave_m: float = 4.0

    def __post_init__(self) -> None:
        for name in self.__dataclass_fields__:
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
                raise ConfigError(f"ReflexConfig.{name} must be a finite number >= 0, got {value!r}")
        if not isinstance(self.loop_min_steps, int) or self.loop_min_steps < 2:
            raise ConfigError(f"ReflexConfig.loop_min_steps must be an integer >= 2, got {self.loop_min_steps!r}")
        for name in ("felt_memory_steps", "back_out_after"):
            value = getattr(self, name)
            if not isinstance(value, int) or isinstance(value, bool):
                raise ConfigError(f"ReflexConfig.{name} must be an integer >= 0, got {value!r}")
        for name in ("robot_radius_m", "step_m"):
            if getattr(self, name) <= 0:
                raise ConfigError(f"ReflexConfig.{name} must be > 0, got {getattr(self, name)!r}")
        if self.loop_course_deg > 180:
            raise ConfigError(f"ReflexConfig.loop_course_deg must be <= 180, got {self.loop_course_deg!r}")
        if self.sweep_start_deg > 180:
            raise ConfigError(f"ReflexConfig.sweep_start_deg must be <= 180, got {self.sweep_start_deg!r}")
        if not 0 < self.edge_fraction <= 1:
            raise ConfigError(f"ReflexConfig.edge_fraction must be in (0, 1], got {self.edge_fraction!r}")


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
        looped: the boundary has been gone round once; leave at its point nearest the goal.
        path: dead-reckoned positions (goal frame, m) held while tracking, for loop detection.
        courses: the course (rad, same frame; nan when unknown) of the move that arrived at
            each position of ``path``.
        leave_point: once ``looped``, the loop's position nearest the goal (same frame).
    """

    tracking: bool = False
    side: int = RIGHT
    start_distance_m: float = math.inf
    steps: int = 0
    looped: bool = False
    path: list[tuple[float, float]] = field(default_factory=list)
    courses: list[float] = field(default_factory=list)
    leave_point: tuple[float, float] | None = None


def _hits(ir_m: np.ndarray, sonar_m: np.ndarray, sit: SituationConfig) -> tuple[np.ndarray, np.ndarray]:
    """(ir_hit, sonar_hit): which readings see something (a reading at its maximum range is no hit)."""
    return ir_m < sit.ir_max_range_m * (1 - 1e-6), sonar_m < sit.sonar_max_range_m * (1 - 1e-6)


def obstacle_points(ir_m: np.ndarray, sonar_m: np.ndarray, sit: SituationConfig, radius_m: float) -> np.ndarray:
    """(M, 2) positions, in the goal-aligned robot frame (m from the robot's centre), of the hits.

    Both rings share the 16 directions; a reading at (or beyond) its maximum range is no hit.
    A sonar echo comes from anywhere in its ≈ 25° cone but is placed on the axis, which can
    put a wall that is beside the robot into a lane ahead of it. So a sonar echo nearer than
    the IR range is dropped when the IR on its axis or on either neighbouring axis sees an
    obstacle: those narrow beams place it better. An echo no IR explains (something between
    the IR beams) is kept.
    """
    angles = np.deg2rad(np.arange(N_IR) * DIRECTION_STEP_DEG)
    ir_hit, sonar_hit = _hits(ir_m, sonar_m, sit)
    explained = ir_hit | np.roll(ir_hit, 1) | np.roll(ir_hit, -1)
    sonar_hit &= ~((sonar_m < sit.ir_max_range_m) & explained)
    ranges = np.concatenate([ir_m, sonar_m])
    hit = np.concatenate([ir_hit, sonar_hit])
    a = np.concatenate([angles, angles])[hit]
    r = radius_m + ranges[hit]
    return np.stack([r * np.cos(a), r * np.sin(a)], axis=1)


def edge_points(ir_m: np.ndarray, sonar_m: np.ndarray, sit: SituationConfig, cfg: ReflexConfig) -> np.ndarray:
    """(E, 2) inferred corner positions, in the frame of :func:`obstacle_points` (ours).

    A direction whose nearer reading (infrared or sonar) is below ``cfg.edge_near_m``, next to a
    direction whose nearer reading is at least ``cfg.edge_gap_m`` farther (or nothing), has the
    obstacle's edge on that side, somewhere before the neighbour: a thin post seen by one beam
    only. One point per such pair, at the near range from the surface, ``cfg.edge_fraction`` ·
    22.5° from the near direction towards the far one.
    """
    if cfg.edge_near_m <= 0:
        return np.zeros((0, 2))
    ir_hit, sonar_hit = _hits(ir_m, sonar_m, sit)
    near = np.minimum(np.where(ir_hit, ir_m, np.inf), np.where(sonar_hit, sonar_m, np.inf))
    out = []
    for side in (1, -1):                       # the neighbour counter-clockwise, then clockwise
        other = np.roll(near, -side)           # other[k] = near[k + side]
        k = np.flatnonzero((near < cfg.edge_near_m) & (other >= near + cfg.edge_gap_m))
        a = np.deg2rad((k + side * cfg.edge_fraction) * DIRECTION_STEP_DEG)
        r = cfg.robot_radius_m + near[k]
        out.append(np.stack([r * np.cos(a), r * np.sin(a)], axis=1))
    return np.concatenate(out, axis=0)


_UNIT = np.stack([np.cos(np.deg2rad(DIRECTIONS_DEG)), np.sin(np.deg2rad(DIRECTIONS_DEG))], axis=1)  # (16, 2)


def lane_geometry(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(along, across), each (M, 16): every point's coordinates along and across every direction."""
    along = points @ _UNIT.T
    across = np.abs(points[:, :1] * _UNIT[None, :, 1] - points[:, 1:2] * _UNIT[None, :, 0])
    return along, across


def free_directions(
    points: np.ndarray, cfg: ReflexConfig, side_margin_m: float | None = None,
    geometry: tuple[np.ndarray, np.ndarray] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Which of the 16 directions are free for one step, and the room along each (m, centre to point).

    Returns ``(free, room)``: ``free[k]`` is True when no point lies in the rectangle swept by
    the disc along direction k (length step + front margin beyond the radius, half-width
    radius + side margin, ``cfg.side_margin_m`` unless ``side_margin_m`` is given);
    ``room[k]`` is the distance along k to the nearest point inside the rectangle's width
    (inf when none), used when no direction is free. ``geometry`` may pass
    :func:`lane_geometry` of the points, computed once for several margins.
    """
    if len(points) == 0:
        return np.ones(N_DIRECTIONS, dtype=bool), np.full(N_DIRECTIONS, np.inf)
    along, across = lane_geometry(points) if geometry is None else geometry
    margin = cfg.side_margin_m if side_margin_m is None else side_margin_m
    in_lane = (across < cfg.robot_radius_m + margin) & (along > 0)
    reach = cfg.robot_radius_m + cfg.step_m + cfg.front_margin_m
    free = ~np.any(in_lane & (along < reach), axis=0)
    room = np.where(in_lane, along, np.inf).min(axis=0)
    return free, room


def closest_order(wanted: int, prefer: int) -> list[int]:
    """All 16 direction indices by angular distance from ``wanted``; ties to the ``prefer`` side first."""
    order = [wanted]
    for n in range(1, N_DIRECTIONS // 2):
        order += [(wanted + prefer * n) % N_DIRECTIONS, (wanted - prefer * n) % N_DIRECTIONS]
    return order + [(wanted + N_DIRECTIONS // 2) % N_DIRECTIONS]


def first_free(order: list[int], free: np.ndarray, roomy: np.ndarray, slack: int) -> int | None:
    """The first free direction in ``order``, or a roomy one at most ``slack`` places later.

    Roomy directions keep the side readings above the safety distance (no −3 for passing too
    close); a merely free one is taken when no roomy one is nearly as good (a door). None when
    nothing in ``order`` is free.
    """
    i = next((i for i, k in enumerate(order) if free[k]), None)
    if i is None:
        return None
    return next((k for k in order[i : i + slack + 1] if roomy[k]), order[i])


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

    def __init__(
        self, config: ReflexConfig = ReflexConfig(), situation_config: SituationConfig = SituationConfig()
    ) -> None:
        self.config = config
        self.situation_config = situation_config
        self._tight = dataclasses.replace(config, front_margin_m=0.0, side_margin_m=0.0)  # the shield's lanes
        self.reset()

    def reset(self) -> None:
        """Forget the boundary, the heading and the felt obstacles (trial start)."""
        self.memory = BoundaryMemory()
        self._last_action_deg: float | None = None
        self._last_goal_distance_m: float | None = None
        self._stopped = False
        self._moved_m: float | None = None
        self._refusals = 0  # consecutive stopped moves
        self._way_in: float | None = None  # course (goal-centred frame, rad) of the last move not stopped
        self._backing_out = False
        self._refused: list[float] = []  # courses (goal-centred frame, rad) of the stopped moves of this run
        self._contacts_deg: tuple[float, ...] = ()
        self._bearing = 0.0  # dead-reckoned bearing of the robot seen from the goal, rad, arbitrary origin
        self._decisions = 0
        self._felt: list[tuple[float, float, int]] = []  # goal-centred x, y (m) and the decision that felt it
        self._view_ok = True  # the clear-view leave is allowed (until one fails, this trial)
        self._view_hit_m: float | None = None  # the hit distance of a boundary left by a clear view
        self.felt = np.zeros((0, 2))  # the felt obstacles at the last proposal, in its robot frame (m)

    def note_action(self, action_deg: float, stopped: bool = False, contacts_deg: tuple[float, ...] = (),
                    moved_m: float | None = None) -> None:
        """Record the action actually taken after the last proposal (relative to that situation's goal).

        ``stopped``: the move was cut short (a bumper or the emergency routine): the next
        proposal treats that direction and its two neighbours as blocked, since the obstacle
        that stopped it may sit between the sensor beams, and remembers a felt obstacle
        there. ``contacts_deg``: the directions of the bumper arcs pressed during the move,
        relative to the goal direction *after* it; each is remembered as a felt obstacle.
        ``moved_m``: the odometric distance the move covered (default: a whole step, or
        none when stopped), for dead reckoning.
        """
        self._last_action_deg = float(action_deg)
        self._stopped = bool(stopped)
        self._contacts_deg = tuple(float(a) for a in contacts_deg)
        self._moved_m = None if moved_m is None else float(moved_m)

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
        heading = self.heading_deg(d)
        here = self._dead_reckon(d)
        felt = self.felt = self._felt_points(here, heading)
        points = obstacle_points(ir_m, sonar_m, self.situation_config, cfg.robot_radius_m)
        if len(felt):
            points = np.concatenate([points, felt], axis=0)
        geometry = lane_geometry(points) if len(points) else None
        free, room = free_directions(points, cfg, geometry=geometry)
        roomy, _ = free_directions(points, cfg, cfg.comfort_margin_m, geometry)
        mem = self.memory
        if heading is not None and self._stopped:
            k = direction_index(heading)
            blocked = [(k - 1) % N_DIRECTIONS, k, (k + 1) % N_DIRECTIONS]
            free[blocked] = roomy[blocked] = False
            room[k] = min(room[k], cfg.robot_radius_m)

        course = math.nan if heading is None else self._bearing + math.pi + math.radians(heading)
        if heading is not None:
            if self._stopped:
                self._refusals += 1
                self._refused.append(course)
            else:
                self._refusals = 0
                self._refused = []
                self._backing_out = False
                self._way_in = course
        if mem.tracking:
            if not mem.looped:
                n_earlier = max(0, len(mem.path) - cfg.loop_min_steps)
                earlier = np.asarray(mem.path[:n_earlier]).reshape(-1, 2)
                near = np.hypot(earlier[:, 0] - here[0], earlier[:, 1] - here[1]) < cfg.loop_radius_m
                if cfg.loop_course_deg < 180.0:
                    # Same-course loop (ours): only a return on the course held there before
                    # closes a loop; a dead-end strip retraced backwards does not.
                    held = np.full(n_earlier, np.nan)  # a hand-built memory may lack courses
                    known = np.asarray(mem.courses[:n_earlier], dtype=float)
                    held[: len(known)] = known
                    turn = np.abs(wrap_deg(np.degrees(course - held)))
                    near &= turn < cfg.loop_course_deg  # nan (course unknown) never matches
                back = np.flatnonzero(near)
                if back.size:
                    # Gone round a closed boundary without getting closer than the hit point:
                    # leave where this boundary comes nearest the goal (Bug1). The loop is the
                    # path since the position it came back to; positions are goal-centred, so
                    # their norms are goal distances. (Nearer points held before the loop, e.g.
                    # before the learner carried the robot away, are not on this boundary.)
                    mem.looped = True
                    loop = np.asarray(mem.path[int(back[0]):] + [here])
                    dist = np.hypot(loop[:, 0], loop[:, 1])
                    mem.start_distance_m = float(dist.min()) + 2.0 * cfg.leave_margin_m
                    mem.leave_point = (float(loop[int(np.argmin(dist)), 0]), float(loop[int(np.argmin(dist)), 1]))
            mem.path.append(here)
            mem.courses.append(course)
        # Bug leave rule: closer to the goal than at the hit point, and the goal direction free.
        # Closer but blocked is a new hit point (ours): tracking restarts there, choosing its
        # side afresh; hit distances still fall strictly, so this cannot cycle.
        # Leave point (ours): after a loop, being back within loop_radius_m of the loop's point
        # nearest the goal counts as closer too. Positions come a step (0.25 m) apart, so a
        # later lap may pass that point without sampling a goal distance as small as the lap
        # that found it.
        at_leave_point = mem.looped and mem.leave_point is not None and \
            math.dist(mem.leave_point, here) < cfg.loop_radius_m
        if mem.tracking and (d < mem.start_distance_m - cfg.leave_margin_m or at_leave_point):
            mem.tracking = False
        elif mem.tracking and self._clear_view(points, geometry, free, d):
            # Clear-view leave (ours): the goal lane is open far ahead and the robot has not
            # strayed far from the hit point's distance.
            self._view_hit_m = mem.start_distance_m
            mem.tracking = False
        chosen: int | None
        if not mem.tracking and not free[0]:
            # The hit point: avoid collision takes the free direction nearest the goal, and
            # that choice fixes, once, the side boundary tracking will keep the obstacle on.
            if self._view_hit_m is not None:
                # The first hit after a clear-view leave must be half the view closer than the
                # hit before it; if not, the view was wrong and the Bug rule alone goes on.
                if d > self._view_hit_m - 0.5 * cfg.clear_leave_m:
                    self._view_ok = False
                self._view_hit_m = None
            self.memory = mem = BoundaryMemory(tracking=True, side=self._choose_side(free, x),
                                               start_distance_m=d, steps=1, path=[here], courses=[course])
            chosen = first_free(closest_order(0, -mem.side), free, roomy, slack=2)
            behaviour = AVOID_COLLISION
            if chosen is not None and chosen != N_DIRECTIONS // 2:
                # A roomy direction may win on the other side of a tie: the side is the turn's.
                mem.side = RIGHT if chosen < N_DIRECTIONS // 2 else LEFT
        elif not mem.tracking:
            chosen, behaviour = 0, MOVE_TO_GOAL
            if not roomy[0]:
                # Passable but close to something: avoid collision sidesteps to the nearest
                # roomy direction within 45° of the goal, if there is one.
                near = next((k for k in closest_order(0, LEFT)[:5] if roomy[k]), None)
                if near is not None:
                    chosen, behaviour = near, AVOID_COLLISION
        else:
            w = mem.side
            h = 0.0 if heading is None else heading
            # Hug the boundary while it is near on its side; with nothing near there (a lost
            # boundary), turning 90° a step would spin on the spot, so only bend towards it.
            start = cfg.sweep_start_deg if self._boundary_near(ir_m, sonar_m, felt, h) else cfg.lost_turn_deg
            first = direction_index(h + w * start)
            sweep = [(first - w * n) % N_DIRECTIONS for n in range(N_DIRECTIONS)]
            chosen = first_free(sweep, free, roomy, slack=1)
            behaviour = TRACK_BOUNDARY
            mem.steps += 1
        if chosen is None:  # boxed in: nothing free anywhere; take the most room
            wanted = 0 if heading is None else direction_index(heading)
            chosen, behaviour = closest_free(free, room, wanted, -mem.side), AVOID_COLLISION
        shielded = self._shield(chosen, points, geometry, ir_m, sonar_m, free)
        if shielded != chosen:
            chosen, behaviour = shielded, AVOID_COLLISION
        back = self._back_out(points, geometry, heading)
        if back is not None:
            chosen, behaviour = back, AVOID_COLLISION
        action = float(DIRECTIONS_DEG[chosen])
        self._last_action_deg = action
        self._last_goal_distance_m = d
        self._stopped = False
        return ReflexProposal(action_deg=action, behaviour=behaviour)

    def _clear_view(self, points: np.ndarray, geometry: tuple[np.ndarray, np.ndarray] | None,
                    free: np.ndarray, goal_distance_m: float) -> bool:
        """The clear-view leave's test (``ReflexConfig.clear_leave_m``): the goal lane, with the
        comfort margin, holds no sensed or felt point within the view's reach (or the goal's,
        if nearer), and the robot is less than half the view farther from the goal than at the
        hit point."""
        cfg = self.config
        if cfg.clear_leave_m <= 0 or not self._view_ok or not free[0]:
            return False
        if goal_distance_m >= self.memory.start_distance_m + 0.5 * cfg.clear_leave_m:
            return False
        if geometry is None:
            return True
        along, across = geometry[0][:, 0], geometry[1][:, 0]
        reach = cfg.robot_radius_m + min(cfg.clear_leave_m, goal_distance_m)
        in_lane = (across < cfg.robot_radius_m + cfg.comfort_margin_m) & (along > 0) & (along < reach)
        return not bool(np.any(in_lane))

    def _back_out(self, points: np.ndarray, geometry: tuple[np.ndarray, np.ndarray] | None,
                  heading: float | None) -> int | None:
        """Back out (``ReflexConfig.back_out_after``, ours), or None when it does not apply.

        After that many stopped moves in a row: the direction opposite the last move that was
        not stopped (the way in, swept a moment ago), once per run of stops. When that is
        stopped too (or there is no way in): the direction nearest the heading whose lane
        *without margins* holds no sensed or felt point and in which no move of this run was
        stopped; felt contact points (0.25 m from the centre) block every lane within 90° of
        them with the margins, so, pressed between a low crate and a wall, nothing is free and
        the most-room choice keeps returning to directions the emergency routine refuses.
        """
        n = self.config.back_out_after
        if n <= 0 or self._refusals < n:
            return None
        toward_goal = self._bearing + math.pi
        if not self._backing_out and self._way_in is not None:
            self._backing_out = True
            return direction_index(math.degrees(self._way_in + math.pi - toward_goal))
        clear, _ = free_directions(points, self._tight, geometry=geometry)
        for c in self._refused:
            if math.isfinite(c):
                clear[direction_index(math.degrees(c - toward_goal))] = False
        if not clear.any():
            return None
        wanted = 0 if heading is None else direction_index(heading)
        return next(k for k in closest_order(wanted, -self.memory.side) if clear[k])

    def _shield(self, chosen: int, points: np.ndarray, geometry: tuple[np.ndarray, np.ndarray] | None,
                ir_m: np.ndarray, sonar_m: np.ndarray, free: np.ndarray) -> int:
        """The corner shield (``ReflexConfig.edge_near_m``): ``chosen``, or, when its lane without
        margins holds a sensed or an inferred edge point, the nearest direction whose lane is
        clear of both and that is also ``free`` (the reflexes' own lanes, with their margins);
        ties turn away from the nearest point in ``chosen``'s lane. Unchanged when none is."""
        edges = edge_points(ir_m, sonar_m, self.situation_config, self.config)
        if not len(edges):
            return chosen
        # The sensed points' lane geometry is the one propose computed; only the edges' is new.
        everything = np.concatenate([points, edges], axis=0) if len(points) else edges
        along, across = lane_geometry(edges)
        if geometry is not None:
            along, across = np.concatenate([geometry[0], along]), np.concatenate([geometry[1], across])
        clear, room = free_directions(everything, self._tight, geometry=(along, across))
        if clear[chosen]:
            return chosen
        clear &= free
        if not clear.any():
            return chosen
        blocking = np.flatnonzero((across[:, chosen] < self._tight.robot_radius_m) & (along[:, chosen] > 0))
        nearest = everything[blocking[np.argmin(along[blocking, chosen])]]
        u = _UNIT[chosen]
        on_left = u[0] * nearest[1] - u[1] * nearest[0] > 0
        return closest_free(clear, room, chosen, RIGHT if on_left else LEFT)

    def _dead_reckon(self, d: float) -> tuple[float, float]:
        """The robot's position in a goal-centred frame, from the goal distance and the last action.

        The last action moved the robot (nominally one step) at α from the goal direction
        θ + π; the new bearing is that of the new position, and its radius the measured d.
        """
        if self._last_action_deg is not None and self._last_goal_distance_m is not None:
            d0 = self._last_goal_distance_m
            a = self._bearing + math.pi + math.radians(self._last_action_deg)
            s = self._moved_m if self._moved_m is not None else 0.0 if self._stopped else self.config.step_m
            self._bearing = math.atan2(d0 * math.sin(self._bearing) + s * math.sin(a),
                                       d0 * math.cos(self._bearing) + s * math.cos(a))
        return (d * math.cos(self._bearing), d * math.sin(self._bearing))

    def _boundary_near(self, ir_m: np.ndarray, sonar_m: np.ndarray, felt: np.ndarray, heading: float) -> bool:
        """Whether a sensed or felt obstacle within ``track_range_m`` lies on the tracked side of the heading."""
        near = (ir_m < self.situation_config.ir_max_range_m * (1 - 1e-6)) | (sonar_m < self.config.track_range_m)
        near &= np.minimum(ir_m, sonar_m) < self.config.track_range_m
        angles = np.arange(N_DIRECTIONS) * DIRECTION_STEP_DEG
        if len(felt):
            close = np.hypot(felt[:, 0], felt[:, 1]) < self.config.robot_radius_m + self.config.track_range_m
            angles = np.concatenate([angles, np.degrees(np.arctan2(felt[close, 1], felt[close, 0]))])
            near = np.concatenate([near, np.ones(int(close.sum()), dtype=bool)])
        offset = wrap_deg(angles - heading) * self.memory.side
        return bool(np.any(near & (offset > 0.0) & (offset < 180.0)))

    def _felt_points(self, here: tuple[float, float], heading: float | None) -> np.ndarray:
        """Remember what the last move felt and return every remembered point, (F, 2), in the robot's frame.

        Felt obstacles (``ReflexConfig.felt_memory_steps``, ours) are kept in the same
        goal-centred, dead-reckoned frame as boundary tracking's path, and forgotten
        ``felt_memory_steps`` decisions after they were felt.
        """
        cfg = self.config
        self._decisions += 1
        if cfg.felt_memory_steps <= 0:
            return np.zeros((0, 2))
        toward_goal = self._bearing + math.pi  # the goal direction, in the goal-centred frame
        new = [(a, cfg.robot_radius_m + cfg.felt_contact_range_m) for a in self._contacts_deg]
        if self._stopped and heading is not None:
            new.append((heading, cfg.robot_radius_m + cfg.felt_stop_range_m))
        for a_deg, r in new:
            a = toward_goal + math.radians(a_deg)
            self._felt.append((here[0] + r * math.cos(a), here[1] + r * math.sin(a), self._decisions))
        self._contacts_deg = ()
        self._felt = [p for p in self._felt if self._decisions - p[2] < cfg.felt_memory_steps]
        if not self._felt:
            return np.zeros((0, 2))
        kept = np.asarray([(p[0], p[1]) for p in self._felt]) - np.asarray(here)
        c, s = math.cos(toward_goal), math.sin(toward_goal)
        return np.stack([c * kept[:, 0] + s * kept[:, 1], -s * kept[:, 0] + c * kept[:, 1]], axis=1)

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
