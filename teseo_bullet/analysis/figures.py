"""Dataset → Figure compositions (load, transform, plot) shared by the report and the scripts.

Each function takes an open :class:`~teseo_bullet.experiments.dataset.Dataset` and returns what
it drew with the numbers behind it, so ``analysis/*.py`` scripts and
:func:`~teseo_bullet.analysis.report.build_report` draw exactly the same figures.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from teseo_bullet.analysis import maps, plots, transforms
from teseo_bullet.analysis.load import dataset_worlds, snapshot_trials
from teseo_bullet.errors import DatasetError
from teseo_bullet.nomad import ROBOT_RADIUS_M

#: Trials whose paths the paper shows (figs 5 and 6); the run's last learning trial is added.
TRAJECTORY_TRIALS: tuple[int, ...] = (1, 10)
#: How many snapshots the module-territory figure shows side by side, at most.
MAX_TERRITORY_PANELS = 4
TRAJECTORY_COLUMNS = ["run", "trial", "step", "x", "y", "source", "collision", "emergency"]


@dataclass
class Drawn:
    """A figure and the table it was drawn from."""

    figure: Figure
    data: pd.DataFrame
    caption: str


def choose_run(ds: Any, run: int | None = None) -> int:
    """``run`` if the dataset has it complete, else the first complete run (DatasetError if none)."""
    runs = ds.runs
    if not runs:
        raise DatasetError(f"{ds.path}: no complete run")
    if run is None:
        return runs[0]
    if int(run) not in runs:
        raise DatasetError(f"{ds.path}: no complete run {run} (complete runs: {runs}); check --run")
    return int(run)


def learn_phase(trials: pd.DataFrame) -> str:
    """The learning phase's name: "learn", or the first phase of a dataset without one."""
    phases = list(dict.fromkeys(trials.sort_values(["run", "trial"])["phase"].astype(str)))
    if not phases:
        raise DatasetError("the dataset has no trials")
    return "learn" if "learn" in phases else phases[0]


def phases_of(trials: pd.DataFrame) -> list[str]:
    """The dataset's phases in the order they were run."""
    return list(dict.fromkeys(trials.sort_values(["run", "trial"])["phase"].astype(str)))


def _world_of(ds: Any, worlds: dict[str, Any], trials: pd.DataFrame) -> Any:
    name = str(trials["world"].iloc[0]) if len(trials) and "world" in trials.columns else None
    return worlds.get(name) if name in worlds else worlds[ds.manifest["world"]["name"]]


def trajectories(ds: Any, run: int | None = None, trial_list: Sequence[int] | None = None) -> Drawn:
    """Paths of trials 1, 10 and the last learning trial of a run (paper figs 5-6)."""
    run = choose_run(ds, run)
    trials = ds.trials()
    phase = learn_phase(trials)
    mine = trials[(trials["run"] == run) & (trials["phase"].astype(str) == phase)].sort_values("trial")
    if trial_list is None:
        last = int(mine["trial"].max())
        trial_list = [t for t in TRAJECTORY_TRIALS if t in set(mine["trial"])] + [last]
    trial_list = list(dict.fromkeys(int(t) for t in trial_list))
    known = set(trials.loc[trials["run"] == run, "trial"].astype(int))
    missing = [t for t in trial_list if t not in known]
    if missing:
        raise DatasetError(f"{ds.path}: run {run} has no trial {missing} (trials {min(known)}–{max(known)})")
    steps = ds.steps(runs=[run], trials=trial_list, columns=TRAJECTORY_COLUMNS)
    paths = {f"run {run}, trial {t}": transforms.trajectory(steps, trials, run, t) for t in trial_list}
    worlds = dataset_worlds(ds)
    fig = plots.plot_trajectories(paths, _world_of(ds, worlds, trials[(trials["run"] == run) & trials["trial"].isin(trial_list)]))
    data = pd.concat([p.assign(trial=t) for t, p in zip(trial_list, paths.values(), strict=True)], ignore_index=True)
    caption = (
        f"Trials {', '.join(map(str, trial_list))} of run {run}. Blue dots: the network chose the move; "
        "orange triangles: a reflex acted; red crosses: the move from there collided; purple squares: "
        "the emergency routine stopped it."
    )
    return Drawn(fig, data, caption)


