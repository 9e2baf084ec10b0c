"""The race: Teseo's few trials beside PPO and SAC (Stable-Baselines3) on the same task.

Every unit of the race is one method on one seed:

* ``ppo`` / ``sac``: the library's algorithm with its default hyper-parameters trains on
  ``teseo_bullet/Office-v0`` (the env's own reward z, start, observation and step limit) for
  ``env_steps`` environment steps; every ``eval_every`` steps a callback runs one episode of
  the deterministic policy in a separate evaluation env (its steps are not training steps
  and are not counted);
* ``teseo``: the project's default learner (the ``paper`` preset) runs ``teseo_trials``
  trials from the same seed, exactly run 0 of ``teseo-bullet run --seed S --runs 1``; it
  learns on-line, so each trial is both training and evaluation, placed at its cumulative
  environment steps (its own steps included).

Each unit's evaluation episodes are one Parquet file; the driver writes it atomically and
then the manifest, so a unit is finished exactly when the manifest says so, and ``--resume``
keeps the finished ones. From the episodes: :func:`steps_to_criterion` (environment steps
until ``CONSECUTIVE`` evaluation episodes in a row reach the goal within
``THRESHOLD_FACTOR`` × the planner's shortest path) per unit, the table and the figure.
"""

from __future__ import annotations

import io
import json
import math
import shutil
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa

from teseo_bullet.errors import ConfigError, DatasetError

ALGOS = ("ppo", "sac")
TESEO = "teseo"
THRESHOLD_FACTOR = 1.25
CONSECUTIVE = 5
DEFAULT_TESEO_TRIALS = 15
RACE_SCHEMA_VERSION = 1
EXPERIMENT = "race"
EVALUATIONS_PATH = "evaluations.parquet"
CRITERION_PATH = "criterion.parquet"
FIGURE_PATH = "race.png"

#: one row per evaluation episode (a Teseo trial, or one episode of a frozen deterministic policy)
EVAL_SCHEMA = pa.schema([
    pa.field("method", pa.string(), nullable=False),
    pa.field("seed", pa.int64(), nullable=False),
    pa.field("eval", pa.int32(), nullable=False),  # 1, 2, ... (Teseo: the trial)
    pa.field("env_steps", pa.int64(), nullable=False),  # training env steps when it was run
    pa.field("steps", pa.int32(), nullable=False),  # the episode's decision steps
    pa.field("reached", pa.bool_(), nullable=False),
    pa.field("truncated", pa.bool_(), nullable=False),
    pa.field("collisions", pa.int32(), nullable=False),
    pa.field("emergencies", pa.int32(), nullable=False),
    pa.field("total_reinforcement", pa.float64(), nullable=False),
])

#: one row per unit: environment steps until the criterion held (null: not within budget)
CRITERION_SCHEMA = pa.schema([
    pa.field("method", pa.string(), nullable=False),
    pa.field("seed", pa.int64(), nullable=False),
    pa.field("budget_env_steps", pa.int64(), nullable=False),
    pa.field("env_steps_to_criterion", pa.int64(), nullable=True),
])


