"""Angles in degrees, wrapped the one way the whole package wraps them."""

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
