"""The learner's snapshot after every trial: encoded, hashed, and recomputed by replay.

A run's learner is deterministic given its configuration, its generator (seeded from the
run's seed sequence) and what it was fed. The steps and trials files record every input,
bit for bit (``datasets/README.md``, "Replay"): per step ``decide(x, reflex_action_deg,
reflex, b_estimate)`` then ``learn(reward, x_next, b_estimate_next)``, where ``x_next`` and
``b_estimate_next`` are the next row's (or, at a trial's last step, the trials table's
``final_*``), and per trial ``end_trial(reached)``. Feeding them to a fresh
:class:`~teseo_bullet.learner.Controller` through its public API reproduces every snapshot;
the manifest's sha256 of each (``runs[r].snapshots``) proves it. This module imports no
simulator.
"""

from __future__ import annotations

import io
import tempfile
import zipfile
from collections.abc import Collection, Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pyarrow as pa

from teseo_bullet.errors import ConfigError, DatasetError
from teseo_bullet.experiments.manifest import LEARNER_CODE_KEY, learner_code_sha256, run_streams, seed_from_record
from teseo_bullet.experiments.schema import FINAL_SITUATION_COLUMNS, SITUATION_COLUMNS
from teseo_bullet.experiments.writer import sha256_bytes

if TYPE_CHECKING:  # pragma: no cover
    from teseo_bullet.learner import Controller, LearnerConfig

#: ``teseo-bullet run --snapshots``: ``replay`` stores only the sha256 of every snapshot
#: (recomputed from the steps on demand); ``files`` also writes them as .npz files.
SNAPSHOT_MODES = ("replay", "files")
DEFAULT_SNAPSHOT_MODE = "replay"

#: the steps columns a replay reads: its inputs, and the recorded decision to check against
REPLAY_STEP_COLUMNS = ["trial", "step", *SITUATION_COLUMNS, "reflex_action_deg", "reflex", "b_estimate", "reward",
                       "action_deg", "module"]
#: the trials columns a replay reads
REPLAY_TRIAL_COLUMNS = ["trial", "steps", "reached", "final_b_estimate", *FINAL_SITUATION_COLUMNS]

# A fixed zip timestamp: np.savez stamps entries with the wall clock, which would make
# two identical snapshots differ in bytes.
_ZIP_EPOCH = (1980, 1, 1, 0, 0, 0)


def normalise_zip(data: bytes) -> bytes:
    """The same zip archive with fixed timestamps, so equal contents give equal bytes."""
    src = zipfile.ZipFile(io.BytesIO(data))
    out = io.BytesIO()
    # deflate: np.load reads it as it reads savez_compressed output
    with zipfile.ZipFile(out, "w", compression=zipfile.ZIP_DEFLATED) as dst:
        for info in src.infolist():
            clean = zipfile.ZipInfo(info.filename, date_time=_ZIP_EPOCH)
            clean.compress_type = zipfile.ZIP_DEFLATED
            clean.external_attr = 0o644 << 16
            dst.writestr(clean, src.read(info.filename))
    return out.getvalue()


def snapshot_bytes(learner: Controller, tmp: Path) -> bytes:
    """The learner's snapshot as stored: ``Controller.save`` output, normalised (``tmp``: a scratch folder)."""
    p = Path(tmp) / "snapshot.npz"
    learner.save(p)
    data = normalise_zip(p.read_bytes())
    p.unlink()
    return data


def controller_from_bytes(data: bytes, what: str) -> Controller:
    """``Controller.load`` of snapshot bytes (errors name ``what``)."""
    from teseo_bullet.learner import Controller

    with tempfile.TemporaryDirectory(prefix="teseo-snap-") as tmp:
        p = Path(tmp) / "snapshot.npz"
        p.write_bytes(data)
        try:
            return Controller.load(p)
        except DatasetError as exc:
            raise DatasetError(str(exc).replace(str(p), what)) from None


def snapshot_entries(snapshots: Collection[bytes]) -> list[dict[str, Any]]:
    """The manifest's record of a run's snapshots: per trial (1-based) its size and sha256."""
    return [{"trial": i, "bytes": len(b), "sha256": sha256_bytes(b)} for i, b in enumerate(snapshots, start=1)]