@dataclass(frozen=True)
class RaceConfig:
    """What a race is (written whole into its manifest's ``config``)."""

    algos: tuple[str, ...] = ALGOS
    env_steps: int = 200_000
    seeds: int = 3
    world: str = "office"
    eval_every: int = 10_000
    max_steps: int = 300
    teseo_trials: int = DEFAULT_TESEO_TRIALS
    threshold_factor: float = THRESHOLD_FACTOR
    consecutive: int = CONSECUTIVE
    shortest_path_steps: float = field(default=math.nan)

    @property
    def methods(self) -> list[str]:
        return [TESEO, *self.algos]

    def units(self) -> list[tuple[str, int]]:
        return [(m, s) for m in self.methods for s in range(self.seeds)]

    @property
    def threshold_steps(self) -> float:
        return self.threshold_factor * self.shortest_path_steps

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> RaceConfig:
        """The config a race manifest's ``config`` describes (the inverse of :meth:`to_dict`)."""
        seeds = list(d["seeds"])
        if seeds != list(range(len(seeds))):
            raise DatasetError(f"race config: seeds must be 0..K-1, got {seeds!r}")
        return cls(algos=tuple(d["algos"]), env_steps=int(d["env_steps"]), seeds=len(seeds), world=str(d["world"]),
                   eval_every=int(d["eval_every"]), max_steps=int(d["max_steps"]),
                   teseo_trials=int(d["teseo_trials"]), threshold_factor=float(d["threshold_factor"]),
                   consecutive=int(d["consecutive"]), shortest_path_steps=float(d["shortest_path_steps"]))

    def to_dict(self) -> dict[str, Any]:
        return {"algos": list(self.algos), "env_steps": self.env_steps, "seeds": list(range(self.seeds)),
                "world": self.world, "eval_every": self.eval_every, "max_steps": self.max_steps,
                "teseo_trials": self.teseo_trials, "threshold_factor": self.threshold_factor,
                "consecutive": self.consecutive, "shortest_path_steps": self.shortest_path_steps,
                "hyperparameters": "library defaults"}


def unit_path(method: str, seed: int) -> str:
    return f"evals/{method}-seed-{seed:03d}.parquet"


# -- the criterion ------------------------------------------------------------------------


def steps_to_criterion(env_steps: Sequence[int], steps: Sequence[int], reached: Sequence[bool],
                       threshold: float, consecutive: int = CONSECUTIVE) -> int | None:
    """Environment steps at the ``consecutive``-th of the first run of evaluation episodes in a
    row that all reach the goal in at most ``threshold`` steps; None if there is no such run.

    The episodes are taken in the given (training) order.
    """
    run = 0
    for x, n, ok in zip(env_steps, steps, reached):
        run = run + 1 if (bool(ok) and n <= threshold) else 0
        if run >= consecutive:
            return int(x)
    return None


def criterion_rows(evals: Any, cfg: RaceConfig) -> list[dict[str, Any]]:
    """One row per (method, seed) of a DataFrame of evaluation episodes."""
    rows = []
    for (method, seed), g in evals.groupby(["method", "seed"], sort=False):
        g = g.sort_values("eval")
        budget = cfg.env_steps if method != TESEO else int(g["env_steps"].max())
        hit = steps_to_criterion(g["env_steps"].tolist(), g["steps"].tolist(), g["reached"].tolist(),
                                 cfg.threshold_steps, cfg.consecutive)
        rows.append({"method": method, "seed": int(seed), "budget_env_steps": int(budget),
                     "env_steps_to_criterion": hit})
    return rows


def format_table(rows: list[dict[str, Any]], cfg: RaceConfig) -> str:
    """The race's table: per method, env steps until the criterion (per seed and mean)."""
    head = (f"env steps until {cfg.consecutive} consecutive evaluation episodes reach the goal within "
            f"{cfg.threshold_factor:g} x the shortest path ({cfg.threshold_steps:.1f} steps)")
    lines = [head, f"{'method':8s} {'seeds':>6s}  result"]
    for method in cfg.methods:
        mine = [r for r in rows if r["method"] == method]
        if not mine:
            continue
        hits = [r["env_steps_to_criterion"] for r in mine if r["env_steps_to_criterion"] is not None]
        budget = max(r["budget_env_steps"] for r in mine)
        per_seed = ", ".join(f"{r['env_steps_to_criterion']:,}" if r["env_steps_to_criterion"] is not None
                             else f"not within {r['budget_env_steps']:,}" for r in mine)
        if not hits:
            text = f"not reached within {budget:,}"
        else:
            text = f"mean {np.mean(hits):,.0f} over the seeds that did (per seed: {per_seed})"
        lines.append(f"{method:8s} {f'{len(hits)}/{len(mine)}':>6s}  {text}")
    return "\n".join(lines)


# -- the units ----------------------------------------------------------------------------


def _eval_seed(seed: int) -> int:
    """The evaluation env's reset seed for a race seed (independent of the training env's)."""
    return int(np.random.SeedSequence([seed, 1]).generate_state(1, np.uint64)[0] >> np.uint64(1))


