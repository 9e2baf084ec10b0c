"""The experiment driver: plans a dataset, has its runs computed, writes them.

The runs themselves are computed by :func:`teseo_bullet.experiments.rollout.compute_run`, on
the backend chosen (:mod:`teseo_bullet.experiments.backends`), each returned as bytes. The
driver (:func:`plan_experiment`, then :func:`execute_plan`) checks every input before it
creates anything, writes every file atomically and updates the manifest after each run, so a
run is complete exactly when its manifest entry says so, whatever backend or number of
workers computed it: datasets are byte-identical by construction. The manifest keeps the
sha256 of each learner snapshot, and ``--snapshots files`` also writes them.
"""

from __future__ import annotations

import shutil
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.parquet as pq

from teseo_bullet.errors import DatasetError
from teseo_bullet.experiments import backends
from teseo_bullet.experiments.backends import Task, TaskKind
from teseo_bullet.experiments.config import TeseoConfig, config_to_dict, total_trials
from teseo_bullet.experiments.manifest import (
    COMPLETE,
    MANIFEST,
    PARTIAL,
    PROBE_PATH,
    TRIALS_PATH,
    first_difference,
    json_plain,
    load_manifest,
    new_manifest,
    snapshot_path,
    steps_path,
    verify_file,
    write_manifest,
)
from teseo_bullet.experiments.schema import TRIALS_SCHEMA
from teseo_bullet.experiments.snapshots import DEFAULT_SNAPSHOT_MODE, SNAPSHOT_MODES, snapshot_entries
from teseo_bullet.experiments.writer import atomic_write, parquet_bytes, remove_debris


def load_worlds(tree: TeseoConfig) -> dict[str, Any]:
    """Every phase's world by its key (as given: a built-in name or a path); WorldError for a bad one."""
    from teseo_bullet.world import load_world

    return {key: load_world(key) for key in tree.experiment.worlds}


def world_entries(tree: TeseoConfig, worlds: dict[str, Any] | None = None) -> dict[str, dict[str, str]]:
    """Describe every phase's world for the manifest (loading them unless ``worlds`` has them)."""
    worlds = load_worlds(tree) if worlds is None else worlds
    return {key: {"name": w.name, "source": key, "sha256": w.sha256, "text": w.to_toml()} for key, w in worlds.items()}


@dataclass
class Plan:
    """What the driver will do, decided (and every input checked) before any file is made."""

    out: Path
    manifest: dict[str, Any]
    todo_runs: list[int]
    need_probe: bool
    trial_tables: dict[int, pa.Table]
    fresh: bool  # the folder is (re)created from nothing
    wipe: bool  # --overwrite of an existing dataset


def _is_empty_dir(p: Path) -> bool:
    return p.is_dir() and not any(p.iterdir())


