"""A synthetic navigation task in pure numpy: a fast smoke-test world for the learner.

A disc robot moves in 0.25 m steps among axis-aligned rectangular obstacles in 2-D. Its 16
IR-like and 16 sonar-like readings are analytic ray casts in the 16 goal-relative directions
(index 0 towards the goal, then counter-clockwise), coded into the same 40-vector as the real
task (``teseo_bullet.task.situation``); z and b̂ are the task's own (SPEC §5, §7). Simple
subsumption reflexes — avoid collision, move to goal, track boundary with a Bug-style memory
(SPEC §6) — take one of the 16 directions. There is no physics and no noise: a move that
would touch an obstacle is stopped (the robot stays put, as after the emergency routine's
retraction) and gets z = −3.

The default world is a room with a cup-shaped obstacle open towards the start: heading
straight for the goal leads into the cup, like the paper's dead end. ``wall_world()`` splits
the room with a wall whose opening is on the side the reflexes do not take, so their first
path is three times the shortest one. ``convex_world()`` has only convex blocks; with
``SyntheticTask(memory=False)`` the reflexes are memoryless (turn left until free), which a
memoryless learner can imitate consistently.

``SyntheticWorld.from_world`` flattens a world file (e.g. the office) into rectangles, and
``SyntheticTask(reflexes="robot")`` drives the robot's own reflexes
(``teseo_bullet.task.reflexes``) instead of the simple ones: together a noise-free,
physics-free stand-in for the PyBullet experiment that runs a 15-trial run in about a second.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from typing import TYPE_CHECKING

from teseo_bullet.angles import DIRECTION_STEP_DEG, N_DIRECTIONS, wrap_deg
from teseo_bullet.learner.controller import Controller
from teseo_bullet.nomad import ROBOT_RADIUS_M
from teseo_bullet.task.reinforcement import ReinforcementConfig, b_estimate, facing_min_range, reinforcement
from teseo_bullet.task.situation import SituationConfig, situation

if TYPE_CHECKING:
    from teseo_bullet.world import World



def _default_boxes() -> tuple[tuple[float, float, float, float], ...]:
    # (xmin, ymin, xmax, ymax), metres: a cup open towards the start (west), plus a block.
    return (
        (4.3, 1.4, 4.6, 4.6),   # the cup's back wall
        (2.8, 4.3, 4.6, 4.6),   # its north arm
        (2.8, 1.4, 4.6, 1.7),   # its south arm
        (6.0, 0.0, 6.4, 1.6),   # a block by the south wall
    )


def convex_world() -> SyntheticWorld:
    """A room with two convex blocks and no concave pocket: memoryless reflexes suffice here."""
    return SyntheticWorld(boxes=((3.0, 1.6, 3.6, 4.6), (5.0, 0.0, 5.4, 2.6)))


def wall_world() -> SyntheticWorld:
    """A room split by a wall from its north side down to y = 2.4 m, open to the south of it.

    The goal lies behind the wall. At the wall the Bug reflexes take the left-hand (north) side
    on a tie, which here is the long way: round the whole west half of the room, 82 steps from
    the start. The way through the opening is 26 steps (a breadth-first search over the task's
    own moves), so the learner has the room to cut steps that the cup world does not give it.
    """
    return SyntheticWorld(boxes=((4.0, 2.4, 4.3, 6.0),))


@dataclass(frozen=True)
class SyntheticWorld:
    """Geometry of the synthetic task (metres). The bounds are walls."""

    bounds: tuple[float, float, float, float] = (0.0, 0.0, 8.0, 6.0)
    boxes: tuple[tuple[float, float, float, float], ...] = field(default_factory=_default_boxes)
    start: tuple[float, float] = (1.0, 3.0)
    goal: tuple[float, float] = (7.2, 3.0)
    robot_radius: float = 0.2
    step_m: float = 0.25          # paper: one decision moves 0.25 m
    goal_radius: float = 0.25     # SPEC §1
    ir_max_m: float = 0.6         # paper: IR sees 0–0.6 m
    sonar_max_m: float = 6.5      # paper: Polaroid 6500

    @classmethod
    def from_world(cls, world: World, *, start_offset: tuple[float, float] = (0.0, 0.0),
                   robot_radius: float = ROBOT_RADIUS_M) -> SyntheticWorld:
        """The world file's layout as rectangles: each obstacle becomes its axis-aligned bounding
        box (exact for the unrotated boxes of the built-in worlds; a cylinder becomes the square
        around it, a rotated box the rectangle around it). Bounds, start (moved by
        ``start_offset``, m), goal and goal radius are the world's; the robot radius is the
        Nomad's 0.23 m unless given."""
        boxes = []
        for ob in world.obstacles:
            cx, cy = ob.center
            if ob.shape == "cylinder":
                hx = hy = ob.size[0] / 2.0
            else:
                c, s_ = abs(math.cos(ob.yaw)), abs(math.sin(ob.yaw))
                hx = (ob.size[0] * c + ob.size[1] * s_) / 2.0
                hy = (ob.size[0] * s_ + ob.size[1] * c) / 2.0
            boxes.append((cx - hx, cy - hy, cx + hx, cy + hy))
        return cls(bounds=tuple(float(v) for v in world.bounds), boxes=tuple(boxes),
                   start=(world.start[0] + start_offset[0], world.start[1] + start_offset[1]),
                   goal=(float(world.goal[0]), float(world.goal[1])), robot_radius=robot_radius,
                   goal_radius=float(world.goal_radius))

    def all_boxes(self) -> np.ndarray:
        """(M, 4) obstacles including the four boundary walls (0.1 m thick, outside the bounds)."""
        x0, y0, x1, y1 = self.bounds
        t = 0.1
        walls = [(x0 - t, y0 - t, x1 + t, y0), (x0 - t, y1, x1 + t, y1 + t),
                 (x0 - t, y0, x0, y1), (x1, y0, x1 + t, y1)]
        return np.array(list(self.boxes) + walls, dtype=np.float64)


