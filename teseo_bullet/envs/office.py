"""OfficeEnv: the paper's task as a Gymnasium environment (SPEC §1–6).

The env composes the simulation (:class:`teseo_bullet.sim.simulation.Simulation`, the only
pybullet user) with the pure task layer (:mod:`teseo_bullet.task`): situation, reinforcement
and reflexes. It is registered as ``teseo_bullet/Office-v0`` by ``import teseo_bullet``, with
the 300-step limit set there.
"""

from __future__ import annotations

import math
import os
import sys
from collections.abc import Mapping
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from teseo_bullet.errors import ConfigError, WorldError
from teseo_bullet.sim.config import OdometryConfig, SimConfig, flat_from_dict
from teseo_bullet.sim.types import Pose, wrap_angle
from teseo_bullet.task.reflexes import ReflexConfig, Reflexes
from teseo_bullet.task.reinforcement import ReinforcementConfig, b_estimate, facing_min_range, reinforcement
from teseo_bullet.task.situation import IR_SLICE, N_SITUATION, SONAR_SLICE, SituationConfig, situation
from teseo_bullet.world import ROBOT_RADIUS, World, load_world


#: ``OfficeEnvConfig.hide_from_agent``: the 40-vector's components each value hides.
HIDDEN_RANGES: dict[str, slice] = {"none": slice(0, 0), "ir": IR_SLICE, "sonar": SONAR_SLICE,
                                   "ranges": slice(IR_SLICE.start, SONAR_SLICE.stop)}


