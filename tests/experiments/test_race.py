"""The race (``teseo-bullet race``): the criterion on hand-made episodes, and a smoke race.

The smoke race trains both algorithms for a few hundred env steps with two evaluations,
runs one Teseo trial per seed, and checks the dataset's schema, manifest and figure; a
resumed copy with one unit removed recomputes that unit to the same bytes.
"""

from __future__ import annotations

import json
import runpy
import shutil
import sys
from pathlib import Path

import pandas as pd
import pyarrow.parquet as pq
import pytest

from teseo_bullet.cli import main as cli_main
from teseo_bullet.errors import ConfigError, DatasetError
from teseo_bullet.experiments.race import (
    CRITERION_SCHEMA,
    EVAL_SCHEMA,
    RaceConfig,
    criterion_rows,
    format_table,
    import_baselines,
    read_race,
    steps_to_criterion,
    unit_path,
)

T = 1.25 * 41.4  # 51.75 steps


def test_the_criterion_is_the_fifth_of_the_first_five_good_episodes_in_a_row():
    x = [100, 200, 300, 400, 500, 600, 700, 800, 900]
    steps = [300, 50, 50, 50, 50, 60, 50, 50, 50]  # the run of four is broken by 60 > 51.75
    assert steps_to_criterion(x, steps, [True] * 9, T) is None
    steps = [300, 50, 50, 50, 50, 50, 50, 300, 50]
    assert steps_to_criterion(x, steps, [True] * 9, T) == 600  # the fifth good one
    # an unreached episode breaks the run, even when short (an emergency stop at the limit)
    reached = [True, True, True, False, True, True, True, True, True]
    assert steps_to_criterion(x, [40] * 9, reached, T) == 900
    # exactly at the threshold counts; just above does not
    assert steps_to_criterion(x[:5], [T] * 5, [True] * 5, T) == 500
    assert steps_to_criterion(x[:5], [T + 0.01] * 5, [True] * 5, T) is None
    assert steps_to_criterion([], [], [], T) is None
    assert steps_to_criterion(x[:3], [40] * 3, [True] * 3, T, consecutive=3) == 300


def test_the_table_per_method_with_not_reached_within_the_budget():
    cfg = RaceConfig(algos=("ppo",), env_steps=1000, seeds=2, eval_every=100, shortest_path_steps=41.4)
    rows = []
    for seed in (0, 1):
        for k in range(1, 8):  # Teseo: cumulative steps of its trials, good from trial 3 on
            rows.append({"method": "teseo", "seed": seed, "eval": k, "env_steps": 45 * k + seed,
                         "steps": 300 if k < 3 else 45, "reached": True})
        for k in range(1, 11):  # PPO never gets there
            rows.append({"method": "ppo", "seed": seed, "eval": k, "env_steps": 100 * k, "steps": 300,
                         "reached": False})
    crit = criterion_rows(pd.DataFrame(rows), cfg)
    by = {(r["method"], r["seed"]): r for r in crit}
    assert by[("teseo", 0)]["env_steps_to_criterion"] == 45 * 7
    assert by[("teseo", 1)]["budget_env_steps"] == 45 * 7 + 1
    assert by[("ppo", 1)]["env_steps_to_criterion"] is None and by[("ppo", 1)]["budget_env_steps"] == 1000
    text = format_table(crit, cfg)
    assert "ppo" in text and "not reached within 1,000" in text
    assert "2/2" in text and "mean 316" in text


def test_without_the_extra_the_race_says_how_to_install_it(monkeypatch):
    monkeypatch.setitem(sys.modules, "stable_baselines3", None)  # import fails
    with pytest.raises(ConfigError, match=r"baselines' extra .*pip install"):
        import_baselines()


SMOKE = ["race", "--env-steps", "200", "--eval-every", "100", "--seeds", "1", "--teseo-trials", "1",
         "--max-steps", "20", "--quiet"]


@pytest.fixture(scope="module")
def smoke(tmp_path_factory):
    out = tmp_path_factory.mktemp("race") / "race"
    assert cli_main([*SMOKE, "--out", str(out)]) == 0
    return out