def run_episode(env: Any, policy: Callable[[np.ndarray], np.ndarray], obs: np.ndarray) -> dict[str, Any]:
    """Drive ``env`` from ``obs`` (just reset) to its end with ``policy``; the episode's outcome."""
    n = collisions = emergencies = 0
    total = 0.0
    reached = truncated = False
    while True:
        obs, z, terminated, trunc, info = env.step(policy(obs))
        n += 1
        total += float(z)
        collisions += bool(info["collision"])
        emergencies += bool(info["emergency"])
        if terminated or trunc:
            reached, truncated = bool(info["reached"]), bool(trunc) and not terminated
            break
    return {"steps": n, "reached": reached, "truncated": truncated, "collisions": collisions,
            "emergencies": emergencies, "total_reinforcement": total}


def make_env(world_text: dict[str, str], max_steps: int) -> Any:
    import gymnasium as gym

    from teseo_bullet import ENV_ID

    return gym.make(ENV_ID, world={"text": world_text["text"], "name": world_text["name"]},
                    max_episode_steps=max_steps)


def import_baselines() -> None:
    """Raise a one-line ConfigError unless Stable-Baselines3 and torch import."""
    try:
        import stable_baselines3  # noqa: F401
        import torch  # noqa: F401
    except ImportError as exc:
        raise ConfigError(f"race needs the 'baselines' extra ({exc.name} is not installed): "
                          "pip install -e '.[baselines]'") from None


def run_algo(algo: str, seed: int, cfg: RaceConfig, world_text: dict[str, str],
             progress: Callable[[int], None] | None = None) -> list[dict[str, Any]]:
    """Train ``algo`` with the library's defaults; evaluation episodes every ``cfg.eval_every`` steps."""
    import torch
    from stable_baselines3 import PPO, SAC
    from stable_baselines3.common.callbacks import BaseCallback

    torch.set_num_threads(1)  # more threads reorder float sums: same seed, other bytes
    train_env = make_env(world_text, cfg.max_steps)
    eval_env = make_env(world_text, cfg.max_steps)
    rows: list[dict[str, Any]] = []
    first = [True]

    def evaluate(model: Any, at: int) -> None:
        obs, _ = eval_env.reset(seed=_eval_seed(seed)) if first[0] else eval_env.reset()
        first[0] = False
        out = run_episode(eval_env, lambda o: model.predict(o, deterministic=True)[0], obs)
        rows.append({"method": algo, "seed": seed, "eval": len(rows) + 1, "env_steps": at, **out})

    class Every(BaseCallback):
        def _on_step(self) -> bool:
            n = self.num_timesteps
            if progress is not None:
                progress(1)
            if n % cfg.eval_every == 0:
                evaluate(self.model, n)
            return n < cfg.env_steps

    cls = {"ppo": PPO, "sac": SAC}[algo]
    try:
        model = cls("MlpPolicy", train_env, seed=seed, device="cpu", verbose=0)
        model.learn(total_timesteps=cfg.env_steps, callback=Every())
    finally:
        train_env.close()
        eval_env.close()
    return rows


def run_teseo(seed: int, cfg: RaceConfig, world_text: dict[str, str],
              progress: Callable[[int], None] | None = None) -> list[dict[str, Any]]:
    """The default learner: run 0 of ``teseo-bullet run --seed SEED --runs 1 --trials T``."""
    import pyarrow.parquet as pq

    from teseo_bullet.experiments.config import TeseoConfig, experiment_config
    from teseo_bullet.experiments.rollout import compute_run
    from teseo_bullet.learner import learner_preset

    exp = experiment_config("paper", runs=1, trials=cfg.teseo_trials, seed=seed, world=cfg.world,
                            max_steps=cfg.max_steps)
    tree = TeseoConfig(experiment=exp, learner=learner_preset("paper"))
    texts = {cfg.world: world_text}
    result = compute_run(tree, 0, texts, (lambda m: progress(int(m["steps"]))) if progress else None)
    trials = pq.read_table(io.BytesIO(result.trials)).to_pylist()
    rows, cum = [], 0
    for t in trials:
        cum += int(t["steps"])
        rows.append({"method": TESEO, "seed": seed, "eval": int(t["trial"]), "env_steps": cum,
                     "steps": int(t["steps"]), "reached": bool(t["reached"]), "truncated": bool(t["truncated"]),
                     "collisions": int(t["collisions"]), "emergencies": int(t["emergencies"]),
                     "total_reinforcement": float(t["total_reinforcement"])})
    return rows


