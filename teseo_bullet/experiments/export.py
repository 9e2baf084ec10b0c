"""A dataset as a Minari dataset: one episode per trial (``teseo-bullet export --to minari``).

What each episode holds (``docs/export.md``):

- ``observations``: the trial's situations x(0..n−1) (steps table) and, last, the situation
  sensed after the last move (the trials table's ``final_*`` columns): n + 1 rows of 40 float32.
- ``actions``: α / 180° exactly as the runner handed it to ``env.step`` (float32, shape (1,)).
  The steps file keeps α as float32 degrees, and float32(α32 / 180) differs from what the env
  got, float32(α64 / 180), in about a quarter of the steps; so the run's learner is replayed
  from the recorded inputs (as ``controller`` does) to get α in float64, and each replayed
  decision is checked against the recorded one.
- ``rewards``: z (float64, as recorded); ``terminations``/``truncations``: the steps table's.
- episode metadata: ``seed`` where the env was reset with one (the first trial of each phase:
  the runner seeds only that reset; later trials reset unseeded, from the env's own
  generator, so the k-th trial of a phase is reproduced by ``reset(seed)`` and k − 1 more
  unseeded resets), and ``run``, ``trial``, ``phase``, ``world``, ``reached``.
- the env spec: ``teseo_bullet/Office-v0`` with the base world's stored text, the dataset's
  env configuration and noise scales, and its step limit, so ``recover_environment()``
  makes the env the trials ran in. A trial in another world (later phases of ``obstacle`` or
  ``goal-change``) names it in ``world``; its text is in the dataset metadata
  (``teseo_bullet.worlds``): pass ``world=`` that entry to ``recover_environment``.

The export is written into a hidden scratch folder beside its destination and renamed into
place only when complete.
"""

from __future__ import annotations

import os
import re
import shutil
import tempfile
import time
import warnings
from contextlib import contextmanager
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow.parquet as pq

from teseo_bullet.errors import ConfigError, DatasetError
from teseo_bullet.experiments.dataset import Dataset
from teseo_bullet.experiments.manifest import TRIALS_PATH, run_streams, seed_from_record, steps_path
from teseo_bullet.experiments.schema import FINAL_SITUATION_COLUMNS, SITUATION_COLUMNS

NAMESPACE = "teseo_bullet"
#: the Minari layout this writer targets (``minari.storage`` of 0.5.x)
DATA_FORMAT = "arrow"
_ID_RE = re.compile(r"^(?:(?P<namespace>[-_A-Za-z0-9][-_A-Za-z0-9/]*[-_A-Za-z0-9]+)/)?"
                    r"(?P<name>[-_A-Za-z0-9]+?)(?:-v(?P<version>\d+))?$")
_STEP_COLUMNS = ["trial", "step", *SITUATION_COLUMNS, "reward", "terminated", "truncated"]


def import_minari() -> Any:
    """The minari module, or a one-line ConfigError saying how to install it."""
    try:
        import minari
    except ImportError:
        raise ConfigError('--to minari needs the minari package: pip install "teseo-bullet[export]"') from None
    return minari


def dataset_id(name: str) -> str:
    """``name`` as a Minari dataset id: ``teseo_bullet/NAME-v0`` unless it gives its own namespace or version."""
    text = name.strip()
    m = _ID_RE.fullmatch(text)
    if not text or m is None:
        raise ConfigError(f"--name: expected NAME, NAME-vN or NAMESPACE/NAME-vN (letters, digits, - and _), got {name!r}")
    namespace = m.group("namespace") or NAMESPACE
    version = m.group("version") or "0"
    return f"{namespace}/{m.group('name')}-v{int(version)}"


def default_root() -> Path:
    """Where Minari looks for local datasets: ``$MINARI_DATASETS_PATH`` or ``~/.minari/datasets``."""
    env = os.environ.get("MINARI_DATASETS_PATH")
    return Path(env) if env else Path.home() / ".minari" / "datasets"


@contextmanager
def _minari_root(path: Path):
    """Point Minari at ``path`` for the duration (it reads ``MINARI_DATASETS_PATH`` at each call)."""
    old = os.environ.get("MINARI_DATASETS_PATH")
    os.environ["MINARI_DATASETS_PATH"] = str(path)
    try:
        yield
    finally:
        if old is None:
            os.environ.pop("MINARI_DATASETS_PATH", None)
        else:
            os.environ["MINARI_DATASETS_PATH"] = old


