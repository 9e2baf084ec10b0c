"""Figures of a dataset: each function takes tables (or arrays) and returns a matplotlib Figure.

Built on matplotlib's object API (``matplotlib.figure.Figure``), so nothing here touches a
global figure manager or a display; saving is the caller's business (``fig.savefig(path)``).
"""

from __future__ import annotations

import colorsys
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import pandas as pd
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator

from teseo_bullet.analysis.transforms import CURVE_METRICS, METRIC_LABELS, PAPER_TABLE1

NETWORK_COLOUR = "#1f77b4"
REFLEX_COLOUR = "#ff7f0e"
COLLISION_COLOUR = "#d62728"
EMERGENCY_COLOUR = "#9467bd"
PAPER_COLOUR = "#2ca02c"


def module_colour(module: int) -> tuple[float, float, float]:
    """A distinct, stable colour per module id (golden-ratio hue walk; grey for −1 = reflex)."""
    if module < 0:
        return (0.75, 0.75, 0.75)
    hue = (module * 0.6180339887498949) % 1.0
    value = (0.95, 0.75, 0.55)[module % 3]
    return colorsys.hsv_to_rgb(hue, 0.85, value)


def _map_axes(ax: Axes, world: Any | None, title: str | None = None) -> None:
    """The top-down base map (the world's obstacles and goal) under a path or a map."""
    if world is not None:
        from teseo_bullet.plotting import draw_world

        draw_world(ax, world)  # also sets the limits to the world's bounds
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    if title:
        ax.set_title(title, fontsize=10)


