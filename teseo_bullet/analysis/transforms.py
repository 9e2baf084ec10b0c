"""Pure transforms of a dataset's tables: DataFrame in, DataFrame out.

Nothing here reads a file or draws: the loaders (:mod:`teseo_bullet.analysis.load`) give the
tables, these functions reduce them, and :mod:`teseo_bullet.analysis.plots` draws the result.
Column names are those of the dataset layout (``datasets/README.md``).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
import pandas as pd

from teseo_bullet.angles import wrap_deg
from teseo_bullet.paper import PAPER_TABLE1
from teseo_bullet.nomad import ROBOT_RADIUS_M
from teseo_bullet.task.situation import GOAL_SLICE, IR_SLICE, SONAR_SLICE

# The chapter's standard deviations are population ones (teseo_bullet.paper), hence ddof 0.
DEFAULT_DDOF = 0

#: The per-trial quantities of the learning curves (paper figs 7-9), in the order drawn.
CURVE_METRICS: tuple[str, ...] = ("total_reinforcement", "steps", "n_exemplars", "n_modules")

#: Human labels for the metrics, shared by the tables and the plots.
METRIC_LABELS: dict[str, str] = {
    "total_reinforcement": "Total reinforcement",
    "steps": "Steps",
    "n_exemplars": "Exemplars",
    "n_modules": "Modules",
    "reflex_share": "Reflex share",
    "path_length": "Path length (m)",
    "path_efficiency": "Path efficiency (path / shortest)",
    "shortest_path": "Shortest collision-free path (m)",
    "mean_clearance": "Mean clearance (m)",
    "min_clearance": "Minimum clearance (m)",
}


def _require(df: pd.DataFrame, columns: Sequence[str], what: str) -> None:
    missing = [c for c in columns if c not in df.columns]
    if missing:
        raise KeyError(f"{what} needs column(s) {missing}; it has {list(df.columns)}")


def _known_metric(what: str, metric: str) -> None:
    from teseo_bullet.learner.config import METRICS

    if metric not in METRICS:
        raise ValueError(f"{what}: metric must be one of {', '.join(METRICS)}, got {metric!r}")


def _positive_distance(name: str, value: Any) -> None:
    if (isinstance(value, bool) or not isinstance(value, (int, float))
            or not (math.isfinite(value) and value > 0)):
        raise ValueError(f"{name} must be a positive finite distance, got {value!r}")


def _nearest_places(xy: np.ndarray, places: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For each row of ``xy`` (N, 2), the index of the nearest row of ``places`` (M ≥ 1, 2) and its distance."""
    dist = np.hypot(xy[:, None, 0] - places[None, :, 0], xy[:, None, 1] - places[None, :, 1])
    k = dist.argmin(axis=1)
    return k, dist[np.arange(len(xy)), k]


def select_phase(df: pd.DataFrame, phase: str | Sequence[str] | None) -> pd.DataFrame:
    """Rows of ``df`` whose ``phase`` is ``phase`` (or one of them); all rows for ``None``."""
    if phase is None or "phase" not in df.columns:
        return df
    phases = [phase] if isinstance(phase, str) else list(phase)
    return df[df["phase"].astype(str).isin(phases)]


def learning_curves(
    trials: pd.DataFrame,
    metrics: Sequence[str] = CURVE_METRICS,
    *,
    phase: str | Sequence[str] | None = "learn",
    ddof: int = DEFAULT_DDOF,
) -> pd.DataFrame:
    """Mean and standard deviation over runs of each metric, per trial (figs 7-9).

    Returns one row per (trial, metric) with columns ``trial``, ``metric``, ``mean``, ``std``
    and ``n_runs``, sorted by metric (in the order given) then trial.
    """
    _require(trials, ["run", "trial", *metrics], "learning_curves")
    t = select_phase(trials, phase)
    # float64 before reducing: float32 columns (e.g. reflex_share) would be averaged in float32
    grouped = t.astype({m: np.float64 for m in metrics}).groupby("trial", sort=True)
    parts = []
    for metric in metrics:
        values = grouped[metric]
        part = pd.DataFrame(
            {
                "trial": np.asarray(values.mean().index, dtype=np.int64),
                "metric": metric,
                "mean": values.mean().to_numpy(dtype=np.float64),
                "std": values.std(ddof=ddof).to_numpy(dtype=np.float64),
                "n_runs": values.count().to_numpy(dtype=np.int64),
            }
        )
        parts.append(part)
    if not parts:
        return pd.DataFrame(columns=["trial", "metric", "mean", "std", "n_runs"])
    return pd.concat(parts, ignore_index=True)


