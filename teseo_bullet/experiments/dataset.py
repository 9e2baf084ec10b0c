"""Read a dataset into pandas DataFrames. Imports no pybullet.

>>> ds = Dataset("datasets/paper")
>>> ds.trials().groupby("trial").steps.mean()
>>> ds.steps(runs=[0], trials=[1, 15], columns=["x", "y", "action_deg"])

Filters are pushed down: ``runs`` selects which ``steps/run-NNN.parquet`` files are opened
at all, and ``trials`` is a Parquet predicate, so row groups whose trial statistics do not
match are skipped (the writer's row groups hold whole trials, up to 4096 rows each).

``controller(run, trial)`` is the learner after that trial, in either snapshot mode: read
from its .npz file (``--snapshots files``) or recomputed by replaying the run's recorded
steps up to that trial (``--snapshots replay``, the default); both are checked against the
sha256 the manifest records for it.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from teseo_bullet.errors import DatasetError
from teseo_bullet.experiments.manifest import (
    COMPLETE,
    MANIFEST,
    PROBE_PATH,
    TRIALS_PATH,
    load_manifest,
    snapshot_path,
    steps_path,
)
from teseo_bullet.experiments.schema import STEPS_SCHEMA
from teseo_bullet.experiments.snapshots import (
    REPLAY_STEP_COLUMNS,
    REPLAY_TRIAL_COLUMNS,
    SNAPSHOT_MODES,
    controller_from_bytes,
    recorded_sha256,
    replayed_snapshots,
)
from teseo_bullet.experiments.writer import sha256_bytes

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

    @property
    def snapshot_mode(self) -> str:
        """``replay`` (snapshots recomputed from the steps) or ``files`` (stored as .npz files too)."""
        mode = self.manifest.get("snapshot_mode")
        if mode not in SNAPSHOT_MODES:
            raise DatasetError(f"{self.path / MANIFEST}: snapshot_mode is {mode!r}, expected one of "
                               f"{', '.join(SNAPSHOT_MODES)}")
        return str(mode)

    def snapshot_path(self, run: int, trial: int) -> Path:
        """Where the snapshot file is (``--snapshots files``) or would be materialised."""
        return self.path / snapshot_path(run, trial)

    def _run_entry(self, run: int) -> dict[str, Any]:
        self._check_runs([run])
        return next(r for r in self.manifest["runs"] if r["run"] == run)

    def snapshot_trials(self, run: int) -> list[int]:
        """The trials (1-based) of ``run`` whose snapshot :meth:`controller` can return, ascending."""
        if run not in self.runs:
            return []
        recorded = [int(e["trial"]) for e in self._run_entry(run).get("snapshots", [])]
        if self.snapshot_mode == "replay":
            return recorded
        return [t for t in recorded if self.snapshot_path(run, t).is_file()]

    def snapshots(self, run: int, trials: Iterable[int] | int) -> dict[int, bytes]:
        """The snapshot bytes (``Controller.save``'s .npz, normalised) after each of ``trials`` of ``run``.

        From the files, or by replaying the run's steps once up to the last trial asked for;
        each is checked against the sha256 the manifest records (``DatasetError`` naming the
        run and trial if it differs).
        """
        entry = self._run_entry(run)
        wanted = sorted(set(_ints(trials) or []))
        n = len(entry.get("snapshots", []))
        bad = [t for t in wanted if not 1 <= t <= n]
        if bad:
            raise DatasetError(f"{self.path}: run {run} has no trial {bad[0]} (its snapshots are after trials 1..{n})")
        if self.snapshot_mode == "files":
            out = {}
            for t in wanted:
                p = self.snapshot_path(run, t)
                if not p.is_file():
                    raise DatasetError(f"{p}: no snapshot for run {run}, trial {t}")
                data = p.read_bytes()
                if sha256_bytes(data) != recorded_sha256(entry, t, str(self.path / MANIFEST)):
                    raise DatasetError(f"{p}: run {run}, trial {t}: sha256 differs from the manifest's record")
                out[t] = data
            return out
        if not wanted:
            return {}
        steps = self._read(self.path / steps_path(run), REPLAY_STEP_COLUMNS, [("trial", "<=", wanted[-1])])
        trials_t = self._read(self.path / TRIALS_PATH, ["run", *REPLAY_TRIAL_COLUMNS], [("run", "=", run)])
        return replayed_snapshots(self.manifest, run, steps, trials_t, wanted, where=str(self.path))

    @staticmethod
    def _read(p: Path, columns: list[str], filters: list) -> pa.Table:
        try:
            return pq.read_table(p, columns=columns, filters=filters)
        except FileNotFoundError:
            raise DatasetError(f"{p}: missing") from None
        except (pa.ArrowException, OSError) as exc:
            raise DatasetError(f"{p}: cannot read the columns a replay needs ({exc})") from None

    def controller(self, run: int, trial: int) -> Controller:
        """The learner as it was at the end of trial ``trial`` (1-based) of run ``run``."""
        return self.controllers(run, [trial])[trial]

    def controllers(self, run: int, trials: Iterable[int] | int | None = None) -> dict[int, Controller]:
        """The learner after each of ``trials`` (default: all) of ``run``, by trial; one replay serves them all."""
        if trials is None:
            trials = self.snapshot_trials(run)
        data = self.snapshots(run, trials)
        files = self.snapshot_mode == "files"
        return {t: controller_from_bytes(b, str(self.snapshot_path(run, t)) if files
                                         else f"{self.path}: run {run}, trial {t} (replayed snapshot)")
                for t, b in data.items()}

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
