"""`bench learning`'s figures on hand-made trial rows, and the KEY=VALUE overrides."""

from __future__ import annotations

import json
import math

import pytest

from teseo_bullet.envs.office import OfficeEnvConfig
from teseo_bullet.errors import ConfigError
from teseo_bullet.experiments.bench_learning import office_checks, office_figures, world_figures
from teseo_bullet.experiments.overrides import apply, parse_value
from teseo_bullet.learner import LearnerConfig


def rows(steps_by_run: list[list[int]], *, collisions: dict[tuple[int, int], int] | None = None,
         reached: bool = True, exemplars: float = 90.0, modules: float = 48.0, total: float = -6.5) -> list[dict]:
    out = []
    for run, steps in enumerate(steps_by_run):
        for trial, n in enumerate(steps, start=1):
            out.append({"label": "seed 0", "run": run, "trial": trial, "steps": n, "reached": reached,
                        "total_reinforcement": total, "collisions": (collisions or {}).get((run, trial), 0),
                        "emergencies": 0, "n_exemplars": exemplars, "n_modules": modules, "reflex_share": 0.5,
                        "lent_share": 0.1 * (trial % 3), "world": "office"})
    return out


LEARNS = [60, 56, 52, 50, 48, 46, 45, 44, 44, 44, 43, 43, 43, 43, 43]  # falls, then levels off
FLAT = [60] * 15


def test_a_run_that_learns_holds_every_target():
    f = office_figures(rows([LEARNS, [n + 1 for n in LEARNS]]), shortest=40.0)
    assert f["runs"] == 2 and f["reached"] == f["total"] == 30
    assert f["steps_1"] == 60.5
    assert f["steps_last"] == (43.5, 0.5)  # population std of 43 and 44
    assert f["steps_late"] == pytest.approx((44 + 43 * 5) / 6 + 0.5)  # trials 10–15 of both runs
    assert f["improved"] == 2 and f["clean_after_5"] == 2
    assert f["falls"] and f["levels"]
    # trials 6–15 have trial % 3 = 0, 1, 2, 0, 1, 2, 0, 1, 2, 0: lent shares mean 0.09
    assert f["lent_after_5"] == pytest.approx(0.09)
    held = office_checks(f)
    assert all(ok for _, _, _, ok in held), held


def test_a_flat_curve_fails_the_improvement_and_shape_targets():
    f = office_figures(rows([FLAT, FLAT], exemplars=600.0, total=-80.0), shortest=40.0)
    result = {name: ok for name, _, _, ok in office_checks(f)}
    assert not result["runs with trials 10–15 ≤ 0.8 × trial 1"]
    assert not result["steps fall (trials 8–10 ≤ 0.85 × trial 1)"]
    assert result["then level off (11–15 within 10 % of 8–10)"]  # flat is level
    assert not result["trial 15 exemplars"] and result["trial 15 modules"]
    assert not result["trial 15 total reinforcement"]
    assert not result["trial 15 steps, mean (std)"]  # 60 > 1.15 × 40


def test_collisions_after_trial_5_and_misses_count_against_the_run():
    f = office_figures(rows([LEARNS, LEARNS], collisions={(0, 3): 1, (1, 7): 2}), shortest=40.0)
    assert f["clean_after_5"] == 1  # run 0 collided in trial 3 only
    missed = rows([LEARNS])
    missed[4]["reached"] = False
    f = office_figures(missed, shortest=40.0)
    assert f["reached"] == 14
    assert not office_checks(f)[0][3]


def test_13_of_15_runs_is_the_bar_and_it_scales_with_the_runs():
    f = office_figures(rows([LEARNS] * 13 + [FLAT] * 2), shortest=40.0)
    assert f["improved"] == 13
    assert office_checks(f)[2][1] == "≥ 13/15" and office_checks(f)[2][3]
    f = office_figures(rows([LEARNS] * 12 + [FLAT] * 3), shortest=40.0)
    assert not office_checks(f)[2][3]
    assert office_checks(office_figures(rows([LEARNS] * 3), shortest=40.0))[2][1] == "≥ 3/3"