def final_trials(trials: pd.DataFrame, *, phase: str | Sequence[str] | None = "learn") -> pd.DataFrame:
    """The last trial of each run (within ``phase``): the paper's "final performance"."""
    _require(trials, ["run", "trial"], "final_trials")
    t = select_phase(trials, phase)
    last = t.groupby("run")["trial"].transform("max")
    return t[t["trial"] == last].sort_values("run").reset_index(drop=True)


def clearance(steps: pd.DataFrame) -> pd.DataFrame:
    """Mean and minimum clearance (``min_range``, m from the robot's surface) per trial.

    Returns one row per (run, trial) with ``mean_clearance`` and ``min_clearance``.
    """
    _require(steps, ["run", "trial", "min_range"], "clearance")
    g = steps.groupby(["run", "trial"], sort=True)["min_range"]
    out = pd.DataFrame({"mean_clearance": g.mean().astype(np.float64), "min_clearance": g.min().astype(np.float64)})
    return out.reset_index()


def reflex_share(steps: pd.DataFrame) -> pd.DataFrame:
    """Share of the steps of each trial where a reflex acted (``source == "reflex"``).

    Returns one row per (run, trial) with ``steps``, ``reflex_steps`` and ``reflex_share``.
    (``trials.parquet`` also carries ``reflex_share``; this recomputes it from the steps.)
    """
    _require(steps, ["run", "trial", "source"], "reflex_share")
    is_reflex = steps["source"].astype(str).eq("reflex")
    g = is_reflex.groupby([steps["run"], steps["trial"]], sort=True)
    out = pd.DataFrame({"steps": g.size(), "reflex_steps": g.sum().astype(np.int64)})
    out["reflex_share"] = out["reflex_steps"] / out["steps"]
    return out.reset_index()


def lent_prototypes(steps: pd.DataFrame) -> pd.DataFrame:
    """How often §4.2's k_exp rule lent a network step another module's prototype, and what it cost.

    A network step uses the pa of ``prototype_module``; it is *lent* when that is not the
    winning ``module`` (c_j was divisible by k_exp and a better-valued module was active).
    Returns one row per (run, trial) with ``network_steps``, ``lent``, ``lent_share`` (NaN
    without network steps), the mean ``reward`` of the lent and of the own-prototype steps
    (``lent_reward``, ``own_reward``; NaN where there are none), and how many of each got
    z = −3, a contact, an emergency or a too-near reading (``lent_worst``, ``own_worst``).
    Trials without network steps have a row of zeros and NaNs.
    """
    from teseo_bullet.task.reinforcement import WORST_REINFORCEMENT

    _require(steps, ["run", "trial", "source", "module", "prototype_module", "reward"], "lent_prototypes")
    network = steps["source"].astype(str).eq("network").to_numpy()
    lent = network & (steps["prototype_module"].to_numpy() != steps["module"].to_numpy())
    own = network & ~lent
    z = steps["reward"].to_numpy(np.float64)
    worst = z <= WORST_REINFORCEMENT
    frame = pd.DataFrame({"run": steps["run"].to_numpy(), "trial": steps["trial"].to_numpy(),
                          "network": network, "lent": lent, "own": own,
                          "lent_z": np.where(lent, z, 0.0), "own_z": np.where(own, z, 0.0),
                          "lent_worst": lent & worst, "own_worst": own & worst})
    g = frame.groupby(["run", "trial"], sort=True).sum()
    out = pd.DataFrame({"network_steps": g["network"].astype(np.int64), "lent": g["lent"].astype(np.int64)})
    def per(total: pd.Series, count: pd.Series) -> pd.Series:   # NaN where nothing was counted
        return total / count.where(count > 0)

    out["lent_share"] = per(g["lent"], g["network"])
    out["lent_reward"] = per(g["lent_z"], g["lent"])
    out["own_reward"] = per(g["own_z"], g["own"])
    out["lent_worst"] = g["lent_worst"].astype(np.int64)
    out["own_worst"] = g["own_worst"].astype(np.int64)
    return out.reset_index()