def ray_box_distances(origin: np.ndarray, directions: np.ndarray, boxes: np.ndarray) -> np.ndarray:
    """Distance along each unit ray (K, 2) from ``origin`` to the nearest box (M, 4); inf if none.

    Slab method, vectorised over rays × boxes; a ray starting inside a box gets 0.
    """
    o = np.asarray(origin, dtype=np.float64)
    dx = directions[:, 0:1]
    dy = directions[:, 1:2]
    tiny = 1e-12  # a ray parallel to a slab: push the division to ±huge instead of inf/NaN
    dx = np.where(np.abs(dx) < tiny, np.where(dx < 0, -tiny, tiny), dx)
    dy = np.where(np.abs(dy) < tiny, np.where(dy < 0, -tiny, tiny), dy)
    tx1 = (boxes[None, :, 0] - o[0]) / dx
    tx2 = (boxes[None, :, 2] - o[0]) / dx
    ty1 = (boxes[None, :, 1] - o[1]) / dy
    ty2 = (boxes[None, :, 3] - o[1]) / dy
    t_near = np.maximum(np.minimum(tx1, tx2), np.minimum(ty1, ty2))
    t_far = np.minimum(np.maximum(tx1, tx2), np.maximum(ty1, ty2))
    hit = (t_far >= np.maximum(t_near, 0.0))
    t = np.where(hit, np.maximum(t_near, 0.0), np.inf)
    return t.min(axis=1)


@dataclass
class SyntheticState:
    """The robot's state in the synthetic world."""

    position: np.ndarray
    heading: float            # rad, world direction of the last move