def test_a_smoke_race_writes_the_dataset_and_the_figure(smoke, capsys):
    manifest = json.loads((smoke / "manifest.json").read_text())
    assert manifest["experiment"] == "race"
    assert [(u["method"], u["seed"], u["status"]) for u in manifest["units"]] == [
        ("teseo", 0, "complete"), ("ppo", 0, "complete"), ("sac", 0, "complete")]
    for key in ("stable-baselines3", "torch", "numpy", "gymnasium"):
        assert manifest["versions"][key] != "not installed"
    cfg = manifest["config"]
    assert cfg["env_steps"] == 200 and cfg["eval_every"] == 100 and cfg["seeds"] == [0]
    assert cfg["shortest_path_steps"] == pytest.approx(41.42, abs=0.05)
    assert "text" in manifest["world"] and "env" in cfg and "learner" in cfg
    evals = pq.read_table(smoke / "evaluations.parquet")
    assert evals.schema.equals(EVAL_SCHEMA, check_metadata=False)
    df = evals.to_pandas()
    for algo in ("ppo", "sac"):  # two evaluations each, at 100 and 200 training steps
        g = df[df["method"] == algo]
        assert g["env_steps"].tolist() == [100, 200] and g["eval"].tolist() == [1, 2]
        assert ((g["steps"] >= 1) & (g["steps"] <= 20)).all()
    t = df[df["method"] == "teseo"]
    assert t["eval"].tolist() == [1] and t["env_steps"].tolist() == t["steps"].tolist()
    crit = pq.read_table(smoke / "criterion.parquet")
    assert crit.schema.equals(CRITERION_SCHEMA, check_metadata=False) and crit.num_rows == 3
    png = (smoke / "race.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 10_000
    for rel, entry in manifest["files"].items():
        assert (smoke / rel).stat().st_size == entry["bytes"]


def test_resume_keeps_finished_units_and_recomputes_a_missing_one_to_the_same_bytes(smoke, tmp_path, capsys):
    copy = tmp_path / "race"
    shutil.copytree(smoke, copy)
    (copy / unit_path("sac", 0)).unlink()  # an interrupted unit: its file is gone
    kept = (copy / unit_path("ppo", 0)).stat().st_mtime_ns
    assert cli_main([*SMOKE, "--out", str(copy), "--resume"]) == 0
    assert (copy / unit_path("ppo", 0)).stat().st_mtime_ns == kept
    for rel in (unit_path("sac", 0), "evaluations.parquet", "criterion.parquet", "race.png"):
        assert (copy / rel).read_bytes() == (smoke / rel).read_bytes(), rel
    capsys.readouterr()
    assert cli_main([*SMOKE, "--out", str(copy), "--resume"]) == 0
    assert "all 3 units already complete" in capsys.readouterr().out


def test_read_race_gives_the_config_and_tables_back(smoke):
    cfg, evals, crit = read_race(smoke)
    manifest = json.loads((smoke / "manifest.json").read_text())
    assert RaceConfig.from_dict(manifest["config"]) == cfg
    assert cfg.to_dict() == {k: manifest["config"][k] for k in cfg.to_dict()}
    assert cfg.seeds == 1 and cfg.algos == ("ppo", "sac") and cfg.env_steps == 200
    assert len(evals) == 5 and list(crit["method"]) == ["teseo", "ppo", "sac"]
    assert criterion_rows(evals, cfg)[0]["budget_env_steps"] == int(crit["budget_env_steps"][0])


def test_read_race_refuses_a_folder_whose_files_do_not_match(smoke, tmp_path):
    copy = tmp_path / "race"
    shutil.copytree(smoke, copy)
    (copy / "criterion.parquet").write_bytes(b"not parquet")
    with pytest.raises(DatasetError, match="criterion.parquet: missing or not the file the manifest lists"):
        read_race(copy)
    with pytest.raises(DatasetError, match="not a folder"):
        read_race(tmp_path / "nope")


def test_the_race_by_world_script_draws_one_panel_per_race(smoke, tmp_path, monkeypatch, capsys):
    script = Path(__file__).resolve().parents[2] / "analysis" / "race_by_world.py"

    def run(*argv: str) -> int:
        monkeypatch.setattr(sys, "argv", ["race_by_world.py", *argv])
        with pytest.raises(SystemExit) as stop:
            runpy.run_path(str(script), run_name="__main__")
        return stop.value.code

    out = tmp_path / "worlds.png"
    assert run(str(smoke), str(smoke), "--out", str(out)) == 0
    printed = capsys.readouterr().out
    assert printed.count("office: shortest path 41.4 steps, 1 seed(s), 200 training env steps") == 2
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and out.stat().st_size > 10_000
    svgs = [tmp_path / "a.svg", tmp_path / "b.svg"]
    for svg in svgs:  # the same folders, the same bytes (no date, fixed ids)
        assert run(str(smoke), "--out", str(svg)) == 0
    assert svgs[0].read_bytes() == svgs[1].read_bytes() and b"<svg" in svgs[0].read_bytes()[:2000]
    assert run(str(tmp_path / "nope"), "--out", str(out)) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "not a folder" in err[0]
