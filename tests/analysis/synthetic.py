"""A tiny synthetic dataset folder in the agreed layout, written with pyarrow (no simulator).

The steps walk a straight line from the world's start towards its goal with seeded noise, so
their numbers are meaningless but the tables are consistent: each trial's row agrees with its
steps (count, reflex share, clearance, path length, total reinforcement).
"""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from teseo_bullet.experiments.schema import PROBE_SCHEMA, SCHEMA_VERSION, SITUATION_COLUMNS, STEPS_SCHEMA, TRIALS_SCHEMA
from teseo_bullet.planning import free_mask
from teseo_bullet.world import load_world

PAPER_PHASES: tuple[tuple[str, int], ...] = (("learn", 3),)
OBSTACLE_PHASES: tuple[tuple[str, int], ...] = (("learn", 3), ("obstacle", 1), ("after", 1))
GOAL_CHANGE_PHASES: tuple[tuple[str, int], ...] = (("learn", 3), ("goal2", 2), ("goal1", 1))


def _default(field: pa.Field) -> Any:
    """A filler for a column added to the layout after this helper was written."""
    if field.nullable:
        return None
    if pa.types.is_string(field.type):
        return ""
    if pa.types.is_boolean(field.type):
        return False
    return 0


def _table(df: pd.DataFrame, schema: pa.Schema) -> pa.Table:
    # The layout may gain columns (never lose them): fill the ones this helper does not know.
    for field in schema:
        if field.name not in df.columns:
            df[field.name] = _default(field)
    # floats keep NaN as NaN, as the runner's recorder does (pandas would make it null)
    return pa.table([pa.array(df[f.name].to_numpy(), type=f.type, from_pandas=not pa.types.is_floating(f.type))
                     for f in schema], schema=schema)


def synthetic_controller(probe_x: np.ndarray, trial: int, rng: np.random.Generator) -> Any:
    """A hand-built controller with ``trial + 1`` modules whose exemplars sit on probe situations."""
    from teseo_bullet.learner import Controller

    n_modules = trial + 1
    n_ex = min(len(probe_x), 4 * n_modules)
    idx = rng.choice(len(probe_x), size=n_ex, replace=False)
    return Controller.from_arrays(
        centres=probe_x[idx],
        exemplar_module=np.arange(n_ex, dtype=np.int64) % n_modules,
        weights=rng.normal(0.0, 10.0, n_ex),
        b=np.full(n_modules, -5.0),
        d=np.full(n_modules, 0.4),
        c=np.zeros(n_modules, dtype=np.int64),
        pa_deg=22.5 * rng.integers(-7, 9, n_modules),
    )


def _world_entry(name: str) -> dict[str, str]:
    text = load_world(name).to_toml()
    return {"name": name, "source": f"{name}.toml", "sha256": hashlib.sha256(text.encode()).hexdigest(), "text": text}


