"""Each analysis/*.py script turns a tiny dataset into its PNG (run in-process, as ``__main__``)."""

from __future__ import annotations

import runpy
import sys
from pathlib import Path

import pytest

from .synthetic import OBSTACLE_PHASES, write_synthetic_dataset

SCRIPTS = Path(__file__).resolve().parents[2] / "analysis"
FIGURE_SCRIPTS = [
    "fig05_06_trajectories", "fig07_09_learning_curves", "fig10_situation_action_map",
    "fig11_obstacle", "goal_change", "module_territories", "reflex_share",
]


@pytest.fixture(scope="module")
def dataset(tmp_path_factory) -> Path:
    return write_synthetic_dataset(tmp_path_factory.mktemp("scripts") / "ds", runs=1, phases=OBSTACLE_PHASES,
                                   phase_worlds={"obstacle": "office-box"})


def _run(monkeypatch, script: str, *argv: str) -> int:
    monkeypatch.setattr(sys, "argv", [f"{script}.py", *argv])
    with pytest.raises(SystemExit) as stop:
        runpy.run_path(str(SCRIPTS / f"{script}.py"), run_name="__main__")
    return stop.value.code


def test_every_script_is_tested():
    # race_by_world reads race folders: tests/experiments/test_race.py runs it on the smoke race
    assert sorted(p.stem for p in SCRIPTS.glob("*.py")) == sorted([*FIGURE_SCRIPTS, "table1", "learning_by_world",
                                                                   "race_by_world"])


@pytest.mark.parametrize("script", FIGURE_SCRIPTS)
def test_figure_script_writes_its_png(monkeypatch, tmp_path, dataset, script, capsys):
    out = tmp_path / f"{script}.png"
    assert _run(monkeypatch, script, str(dataset), "--out", str(out)) == 0
    assert out.read_bytes().startswith(b"\x89PNG") and out.stat().st_size > 5000
    assert f"wrote {out}" in capsys.readouterr().out


def test_table1_script_prints_markdown_and_writes_csv(monkeypatch, tmp_path, dataset, capsys):
    out = tmp_path / "t1.csv"
    assert _run(monkeypatch, "table1", str(dataset), "--out", str(out)) == 0
    printed = capsys.readouterr().out
    assert "| Total reinforcement |" in printed and "-6.52 (0.2108)" in printed
    assert out.read_text().splitlines()[0] == "metric,label,mean,std,n_runs,paper_mean,paper_std"


def test_scripts_report_bad_input_in_one_line(monkeypatch, tmp_path, dataset, capsys):
    assert _run(monkeypatch, "fig10_situation_action_map", str(tmp_path / "nope"), "--out", str(tmp_path / "x.png")) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no such dataset folder" in err[0]
    assert _run(monkeypatch, "fig05_06_trajectories", str(dataset), "--trials", "99", "--out", str(tmp_path / "x.png")) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no trial [99]" in err[0]
    assert _run(monkeypatch, "table1", str(tmp_path)) == 2


def test_learning_by_world_draws_bench_learning_rows(monkeypatch, tmp_path, capsys):
    # two runs in gen:3 (a label that is its world); the shortest path comes from the planner
    lines = ["label,run,trial,steps,reached,total_reinforcement,world"]
    lines += [f"gen:3,{r},{t},{40 - t + r},{t != 2},-9.0,gen-3" for r in (0, 1) for t in (1, 2, 3)]
    csv = tmp_path / "trials.csv"
    csv.write_text("\n".join(lines) + "\n")
    out = tmp_path / "worlds.png"
    assert _run(monkeypatch, "learning_by_world", str(csv), "--out", str(out)) == 0
    assert out.read_bytes().startswith(b"\x89PNG") and out.stat().st_size > 5000
    assert capsys.readouterr().out.strip() == f"wrote {out}"
    assert _run(monkeypatch, "learning_by_world", str(csv), "--out", str(tmp_path / "w.gif")) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "expected a .png or .pdf or .svg file name" in err[0]
    assert not (tmp_path / "w.gif").exists()