def reflex_consistency(steps: pd.DataFrame, *, radius_m: float = 0.01, reference_trial: int = 1) -> pd.DataFrame:
    """How often the reflexes propose another action at a place they proposed one before.

    The network copies the reflexes' choice into a field; that copy is a rule of the situation
    only if the reflexes would choose the same again there. For every step of a later trial of a
    run whose sensed position (``x``, ``y``, before the move) lies within ``radius_m`` of a step
    of ``reference_trial``, the two ``reflex_action_deg`` are compared (the reflexes propose at
    every step, whoever acts). Returns one row per (run, trial) after the reference: ``steps``,
    ``matched`` (steps with such a place) and ``differs`` (of those, with another proposal),
    ``differs_share`` (NaN where nothing matched).
    """
    _require(steps, ["run", "trial", "x", "y", "reflex_action_deg"], "reflex_consistency")
    _positive_distance("radius_m", radius_m)
    rows = []
    for run, r in steps.groupby("run", sort=True):
        ref = r[r["trial"] == reference_trial]
        p = ref[["x", "y"]].to_numpy(np.float64)
        a = ref["reflex_action_deg"].to_numpy(np.float64)
        for trial, q in r[r["trial"] > reference_trial].groupby("trial", sort=True):
            matched = differs = 0
            if len(p):
                k, dist = _nearest_places(q[["x", "y"]].to_numpy(np.float64), p)
                near = dist <= radius_m
                turn = np.abs(wrap_deg(q["reflex_action_deg"].to_numpy(np.float64)[near] - a[k[near]]))
                matched, differs = int(near.sum()), int((turn > 1e-3).sum())
            rows.append({"run": run, "trial": trial, "steps": len(q), "matched": matched, "differs": differs})
    out = pd.DataFrame(rows, columns=["run", "trial", "steps", "matched", "differs"])
    for c in ("run", "trial", "steps", "matched", "differs"):
        out[c] = out[c].astype(np.int64)
    out["differs_share"] = out["differs"] / out["matched"].where(out["matched"] > 0)
    return out


def route_spread(steps: pd.DataFrame, *, near_m: float = 0.05) -> pd.DataFrame:
    """How far each trial's decisions lie from the places where the previous trial decided.

    An exemplar is centred on the situation of one decision, and an L1 field of the default
    width spans a few centimetres of floor (docs/env.md, "The IR reading"), so a route is kept
    only where a trial decides near where the one before it did. For every step of trial t ≥ 2
    of a run (position ``x``, ``y``, before the move), the distance to the nearest step of
    trial t − 1 is taken. Returns one row per (run, trial) that has a previous trial: ``steps``,
    ``median_m`` (the median of those distances) and ``far_share`` (the share farther than
    ``near_m``).
    """
    _require(steps, ["run", "trial", "x", "y"], "route_spread")
    _positive_distance("near_m", near_m)
    rows = []
    for run, r in steps.groupby("run", sort=True):
        by_trial = {t: q[["x", "y"]].to_numpy(np.float64) for t, q in r.groupby("trial", sort=True)}
        for trial, xy in by_trial.items():
            prev = by_trial.get(trial - 1)
            if prev is None or not len(prev) or not len(xy):
                continue
            d = _nearest_places(xy, prev)[1]
            rows.append({"run": run, "trial": trial, "steps": len(xy), "median_m": float(np.median(d)),
                         "far_share": float((d > near_m).mean())})
    out = pd.DataFrame(rows, columns=["run", "trial", "steps", "median_m", "far_share"])
    for c in ("run", "trial", "steps"):
        out[c] = out[c].astype(np.int64)
    return out.astype({"median_m": np.float64, "far_share": np.float64})