def _map_figure(n_panels: int, world: Any | None, *, panel_width: float = 5.5) -> tuple[Figure, list[Axes]]:
    """A figure of ``n_panels`` maps: one row up to three, then rows of two; unused axes hidden."""
    cols = n_panels if n_panels <= 3 else 2
    rows = -(-n_panels // cols)
    aspect = 0.75
    if world is not None:
        xmin, ymin, xmax, ymax = world.bounds
        aspect = (ymax - ymin) / max(xmax - xmin, 1e-9)
    height = min(max(panel_width * aspect + 0.9, 2.5), 9.0)
    fig = Figure(figsize=(panel_width * cols + 1.6, height * rows), layout="constrained")
    axes = list(fig.subplots(rows, cols, squeeze=False).ravel())
    for ax in axes[n_panels:]:
        ax.set_visible(False)
    return fig, axes[:n_panels]


def _points_per_metre(ax: Axes, world: Any | None) -> float:
    """Roughly how many typographic points one metre spans on ``ax`` (for marker sizes)."""
    if world is None:
        return 8.0
    xmin, _, xmax, _ = world.bounds
    fig_w_in = ax.figure.get_figwidth()
    n_cols = ax.get_subplotspec().get_gridspec().ncols
    axis_in = 0.8 * fig_w_in / n_cols
    return 72.0 * axis_in / max(xmax - xmin, 1e-9)


def probe_spacing(x: np.ndarray, y: np.ndarray) -> float:
    """The probe grid's step (m): the smallest gap between distinct coordinates (0.25 if unknown)."""
    gaps = [np.diff(np.unique(np.round(np.asarray(v, dtype=np.float64), 6))) for v in (x, y)]
    gaps = np.concatenate([g[g > 1e-6] for g in gaps])
    return float(gaps.min()) if gaps.size else 0.25


def _figure_legend(fig: Figure, ax: Axes) -> None:
    """One legend for the whole figure, outside the maps so it hides no part of the world."""
    handles, labels = ax.get_legend_handles_labels()
    unique = dict(zip(labels, handles, strict=True))
    if unique:
        fig.legend(list(unique.values()), list(unique.keys()), loc="outside right upper", fontsize=7, frameon=False)


def draw_trajectory(ax: Axes, path: pd.DataFrame, *, legend: bool = True) -> None:
    """Draw one path (:func:`~teseo_bullet.analysis.transforms.trajectory`) onto ``ax``.

    Network and reflex steps are told apart by colour and marker; a red cross marks a step whose
    move collided, a purple square one stopped by the emergency routine.
    """
    ax.plot(path["x"], path["y"], "-", color="0.35", lw=1.0, zorder=3)
    src = path["source"].astype(str)
    net = path[src == "network"]
    ref = path[src == "reflex"]
    ax.plot(net["x"], net["y"], "o", ms=3.5, color=NETWORK_COLOUR, label="network step", zorder=4)
    ax.plot(ref["x"], ref["y"], "^", ms=4.0, color=REFLEX_COLOUR, label="reflex step", zorder=4)
    col = path[path["collision"].astype(bool)]
    emg = path[path["emergency"].astype(bool)]
    ax.plot(col["x"], col["y"], "x", ms=8, mew=2, color=COLLISION_COLOUR, label="collision", zorder=5)
    ax.plot(emg["x"], emg["y"], "s", ms=7, mfc="none", mew=1.5, color=EMERGENCY_COLOUR, label="emergency stop", zorder=5)
    ax.plot(path["x"].iloc[:1], path["y"].iloc[:1], "o", ms=8, mfc="none", mew=2, color="k", label="start", zorder=5)
    ax.plot(path["x"].iloc[-1:], path["y"].iloc[-1:], "*", ms=11, color="k", label="end", zorder=5)
    if legend:
        ax.legend(loc="best", fontsize=7, framealpha=0.8)


def plot_trajectories(
    paths: Mapping[str, pd.DataFrame], world: Any | Sequence[Any] | None = None, *, suptitle: str | None = None
) -> Figure:
    """Several trial paths side by side on the world map (paper figs 5, 6 and 11).

    ``paths`` maps a panel title to a path table from
    :func:`~teseo_bullet.analysis.transforms.trajectory`. ``world`` is one World for every
    panel, or a sequence of one World per panel (e.g. with and without the box, or another goal).
    """
    per_panel = list(world) if isinstance(world, (list, tuple)) else [world] * len(paths)
    if len(per_panel) != len(paths):
        raise ValueError(f"plot_trajectories: {len(paths)} paths but {len(per_panel)} worlds")
    fig, axes = _map_figure(max(len(paths), 1), per_panel[0] if per_panel else None)
    for ax, (title, path), w in zip(axes, paths.items(), per_panel, strict=False):
        _map_axes(ax, w, title)
        draw_trajectory(ax, path, legend=False)
    _figure_legend(fig, axes[0])
    if suptitle:
        fig.suptitle(suptitle)
    return fig


def plot_learning_curves(
    curves: pd.DataFrame,
    *,
    one_run: pd.DataFrame | None = None,
    one_run_label: str = "one run",
    paper: Mapping[str, tuple[float, float]] = PAPER_TABLE1,
    metrics: Sequence[str] = CURVE_METRICS,
) -> Figure:
    """Learning curves per trial (paper figs 7-9): mean ±1 std band over runs, one run thin.

    ``curves`` is :func:`~teseo_bullet.analysis.transforms.learning_curves`; ``one_run`` the
    ``trials`` rows of a single run. The paper's final value (Table 1, mean ±1 std) is drawn as
    a green error bar just right of the last trial.
    """
    fig = Figure(figsize=(10, 7), layout="constrained")
    axes = fig.subplots(2, 2, squeeze=False).ravel()
    for ax, metric in zip(axes, metrics, strict=False):
        c = curves[curves["metric"] == metric].sort_values("trial")
        trial = c["trial"].to_numpy(np.float64)
        mean = c["mean"].to_numpy(np.float64)
        std = np.nan_to_num(c["std"].to_numpy(np.float64))
        n = int(c["n_runs"].max()) if len(c) else 0
        ax.fill_between(trial, mean - std, mean + std, color=NETWORK_COLOUR, alpha=0.25, lw=0, label="±1 std")
        ax.plot(trial, mean, "-o", ms=3, color=NETWORK_COLOUR, lw=2, label=f"mean of {n} run(s)")
        if one_run is not None and metric in one_run.columns and len(one_run):
            r = one_run.sort_values("trial")
            ax.plot(r["trial"], r[metric], "-", color="0.2", lw=0.8, label=one_run_label)
        if metric in paper and len(trial):
            pm, ps = paper[metric]
            x = trial.max() + 0.4
            ax.errorbar([x], [pm], yerr=[ps], fmt="D", ms=5, color=PAPER_COLOUR, capsize=4, label="paper, Table 1")
            ax.axhline(pm, color=PAPER_COLOUR, lw=0.8, ls=":")
        ax.set_xlabel("trial")
        ax.set_ylabel(METRIC_LABELS.get(metric, metric))
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="best")
    for ax in axes[len(metrics) :]:
        ax.set_visible(False)
    return fig


