"""One run of an experiment, from its seed: the per-step loop between the env and the learner.

A worker (:func:`compute_run`) does one run — one environment per phase, one learner across
all trials — and returns its files as bytes; the driver (:mod:`teseo_bullet.experiments.runner`)
writes them. Per decision step (SPEC §3, §7): ``decide`` with the reflex proposal from
``info`` → ``env.step([action_deg / 180])`` → ``learn(z, x_next, info_next["b_estimate"])``;
at a trial's end ``end_trial(reached)`` and a snapshot of the learner. Every input of the
learner is recorded bit for bit (the steps' situation, ``reflex_action_deg``, ``reflex``,
``b_estimate``, ``reward``; the trials' ``final_*``), so its snapshots can be recomputed from
the dataset (:mod:`teseo_bullet.experiments.snapshots`).

What the loop needs of an environment and of a learner is :class:`Env` and :class:`Learner`;
one step's row is a :class:`StepRecord`, whose fields are the steps table's columns.
"""

from __future__ import annotations

import dataclasses
import math
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

from teseo_bullet.angles import wrap_deg
from teseo_bullet.experiments.config import TeseoConfig, total_trials
from teseo_bullet.experiments.manifest import run_seeds, run_streams
from teseo_bullet.experiments.recorder import Recorder
from teseo_bullet.experiments.schema import FINAL_SITUATION_COLUMNS, SITUATION_COLUMNS, STEPS_SCHEMA, TRIALS_SCHEMA
from teseo_bullet.experiments.snapshots import snapshot_bytes
from teseo_bullet.experiments.writer import ROW_GROUP_ROWS, parquet_bytes, write_row_groups

if TYPE_CHECKING:
    from teseo_bullet.learner.records import Decision, Learning

Progress = Callable[[dict[str, Any]], None]


class Env(Protocol):
    """What the rollout needs of an environment (``OfficeEnv`` is one): Gymnasium's reset and
    step, with ``info`` carrying the reflexes' proposal, b̂ and the robot's state (docs/env.md)."""

    def reset(self, *, seed: int | None = None) -> tuple[np.ndarray, dict[str, Any]]: ...

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]: ...

    def close(self) -> None: ...


class Learner(Protocol):
    """What the rollout needs of a learner (``teseo_bullet.learner.Controller`` is one)."""

    @property
    def n_exemplars(self) -> int: ...

    @property
    def n_modules(self) -> int: ...

    def decide(self, x: Any, reflex_action_deg: float, reflex: str | None, b_estimate: float) -> Decision: ...

    def learn(self, z: float, x_next: Any, b_estimate_next: float) -> Learning: ...

    def end_trial(self, reached: bool) -> None: ...


@dataclass(slots=True)
class StepRecord:
    """One decision step, as the steps table stores it (fields in the schema's order; the
    40-vector ``situation`` fills its 40 columns). Values are kept exactly as the env and the
    learner gave them: the schema's types are applied when the table is built."""

    run: int
    trial: int
    step: int
    phase: str
    t: float
    x: float
    y: float
    heading: float
    odo_x: float
    odo_y: float
    odo_heading: float
    goal_x: float
    goal_y: float
    situation: np.ndarray
    action_deg: float
    prototype_deg: float
    exploration_deg: float
    mu: float
    sigma: float
    source: str
    reflex: str | None
    module: int
    reward: float
    td_error: float
    b_value: float
    n_exemplars: int
    n_modules: int
    collision: bool
    emergency: bool
    bumpers: int
    min_range: float
    terminated: bool
    truncated: bool
    opportunity: str
    reflex_action_deg: float
    b_estimate: float
    prototype_module: int

    def row(self) -> dict[str, Any]:
        """The row the steps :class:`Recorder` takes."""
        return {name: getattr(self, name) for name in _STEP_FIELDS}


_STEP_FIELDS = tuple(f.name for f in dataclasses.fields(StepRecord))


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
                    summary = run_trial(env, learner, steps, run, trial, phase.name, obs, info, exp.max_steps)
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


def run_trial(env: Env, learner: Learner, steps: Recorder, run: int, trial: int, phase: str,
              obs: np.ndarray, info: dict[str, Any], max_steps: int) -> dict[str, Any]:
    """Drive one trial to the goal or the step limit, recording every decision step; return
    the trial's row (without the world's name and the learner's sizes)."""
    start = (float(info["x"]), float(info["y"]))
    total = 0.0
    path = 0.0
    collisions = emergencies = reflex_steps = network_steps = lent_steps = 0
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
        steps.append(StepRecord(
            run=run, trial=trial, step=step, phase=phase, t=info["t"],
            x=info["x"], y=info["y"], heading=info["heading"],
            odo_x=info["odo_x"], odo_y=info["odo_y"], odo_heading=info["odo_heading"],
            goal_x=info["goal_x"], goal_y=info["goal_y"], situation=obs,
            action_deg=d.action_deg, prototype_deg=d.prototype_deg,
            exploration_deg=d.exploration_deg, mu=d.mu, sigma=d.sigma,
            source=d.source, reflex=d.reflex, module=d.module,
            reward=z, td_error=lrn.td_error, b_value=d.b_value,
            n_exemplars=learner.n_exemplars, n_modules=learner.n_modules,
            collision=bool(next_info["collision"]), emergency=bool(next_info["emergency"]),
            bumpers=int(next_info["bumpers"]), min_range=next_info["min_range"],
            terminated=bool(terminated), truncated=truncated, opportunity=lrn.opportunity,
            reflex_action_deg=reflex_deg, b_estimate=b_est, prototype_module=d.prototype_module,
        ).row())
        total += float(z)
        path += math.hypot(float(next_info["x"]) - float(info["x"]), float(next_info["y"]) - float(info["y"]))
        collisions += bool(next_info["collision"])
        emergencies += bool(next_info["emergency"])
        reflex_steps += d.source == "reflex"
        network_steps += d.source == "network"
        lent_steps += d.source == "network" and d.prototype_module != d.module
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
        "lent_share": lent_steps / network_steps if network_steps else math.nan,
    }