def test_a_world_learned_when_late_trials_near_the_shortest_or_well_below_trial_1():
    assert world_figures(rows([[100] * 9 + [40] * 6]), shortest=35.0)["learned"]      # 40 ≤ 1.25 × 35
    assert world_figures(rows([[100] * 9 + [80] * 6]), shortest=35.0)["learned"]      # 80 ≤ 0.85 × 100
    assert not world_figures(rows([[100] * 9 + [90] * 6]), shortest=35.0)["learned"]
    f = world_figures(rows([[100] * 9 + [40] * 6, [100] * 9 + [60] * 6]), shortest=35.0)
    assert f["steps_late"] == 50.0 and f["steps_1"] == 100.0


def test_overrides_replace_one_field_checked_by_the_dataclass():
    cfg = apply(LearnerConfig(), ["k_z=-1", "growth_overlap=centre", "unassigned_radius=null", "defer_new_exemplars=true"],
                "--learner-set")
    assert cfg.k_z == -1 and cfg.growth_overlap == "centre" and cfg.unassigned_radius is None and cfg.defer_new_exemplars
    assert apply(LearnerConfig(), None, "--learner-set") == LearnerConfig()
    env = apply(OfficeEnvConfig(), ["reinforcement.clearance_m=0.25", "sim.sensing.ir_noise_std=0"], "--env-set")
    assert env.reinforcement.clearance_m == 0.25 and env.sim.sensing.ir_noise_std == 0
    assert env.reinforcement.step_cost == OfficeEnvConfig().reinforcement.step_cost
    with pytest.raises(ConfigError, match="did you mean 'k_z'"):
        apply(LearnerConfig(), ["kz=-1"], "--learner-set")
    with pytest.raises(ConfigError, match="k_z must be a negative constant"):
        apply(LearnerConfig(), ["k_z=0.5"], "--learner-set")
    assert parse_value("0.3") == 0.3 and parse_value("centre") == "centre" and parse_value('"1"') == "1"
    # "inf" is how a saved config writes infinity, and how docs/learner.md names the paper's d
    assert apply(LearnerConfig(), ["d_max=inf"], "--learner-set").d_max == math.inf


def test_run_records_the_overridden_learner_in_its_manifest(tmp_path, monkeypatch):
    from teseo_bullet.cli import main

    monkeypatch.chdir(tmp_path)
    code = main(["run", "--runs", "1", "--trials", "1", "--quiet", "--out", "ds", "--learner-set", "k_z=-1.25",
                 "--env-set", "reinforcement.clearance_m=0.35"])
    assert code == 0
    config = json.loads((tmp_path / "ds" / "manifest.json").read_text())["config"]
    assert config["learner"]["k_z"] == -1.25
    assert config["env"]["reinforcement"]["clearance_m"] == 0.35


def test_the_per_world_plot_has_one_panel_per_label_and_marks_missed_trials():
    import matplotlib

    matplotlib.use("Agg")
    import pandas as pd

    from teseo_bullet.analysis.plots import plot_learning_by_world

    table = pd.DataFrame(rows([LEARNS, FLAT]) + [dict(r, label="gen:7", reached=r["trial"] != 3)
                                                 for r in rows([FLAT])])
    fig = plot_learning_by_world(table, {"seed 0": 40.0, "gen:7": 30.0}, ncols=5)
    shown = [ax for ax in fig.axes if ax.get_visible()]
    assert [ax.get_title() for ax in shown] == ["seed 0: 30/30 reached, shortest 40",
                                                "gen:7: 14/15 reached, shortest 30"]
    # the mean line of seed 0 is the two runs' mean ratio; gen:7's cross is trial 3 at 60 / 30
    mean = shown[0].lines[4]
    assert list(mean.get_ydata()[:2]) == [60 / 40, (56 + 60) / 2 / 40]
    crosses = [ln for ln in shown[1].lines if ln.get_marker() == "x"]
    assert [list(ln.get_xdata()) for ln in crosses] == [[3]] and list(crosses[0].get_ydata()) == [2.0]
    with pytest.raises(ValueError, match="gen:7"):
        plot_learning_by_world(table, {"seed 0": 40.0})
    # the reflexes' own trial: a dotted line at its steps over the shortest path, where given
    fig = plot_learning_by_world(table, {"seed 0": 40.0, "gen:7": 30.0}, reflexes={"gen:7": 45})
    dotted = [[ln for ln in ax.lines if ln.get_linestyle() == ":"] for ax in fig.axes if ax.get_visible()]
    assert [len(d) for d in dotted] == [0, 1] and list(dotted[1][0].get_ydata()) == [1.5, 1.5]