def situation_spread(steps: pd.DataFrame, *, metric: str = "l1") -> pd.DataFrame:
    """How far apart a trial's consecutive situations lie, against how far its situations lie from
    the previous trial's.

    A module that keeps one step of a route wants a field wider than the second distance (the
    same step, trial after trial) and narrower than the first (the next step). For every trial
    t ≥ 2 of a run, in the distance ``metric`` names (the learner's readings: ``"l1"``,
    ``"euclidean"``, ``"squared"``) over the 40 components: ``step_median``, the median distance
    between consecutive situations of the trial (NaN for a one-step trial), and
    ``previous_median``, the median over its situations of the distance to the nearest situation
    of trial t − 1. Returns one row per (run, trial) that has a previous trial: ``run, trial,
    steps, step_median, previous_median``.
    """
    from teseo_bullet.analysis.maps import SITUATION_COLUMNS
    from teseo_bullet.learner.rules import distances

    _require(steps, ["run", "trial", "step", *SITUATION_COLUMNS], "situation_spread")
    _known_metric("situation_spread", metric)
    rows = []
    ordered = steps.sort_values(["run", "trial", "step"], kind="stable")
    for run, r in ordered.groupby("run", sort=True):
        by_trial = {t: q[list(SITUATION_COLUMNS)].to_numpy(np.float64) for t, q in r.groupby("trial", sort=True)}
        for trial, X in by_trial.items():
            prev = by_trial.get(trial - 1)
            if prev is None or not len(prev) or not len(X):
                continue
            step = [distances(X[i - 1:i], X[i], metric)[0] for i in range(1, len(X))]
            nearest = [distances(prev, x, metric).min() for x in X]
            rows.append({"run": run, "trial": trial, "steps": len(X),
                         "step_median": float(np.median(step)) if step else math.nan,
                         "previous_median": float(np.median(nearest))})
    out = pd.DataFrame(rows, columns=["run", "trial", "steps", "step_median", "previous_median"])
    for c in ("run", "trial", "steps"):
        out[c] = out[c].astype(np.int64)
    return out.astype({"step_median": np.float64, "previous_median": np.float64})


def field_cover(steps: pd.DataFrame, *, radius: float = 0.4, metric: str = "l1") -> pd.DataFrame:
    """How many fields of one width it takes to cover each run's situations, whatever the learner did.

    The situations of a run are taken in order (trial, step); each that lies at ``radius`` or
    more, in the distance ``metric`` names (the learner's readings: ``"l1"``, ``"euclidean"``,
    ``"squared"``), from every centre kept so far becomes a centre. That is what fields of that
    width need to hold the run's situations if centres stay where they were made; a learner
    that tunes (eq. 6.6) and widens its fields may need fewer. Returns one row per run:
    ``run, situations, centres``.
    """
    from teseo_bullet.analysis.maps import SITUATION_COLUMNS
    from teseo_bullet.learner.rules import distances

    _require(steps, ["run", "trial", "step", *SITUATION_COLUMNS], "field_cover")
    _positive_distance("radius", radius)
    _known_metric("field_cover", metric)
    rows = []
    for run, r in steps.sort_values(["run", "trial", "step"], kind="stable").groupby("run", sort=True):
        X = r[list(SITUATION_COLUMNS)].to_numpy(np.float64)
        centres = np.empty_like(X)
        n = 0
        for x in X:
            if n == 0 or distances(centres[:n], x, metric).min() >= radius:
                centres[n] = x
                n += 1
        rows.append({"run": run, "situations": len(X), "centres": n})
    return pd.DataFrame(rows, columns=["run", "situations", "centres"]).astype(np.int64)


def exemplar_origins(steps: pd.DataFrame) -> pd.DataFrame:
    """Where the exemplars come from: each step that made one, and its nearest earlier one.

    A step made an exemplar where ``n_exemplars`` rose from the run's previous step (the first
    step of a run, where it is above 0): a reflex step in a situation no field covers (§6.1),
    or an e_u after a "rather badly" step (§6.3). Either is centred on the step's situation.
    For each such step after a run's first, the nearest situation of an earlier exemplar-making
    step of the same run, in L1 over the 40 components, is found. Returns one row per
    exemplar-making step: ``run, trial, step, made`` (how many), ``source, opportunity`` where
    the table has them, ``nearest_l1`` and its parts ``ir_l1, sonar_l1, goal_l1``, and
    ``floor_m``, the distance between the two positions (NaN for a run's first). The earlier
    exemplar's centre may since have been tuned (eq. 6.6) by η a (x − v), so ``nearest_l1`` is
    the distance to where it was made.
    """
    from teseo_bullet.analysis.maps import SITUATION_COLUMNS

    cols = ["run", "trial", "step", "x", "y", "n_exemplars", *SITUATION_COLUMNS]
    _require(steps, cols, "exemplar_origins")
    extra = [c for c in ("source", "opportunity") if c in steps.columns]
    parts = {"ir_l1": IR_SLICE, "sonar_l1": SONAR_SLICE, "goal_l1": GOAL_SLICE}
    rows = []
    for run, r in steps.sort_values(["run", "trial", "step"], kind="stable").groupby("run", sort=True):
        count = r["n_exemplars"].to_numpy(np.int64)
        made = np.diff(count, prepend=0)
        idx = np.flatnonzero(made > 0)
        X = r[list(SITUATION_COLUMNS)].to_numpy(np.float64)[idx]
        xy = r[["x", "y"]].to_numpy(np.float64)[idx]
        meta = r.iloc[idx]
        for n, i in enumerate(idx):
            row = {"run": run, "trial": int(meta["trial"].iloc[n]), "step": int(meta["step"].iloc[n]),
                   "made": int(made[i]), **{c: meta[c].iloc[n] for c in extra}}
            if n == 0:
                row.update(nearest_l1=math.nan, floor_m=math.nan, **{k: math.nan for k in parts})
            else:
                diff = np.abs(X[:n] - X[n])
                j = int(diff.sum(axis=1).argmin())
                row.update(nearest_l1=float(diff[j].sum()), floor_m=float(np.hypot(*(xy[n] - xy[j]))),
                           **{k: float(diff[j, sl].sum()) for k, sl in parts.items()})
            rows.append(row)
    names = ["run", "trial", "step", "made", *extra, "nearest_l1", *parts, "floor_m"]
    out = pd.DataFrame(rows, columns=names)
    for c in ("run", "trial", "step", "made"):
        out[c] = out[c].astype(np.int64)
    return out


