"""End-to-end: the runner with the real env and learner, the loader, validate, determinism, resume."""

from __future__ import annotations

import io
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest

from teseo_bullet.experiments.config import TeseoConfig, experiment_config
from teseo_bullet.experiments.dataset import Dataset, load_steps, load_trials
from teseo_bullet.experiments.rollout import compute_run
from teseo_bullet.experiments.runner import world_entries
from teseo_bullet.experiments.schema import PROBE_SCHEMA, SITUATION_COLUMNS, STEPS_SCHEMA, TRIALS_SCHEMA
from teseo_bullet.experiments.snapshots import replayed_snapshots
from teseo_bullet.learner import LearnerConfig
from teseo_bullet.learner.config import learner_preset

from .conftest import (
    SMALL_ARGS,
    SMALL_MAX_STEPS,
    SMALL_RUNS,
    SMALL_TRIALS,
    dataset_files,
    manifest_without_timing,
    run_cli,
)


def _small_tree() -> TeseoConfig:
    return TeseoConfig(experiment=experiment_config("paper", runs=SMALL_RUNS, trials=SMALL_TRIALS, seed=7,
                                                    max_steps=SMALL_MAX_STEPS))


def test_loader_frames_equal_what_the_runner_produced(small_dataset):
    tree = _small_tree()
    result = compute_run(tree, 1, world_entries(tree))
    # the worker's bytes are the file's bytes
    assert (small_dataset / "steps" / "run-001.parquet").read_bytes() == result.steps
    expected = pq.read_table(io.BytesIO(result.steps)).to_pandas()
    ds = Dataset(small_dataset)
    got = ds.steps(runs=[1])
    pd.testing.assert_frame_equal(got, expected)
    assert list(got.columns) == STEPS_SCHEMA.names
    assert got["run"].dtype == np.int16 and (got["run"] == 1).all()
    expected_trials = pq.read_table(io.BytesIO(result.trials)).to_pandas()
    pd.testing.assert_frame_equal(ds.trials(runs=[1]), expected_trials)
    # the snapshots replayed from the steps are the worker's, and load without the simulator
    assert ds.snapshot_mode == "replay" and not (small_dataset / "controller").exists()
    assert ds.snapshots(1, range(1, SMALL_TRIALS + 1)) == dict(enumerate(result.snapshots, start=1))
    c = ds.controller(1, SMALL_TRIALS)
    assert c.n_exemplars == int(expected_trials["n_exemplars"].iloc[-1])
    assert c.n_modules == int(expected_trials["n_modules"].iloc[-1])


