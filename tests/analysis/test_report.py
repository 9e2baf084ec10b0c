"""The report builds every figure from a tiny dataset made in the test; bad input is one line, exit 2."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

from teseo_bullet.analysis import transforms as T
from teseo_bullet.analysis.load import open_dataset
from teseo_bullet.analysis.report import build_report
from .synthetic import GOAL_CHANGE_PHASES, OBSTACLE_PHASES, write_synthetic_dataset

PAPER_FIGURES = {"trajectories", "learning_curves", "reflex_share", "situation_action_map", "module_territories"}
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def _check_figures(report, expected: set[str]) -> None:
    assert set(report.figures) == expected
    md = report.markdown.read_text(encoding="utf-8")
    html = report.html.read_text(encoding="utf-8")
    for name, path in report.figures.items():
        data = path.read_bytes()
        assert data.startswith(PNG_MAGIC) and len(data) > 2000, name
        assert f"]({path.name})" in md, name
    # the html is self-contained: one inline image per figure, no file reference
    assert html.count('src="data:image/png;base64,') == len(expected)
    assert ".png" not in html


@pytest.fixture(scope="module")
def paper_dataset(tmp_path_factory) -> Path:
    return write_synthetic_dataset(tmp_path_factory.mktemp("paper") / "ds", runs=2)


def test_report_builds_every_figure_and_table1(paper_dataset, tmp_path):
    report = build_report(paper_dataset, tmp_path / "out")
    _check_figures(report, PAPER_FIGURES)
    assert report.notes == []
    md = report.markdown.read_text(encoding="utf-8")
    assert "| Total reinforcement | " in md and "-6.52 (0.2108)" in md and "Path efficiency" in md
    learned = T.run_learning(open_dataset(paper_dataset).trials())
    assert "## Per run: did it learn?" in md and len(learned) == 2
    assert f"{int((learned['ratio'] <= 0.75).sum())} of 2 run(s) at ≤ 0.75" in md
    first = learned.iloc[0]
    assert f"| {int(first.run)} | {first.steps_first:.0f} | {first.steps_late:.1f} | {first.ratio:.2f} |" in md
    table = report.table1.set_index("metric")
    assert table.loc["steps", "n_runs"] == 2
    # path efficiency: each run's last path over the office's shortest path, averaged over runs
    from teseo_bullet.planning import shortest_path

    ds = open_dataset(paper_dataset)
    world = ds.world()
    shortest = shortest_path(world, world.start[:2], world.goal, robot_radius=0.23).length
    last = ds.trials().query("trial == 3")
    # from each trial's stored start (float32), as the report plans it: the planner's length may
    # move by a millimetre with the start's last bits
    stored = [shortest_path(world, (float(r.start_x), float(r.start_y)), world.goal, robot_radius=0.23).length
              for r in last.itertuples()]
    assert table.loc["path_efficiency", "mean"] == pytest.approx((last["path_length"] / stored).mean(), rel=1e-6)
    assert table.loc["shortest_path", "mean"] == pytest.approx(sum(stored) / len(stored), rel=1e-6)
    assert table.loc["shortest_path", "mean"] == pytest.approx(shortest, abs=0.005)  # the world's own start
    assert (tmp_path / "out" / "table1.csv").is_file()


def test_report_defaults_to_dataset_report_and_is_byte_identical_on_rerun(paper_dataset, tmp_path):
    first = build_report(paper_dataset, dpi=50)
    assert first.out == paper_dataset / "report"
    again = build_report(paper_dataset, tmp_path / "again", dpi=50)
    for name, path in first.figures.items():
        assert path.read_bytes() == again.figures[name].read_bytes(), name
    assert first.markdown.read_text() == again.markdown.read_text()


def test_report_of_the_obstacle_and_goal_change_experiments(tmp_path):
    ob = write_synthetic_dataset(tmp_path / "ob", runs=1, phases=OBSTACLE_PHASES, phase_worlds={"obstacle": "office-box"})
    report = build_report(ob, dpi=50)
    _check_figures(report, PAPER_FIGURES | {"obstacle", "obstacle_curves"})
    gc = write_synthetic_dataset(tmp_path / "gc", runs=2, phases=GOAL_CHANGE_PHASES, snapshots=False)
    report = build_report(gc, run=1, dpi=50)
    _check_figures(report, {"trajectories", "learning_curves", "reflex_share", "goal_change", "goal_change_trajectories"})
    assert any("snapshots" in n for n in report.notes)
    assert "## Left out" in report.markdown.read_text()


def test_building_maps_and_the_report_never_imports_pybullet(tmp_path):
    code = f"""