@dataclass(frozen=True)
class UnitResult:
    method: str
    seed: int
    data: bytes  # Parquet, EVAL_SCHEMA
    rows: int
    wall_seconds: float
    env_steps: int  # training env steps the unit took


def compute_unit(task: tuple[str, int, RaceConfig, dict[str, str]],
                 progress: Callable[[int], None] | None = None) -> UnitResult:
    """One (method, seed) unit, as bytes (a worker process may call this)."""
    from teseo_bullet.experiments.writer import parquet_bytes

    method, seed, cfg, world_text = task
    started = time.perf_counter()
    if method == TESEO:
        rows = run_teseo(seed, cfg, world_text, progress)
        used = rows[-1]["env_steps"] if rows else 0
    else:
        rows = run_algo(method, seed, cfg, world_text, progress)
        used = cfg.env_steps
    table = pa.Table.from_pylist(rows, schema=EVAL_SCHEMA)
    data = parquet_bytes(table, EVAL_SCHEMA, f"race {method} seed {seed}")
    return UnitResult(method, seed, data, table.num_rows, time.perf_counter() - started, int(used))


def _compute_unit_quiet(task: tuple) -> UnitResult:
    return compute_unit(task)


# -- the dataset --------------------------------------------------------------------------


def race_versions() -> dict[str, str]:
    from importlib import metadata

    from teseo_bullet.experiments.manifest import package_versions

    out = package_versions()
    for dist in ("stable-baselines3", "torch"):
        try:
            out[dist] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            out[dist] = "not installed"
    return out


def new_race_manifest(cfg: RaceConfig, world_entry: dict[str, str], env_config: dict, learner_config: dict) -> dict:
    from teseo_bullet.experiments.manifest import PARTIAL

    return {
        "race_schema_version": RACE_SCHEMA_VERSION,
        "experiment": EXPERIMENT,
        "config": {**cfg.to_dict(), "env": env_config, "learner": learner_config},
        "versions": race_versions(),
        "world": world_entry,
        "seeds": {
            "teseo": "run 0 of `teseo-bullet run --seed S --runs 1` (SeedSequence(S).spawn(1)[0])",
            "ppo/sac": "the library's seed=S (torch, numpy, random and the training env's first reset); "
                       "the evaluation env is reset once with seed "
                       "SeedSequence([S, 1]).generate_state(1, uint64)[0] >> 1",
        },
        "units": [{"method": m, "seed": s, "status": PARTIAL, "files": {}} for m, s in cfg.units()],
        "files": {},
        "timing": {"units": {}},
    }


@dataclass
class RacePlan:
    out: Path
    cfg: RaceConfig
    manifest: dict[str, Any]
    todo: list[tuple[str, int]]
    wipe: bool


