"""The simulation layer: the only part of teseo_bullet that imports pybullet.

The pure pieces (configs, poses, readings, odometry) import without pybullet; ``Simulation``
is loaded on first use.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from teseo_bullet.sim.config import MotionConfig, OdometryConfig, RobotConfig, SensingConfig, SimConfig
from teseo_bullet.sim.odometry import Odometry
from teseo_bullet.sim.types import MotionOutcome, Pose, Readings, wrap_angle

if TYPE_CHECKING:
    from teseo_bullet.sim.simulation import Simulation

__all__ = ["MotionConfig", "MotionOutcome", "Odometry", "OdometryConfig", "Pose", "Readings", "RobotConfig",
           "SensingConfig", "SimConfig", "Simulation", "wrap_angle"]


def __getattr__(name: str) -> Any:
    if name == "Simulation":
        from teseo_bullet.sim.simulation import Simulation

        return Simulation
    raise AttributeError(f"module 'teseo_bullet.sim' has no attribute {name!r}")