def test_dataset_contents_are_consistent(small_dataset):
    ds = Dataset(small_dataset)
    assert ds.runs == list(range(SMALL_RUNS))
    steps = ds.steps()
    trials = ds.trials()
    assert list(trials.columns) == TRIALS_SCHEMA.names
    assert len(trials) == SMALL_RUNS * SMALL_TRIALS
    counts = steps.groupby(["run", "trial"]).size()
    np.testing.assert_array_equal(counts.to_numpy(), trials.set_index(["run", "trial"])["steps"].to_numpy())
    # total reinforcement is the sum of the step rewards (both float64, summed in step order)
    sums = steps.groupby(["run", "trial"])["reward"].sum().to_numpy(dtype=float)
    np.testing.assert_allclose(sums, trials["total_reinforcement"].to_numpy(), rtol=0, atol=1e-9)
    # the learner's inputs: reflex proposals are prototypical directions, and a reflex step
    # acts on its proposal; the last step's next situation is in trials' final_* columns
    assert steps["reward"].dtype == np.float64 and steps["b_estimate"].dtype == np.float64
    assert (steps["reflex_action_deg"] % 22.5 == 0).all()
    acted = steps["source"] == "reflex"
    np.testing.assert_array_equal(steps.loc[acted, "action_deg"], steps.loc[acted, "reflex_action_deg"])
    assert (steps["b_estimate"] <= 0).all() and (trials["final_b_estimate"] <= 0).all()
    final = trials[[f"final_{c}" for c in SITUATION_COLUMNS]].to_numpy()
    assert final.dtype == np.float32 and final.min() >= 0 and final.max() <= 1
    # every trial ends on exactly one terminated or truncated row, its last
    last = steps.groupby(["run", "trial"]).tail(1)
    assert (last["terminated"] | last["truncated"]).all()
    assert int((steps["terminated"] | steps["truncated"]).sum()) == len(trials)
    assert (trials["steps"] <= SMALL_MAX_STEPS).all()
    assert ((trials["reached"]) == ~trials["truncated"]).all()
    # reflex rows: module -1 and a behaviour name; network rows: a module and no name
    reflex = steps["source"] == "reflex"
    assert (steps.loc[reflex, "module"] == -1).all() and steps.loc[reflex, "reflex"].notna().all()
    assert (steps.loc[~reflex, "module"] >= 0).all() and steps.loc[~reflex, "reflex"].isna().all()
    np.testing.assert_allclose(trials["reflex_share"], reflex.groupby([steps["run"], steps["trial"]]).mean().to_numpy(), atol=1e-6)
    # lent_share: of the network rows, those whose pa another module lent (NaN: no network row)
    lent = (~reflex & (steps["prototype_module"] != steps["module"])).groupby([steps["run"], steps["trial"]]).sum()
    network = (~reflex).groupby([steps["run"], steps["trial"]]).sum()
    np.testing.assert_allclose(trials["lent_share"], (lent / network.where(network > 0)).to_numpy(), atol=1e-6)
    assert (steps.loc[reflex, "prototype_module"] == -1).all() and (steps.loc[~reflex, "prototype_module"] >= 0).all()
    # the situation is in [0, 1] and the first decision of a trial is at t = 0, from the start
    x = steps[SITUATION_COLUMNS].to_numpy()
    assert x.min() >= 0 and x.max() <= 1
    first = steps[steps["step"] == 0]
    assert (first["t"] == 0).all()
    world = ds.world()
    np.testing.assert_allclose(first[["x", "y"]].to_numpy(), np.tile(world.start[:2], (len(first), 1)), atol=1e-5)
    # min_clearance is the minimum of min_range
    np.testing.assert_allclose(trials["min_clearance"], steps.groupby(["run", "trial"])["min_range"].min().to_numpy())
    # manifest: seeds from SeedSequence(7).spawn(3)
    m = ds.manifest
    assert [r["seed"] for r in m["runs"]] == [{"entropy": 7, "spawn_key": [r]} for r in range(SMALL_RUNS)]
    assert m["config"]["experiment"]["phases"] == [{"name": "learn", "trials": SMALL_TRIALS, "world": "office"}]
    assert m["world"]["name"] == "office" and len(m["world"]["sha256"]) == 64


def test_loader_filters(small_dataset):
    ds = Dataset(small_dataset)
    full = ds.steps()
    sub = ds.steps(runs=[2, 0], trials=[2], columns=["run", "trial", "step", "action_deg"])
    want = full[(full["run"].isin([0, 2])) & (full["trial"] == 2)][["run", "trial", "step", "action_deg"]]
    pd.testing.assert_frame_equal(sub.reset_index(drop=True), want.reset_index(drop=True))
    pd.testing.assert_frame_equal(load_steps(small_dataset, runs=1), ds.steps(runs=[1]))
    pd.testing.assert_frame_equal(load_trials(small_dataset, runs=[0]), ds.trials()[lambda t: t.run == 0].reset_index(drop=True))
    # plain pandas and pyarrow read the folder as is: integer run, no Hive partitions
    allsteps = pd.read_parquet(small_dataset / "steps")
    assert allsteps["run"].dtype == np.int16 and len(allsteps) == len(full)
    # a short run is one row group, with trial statistics for filtering
    f = pq.ParquetFile(small_dataset / "steps" / "run-000.parquet")
    assert f.metadata.num_row_groups == 1
    stats = f.metadata.row_group(0).column(STEPS_SCHEMA.names.index("trial")).statistics
    assert (stats.min, stats.max) == (1, SMALL_TRIALS)


