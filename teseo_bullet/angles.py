"""Angles in degrees, wrapped the one way the whole package wraps them, and the 16 directions.

The robot senses, and the reflexes and the learner act, along 16 directions 22.5° apart
(paper): direction k points k · 22.5° counter-clockwise from the goal direction.
"""

from __future__ import annotations

from typing import overload

import numpy as np


@overload
def wrap_deg(angle: np.ndarray) -> np.ndarray: ...
@overload
def wrap_deg(angle: float) -> float: ...
def wrap_deg(angle: float | np.ndarray) -> float | np.ndarray:
    """An angle in degrees wrapped to [−180, 180): an array elementwise, a number as a float."""
    if isinstance(angle, np.ndarray):
        return np.mod(angle + 180.0, 360.0) - 180.0
    return float((angle + 180.0) % 360.0 - 180.0)


#: the sensor directions, which are also the reflexes' and the learner's prototypical actions (paper)
N_DIRECTIONS = 16
DIRECTION_STEP_DEG = 360.0 / N_DIRECTIONS  # 22.5°
#: direction k as an action, wrapped to [−180, 180)
DIRECTIONS_DEG = wrap_deg(np.arange(N_DIRECTIONS) * DIRECTION_STEP_DEG)


def direction_index(angle_deg: float) -> int:
    """Index of the direction nearest to ``angle_deg`` (relative to the goal)."""
    return int(round(float(angle_deg) / DIRECTION_STEP_DEG)) % N_DIRECTIONS