class SyntheticTask:
    """The synthetic world with sensing, motion, reinforcement and the reflexes."""

    def __init__(self, world: SyntheticWorld | None = None, *, reflex_margin_m: float = 0.25,
                 avoid_distance_m: float = 0.2, track_range_m: float = 0.6, memory: bool = True,
                 reinforcement_config: ReinforcementConfig | None = None, reflexes: str = "simple") -> None:
        if reflexes not in ("simple", "robot"):
            raise ValueError(f"reflexes must be 'simple' or 'robot', got {reflexes!r}")
        self.world = SyntheticWorld() if world is None else world
        self.reflexes = reflexes  # "simple": the Bug reflexes below; "robot": the robot's own
        self.reflex_margin_m = reflex_margin_m      # clearance the reflexes keep while moving
        self.avoid_distance_m = avoid_distance_m    # closer than this, avoid-collision takes over
        self.track_range_m = track_range_m          # no obstacle this near: the tracked boundary is lost
        self.memory = memory                        # Bug-style memory; False: turn left until free
        self.rcfg = ReinforcementConfig() if reinforcement_config is None else reinforcement_config
        self.scfg = SituationConfig(ir_max_range_m=self.world.ir_max_m, sonar_max_range_m=self.world.sonar_max_m)
        self._boxes = self.world.all_boxes()
        r = self.world.robot_radius
        # Obstacles grown by the robot radius: a centre outside them keeps the disc off the box.
        self._grown = self._boxes + np.array([-r, -r, r, r])
        self._offsets = np.deg2rad(np.arange(N_DIRECTIONS) * DIRECTION_STEP_DEG)
        self.state = SyntheticState(np.array(self.world.start, dtype=np.float64), 0.0)
        self._tracking = False
        self._side = 1
        self._hit_distance = math.inf
        self._robot_reflexes = None
        if reflexes == "robot":
            from teseo_bullet.task.reflexes import ReflexConfig, Reflexes

            self._robot_reflexes = Reflexes(ReflexConfig(robot_radius_m=self.world.robot_radius,
                                                         step_m=self.world.step_m), self.scfg)
        self._x = self.sense()[0]

    # ------------------------------------------------------------------ geometry
    def goal_vector(self) -> tuple[float, float]:
        """(distance, world direction in rad) from the robot to the goal."""
        g = np.asarray(self.world.goal) - self.state.position
        return float(math.hypot(g[0], g[1])), float(math.atan2(g[1], g[0]))

    def _dirs(self) -> np.ndarray:
        _, goal_dir = self.goal_vector()
        angles = goal_dir + self._offsets
        return np.stack([np.cos(angles), np.sin(angles)], axis=1)

    def ranges(self) -> np.ndarray:
        """(16,) distances from the robot's surface to the nearest obstacle in each goal-relative direction."""
        d = ray_box_distances(self.state.position, self._dirs(), self._boxes) - self.world.robot_radius
        return np.maximum(d, 0.0)

    def sense(self) -> tuple[np.ndarray, dict[str, float]]:
        """The 40-vector and what the reinforcement and b̂ need."""
        r = self.ranges()
        ir = np.minimum(r, self.world.ir_max_m)
        sonar = np.minimum(r, self.world.sonar_max_m)
        dist, _ = self.goal_vector()
        x = situation(ir, sonar, dist, self.scfg)
        return x, {"goal_distance": dist, "min_range": float(r.min()), "ranges": r,
                   "b_estimate": b_estimate(dist, float(x[16]), self.rcfg, front_range_m=float(sonar[0]))}

    # ------------------------------------------------------------------ episode
    def reset(self) -> tuple[np.ndarray, dict[str, float]]:
        """Back to the start; the reflexes' memory is cleared."""
        self.state = SyntheticState(np.array(self.world.start, dtype=np.float64), self.goal_vector()[1])
        self._tracking = False
        self._hit_distance = math.inf
        if self._robot_reflexes is not None:
            self._robot_reflexes.reset()
        x, info = self.sense()
        self._x = x
        return x, info

    def reached(self) -> bool:
        return self.goal_vector()[0] <= self.world.goal_radius

    def step(self, action_deg: float) -> tuple[np.ndarray, float, bool, dict[str, float]]:
        """Move 0.25 m towards ``action_deg`` (relative to the goal); return (x, z, reached, info)."""
        _, goal_dir = self.goal_vector()
        heading = goal_dir + math.radians(action_deg)
        u = np.array([[math.cos(heading), math.sin(heading)]])
        free = float(ray_box_distances(self.state.position, u, self._grown)[0])
        collided = free < self.world.step_m
        if not collided:
            self.state = SyntheticState(self.state.position + self.world.step_m * u[0], heading)
        if self._robot_reflexes is not None:
            self._robot_reflexes.note_action(action_deg, stopped=collided)
        x, info = self.sense()
        self._x = x
        facing = facing_min_range(info["ranges"], info["ranges"], action_deg, self.rcfg)
        z = reinforcement(action_deg, facing, collided, False, self.rcfg)
        info["collision"] = float(collided)
        return x, z, self.reached(), info

    # ------------------------------------------------------------------ reflexes
    def clearance(self, points: np.ndarray) -> np.ndarray:
        """(K,) distance from the robot's surface to the nearest obstacle, robot centred at each point (K, 2)."""
        b = self._boxes
        dx = np.maximum(np.maximum(b[None, :, 0] - points[:, 0:1], points[:, 0:1] - b[None, :, 2]), 0.0)
        dy = np.maximum(np.maximum(b[None, :, 1] - points[:, 1:2], points[:, 1:2] - b[None, :, 3]), 0.0)
        return np.hypot(dx, dy).min(axis=1) - self.world.robot_radius

    def reflex(self) -> tuple[float, str]:
        """The subsumption reflexes (SPEC §6): (action_deg, behaviour name)."""
        if self._robot_reflexes is not None:
            proposal = self._robot_reflexes.propose(self._x, self.goal_vector()[0])
            return proposal.action_deg, proposal.behaviour
        pos = self.state.position
        dist, goal_dir = self.goal_vector()
        dirs = self._dirs()
        step = self.world.step_m
        free = ray_box_distances(pos, dirs, self._grown)            # the disc's free travel
        after = self.clearance(pos[None, :] + step * dirs)          # clearance after each move
        movable = free >= step
        safe = movable & (after >= self.reflex_margin_m)
        r = self.ranges()
        # 1. Avoid collision: too near something, or nowhere safe to go: the roomiest move.
        if r.min() < self.avoid_distance_m or not np.any(safe):
            k = int(np.argmax(np.where(movable, after, -np.inf)))
            self._tracking = False
            return wrap_deg(k * DIRECTION_STEP_DEG), "avoid_collision"
        # A boundary is only tracked while there is one: after the network has carried the robot
        # away from it, circling in open space would be a loop, so the memory is dropped.
        if self._tracking and r.min() > self.track_range_m:
            self._tracking = False
        # 2. Move to goal: the way to the goal is free, and (while tracking) we are closer than at the hit point.
        reach = dist <= self.world.step_m
        if (safe[0] or reach) and (not self.memory or not self._tracking or dist < self._hit_distance - 1e-9):
            self._tracking = False
            return 0.0, "move_to_goal"
        # 3. Track the boundary, keeping the obstacle on one side (Bug-style memory).
        if not self.memory:
            # Memoryless: the first safe direction counter-clockwise from the goal (obstacle on the right).
            k = next((i for i in range(1, N_DIRECTIONS) if safe[i]), int(np.argmax(free)))
            return wrap_deg(k * DIRECTION_STEP_DEG), "track_boundary"
        if not self._tracking:
            self._tracking = True
            self._hit_distance = dist
            left = next((i for i in range(1, 9) if safe[i % 16]), 99)
            right = next((i for i in range(1, 9) if safe[(-i) % 16]), 99)
            self._side = 1 if left <= right else -1
            start = 0
        else:
            rel = math.degrees(self.state.heading - goal_dir)
            start = int(round(rel / DIRECTION_STEP_DEG)) - self._side * 4   # 90° towards the obstacle
        for i in range(N_DIRECTIONS):
            k = (start + self._side * i) % N_DIRECTIONS
            if safe[k]:
                return wrap_deg(k * DIRECTION_STEP_DEG), "track_boundary"
        return wrap_deg(int(np.argmax(free)) * DIRECTION_STEP_DEG), "track_boundary"


