"""The experiment runner: whole runs computed by workers, written by the driver.

A worker (:func:`compute_run`) does one run from its seed — one environment per phase, one
learner across all trials — and returns its files as bytes. The driver
(:func:`run_experiment`) writes every file atomically and updates the manifest after each
run, so a run is complete exactly when its manifest entry says so, whatever backend or
number of workers computed it: datasets are byte-identical by construction.

Per decision step (SPEC §3, §7): ``decide`` with the reflex proposal from ``info`` →
``env.step([action_deg / 180])`` → ``learn(z, x_next, info_next["b_estimate"])``; at a
trial's end ``end_trial(reached)`` and a snapshot of the learner. Every input of the
learner is recorded bit for bit (the steps' situation, ``reflex_action_deg``, ``reflex``,
``b_estimate``, ``reward``; the trials' ``final_*``), so its snapshots can be recomputed
from the dataset (:mod:`teseo_bullet.experiments.snapshots`); the manifest keeps the sha256
of each, and ``--snapshots files`` also writes them.
"""

from __future__ import annotations

import math
import shutil
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.parquet as pq

from teseo_bullet.angles import wrap_deg
from teseo_bullet.errors import DatasetError
from teseo_bullet.experiments.config import TeseoConfig, config_to_dict, total_trials
from teseo_bullet.experiments.manifest import (
    COMPLETE,
    MANIFEST,
    PARTIAL,
    PROBE_PATH,
    TRIALS_PATH,
    load_manifest,
    new_manifest,
    run_seeds,
    run_streams,
    snapshot_path,
    steps_path,
    write_manifest,
)
from teseo_bullet.experiments.recorder import Recorder
from teseo_bullet.experiments.schema import FINAL_SITUATION_COLUMNS, SITUATION_COLUMNS, STEPS_SCHEMA, TRIALS_SCHEMA
from teseo_bullet.experiments.snapshots import (
    DEFAULT_SNAPSHOT_MODE,
    SNAPSHOT_MODES,
    snapshot_bytes,
    snapshot_entries,
)
from teseo_bullet.experiments.writer import (
    ROW_GROUP_ROWS,
    atomic_write,
    parquet_bytes,
    remove_debris,
    sha256_file,
    write_row_groups,
)
from teseo_bullet.paper import PAPER_TABLE1


Progress = Callable[[dict[str, Any]], None]


@dataclass(frozen=True)
class RunResult:
    """Everything one run writes, as bytes (what a worker sends back to the driver)."""

    run: int
    steps: bytes  # Parquet, STEPS_SCHEMA, one row group per trial
    steps_rows: int
    trials: bytes  # Parquet, TRIALS_SCHEMA, this run's rows
    snapshots: tuple[bytes, ...]  # controller .npz after trial 1, 2, ... (written only with --snapshots files)
    wall_seconds: float


def _worlds(world_texts: dict[str, dict[str, str]]) -> dict[str, Any]:
    from teseo_bullet.world import load_world_text

    return {key: load_world_text(entry["text"], entry["name"]) for key, entry in world_texts.items()}


def compute_run(tree: TeseoConfig, run: int, world_texts: dict[str, dict[str, str]], progress: Progress | None = None) -> RunResult:
    """Compute run ``run`` of the experiment from its seed; return its files as bytes.

    ``world_texts`` maps each phase's world key to its manifest entry (name, text): workers
    rebuild the worlds from that text, so a Ray node needs no access to the driver's files.
    """
    from teseo_bullet.envs.office import OfficeEnv
    from teseo_bullet.learner import Controller

    started = time.perf_counter()
    exp = tree.experiment
    env_ss, learner_ss = run_streams(run_seeds(exp.seed, exp.runs)[run])
    phase_seeds = env_ss.spawn(len(exp.phases))
    worlds = _worlds(world_texts)
    learner = Controller(tree.learner, np.random.default_rng(learner_ss))
    n_trials = total_trials(exp)
    steps = Recorder(STEPS_SCHEMA, capacity=min(exp.max_steps, 120) * n_trials, blocks={"situation": SITUATION_COLUMNS})
    trials = Recorder(TRIALS_SCHEMA, capacity=n_trials, blocks={"final_situation": FINAL_SITUATION_COLUMNS})
    snapshots: list[bytes] = []
    trial_starts: list[int] = []
    trial = 0
    with tempfile.TemporaryDirectory(prefix="teseo-run-") as tmp:
        for phase, phase_ss in zip(exp.phases, phase_seeds):
            world = worlds[phase.world]
            # One env per phase (the world may change between phases); its own seed
            # from the run's sequence, so the rebuild is as deterministic as a swap.
            env = OfficeEnv(world=world, config=tree.env, sensor_noise=exp.sensor_noise,
                            odometry_noise=exp.odometry_noise)
            try:
                for k in range(phase.trials):
                    trial += 1
                    trial_starts.append(len(steps))
                    if k == 0:
                        obs, info = env.reset(seed=int(phase_ss.generate_state(1)[0]))
                    else:
                        obs, info = env.reset()
                    summary = _run_trial(env, learner, steps, run, trial, phase.name, obs, info, exp.max_steps)
                    learner.end_trial(summary["reached"])
                    trials.append({**summary, "world": world.name, "n_exemplars": learner.n_exemplars,
                                   "n_modules": learner.n_modules})
                    snapshots.append(snapshot_bytes(learner, Path(tmp)))
                    if progress is not None:
                        progress({"run": run, "trial": trial, "steps": summary["steps"], "reached": summary["reached"]})
            finally:
                env.close()
    steps_table = steps.table()
    groups = [steps_table.slice(a, b - a) for a, b in trial_row_groups(trial_starts, len(steps), ROW_GROUP_ROWS)]
    steps_bytes = write_row_groups(groups, STEPS_SCHEMA, f"run {run} steps")
    return RunResult(
        run=run,
        steps=steps_bytes,
        steps_rows=steps_table.num_rows,
        trials=parquet_bytes(trials.table(), TRIALS_SCHEMA, f"run {run} trials"),
        snapshots=tuple(snapshots),
        wall_seconds=time.perf_counter() - started,
    )