def learner_config(manifest: dict[str, Any], where: str) -> LearnerConfig:
    """The learner configuration the dataset was made with (``config.learner``)."""
    from teseo_bullet.learner import LearnerConfig

    try:
        data = manifest["config"]["learner"]
    except (KeyError, TypeError):
        raise DatasetError(f"{where}: no config.learner, so the learner cannot be replayed") from None
    try:
        return LearnerConfig.from_dict(data, where=f"{where}: config.learner")
    except (ConfigError, TypeError) as exc:
        raise DatasetError(str(exc)) from None


def learner_rng(run_entry: dict[str, Any], where: str) -> np.random.Generator:
    """The learner's generator of a run, as the runner seeded it (second child of the run's sequence)."""
    try:
        ss = seed_from_record(run_entry["seed"])
    except (KeyError, TypeError, ValueError):
        raise DatasetError(f"{where}: run {run_entry.get('run')!r} has no valid seed (entropy, spawn_key)") from None
    return np.random.default_rng(run_streams(ss)[1])


def recorded_sha256(run_entry: dict[str, Any], trial: int, where: str) -> str:
    """The sha256 the manifest records for the snapshot after ``trial`` of this run."""
    entries = run_entry.get("snapshots")
    run = run_entry.get("run")
    if not isinstance(entries, list) or not (1 <= trial <= len(entries)):
        raise DatasetError(f"{where}: run {run} has no snapshot record for trial {trial}")
    entry = entries[trial - 1]
    if not isinstance(entry, dict) or entry.get("trial") != trial or not isinstance(entry.get("sha256"), str):
        raise DatasetError(f"{where}: run {run}: malformed snapshot record for trial {trial}")
    return entry["sha256"]


def _column(table: pa.Table, name: str, where: str) -> np.ndarray:
    if name not in table.column_names:
        raise DatasetError(f"{where}: no column {name!r} (written by an older teseo_bullet?)")
    return table.column(name).to_numpy()


def _block(table: pa.Table, names: list[str], where: str) -> np.ndarray:
    """(rows, len(names)) float32: situations as the env returned them (the learner converts them itself)."""
    return np.column_stack([_column(table, c, where) for c in names]).astype(np.float32, copy=False)


def replay(config: LearnerConfig, rng: np.random.Generator, steps: pa.Table, trials: pa.Table, *,
           last_trial: int, where: str, actions: list[float] | None = None) -> Iterator[tuple[int, Controller]]:
    """Feed a run's recorded inputs to a fresh learner; yield ``(trial, learner)`` after each ``end_trial``.

    ``actions``, when given, receives every replayed decision's α in degrees as the learner
    computed it (float64; the steps file keeps it as float32), in step order.

    ``steps`` holds the run's rows of trials 1..``last_trial`` (at least), in file order;
    ``trials`` the run's trial rows. The learner yielded is the live one: use it (snapshot
    it) before asking for the next trial. Raises ``DatasetError`` naming run, trial and step
    when the rows are not whole trials in order, when the learner refuses a recorded input,
    or when a replayed decision differs from the recorded one.
    """
    from teseo_bullet.learner import Controller

    t_trial = _column(trials, "trial", where).astype(np.int64)
    order = np.argsort(t_trial, kind="stable")
    t_trial = t_trial[order]
    if last_trial < 1 or not np.array_equal(t_trial[:last_trial], np.arange(1, last_trial + 1)):
        raise DatasetError(f"{where}: the trials table does not hold trials 1..{last_trial}")
    n_steps = _column(trials, "steps", where)[order][:last_trial].astype(np.int64)
    reached = _column(trials, "reached", where)[order][:last_trial]
    final_b = _column(trials, "final_b_estimate", where)[order][:last_trial]
    final_x = _block(trials, FINAL_SITUATION_COLUMNS, where)[order][:last_trial]

    s_trial = _column(steps, "trial", where).astype(np.int64)
    s_step = _column(steps, "step", where).astype(np.int64)
    total = int(n_steps.sum())
    want_trial = np.repeat(np.arange(1, last_trial + 1), n_steps)
    if len(s_trial) < total or not np.array_equal(s_trial[:total], want_trial):
        raise DatasetError(f"{where}: the step rows are not the trials' steps (trials.parquet 'steps') in order")
    starts = np.concatenate([[0], np.cumsum(n_steps)[:-1]])
    if not np.array_equal(s_step[:total], np.arange(total) - np.repeat(starts, n_steps)):
        raise DatasetError(f"{where}: the step rows are not numbered 0, 1, ... within each trial")
    X = _block(steps.slice(0, total), SITUATION_COLUMNS, where)
    reflex_deg = _column(steps, "reflex_action_deg", where)[:total]
    b_est = _column(steps, "b_estimate", where)[:total]
    reward = _column(steps, "reward", where)[:total]
    action = _column(steps, "action_deg", where)[:total]
    module = _column(steps, "module", where)[:total]
    if "reflex" not in steps.column_names:
        raise DatasetError(f"{where}: no column 'reflex'")
    reflex = steps.column("reflex").slice(0, total).to_pylist()

    learner = Controller(config, rng)
    for k in range(last_trial):
        trial = k + 1
        a, b = int(starts[k]), int(starts[k] + n_steps[k])
        for i in range(a, b):
            try:
                d = learner.decide(X[i], float(reflex_deg[i]), reflex[i], float(b_est[i]))
                if i + 1 < b:
                    learner.learn(float(reward[i]), X[i + 1], float(b_est[i + 1]))
                else:
                    learner.learn(float(reward[i]), final_x[k], float(final_b[k]))
            except (ValueError, RuntimeError) as exc:
                raise DatasetError(f"{where}, trial {trial}, step {i - a}: the learner refuses the recorded "
                                   f"inputs ({exc})") from None
            if np.float32(d.action_deg) != action[i] or d.module != module[i]:
                raise DatasetError(
                    f"{where}, trial {trial}, step {i - a}: the replayed learner decides {d.action_deg:.4f} deg "
                    f"(module {d.module}), the steps file records {float(action[i]):.4f} deg (module {int(module[i])})")
            if actions is not None:
                actions.append(float(d.action_deg))
        learner.end_trial(bool(reached[k]))
        yield trial, learner