def test_probe_grid(small_dataset):
    probe = Dataset(small_dataset).probe()
    assert list(probe.columns) == PROBE_SCHEMA.names
    world = Dataset(small_dataset).world()
    xmin, ymin, xmax, ymax = world.region("probe")
    assert len(probe) > 20
    assert (probe["goal_id"] == 0).all()
    assert probe["x"].between(xmin, xmax).all() and probe["y"].between(ymin, ymax).all()
    # grid cell centres at 0.25 m
    np.testing.assert_allclose(((probe["x"] - xmin) / 0.25 - 0.5) % 1, 0, atol=1e-4)
    bearing = np.arctan2(world.goal[1] - probe["y"], world.goal[0] - probe["x"])
    np.testing.assert_allclose(probe["goal_bearing"], bearing, atol=1e-5)
    x = probe[SITUATION_COLUMNS].to_numpy()
    assert x.min() >= 0 and x.max() <= 1


def test_validate_passes_and_catches_damage(small_copy, capsys):
    assert run_cli("validate", str(small_copy)) == 0
    out = capsys.readouterr().out
    assert "valid" in out and f"{SMALL_RUNS} runs" in out and len(out.strip().splitlines()) == 1
    steps = small_copy / "steps" / "run-001.parquet"
    data = steps.read_bytes()
    steps.write_bytes(data[:-100])  # truncated
    assert run_cli("validate", str(small_copy)) == 1
    assert "run-001.parquet" in capsys.readouterr().err
    edited = bytearray(data)
    edited[len(data) // 2] ^= 0xFF  # one flipped byte, same size
    steps.write_bytes(bytes(edited))
    assert run_cli("validate", str(small_copy)) == 1
    assert "sha256" in capsys.readouterr().err
    steps.write_bytes(data)
    assert run_cli("validate", str(small_copy)) == 0
    capsys.readouterr()
    m = json.loads((small_copy / "manifest.json").read_text())
    m["runs"][0]["snapshots"].pop()
    (small_copy / "manifest.json").write_text(json.dumps(m))
    assert run_cli("validate", str(small_copy)) == 1
    assert f"run 0 has {SMALL_TRIALS - 1} snapshot records, not one per trial ({SMALL_TRIALS})" in capsys.readouterr().err


def test_validate_checks_stored_snapshot_files(small_files_copy, capsys):
    assert run_cli("validate", str(small_files_copy)) == 0
    assert f"{SMALL_RUNS * SMALL_TRIALS} snapshots replayed" in capsys.readouterr().out
    (small_files_copy / "controller" / "run-000" / "trial-01.npz").unlink()
    assert run_cli("validate", str(small_files_copy)) == 1
    assert "trial-01.npz: missing" in capsys.readouterr().err


def test_validate_catches_manifest_lies(small_copy, capsys):
    m = json.loads((small_copy / "manifest.json").read_text())
    m["runs"][0]["files"]["steps/run-000.parquet"]["rows"] += 1
    (small_copy / "manifest.json").write_text(json.dumps(m))
    assert run_cli("validate", str(small_copy)) == 1
    assert "rows" in capsys.readouterr().err
    m["runs"][0]["files"]["steps/run-000.parquet"]["rows"] -= 1
    m["runs"][2]["status"] = "partial"
    (small_copy / "manifest.json").write_text(json.dumps(m))
    assert run_cli("validate", str(small_copy)) == 1
    assert "not complete" in capsys.readouterr().err


def test_same_seed_same_bytes_and_two_workers(small_dataset, tmp_path):
    out = tmp_path / "w2"
    assert run_cli("run", *SMALL_ARGS, "--workers", "2", "--out", str(out)) == 0
    assert dataset_files(out) == dataset_files(small_dataset)
    assert manifest_without_timing(out) == manifest_without_timing(small_dataset)
    # a different seed gives different data
    other = tmp_path / "seed8"
    args = [a if a != "7" else "8" for a in SMALL_ARGS]
    assert run_cli("run", *args, "--workers", "1", "--runs", "1", "--out", str(other)) == 0
    assert dataset_files(other)["steps/run-000.parquet"] != dataset_files(small_dataset)["steps/run-000.parquet"]


def test_two_workers_whose_runs_finish_within_one_wait_give_the_same_bytes(small_dataset, tmp_path, monkeypatch):
    # The pool hands results over as cf.wait reports them; make every wait return only once
    # all tasks are done, so several complete together (which once raised a TypeError).
    from teseo_bullet.experiments import backends

    real_wait = backends.cf.wait
    monkeypatch.setattr(backends.cf, "wait", lambda fs, timeout=None, return_when=None:
                        real_wait(fs, return_when=backends.cf.ALL_COMPLETED))
    out = tmp_path / "together"
    assert run_cli("run", *SMALL_ARGS, "--workers", "2", "--out", str(out)) == 0
    assert dataset_files(out) == dataset_files(small_dataset)


def test_ray_backend_same_bytes(small_dataset, tmp_path):
    import ray

    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        out = tmp_path / "ray"
        assert run_cli("run", *SMALL_ARGS, "--backend", "ray", "--out", str(out)) == 0
    finally:
        ray.shutdown()
    assert dataset_files(out) == dataset_files(small_dataset)
    assert manifest_without_timing(out) == manifest_without_timing(small_dataset)


def _complete_runs(out: Path) -> int:
    try:
        m = json.loads((out / "manifest.json").read_text())
    except (FileNotFoundError, json.JSONDecodeError):
        return 0
    return sum(r["status"] == "complete" for r in m["runs"])


def test_sigkill_then_resume_gives_the_same_dataset(small_dataset, tmp_path):
    out = tmp_path / "killed"
    cmd = [sys.executable, "-m", "teseo_bullet.cli", "run", *SMALL_ARGS, "--workers", "1", "--out", str(out)]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 120
    while _complete_runs(out) < 1 and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.01)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    done = _complete_runs(out)
    assert 1 <= done < SMALL_RUNS, f"kill landed after {done} complete runs"
    assert run_cli("validate", str(out)) == 1  # incomplete
    # without --resume the folder is refused
    assert run_cli("run", *SMALL_ARGS, "--workers", "1", "--out", str(out)) == 2
    assert run_cli("run", *SMALL_ARGS, "--workers", "1", "--out", str(out), "--resume") == 0
    assert dataset_files(out) == dataset_files(small_dataset)
    assert manifest_without_timing(out) == manifest_without_timing(small_dataset)
    # a complete run whose file was lost is redone on resume
    (out / "steps" / "run-002.parquet").write_bytes(b"garbage")
    assert run_cli("run", *SMALL_ARGS, "--workers", "1", "--out", str(out), "--resume") == 0
    assert dataset_files(out) == dataset_files(small_dataset)
    assert run_cli("validate", str(out)) == 0