@dataclass(frozen=True)
class OfficeEnvConfig:
    """Everything OfficeEnv needs besides the world, nested (written whole into dataset metadata).

    Attributes:
        sim: the simulated robot, sensing and motion (see ``docs/robot.md``).
        odometry: dead-reckoning noise at scale 1 (the env's ``odometry_noise`` scales it). Ours:
            1 % of each step's distance and 0.05° of heading per step. The heading error is a
            random walk whose lateral effect grows as n^1.5: at the sim's own default of 0.5° a
            step, a 75-step trial ends ≈ 0.8 m (1σ) from where odometry believes it is, more
            than the 0.25 m goal radius, and the robot circles a goal it cannot reach; at 0.05°
            it is ≈ 0.08 m.
        reinforcement: z and b̂ (SPEC §5, §7).
        reflexes: the reflexes' geometry and thresholds (SPEC §6, see ``docs/env.md``).
        goal_decay_m: the goal coding's length scale, g = exp(−d / goal_decay_m) (ours: 3 m);
            the readings' maximum ranges come from ``sim.sensing`` so the two cannot disagree.
        ir_reading, ir_falloff_m: how an IR range becomes its component, ``"linear"`` (r / 0.6 m)
            or ``"intensity"`` (one minus a 1 / (r + r0)² intensity; ``SituationConfig``).
        hide_from_agent: ranges the observation reports as "nothing seen" (1), while the
            reflexes still read them: ``"none"``, ``"ir"``, ``"sonar"`` or ``"ranges"`` (both);
            a diagnostic of what the learner needs (ours: ``"none"``).
        reflexes_noiseless: the reflexes read a second, noiseless sensing of the same pose; the
            observation, z and b̂ keep the noisy one (a diagnostic; ours: False).
        step_m: how far one decision translates, m (paper: 0.25 m).
        start_region: world region that ``random_start`` samples free starts from (ours: "office").
        start_clearance_m: a random start keeps at least this gap, m, between the base and any
            obstacle (ours: 0.05 m). A start touching a wall presses a bumper, and the
            emergency routine then stops every move before it begins.
        render_width, render_height: pixels of the ``rgb_array`` image (ours: 320 × 240).
    """

    sim: SimConfig = field(default_factory=SimConfig)
    odometry: OdometryConfig = field(default_factory=lambda: OdometryConfig(distance_noise_rel=0.01, heading_noise_deg=0.05))
    reinforcement: ReinforcementConfig = field(default_factory=ReinforcementConfig)
    reflexes: ReflexConfig = field(default_factory=ReflexConfig)
    goal_decay_m: float = 3.0
    ir_reading: str = "linear"
    ir_falloff_m: float = 0.1
    hide_from_agent: str = "none"
    reflexes_noiseless: bool = False
    step_m: float = 0.25
    start_region: str = "office"
    start_clearance_m: float = 0.05
    render_width: int = 320
    render_height: int = 240

    def __post_init__(self) -> None:
        for name, cls in (("sim", SimConfig), ("odometry", OdometryConfig),
                          ("reinforcement", ReinforcementConfig), ("reflexes", ReflexConfig)):
            if not isinstance(getattr(self, name), cls):
                raise ConfigError(f"OfficeEnvConfig.{name}: expected a {cls.__name__}, got {type(getattr(self, name)).__name__}")
        if not (isinstance(self.step_m, (int, float)) and math.isfinite(self.step_m) and self.step_m > 0):
            raise ConfigError(f"OfficeEnvConfig.step_m: must be a finite number > 0, got {self.step_m!r}")
        c = self.start_clearance_m
        if not (isinstance(c, (int, float)) and math.isfinite(c) and c >= 0):
            raise ConfigError(f"OfficeEnvConfig.start_clearance_m: must be a finite number >= 0, got {c!r}")
        for name in ("render_width", "render_height"):
            v = getattr(self, name)
            if not isinstance(v, int) or isinstance(v, bool) or v < 16:
                raise ConfigError(f"OfficeEnvConfig.{name}: expected an integer >= 16, got {v!r}")
        if not isinstance(self.hide_from_agent, str) or self.hide_from_agent not in HIDDEN_RANGES:
            raise ConfigError(f"OfficeEnvConfig.hide_from_agent: expected one of {', '.join(HIDDEN_RANGES)}, "
                              f"got {self.hide_from_agent!r}")
        if not isinstance(self.reflexes_noiseless, bool):
            raise ConfigError(f"OfficeEnvConfig.reflexes_noiseless: expected true or false, got {self.reflexes_noiseless!r}")
        self.situation  # validates goal_decay_m, ir_reading and ir_falloff_m

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> OfficeEnvConfig:
        """Inverse of ``config_to_dict(config)`` (a dataset manifest's ``config.env``).

        Unknown keys raise :class:`ConfigError` naming them, as :meth:`SimConfig.from_dict` does.
        """
        if not isinstance(data, Mapping):
            raise ConfigError(f"OfficeEnvConfig: expected a mapping, got {type(data).__name__}")
        nested = {"odometry": OdometryConfig, "reinforcement": ReinforcementConfig, "reflexes": ReflexConfig}
        known = {f.name for f in fields(cls)}
        parts: dict[str, Any] = {}
        for key, value in data.items():
            if key not in known:
                raise ConfigError(f"OfficeEnvConfig: unknown key {key!r} (known: {', '.join(sorted(known))})")
            if key == "sim":
                parts[key] = SimConfig.from_dict(value)
            elif key in nested:
                parts[key] = flat_from_dict(nested[key], value, f"OfficeEnvConfig.{key}")
            else:
                parts[key] = value
        return cls(**parts)

    @property
    def situation(self) -> SituationConfig:
        """The 40-vector's scaling, with the sensors' own maximum ranges."""
        s = self.sim.sensing
        return SituationConfig(ir_max_range_m=s.ir_max_range, sonar_max_range_m=s.sonar_max_range,
                               goal_decay_m=self.goal_decay_m, ir_reading=self.ir_reading,
                               ir_falloff_m=self.ir_falloff_m)


def _world_from_mapping(entry: Mapping[str, Any]) -> World:
    """A world from its stored text: ``{"text": ..., "name": ...}`` (other keys ignored)."""
    from teseo_bullet.world import load_world_text

    text, name = entry.get("text"), entry.get("name", "world")
    if not isinstance(text, str) or not isinstance(name, str):
        raise ConfigError("OfficeEnv: a world given as a mapping needs its file's 'text' (and 'name') as strings")
    return load_world_text(text, name)


def _has_display() -> bool:
    if sys.platform.startswith("linux"):
        return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))
    return True


