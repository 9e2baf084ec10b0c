"""The simulated Nomad 200 in a world: place it, sense, move (SPEC sections 2-3).

One decision step, :meth:`Simulation.move`, does what the real robot does:

1. **Steer and turret** turn together, kinematically (the wheels sit inside the footprint
   and the turret is a cylinder on its own axis, so neither sweeps new space); the clock
   advances by the rest-to-rest time of the larger turn under the 45 deg/s rate cap and
   the 30 deg/s^2 acceleration.
2. **Translate** in PyBullet physics: the two prismatic joints (together the translate
   motor) get velocity targets along the heading, with force limits mass x acceleration
   split between the axes in proportion to the heading's components, so the joint motors
   themselves produce the trapezoidal speed profile along a straight line; contacts stop
   the robot, nothing teleports.
3. **Emergency routine**, every ``check_substeps`` substeps (>= 10 Hz of simulated time):
   if a range sensor facing the travel direction reads closer than the safety distance, or
   a bumper arc facing it is pressed, brake, then retract back along the path until clear
   (at most ``max_retract``), in physics too, the retraction guarded the same way.

Only this module (and its siblings in ``sim/``) imports pybullet. Each Simulation owns one
``BulletClient``, so several live in one process without interfering.
"""

from __future__ import annotations

import functools
import importlib
import math
import time as _time
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from teseo_bullet._resources import urdf_path
from teseo_bullet.errors import ConfigError, WorldError
from teseo_bullet.sim import sensing
from teseo_bullet.sim.config import SimConfig
from teseo_bullet.sim.robot import Robot, quiet, rotation_time
from teseo_bullet.sim.scene import add_visuals, build_scene, nearest_obstacle
from teseo_bullet.sim.types import MotionOutcome, Pose, Readings, wrap_angle

if TYPE_CHECKING:
    from pybullet_utils.bullet_client import BulletClient

    from teseo_bullet.world import World

HOLD_FORCE = 50.0  # N m, what holds the steer, turret and wheel joints still during translation (ours)
PLACEMENT_TOLERANCE = 0.005  # m: reset() accepts this much overlap with an obstacle (contact slop), no more
_ENGINE_CALLS = ("stepSimulation", "rayTestBatch", "getContactPoints", "getJointStates", "setJointMotorControlArray",
                 "setPhysicsEngineParameter", "resetJointState", "getClosestPoints", "performCollisionDetection",
                 "getCameraImage")


class EngineTimer:
    """Accumulates the wall time spent inside PyBullet calls (for ``teseo-bullet bench sim``)."""

    def __init__(self) -> None:
        self.by_name: dict[str, list[float]] = {}  # call name -> [seconds, calls]

    @property
    def seconds(self) -> float:
        """Total seconds inside the engine."""
        return sum(v[0] for v in self.by_name.values())

    @property
    def calls(self) -> int:
        """Total engine calls."""
        return int(sum(v[1] for v in self.by_name.values()))

    def clear(self) -> None:
        """Forget everything measured so far."""
        for v in self.by_name.values():
            v[0] = v[1] = 0.0

    def wrap(self, name: str, fn: Callable[..., Any]) -> Callable[..., Any]:
        """``fn`` timed into this accumulator under ``name``."""
        perf = _time.perf_counter
        slot = self.by_name.setdefault(name, [0.0, 0.0])

        def timed(*args: Any, **kwargs: Any) -> Any:
            t0 = perf()
            try:
                return fn(*args, **kwargs)
            finally:
                slot[0] += perf() - t0
                slot[1] += 1

        return timed


class _Engine:
    """The PyBullet calls of the hot paths, bound once to this simulation's client.

    ``BulletClient.__getattr__`` builds a new ``functools.partial`` on every attribute
    access; binding the few calls a decision step makes once removes that overhead.
    """

    def __init__(self, client: BulletClient) -> None:
        import pybullet

        self.client = client
        for name in _ENGINE_CALLS:
            setattr(self, name, functools.partial(getattr(pybullet, name), physicsClientId=client._client))

    def instrument(self, timer: EngineTimer) -> None:
        """Route every hot call through ``timer``."""
        for name in _ENGINE_CALLS:
            setattr(self, name, timer.wrap(name, getattr(self, name)))


