"""Generalisation maps computed offline from a controller snapshot and the probe grid.

The probe grid (``probe.parquet``) holds, for every free location of a grid over the office
and the first part of the corridor, the 40-vector sensed there with the turret facing the goal.
Feeding those situations to :meth:`Controller.greedy` tells what the learned controller would
do at each location without moving a simulated robot: no simulator is imported here.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Protocol

import numpy as np
import pandas as pd

#: The 40 situation columns, in the order of the 40-vector (SPEC §4).
SITUATION_COLUMNS: tuple[str, ...] = (
    *(f"ir_{k:02d}" for k in range(16)),
    *(f"sonar_{k:02d}" for k in range(16)),
    *(f"goal_{k}" for k in range(8)),
)


class _GreedyController(Protocol):
    def greedy(self, X: np.ndarray) -> Any: ...


def probe_situations(probe: pd.DataFrame) -> np.ndarray:
    """The probe rows' 40-vectors as one contiguous ``(N, 40)`` float64 array."""
    missing = [c for c in SITUATION_COLUMNS if c not in probe.columns]
    if missing:
        raise KeyError(f"probe table lacks situation column(s) {missing[:3]}{'...' if len(missing) > 3 else ''}")
    return np.ascontiguousarray(probe.loc[:, list(SITUATION_COLUMNS)].to_numpy(np.float64))


def _select_goal(probe: pd.DataFrame, goal_id: int | None) -> pd.DataFrame:
    if goal_id is None or "goal_id" not in probe.columns:
        return probe
    chosen = probe[probe["goal_id"] == goal_id]
    if chosen.empty:
        raise KeyError(f"probe table has no locations for goal_id {goal_id} (it has {sorted(probe['goal_id'].unique().tolist())})")
    return chosen


def situation_action_map(controller: _GreedyController, probe: pd.DataFrame, *, goal_id: int | None = 0) -> pd.DataFrame:
    """The greedy move of ``controller`` at every probe location (paper fig 10).

    The controller's action α is relative to the direction from the robot to the goal, so its
    world direction is the probe's ``goal_bearing`` + α. Returns one row per location with
    ``x``, ``y``, ``goal_bearing`` (rad), ``module`` (−1 where the reflexes would act),
    ``reflex`` (bool), ``prototype_deg``, ``mu_deg``, ``action_deg`` (= prototype + μ),
    ``direction`` (rad, world frame) and the unit vector ``u``, ``v`` along it (``nan`` where
    the reflexes act, since their move depends on their own memory, not on the network).
    ``attrs["goal"]`` holds the probe's goal (x, y).
    """
    p = _select_goal(probe, goal_id)
    g = controller.greedy(probe_situations(p))
    module = np.asarray(g.module, dtype=np.int64)
    prototype = np.asarray(g.prototype_deg, dtype=np.float64)
    mu = np.asarray(g.mu_deg, dtype=np.float64)
    action = np.asarray(g.action_deg, dtype=np.float64)
    reflex = module < 0
    bearing = p["goal_bearing"].to_numpy(np.float64)
    direction = np.where(reflex, np.nan, bearing + np.radians(action))
    out = pd.DataFrame(
        {
            "x": p["x"].to_numpy(np.float64),
            "y": p["y"].to_numpy(np.float64),
            "goal_bearing": bearing,
            "module": module,
            "reflex": reflex,
            "prototype_deg": np.where(reflex, np.nan, prototype),
            "mu_deg": np.where(reflex, np.nan, mu),
            "action_deg": np.where(reflex, np.nan, action),
            "direction": direction,
            "u": np.cos(direction),
            "v": np.sin(direction),
        }
    )
    if {"goal_x", "goal_y"} <= set(p.columns) and len(p):
        out.attrs["goal"] = (float(p["goal_x"].iloc[0]), float(p["goal_y"].iloc[0]))
    return out


def module_territories(
    controllers: Mapping[int, _GreedyController], probe: pd.DataFrame, *, goal_id: int | None = 0
) -> pd.DataFrame:
    """Which module wins at every probe location, for several snapshots (e.g. one per trial).

    ``controllers`` maps a label (the trial number) to a controller. Returns the long table
    ``trial``, ``x``, ``y``, ``module`` (−1 where the reflexes act), one block per snapshot in
    the mapping's order.
    """
    p = _select_goal(probe, goal_id)
    X = probe_situations(p)
    xs = p["x"].to_numpy(np.float64)
    ys = p["y"].to_numpy(np.float64)
    parts = []
    for label, controller in controllers.items():
        module = np.asarray(controller.greedy(X).module, dtype=np.int64)
        parts.append(pd.DataFrame({"trial": np.full(len(xs), int(label), dtype=np.int64), "x": xs, "y": ys, "module": module}))
    if not parts:
        return pd.DataFrame({"trial": [], "x": [], "y": [], "module": []})
    return pd.concat(parts, ignore_index=True)


def territory_shares(territories: pd.DataFrame) -> pd.DataFrame:
    """Per snapshot: how many probe locations the network covers, and by how many modules.

    Columns ``trial``, ``locations``, ``network_share`` (share of locations where a module wins),
    ``modules_seen`` (distinct winning modules).
    """
    rows = []
    for trial, t in territories.groupby("trial", sort=False):
        won = t["module"] >= 0
        rows.append(
            {
                "trial": int(trial),
                "locations": len(t),
                "network_share": float(won.mean()) if len(t) else float("nan"),
                "modules_seen": int(t.loc[won, "module"].nunique()),
            }
        )
    return pd.DataFrame(rows, columns=["trial", "locations", "network_share", "modules_seen"])
