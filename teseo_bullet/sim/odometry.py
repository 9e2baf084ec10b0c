"""Dead reckoning: the robot's own estimate of its pose, integrated with seeded noise (pure numpy).

The Nomad's odometry counts the steer encoder and the translate encoder. We integrate the
same two quantities a decision step produces, the steer change and the distance actually
translated (the simulation reports it, as the wheel encoders would), each corrupted by small
Gaussian noise from the Generator given at construction (SPEC §3). The heading error
accumulates, so the position estimate drifts the way dead reckoning does.
"""

from __future__ import annotations

import math

import numpy as np

from teseo_bullet.sim.config import OdometryConfig
from teseo_bullet.sim.types import Pose, wrap_angle

__all__ = ["Odometry", "OdometryConfig"]


class Odometry:
    """Integrates steer changes and translated distances into an odometric pose."""

    def __init__(self, pose: Pose, config: OdometryConfig = OdometryConfig(),
                 rng: np.random.Generator | None = None) -> None:
        if not isinstance(config, OdometryConfig):
            raise TypeError(f"config must be an OdometryConfig, got {type(config).__name__}")
        self.config = config
        self._rng = rng
        self.pose = Pose(float(pose.x), float(pose.y), wrap_angle(float(pose.heading)))

    def update(self, steer_delta: float, distance: float) -> Pose:
        """Apply one step: steer by ``steer_delta`` rad, then translate ``distance`` m; return the new pose.

        Noise is drawn only when its std is non-zero, and always in the same order
        (heading, then distance), so a zero-noise odometry is exact and same-seed runs agree.
        """
        heading = self.pose.heading + float(steer_delta)
        d = float(distance)
        if self._rng is not None:
            if self.config.heading_noise > 0.0:
                heading += self.config.heading_noise * float(self._rng.standard_normal())
            if self.config.distance_noise_rel > 0.0:
                d *= 1.0 + self.config.distance_noise_rel * float(self._rng.standard_normal())
        heading = wrap_angle(heading)
        self.pose = Pose(self.pose.x + d * math.cos(heading), self.pose.y + d * math.sin(heading), heading)
        return self.pose