class OfficeEnv(gym.Env):
    """Teseo, a Nomad 200, must reach a goal from an office while avoiding obstacles.

    One step is one of the paper's decisions (SPEC §3): the action is a direction of travel
    relative to the odometric vector from the robot to the goal; the robot steers its wheels
    to it and translates 0.25 m in PyBullet physics while its turret turns so that, after
    the move, the front sensors face the goal by odometry. An emergency routine stops and
    retracts the robot when a range sensor facing the travel direction reads closer than
    0.15 m or a bumper fires.

    ## Action space

    ``Box(-1, 1, (1,), float32)``: α / 180°, α ∈ [−180°, 180°] the direction of travel
    relative to the goal direction, CCW positive. Out-of-range values are clipped
    symmetrically to [−1, 1]; NaN or infinite values raise ``ValueError``.

    ## Observation space

    ``Box(0, 1, (40,), float32)``, the paper's situation (SPEC §4):

    | index | meaning |
    |-------|---------|
    | 0–15  | infrared range / 0.6 m, sensor facing the goal first, then CCW (1 = nothing in range) |
    | 16–31 | sonar range / 6.5 m, same order (specular: grazing surfaces give no echo) |
    | 32–39 | 8 triangular units coding g = exp(−d/3 m) of the odometric goal distance d |

    ## Rewards

    The paper's reinforcement z ∈ [−3, 0] (SPEC §5): −3 after a collision, an emergency stop,
    or a range reading below the safety distance (0.15 m); otherwise −|α|/180° − proximity,
    with proximity rising from 0 to 1 as the smallest range falls from 0.3 m to 0.15 m. Both
    rules look at the sensors facing the move (within 45° of it, as the emergency routine
    does): walls beside the path cost nothing.

    ## Episode end

    ``terminated`` when the true robot centre is within the world's goal radius (0.25 m) of
    the goal. ``truncated`` only by the TimeLimit wrapper (300 steps, set at registration).

    ## Info

    Every step and at reset: ``x, y, heading`` (true pose), ``odo_x, odo_y, odo_heading``,
    ``goal_x, goal_y, goal_distance`` (odometric), ``t`` (simulated s), ``collision,
    emergency, bumpers`` (of the last move), ``min_range`` (m, all 32 sensors), ``facing_range``
    (m, the sensors facing the move: what z looks at), ``reflex_action`` (α / 180° of
    what the reflexes would do now), ``reflex_action_deg``, ``reflex`` (the behaviour that
    decided), ``b_estimate`` (b̂ of this situation, SPEC §7), ``reached``.

    ## Arguments

    | keyword | meaning |
    |---------|---------|
    | ``world`` | built-in world name, a ``.toml`` path, a :class:`~teseo_bullet.world.World`, or a mapping with the world file's ``text`` and ``name``, as a dataset's manifest stores it (default ``"office"``) |
    | ``start`` | (x, y, heading rad) start pose; default the world's |
    | ``goal`` | (x, y) goal; default the world's |
    | ``sensor_noise`` | scale of the sensors' noise (1 = ``config.sim.sensing``'s, 0 = exact) |
    | ``odometry_noise`` | scale of the odometry noise (1 = ``config.odometry``'s, 0 = exact) |
    | ``render_mode`` | ``None``, ``"rgb_array"`` (headless camera image) or ``"human"`` (PyBullet GUI; needs a display) |
    | ``config`` | an :class:`OfficeEnvConfig`, or its plain dict (a manifest's ``config.env``) |

    The mapping forms are JSON-ready, so an env spec holding them can be stored (a Minari
    export does: ``docs/export.md``) and ``gym.make`` rebuilds the same env from it.

    ``reset(seed=..., options=...)``: options may give ``start`` (x, y, heading), or
    ``random_start=True`` (a free, reachable start in ``config.start_region``, uniform heading),
    and ``goal`` (x, y). The seed spawns three independent Generators: start sampling, sensor
    noise, odometry noise. Same seed and same actions give identical observations, bit for bit.

    Every argument and option is checked before anything is built or moved, and a mistake
    raises :class:`~teseo_bullet.errors.ConfigError` (or ``WorldError`` for a world file) in
    one line: a seed outside [0, 2**63 − 1], a start or goal outside the world's bounds or
    closer than the robot's radius to an obstacle (as a world file's), ``random_start`` that is
    not a bool or given with ``start``, a world without ``config.start_region`` for random starts.
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 4}

    def __init__(
        self,
        world: str | Path | World = "office",
        start: tuple[float, float, float] | None = None,
        goal: tuple[float, float] | None = None,
        sensor_noise: float = 1.0,
        odometry_noise: float = 1.0,
        render_mode: str | None = None,
        config: OfficeEnvConfig | None = None,
    ) -> None:
        super().__init__()
        if isinstance(config, Mapping):
            config = OfficeEnvConfig.from_dict(config)
        self.config = OfficeEnvConfig() if config is None else config
        if not isinstance(self.config, OfficeEnvConfig):
            raise ConfigError(f"OfficeEnv: config must be an OfficeEnvConfig, got {type(config).__name__}")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ConfigError(f"OfficeEnv: render_mode must be None, 'rgb_array' or 'human', got {render_mode!r}")
        if render_mode == "human" and not _has_display():
            raise ConfigError("OfficeEnv: render_mode='human' needs a display (DISPLAY is not set); use 'rgb_array'")
        for name, value in (("sensor_noise", sensor_noise), ("odometry_noise", odometry_noise)):
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
                raise ConfigError(f"OfficeEnv: {name} must be a finite number >= 0, got {value!r}")
        self.render_mode = render_mode
        self.world = world if isinstance(world, World) else _world_from_mapping(world) if isinstance(world, Mapping) \
            else load_world(world)
        self._start = None if start is None else self._pose_option(start, "start")
        self._goal_default = None if goal is None else self._goal_option(goal, "goal")
        self.sensor_noise = float(sensor_noise)
        self.odometry_noise = float(odometry_noise)

        sim_cfg = self.config.sim
        sensing = sim_cfg.sensing
        sim_cfg = replace(sim_cfg, sensing=replace(
            sensing, ir_noise_std=sensing.ir_noise_std * self.sensor_noise,
            sonar_noise_rel=min(1.0, sensing.sonar_noise_rel * self.sensor_noise)))
        odo = self.config.odometry
        self._odometry_config = replace(odo, distance_noise_rel=min(1.0, odo.distance_noise_rel * self.odometry_noise),
                                        heading_noise_deg=min(180.0, odo.heading_noise_deg * self.odometry_noise))
        self._situation_config = self.config.situation

        self.observation_space = spaces.Box(0.0, 1.0, shape=(N_SITUATION,), dtype=np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)

        from teseo_bullet.sim.simulation import Simulation  # the only pybullet user

        self._sim = Simulation(self.world, sim_cfg, gui=(render_mode == "human"))
        self._reflexes = Reflexes(self.config.reflexes, self._situation_config)
        self._odometry = None
        self._goal = self.world.goal
        self._obs: np.ndarray | None = None
        self._info: dict[str, Any] = {}

    # -- helpers ---------------------------------------------------------------------------

    def _pose_option(self, value: Any, key: str) -> tuple[float, float, float]:
        try:
            x, y, h = (float(v) for v in value)
        except (TypeError, ValueError, OverflowError):
            raise ConfigError(f"OfficeEnv: {key} must be (x, y, heading), got {value!r}") from None
        if not all(math.isfinite(v) for v in (x, y, h)):
            raise ConfigError(f"OfficeEnv: {key} must be finite, got {value!r}")
        self._check_in_world(key, lambda: self.world.with_start((x, y, h)))
        return (x, y, h)

    def _goal_option(self, value: Any, key: str) -> tuple[float, float]:
        try:
            x, y = (float(v) for v in value)
        except (TypeError, ValueError, OverflowError):
            raise ConfigError(f"OfficeEnv: {key} must be (x, y), got {value!r}") from None
        if not (math.isfinite(x) and math.isfinite(y)):
            raise ConfigError(f"OfficeEnv: {key} must be finite, got {value!r}")
        self._check_in_world(key, lambda: self.world.with_goal((x, y)))
        return (x, y)

    @staticmethod
    def _check_in_world(key: str, check: Any) -> None:
        # inside the bounds and the robot's disc clear of every obstacle, as in a world file
        try:
            check()
        except WorldError as exc:
            raise ConfigError(f"OfficeEnv: {key}: {exc}") from None

    def _goal_vector(self) -> tuple[float, float]:
        """Odometric (distance, world bearing) from the robot to the goal."""
        p = self._odometry.pose
        dx, dy = self._goal[0] - p.x, self._goal[1] - p.y
        return math.hypot(dx, dy), math.atan2(dy, dx)

    def _contact_directions(self, bumpers: int) -> tuple[float, ...]:
        """The pressed bumper arcs' directions, degrees relative to the odometric goal direction.

        The base does not turn (only the steer and the turret do), so arc k always faces
        world angle k · 360° / arcs.
        """
        if not bumpers:
            return ()
        n = self.config.sim.sensing.bumper_arcs
        _, bearing = self._goal_vector()
        return tuple(math.degrees(wrap_angle(2.0 * math.pi * k / n - bearing)) for k in range(n) if bumpers >> k & 1)

    def _odometric_turret(self) -> float:
        # The turret encoder is read relative to the steer: the odometric heading error
        # applies to both alike.
        true = self._sim.true_pose()
        return wrap_angle(self._odometry.pose.heading + (self._sim.turret_angle() - true.heading))

    def _observe(self, alpha_deg: float, outcome: Any | None) -> tuple[np.ndarray, float, dict[str, Any]]:
        readings = self._sim.sense(self._sensor_rng)
        d, _ = self._goal_vector()
        x = situation(readings.ir, readings.sonar, d, self._situation_config)
        min_range = float(min(np.min(readings.ir), np.min(readings.sonar)))
        rc = self.config.reinforcement
        facing = facing_min_range(readings.ir, readings.sonar, alpha_deg, rc)
        collision = bool(outcome.collision) if outcome is not None else False
        emergency = bool(outcome.emergency) if outcome is not None else False
        bumpers = int(outcome.bumpers) if outcome is not None else int(readings.bumpers)
        z = reinforcement(alpha_deg, facing, collision, emergency, rc)
        x_reflexes = x
        if self.config.reflexes_noiseless:
            clean = self._sim.sense(None)
            x_reflexes = situation(clean.ir, clean.sonar, d, self._situation_config)
        proposal = self._reflexes.propose(x_reflexes, d)
        true = self._sim.true_pose()
        odo = self._odometry.pose
        reached = math.hypot(true.x - self._goal[0], true.y - self._goal[1]) <= self.world.goal_radius
        info = {
            "x": true.x, "y": true.y, "heading": true.heading,
            "odo_x": odo.x, "odo_y": odo.y, "odo_heading": odo.heading,
            "goal_x": float(self._goal[0]), "goal_y": float(self._goal[1]), "goal_distance": d,
            "t": float(self._sim.time),
            "collision": collision, "emergency": emergency, "bumpers": bumpers, "min_range": min_range, "facing_range": facing,
            "reflex_action": proposal.action_deg / 180.0, "reflex_action_deg": proposal.action_deg,
            "reflex": proposal.behaviour,
            "b_estimate": b_estimate(d, float(x[SONAR_SLICE][0]), rc, front_range_m=float(readings.sonar[0])),
            "reached": reached,
        }
        if self.config.hide_from_agent != "none":
            x = x.copy()
            x[HIDDEN_RANGES[self.config.hide_from_agent]] = 1.0
        return x, z, info

    # -- Gymnasium API ---------------------------------------------------------------------

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        # every input checked before anything changes (Gymnasium's own seed error is a traceback)
        if seed is not None:
            if isinstance(seed, (bool, np.bool_)) or not isinstance(seed, (int, np.integer)) or not 0 <= seed < 2**63:
                raise ConfigError(f"OfficeEnv.reset: seed must be None or an integer from 0 to 2**63 - 1, got {seed!r}")
            seed = int(seed)
        if options is not None and not isinstance(options, dict):
            raise ConfigError(f"OfficeEnv.reset: options must be a dict or None, got {type(options).__name__}")
        options = dict(options or {})
        unknown = sorted(set(options) - {"start", "random_start", "goal"}, key=repr)
        if unknown:
            raise ConfigError(f"OfficeEnv.reset: unknown option {unknown[0]!r} (known: goal, random_start, start)")
        if not isinstance(options.get("random_start", False), (bool, np.bool_)):
            raise ConfigError(f"OfficeEnv.reset: random_start must be True or False, got {options['random_start']!r}")
        if options.get("random_start") and "start" in options:
            raise ConfigError("OfficeEnv.reset: give either start or random_start, not both")
        if options.get("random_start"):
            self.world.region(self.config.start_region)  # the region random starts come from
        goal = self._goal_option(options["goal"], "goal") if "goal" in options else None
        start = self._pose_option(options["start"], "start") if "start" in options else None
        super().reset(seed=seed)
        # One SeedSequence per episode: from the seed when given, else from the env's own
        # np_random (itself seeded by the first reset), so every episode is reproducible.
        entropy = seed if seed is not None else int(self.np_random.integers(0, 2**63 - 1))
        start_ss, sensor_ss, odo_ss = np.random.SeedSequence(entropy).spawn(3)
        start_rng = np.random.default_rng(start_ss)
        self._sensor_rng = np.random.default_rng(sensor_ss) if self.sensor_noise > 0 else None
        odo_rng = np.random.default_rng(odo_ss) if self.odometry_noise > 0 else None

        self._goal = goal if goal is not None else (
            self._goal_default if self._goal_default is not None else tuple(self.world.goal))
        if options.get("random_start"):
            from teseo_bullet.planning import sample_free_start

            start = sample_free_start(self.world, self.config.start_region, start_rng,
                                      robot_radius=ROBOT_RADIUS + self.config.start_clearance_m)
        elif start is None:
            start = self._start if self._start is not None else tuple(self.world.start)
        pose = Pose(float(start[0]), float(start[1]), wrap_angle(float(start[2])))
        turret = math.atan2(self._goal[1] - pose.y, self._goal[0] - pose.x)
        self._sim.reset(pose, turret)
        from teseo_bullet.sim.odometry import Odometry

        self._odometry = Odometry(pose, self._odometry_config, odo_rng)
        self._reflexes.reset()
        self._obs, _, self._info = self._observe(0.0, None)
        return self._obs.copy(), dict(self._info)

    def step(self, action):
        if self._odometry is None:
            raise RuntimeError("OfficeEnv.step called before reset")
        a = np.asarray(action, dtype=np.float64).reshape(-1)
        if a.size != 1:
            raise ValueError(f"OfficeEnv.step: the action must hold one number (alpha / 180 deg), got shape {np.shape(action)}")
        if not math.isfinite(a[0]):
            raise ValueError(f"OfficeEnv.step: the action must be finite, got {a[0]!r}")
        alpha_deg = float(np.clip(a[0], -1.0, 1.0)) * 180.0

        # SPEC §3: α is relative to the odometric robot→goal vector; steer from the odometric
        # heading; aim the turret at where the goal will be, by odometry, after the move.
        odo = self._odometry.pose
        _, bearing = self._goal_vector()
        heading = bearing + math.radians(alpha_deg)
        steer_delta = wrap_angle(heading - odo.heading)
        s = self.config.step_m
        px, py = odo.x + s * math.cos(heading), odo.y + s * math.sin(heading)
        turret_target = math.atan2(self._goal[1] - py, self._goal[0] - px)
        turret_delta = wrap_angle(turret_target - self._odometric_turret())
        outcome = self._sim.move(steer_delta, turret_delta, s)
        self._odometry.update(steer_delta, outcome.distance)
        after = self._odometry.pose
        self._reflexes.note_action(alpha_deg, stopped=bool(outcome.collision or outcome.emergency),
                                   contacts_deg=self._contact_directions(outcome.bumpers),
                                   moved_m=math.hypot(after.x - odo.x, after.y - odo.y))
        if outcome.distance != s:
            # The move was cut short: turn the turret the rest of the way so that sensor 0
            # faces the goal again (turning in place sweeps no new space, SPEC §3).
            _, bearing = self._goal_vector()
            rest = wrap_angle(bearing - self._odometric_turret())
            if abs(rest) > 1e-9:
                self._sim.move(0.0, rest, 0.0)

        self._obs, z, self._info = self._observe(alpha_deg, outcome)
        terminated = bool(self._info["reached"])
        if self.render_mode == "human":
            self.render()
        return self._obs.copy(), float(z), terminated, False, dict(self._info)

    def render(self):
        if self.render_mode == "rgb_array":
            return self._sim.render_rgb(self.config.render_width, self.config.render_height)
        return None

    def close(self) -> None:
        sim = getattr(self, "_sim", None)
        if sim is not None:
            sim.close()
            self._sim = None