def load_race_manifest(out: Path, option: str = "--resume", hint: str = "give another --out") -> dict[str, Any]:
    p = out / "manifest.json"
    try:
        m = json.loads(p.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise DatasetError(f"{p}: not a readable manifest ({exc})") from None
    if not isinstance(m, dict) or m.get("experiment") != EXPERIMENT:
        raise DatasetError(f"{option} {out}: the folder holds a dataset that is not a race; {hint}")
    return m


def plan_race(cfg: RaceConfig, world: Any, out: str | Path, *, resume: bool = False,
              overwrite: bool = False) -> RacePlan:
    """Check the output folder against the race; create nothing."""
    from teseo_bullet.checks import output_folder
    from teseo_bullet.envs.office import OfficeEnvConfig
    from teseo_bullet.experiments.config import config_to_dict
    from teseo_bullet.experiments.manifest import COMPLETE, MANIFEST, PARTIAL, first_difference, json_plain, verify_file
    from teseo_bullet.learner import learner_preset

    out = Path(out)
    if resume and overwrite:
        raise DatasetError("--resume and --overwrite contradict each other: give one")
    output_folder("--out", out)
    entry = {"name": world.name, "source": cfg.world, "sha256": world.sha256, "text": world.to_toml()}
    fresh = json_plain(new_race_manifest(cfg, entry, config_to_dict(OfficeEnvConfig()),
                                          config_to_dict(learner_preset("paper"))))
    has = (out / MANIFEST).is_file()
    if resume and not has:
        what = "does not exist" if not out.exists() else "holds no dataset (no manifest.json)"
        raise DatasetError(f"--resume {out}: nothing to resume, the folder {what}; leave out --resume to start a race")
    occupied = out.is_dir() and any(out.iterdir())
    if not occupied:
        return RacePlan(out, cfg, fresh, cfg.units(), False)
    if overwrite:
        if not has:
            raise DatasetError(f"--out {out}: not empty and not a dataset (no {MANIFEST}); refusing to overwrite it")
        load_race_manifest(out, "--overwrite")  # a run's dataset is not replaced by a race
        return RacePlan(out, cfg, fresh, cfg.units(), True)
    if not resume:
        raise DatasetError(f"--out {out}: already exists and is not empty; use --resume to continue it or --overwrite to replace it")
    old = load_race_manifest(out)
    for key in ("config", "versions", "world"):
        diff = first_difference(old.get(key), fresh[key])
        if diff:
            raise DatasetError(f"--resume {out}: the race was made with a different {key} (differs at {key}.{diff}); "
                               "use --overwrite to start again")
    todo = []
    for u in old["units"]:
        ok = u["status"] == COMPLETE and u["files"] and all(verify_file(out, rel, e) for rel, e in u["files"].items())
        if not ok:
            u["status"], u["files"] = PARTIAL, {}
            todo.append((u["method"], int(u["seed"])))
    return RacePlan(out, cfg, old, todo, False)


def _unit_entry(manifest: dict, method: str, seed: int) -> dict:
    return next(u for u in manifest["units"] if u["method"] == method and u["seed"] == seed)


def _summaries(out: Path, manifest: dict, cfg: RaceConfig) -> tuple[Any, list[dict[str, Any]]]:
    """Write evaluations.parquet, criterion.parquet and the figure from the complete units."""
    import pandas as pd
    import pyarrow.parquet as pq

    from teseo_bullet.experiments.manifest import COMPLETE, write_manifest
    from teseo_bullet.experiments.writer import atomic_write, parquet_bytes

    order = {m: i for i, m in enumerate(cfg.methods)}
    done = sorted((u for u in manifest["units"] if u["status"] == COMPLETE),
                  key=lambda u: (order[u["method"]], u["seed"]))
    tables = [pq.read_table(out / unit_path(u["method"], u["seed"])) for u in done]
    evals = pa.concat_tables(tables) if tables else EVAL_SCHEMA.empty_table()
    manifest["files"][EVALUATIONS_PATH] = atomic_write(
        out / EVALUATIONS_PATH, parquet_bytes(evals, EVAL_SCHEMA, "race evaluations"), rows=evals.num_rows).to_dict()
    df = evals.to_pandas()
    rows = criterion_rows(df, cfg) if len(df) else []
    crit = pa.Table.from_pylist(rows, schema=CRITERION_SCHEMA)
    manifest["files"][CRITERION_PATH] = atomic_write(
        out / CRITERION_PATH, parquet_bytes(crit, CRITERION_SCHEMA, "race criterion"), rows=crit.num_rows).to_dict()
    png = figure_bytes(df if len(df) else pd.DataFrame(columns=EVAL_SCHEMA.names), cfg)
    manifest["files"][FIGURE_PATH] = atomic_write(out / FIGURE_PATH, png).to_dict()
    write_manifest(out, manifest)
    return df, rows


def execute_race(plan: RacePlan, *, workers: int = 1, show_progress: bool = True) -> tuple[dict, list[dict]]:
    """Compute the planned units, write each as it finishes (with the summaries of the finished
    ones), then the summaries once more with the timing; returns (manifest, table rows)."""
    from tqdm import tqdm

    from teseo_bullet.experiments.manifest import COMPLETE, write_manifest
    from teseo_bullet.experiments.writer import atomic_write, remove_debris

    out, cfg, manifest = plan.out, plan.cfg, plan.manifest
    if plan.wipe:
        shutil.rmtree(out)
    out.mkdir(parents=True, exist_ok=True)
    remove_debris(out)
    write_manifest(out, manifest)
    started = time.perf_counter()
    world_text = {"name": manifest["world"]["name"], "text": manifest["world"]["text"]}

    def unit_budget(m: str) -> int:
        return cfg.env_steps if m != TESEO else cfg.teseo_trials * cfg.max_steps

    bar = tqdm(total=sum(unit_budget(m) for m, _ in plan.todo), unit="step", disable=not show_progress,
               dynamic_ncols=True, desc="race")
    n_done = len(cfg.units()) - len(plan.todo)

    def finished(res: UnitResult, credited: int) -> None:
        nonlocal n_done
        rel = unit_path(res.method, res.seed)
        entry = _unit_entry(manifest, res.method, res.seed)
        entry["files"] = {rel: atomic_write(out / rel, res.data, rows=res.rows).to_dict()}
        entry["status"] = COMPLETE
        manifest["timing"]["units"][f"{res.method}-{res.seed}"] = {
            "seconds": round(res.wall_seconds, 3), "env_steps": res.env_steps}
        write_manifest(out, manifest)  # the unit counts as finished from here on
        _summaries(out, manifest, cfg)  # the table and figure of what is finished, should the race stop here
        n_done += 1
        bar.update(max(0, unit_budget(res.method) - credited))
        bar.set_postfix_str(f"units {n_done}/{len(cfg.units())}", refresh=True)

    tasks = [(m, s, cfg, world_text) for m, s in plan.todo]
    try:
        if workers <= 1:
            for task in tasks:
                credited = [0]

                def tick(n: int, c: list = credited, budget: int = unit_budget(task[0])) -> None:
                    k = min(n, budget - c[0])
                    c[0] += k
                    bar.update(k)

                finished(compute_unit(task, tick), credited[0])
        else:
            import multiprocessing as mp

            with mp.get_context("spawn").Pool(workers) as pool:
                for res in pool.imap_unordered(_compute_unit_quiet, tasks):
                    finished(res, 0)
    finally:
        bar.close()
    timing = manifest["timing"]
    timing["total_seconds"] = round(time.perf_counter() - started, 3)
    timing["workers"] = workers
    _, rows = _summaries(out, manifest, cfg)
    return manifest, rows


# -- the figure ---------------------------------------------------------------------------


def draw_race(ax: Any, evals: Any, cfg: RaceConfig, title: str | None = None, legend: bool = True) -> None:
    """Steps to goal against training env steps (log x) on ``ax``, mean ± std over seeds."""
    colors = {TESEO: "tab:red", "ppo": "tab:blue", "sac": "tab:green"}
    for method in cfg.methods:
        g = evals[evals["method"] == method]
        if g.empty:
            continue
        by = g.groupby("eval")
        x = by["env_steps"].mean().to_numpy(float)
        m = by["steps"].mean().to_numpy(float)
        s = by["steps"].std(ddof=0).to_numpy(float)
        n = int(g["seed"].nunique())
        label = {TESEO: "Teseo (default learner; one point per trial)"}.get(method, f"{method.upper()} (SB3 defaults)")
        ax.plot(x, m, "-o", ms=3, color=colors.get(method), label=f"{label}, {n} seed{'s' if n != 1 else ''}")
        ax.fill_between(x, m - s, m + s, color=colors.get(method), alpha=0.2, lw=0)
    sp = cfg.shortest_path_steps
    ax.axhline(sp, color="k", ls="--", lw=1, label=f"shortest path ({sp:.1f} steps)")
    ax.axhline(cfg.threshold_steps, color="k", ls=":", lw=1, label=f"{cfg.threshold_factor:g} x shortest path")
    ax.axhline(cfg.max_steps, color="0.6", lw=0.8, label=f"step limit ({cfg.max_steps}: goal not reached)")
    ax.set_xscale("log")
    ax.set_xlabel("training environment steps (Teseo: cumulative, its trials included)")
    ax.set_ylabel("steps to goal (evaluation episode)")
    ax.set_title(title if title is not None else f"Race in {cfg.world}: mean ± std over seeds")
    ax.set_ylim(0, max(cfg.max_steps, cfg.threshold_steps) * 1.05)
    if legend:
        # below the axes: a method that learns fills the lower right, one that does not the top
        ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=2, frameon=False)


