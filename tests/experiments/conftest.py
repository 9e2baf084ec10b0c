"""A small real experiment, run once per test session and shared (read-only) by the tests."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from teseo_bullet.cli import main as cli_main

# Small enough to be fast, big enough to have several runs, trials and a truncation:
# 3 runs x 2 trials, trials cut at SMALL_MAX_STEPS decision steps.
SMALL_RUNS = 3
SMALL_TRIALS = 2
SMALL_MAX_STEPS = 25
SMALL_ARGS = ["--runs", str(SMALL_RUNS), "--trials", str(SMALL_TRIALS), "--max-steps", str(SMALL_MAX_STEPS),
              "--seed", "7", "--quiet"]


def run_cli(*argv: str) -> int:
    """The real CLI in this process; its exit status (argparse errors exit through SystemExit)."""
    try:
        return cli_main(list(argv))
    except SystemExit as exc:
        return int(exc.code or 0)


def dataset_files(root: Path) -> dict[str, bytes]:
    """Every file of a dataset but the manifest, by relative path."""
    return {str(p.relative_to(root)): p.read_bytes() for p in sorted(root.rglob("*")) if p.is_file() and p.name != "manifest.json"}


def manifest_without_timing(root: Path) -> dict:
    import json

    m = json.loads((root / "manifest.json").read_text())
    m.pop("timing")
    return m


@pytest.fixture(scope="session")
def small_dataset(tmp_path_factory) -> Path:
    """The reference dataset: in-process (1 worker), local backend."""
    out = tmp_path_factory.mktemp("ref") / "small"
    assert run_cli("run", *SMALL_ARGS, "--workers", "1", "--out", str(out)) == 0
    return out


@pytest.fixture(scope="session")
def small_files_dataset(tmp_path_factory) -> Path:
    """The reference experiment with ``--snapshots files``: the learner's snapshots stored as .npz files."""
    out = tmp_path_factory.mktemp("ref-files") / "small"
    assert run_cli("run", *SMALL_ARGS, "--workers", "1", "--snapshots", "files", "--out", str(out)) == 0
    return out


@pytest.fixture
def small_copy(small_dataset, tmp_path) -> Path:
    """A private copy of the reference dataset that a test may damage."""
    dst = tmp_path / "copy"
    shutil.copytree(small_dataset, dst)
    return dst


@pytest.fixture
def small_files_copy(small_files_dataset, tmp_path) -> Path:
    """A private copy of the ``--snapshots files`` dataset that a test may damage."""
    dst = tmp_path / "copy-files"
    shutil.copytree(small_files_dataset, dst)
    return dst