def plot_situation_action_map(sa_map: pd.DataFrame, world: Any | None = None, *, title: str | None = None) -> Figure:
    """Arrows for the greedy move at each probe location (paper fig 10); reflex locations as grey circles.

    ``sa_map`` is :func:`~teseo_bullet.analysis.maps.situation_action_map`.
    """
    fig, (ax,) = _map_figure(1, world, panel_width=10.0)
    _map_axes(ax, world, title or "Situation-action map")
    net = sa_map[~sa_map["reflex"].astype(bool)]
    ref = sa_map[sa_map["reflex"].astype(bool)]
    step = probe_spacing(sa_map["x"], sa_map["y"])
    # the paper's little circles mark every probe location; arrows are 0.8 of the grid step long
    ax.plot(sa_map["x"], sa_map["y"], "o", ms=2.0, mfc="none", mew=0.5, color="0.45", lw=0, zorder=3)
    if len(net):
        ax.quiver(
            net["x"], net["y"], net["u"], net["v"], color=NETWORK_COLOUR, angles="xy", scale_units="xy",
            scale=1.0 / (0.8 * step), width=0.0022, headwidth=4, zorder=4, label=f"network move ({len(net)})",
        )
    if len(ref):
        ax.plot(ref["x"], ref["y"], "o", ms=3.0, color=REFLEX_COLOUR, alpha=0.8, lw=0, zorder=4, label=f"reflexes act ({len(ref)})")
    _figure_legend(fig, ax)
    return fig


def plot_module_territories(territories: pd.DataFrame, world: Any | None = None) -> Figure:
    """Which module wins where, one panel per snapshot, one colour per module (grey: reflexes).

    ``territories`` is :func:`~teseo_bullet.analysis.maps.module_territories`.
    """
    labels = list(dict.fromkeys(territories["trial"].tolist()))
    fig, axes = _map_figure(max(len(labels), 1), world)
    for ax, label in zip(axes, labels, strict=False):
        t = territories[territories["trial"] == label]
        modules = t["module"].to_numpy(np.int64)
        n_mod = len(np.unique(modules[modules >= 0]))
        _map_axes(ax, world, f"after trial {label}: {n_mod} module(s) win somewhere")
        colours = [module_colour(int(m)) for m in modules]
        step = probe_spacing(t["x"], t["y"])
        # squares about one grid step wide: the map reads as areas, not dots
        side_pt = 0.9 * step * _points_per_metre(ax, world)
        ax.scatter(t["x"], t["y"], c=colours, s=side_pt**2, marker="s", linewidths=0, zorder=3)
    return fig


def plot_per_trial(summary: pd.DataFrame, *, ylabel: str, title: str | None = None, ylim: tuple[float, float] | None = None) -> Figure:
    """Mean ±1 std over runs of one per-trial quantity (e.g. the reflex share).

    ``summary`` has ``trial``, ``mean``, ``std`` (see
    :func:`~teseo_bullet.analysis.transforms.per_trial_summary`).
    """
    fig = Figure(figsize=(6, 3.6), layout="constrained")
    ax = fig.subplots()
    s = summary.sort_values("trial")
    trial = s["trial"].to_numpy(np.float64)
    mean = s["mean"].to_numpy(np.float64)
    std = np.nan_to_num(s["std"].to_numpy(np.float64))
    ax.fill_between(trial, mean - std, mean + std, color=REFLEX_COLOUR, alpha=0.25, lw=0, label="±1 std")
    ax.plot(trial, mean, "-o", ms=3, color=REFLEX_COLOUR, lw=2, label="mean over runs")
    ax.set_xlabel("trial")
    ax.set_ylabel(ylabel)
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    if ylim:
        ax.set_ylim(*ylim)
    if title:
        ax.set_title(title, fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    return fig


def plot_phase_curves(summary: pd.DataFrame, metrics: Sequence[str] = ("total_reinforcement", "steps")) -> Figure:
    """Per-trial curves coloured by phase, e.g. learn → goal2 → goal1 (goal change) or
    learn → obstacle → after (unexpected obstacle).

    ``summary`` is :func:`~teseo_bullet.analysis.transforms.phase_summary`.
    """
    fig = Figure(figsize=(5 * len(metrics), 3.6), layout="constrained")
    axes = fig.subplots(1, len(metrics), squeeze=False)[0]
    phases = list(dict.fromkeys(summary["phase"].tolist()))
    palette = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#8c564b"]
    for ax, metric in zip(axes, metrics, strict=True):
        for k, phase in enumerate(phases):
            c = summary[(summary["phase"] == phase) & (summary["metric"] == metric)].sort_values("trial")
            trial = c["trial"].to_numpy(np.float64)
            mean = c["mean"].to_numpy(np.float64)
            std = np.nan_to_num(c["std"].to_numpy(np.float64))
            colour = palette[k % len(palette)]
            ax.fill_between(trial, mean - std, mean + std, color=colour, alpha=0.2, lw=0)
            ax.plot(trial, mean, "-o", ms=3, color=colour, label=phase)
        ax.set_xlabel("trial (in the run)")
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))
        ax.set_ylabel(METRIC_LABELS.get(metric, metric))
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    return fig


