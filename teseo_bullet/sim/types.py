"""The values the simulation layer hands out: poses, sensor readings, motion outcomes (pure)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


def wrap_angle(a: float) -> float:
    """The angle a (rad) wrapped into [-pi, pi)."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@dataclass(frozen=True)
class Pose:
    """A planar pose in the world frame: x, y in metres, heading (= steer angle) in rad, CCW from +x."""

    x: float
    y: float
    heading: float


@dataclass(frozen=True)
class Readings:
    """One sensing event."""

    ir: np.ndarray  # (16,) m from the robot's surface, ir_00 (turret front) first, CCW; max range when nothing
    sonar: np.ndarray  # (16,) m, same order
    bumpers: int  # 20-bit mask of arcs in contact now (bit k = arc k, arc 0 centred on world +x, CCW)


@dataclass(frozen=True)
class MotionOutcome:
    """What one call of :meth:`Simulation.move` did."""

    distance: float  # m actually translated along the heading (net, after any retraction)
    collision: bool  # any bumper fired during the step
    emergency: bool  # the emergency routine stopped the step
    bumpers: int  # OR of all bumper masks seen during the step
    elapsed: float  # simulated seconds the step took (steer + translate + retract)