def trial_row_groups(starts: list[int], n_rows: int, max_rows: int) -> list[tuple[int, int]]:
    """(begin, end) row ranges of whole trials, each at most ``max_rows`` unless one trial is longer."""
    bounds = starts[1:] + [n_rows]
    groups: list[tuple[int, int]] = []
    for a, b in zip(starts, bounds):
        if groups and b - groups[-1][0] <= max_rows:
            groups[-1] = (groups[-1][0], b)
        else:
            groups.append((a, b))
    return groups


def _run_trial(env: Any, learner: Any, steps: Recorder, run: int, trial: int, phase: str,
               obs: np.ndarray, info: dict[str, Any], max_steps: int) -> dict[str, Any]:
    """Drive one trial to the goal or the step limit, recording every decision step."""
    start = (float(info["x"]), float(info["y"]))
    total = 0.0
    path = 0.0
    collisions = emergencies = reflex_steps = 0
    min_clearance = math.inf
    terminated = truncated = False
    n = 0
    for step in range(max_steps):
        # The learner's inputs, recorded below exactly as given (obs is float32, as stored).
        reflex_deg, b_est = float(info["reflex_action_deg"]), float(info["b_estimate"])
        d = learner.decide(obs, reflex_deg, info["reflex"], b_est)
        action = np.array([wrap_deg(float(d.action_deg)) / 180.0], dtype=np.float32)
        next_obs, z, terminated, truncated, next_info = env.step(action)
        # the step limit is the runner's (experiment.max_steps), whatever the env's own
        truncated = bool(truncated) or (not terminated and step + 1 >= max_steps)
        lrn = learner.learn(float(z), next_obs, float(next_info["b_estimate"]))
        steps.append({
            "run": run, "trial": trial, "step": step, "phase": phase, "t": info["t"],
            "x": info["x"], "y": info["y"], "heading": info["heading"],
            "odo_x": info["odo_x"], "odo_y": info["odo_y"], "odo_heading": info["odo_heading"],
            "goal_x": info["goal_x"], "goal_y": info["goal_y"], "situation": obs,
            "action_deg": d.action_deg, "prototype_deg": d.prototype_deg,
            "exploration_deg": d.exploration_deg, "mu": d.mu, "sigma": d.sigma,
            "source": d.source, "reflex": d.reflex, "module": d.module,
            "reward": z, "td_error": lrn.td_error, "b_value": d.b_value,
            "n_exemplars": learner.n_exemplars, "n_modules": learner.n_modules,
            "collision": bool(next_info["collision"]), "emergency": bool(next_info["emergency"]),
            "bumpers": int(next_info["bumpers"]), "min_range": next_info["min_range"],
            "terminated": bool(terminated), "truncated": truncated, "opportunity": lrn.opportunity,
            "reflex_action_deg": reflex_deg, "b_estimate": b_est,
        })
        total += float(z)
        path += math.hypot(float(next_info["x"]) - float(info["x"]), float(next_info["y"]) - float(info["y"]))
        collisions += bool(next_info["collision"])
        emergencies += bool(next_info["emergency"])
        reflex_steps += d.source == "reflex"
        min_clearance = min(min_clearance, float(next_info["min_range"]))
        obs, info = next_obs, next_info
        n = step + 1
        if terminated or truncated:
            break
    return {
        "run": run, "trial": trial, "phase": phase,
        "goal_x": info["goal_x"], "goal_y": info["goal_y"],
        "start_x": start[0], "start_y": start[1], "final_x": info["x"], "final_y": info["y"],
        "steps": n, "total_reinforcement": total, "reached": bool(info["reached"]), "truncated": bool(truncated),
        "collisions": collisions, "emergencies": emergencies, "path_length": path,
        "min_clearance": min_clearance, "reflex_share": reflex_steps / max(1, n),
        "sim_seconds": float(info["t"]),
        # what the last learn() got as the next situation and b̂ (no step row holds them)
        "final_b_estimate": float(info["b_estimate"]), "final_situation": obs,
    }