class Simulation:
    """A Nomad 200 (``urdf/nomad200.urdf``) in a :class:`~teseo_bullet.world.World`, in PyBullet.

    Args:
        world: the obstacles (static bodies), bounds and start pose.
        config: robot limits, sensing and motion parameters (:class:`SimConfig`).
        gui: open PyBullet's GUI instead of the headless DIRECT connection.

    Attributes:
        time: simulated seconds since the last :meth:`reset`.
        world, config, robot (:class:`~teseo_bullet.sim.robot.Robot`, with name->index maps).
    """

    def __init__(self, world: World, config: SimConfig = SimConfig(), *, gui: bool = False) -> None:
        if not isinstance(config, SimConfig):
            raise ConfigError(f"Simulation config: expected a SimConfig, got {type(config).__name__}")
        # pybullet prints its build time on import and "argv[0]=" on connecting, from C;
        # keep a command's output to what the command says (best effort, see quiet()).
        pybullet = quiet(lambda: importlib.import_module("pybullet"))
        from pybullet_utils.bullet_client import BulletClient

        self.world = world
        self.config = config
        self.gui = gui
        mode = pybullet.GUI if gui else pybullet.DIRECT
        self._client = quiet(lambda: BulletClient(connection_mode=mode))
        self._engine = _Engine(self._client)
        self._closed = False
        c = self._client
        m = config.motion
        self._dt = m.dt
        # One call of stepSimulation advances `n` substeps of exactly dt when numSubSteps = n
        # and fixedTimeStep = n dt; with dt a power of two those products are exact in
        # floating point, so Bullet never drops or carries a substep.
        c.setPhysicsEngineParameter(fixedTimeStep=self._dt, numSubSteps=1, numSolverIterations=m.solver_iterations,
                                    deterministicOverlappingPairs=1)
        self._substeps_per_call = 1
        self._command = (0.0, 0.0, 1.0, 1.0)
        c.setGravity(0.0, 0.0, -9.81)
        if gui:
            c.configureDebugVisualizer(pybullet.COV_ENABLE_GUI, 0)
        self.scene = build_scene(c, world)
        if gui:
            add_visuals(c, world, self.scene, floor=config.floor)
        path = Path(config.robot.urdf) if config.robot.urdf else urdf_path()
        self.robot = Robot(c, path)
        r = self.robot
        self._jx, self._jy = r.joint["translate_x"], r.joint["translate_y"]
        self._jsteer, self._jturret = r.joint["steer"], r.joint["turret"]
        self._base = r.link["base_link"]
        self._hold = [self._jsteer, self._jturret, *r.wheel_joints]
        c.setJointMotorControlArray(r.body, self._hold, pybullet.VELOCITY_CONTROL,
                                    targetVelocities=[0.0] * len(self._hold), forces=[HOLD_FORCE] * len(self._hold))
        self._velocity_control = pybullet.VELOCITY_CONTROL
        s = config.sensing
        g = r.geometry
        ir_plan = sensing.ring_plan(g.ir, np.zeros(1), s.ray_start_offset, s.ir_max_range)
        sonar_plan = sensing.ring_plan(g.sonar, sensing.cone_offsets(s.sonar_cone, s.sonar_rays),
                                       s.ray_start_offset, s.sonar_max_range)
        self._n_ir = ir_plan.n_sensors  # IR sensors (one ray each) come first in every plan
        self.sense_plan = sensing.concat(ir_plan, sonar_plan)
        # The emergency routine only needs to know whether a facing sensor reads under the
        # safety distance, so its rays end just past it (short rays are the cheapest). A
        # sonar cannot read under its minimum range, so it only joins when that is smaller.
        reach = m.safety_distance + m.retract_margin
        guard = sensing.ring_plan(g.ir, np.zeros(1), s.ray_start_offset, min(reach, s.ir_max_range))
        if s.sonar_min_range < m.safety_distance:
            guard = sensing.concat(guard, sensing.ring_plan(g.sonar, sensing.cone_offsets(s.sonar_cone, s.sonar_rays),
                                                            s.ray_start_offset, reach))
        self._guard_plan = guard
        self._guard_yaw = np.concatenate([g.ir.yaw, g.sonar.yaw])[: guard.n_sensors]
        self.time = 0.0
        x, y, heading = world.start
        self.reset(Pose(x, y, heading), heading)

    # ----------------------------------------------------------------------------- state
    def reset(self, pose: Pose, turret: float, *, check: bool = True) -> None:
        """Place the robot at ``pose`` (steer = heading) with the turret at ``turret`` rad, at rest; time = 0.

        Raises :class:`WorldError` if the robot would overlap an obstacle there, unless
        ``check`` is False (replaying recorded poses, which a collision may have left in contact).
        """
        for name, v in (("x", pose.x), ("y", pose.y), ("heading", pose.heading), ("turret", turret)):
            if not math.isfinite(float(v)):
                raise ConfigError(f"Simulation.reset: {name} must be finite, got {v!r}")
        e, body = self._engine, self.robot.body
        e.resetJointState(body, self._jx, float(pose.x), 0.0)
        e.resetJointState(body, self._jy, float(pose.y), 0.0)
        e.resetJointState(body, self._jsteer, wrap_angle(float(pose.heading)), 0.0)
        e.resetJointState(body, self._jturret, wrap_angle(float(turret)), 0.0)
        self._wheel_angle = 0.0
        for j in self.robot.wheel_joints:
            e.resetJointState(body, j, 0.0, 0.0)
        self._set_velocity(0.0, 0.0, 1.0, 1.0)
        self.time = 0.0
        if not check:
            return
        e.performCollisionDetection()
        depth, name = self.penetration()
        if depth < -PLACEMENT_TOLERANCE:
            raise WorldError(f"{getattr(self.world, 'source', self.world.name)}: robot pose "
                             f"({pose.x:.3f}, {pose.y:.3f}) overlaps obstacle {name!r} by {-depth:.3f} m")

    def true_pose(self) -> Pose:
        """The simulator's ground truth: base position and steer angle (= heading)."""
        (x, _, _, _), (y, _, _, _), (h, _, _, _) = self._engine.getJointStates(
            self.robot.body, [self._jx, self._jy, self._jsteer])
        return Pose(float(x), float(y), float(h))

    def turret_angle(self) -> float:
        """World direction of the turret front (ir_00 / sonar_00), rad."""
        return float(self._engine.getJointStates(self.robot.body, [self._jturret])[0][0])

    def penetration(self) -> tuple[float, str]:
        """Smallest signed distance (m) between the robot and the obstacles (< 0 = inside), with a name.

        Only distances under 0.1 m are resolved; (0.1, "") when nothing is that close. The
        name is that of the obstacle nearest to the robot's centre.
        """
        best = 0.1
        for body in self.scene.bodies:
            for pt in self._engine.getClosestPoints(self.robot.body, body, 0.1) or ():
                best = min(best, float(pt[8]))
        if best >= 0.1:
            return 0.1, ""
        x, y, _ = self._xy_turret()
        return best, nearest_obstacle(self.world, x, y)

    # --------------------------------------------------------------------------- sensing
    def sense(self, rng: np.random.Generator | None) -> Readings:
        """All 32 range sensors in one ``rayTestBatch``, plus the bumpers; ``rng=None`` = noiseless."""
        s = self.config.sensing
        x, y, turret = self._xy_turret()
        hits = sensing.cast(self.sense_plan, self._engine.rayTestBatch, x, y, turret)
        n = self._n_ir
        ir_hits = sensing.RayHits(hits.hit[:n], hits.distance[:n], hits.cos_incidence[:n])
        sonar_hits = sensing.RayHits(hits.hit[n:], hits.distance[n:], hits.cos_incidence[n:])
        ir = sensing.ir_readings(ir_hits, n, s.ir_max_range)
        sonar = sensing.sonar_readings(sonar_hits, self.sense_plan.n_sensors - n, s.sonar_max_range,
                                       s.specular_max_incidence)
        ir, sonar = sensing.add_noise(ir, sonar, s, rng)
        return Readings(ir=ir, sonar=sonar, bumpers=self._bumpers(x, y))

    @property
    def rays_per_sense(self) -> int:
        """Rays cast by one :meth:`sense`."""
        return self.sense_plan.n_rays

    def _xy_turret(self) -> tuple[float, float, float]:
        (x, _, _, _), (y, _, _, _), (t, _, _, _) = self._engine.getJointStates(
            self.robot.body, [self._jx, self._jy, self._jturret])
        return float(x), float(y), float(t)

    def _bumpers(self, x: float, y: float) -> int:
        s = self.config.sensing
        contacts = self._engine.getContactPoints(bodyA=self.robot.body, linkIndexA=self._base) or ()
        return sensing.bumper_mask(contacts, x, y, s.bumper_arcs, s.bumper_contact_tolerance)

    # ---------------------------------------------------------------------------- motion
    def move(self, steer_delta: float, turret_delta: float, distance: float) -> MotionOutcome:
        """One decision step: steer and turn the turret (kinematic, concurrent), then translate in physics.

        Args:
            steer_delta: change of the steer angle (= heading), rad.
            turret_delta: change of the turret angle, rad, done while steering.
            distance: m to translate along the new heading (negative = backwards).
        """
        for name, v in (("steer_delta", steer_delta), ("turret_delta", turret_delta), ("distance", distance)):
            if not math.isfinite(float(v)):
                raise ValueError(f"Simulation.move: {name} must be finite, got {v!r}")
        rc = self.config.robot
        e, body = self._engine, self.robot.body
        t0 = self.time
        start = self.true_pose()
        turret = self.turret_angle()
        heading = wrap_angle(start.heading + float(steer_delta))
        e.resetJointState(body, self._jsteer, heading, 0.0)
        e.resetJointState(body, self._jturret, wrap_angle(turret + float(turret_delta)), 0.0)
        self.time += max(rotation_time(float(steer_delta), rc.max_turn_rate, rc.max_turn_accel),
                         rotation_time(float(turret_delta), rc.max_turn_rate, rc.max_turn_accel))
        emergency, bumpers = False, 0
        if float(distance) != 0.0:
            emergency, bumpers = self._translate(heading, float(distance))
        end = self.true_pose()
        net = (end.x - start.x) * math.cos(heading) + (end.y - start.y) * math.sin(heading)
        self._wheel_angle = wrap_angle(self._wheel_angle + net / self.robot.geometry.wheel_radius)
        for j in self.robot.wheel_joints:  # the wheels roll with the distance (visual only)
            e.resetJointState(body, j, self._wheel_angle, 0.0)
        return MotionOutcome(distance=float(net), collision=bumpers != 0, emergency=emergency, bumpers=bumpers,
                             elapsed=self.time - t0)

    def _set_velocity(self, vx: float, vy: float, fx: float, fy: float) -> None:
        """Velocity targets (m/s) and force limits (N) of the two prismatic joints."""
        self._command = (vx, vy, fx, fy)
        self._send_command()

    def _send_command(self) -> None:
        # PyBullet turns a force limit into an impulse limit with the *whole* step of one
        # stepSimulation call (n substeps), then applies it at every substep; dividing by n
        # makes the per-substep impulse force x dt, i.e. the force limit means what it says.
        vx, vy, fx, fy = self._command
        n = self._substeps_per_call
        self._engine.setJointMotorControlArray(self.robot.body, [self._jx, self._jy], self._velocity_control,
                                               targetVelocities=[vx, vy], forces=[fx / n, fy / n])

    def _step(self, n: int) -> None:
        """Advance the physics ``n`` substeps in one engine call."""
        if n != self._substeps_per_call:
            self._engine.setPhysicsEngineParameter(fixedTimeStep=n * self._dt, numSubSteps=n)
            self._substeps_per_call = n
            self._send_command()
        self._engine.stepSimulation()
        self.time += n * self._dt

    def _forces(self, ux: float, uy: float) -> tuple[float, float]:
        """Per-axis force limits: m a |u_axis|, so both axes reach their speeds together (a straight ramp)."""
        a, floor = self.config.robot.max_accel, self.config.motion.minor_axis_force
        big = max(abs(ux), abs(uy))
        return (self.robot.mass_x * a * max(abs(ux), floor * big), self.robot.mass_y * a * max(abs(uy), floor * big))

    def _profile(self, d: float, v_cap: float) -> tuple[int, int]:
        """Substeps at the cruise target, then substeps of braking, to cover ``d`` m from rest to rest."""
        a = self.config.robot.max_accel
        if d >= v_cap * v_cap / a:  # trapezoid
            t_drive, v_top = d / v_cap, v_cap  # accelerate + cruise = d / v - v / (2a) + v / (2a)
        else:  # triangle: brake as soon as the peak speed is reached
            v_top = math.sqrt(a * d)
            t_drive = v_top / a
        n_drive = max(1, round(t_drive / self._dt))
        n_brake = math.ceil(v_top / (a * self._dt)) + 2  # + 2: let the motor settle to rest
        return n_drive, n_brake

    def _run(self, ux: float, uy: float, d: float, guard: sensing.GuardRays,
             baseline: list[float] | None) -> tuple[bool, int]:
        """Drive ``d`` m along (ux, uy) in physics, with the emergency checks of ``guard`` (that direction's).

        Returns (stopped by a check, OR of the bumper masks seen at the checks). A stopped
        run returns at once, still moving: the caller brakes.
        """
        v = self.config.robot.cruise_speed
        fx, fy = self._forces(ux, uy)
        n_drive, n_brake = self._profile(d, v)
        check_every = self.config.motion.check_substeps
        # Before moving, with the approach rule, the readings are those of a point just ahead:
        # a move that would at once bring a reading under the safety distance nearer never starts.
        tripped, bumpers, _ = self._check(guard, baseline, ahead=(ux, uy))
        if tripped:
            return True, bumpers
        since_check = 0
        for target, n in ((v, n_drive), (0.0, n_brake)):
            self._set_velocity(target * ux, target * uy, fx, fy)
            while n > 0:
                k = min(n, check_every - since_check)
                self._step(k)
                n -= k
                since_check += k
                if since_check == check_every:
                    since_check = 0
                    tripped, mask, _ = self._check(guard, baseline)
                    bumpers |= mask
                    if tripped:
                        return True, bumpers
        if since_check:  # the last substeps since a check: a bumper pressed now still counts
            x, y, _ = self._xy_turret()
            mask = self._bumpers(x, y)
            bumpers |= mask
            if mask & guard.stop_arcs:
                return True, bumpers
        return False, bumpers

    def _facing(self, direction: float, turret: float, half_angle: float) -> np.ndarray:
        """Boolean mask over the guard plan's sensors within ``half_angle`` (rad) of ``direction`` (world, rad)."""
        rel = (turret + self._guard_yaw - direction + math.pi) % (2.0 * math.pi) - math.pi
        return np.abs(rel) <= half_angle + 1e-9

    def _guard(self, direction: float, turret: float) -> sensing.GuardRays:
        """The emergency routine's rays and bumper arcs for travel along ``direction`` (world, rad)."""
        m = self.config.motion
        stop_arcs = sensing.arcs_facing(direction, self.config.sensing.bumper_arcs, m.bumper_stop_half_angle)
        front = self._facing(direction, turret, m.front_half_angle)
        side = self._facing(direction, turret, math.radians(m.side_half_angle_deg)) & ~front
        plan = self._guard_plan
        swept = None
        if side.any():
            keep = (front | side)[plan.sensor]
            swept = (side[plan.sensor][keep], (math.cos(direction), math.sin(direction)),
                     self.robot.geometry.base_radius + m.side_margin)
        return sensing.GuardRays(plan.select(front | side), turret, self._n_ir, self.config.sensing, stop_arcs,
                                 swept)

    def _baseline(self, guard: sensing.GuardRays) -> list[float] | None:
        """The facing rays' readings where a move begins, which the approach rule compares with."""
        if self.config.motion.approach_tolerance is None:
            return None
        (x, _, _, _), (y, _, _, _) = self._engine.getJointStates(self.robot.body, [self._jx, self._jy])
        return guard.readings(self._engine.rayTestBatch, x, y)

    def _check(self, guard: sensing.GuardRays, baseline: list[float] | None,
               ahead: tuple[float, float] | None = None) -> tuple[bool, int, float]:
        """The emergency check: (trip?, bumper mask, how far to retract to be clear, m).

        Every pressed arc is reported in the mask, but only an arc facing the travel
        direction trips the check: a contact behind or beside the robot must not stop it
        moving away (SPEC §3: the bumper "fires" for the move it would obstruct). A facing
        reading under the safety distance trips it when the move has brought it nearer than
        it was in ``baseline`` (the approach rule, ``MotionConfig.approach_tolerance``); with
        no baseline, whenever it is under the safety distance. ``ahead``, a unit travel
        direction, reads the rays from ``MotionConfig.approach_probe`` further along it (the
        check before a move starts). To be clear, a tripping ray must be back at the safety
        distance plus the margin, or where it began if nearer.
        """
        m = self.config.motion
        clear = m.safety_distance + m.retract_margin
        (x, _, _, _), (y, _, _, _) = self._engine.getJointStates(self.robot.body, [self._jx, self._jy])
        mask = self._bumpers(x, y)
        if mask & guard.stop_arcs:
            return True, mask, clear
        if ahead is not None and baseline is not None:
            x, y = x + m.approach_probe * ahead[0], y + m.approach_probe * ahead[1]
        readings = guard.readings(self._engine.rayTestBatch, x, y)
        if baseline is None:
            nearest = min(readings, default=math.inf)
            return (nearest < m.safety_distance), mask, clear - nearest
        tol = m.approach_tolerance
        short = [min(clear, b) - d for d, b in zip(readings, baseline, strict=True)
                 if d < m.safety_distance and d < b - tol]
        return bool(short), mask, max(short, default=0.0)

    def _brake(self, ux: float, uy: float) -> None:
        """Brake to rest at the acceleration limit (the motors already push that hard at most)."""
        fx, fy = self._forces(ux, uy)
        self._set_velocity(0.0, 0.0, fx, fy)
        vx, vy = (st[1] for st in self._engine.getJointStates(self.robot.body, [self._jx, self._jy]))
        self._step(math.ceil(math.hypot(vx, vy) / (self.config.robot.max_accel * self._dt)) + 2)

    def _translate(self, heading: float, distance: float) -> tuple[bool, int]:
        """Translate with the emergency routine; returns (emergency, bumper mask).

        The retraction is itself a guarded move, backwards: the sensors and bumper arcs
        facing the way back stop it (then it brakes and ends), so it never drives the robot
        into what is behind it.
        """
        m = self.config.motion
        direction = heading if distance > 0 else heading + math.pi
        ux, uy = math.cos(direction), math.sin(direction)
        turret = self.turret_angle()
        guard = self._guard(direction, turret)
        baseline = self._baseline(guard)
        emergency, bumpers = self._run(ux, uy, abs(distance), guard, baseline)
        if not emergency:
            return False, bumpers
        self._brake(ux, uy)
        back = self._guard(direction + math.pi, turret)
        retracted = 0.0
        for _ in range(4):  # retract until clear, in at most a few moves
            tripped, mask, short = self._check(guard, baseline)
            bumpers |= mask
            if not tripped:
                break
            step = min(short, m.max_retract - retracted)
            if step < 1e-3:
                break
            x0, y0, _ = self._xy_turret()
            blocked, mask = self._run(-ux, -uy, step, back, self._baseline(back))
            bumpers |= mask
            if blocked:
                self._brake(-ux, -uy)
            x1, y1, _ = self._xy_turret()
            retracted += max(0.0, -((x1 - x0) * ux + (y1 - y0) * uy))
            if blocked:
                break
        return True, bumpers

    # ------------------------------------------------------------------------- rendering
    def render_rgb(self, width: int, height: int, *, view: str = "follow") -> np.ndarray:
        """A headless 3-D picture (TinyRenderer), (height, width, 3) uint8.

        Views: ``"follow"`` (behind and above the robot, along its heading), ``"overview"``
        (the whole world from above one corner), ``"top"`` (straight down on the world).
        """
        import pybullet

        if not (isinstance(width, int) and isinstance(height, int) and 16 <= width <= 4096 and 16 <= height <= 4096):
            raise ConfigError(f"render size: expected integers in [16, 4096], got {width}x{height}")
        c = self._client
        add_visuals(c, self.world, self.scene, floor=self.config.floor)
        pose = self.true_pose()
        xmin, ymin, xmax, ymax = self.world.bounds
        cx, cy = 0.5 * (xmin + xmax), 0.5 * (ymin + ymax)
        span = max(xmax - xmin, ymax - ymin)
        aspect = width / height
        if view == "follow":  # behind and above the robot, looking past it along its heading
            ch, sh = math.cos(pose.heading), math.sin(pose.heading)
            eye = [pose.x - 1.8 * ch, pose.y - 1.8 * sh, 2.6]
            target, up, fov = [pose.x + 1.2 * ch, pose.y + 1.2 * sh, 0.0], [0, 0, 1], 60.0
        elif view == "overview":  # the whole world, obliquely from beyond its south-west corner
            eye, target, up, fov = [xmin + 0.1 * span, ymin - 0.45 * span, 0.75 * span], [cx, cy, 0.0], [0, 0, 1], 45.0
        elif view == "top":
            eye, target, up, fov = [cx, cy, 1.1 * span], [cx, cy, 0.0], [0, 1, 0], 55.0
        else:
            raise ConfigError(f"render view: unknown view {view!r} (known: follow, overview, top)")
        vm = c.computeViewMatrix(eye, target, up)
        pm = c.computeProjectionMatrixFOV(fov, aspect, 0.05, 100.0)
        _, _, rgba, _, _ = self._engine.getCameraImage(width, height, vm, pm, renderer=pybullet.ER_TINY_RENDERER,
                                                       shadow=0)
        return np.asarray(rgba, dtype=np.uint8).reshape(height, width, 4)[:, :, :3].copy()

    def close(self) -> None:
        """Disconnect this simulation's client (idempotent)."""
        if not self._closed:
            self._client.disconnect()
            self._closed = True

    def __enter__(self) -> Simulation:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __del__(self) -> None:
        try:
            self.close()
        except Exception:  # interpreter shutdown: the client may already be gone
            pass