def _mismatch_cause(manifest: dict[str, Any]) -> str:
    made_by = manifest.get("versions", {}).get(LEARNER_CODE_KEY)
    here = learner_code_sha256()
    if made_by is None:
        return ("the steps or trials were altered, or this teseo_bullet's learner is not the one that made the "
                "dataset (the manifest does not record which)")
    if made_by != here:
        return (f"the dataset was made by another version of the learner (code sha256 {made_by[:12]}…, this "
                f"install's {here[:12]}…); its snapshots replay only with that version, its steps and trials "
                "are unaffected")
    return "the steps or trials were altered after the dataset was written"


def replayed_snapshots(manifest: dict[str, Any], run: int, steps: pa.Table, trials: pa.Table,
                       wanted: Collection[int], *, where: str) -> dict[int, bytes]:
    """The snapshots after the ``wanted`` trials of ``run``, recomputed and checked against the manifest.

    ``steps``/``trials`` are the run's rows (``REPLAY_STEP_COLUMNS``/``REPLAY_TRIAL_COLUMNS``
    at least). A snapshot whose sha256 differs from the manifest's raises ``DatasetError``
    naming the run and the trial.
    """
    runs = {r.get("run"): r for r in manifest.get("runs", [])}
    if run not in runs:
        raise DatasetError(f"{where}: the manifest has no run {run}")
    entry = runs[run]
    wanted = sorted(set(int(t) for t in wanted))
    if not wanted:
        return {}
    expected = {t: recorded_sha256(entry, t, where) for t in wanted}
    config = learner_config(manifest, where)
    rng = learner_rng(entry, where)
    here = f"{where}: run {run}"
    out: dict[int, bytes] = {}
    with tempfile.TemporaryDirectory(prefix="teseo-replay-") as tmp:
        for trial, learner in replay(config, rng, steps, trials, last_trial=wanted[-1], where=here):
            if trial not in expected:
                continue
            data = snapshot_bytes(learner, Path(tmp))
            if sha256_bytes(data) != expected[trial]:
                raise DatasetError(f"{here}, trial {trial}: the learner replayed from the recorded steps differs from "
                                   f"the snapshot the manifest records (sha256): {_mismatch_cause(manifest)}")
            out[trial] = data
    return out
