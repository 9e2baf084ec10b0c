"""Configuration of the simulated Nomad 200: robot limits, sensing, motion, odometry.

One small frozen dataclass per component, validated on construction, nested into
:class:`SimConfig`. Every field says its unit and where its default comes from: **(paper)**
for the chapter's figures (via SPEC section 2-3), **(ours)** for a choice of this project,
explained in ``docs/robot.md``. Angles are stored in degrees when the name ends in ``_deg``
(they are written into dataset metadata, where degrees read better); the code uses the
radian properties. Pure Python: importing this never imports pybullet.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, fields
from typing import Any

from teseo_bullet.errors import ConfigError


def _check(cls_name: str, name: str, value: float, lo: float | None = None, hi: float | None = None,
           *, lo_open: bool = False) -> None:
    if not isinstance(value, (int, float)) or isinstance(value, bool) or not math.isfinite(value):
        raise ConfigError(f"{cls_name}.{name}: expected a finite number, got {value!r}")
    if lo is not None and (value < lo or (lo_open and value == lo)):
        raise ConfigError(f"{cls_name}.{name}: must be {'>' if lo_open else '>='} {lo}, got {value!r}")
    if hi is not None and value > hi:
        raise ConfigError(f"{cls_name}.{name}: must be <= {hi}, got {value!r}")


@dataclass(frozen=True)
class RobotConfig:
    """The robot description and its motor limits."""

    urdf: str = ""  # path of the URDF; "" = the shipped urdf/nomad200.urdf
    max_speed: float = 0.51  # m/s, translate cap (paper, Nomad command cap)
    cruise_speed: float = 0.3  # m/s, translation speed of a decision step (ours, SPEC §2)
    max_accel: float = 0.76  # m/s^2, translate acceleration (paper)
    max_turn_rate_deg: float = 45.0  # deg/s, steer and turret caps (paper)
    max_turn_accel_deg: float = 30.0  # deg/s^2, steer and turret accelerations (paper)

    def __post_init__(self) -> None:
        n = type(self).__name__
        if not isinstance(self.urdf, str):
            raise ConfigError(f"{n}.urdf: expected a path string, got {self.urdf!r}")
        _check(n, "max_speed", self.max_speed, 0.0, lo_open=True)
        _check(n, "cruise_speed", self.cruise_speed, 0.0, self.max_speed, lo_open=True)
        _check(n, "max_accel", self.max_accel, 0.0, lo_open=True)
        _check(n, "max_turn_rate_deg", self.max_turn_rate_deg, 0.0, lo_open=True)
        _check(n, "max_turn_accel_deg", self.max_turn_accel_deg, 0.0, lo_open=True)

    @property
    def max_turn_rate(self) -> float:
        """rad/s."""
        return math.radians(self.max_turn_rate_deg)

    @property
    def max_turn_accel(self) -> float:
        """rad/s^2."""
        return math.radians(self.max_turn_accel_deg)


@dataclass(frozen=True)
class SensingConfig:
    """The 16 infrared and 16 sonar range sensors and the 20 bumper arcs."""

    ir_max_range: float = 0.6  # m from the robot's surface (paper: 0-0.6 m)
    ir_noise_std: float = 0.01  # m, Gaussian, absolute (ours: "noisy" in the paper)
    sonar_min_range: float = 0.15  # m (paper, Polaroid 6500); nearer echoes read as this
    sonar_max_range: float = 6.5  # m (paper)
    sonar_noise_rel: float = 0.01  # Gaussian std as a fraction of the range (paper: ~1%)
    sonar_cone_deg: float = 25.0  # full beam width (ours; no cited figure)
    sonar_rays: int = 5  # rays per sonar cone, evenly spread over the cone, odd so one is on axis (ours)
    specular_max_incidence_deg: float = 60.0  # sonar returns beyond this incidence are lost (ours)
    ray_start_offset: float = 0.0  # m past the sensor where rays start (ours; the robot is excluded by collision filter)
    bumper_arcs: int = 20  # arcs of 360/20 = 18 deg, arc 0 centred on world +x (paper: 20 bumpers)
    bumper_contact_tolerance: float = 0.001  # m: a contact point this close or closer presses a bumper (ours)

    def __post_init__(self) -> None:
        n = type(self).__name__
        _check(n, "ir_max_range", self.ir_max_range, 0.0, lo_open=True)
        _check(n, "ir_noise_std", self.ir_noise_std, 0.0)
        _check(n, "sonar_min_range", self.sonar_min_range, 0.0)
        _check(n, "sonar_max_range", self.sonar_max_range, self.sonar_min_range, lo_open=True)
        _check(n, "sonar_noise_rel", self.sonar_noise_rel, 0.0, 1.0)
        _check(n, "sonar_cone_deg", self.sonar_cone_deg, 0.0, 90.0)
        if not isinstance(self.sonar_rays, int) or isinstance(self.sonar_rays, bool) or self.sonar_rays < 1 \
                or self.sonar_rays % 2 == 0:
            raise ConfigError(f"{n}.sonar_rays: expected an odd integer >= 1, got {self.sonar_rays!r}")
        _check(n, "specular_max_incidence_deg", self.specular_max_incidence_deg, 0.0, 90.0)
        _check(n, "ray_start_offset", self.ray_start_offset, 0.0, min(self.ir_max_range, self.sonar_min_range))
        if not isinstance(self.bumper_arcs, int) or isinstance(self.bumper_arcs, bool) or not 1 <= self.bumper_arcs <= 62:
            raise ConfigError(f"{n}.bumper_arcs: expected an integer in [1, 62], got {self.bumper_arcs!r}")
        _check(n, "bumper_contact_tolerance", self.bumper_contact_tolerance, 0.0)

    @property
    def sonar_cone(self) -> float:
        """rad."""
        return math.radians(self.sonar_cone_deg)

    @property
    def specular_max_incidence(self) -> float:
        """rad."""
        return math.radians(self.specular_max_incidence_deg)


@dataclass(frozen=True)
class MotionConfig:
    """How a decision step is simulated: physics rate, the emergency routine."""

    physics_rate_hz: float = 128.0  # substeps per simulated second (ours: a power of two, see docs/robot.md)
    check_substeps: int = 12  # substeps between emergency checks: 12/128 s = 10.7 Hz >= 10 Hz (ours, SPEC §3)
    safety_distance: float = 0.15  # m from the robot's surface (ours, SPEC §3)
    front_half_angle_deg: float = 45.0  # a sensor within this of the travel direction faces it (ours)
    # Sensors beyond front_half_angle_deg and within this of the travel direction also guard a
    # move, but only through hit points inside the path the disc sweeps (nearer the travel line
    # than the robot's radius plus side_margin, and ahead): the corner a side would graze (ours;
    # 0 = off).
    side_half_angle_deg: float = 0.0
    side_margin: float = 0.0  # m (ours)
    # A pressed bumper arc stops a move only if its centre is less than this off the travel
    # direction; a contact behind or beside never stops a move away from it (ours; 180 = every arc).
    bumper_stop_half_angle_deg: float = 90.0
    # A facing reading under the safety distance stops a move only if the move brings it
    # nearer: it must have fallen by more than this since the move began (ours). Moving along
    # or away from something already within the safety distance is never stopped by it;
    # 0 < tolerance keeps ray round-off from tripping a parallel move. None: any facing
    # reading under the safety distance stops the move (the literal rule).
    approach_tolerance: float | None = 0.002
    # Before a move starts, the approach rule reads the facing rays from this far ahead along
    # the travel direction: a move into something already nearer than the safety distance is
    # refused before it begins, a move along or away from it is not (ours).
    approach_probe: float = 0.01
    max_retract: float = 0.25  # m, the most the emergency routine backs off in one step (ours, SPEC §3)
    retract_margin: float = 0.02  # m retracted past the safety distance, so the robot ends clear (ours)
    minor_axis_force: float = 0.05  # force floor of the lesser prismatic axis, fraction of the major (ours)
    solver_iterations: int = 10  # PyBullet constraint-solver iterations per substep (ours)

    def __post_init__(self) -> None:
        n = type(self).__name__
        _check(n, "physics_rate_hz", self.physics_rate_hz, 30.0, 2000.0)
        if not isinstance(self.check_substeps, int) or isinstance(self.check_substeps, bool) or self.check_substeps < 1:
            raise ConfigError(f"{n}.check_substeps: expected an integer >= 1, got {self.check_substeps!r}")
        if self.physics_rate_hz / self.check_substeps < 10.0 - 1e-9:
            raise ConfigError(f"{n}.check_substeps: the emergency check must run at >= 10 Hz, "
                              f"got {self.physics_rate_hz / self.check_substeps:.3g} Hz "
                              f"({self.check_substeps} substeps at {self.physics_rate_hz:g} Hz)")
        _check(n, "safety_distance", self.safety_distance, 0.0, lo_open=True)
        _check(n, "front_half_angle_deg", self.front_half_angle_deg, 0.0, 180.0)
        _check(n, "side_half_angle_deg", self.side_half_angle_deg, 0.0, 180.0)
        _check(n, "side_margin", self.side_margin, 0.0)
        _check(n, "bumper_stop_half_angle_deg", self.bumper_stop_half_angle_deg, 0.0, 180.0, lo_open=True)
        if self.approach_tolerance is not None:
            _check(n, "approach_tolerance", self.approach_tolerance, 0.0, self.safety_distance)
        _check(n, "approach_probe", self.approach_probe, 0.0, self.safety_distance, lo_open=True)
        _check(n, "max_retract", self.max_retract, 0.0)
        _check(n, "retract_margin", self.retract_margin, 0.0)
        _check(n, "minor_axis_force", self.minor_axis_force, 0.0, 1.0, lo_open=True)
        if not isinstance(self.solver_iterations, int) or isinstance(self.solver_iterations, bool) \
                or self.solver_iterations < 1:
            raise ConfigError(f"{n}.solver_iterations: expected an integer >= 1, got {self.solver_iterations!r}")

    @property
    def dt(self) -> float:
        """Seconds per physics substep."""
        return 1.0 / self.physics_rate_hz

    @property
    def front_half_angle(self) -> float:
        """rad."""
        return math.radians(self.front_half_angle_deg)

    @property
    def bumper_stop_half_angle(self) -> float:
        """rad."""
        return math.radians(self.bumper_stop_half_angle_deg)


@dataclass(frozen=True)
class OdometryConfig:
    """Dead-reckoning noise (SPEC §3: configurable, small, seeded)."""

    distance_noise_rel: float = 0.01  # std of the translated distance, fraction of it (ours)
    heading_noise_deg: float = 0.5  # std of the heading error added per step, deg (ours)

    def __post_init__(self) -> None:
        n = type(self).__name__
        _check(n, "distance_noise_rel", self.distance_noise_rel, 0.0, 1.0)
        _check(n, "heading_noise_deg", self.heading_noise_deg, 0.0, 180.0)

    @property
    def heading_noise(self) -> float:
        """rad."""
        return math.radians(self.heading_noise_deg)


@dataclass(frozen=True)
class SimConfig:
    """Everything the simulation layer needs, nested (written whole into dataset metadata)."""

    robot: RobotConfig = field(default_factory=RobotConfig)
    sensing: SensingConfig = field(default_factory=SensingConfig)
    motion: MotionConfig = field(default_factory=MotionConfig)
    floor: bool = True  # draw a floor plane (visual only: the robot rides on its prismatic joints)

    def __post_init__(self) -> None:
        for f, cls in (("robot", RobotConfig), ("sensing", SensingConfig), ("motion", MotionConfig)):
            if not isinstance(getattr(self, f), cls):
                raise ConfigError(f"SimConfig.{f}: expected a {cls.__name__}, got {type(getattr(self, f)).__name__}")
        if not isinstance(self.floor, bool):
            raise ConfigError(f"SimConfig.floor: expected true or false, got {self.floor!r}")

    def to_dict(self) -> dict[str, Any]:
        """Plain nested dict (for JSON metadata)."""
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> SimConfig:
        """Inverse of :meth:`to_dict`; unknown keys raise :class:`ConfigError` naming them."""
        parts: dict[str, Any] = {}
        sub = {"robot": RobotConfig, "sensing": SensingConfig, "motion": MotionConfig}
        for key, value in data.items():
            if key in sub:
                parts[key] = flat_from_dict(sub[key], value, f"SimConfig.{key}")
            elif key == "floor":
                parts[key] = value
            else:
                raise ConfigError(f"SimConfig: unknown key {key!r} (known: robot, sensing, motion, floor)")
        return cls(**parts)


def flat_from_dict(cls: type, data: dict[str, Any], where: str) -> Any:
    """``cls(**data)`` for a configuration dataclass of plain fields; an unknown key raises
    :class:`ConfigError` naming ``where`` and the known keys."""
    allowed = {f.name for f in fields(cls)}
    unknown = sorted(set(data) - allowed)
    if unknown:
        raise ConfigError(f"{where}: unknown key {unknown[0]!r} (known: {', '.join(sorted(allowed))})")
    return cls(**data)
