"""Thin conveniences over :mod:`teseo_bullet.experiments.dataset` for analysis sessions.

>>> from teseo_bullet.analysis.load import open_dataset
>>> ds = open_dataset("datasets/paper")
>>> trials = ds.trials()
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

from teseo_bullet.errors import DatasetError
from teseo_bullet.experiments.dataset import Dataset, load_manifest, load_steps, load_trials

if TYPE_CHECKING:  # pragma: no cover
    from teseo_bullet.world import World

def open_dataset(path: str | Path) -> Dataset:
    """Open a dataset folder, saying in one line what is wrong if it is not one."""
    p = Path(path)
    if not p.exists():
        raise DatasetError(f"{p}: no such dataset folder")
    if not p.is_dir():
        raise DatasetError(f"{p}: not a folder (a dataset is a folder with manifest.json)")
    if not (p / "manifest.json").is_file():
        raise DatasetError(f"{p}: not a teseo_bullet dataset (no manifest.json)")
    return Dataset(p)


def dataset_worlds(ds: Dataset) -> dict[str, World]:
    """Every world the dataset's trials used, by name, rebuilt from the manifest's stored text.

    The base world (``manifest["world"]``) comes first.
    """
    from teseo_bullet.world import load_world_text

    entries = [ds.manifest["world"], *ds.manifest.get("worlds", {}).values()]
    out: dict[str, World] = {}
    for entry in entries:
        if entry["name"] not in out:
            out[entry["name"]] = load_world_text(entry["text"], entry["name"])
    return out


def base_world(ds: Dataset) -> World:
    """The world the dataset's learning trials ran in (``manifest["world"]``)."""
    from teseo_bullet.world import load_world_text

    entry = ds.manifest["world"]
    return load_world_text(entry["text"], entry["name"])


def snapshot_trials(ds: Dataset, run: int) -> list[int]:
    """The trials (1-based) of ``run`` whose controller snapshot ``ds.controller`` returns, ascending.

    Stored as files or recomputed by replaying the run's steps (the dataset's ``snapshot_mode``).
    """
    return ds.snapshot_trials(run)


def has_probe(ds: Dataset) -> bool:
    """Whether the dataset carries the probe grid (``probe.parquet``)."""
    return (Path(ds.path) / "probe.parquet").is_file()


def experiment_name(ds: Dataset) -> str:
    """The experiment the dataset records ("paper", "obstacle", "goal-change", ...)."""
    return str(ds.manifest.get("experiment", "?"))


def config_value(ds: Dataset, *keys: str, default: Any = None) -> Any:
    """A value from the configuration tree in the manifest, e.g. ``config_value(ds, "robot", "radius")``."""
    node: Any = ds.manifest.get("config", {})
    for key in keys:
        if not isinstance(node, dict) or key not in node:
            return default
        node = node[key]
    return node


__all__ = [
    "Dataset",
    "base_world",
    "config_value",
    "dataset_worlds",
    "experiment_name",
    "has_probe",
    "load_manifest",
    "load_steps",
    "load_trials",
    "open_dataset",
    "snapshot_trials",
]
