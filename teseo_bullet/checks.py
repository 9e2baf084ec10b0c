"""Checks of command-line values, shared by the subcommands, made before any work or any file.

Each raises :class:`~teseo_bullet.errors.ConfigError` with one line naming the option and
what is wrong with it, e.g. ``--seed: expected an integer from 0 to 9223372036854775807,
got -1``. The ranges are stated in each option's ``--help`` and in ``docs/worlds.md``
("Limits").
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterable
from pathlib import Path

from teseo_bullet.errors import ConfigError

MAX_SEED = 2**63 - 1  # seeds: integers from 0 to this
MAX_STEPS = 100_000  # decision steps of one trial (--max-steps)
MAX_WORKERS = 256  # local worker processes (--workers)
MAX_ROBOT_RADIUS = 5.0  # m (--robot-radius)
MIN_DPI, MAX_DPI = 10, 1200  # figure resolution (--dpi)
FIGURE_SUFFIXES = (".png", ".pdf", ".svg")  # what a plot or map may be written as


def integer(option: str, value: int, lo: int, hi: int) -> int:
    """``value`` if it is an integer in [lo, hi]."""
    if isinstance(value, bool) or not isinstance(value, int) or not lo <= value <= hi:
        raise ConfigError(f"{option}: expected an integer from {lo:,} to {hi:,}, got {_short(value)}")
    return value


def seed(option: str, value: int) -> int:
    """A seed: an integer from 0 to :data:`MAX_SEED`."""
    return integer(option, value, 0, MAX_SEED)


def number(option: str, value: float, lo: float, hi: float, unit: str = "m", *, above: bool = False) -> float:
    """``value`` if it is a finite number in [lo, hi] (in (lo, hi] with ``above``)."""
    ok = (isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
          and (lo < value if above else lo <= value) and value <= hi)
    if not ok:
        span = f"greater than {lo:g} and at most {hi:g}" if above else f"from {lo:g} to {hi:g}"
        raise ConfigError(f"{option}: expected a number {span} {unit}, got {_short(value)}")
    return float(value)


def output_file(option: str, path: str | Path, suffixes: Iterable[str]) -> Path:
    """A file to write: one of ``suffixes``, in an existing folder, not itself a folder."""
    p = Path(path)
    allowed = tuple(suffixes)
    if p.suffix.lower() not in allowed:
        raise ConfigError(f"{option}: expected a {' or '.join(allowed)} file name, got {str(p)!r}")
    if p.is_dir():
        raise ConfigError(f"{option}: {str(p)!r} is a folder")
    parent = p.parent
    if not parent.is_dir():
        what = "is not a folder" if parent.exists() else "does not exist"
        raise ConfigError(f"{option}: the folder {str(parent)!r} {what}")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise ConfigError(f"{option}: the folder {str(parent)!r} is not writable")
    if p.exists() and not os.access(p, os.W_OK):
        raise ConfigError(f"{option}: {str(p)!r} exists and is not writable")
    return p


def new_file(option: str, path: str | Path, suffixes: Iterable[str]) -> Path:
    """A file to create: like :func:`output_file`, and refused when it already exists."""
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise ConfigError(f"{option}: {str(p)!r} exists; give a new file")
    return output_file(option, p, suffixes)


def output_folder(option: str, path: str | Path) -> Path:
    """A folder to write into, existing or creatable: no part of it is a file, and the
    nearest existing folder on the way is writable. Creates nothing."""
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise ConfigError(f"{option}: {str(p)!r} exists and is not a folder")
    probe = p
    while not probe.exists():
        if probe.parent == probe:
            break
        probe = probe.parent
    if probe.exists() and not probe.is_dir():
        raise ConfigError(f"{option}: cannot make {str(p)!r}: {str(probe)!r} is a file, not a folder")
    if probe.exists() and not os.access(probe, os.W_OK | os.X_OK):
        raise ConfigError(f"{option}: cannot write into {str(probe)!r} (permission denied)")
    return p


def _short(value: object) -> str:
    text = repr(value)
    return text if len(text) <= 40 else f"{text[:24]}... ({len(text)} characters)"
