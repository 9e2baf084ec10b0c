"""Locations of the data files shipped inside the package (robot description, worlds)."""

from __future__ import annotations

from importlib import resources
from pathlib import Path


def urdf_path(name: str = "nomad200.urdf") -> Path:
    """Path of a file in the shipped robot description (``urdf/`` in the source tree)."""
    try:
        return Path(str(resources.files("teseo_bullet.urdf").joinpath(name)))
    except ModuleNotFoundError:
        # Imported from a source checkout that is not installed editable (e.g. a notebook
        # started in the repository root): the description is the top-level urdf/ folder.
        return Path(__file__).resolve().parent.parent / "urdf" / name


def worlds_dir() -> Path:
    """Folder of the built-in world files (``<name>.toml``)."""
    return Path(str(resources.files("teseo_bullet.worlds")))


def builtin_worlds() -> list[str]:
    """Names of the built-in worlds, sorted."""
    return sorted(p.stem for p in worlds_dir().glob("*.toml"))