def learning_curves(ds: Any, run: int | None = None) -> Drawn:
    """Total reinforcement, steps, exemplars and modules per trial (paper figs 7-9)."""
    run = choose_run(ds, run)
    trials = ds.trials()
    phase = learn_phase(trials)
    curves = transforms.learning_curves(trials, phase=phase)
    one = transforms.select_phase(trials, phase)
    one = one[one["run"] == run]
    fig = plots.plot_learning_curves(curves, one_run=one, one_run_label=f"run {run}")
    n = int(transforms.select_phase(trials, phase)["run"].nunique())
    caption = (
        f"Mean over {n} run(s) with a ±1 std band (population std, as the paper's Table 1), run {run} "
        "drawn thin; the green diamond is the paper's final value (Table 1)."
    )
    return Drawn(fig, curves, caption)


def reflex_share(ds: Any) -> Drawn:
    """Share of the steps of each trial where a reflex acted, mean ±1 std over runs."""
    trials = ds.trials()
    share = transforms.per_trial_summary(trials, "reflex_share", phase=learn_phase(trials))
    fig = plots.plot_per_trial(share, ylabel="share of steps where a reflex acted", title="Reflex share per trial", ylim=(0, 1))
    return Drawn(fig, share, "How much the reflexes still drive the robot as the network grows.")


def _snapshots(ds: Any, run: int) -> list[int]:
    if not (ds.path / "probe.parquet").is_file():
        raise DatasetError(f"{ds.path}: no probe.parquet, so no generalisation map")
    available = snapshot_trials(ds, run)
    if not available:
        raise DatasetError(f"{ds.path}: no controller snapshots for run {run}")
    return available


def situation_action(ds: Any, run: int | None = None, trial: int | None = None, *, goal_id: int = 0) -> Drawn:
    """The greedy move at every probe location of a run's controller after ``trial`` (paper fig 10).

    Default trial: the last learning trial with a snapshot.
    """
    run = choose_run(ds, run)
    available = _snapshots(ds, run)
    if trial is None:
        trials = ds.trials(runs=[run])
        learn = transforms.select_phase(trials, learn_phase(trials))
        last = int(learn["trial"].max())
        before = [t for t in available if t <= last]
        trial = before[-1] if before else available[-1]
    sa = maps.situation_action_map(ds.controller(run, int(trial)), ds.probe(), goal_id=goal_id)
    trials = ds.trials(runs=[run])
    world = _world_of(ds, dataset_worlds(ds), trials[trials["trial"] == int(trial)])
    goal = sa.attrs.get("goal")
    if goal is not None and max(abs(goal[0] - world.goal[0]), abs(goal[1] - world.goal[1])) > 1e-3:
        world = world.with_goal(goal)  # draw the goal the probe was sensed for
    fig = plots.plot_situation_action_map(sa, world, title=f"Situation-action map, run {run} after trial {trial}"
                                          + (f", goal {goal_id}" if goal_id else ""))
    caption = (
        f"The greedy move (prototype + μ) of the controller after trial {trial} at each of the {len(sa)} probe "
        f"locations, sensed with the turret facing the goal; orange where no module wins and the reflexes "
        f"would act ({int(sa['reflex'].sum())} locations)."
    )
    return Drawn(fig, sa, caption)


def module_territories(ds: Any, run: int | None = None, trial_list: Sequence[int] | None = None, *, goal_id: int = 0) -> Drawn:
    """Which module wins where, for several snapshots of a run side by side.

    Default: up to :data:`MAX_TERRITORY_PANELS` snapshots spread over the learning trials.
    """
    run = choose_run(ds, run)
    available = _snapshots(ds, run)
    if trial_list is None:
        trials = ds.trials(runs=[run])
        last = int(transforms.select_phase(trials, learn_phase(trials))["trial"].max())
        candidates = [t for t in available if t <= last] or available
        if len(candidates) > MAX_TERRITORY_PANELS:
            idx = np.linspace(0, len(candidates) - 1, MAX_TERRITORY_PANELS).round().astype(int)
            candidates = [candidates[i] for i in dict.fromkeys(idx.tolist())]
        trial_list = candidates
    loaded = ds.controllers(run, [int(t) for t in trial_list])  # one replay of the run serves every panel
    controllers = {int(t): loaded[int(t)] for t in trial_list}
    territories = maps.module_territories(controllers, ds.probe(), goal_id=goal_id)
    world = dataset_worlds(ds)[ds.manifest["world"]["name"]]
    fig = plots.plot_module_territories(territories, world)
    shares = maps.territory_shares(territories)
    covered = ", ".join(f"trial {r.trial}: {100 * r.network_share:.0f}%" for r in shares.itertuples())
    caption = (
        "Which module wins at each probe location (one colour per module, grey: reflexes). "
        f"Share of locations the network covers: {covered}."
    )
    return Drawn(fig, territories, caption)


