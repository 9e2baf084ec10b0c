"""``manifest.json``: what a dataset is, how it was made, and what every file must contain.

Everything in it except the ``timing`` field is a function of the command's inputs and the
package versions, so two datasets made by the same command differ only in ``timing``.
"""

from __future__ import annotations

import ast
import hashlib
import json
import platform
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np

from teseo_bullet.errors import DatasetError
from teseo_bullet.experiments.schema import SCHEMA_VERSION
from teseo_bullet.experiments.writer import atomic_write, sha256_file

MANIFEST = "manifest.json"
COMPLETE = "complete"
PARTIAL = "partial"


def steps_path(run: int) -> str:
    return f"steps/run-{run:03d}.parquet"


def snapshot_path(run: int, trial: int) -> str:
    return f"controller/run-{run:03d}/trial-{trial:02d}.npz"


TRIALS_PATH = "trials.parquet"
PROBE_PATH = "probe.parquet"


LEARNER_CODE_KEY = "teseo_bullet.learner code"
_LEARNER_ENTRY = ("learner/config.py", "learner/controller.py", "learner/records.py")


def _imported_modules(source: str) -> list[str]:
    """Dotted names of the teseo_bullet modules (or names in them) a source file imports."""
    out: list[str] = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.ImportFrom) and node.level == 0 and node.module \
                and node.module.split(".")[0] == "teseo_bullet":
            out.append(node.module)
            out.extend(f"{node.module}.{alias.name}" for alias in node.names)
        elif isinstance(node, ast.Import):
            out.extend(a.name for a in node.names if a.name.split(".")[0] == "teseo_bullet")
    return out


def _package_root(root: Path | None) -> Path:
    """``root``, or the installed teseo_bullet package's folder."""
    if root is not None:
        return root
    import teseo_bullet

    return Path(teseo_bullet.__file__).parent


def learner_code_files(root: Path | None = None) -> list[str]:
    """The package files a replay of the learner runs: the learner's modules and every
    teseo_bullet module they import, transitively (paths relative to the package folder,
    sorted; the top package's ``__init__.py``, which only registers the env, excluded)."""
    root = _package_root(root)
    seen: set[str] = set()
    todo = list(_LEARNER_ENTRY)
    while todo:
        rel = todo.pop()
        if rel in seen:
            continue
        seen.add(rel)
        for name in _imported_modules((root / rel).read_text(encoding="utf-8")):
            parts = name.split(".")[1:]
            for depth in range(1, len(parts) + 1):   # each package on the way, then the module
                folder = Path(*parts[:depth])
                for candidate in (folder.with_suffix(".py"), folder / "__init__.py"):
                    if (root / candidate).is_file():
                        todo.append(candidate.as_posix())
    return sorted(seen)


def learner_code_sha256(root: Path | None = None) -> str:
    """sha256 of the learner's source (:func:`learner_code_files`): the project's version
    number does not change with every commit, and a snapshot replays only with the code
    that made it."""
    root = _package_root(root)
    digest = hashlib.sha256()
    for rel in learner_code_files(root):
        digest.update(rel.encode() + b"\0" + (root / rel).read_bytes() + b"\0")
    return digest.hexdigest()


def package_versions() -> dict[str, str]:
    """Versions of Python and the packages that shape the data (read without importing them),
    and the sha256 of the learner's code (``LEARNER_CODE_KEY``)."""
    out = {"python": platform.python_version()}
    for dist in ("teseo-bullet", "numpy", "pyarrow", "pybullet", "pandas", "gymnasium"):
        try:
            out[dist] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            out[dist] = "not installed"
    out[LEARNER_CODE_KEY] = learner_code_sha256()
    return out


def run_seeds(seed: int, runs: int) -> list[np.random.SeedSequence]:
    """Run r's seed sequence is ``SeedSequence(seed).spawn(runs)[r]``."""
    return np.random.SeedSequence(seed).spawn(runs)


def seed_record(ss: np.random.SeedSequence) -> dict[str, Any]:
    return {"entropy": int(ss.entropy), "spawn_key": [int(k) for k in ss.spawn_key]}