def plan_experiment(tree: TeseoConfig, out: str | Path, *, resume: bool = False, overwrite: bool = False,
                    snapshots: str = DEFAULT_SNAPSHOT_MODE) -> Plan:
    """Check every input and the output folder; create nothing. Raises TeseoError subclasses.

    ``snapshots``: ``replay`` (the manifest keeps each snapshot's sha256; the loader
    recomputes it from the steps) or ``files`` (the .npz files are written too).
    """
    from teseo_bullet.checks import output_folder
    from teseo_bullet.experiments.probe import check_probe_regions

    out = Path(out)
    if resume and overwrite:
        raise DatasetError("--resume and --overwrite contradict each other: give one")
    if snapshots not in SNAPSHOT_MODES:
        raise DatasetError(f"--snapshots must be one of {', '.join(SNAPSHOT_MODES)}, got {snapshots!r}")
    loaded = load_worlds(tree)
    exp = tree.experiment
    check_probe_regions(loaded, [p.world for p in exp.phases], exp.probe_spacing)
    worlds = world_entries(tree, loaded)
    config = json_plain(config_to_dict(tree))
    output_folder("--out", out)
    if resume and not (out / MANIFEST).is_file():
        what = "does not exist" if not out.exists() else "holds no dataset (no manifest.json)"
        raise DatasetError(f"--resume {out}: nothing to resume, the folder {what}; leave out --resume to start a dataset")
    occupied = out.is_dir() and not _is_empty_dir(out)
    fresh_manifest = new_manifest(exp.name, config, worlds, exp.worlds[0], exp.seed, exp.runs, snapshots)
    if not occupied:
        return Plan(out, fresh_manifest, list(range(exp.runs)), True, {}, True, False)
    has_manifest = (out / MANIFEST).is_file()
    if overwrite:
        if not has_manifest:
            raise DatasetError(f"--out {out}: not empty and not a dataset (no {MANIFEST}); refusing to overwrite it")
        return Plan(out, fresh_manifest, list(range(exp.runs)), True, {}, True, True)
    if not resume:
        raise DatasetError(f"--out {out}: already exists and is not empty; use --resume to continue it or --overwrite to replace it")
    manifest = load_manifest(out)
    if manifest.get("experiment") != exp.name:
        raise DatasetError(f"--resume {out}: dataset is experiment {manifest.get('experiment')!r}, not {exp.name!r}")
    diff = first_difference(manifest.get("config"), config)
    if diff:
        raise DatasetError(f"--resume {out}: dataset was made with a different configuration (differs at config.{diff})")
    for key, entry in worlds.items():
        old = manifest.get("worlds", {}).get(key, {})
        if old.get("text") != entry["text"]:
            raise DatasetError(f"--resume {out}: world {key!r} differs from the one the dataset was made with")
    if manifest.get("snapshot_mode") != snapshots:
        raise DatasetError(f"--resume {out}: dataset was made with --snapshots {manifest.get('snapshot_mode')}, "
                           f"not {snapshots}")
    # Trust only what verifies: a complete run whose files do not match is redone.
    files = manifest.get("files", {})
    trials_ok = TRIALS_PATH in files and verify_file(out, TRIALS_PATH, files[TRIALS_PATH])
    trials_all = pq.read_table(out / TRIALS_PATH) if trials_ok else None
    tables: dict[int, pa.Table] = {}
    todo = []
    for r in manifest["runs"]:
        run = r["run"]
        ok = (trials_all is not None and r["status"] == COMPLETE and len(r.get("snapshots", [])) == total_trials(exp)
              and all(verify_file(out, rel, e) for rel, e in r["files"].items()))
        if ok:
            mask = pc.equal(trials_all.column("run"), pa.scalar(run, pa.int16()))
            tables[run] = trials_all.filter(mask)
            ok = tables[run].num_rows == total_trials(exp)
        if not ok:
            r["status"] = PARTIAL
            r["files"] = {}
            r["snapshots"] = []
            tables.pop(run, None)
            todo.append(run)
    need_probe = not (PROBE_PATH in files and verify_file(out, PROBE_PATH, files[PROBE_PATH]))
    # Resumed runs must encode exactly as the first ones did.
    diff = first_difference(manifest.get("versions"), fresh_manifest["versions"])
    if diff:
        raise DatasetError(f"--resume {out}: dataset was made with {diff} {manifest.get('versions', {}).get(diff)!r}, "
                           f"this is {fresh_manifest['versions'].get(diff)!r}; use --overwrite to start again")
    return Plan(out, manifest, todo, need_probe, tables, False, False)


def trials_bytes(tables: dict[int, pa.Table]) -> bytes:
    """trials.parquet from the per-run tables, ordered by run (independent of arrival order)."""
    ordered = [tables[r] for r in sorted(tables)]
    table = pa.concat_tables(ordered) if ordered else TRIALS_SCHEMA.empty_table()
    return parquet_bytes(table, TRIALS_SCHEMA, "trials")