@dataclass(frozen=True)
class Episode:
    """One trial, ready for Minari."""

    run: int
    trial: int
    phase: str
    world: str
    reached: bool
    seed: int | None
    observations: np.ndarray  # (n + 1, 40) float32
    actions: np.ndarray  # (n, 1) float32
    rewards: np.ndarray  # (n,) float64
    terminations: np.ndarray  # (n,) bool
    truncations: np.ndarray  # (n,) bool


def reset_seeds(manifest: dict[str, Any], run: int) -> dict[int, int]:
    """Trial (1-based) -> the seed its ``env.reset`` got, as ``rollout.compute_run`` derives it.

    Only the first trial of each phase is reset with a seed; the others are not in the map.
    """
    entry = next((r for r in manifest["runs"] if r.get("run") == run), None)
    try:
        ss = seed_from_record(entry["seed"])
        phases = manifest["config"]["experiment"]["phases"]
        counts = [int(p["trials"]) for p in phases]
    except (KeyError, TypeError, ValueError):
        raise DatasetError(f"run {run}: the manifest has no valid seed or phases, so reset seeds cannot be derived") from None
    env_ss, _ = run_streams(ss)
    out: dict[int, int] = {}
    first = 1
    for phase_ss, count in zip(env_ss.spawn(len(counts)), counts):
        out[first] = int(phase_ss.generate_state(1)[0])
        first += count
    return out


def run_episodes(ds: Dataset, run: int) -> list[Episode]:
    """The episodes of one run, in trial order (raises DatasetError when the files do not agree)."""
    from teseo_bullet.experiments.snapshots import REPLAY_STEP_COLUMNS, REPLAY_TRIAL_COLUMNS, learner_config, learner_rng, replay
    from teseo_bullet.angles import wrap_deg  # what the runner hands the env: float32(wrap(α) / 180)

    where = str(ds.path)
    columns = list(dict.fromkeys(REPLAY_STEP_COLUMNS + _STEP_COLUMNS))
    steps = pq.read_table(ds.path / steps_path(run), columns=columns)
    trials = pq.read_table(ds.path / TRIALS_PATH, columns=["run", "phase", "world", *REPLAY_TRIAL_COLUMNS],
                           filters=[("run", "=", run)])
    trials = trials.sort_by("trial")
    n_trials = trials.num_rows
    if n_trials == 0:
        raise DatasetError(f"{where}: run {run} has no trials in {TRIALS_PATH}")
    entry = next(r for r in ds.manifest["runs"] if r["run"] == run)
    alphas: list[float] = []
    for _trial, _learner in replay(learner_config(ds.manifest, where), learner_rng(entry, where), steps, trials,
                                   last_trial=n_trials, where=f"{where}: run {run}", actions=alphas):
        pass
    seeds = reset_seeds(ds.manifest, run)
    n_steps = trials.column("steps").to_numpy().astype(np.int64)
    starts = np.concatenate([[0], np.cumsum(n_steps)[:-1]])
    X = np.column_stack([steps.column(c).to_numpy() for c in SITUATION_COLUMNS]).astype(np.float32, copy=False)
    final = np.column_stack([trials.column(c).to_numpy() for c in FINAL_SITUATION_COLUMNS]).astype(np.float32, copy=False)
    reward = steps.column("reward").to_numpy()
    term = steps.column("terminated").to_numpy(zero_copy_only=False)
    trunc = steps.column("truncated").to_numpy(zero_copy_only=False)
    action = np.array([[wrap_deg(a) / 180.0] for a in alphas], dtype=np.float32).reshape(-1, 1)
    out = []
    cols = {name: trials.column(name).to_pylist() for name in ("trial", "phase", "world", "reached")}
    for k in range(n_trials):
        a, b = int(starts[k]), int(starts[k] + n_steps[k])
        trial = int(cols["trial"][k])
        out.append(Episode(
            run=run, trial=trial, phase=str(cols["phase"][k]), world=str(cols["world"][k]),
            reached=bool(cols["reached"][k]), seed=seeds.get(trial),
            observations=np.concatenate([X[a:b], final[k:k + 1]]),
            actions=action[a:b], rewards=reward[a:b].astype(np.float64),
            terminations=term[a:b].astype(bool), truncations=trunc[a:b].astype(bool)))
    return out