import sys
from pathlib import Path
import matplotlib
matplotlib.use("Agg")
sys.path.insert(0, {str(Path(__file__).resolve().parent)!r})
from synthetic import write_synthetic_dataset
from teseo_bullet.analysis import maps, plots, transforms
from teseo_bullet.analysis.load import open_dataset
from teseo_bullet.analysis.report import build_report
ds_path = write_synthetic_dataset(Path({str(tmp_path)!r}) / "ds", runs=1)
ds = open_dataset(ds_path)
sa = maps.situation_action_map(ds.controller(0, 3), ds.probe())
plots.plot_situation_action_map(sa)
build_report(ds_path, dpi=40)
print("pybullet" in sys.modules, "teseo_bullet.sim.simulation" in sys.modules)
"""
    root = Path(__file__).resolve().parents[2]
    out = subprocess.run([sys.executable, "-c", code], cwd=root, capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["False", "False"]


def _cli(*argv: str) -> subprocess.CompletedProcess:
    """The installed command line, in a fresh interpreter (real stderr and exit status)."""
    root = Path(__file__).resolve().parents[2]
    return subprocess.run([sys.executable, "-m", "teseo_bullet.cli", "report", *argv], cwd=root,
                          capture_output=True, text=True, timeout=120)


def _cli_here(capsys, *argv: str) -> tuple[int, str, str]:
    """The same command line in this process (faster); its exit status, stdout and stderr."""
    from teseo_bullet.cli import main

    code = main(["report", *argv])
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def test_report_cli_missing_dataset_exits_2_with_one_line(tmp_path):
    out = _cli(str(tmp_path / "missing"))
    assert out.returncode == 2 and out.stdout == ""
    assert out.stderr.splitlines() == [f"teseo-bullet report: error: {tmp_path / 'missing'}: no such dataset folder"]


@pytest.mark.parametrize("kind", ["empty folder", "file", "bad manifest"])
def test_report_cli_refuses_what_is_not_a_dataset_in_one_line(tmp_path, capsys, kind):
    target = tmp_path / "thing"
    if kind == "empty folder":
        target.mkdir()
    elif kind == "file":
        target.write_text("hello")
    else:
        target.mkdir()
        (target / "manifest.json").write_text("{not json")
    code, out, err = _cli_here(capsys, str(target))
    assert code == 2 and out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("teseo-bullet report: error: ") and str(target) in lines[0]


def test_report_cli_writes_the_report(paper_dataset, tmp_path, capsys):
    code, out, err = _cli_here(capsys, str(paper_dataset), "--out", str(tmp_path / "r"), "--run", "1", "--dpi", "40")
    assert code == 0, err
    assert re.search(r"wrote .*report\.md and .*report\.html \(5 figures\)", out)
    assert (tmp_path / "r" / "situation_action_map.png").is_file()
    for bad, word in ((["--run", "7"], "--run"), (["--dpi", "0"], "--dpi"), (["--robot-radius", "-1"], "--robot-radius")):
        code, out, err = _cli_here(capsys, str(paper_dataset), "--out", str(tmp_path / "r2"), *bad)
        assert code == 2 and word in err and len(err.strip().splitlines()) == 1