def write_synthetic_dataset(
    root: Path,
    *,
    runs: int = 2,
    phases: Sequence[tuple[str, int]] = PAPER_PHASES,
    world: str = "office",
    phase_worlds: dict[str, str] | None = None,
    seed: int = 0,
    probe_spacing: float = 0.5,
    snapshots: bool = True,
) -> Path:
    """Write a dataset with ``runs`` runs of ``phases`` (name, trials) into ``root``; return ``root``.

    ``phase_worlds`` names the world of a phase (default: ``world``). With ``snapshots`` each
    trial gets a controller snapshot (``Controller.from_arrays(...).save``) whose exemplars sit
    on probe situations, so the maps have territories to show.
    """
    root.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(seed)
    base = load_world(world)
    phase_worlds = phase_worlds or {}
    names = list(dict.fromkeys([world, *phase_worlds.values()]))
    # The probe grid: free grid points of the world's probe region, random situations.
    xmin, ymin, xmax, ymax = base.region("probe")
    gx, gy = np.meshgrid(np.arange(xmin + 0.25, xmax, probe_spacing), np.arange(ymin + 0.25, ymax, probe_spacing))
    free = free_mask(base, gx[0], gy[:, 0], reachable=True)
    pts = np.column_stack([gx[free], gy[free]])
    goals = [(0, base.goal)] + ([(1, (base.goal[0] - 3.0, base.goal[1]))] if any(p == "goal2" for p, _ in phases) else [])
    # Situations vary smoothly over the floor, so exemplars placed on probe situations win
    # over contiguous patches (plausible territories) rather than isolated points.
    freq = rng.uniform(-0.3, 0.3, (2, 40))
    shift = rng.uniform(0, 2 * math.pi, 40)
    probe_rows = []
    for goal_id, goal in goals:
        for x, y in pts:
            row = {"goal_id": goal_id, "x": x, "y": y, "goal_x": goal[0], "goal_y": goal[1],
                   "goal_bearing": math.atan2(goal[1] - y, goal[0] - x)}
            situation = 0.5 + 0.5 * np.sin(x * freq[0] + y * freq[1] + shift + goal_id)
            row.update({c: v for c, v in zip(SITUATION_COLUMNS, situation, strict=True)})
            probe_rows.append(row)
    probe = pd.DataFrame(probe_rows)
    pq.write_table(_table(probe, PROBE_SCHEMA), root / "probe.parquet")
    probe_x = probe.loc[:, list(SITUATION_COLUMNS)].to_numpy(np.float32).astype(np.float64)

    (root / "steps").mkdir(exist_ok=True)
    trial_rows: list[dict[str, Any]] = []
    snapshot_records: dict[int, list[dict[str, Any]]] = {}
    for run in range(runs):
        snapshot_records[run] = []
        step_rows: list[dict[str, Any]] = []
        trial = 0
        for phase, n in phases:
            for _ in range(n):
                trial += 1
                w = load_world(phase_worlds.get(phase, world))
                goal = w.goal if phase != "goal2" else (w.goal[0] - 3.0, w.goal[1])
                sx, sy = w.start[0], w.start[1]
                n_steps = int(20 - 2 * trial + rng.integers(0, 3))
                frac = np.linspace(0.0, 0.97, n_steps + 1)
                xs = sx + frac * (goal[0] - sx) + rng.normal(0, 0.05, n_steps + 1)
                ys = sy + frac * (goal[1] - sy) + rng.normal(0, 0.05, n_steps + 1)
                reflex = rng.uniform(size=n_steps) < 1.0 / trial
                reward = -rng.uniform(0, 1, n_steps)
                min_range = rng.uniform(0.05, 1.5, n_steps)
                collision = rng.uniform(size=n_steps) < 0.05
                emergency = rng.uniform(size=n_steps) < 0.05
                n_ex = np.cumsum(reflex) + 3 * (trial - 1)
                for k in range(n_steps):
                    row = {
                        "run": run, "trial": trial, "step": k, "phase": phase, "t": 1.2 * k,
                        "x": xs[k], "y": ys[k], "heading": math.atan2(goal[1] - sy, goal[0] - sx),
                        "odo_x": xs[k], "odo_y": ys[k], "odo_heading": 0.0, "goal_x": goal[0], "goal_y": goal[1],
                        "action_deg": 22.5 * rng.integers(-2, 3), "prototype_deg": 0.0, "exploration_deg": 0.0,
                        "mu": 0.0, "sigma": 0.0,
                        "source": "reflex" if reflex[k] else "network",
                        "reflex": "avoid_collision" if reflex[k] else None,
                        "module": -1 if reflex[k] else int(rng.integers(0, 5)),
                        "reward": reward[k], "td_error": 0.0, "b_value": -5.0,
                        "n_exemplars": int(n_ex[k]), "n_modules": int((n_ex[k] + 1) // 2),
                        "collision": bool(collision[k]), "emergency": bool(emergency[k]), "bumpers": 0,
                        "min_range": min_range[k], "terminated": k == n_steps - 1, "truncated": False,
                        "opportunity": "unexperienced" if reflex[k] else "within",
                    }
                    row["prototype_module"] = row["module"]  # nothing lent: lent_share 0 in the trials
                    row.update({c: v for c, v in zip(SITUATION_COLUMNS, rng.uniform(size=40), strict=True)})
                    step_rows.append(row)
                trial_rows.append(
                    {
                        "run": run, "trial": trial, "phase": phase, "world": w.name,
                        "goal_x": goal[0], "goal_y": goal[1], "start_x": sx, "start_y": sy,
                        "final_x": xs[-1], "final_y": ys[-1], "steps": n_steps,
                        "total_reinforcement": float(np.float32(reward).astype(np.float64).sum()),
                        "reached": True, "truncated": False,
                        "collisions": int(collision.sum()), "emergencies": int(emergency.sum()),
                        "path_length": float(np.hypot(np.diff(xs), np.diff(ys)).sum()),
                        "min_clearance": float(min_range.min()), "reflex_share": float(reflex.mean()),
                        "n_exemplars": int(n_ex[-1]), "n_modules": int((n_ex[-1] + 1) // 2), "sim_seconds": 1.2 * n_steps,
                        "lent_share": 0.0 if (~reflex).any() else math.nan,  # prototype_module = module
                    }
                )
                if snapshots:
                    path = root / "controller" / f"run-{run:03d}" / f"trial-{trial:02d}.npz"
                    synthetic_controller(probe_x, trial, rng).save(path)
                    data = path.read_bytes()
                    snapshot_records[run].append({"trial": trial, "bytes": len(data),
                                                  "sha256": hashlib.sha256(data).hexdigest()})
        pq.write_table(_table(pd.DataFrame(step_rows), STEPS_SCHEMA), root / "steps" / f"run-{run:03d}.parquet")
    pq.write_table(_table(pd.DataFrame(trial_rows), TRIALS_SCHEMA), root / "trials.parquet")

    worlds = {name: _world_entry(name) for name in names}
    manifest = {
        "schema_version": SCHEMA_VERSION,
        "experiment": "synthetic",
        "config": {},
        "versions": {},
        "world": worlds[world],
        "worlds": worlds,
        "seed": {"entropy": seed},
        # the snapshots are files (hand-built controllers: there is no learner to replay)
        "snapshot_mode": "files",
        "runs": [{"run": r, "seed": {"entropy": seed, "spawn_key": [r]}, "status": "complete", "files": {},
                  "snapshots": snapshot_records[r]} for r in range(runs)],
        "files": {},
        "timing": {},
    }
    (root / "manifest.json").write_text(json.dumps(manifest, indent=1) + "\n", encoding="utf-8")
    return root