def image_bytes(fig: Any, fmt: str = "png", dpi: int = 120) -> bytes:
    """The figure as PNG or SVG bytes without a date, software tag or random ids: the same rows, the same bytes."""
    import matplotlib
    import matplotlib.pyplot as plt

    buf = io.BytesIO()
    metadata = {"Software": None} if fmt == "png" else {"Creator": None, "Date": None}
    with matplotlib.rc_context({"svg.hashsalt": "teseo_bullet"}):
        fig.savefig(buf, format=fmt, dpi=dpi, metadata=metadata)
    plt.close(fig)
    return buf.getvalue()


def read_race(out: str | Path) -> tuple[RaceConfig, Any, Any]:
    """A race folder's config, evaluation episodes and criterion rows (pandas), checked against its manifest."""
    import pyarrow.parquet as pq

    from teseo_bullet.experiments.manifest import verify_file

    out = Path(out)
    if not out.is_dir():
        raise DatasetError(f"{out}: not a folder (give a race folder, written by 'teseo-bullet race')")
    m = load_race_manifest(out, "race", "give a folder written by 'teseo-bullet race'")
    try:
        cfg = RaceConfig.from_dict(m["config"])
    except (KeyError, TypeError, ValueError) as exc:
        raise DatasetError(f"{out}/manifest.json: the race config is not readable ({exc})") from None
    tables = {}
    for rel in (EVALUATIONS_PATH, CRITERION_PATH):
        entry = m.get("files", {}).get(rel)
        if entry is None or not verify_file(out, rel, entry):
            raise DatasetError(f"{out}/{rel}: missing or not the file the manifest lists; re-run the race with --resume")
        tables[rel] = pq.read_table(out / rel).to_pandas()
    return cfg, tables[EVALUATIONS_PATH], tables[CRITERION_PATH]