def obstacle(ds: Any, run: int | None = None) -> Drawn:
    """The unexpected-obstacle trajectories (paper fig 11): the learned path, the first trial with
    the box, and the first trial after it."""
    run = choose_run(ds, run)
    trials = ds.trials(runs=[run]).sort_values("trial")
    phase = trials["phase"].astype(str)
    if not (phase == "obstacle").any():
        raise DatasetError(f"{ds.path}: no 'obstacle' phase (experiment {ds.manifest.get('experiment')!r})")
    learn = trials[phase == learn_phase(trials)]
    chosen = [(f"learned path, trial {int(learn['trial'].max())}", int(learn["trial"].max()))] if len(learn) else []
    for name, label in (("obstacle", "box on the path"), ("after", "box removed")):
        rows = trials[phase == name]
        if len(rows):
            chosen.append((f"{label}, trial {int(rows['trial'].iloc[0])}", int(rows["trial"].iloc[0])))
    steps = ds.steps(runs=[run], trials=[t for _, t in chosen], columns=TRAJECTORY_COLUMNS)
    paths = {label: transforms.trajectory(steps, trials, run, t) for label, t in chosen}
    worlds = dataset_worlds(ds)
    box_world = _world_of(ds, worlds, trials[phase == "obstacle"])
    fig = plots.plot_trajectories(paths, box_world)
    data = pd.concat([p.assign(trial=t) for (_, t), p in zip(chosen, paths.values(), strict=True)], ignore_index=True)
    caption = f"Run {run}, drawn on the world with the box ({box_world.name}): the learned path, the first trial with the box, the first after it."
    return Drawn(fig, data, caption)


def goal_change_trajectories(ds: Any, run: int | None = None) -> Drawn:
    """Goal change: the last path to the first goal, the first and last to the second (goal2),
    and the first back to the first goal (goal1), each on its own trial's world."""
    run = choose_run(ds, run)
    trials = ds.trials(runs=[run]).sort_values("trial")
    phase = trials["phase"].astype(str)
    if not (phase == "goal2").any():
        raise DatasetError(f"{ds.path}: no 'goal2' phase (experiment {ds.manifest.get('experiment')!r})")
    picks: list[tuple[str, int]] = []
    learn = trials[phase == learn_phase(trials)]
    if len(learn):
        picks.append((f"first goal, trial {int(learn['trial'].max())}", int(learn["trial"].max())))
    goal2 = trials[phase == "goal2"]["trial"].astype(int).tolist()
    picks.append((f"new goal (goal2), trial {goal2[0]}", goal2[0]))
    if len(goal2) > 1:
        picks.append((f"new goal (goal2), trial {goal2[-1]}", goal2[-1]))
    goal1 = trials[phase == "goal1"]["trial"].astype(int).tolist()
    if goal1:
        picks.append((f"first goal again (goal1), trial {goal1[0]}", goal1[0]))
    steps = ds.steps(runs=[run], trials=[t for _, t in picks], columns=TRAJECTORY_COLUMNS)
    paths = {label: transforms.trajectory(steps, trials, run, t) for label, t in picks}
    worlds = dataset_worlds(ds)
    panel_worlds = []
    for _, t in picks:
        row = trials[trials["trial"] == t]
        w = _world_of(ds, worlds, row)
        goal = (float(row["goal_x"].iloc[0]), float(row["goal_y"].iloc[0]))
        if max(abs(goal[0] - w.goal[0]), abs(goal[1] - w.goal[1])) > 1e-3:
            w = w.with_goal(goal)
        panel_worlds.append(w)
    fig = plots.plot_trajectories(paths, panel_worlds)
    data = pd.concat([p.assign(trial=t) for (_, t), p in zip(picks, paths.values(), strict=True)], ignore_index=True)
    return Drawn(fig, data, f"Run {run}: the learned path, learning the new goal, and back to the first goal.")


def phase_curves(ds: Any) -> Drawn:
    """Total reinforcement and steps per trial, coloured by phase (goal change, obstacle)."""
    summary = transforms.phase_summary(ds.trials())
    fig = plots.plot_phase_curves(summary)
    phases = ", ".join(dict.fromkeys(summary["phase"]))
    return Drawn(fig, summary, f"Total reinforcement and steps per trial, mean ±1 std over runs, by phase ({phases}).")


def table1(ds: Any, *, robot_radius: float = ROBOT_RADIUS_M) -> pd.DataFrame:
    """Table 1 (ours beside the paper's) with path efficiency and clearance, for a dataset."""
    trials = ds.trials()
    with_eff = transforms.path_efficiency(trials, dataset_worlds(ds), robot_radius=robot_radius)
    steps = ds.steps(columns=["run", "trial", "min_range"])
    return transforms.table1(with_eff, steps, phase=learn_phase(trials))