def trajectory(steps: pd.DataFrame, trials: pd.DataFrame, run: int, trial: int) -> pd.DataFrame:
    """The path of one trial: the sensed poses of its steps then the final pose.

    Each step row is the pose *before* its move, so the path is the steps' ``x``, ``y`` followed
    by the trial's ``final_x``, ``final_y``. Columns: ``x``, ``y``, ``source`` ("network",
    "reflex", or "end" for the final point), ``collision``, ``emergency`` — the last two tell
    whether the move that *leaves* that point collided or triggered the emergency stop.
    """
    _require(steps, ["run", "trial", "step", "x", "y", "source", "collision", "emergency"], "trajectory")
    _require(trials, ["run", "trial", "final_x", "final_y"], "trajectory")
    s = steps[(steps["run"] == run) & (steps["trial"] == trial)].sort_values("step")
    end = trials[(trials["run"] == run) & (trials["trial"] == trial)]
    if s.empty or end.empty:
        raise KeyError(f"no trial {trial} of run {run} in the dataset")
    path = pd.DataFrame(
        {
            "x": s["x"].to_numpy(np.float64),
            "y": s["y"].to_numpy(np.float64),
            "source": s["source"].astype(str).to_numpy(),
            "collision": s["collision"].to_numpy(bool),
            "emergency": s["emergency"].to_numpy(bool),
        }
    )
    last = pd.DataFrame(
        {
            "x": [float(end["final_x"].iloc[0])],
            "y": [float(end["final_y"].iloc[0])],
            "source": ["end"],
            "collision": [False],
            "emergency": [False],
        }
    )
    return pd.concat([path, last], ignore_index=True)


def phase_summary(
    trials: pd.DataFrame,
    metrics: Sequence[str] = ("total_reinforcement", "steps"),
    *,
    ddof: int = DEFAULT_DDOF,
) -> pd.DataFrame:
    """Per phase and trial: mean and std over runs of each metric, in the dataset's trial order.

    For the goal-change and obstacle experiments, whose phases ("learn", "goal2", "goal1",
    "obstacle", "after") follow each other in one run. Columns: ``phase``, ``trial``,
    ``phase_trial`` (1-based within the phase), ``metric``, ``mean``, ``std``, ``n_runs``.
    """
    _require(trials, ["run", "trial", "phase", *metrics], "phase_summary")
    order = trials.groupby(trials["phase"].astype(str))["trial"].min().sort_values()
    parts = []
    for phase in order.index:
        t = trials[trials["phase"].astype(str) == phase]
        curves = learning_curves(t, metrics, phase=None, ddof=ddof)
        curves.insert(0, "phase", phase)
        first = int(t["trial"].min())
        curves.insert(2, "phase_trial", curves["trial"] - first + 1)
        parts.append(curves)
    if not parts:
        return pd.DataFrame(columns=["phase", "trial", "phase_trial", "metric", "mean", "std", "n_runs"])
    return pd.concat(parts, ignore_index=True)