def plot_learning_by_world(trials: pd.DataFrame, shortest: Mapping[str, float], *, ncols: int = 5,
                           target: float = 1.25, reflexes: Mapping[str, float] | None = None) -> Figure:
    """One panel per world (or seed) of ``teseo-bullet bench learning``: steps per trial over the
    shortest path, each run thin, the mean over runs thick, on a log axis.

    ``trials`` has ``label``, ``run``, ``trial``, ``steps`` and ``reached`` (the rows of
    ``bench learning --csv``); ``shortest`` maps each label to its shortest path in steps. The
    dashed line is ``target`` × the shortest path; a cross marks a trial that missed the goal;
    ``reflexes`` (label → steps), if given, draws the reflexes' own steps as a dotted line
    (``bench learning`` gives their median over its noise seeds).
    """
    labels = list(dict.fromkeys(trials["label"]))
    missing = [lab for lab in labels if lab not in shortest]
    if missing:
        raise ValueError(f"no shortest path given for {missing[0]!r}")
    ncols = max(1, min(ncols, len(labels)))
    nrows = max(1, -(-len(labels) // ncols))
    fig = Figure(figsize=(2.6 * ncols, 2.1 * nrows + 0.4), layout="constrained")
    axes = np.atleast_1d(fig.subplots(nrows, ncols, sharex=True, sharey=True, squeeze=False)).ravel()
    for ax, label in zip(axes, labels):
        rows = trials[trials["label"] == label]
        best = float(shortest[label])
        ratio = rows.assign(r=rows["steps"] / best)
        for _, run in ratio.groupby("run"):
            run = run.sort_values("trial")
            ax.plot(run["trial"], run["r"], color=NETWORK_COLOUR, lw=0.6, alpha=0.35)
            miss = run[~run["reached"].astype(bool)]
            ax.plot(miss["trial"], miss["r"], "x", color=COLLISION_COLOUR, ms=3, alpha=0.7)
        mean = ratio.groupby("trial")["r"].mean()
        ax.plot(mean.index, mean.to_numpy(), color=NETWORK_COLOUR, lw=2)
        ax.axhline(1.0, color="black", lw=0.8)
        ax.axhline(target, color=PAPER_COLOUR, lw=0.9, ls="--")
        if reflexes is not None and label in reflexes:
            ax.axhline(float(reflexes[label]) / best, color=REFLEX_COLOUR, lw=1.2, ls=":")
        reached = int(rows["reached"].astype(bool).sum())
        ax.set_title(f"{label}: {reached}/{len(rows)} reached, shortest {best:.0f}", fontsize=8)
        ax.set_yscale("log")
        ax.grid(alpha=0.3, which="both")
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    for ax in axes[len(labels):]:
        ax.set_visible(False)
    for ax in axes[::ncols]:
        ax.set_ylabel("steps / shortest")
    for ax in axes[max(0, len(labels) - ncols):len(labels)]:
        ax.set_xlabel("trial")
    axes[0].set_ylim(0.8, 12)
    key = "runs thin, their mean thick; black: the shortest path; dashed: " + f"{target:g} × it"
    if reflexes is not None:
        key += "; dotted: the reflexes alone"
    fig.suptitle(key, fontsize=8)
    return fig