def _assert_refused(capsys, out: Path, *argv: str, match: str) -> None:
    before = sorted(p.name for p in out.parent.iterdir()) if out.parent.exists() else []
    code = run_cli(*argv)
    err = capsys.readouterr().err
    assert code == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and match in lines[0], err
    after = sorted(p.name for p in out.parent.iterdir()) if out.parent.exists() else []
    assert after == before


@pytest.mark.parametrize(
    ("argv", "match"),
    [
        (["run", "papr"], "did you mean 'paper'"),
        (["run", "--runs", "0"], "--runs"),
        (["run", "--runs", "-3"], "--runs"),
        (["run", "--trials", "0"], "--trials"),
        (["run", "--workers", "0"], "--workers"),
        (["run", "--backend", "slurm"], "--backend"),
        (["run", "--world", "offfice"], "did you mean"),
        (["run", "--world", "/nonexistent/world.toml"], "no such world file"),
        (["run", "--resume", "--overwrite"], "not allowed with"),
        (["run", "--learner", "tuned"], "unknown learner preset 'tuned' (known: paper, ours)"),
        (["run", "--snapshots", "none"], "--snapshots must be one of replay, files"),
    ],
)
def test_bad_inputs_make_no_files(argv, match, tmp_path, capsys):
    out = tmp_path / "ds"
    _assert_refused(capsys, out, *argv, "--out", str(out), match=match)
    assert not out.exists()