def shortest_path_length(
    world: Any,
    start_xy: tuple[float, float],
    goal_xy: tuple[float, float],
    *,
    robot_radius: float = ROBOT_RADIUS_M,
    cell: float = 0.05,
) -> float:
    """Length (m) of the shortest collision-free path for a disc of ``robot_radius``.

    ``world`` is a :class:`teseo_bullet.world.World`; the planner is
    :func:`teseo_bullet.planning.shortest_path` (A* on a grid of step ``cell`` m, then
    line-of-sight shortcuts: within about one cell of the true length); a world too large for
    a grid of that step gets the smallest step that fits (``planning.smallest_cell``). Returns
    ``nan`` when no path exists (or the start or goal is not free for that radius).
    """
    from teseo_bullet.planning import NoPathError, shortest_path, smallest_cell

    cell = max(cell, smallest_cell(world))
    try:
        result = shortest_path(world, (float(start_xy[0]), float(start_xy[1])), (float(goal_xy[0]), float(goal_xy[1])),
                               robot_radius=robot_radius, cell=cell)
    except NoPathError:
        return float("nan")
    return float(result.length)


def path_efficiency(
    trials: pd.DataFrame,
    worlds: Any,
    *,
    robot_radius: float = ROBOT_RADIUS_M,
    cell: float = 0.05,
    planner: Callable[..., float] | None = None,
) -> pd.DataFrame:
    """Add ``shortest_path`` (m) and ``path_efficiency`` = ``path_length / shortest_path`` per trial.

    ``worlds`` is either one World (used for every trial) or a mapping from the trials' ``world``
    name to a World (a name with no entry gives ``nan``). The shortest path runs from the trial's
    start to its goal, for a disc of ``robot_radius``; it is computed once per distinct
    (world, start, goal). Trials that did not reach the goal (``reached`` False) get ``nan``
    efficiency (their ``shortest_path`` is still filled in). The ratio is ≥ 1 for a detour, and may dip just below 1 because a trial
    ends as soon as the robot is within the goal radius. ``planner`` replaces
    :func:`shortest_path_length` (called as ``planner(world, start, goal, robot_radius=...)``),
    e.g. to test without the grid planner; ``cell`` (m) is the grid planner's step.
    """
    _require(trials, ["start_x", "start_y", "goal_x", "goal_y", "path_length"], "path_efficiency")
    if planner is None:
        def plan(world: Any, start: tuple[float, float], goal: tuple[float, float], *, robot_radius: float) -> float:
            return shortest_path_length(world, start, goal, robot_radius=robot_radius, cell=cell)
    else:
        plan = planner
    out = trials.copy()
    names = out["world"].astype(str) if "world" in out.columns else pd.Series([""] * len(out), index=out.index)
    cache: dict[tuple[str, float, float, float, float], float] = {}
    lengths = np.empty(len(out), dtype=np.float64)
    for i, (name, sx, sy, gx, gy) in enumerate(
        zip(names, out["start_x"], out["start_y"], out["goal_x"], out["goal_y"], strict=True)
    ):
        key = (name, float(sx), float(sy), float(gx), float(gy))
        if key not in cache:
            world = worlds.get(name) if isinstance(worlds, Mapping) else worlds
            cache[key] = float("nan") if world is None else plan(world, (key[1], key[2]), (key[3], key[4]), robot_radius=robot_radius)
        lengths[i] = cache[key]
    out["shortest_path"] = lengths
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = out["path_length"].to_numpy(np.float64) / lengths
    if "reached" in out.columns:  # a path that stopped short of the goal says nothing about efficiency
        ratio = np.where(out["reached"].to_numpy(bool), ratio, np.nan)
    out["path_efficiency"] = ratio
    return out