def seed_from_record(record: Any) -> np.random.SeedSequence:
    """Inverse of :func:`seed_record` (a fresh sequence); a malformed record raises
    KeyError, TypeError or ValueError."""
    return np.random.SeedSequence(int(record["entropy"]), spawn_key=tuple(int(k) for k in record["spawn_key"]))


def run_streams(ss: np.random.SeedSequence) -> tuple[np.random.SeedSequence, np.random.SeedSequence]:
    """(env, learner): the two children of a run's fresh seed sequence. The env's spawns one
    child per phase (the seed of its first reset); the learner's seeds its Generator."""
    env_ss, learner_ss = ss.spawn(2)
    return env_ss, learner_ss


def new_manifest(
    experiment: str,
    config: dict[str, Any],
    worlds: dict[str, dict[str, str]],
    base_world: str,
    seed: int,
    runs: int,
    snapshot_mode: str = "replay",
) -> dict[str, Any]:
    """A manifest with every run "partial" (nothing written yet).

    ``worlds`` maps each world name used to {"name", "source", "sha256", "text"}.
    ``snapshot_mode``: "replay" (snapshots recomputed from the steps, checked against the
    sha256 of each in ``runs[r].snapshots``) or "files" (also stored as .npz files).
    """
    return {
        "schema_version": SCHEMA_VERSION,
        "experiment": experiment,
        "config": config,
        "versions": package_versions(),
        "world": dict(worlds[base_world]),
        "worlds": worlds,
        "seed": {"entropy": int(seed)},
        "snapshot_mode": snapshot_mode,
        "runs": [
            {"run": r, "seed": seed_record(ss), "status": PARTIAL, "files": {}, "snapshots": []}
            for r, ss in enumerate(run_seeds(seed, runs))
        ],
        "files": {},
        "timing": {"runs": {}},
    }


def write_manifest(root: Path, manifest: dict[str, Any]) -> None:
    text = json.dumps(manifest, indent=1, sort_keys=False, ensure_ascii=False) + "\n"
    atomic_write(root / MANIFEST, text.encode("utf-8"))


def load_manifest(path: str | Path) -> dict[str, Any]:
    """The manifest of the dataset folder ``path`` (or of the manifest file itself)."""
    p = Path(path)
    if p.is_dir():
        p = p / MANIFEST
    if not p.is_file():
        raise DatasetError(f"{p}: no manifest (is {p.parent} a teseo_bullet dataset?)")
    try:
        manifest = json.loads(p.read_text(encoding="utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise DatasetError(f"{p}: not valid JSON ({exc})") from None
    if not isinstance(manifest, dict) or "schema_version" not in manifest:
        raise DatasetError(f"{p}: not a teseo_bullet manifest (no schema_version)")
    if manifest["schema_version"] != SCHEMA_VERSION:
        raise DatasetError(
            f"{p}: schema_version {manifest['schema_version']} but this teseo_bullet reads {SCHEMA_VERSION}"
        )
    return manifest


def complete_runs(manifest: dict[str, Any]) -> list[int]:
    return [r["run"] for r in manifest["runs"] if r["status"] == COMPLETE]


def json_plain(value: Any) -> Any:
    """``value`` as it reads back from JSON (tuples become lists, keys strings)."""
    return json.loads(json.dumps(value))


def first_difference(a: Any, b: Any, where: str = "") -> str | None:
    """Dotted path of the first place two JSON values differ (None when equal)."""
    if isinstance(a, dict) and isinstance(b, dict):
        for k in list(a) + [k for k in b if k not in a]:
            if k not in a or k not in b:
                return f"{where}{k}"
            d = first_difference(a[k], b[k], f"{where}{k}.")
            if d:
                return d
        return None
    if isinstance(a, list) and isinstance(b, list) and len(a) == len(b):
        for i, (x, y) in enumerate(zip(a, b)):
            d = first_difference(x, y, f"{where}{i}.")
            if d:
                return d
        return None
    return None if a == b else where.rstrip(".") or "(root)"


def verify_file(root: Path, rel: str, entry: dict[str, Any]) -> bool:
    """Whether ``root / rel`` has the size and sha256 its manifest entry records."""
    p = root / rel
    return p.is_file() and p.stat().st_size == entry["bytes"] and sha256_file(p) == entry["sha256"]