def worlds_figure_bytes(races: Sequence[tuple[RaceConfig, Any]], dpi: int = 110, fmt: str = "png") -> bytes:
    """One panel per race (world) of :func:`draw_race`, side by side, the legend below."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = len(races)
    fig, axes = plt.subplots(1, n, figsize=(4.4 * n, 4.4), squeeze=False, sharey=True)
    for i, (ax, (cfg, evals)) in enumerate(zip(axes[0], races)):
        draw_race(ax, evals, cfg, title=f"{cfg.world}: shortest path {cfg.shortest_path_steps:.1f} steps", legend=False)
        ax.set_xlabel("training env steps (Teseo: cumulative)")
        if i:
            ax.set_ylabel("")
    legend: dict[str, Any] = {}  # one entry per method and line, in the first panel's order
    for ax in axes[0]:
        for h, lab in zip(*ax.get_legend_handles_labels()):
            key = lab.split(" (")[0]
            legend.setdefault(key, (h, "shortest path (its length in each title)" if key == "shortest path" else lab))
    handles, labels = zip(*legend.values())
    fig.legend(handles, labels, loc="lower center", ncol=min(len(labels), 3), fontsize=7.5, frameon=False)
    fig.tight_layout(rect=(0, 0.12, 1, 1))
    return image_bytes(fig, fmt, dpi)


def figure_bytes(evals: Any, cfg: RaceConfig, dpi: int = 120) -> bytes:
    """PNG: steps to goal against training env steps (log x), mean ± std over seeds."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7.5, 5.2))
    draw_race(ax, evals, cfg)
    fig.tight_layout()
    return image_bytes(fig, "png", dpi)
