"""``teseo-bullet export --to minari``: a Minari dataset whose rows are the Parquet steps, exactly."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

from teseo_bullet.experiments.schema import FINAL_SITUATION_COLUMNS, SITUATION_COLUMNS
from tests.experiments.conftest import SMALL_MAX_STEPS, SMALL_RUNS, SMALL_TRIALS, run_cli

pytest.importorskip("minari")

ROOT = Path(__file__).resolve().parents[2]
SAMPLE = ROOT / "datasets" / "sample"

# Read back in a fresh process (nothing of the writer's state), every episode into one .npz.
READER = """
import json, sys
import numpy as np
import minari
d = minari.load_dataset(sys.argv[1])
arrays, meta = {}, []
for i, ep in enumerate(d.iterate_episodes()):
    for k in ("observations", "actions", "rewards", "terminations", "truncations"):
        arrays[f"{k}_{i}"] = np.asarray(getattr(ep, k))
meta = list(d.storage.get_episode_metadata(range(d.total_episodes)))
np.savez(sys.argv[2], **arrays)
spec = d.env_spec
json.dump({"episodes": d.total_episodes, "steps": d.total_steps, "meta": meta, "env_id": spec.id,
           "max_episode_steps": spec.max_episode_steps, "world": spec.kwargs["world"]["name"]}, open(sys.argv[3], "w"))
"""


def _export(dataset: Path, out: Path, name: str = "t") -> Path:
    assert run_cli("export", str(dataset), "--to", "minari", "--name", name, "--out", str(out)) == 0
    return out / "teseo_bullet" / f"{name}-v0"


def _read_back(root: Path, dataset_id: str, tmp: Path) -> tuple[dict[str, np.ndarray], dict]:
    env = {**os.environ, "MINARI_DATASETS_PATH": str(root)}
    npz, js = tmp / "back.npz", tmp / "back.json"
    subprocess.run([sys.executable, "-c", READER, dataset_id, str(npz), str(js)], env=env, check=True, timeout=120)
    with np.load(npz, allow_pickle=False) as z:
        arrays = {k: z[k] for k in z.files}
    return arrays, json.loads(js.read_text())


def _check_rows_equal_parquet(dataset: Path, arrays: dict[str, np.ndarray], info: dict) -> None:
    trials = pq.read_table(dataset / "trials.parquet").to_pandas().sort_values(["run", "trial"]).reset_index(drop=True)
    assert info["episodes"] == len(trials)
    assert info["steps"] == int(trials["steps"].sum())
    for i, row in trials.iterrows():
        steps = pq.read_table(dataset / "steps" / f"run-{int(row.run):03d}.parquet",
                              filters=[("trial", "=", int(row.trial))]).to_pandas()
        n = int(row.steps)
        assert len(steps) == n
        meta = info["meta"][i]
        assert (meta["run"], meta["trial"], meta["total_steps"]) == (int(row.run), int(row.trial), n)
        obs = arrays[f"observations_{i}"]
        assert obs.dtype == np.float32 and obs.shape == (n + 1, 40)
        np.testing.assert_array_equal(obs[:-1], steps[SITUATION_COLUMNS].to_numpy(np.float32))
        np.testing.assert_array_equal(obs[-1], row[FINAL_SITUATION_COLUMNS].to_numpy(np.float32))
        rewards = arrays[f"rewards_{i}"]
        assert rewards.dtype == np.float64
        np.testing.assert_array_equal(rewards, steps["reward"].to_numpy())
        np.testing.assert_array_equal(arrays[f"terminations_{i}"], steps["terminated"].to_numpy())
        np.testing.assert_array_equal(arrays[f"truncations_{i}"], steps["truncated"].to_numpy())
        actions = arrays[f"actions_{i}"]
        assert actions.dtype == np.float32 and actions.shape == (n, 1)
        # alpha/180 from the learner's float64 alpha: within float32 rounding of the recorded degrees
        wrapped = (steps["action_deg"].to_numpy(np.float64) + 180.0) % 360.0 - 180.0
        np.testing.assert_allclose(actions[:, 0].astype(np.float64) * 180.0, wrapped, atol=1e-4)
        assert meta["reached"] == bool(row.reached)
        assert ("seed" in meta) == (int(row.trial) == 1)  # one phase: only trial 1 is reset with a seed


def test_round_trip_small_dataset_rows_equal_the_parquet_steps(small_dataset, tmp_path):
    root = tmp_path / "minari"
    _export(small_dataset, root)
    arrays, info = _read_back(root, "teseo_bullet/t-v0", tmp_path)
    assert info["env_id"] == "teseo_bullet/Office-v0"
    assert info["max_episode_steps"] == SMALL_MAX_STEPS and info["world"] == "office"
    assert info["episodes"] == SMALL_RUNS * SMALL_TRIALS
    assert any(arrays[f"truncations_{i}"].any() for i in range(info["episodes"]))  # the fixture has a truncation
    _check_rows_equal_parquet(small_dataset, arrays, info)


def test_sample_export_is_byte_identical_twice_and_replays_in_the_recovered_env(tmp_path, monkeypatch):
    import minari

    a = _export(SAMPLE, tmp_path / "a", "sample")
    b = _export(SAMPLE, tmp_path / "b", "sample")
    files_a = {str(p.relative_to(a)): p.read_bytes() for p in sorted(a.rglob("*")) if p.is_file()}
    files_b = {str(p.relative_to(b)): p.read_bytes() for p in sorted(b.rglob("*")) if p.is_file()}
    assert files_a == files_b and len(files_a) == 1 + 2 * 6
    assert not [p for p in (tmp_path / "a").iterdir() if p.name.startswith(".")]  # no scratch left

    # The exported actions are what the env got: stepping them in the recovered env gives back
    # the recorded observations and rewards bit for bit (trial 1 seeded, trial 2 unseeded after it).
    monkeypatch.setenv("MINARI_DATASETS_PATH", str(tmp_path / "a"))
    d = minari.load_dataset("teseo_bullet/sample-v0")
    env = d.recover_environment()
    try:
        meta = list(d.storage.get_episode_metadata([0, 1]))
        for k, ep in enumerate([d[0], d[1]]):
            obs, _ = env.reset(seed=meta[k].get("seed"))
            np.testing.assert_array_equal(obs, ep.observations[0])
            for i, action in enumerate(ep.actions):
                obs, z, terminated, truncated, _ = env.step(action)
                np.testing.assert_array_equal(obs, ep.observations[i + 1])
                assert z == ep.rewards[i] and terminated == ep.terminations[i] and truncated == ep.truncations[i]
    finally:
        env.close()


def test_refusals_leave_nothing(tmp_path, capsys):
    root = tmp_path / "m"
    _export(SAMPLE, root, "x")
    before = sorted(str(p) for p in root.rglob("*"))
    capsys.readouterr()
    for argv, words in [
        (["export", str(SAMPLE), "--to", "minari", "--name", "x", "--out", str(root)], ["already there"]),
        (["export", str(SAMPLE), "--to", "minari", "--name", "bad name!", "--out", str(root)], ["--name"]),
        (["export", str(SAMPLE), "--to", "d4rl", "--out", str(root)], ["--to", "invalid choice"]),
        (["export", str(tmp_path / "nope"), "--to", "minari", "--out", str(root)], ["no such dataset folder"]),
    ]:
        assert run_cli(*argv) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and all(w in err[0] for w in words), (argv, err)
        assert sorted(str(p) for p in root.rglob("*")) == before