def table1(
    trials: pd.DataFrame,
    steps: pd.DataFrame | None = None,
    *,
    phase: str | Sequence[str] | None = "learn",
    ddof: int = DEFAULT_DDOF,
) -> pd.DataFrame:
    """Table 1: the final performance (last trial of each run), ours beside the paper's.

    One row per quantity (``metric``) with ``mean``, ``std``, ``n_runs``, ``paper_mean`` and
    ``paper_std`` (``nan`` where the paper gives none). Rows beyond the paper are added when the
    data has them: ``path_efficiency`` and ``shortest_path`` (if ``trials`` went through
    :func:`path_efficiency`), ``path_length``, ``reflex_share``, ``mean_clearance`` (needs ``steps``) and ``min_clearance``.
    """
    final = final_trials(trials, phase=phase)
    if steps is not None and len(final):
        clear = clearance(steps).drop(columns=["min_clearance"])
        final = final.merge(clear, on=["run", "trial"], how="left")
    rows = []
    extra = ("path_efficiency", "path_length", "shortest_path", "reflex_share", "mean_clearance", "min_clearance")
    for metric in (*CURVE_METRICS, *extra):
        if metric not in final.columns:
            continue
        values = final[metric].astype(np.float64)
        paper_mean, paper_std = PAPER_TABLE1.get(metric, (float("nan"), float("nan")))
        rows.append(
            {
                "metric": metric,
                "label": METRIC_LABELS.get(metric, metric),
                "mean": float(values.mean()) if values.count() else float("nan"),
                "std": float(values.std(ddof=ddof)) if values.count() > ddof else float("nan"),
                "n_runs": int(values.count()),
                "paper_mean": paper_mean,
                "paper_std": paper_std,
            }
        )
    return pd.DataFrame(rows, columns=["metric", "label", "mean", "std", "n_runs", "paper_mean", "paper_std"])


def table1_text(table: pd.DataFrame, trial: int) -> str:
    """Table 1's four rows as text, ours beside the paper's (the ``teseo-bullet run`` printout);
    ``table`` is :func:`table1`'s."""
    rows = table.set_index("metric")
    n_runs = int(rows["n_runs"].max()) if len(rows) else 0
    lines = [f"Table 1 — trial {trial}, mean (population std) over {n_runs} runs", f"{'':22s}{'ours':>18s}{'paper':>18s}"]
    for metric, (pm, ps) in PAPER_TABLE1.items():
        m, s = (rows.at[metric, "mean"], rows.at[metric, "std"]) if metric in rows.index else (math.nan, math.nan)
        label = METRIC_LABELS.get(metric, metric)
        lines.append(f"{label:22s}{f'{m:.2f} ({s:.2f})':>18s}{f'{pm:.2f} ({ps:.2f})':>18s}")
    return "\n".join(lines)


def per_trial_summary(
    trials: pd.DataFrame, metric: str, *, phase: str | Sequence[str] | None = "learn", ddof: int = DEFAULT_DDOF
) -> pd.DataFrame:
    """Mean and std over runs of one metric per trial: :func:`learning_curves` for one metric."""
    return learning_curves(trials, (metric,), phase=phase, ddof=ddof).drop(columns=["metric"])


def run_learning(
    trials: pd.DataFrame, *, late_from: int = 10, after: int = 5, phase: str | Sequence[str] | None = "learn"
) -> pd.DataFrame:
    """Did each run learn? One row per run of the phase's trials (numbered within the dataset).

    Columns: ``run``; ``steps_first`` (steps of the first trial); ``steps_late`` (mean steps of
    the trials numbered ≥ ``late_from``, or of the last trial when there are fewer); ``ratio``
    (``steps_late / steps_first``; the paper's runs go from ≈ 60 to 42.8, ≈ 0.7); ``reached``
    (trials that reached the goal) and ``all_reached``; ``collisions_after`` (collisions in the
    trials numbered > ``after``) and ``collision_free_after``.
    """
    _require(trials, ("run", "trial", "steps", "reached", "collisions"), "run_learning")
    t = select_phase(trials, phase)
    cols = ["run", "steps_first", "steps_late", "ratio", "reached", "all_reached", "collisions_after",
            "collision_free_after"]
    if t.empty:
        return pd.DataFrame(columns=cols)
    rows = []
    for run, g in t.sort_values(["run", "trial"]).groupby("run", sort=True):
        first = float(g["steps"].iloc[0])
        late_start = min(late_from, int(g["trial"].max()))
        late = float(g.loc[g["trial"] >= late_start, "steps"].mean())
        coll = int(g.loc[g["trial"] > after, "collisions"].sum())
        rows.append({"run": int(run), "steps_first": first, "steps_late": late, "ratio": late / first,
                     "reached": int(g["reached"].sum()), "all_reached": bool(g["reached"].all()),
                     "collisions_after": coll, "collision_free_after": coll == 0})
    return pd.DataFrame(rows, columns=cols)