def env_spec(ds: Dataset) -> Any:
    """``teseo_bullet/Office-v0`` with the kwargs that rebuild the dataset's env (JSON-ready)."""
    import gymnasium as gym

    from teseo_bullet import ENV_ID

    m = ds.manifest
    exp = m["config"]["experiment"]
    kwargs = {
        "world": {"name": m["world"]["name"], "text": m["world"]["text"]},
        "config": m["config"]["env"],
        "sensor_noise": float(exp.get("sensor_noise", 1.0)),
        "odometry_noise": float(exp.get("odometry_noise", 1.0)),
    }
    return replace(gym.spec(ENV_ID), kwargs=kwargs, max_episode_steps=int(exp["max_steps"]))


@dataclass(frozen=True)
class ExportResult:
    dataset_id: str
    path: Path
    episodes: int
    steps: int
    bytes: int
    seconds: float


def _folder_bytes(p: Path) -> int:
    return sum(f.stat().st_size for f in p.rglob("*") if f.is_file())


def plan_minari(dataset: str | Path, name: str | None, out: str | Path | None) -> tuple[Dataset, str, Path]:
    """Check every input and the destination; create nothing. Returns (dataset, id, root)."""
    from teseo_bullet.analysis.load import open_dataset
    from teseo_bullet.checks import output_folder

    ds = open_dataset(dataset)
    if not ds.runs:
        raise DatasetError(f"{ds.path}: no complete run to export")
    did = dataset_id(name if name is not None else Path(ds.path).resolve().name)
    root = Path(out) if out is not None else default_root()
    output_folder("--out", root)
    target = root / did
    if target.exists():
        raise DatasetError(f"--out {root}: a dataset {did} is already there ({target}); give another --name or remove it")
    import_minari()
    return ds, did, root


def export_minari(ds: Dataset, did: str, root: Path) -> ExportResult:
    """Write the Minari dataset ``did`` under ``root`` (see :func:`plan_minari`)."""
    minari = import_minari()
    from minari.data_collector import EpisodeBuffer

    import teseo_bullet

    started = time.perf_counter()
    episodes = [e for run in ds.runs for e in run_episodes(ds, run)]
    spec = env_spec(ds)
    root.mkdir(parents=True, exist_ok=True)
    scratch = Path(tempfile.mkdtemp(prefix=".teseo-export-", dir=root))  # hidden: Minari's listing skips it
    try:
        buffers = [EpisodeBuffer(id=i, seed=e.seed, observations=e.observations, actions=e.actions,
                                 rewards=list(e.rewards), terminations=list(e.terminations),
                                 truncations=list(e.truncations))
                   for i, e in enumerate(episodes)]
        m = ds.manifest
        worlds = {entry["name"]: {"name": entry["name"], "text": entry["text"]}
                  for entry in [m["world"], *m.get("worlds", {}).values()]}
        with _minari_root(scratch), warnings.catch_warnings():
            # Minari warns about every optional field left out (permalink, e-mail, eval env, ...)
            warnings.simplefilter("ignore")
            created = minari.create_dataset_from_buffers(
                dataset_id=did, buffer=buffers, env=spec, algorithm_name="Teseo: on-line reinforcement learning over reflexes (Millán & Torras)",
                author="teseo_bullet", description=(
                    f"teseo_bullet dataset {Path(ds.path).name!r} (experiment {m.get('experiment')!r}): "
                    "one episode per trial, runs in order; observations the 40-vector situation, actions "
                    "alpha/180, rewards z. See teseo_bullet's docs/export.md."),
                data_format=DATA_FORMAT, requirements=[f"teseo-bullet=={teseo_bullet.__version__}"])
            created.storage.update_episode_metadata(
                [{"run": e.run, "trial": e.trial, "phase": e.phase, "world": e.world, "reached": e.reached}
                 for e in episodes], range(len(episodes)))
            created.storage.update_metadata({"teseo_bullet": {
                "experiment": m.get("experiment"), "seed": m.get("seed"), "worlds": worlds,
                "versions": m.get("versions"), "runs": ds.runs}})
        built = scratch / did
        target = root / did
        target.parent.mkdir(parents=True, exist_ok=True)
        ns_meta = scratch / did.rsplit("/", 1)[0] / "namespace_metadata.json"
        if ns_meta.is_file() and not (target.parent / ns_meta.name).exists():
            shutil.copyfile(ns_meta, target.parent / ns_meta.name)
        os.rename(built, target)
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
    return ExportResult(did, target, len(episodes), int(sum(len(e.rewards) for e in episodes)),
                        _folder_bytes(target), time.perf_counter() - started)
