"""Check a dataset against its manifest: schemas, row counts, sizes, checksums, completeness.

Every run's learner is also replayed from the recorded steps, and the snapshot after each
trial is compared with the sha256 the manifest records for it (in both snapshot modes; with
``--snapshots files`` the stored files are checked as well).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.parquet as pq

from teseo_bullet.errors import DatasetError
from teseo_bullet.experiments.config import total_trials_of_dict
from teseo_bullet.experiments.manifest import (
    COMPLETE,
    PROBE_PATH,
    TRIALS_PATH,
    load_manifest,
    snapshot_path,
    steps_path,
)
from teseo_bullet.experiments.schema import SCHEMAS
from teseo_bullet.experiments.snapshots import SNAPSHOT_MODES, recorded_sha256, replayed_snapshots
from teseo_bullet.experiments.writer import sha256_file


class CorruptDataset(DatasetError):
    """The dataset does not match its manifest or is incomplete."""


@dataclass(frozen=True)
class Summary:
    runs: int
    trials: int
    steps: int
    files: int
    bytes: int
    snapshots: int = 0  # snapshots recomputed by replay and matched to the manifest

    def line(self, path: Path) -> str:
        return (
            f"{path}: valid — {self.runs} runs, {self.trials} trials, {self.steps} steps, "
            f"{self.files} files, {self.bytes} bytes ({self.bytes / max(1, self.steps):.1f} bytes/step), "
            f"{self.snapshots} snapshots replayed"
        )


def _check_file(root: Path, rel: str, entry: dict, kind: str | None) -> pa.Table | None:
    p = root / rel
    if not p.is_file():
        raise CorruptDataset(f"{p}: missing")
    size = p.stat().st_size
    if size != entry["bytes"]:
        raise CorruptDataset(f"{p}: {size} bytes, manifest says {entry['bytes']}")
    if sha256_file(p) != entry["sha256"]:
        raise CorruptDataset(f"{p}: sha256 differs from the manifest")
    if kind is None:
        return None
    try:
        table = pq.read_table(p)
    except Exception as exc:  # pyarrow raises several types for a damaged file
        raise CorruptDataset(f"{p}: unreadable Parquet ({exc})") from None
    if not table.schema.equals(SCHEMAS[kind], check_metadata=False):
        raise CorruptDataset(f"{p}: schema differs from the declared {kind} schema")
    if table.num_rows != entry["rows"]:
        raise CorruptDataset(f"{p}: {table.num_rows} rows, manifest says {entry['rows']}")
    return table


def validate_dataset(path: str | Path) -> Summary:
    """Raise :class:`CorruptDataset` naming the first problem; return a summary when valid."""
    root = Path(path)
    # not a dataset at all is the user's mistake (exit 2), not a corrupt dataset (exit 1)
    if not root.exists():
        raise DatasetError(f"{root}: no such dataset folder")
    if not root.is_dir():
        raise DatasetError(f"{root}: not a folder (a dataset is a folder with manifest.json)")
    if not (root / "manifest.json").is_file():
        raise DatasetError(f"{root}: not a teseo_bullet dataset (no manifest.json)")
    try:
        manifest = load_manifest(root)
    except DatasetError as exc:
        raise CorruptDataset(str(exc)) from None
    try:
        n_trials = total_trials_of_dict(manifest["config"]["experiment"])
        runs = manifest["runs"]
        shared = manifest["files"]
    except (KeyError, TypeError) as exc:
        raise CorruptDataset(f"{root / 'manifest.json'}: missing key {exc}") from None
    mode = manifest.get("snapshot_mode")
    if mode not in SNAPSHOT_MODES:
        raise CorruptDataset(f"{root / 'manifest.json'}: snapshot_mode is {mode!r}, expected one of {', '.join(SNAPSHOT_MODES)}")
    n_files = 0
    n_bytes = 0
    n_steps = 0
    n_snapshots = 0
    incomplete = [r["run"] for r in runs if r.get("status") != COMPLETE]
    if incomplete:
        raise CorruptDataset(f"{root}: runs {incomplete} are not complete (resume with 'teseo-bullet run --resume')")
    for rel in (TRIALS_PATH, PROBE_PATH):
        if rel not in shared:
            raise CorruptDataset(f"{root / 'manifest.json'}: no entry for {rel}")
    trials = _check_file(root, TRIALS_PATH, shared[TRIALS_PATH], "trials")
    _check_file(root, PROBE_PATH, shared[PROBE_PATH], "probe")
    for rel in (TRIALS_PATH, PROBE_PATH):
        n_files += 1
        n_bytes += shared[rel]["bytes"]
    assert trials is not None
    t_run = trials.column("run").to_numpy()
    t_trial = trials.column("trial").to_numpy()
    t_steps = trials.column("steps").to_numpy()
    expected = sorted((r["run"], t) for r in runs for t in range(1, n_trials + 1))
    got = sorted(zip(t_run.tolist(), t_trial.tolist()))
    if got != expected:
        missing = sorted(set(expected) - set(got))[:3]
        extra = sorted(set(got) - set(expected))[:3]
        raise CorruptDataset(f"{root / TRIALS_PATH}: (run, trial) rows differ from the manifest: missing {missing}, unexpected {extra}")
    for r in runs:
        run = r["run"]
        files = r["files"]
        rel = steps_path(run)
        if rel not in files:
            raise CorruptDataset(f"{root / 'manifest.json'}: run {run} has no entry for {rel}")
        steps = _check_file(root, rel, files[rel], "steps")
        assert steps is not None
        if np.any(steps.column("run").to_numpy() != run):
            raise CorruptDataset(f"{root / rel}: 'run' column is not {run} everywhere")
        if len(r.get("snapshots") or []) != n_trials:
            raise CorruptDataset(f"{root / 'manifest.json'}: run {run} has {len(r.get('snapshots') or [])} snapshot "
                                 f"records, not one per trial ({n_trials})")
        s_trial = steps.column("trial").to_numpy()
        s_step = steps.column("step").to_numpy()
        for trial in range(1, n_trials + 1):
            want = int(t_steps[(t_run == run) & (t_trial == trial)][0])
            idx = s_step[s_trial == trial]
            if len(idx) != want:
                raise CorruptDataset(f"{root / rel}: trial {trial} has {len(idx)} step rows, trials.parquet says {want}")
            if not np.array_equal(idx, np.arange(want)):
                raise CorruptDataset(f"{root / rel}: trial {trial} steps are not 0..{want - 1} in order")
            try:
                sha = recorded_sha256(r, trial, str(root / "manifest.json"))
            except DatasetError as exc:
                raise CorruptDataset(str(exc)) from None
            if mode == "files":
                snap = snapshot_path(run, trial)
                if snap not in files:
                    raise CorruptDataset(f"{root / 'manifest.json'}: run {run} has no entry for {snap}")
                if files[snap]["sha256"] != sha:
                    raise CorruptDataset(f"{root / 'manifest.json'}: run {run}, trial {trial}: the entry for {snap} "
                                         "and the snapshot record differ in sha256")
        for rel_file, entry in files.items():
            if rel_file != rel:  # the steps file was checked above
                _check_file(root, rel_file, entry, None)
            n_files += 1
            n_bytes += entry["bytes"]
        # The learner replayed from the recorded inputs must give every recorded snapshot.
        run_trials = trials.filter(pc.equal(trials.column("run"), pa.scalar(run, trials.schema.field("run").type)))
        try:
            replayed_snapshots(manifest, run, steps, run_trials, range(1, n_trials + 1), where=str(root / rel))
        except DatasetError as exc:
            raise CorruptDataset(str(exc)) from None
        n_snapshots += n_trials
        n_steps += steps.num_rows
    # the manifest counts too: "bytes/step" is the whole dataset's, as `run` prints it
    n_bytes += (root / "manifest.json").stat().st_size
    return Summary(runs=len(runs), trials=len(runs) * n_trials, steps=n_steps, files=n_files + 1, bytes=n_bytes,
                   snapshots=n_snapshots)