class _Bar:
    """tqdm bar over trials with runs, steps and successes in the postfix."""

    def __init__(self, total_trials_: int, runs: int, done_runs: int, enabled: bool):
        from tqdm import tqdm

        self.runs = runs
        self.done_runs = done_runs
        self.steps = 0
        self.successes = 0
        self.trials = 0
        self.bar = tqdm(total=total_trials_, unit="trial", disable=not enabled, dynamic_ncols=True)
        self._post()

    def _post(self) -> None:
        self.bar.set_postfix_str(
            f"runs {self.done_runs}/{self.runs} steps {self.steps} reached {self.successes}/{self.trials}", refresh=False
        )

    def trial(self, msg: dict[str, Any]) -> None:
        self.trials += 1
        self.steps += int(msg["steps"])
        self.successes += bool(msg["reached"])
        self._post()
        self.bar.update(1)

    def run_done(self) -> None:
        self.done_runs += 1
        self._post()
        self.bar.refresh()

    def close(self) -> None:
        self.bar.close()


def execute_plan(tree: TeseoConfig, plan: Plan, *, workers: int | None = None, backend: str = "local",
                 ray_address: str | None = None, show_progress: bool = True) -> dict[str, Any]:
    """Compute the planned runs and write them; returns the final manifest."""
    if backend == "ray":
        backends.import_ray()  # fail before creating anything
    out = plan.out
    if plan.wipe:
        shutil.rmtree(out)
    out.mkdir(parents=True, exist_ok=True)
    remove_debris(out)
    manifest = plan.manifest
    manifest.setdefault("timing", {"runs": {}})
    write_manifest(out, manifest)
    world_texts = manifest["worlds"]
    tables = dict(plan.trial_tables)
    exp = tree.experiment
    started = time.perf_counter()

    def on_result(task: Task, result: Any) -> None:
        if task.kind is TaskKind.PROBE:
            entry = atomic_write(out / PROBE_PATH, result.data, rows=result.rows)
            manifest["files"][PROBE_PATH] = entry.to_dict()
            write_manifest(out, manifest)
            return
        run = task.run
        files: dict[str, Any] = {}
        files[steps_path(run)] = atomic_write(out / steps_path(run), result.steps, rows=result.steps_rows).to_dict()
        if manifest["snapshot_mode"] == "files":
            for i, snap in enumerate(result.snapshots, start=1):
                files[snapshot_path(run, i)] = atomic_write(out / snapshot_path(run, i), snap).to_dict()
        tables[run] = pq.read_table(pa.BufferReader(result.trials))
        data = trials_bytes(tables)
        manifest["files"][TRIALS_PATH] = atomic_write(out / TRIALS_PATH, data, rows=sum(t.num_rows for t in tables.values())).to_dict()
        entry = manifest["runs"][run]
        entry["files"] = files
        entry["snapshots"] = snapshot_entries(result.snapshots)
        entry["status"] = COMPLETE
        manifest["timing"]["runs"][str(run)] = round(result.wall_seconds, 3)
        write_manifest(out, manifest)  # the run counts as complete from here on
        bar.run_done()

    tasks = ([Task(TaskKind.PROBE)] if plan.need_probe else []) + [Task(TaskKind.RUN, r) for r in plan.todo_runs]
    n_workers = workers if workers is not None else backends.default_workers(len(plan.todo_runs) or 1)
    bar = _Bar(len(plan.todo_runs) * total_trials(exp), exp.runs, exp.runs - len(plan.todo_runs), show_progress)
    try:
        if backend == "ray":
            backends.run_ray(tree, world_texts, tasks, ray_address, on_result, bar.trial, workers)
        else:
            backends.run_local(tree, world_texts, tasks, n_workers, on_result, bar.trial)
    finally:
        bar.close()
    manifest["timing"]["total_seconds"] = round(time.perf_counter() - started, 3)
    manifest["timing"]["workers"] = n_workers if backend == "local" else "ray"
    write_manifest(out, manifest)
    return manifest