def test_the_csv_reader_names_what_is_wrong(tmp_path):
    import pandas as pd

    from teseo_bullet.experiments.bench_learning import read_trials_csv

    good = tmp_path / "t.csv"
    pd.DataFrame(rows([LEARNS])).to_csv(good, index=False)
    assert len(read_trials_csv(good)) == 15
    with pytest.raises(ConfigError, match="no such file"):
        read_trials_csv(tmp_path / "none.csv")
    pd.DataFrame(rows([LEARNS])).drop(columns="steps").to_csv(tmp_path / "a.csv", index=False)
    with pytest.raises(ConfigError, match="no column 'steps'"):
        read_trials_csv(tmp_path / "a.csv")
    pd.DataFrame(rows([LEARNS])).assign(steps=1.5).to_csv(tmp_path / "b.csv", index=False)
    with pytest.raises(ConfigError, match="'steps' must hold integers"):
        read_trials_csv(tmp_path / "b.csv")
    pd.DataFrame(rows([LEARNS])).assign(reached="maybe").to_csv(tmp_path / "c.csv", index=False)
    with pytest.raises(ConfigError, match="'reached' must hold True or False"):
        read_trials_csv(tmp_path / "c.csv")


def test_bench_learning_refuses_a_bad_plot_name_before_running(tmp_path, capsys):
    from teseo_bullet.cli import main

    assert main(["bench", "learning", "--plot", str(tmp_path / "curves.jpg")]) == 2
    assert "--plot: expected a .png or .pdf or .svg file name" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


def test_bench_learning_writes_its_rows_and_their_plot(tmp_path, capsys):
    from teseo_bullet.cli import main
    from teseo_bullet.experiments.bench_learning import read_trials_csv

    csv, png = tmp_path / "t.csv", tmp_path / "p.png"
    assert main(["bench", "learning", "--seeds", "0", "--runs", "1", "--trials", "1", "--generated", "1",
                 "--world-runs", "1", "--workers", "1", "--reflex-seeds", "2", "--csv", str(csv),
                 "--plot", str(png)]) == 0
    out = capsys.readouterr().out
    assert f"wrote {csv}" in out and f"wrote {png}" in out
    assert "shortest path 41.4 steps; the reflexes alone" in out and "over 2 noise seeds)" in out
    assert [ln.split()[3] for ln in out.splitlines() if ln.strip().startswith("gen:1000")][0].isdigit()
    assert list(read_trials_csv(csv)["label"]) == ["seed 0", "gen:1000"]
    assert png.read_bytes().startswith(b"\x89PNG")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["p.png", "t.csv"]


def test_the_reflexes_routes_give_a_lower_median_their_range_and_whether_the_noise_changes_them():
    from teseo_bullet.experiments.bench_learning import ReflexRoutes

    steady = ReflexRoutes((58, 54, 54, 58), (True,) * 4)
    assert steady.median == 54 and steady.spread() == "54–58" and not steady.varies
    # 63 against 159: the longest is 2.5 × the shortest; a trial cut at the limit is marked
    bimodal = ReflexRoutes((63, 123, 159, 300, 105), (True, True, True, False, True))
    assert bimodal.median == 123 and bimodal.spread() == "63–300*" and bimodal.varies
    # exactly 1.5 × counts (envs.bench.SPREAD_FACTOR), just under does not
    assert ReflexRoutes((40, 60), (True, True)).varies and not ReflexRoutes((40, 59), (True, True)).varies
