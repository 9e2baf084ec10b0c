"""Situation-action and module-territory maps of hand-built controllers (no simulator)."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from teseo_bullet.analysis import maps
from teseo_bullet.learner import Controller

PROTOTYPE_DEG = 45.0
WEIGHT_DEG = 8.0
CENTRE = np.full(40, 0.5)


def _probe(n: int = 12) -> pd.DataFrame:
    """A row of locations; the first half senses a situation 0.1 from CENTRE, the rest 0.6 away."""
    rows = []
    for i in range(n):
        x, y = 0.25 * i, 1.0 + 0.1 * i
        situation = CENTRE.copy()
        situation[0] += 0.1 if i < n // 2 else 0.6
        row = {"goal_id": 0, "x": x, "y": y, "goal_x": 5.0, "goal_y": 4.0, "goal_bearing": math.atan2(4.0 - y, 5.0 - x)}
        row.update(dict(zip(maps.SITUATION_COLUMNS, situation, strict=True)))
        rows.append(row)
    return pd.DataFrame(rows)


def _one_module() -> Controller:
    return Controller.from_arrays(
        centres=CENTRE[None, :], exemplar_module=np.array([0]), weights=np.array([WEIGHT_DEG]),
        b=np.array([-5.0]), d=np.array([0.4]), c=np.array([0]), pa_deg=np.array([PROTOTYPE_DEG]),
    )


def test_one_module_points_along_its_prototype_plus_mu_where_its_exemplar_is_active():
    probe = _probe()
    sa = maps.situation_action_map(_one_module(), probe)
    active = np.arange(len(probe)) < len(probe) // 2
    # a = 1 - (0.1 / 0.4)**2 = 0.9375 inside the field (quadratic, the default), so mu = 0.9375 * 8 = 7.5°
    assert sa["module"].tolist() == [0] * 6 + [-1] * 6
    assert sa["reflex"].tolist() == (~active).tolist()
    np.testing.assert_allclose(sa.loc[active, "prototype_deg"], PROTOTYPE_DEG)
    np.testing.assert_allclose(sa.loc[active, "mu_deg"], 7.5, rtol=1e-12)
    np.testing.assert_allclose(sa.loc[active, "action_deg"], 52.5, rtol=1e-12)
    expected = probe["goal_bearing"].to_numpy()[active] + math.radians(52.5)
    np.testing.assert_allclose(sa.loc[active, "direction"], expected, rtol=1e-12)
    np.testing.assert_allclose(sa.loc[active, "u"], np.cos(expected), rtol=1e-12)
    np.testing.assert_allclose(sa.loc[active, "v"], np.sin(expected), rtol=1e-12)
    # where no exemplar is active the reflexes act: no arrow
    assert sa.loc[~active, ["prototype_deg", "mu_deg", "action_deg", "u", "v"]].isna().all().all()
    np.testing.assert_allclose(sa[["x", "y"]].to_numpy(), probe[["x", "y"]].to_numpy())


def test_an_unassigned_exemplar_hands_its_situations_to_the_reflexes():
    probe = _probe()
    probe.loc[0, "ir_01"] += 0.3  # 0.32 from CENTRE (still in module 0's field), 0.3 from the others
    near = probe.loc[:, list(maps.SITUATION_COLUMNS)].to_numpy()[0]
    ctl = Controller.from_arrays(
        centres=np.stack([CENTRE, near]), exemplar_module=np.array([0, -1]), weights=np.array([WEIGHT_DEG, 0.0]),
        b=np.array([-5.0]), d=np.array([0.4]), c=np.array([0]), pa_deg=np.array([PROTOTYPE_DEG]),
    )
    sa = maps.situation_action_map(ctl, probe)
    # location 0 sits on the unassigned exemplar (activation 1 > 0.36 of module 0's), so the
    # reflexes act there; elsewhere module 0's exemplar (0.9375) beats it (1 - (0.3 / 0.4)**2 = 0.4375)
    assert sa["module"].tolist() == [-1] + [0] * 5 + [-1] * 6


def test_goal_id_selects_the_probe_of_one_goal():
    probe = pd.concat([_probe(), _probe().assign(goal_id=1, goal_bearing=0.0)], ignore_index=True)
    sa0 = maps.situation_action_map(_one_module(), probe, goal_id=0)
    sa1 = maps.situation_action_map(_one_module(), probe, goal_id=1)
    assert len(sa0) == len(sa1) == 12
    np.testing.assert_allclose(sa1["direction"].iloc[0], math.radians(52.5))
    with pytest.raises(KeyError):
        maps.situation_action_map(_one_module(), probe, goal_id=2)


def test_module_territories_follow_the_nearest_module_per_snapshot():
    probe = _probe()
    far = CENTRE.copy()
    far[0] += 0.6
    two = Controller.from_arrays(
        centres=np.stack([CENTRE, far]), exemplar_module=np.array([0, 1]), weights=np.zeros(2),
        b=np.array([-5.0, -4.0]), d=np.array([0.4, 0.4]), c=np.array([0, 0]), pa_deg=np.array([0.0, 90.0]),
    )
    t = maps.module_territories({1: _one_module(), 4: two}, probe)
    assert t["trial"].tolist() == [1] * 12 + [4] * 12
    assert t.loc[t["trial"] == 1, "module"].tolist() == [0] * 6 + [-1] * 6
    assert t.loc[t["trial"] == 4, "module"].tolist() == [0] * 6 + [1] * 6
    shares = maps.territory_shares(t)
    assert shares["network_share"].tolist() == [0.5, 1.0]
    assert shares["modules_seen"].tolist() == [1, 2]


def test_probe_without_situation_columns_is_refused():
    with pytest.raises(KeyError, match="ir_00"):
        maps.probe_situations(pd.DataFrame({"x": [0.0]}))