@dataclass(frozen=True)
class TrialResult:
    steps: int
    reached: bool
    total_reinforcement: float
    reflex_steps: int
    collisions: int


def run_trial(controller: Controller, task: SyntheticTask, max_steps: int = 300) -> TrialResult:
    """One trial: decide → step → learn until the goal or ``max_steps``; then ``end_trial``."""
    x, info = task.reset()
    total = 0.0
    reflex_steps = collisions = 0
    reached = False
    steps = 0
    for steps in range(1, max_steps + 1):
        reflex_deg, behaviour = task.reflex()
        d = controller.decide(x, reflex_deg, behaviour, info["b_estimate"])
        x, z, reached, info = task.step(d.action_deg)
        controller.learn(z, x, info["b_estimate"])
        total += z
        reflex_steps += d.source == "reflex"
        collisions += bool(info["collision"])
        if reached:
            break
    controller.end_trial(reached)
    return TrialResult(steps, reached, total, reflex_steps, collisions)


def run(controller: Controller, n_trials: int = 15, *, task: SyntheticTask | None = None,
        max_steps: int = 300) -> list[TrialResult]:
    """A run: ``n_trials`` trials from the same start with one learner that keeps learning."""
    task = SyntheticTask() if task is None else task
    return [run_trial(controller, task, max_steps) for _ in range(n_trials)]