# -- the driver -------------------------------------------------------------------------


def _json_plain(value: Any) -> Any:
    import json

    return json.loads(json.dumps(value))


def _first_difference(a: Any, b: Any, where: str = "") -> str | None:
    """Dotted path of the first place two JSON values differ (None when equal)."""
    if isinstance(a, dict) and isinstance(b, dict):
        for k in list(a) + [k for k in b if k not in a]:
            if k not in a or k not in b:
                return f"{where}{k}"
            d = _first_difference(a[k], b[k], f"{where}{k}.")
            if d:
                return d
        return None
    if isinstance(a, list) and isinstance(b, list) and len(a) == len(b):
        for i, (x, y) in enumerate(zip(a, b)):
            d = _first_difference(x, y, f"{where}{i}.")
            if d:
                return d
        return None
    return None if a == b else where.rstrip(".") or "(root)"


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


def _verify(root: Path, rel: str, entry: dict[str, Any]) -> bool:
    p = root / rel
    return p.is_file() and p.stat().st_size == entry["bytes"] and sha256_file(p) == entry["sha256"]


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
    config = _json_plain(config_to_dict(tree))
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
    diff = _first_difference(manifest.get("config"), config)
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
    trials_ok = TRIALS_PATH in files and _verify(out, TRIALS_PATH, files[TRIALS_PATH])
    trials_all = pq.read_table(out / TRIALS_PATH) if trials_ok else None
    tables: dict[int, pa.Table] = {}
    todo = []
    for r in manifest["runs"]:
        run = r["run"]
        ok = (trials_all is not None and r["status"] == COMPLETE and len(r.get("snapshots", [])) == total_trials(exp)
              and all(_verify(out, rel, e) for rel, e in r["files"].items()))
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
    need_probe = not (PROBE_PATH in files and _verify(out, PROBE_PATH, files[PROBE_PATH]))
    # Resumed runs must encode exactly as the first ones did.
    diff = _first_difference(manifest.get("versions"), fresh_manifest["versions"])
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
    from teseo_bullet.experiments import backends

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

    def on_result(task: tuple, result: Any) -> None:
        if task[0] == "probe":
            entry = atomic_write(out / PROBE_PATH, result.data, rows=result.rows)
            manifest["files"][PROBE_PATH] = entry.to_dict()
            write_manifest(out, manifest)
            return
        run = task[1]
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

    tasks: list[tuple] = ([("probe",)] if plan.need_probe else []) + [("run", r) for r in plan.todo_runs]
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


def table1(trials: Any, learn_trials: int) -> dict[str, tuple[float, float]]:
    """Mean and population std over runs of the last "learn" trial, Table 1's quantities.

    Population (ddof = 0), as the chapter's Table 1 and ``teseo-bullet report`` compute it
    (``teseo_bullet.analysis.transforms``: only that reproduces the paper's printed decimals).
    """
    last = trials[(trials["phase"] == "learn") & (trials["trial"] == learn_trials)]
    out = {}
    for col in PAPER_TABLE1:
        v = last[col].to_numpy(dtype=float)
        out[col] = (float(v.mean()) if len(v) else math.nan, float(v.std(ddof=0)) if len(v) else 0.0)
    return out


def format_table1(ours: dict[str, tuple[float, float]], runs: int, trial: int) -> str:
    labels = {"total_reinforcement": "total reinforcement", "steps": "steps",
              "n_exemplars": "exemplars", "n_modules": "modules"}
    lines = [f"Table 1 — trial {trial}, mean (population std) over {runs} runs", f"{'':22s}{'ours':>18s}{'paper':>18s}"]
    for col, (pm, ps) in PAPER_TABLE1.items():
        m, s = ours[col]
        lines.append(f"{labels[col]:22s}{f'{m:.2f} ({s:.2f})':>18s}{f'{pm:.2f} ({ps:.2f})':>18s}")
    return "\n".join(lines)
