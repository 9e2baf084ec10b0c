"""teseo_bullet.angles: the one wrap of angles in degrees."""

from __future__ import annotations

import numpy as np

from teseo_bullet.angles import wrap_deg


def test_wrap_deg_on_numbers_and_arrays():
    assert wrap_deg(180.0) == -180.0 and wrap_deg(-180.0) == -180.0
    assert wrap_deg(540.5) == -179.5 and wrap_deg(-190.0) == 170.0 and wrap_deg(22.5) == 22.5
    assert type(wrap_deg(np.float64(200.0))) is float and wrap_deg(np.float64(200.0)) == -160.0
    out = wrap_deg(np.array([0.0, 359.0, -361.0, 720.0]))
    assert isinstance(out, np.ndarray) and out.tolist() == [0.0, -1.0, -1.0, 0.0]
