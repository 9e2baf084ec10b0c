"""stuck_c (ours, off by default): a module used stuck_c times without improvement hands x back to the reflexes."""

from __future__ import annotations

import numpy as np
import pytest

from teseo_bullet.errors import ConfigError
from teseo_bullet.learner import LearnerConfig

from .helpers import FAR, build


def _penalised_step(ctl, x):
    d = ctl.decide(x, 0.0, "move_to_goal", -1.0)
    assert d.source == "network"
    # the next situation is classified by the same module: δ = z < 0, within k_z → penalty
    return ctl.learn(-0.2, x, -1.0)


@pytest.mark.parametrize("stuck_c", [0, 3])
def test_stuck_c_leaves_an_unassigned_exemplar_and_resets_c(stuck_c):
    x = np.array([0.0, 0.0])
    ctl = build([[0.0, 0.0]], [0], [0.0], b=[-1.0], d=[0.4], c=[0], pa_deg=[0.0], sigma_per_c_deg=0.0,
                stuck_c=stuck_c)
    opps = [_penalised_step(ctl, x).opportunity for _ in range(3)]
    if stuck_c == 0:
        assert opps == ["within"] * 3 and int(ctl.c[0]) == 3 and ctl.n_exemplars == 1
    else:
        assert opps == ["within", "within", "stuck"] and int(ctl.c[0]) == 0
        assert ctl.n_exemplars == 2 and int(ctl.exemplar_module[1]) == -1
        np.testing.assert_array_equal(ctl.centres[1], x)
        # next time the unassigned exemplar is the most active: the reflexes act
        assert ctl.decide(x, 0.0, "move_to_goal", -1.0).source == "reflex"
        ctl.learn(-0.2, FAR, -1.0)


@pytest.mark.parametrize("bad", [-1, 1.5, True])
def test_stuck_c_is_validated(bad):
    with pytest.raises(ConfigError, match="stuck_c"):
        LearnerConfig(stuck_c=bad)


@pytest.mark.parametrize("radius, width", [(None, 0.4), ("module", 0.2)])
def test_stuck_exemplar_takes_the_modules_width_when_asked(radius, width):
    # three penalties: d 0.4 → 0.3 → 0.2 (the floor k_d / 2) → 0.2, then c reaches 3
    x = np.array([0.0, 0.0])
    ctl = build([[0.0, 0.0]], [0], [0.0], b=[-1.0], d=[0.4], c=[0], pa_deg=[0.0], sigma_per_c_deg=0.0,
                stuck_c=3, unassigned_radius=radius)
    assert [_penalised_step(ctl, x).opportunity for _ in range(3)][-1] == "stuck"
    assert ctl.d[0] == pytest.approx(0.2) and ctl.radius[1] == pytest.approx(width)