def test_bad_world_file_makes_no_files(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text('name = "bad"\nbounds = [0, 0, 1]\n')
    out = tmp_path / "ds"
    _assert_refused(capsys, out, "run", "--world", str(bad), "--out", str(out), match="bad.toml")
    assert not out.exists()


def test_occupied_out_and_mismatched_resume(small_copy, tmp_path, capsys):
    before = dataset_files(small_copy)
    _assert_refused(capsys, small_copy, "run", *SMALL_ARGS, "--out", str(small_copy), match="--resume")
    _assert_refused(capsys, small_copy, "run", *SMALL_ARGS, "--runs", "4", "--resume", "--out", str(small_copy),
                    match="config.experiment.runs")
    _assert_refused(capsys, small_copy, "run", "obstacle", "--resume", "--out", str(small_copy), match="experiment")
    _assert_refused(capsys, small_copy, "run", *SMALL_ARGS, "--snapshots", "files", "--resume", "--out",
                    str(small_copy), match="made with --snapshots replay, not files")
    assert dataset_files(small_copy) == before
    # a non-empty folder that is not a dataset is never overwritten
    other = tmp_path / "notes"
    other.mkdir()
    (other / "keep.txt").write_text("mine")
    _assert_refused(capsys, other, "run", "--overwrite", "--out", str(other), match="not a dataset")
    assert (other / "keep.txt").read_text() == "mine"


def test_goal_change_phases_and_two_goal_probe(tmp_path):
    out = tmp_path / "gc"
    assert run_cli("run", "goal-change", "--runs", "1", "--trials", "1", "--max-steps", "12", "--workers", "1",
                   "--snapshots", "files", "--quiet", "--out", str(out)) == 0
    ds = Dataset(out)
    trials = ds.trials()
    assert trials["phase"].tolist() == ["learn"] + ["goal2"] * 5 + ["goal1"] * 3
    assert trials["trial"].tolist() == list(range(1, 10))
    office, goal2 = ds.world("office"), ds.world("office-goal2")
    assert office.goal != goal2.goal
    assert trials["world"].tolist() == [office.name] + [goal2.name] * 5 + [office.name] * 3
    goals = trials[["goal_x", "goal_y"]].to_numpy()
    np.testing.assert_allclose(goals[0], office.goal, atol=1e-6)
    np.testing.assert_allclose(goals[1:6], np.tile(goal2.goal, (5, 1)), atol=1e-6)
    np.testing.assert_allclose(goals[6:], np.tile(office.goal, (3, 1)), atol=1e-6)
    # the learner carries over between phases: its size never shrinks
    assert (np.diff(trials["n_exemplars"].to_numpy()) >= 0).all()
    probe = ds.probe()
    assert sorted(probe["goal_id"].unique().tolist()) == [0, 1]
    for gid, goal in ((0, office.goal), (1, goal2.goal)):
        block = probe[probe["goal_id"] == gid]
        np.testing.assert_allclose(block[["goal_x", "goal_y"]].to_numpy(), np.tile(goal, (len(block), 1)), atol=1e-6)
    # a trial filter on a column not asked for still applies
    assert set(ds.steps(trials=[3], columns=["step"])["step"]) <= set(range(12))
    assert len(ds.steps(trials=[3], columns=["step"])) == int(trials.loc[trials.trial == 3, "steps"].iloc[0])
    assert run_cli("validate", str(out)) == 0
    # one learner across the three phases: replaying the recorded steps gives every stored snapshot
    steps_table = pq.read_table(out / "steps" / "run-000.parquet")
    replayed = replayed_snapshots(ds.manifest, 0, steps_table, pq.read_table(out / "trials.parquet"), range(1, 10),
                                  where=str(out))
    assert replayed == {t: ds.snapshot_path(0, t).read_bytes() for t in range(1, 10)}


def test_missing_ray_names_the_install_command(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "ray", None)  # makes `import ray` fail as if not installed
    out = tmp_path / "ds"
    _assert_refused(capsys, out, "run", "--backend", "ray", "--out", str(out), match="pip install 'teseo-bullet[ray]'")
    assert not out.exists()


def test_an_interrupt_on_a_worker_pool_keeps_completed_runs(tmp_path, monkeypatch, capsys):
    # Ctrl-C lands in the driver as KeyboardInterrupt; here it is raised the moment the first
    # run is recorded as complete, so the test does not depend on timing. (A version that sent
    # SIGINT to a subprocess's group once its manifest showed a complete run failed in three
    # clean-clone CI runs: the job always ended first, for a reason not found.) The reference
    # is the same job in one process.
    import teseo_bullet.experiments.runner as runner_module

    args = ["--runs", "8", "--trials", "2", "--max-steps", "25", "--seed", "7", "--quiet"]
    ref = tmp_path / "ref"
    assert run_cli("run", *args, "--workers", "1", "--out", str(ref)) == 0
    real = runner_module.write_manifest

    def interrupted(root, manifest):
        real(root, manifest)
        if any(r["status"] == "complete" for r in manifest["runs"]):
            raise KeyboardInterrupt

    monkeypatch.setattr(runner_module, "write_manifest", interrupted)
    out = tmp_path / "interrupted"
    capsys.readouterr()
    assert run_cli("run", *args, "--workers", "2", "--out", str(out)) == 130
    assert capsys.readouterr().err.strip().splitlines()[-1] == "teseo-bullet run: interrupted"
    monkeypatch.setattr(runner_module, "write_manifest", real)
    done = _complete_runs(out)
    assert 1 <= done < 8
    m = json.loads((out / "manifest.json").read_text())
    expected = json.loads((ref / "manifest.json").read_text())
    for r in m["runs"]:
        if r["status"] == "complete":  # its files are there, exactly as in an uninterrupted run
            assert r["files"] == expected["runs"][r["run"]]["files"]
            for rel in r["files"]:
                assert (out / rel).read_bytes() == (ref / rel).read_bytes()
    assert run_cli("run", *args, "--workers", "2", "--out", str(out), "--resume") == 0
    assert dataset_files(out) == dataset_files(ref)


def test_opportunity_column_matches_the_decisions(small_dataset):
    steps = Dataset(small_dataset).steps(columns=["source", "opportunity", "n_exemplars", "run", "trial"])
    assert set(steps["opportunity"]) <= {"unexperienced", "within", "badly"}
    # §6.1: a reflex step is an unexperienced situation, and a network step never is
    reflex = steps["source"] == "reflex"
    assert (steps.loc[reflex, "opportunity"] == "unexperienced").all()
    assert (steps.loc[~reflex, "opportunity"] != "unexperienced").all()
    # 'badly' adds one exemplar (of no module), 'within' none, growth one or none (when it
    # assigns an existing exemplar of no module)
    for _, g in steps.groupby("run"):
        added = np.diff(g["n_exemplars"].to_numpy())
        kind = g["opportunity"].to_numpy()[1:]
        assert (added[kind == "badly"] == 1).all()
        assert (added[kind == "within"] == 0).all()
        assert np.isin(added[kind == "unexperienced"], [0, 1]).all()


def test_loader_imports_no_pybullet(small_dataset):
    code = (
        "import sys\n"
        "from teseo_bullet.experiments.dataset import Dataset\n"
        f"ds = Dataset({str(small_dataset)!r})\n"
        "ds.steps(runs=[0]); ds.trials(); ds.probe(); ds.controller(0, 1); ds.world()\n"
        "print('pybullet' in sys.modules)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "False"


def test_learner_preset_is_written_into_the_dataset_and_guards_resume(tmp_path, capsys):
    out = tmp_path / "ours"
    assert run_cli("run", *SMALL_ARGS, "--learner", "ours", "--out", str(out)) == 0
    manifest = Dataset(out).manifest
    learner = manifest["config"]["learner"]
    # every setting of the preset is in the manifest, the rest at the paper's defaults
    assert LearnerConfig.from_dict(learner) == learner_preset("ours")
    assert (learner["k_exp"], learner["td_mode"], learner["replay_beta"], learner["bridge_reflexes"]) == (5, "module", 1.0, True)
    steps = Dataset(out).steps(columns=["trial", "source", "opportunity"])
    # defer_new_exemplars: the first trial is the reflexes' own
    assert (steps.loc[steps["trial"] == 1, "source"] == "reflex").all()
    assert "continued" in set(steps["opportunity"])  # td_mode 'module'
    # the 'ours' learner replays from the recorded steps too (validate compares every snapshot)
    assert run_cli("validate", str(out)) == 0
    # resuming with other learner settings is refused, naming the difference
    capsys.readouterr()
    assert run_cli("run", *SMALL_ARGS, "--out", str(out), "--resume") == 2
    assert "config.learner" in capsys.readouterr().err
