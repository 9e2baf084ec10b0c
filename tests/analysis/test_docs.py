"""The README section suggested in docs/analysis.md runs: its pandas and DuckDB snippets, on a tiny dataset."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from .synthetic import write_synthetic_dataset

DOC = Path(__file__).resolve().parents[2] / "docs" / "analysis.md"


def _readme_blocks(language: str) -> list[str]:
    text = DOC.read_text(encoding="utf-8")
    section = text.split("<!-- readme:start -->", 1)[1].split("<!-- readme:end -->", 1)[0]
    return re.findall(rf"```{language}\n(.*?)```", section, flags=re.S)


@pytest.fixture(scope="module")
def dataset(tmp_path_factory) -> Path:
    return write_synthetic_dataset(tmp_path_factory.mktemp("docs") / "ds", runs=2, snapshots=False)


def test_the_pandas_snippet_runs_and_computes_the_curve(dataset, capsys):
    (code,) = _readme_blocks("python")
    scope: dict = {}
    exec(compile(code.replace("DATASET", str(dataset)), str(DOC), "exec"), scope)
    trials = pd.read_parquet(dataset / "trials.parquet")
    expected = trials.groupby("trial")["total_reinforcement"].mean()
    np.testing.assert_allclose(scope["curve"]["mean"].to_numpy(), expected.to_numpy())
    steps = pd.read_parquet(dataset / "steps")
    assert steps["run"].dtype.kind == "i"  # no Hive directories: run is an integer column
    share = steps.assign(r=steps["source"] == "reflex").groupby("trial")["r"].mean()
    np.testing.assert_allclose(scope["summary"]["reflex_share"].to_numpy(), share.to_numpy())
    printed = capsys.readouterr().out
    assert "mean" in printed and "reflex_share" in printed


def test_the_duckdb_query_runs_and_agrees_with_pandas(dataset):
    import duckdb

    (query,) = _readme_blocks("sql")
    result = duckdb.sql(query.replace("DATASET", str(dataset))).df()
    steps = pd.read_parquet(dataset / "steps")
    per_trial = steps.groupby("trial")
    assert result["trial"].tolist() == sorted(steps["trial"].unique().tolist())
    np.testing.assert_allclose(result["steps_per_run"].to_numpy(float), (per_trial.size() / per_trial["run"].nunique()).to_numpy())
    np.testing.assert_allclose(result["collisions"].to_numpy(float), per_trial["collision"].sum().to_numpy(float))
    np.testing.assert_allclose(result["closest_m"].to_numpy(float), per_trial["min_range"].min().to_numpy(float), rtol=1e-6)
