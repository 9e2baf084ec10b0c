"""Read a dataset into pandas DataFrames. Imports no pybullet.

>>> ds = Dataset("datasets/paper")
>>> ds.trials().groupby("trial").steps.mean()
>>> ds.steps(runs=[0], trials=[1, 15], columns=["x", "y", "action_deg"])

Filters are pushed down: ``runs`` selects which ``steps/run-NNN.parquet`` files are opened
at all, and ``trials`` is a Parquet predicate, so row groups whose trial statistics do not
match are skipped (the writer's row groups hold whole trials, up to 4096 rows each).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import pandas as pd
import pyarrow.parquet as pq

from teseo_bullet.errors import DatasetError
from teseo_bullet.experiments.manifest import (
    COMPLETE,
    PROBE_PATH,
    TRIALS_PATH,
    load_manifest,
    snapshot_path,
    steps_path,
)
from teseo_bullet.experiments.schema import STEPS_SCHEMA

if TYPE_CHECKING:  # pragma: no cover
    from teseo_bullet.learner import Controller
    from teseo_bullet.world import World


def _ints(values: Iterable[int] | int | None) -> list[int] | None:
    if values is None:
        return None
    if isinstance(values, int):
        return [values]
    return [int(v) for v in values]


class Dataset:
    """A dataset folder written by ``teseo-bullet run`` (layout: ``datasets/README.md``)."""

    def __init__(self, path: str | Path):
        self.path = Path(path)
        self.manifest: dict[str, Any] = load_manifest(self.path)

    @property
    def runs(self) -> list[int]:
        """The run numbers whose files are complete, ascending."""
        return sorted(r["run"] for r in self.manifest["runs"] if r["status"] == COMPLETE)

    def _check_runs(self, runs: list[int] | None) -> list[int]:
        if runs is None:
            return self.runs
        missing = sorted(set(runs) - set(self.runs))
        if missing:
            raise DatasetError(f"{self.path}: no complete run {missing} (complete runs: {self.runs})")
        return sorted(set(runs))

    def steps(
        self,
        runs: Iterable[int] | int | None = None,
        trials: Iterable[int] | int | None = None,
        columns: Sequence[str] | None = None,
    ) -> pd.DataFrame:
        """One row per decision step of the chosen runs and trials, ordered by run, trial, step."""
        selected = self._check_runs(_ints(runs))
        trial_list = _ints(trials)
        files = [str(self.path / steps_path(r)) for r in selected]
        cols = list(columns) if columns is not None else None
        if not files:
            empty = STEPS_SCHEMA.empty_table()
            return (empty.select(cols) if cols else empty).to_pandas()
        filters = [("trial", "in", trial_list)] if trial_list is not None else None
        table = pq.read_table(files, columns=cols, filters=filters)
        return table.to_pandas()

    def trials(self, runs: Iterable[int] | int | None = None) -> pd.DataFrame:
        """One row per trial (run, trial, steps, total_reinforcement, reached, ...)."""
        selected = self._check_runs(_ints(runs))
        table = pq.read_table(self.path / TRIALS_PATH, filters=[("run", "in", selected)] if selected else None)
        df = table.to_pandas()
        return df[df["run"].isin(selected)].reset_index(drop=True)

    def probe(self) -> pd.DataFrame:
        """The probe grid: locations, goal, and the noiseless situation sensed there."""
        p = self.path / PROBE_PATH
        if not p.is_file():
            raise DatasetError(f"{p}: missing")
        return pq.read_table(p).to_pandas()

    def snapshot_path(self, run: int, trial: int) -> Path:
        return self.path / snapshot_path(run, trial)

    def controller(self, run: int, trial: int) -> Controller:
        """The learner as it was at the end of trial ``trial`` (1-based) of run ``run``."""
        from teseo_bullet.learner import Controller

        p = self.snapshot_path(run, trial)
        if not p.is_file():
            raise DatasetError(f"{p}: no snapshot for run {run}, trial {trial}")
        return Controller.load(p)

    def world(self, name: str | None = None) -> World:
        """The world (default: the base world) rebuilt from the text stored in the manifest."""
        from teseo_bullet.world import load_world_text

        entry = self.manifest["world"] if name is None else self.manifest["worlds"].get(name)
        if entry is None:
            raise DatasetError(f"{self.path}: no world {name!r} (worlds: {sorted(self.manifest['worlds'])})")
        return load_world_text(entry["text"], entry["name"])


def load_steps(path: str | Path, runs=None, trials=None, columns=None) -> pd.DataFrame:
    """``Dataset(path).steps(runs, trials, columns)``."""
    return Dataset(path).steps(runs=runs, trials=trials, columns=columns)


def load_trials(path: str | Path, runs=None) -> pd.DataFrame:
    """``Dataset(path).trials(runs)``."""
    return Dataset(path).trials(runs=runs)


__all__ = ["Dataset", "load_manifest", "load_steps", "load_trials"]
