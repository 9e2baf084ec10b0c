"""The report and maps on a tiny dataset written by the real runner (``teseo-bullet run``)."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from teseo_bullet.analysis import maps, transforms
from teseo_bullet.analysis.load import open_dataset, snapshot_trials
from teseo_bullet.analysis.report import build_report
from teseo_bullet.cli import main as cli_main

RUNS, TRIALS, MAX_STEPS = 2, 2, 15


@pytest.fixture(scope="module")
def real_dataset(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("real") / "paper"
    argv = ["run", "--runs", str(RUNS), "--trials", str(TRIALS), "--max-steps", str(MAX_STEPS), "--seed", "3",
            "--quiet", "--workers", "1", "--out", str(out)]
    assert cli_main(argv) == 0
    return out


def test_report_of_a_real_dataset_has_every_figure_and_right_numbers(real_dataset, tmp_path):
    report = build_report(real_dataset, tmp_path / "r", dpi=50)
    assert set(report.figures) == {"trajectories", "learning_curves", "reflex_share", "situation_action_map", "module_territories"}
    for path in report.figures.values():
        assert path.read_bytes().startswith(b"\x89PNG")
        assert f"]({path.name})" in report.markdown.read_text()
    trials = pd.read_parquet(real_dataset / "trials.parquet")
    last = trials[trials["trial"] == TRIALS]
    table = report.table1.set_index("metric")
    for metric in transforms.CURVE_METRICS:
        assert table.loc[metric, "mean"] == pytest.approx(last[metric].astype(float).mean())
        assert table.loc[metric, "std"] == pytest.approx(np.std(last[metric].to_numpy(float)))
    steps = pd.read_parquet(real_dataset / "steps")
    final_steps = steps[steps["trial"] == TRIALS]
    mean_clear = final_steps.groupby("run")["min_range"].mean().astype(float)
    assert table.loc["mean_clearance", "mean"] == pytest.approx(mean_clear.mean(), rel=1e-6)
    assert table.loc["min_clearance", "mean"] == pytest.approx(last["min_clearance"].astype(float).mean(), rel=1e-6)


def test_real_trajectory_and_map_agree_with_the_raw_tables(real_dataset):
    ds = open_dataset(real_dataset)
    steps = ds.steps(runs=[0], trials=[1])
    trials = ds.trials()
    path = transforms.trajectory(steps, trials, 0, 1)
    row = trials[(trials["run"] == 0) & (trials["trial"] == 1)].iloc[0]
    assert len(path) == int(row["steps"]) + 1
    assert path["x"].iloc[0] == pytest.approx(float(steps["x"].iloc[0]))
    assert (path["x"].iloc[-1], path["y"].iloc[-1]) == (pytest.approx(float(row["final_x"])), pytest.approx(float(row["final_y"])))
    assert (path["source"].iloc[:-1] == "reflex").mean() == pytest.approx(float(row["reflex_share"]), abs=1e-6)

    assert snapshot_trials(ds, 0) == list(range(1, TRIALS + 1))
    probe = ds.probe()
    controller = ds.controller(0, TRIALS)
    sa = maps.situation_action_map(controller, probe)
    g = controller.greedy(maps.probe_situations(probe[probe["goal_id"] == 0]))
    assert sa["module"].tolist() == g.module.tolist()
    net = ~sa["reflex"].to_numpy()
    assert net.any() and (~net).any()
    np.testing.assert_allclose(sa["action_deg"].to_numpy()[net], g.action_deg[net])
    bearing = sa["goal_bearing"].to_numpy()[net]
    np.testing.assert_allclose(sa["direction"].to_numpy()[net], bearing + np.radians(g.action_deg[net]))
    # goal_bearing is the world direction from each probe location to the goal
    p = probe[probe["goal_id"] == 0]
    expect = np.arctan2(p["goal_y"] - p["y"], p["goal_x"] - p["x"]).to_numpy()
    np.testing.assert_allclose(np.angle(np.exp(1j * (sa["goal_bearing"].to_numpy() - expect))), 0.0, atol=1e-5)


def test_report_of_a_real_dataset_imports_no_pybullet(real_dataset, tmp_path):
    code = f"""
import sys
from teseo_bullet.analysis.report import build_report
build_report({str(real_dataset)!r}, {str(tmp_path / 'r')!r}, dpi=40)
print("pybullet" in sys.modules)
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120,
                         cwd=Path(__file__).resolve().parents[2])
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "False"
    assert math.isfinite(float(pd.read_csv(tmp_path / "r" / "table1.csv").set_index("metric").loc["steps", "mean"]))


@pytest.mark.parametrize(("experiment", "extra"), [("obstacle", {"obstacle", "obstacle_curves"}), ("goal-change", {"goal_change", "goal_change_trajectories", "situation_action_map_goal2"})])
def test_report_of_real_obstacle_and_goal_change_datasets(tmp_path, experiment, extra):
    out = tmp_path / experiment
    argv = ["run", experiment, "--runs", "1", "--trials", "1", "--max-steps", "8", "--seed", "5", "--quiet",
            "--workers", "1", "--out", str(out)]
    assert cli_main(argv) == 0
    report = build_report(out, dpi=40)
    assert extra <= set(report.figures)
    phases = pd.read_parquet(out / "trials.parquet")["phase"].unique().tolist()
    assert phases[0] == "learn" and len(phases) == 3
    md = report.markdown.read_text()
    for name in extra:
        assert f"]({name}.png)" in md
