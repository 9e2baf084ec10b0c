"""The learner's snapshots: recomputed by replaying the recorded steps, byte for byte the stored files."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.parquet as pq
import pytest

from teseo_bullet.errors import DatasetError
from teseo_bullet.experiments.dataset import Dataset
from teseo_bullet.experiments.manifest import snapshot_path, steps_path
from teseo_bullet.experiments.schema import SITUATION_COLUMNS, STEPS_SCHEMA
from teseo_bullet.experiments.snapshots import replayed_snapshots
from teseo_bullet.experiments.writer import parquet_bytes, sha256_bytes
from teseo_bullet.learner import Controller

from .conftest import SMALL_RUNS, SMALL_TRIALS, dataset_files, manifest_without_timing, run_cli


def _stored(root: Path, run: int, trial: int) -> bytes:
    return (root / snapshot_path(run, trial)).read_bytes()


def test_replay_and_files_datasets_differ_only_in_the_files(small_dataset, small_files_dataset):
    replay, files = dataset_files(small_dataset), dataset_files(small_files_dataset)
    assert replay == {k: v for k, v in files.items() if not k.startswith("controller/")}
    assert len(files) - len(replay) == SMALL_RUNS * SMALL_TRIALS
    m_replay, m_files = manifest_without_timing(small_dataset), manifest_without_timing(small_files_dataset)
    assert (m_replay.pop("snapshot_mode"), m_files.pop("snapshot_mode")) == ("replay", "files")
    for r_replay, r_files in zip(m_replay["runs"], m_files["runs"], strict=True):
        run = r_files["run"]
        # the snapshot records are the same in both modes, and are the files' sizes and hashes
        assert r_replay["snapshots"] == r_files["snapshots"]
        assert [e["trial"] for e in r_files["snapshots"]] == list(range(1, SMALL_TRIALS + 1))
        for e in r_files["snapshots"]:
            data = _stored(small_files_dataset, run, e["trial"])
            assert (e["bytes"], e["sha256"]) == (len(data), sha256_bytes(data))
            assert r_files["files"].pop(snapshot_path(run, e["trial"]))["sha256"] == e["sha256"]
    assert m_replay == m_files


def test_replayed_snapshots_are_the_stored_files_byte_for_byte(small_dataset, small_files_dataset):
    replay, files = Dataset(small_dataset), Dataset(small_files_dataset)
    every = range(1, SMALL_TRIALS + 1)
    for run in range(SMALL_RUNS):
        assert replay.snapshot_trials(run) == files.snapshot_trials(run) == list(every)
        stored = {t: _stored(small_files_dataset, run, t) for t in every}
        assert replay.snapshots(run, every) == stored
        assert files.snapshots(run, every) == stored
        # one trial alone replays only as far as it needs, and gives the same bytes
        assert replay.snapshots(run, 1) == {1: stored[1]}


def test_the_replayed_controller_answers_as_the_stored_one(small_dataset, small_files_dataset):
    probe = Dataset(small_dataset).probe()
    X = probe[SITUATION_COLUMNS].to_numpy(np.float64)
    for run in (0, SMALL_RUNS - 1):
        replayed = Dataset(small_dataset).controller(run, SMALL_TRIALS)
        stored = Controller.load(small_files_dataset / snapshot_path(run, SMALL_TRIALS))
        a, b = replayed.greedy(X), stored.greedy(X)
        assert (a.module >= 0).any()
        np.testing.assert_array_equal(a.module, b.module)
        np.testing.assert_array_equal(a.action_deg, b.action_deg)  # NaN where the reflexes act, in both
        np.testing.assert_array_equal(a.mu_deg, b.mu_deg)
        assert (replayed.n_exemplars, replayed.n_modules) == (stored.n_exemplars, stored.n_modules)
    controllers = Dataset(small_dataset).controllers(0)
    assert sorted(controllers) == list(range(1, SMALL_TRIALS + 1))


def _edit_steps(root: Path, run: int, column: str, row: int, delta: float) -> None:
    """Change one value of a steps file and fix its size and sha256 in the manifest (so only replay can tell)."""
    rel = steps_path(run)
    table = pq.read_table(root / rel)
    values = table.column(column).to_numpy().copy()
    values[row] += delta
    table = table.set_column(STEPS_SCHEMA.get_field_index(column), STEPS_SCHEMA.field(column),
                             pa.array(values, type=STEPS_SCHEMA.field(column).type))
    data = parquet_bytes(table, STEPS_SCHEMA, "edited")
    (root / rel).write_bytes(data)
    m = json.loads((root / "manifest.json").read_text())
    m["runs"][run]["files"][rel].update(bytes=len(data), sha256=sha256_bytes(data))
    (root / "manifest.json").write_text(json.dumps(m, indent=1))


def _consuming_step(root: Path, column: str) -> tuple[int, int, int]:
    """(run, trial, row): a step of a trial after the first whose ``column`` the learner's state depends on.

    Not every recorded input changes the learner: b̂ matters only where no module classifies
    the situation, and z not at all on a 'badly' step (δ < k_z only shrinks the module). On a
    reflex step z always updates b_j (eq. 6.5); where growth founds a module, b̂ is its b.
    The latest such trial of the latest run is taken, so the snapshots before it exist.
    """
    for run in reversed(range(SMALL_RUNS)):
        steps = pq.read_table(root / steps_path(run), columns=["trial", "source", "n_modules"]).to_pandas()
        founds = steps["n_modules"].diff().fillna(steps["n_modules"]) > 0
        for trial in reversed(range(2, SMALL_TRIALS + 1)):
            rows = (steps["trial"] == trial) & (steps["source"] == "reflex")
            if column == "b_estimate":
                rows &= founds
            found = steps.index[rows]
            if len(found):
                return run, trial, int(found[len(found) // 2])
    raise AssertionError(f"no step of the small dataset consumes {column!r} after trial 1")


@pytest.mark.parametrize(("column", "delta"), [("reward", -0.125), ("b_estimate", 0.5)])
def test_an_edited_input_fails_validate_naming_run_and_trial(column, delta, small_copy, capsys):
    run, trial, row = _consuming_step(small_copy, column)
    assert run_cli("validate", str(small_copy)) == 0
    capsys.readouterr()
    _edit_steps(small_copy, run, column, row, delta)
    assert run_cli("validate", str(small_copy)) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"run {run}, trial {trial}" in err[0], err
    # the loader refuses that snapshot the same way, and still gives the ones before it
    with pytest.raises(DatasetError, match=f"run {run}, trial {trial}"):
        Dataset(small_copy).controller(run, trial)
    assert Dataset(small_copy).controller(run, trial - 1).n_exemplars > 0


def test_the_replay_feeds_each_trials_last_step_the_trials_final_columns(small_dataset, monkeypatch):
    fed: list[tuple[float, np.ndarray, float]] = []
    learn = Controller.learn

    def spy(self, z, x_next, b_estimate_next):
        fed.append((z, np.array(x_next), b_estimate_next))
        return learn(self, z, x_next, b_estimate_next)

    monkeypatch.setattr(Controller, "learn", spy)
    ds = Dataset(small_dataset)
    steps = pq.read_table(small_dataset / steps_path(0))
    trials = pq.read_table(small_dataset / "trials.parquet")
    trials = trials.filter(pc.equal(trials.column("run"), pa.scalar(0, pa.int16())))
    replayed_snapshots(ds.manifest, 0, steps, trials, range(1, SMALL_TRIALS + 1), where="spy")
    assert len(fed) == steps.num_rows
    x = np.column_stack([steps.column(c).to_numpy() for c in SITUATION_COLUMNS])
    ends = np.cumsum(trials.column("steps").to_numpy()) - 1
    for i, (z, x_next, b_next) in enumerate(fed):
        assert z == steps.column("reward")[i].as_py()
        if i in ends:
            k = int(np.flatnonzero(ends == i)[0])
            np.testing.assert_array_equal(x_next, [trials.column(f"final_{c}")[k].as_py() for c in SITUATION_COLUMNS])
            assert b_next == trials.column("final_b_estimate")[k].as_py()
        else:
            np.testing.assert_array_equal(x_next, x[i + 1])
            assert b_next == steps.column("b_estimate")[i + 1].as_py()


def test_a_tampered_snapshot_file_is_refused(small_files_copy):
    p = small_files_copy / snapshot_path(0, 1)
    ok = Controller.load(p)
    other = small_files_copy / snapshot_path(0, 2)
    p.write_bytes(other.read_bytes())  # a valid snapshot, but not this trial's
    with pytest.raises(DatasetError, match="run 0, trial 1: sha256 differs"):
        Dataset(small_files_copy).controller(0, 1)
    assert ok.n_exemplars <= Dataset(small_files_copy).controller(0, 2).n_exemplars


def test_controller_command_materialises_a_snapshot(small_dataset, small_files_dataset, tmp_path, capsys):
    out = tmp_path / "c.npz"
    assert run_cli("controller", str(small_dataset), "--run", "2", "--trial", str(SMALL_TRIALS), "--out", str(out)) == 0
    assert out.read_bytes() == _stored(small_files_dataset, 2, SMALL_TRIALS)
    line = capsys.readouterr().out.strip()
    assert "replayed from the recorded steps" in line and len(line.splitlines()) == 1
    assert Controller.load(out).n_modules > 0


@pytest.mark.parametrize(
    ("argv", "match"),
    [
        (["--run", "9", "--trial", "1"], "no complete run [9]"),
        (["--run", "0", "--trial", "0"], "run 0 has no trial 0"),
        (["--run", "0", "--trial", str(SMALL_TRIALS + 1)], f"run 0 has no trial {SMALL_TRIALS + 1}"),
        (["--run", "0", "--trial", "1", "--out-suffix", ".png"], "expected a .npz file name"),
        (["--run", "0", "--trial", "1", "--out-folder", "nope"], "does not exist"),
        (["--run", "x", "--trial", "1"], "invalid int value"),
    ],
)
def test_controller_command_refuses_bad_input(argv, match, small_dataset, tmp_path, capsys):
    name = "c.npz"
    folder = tmp_path
    args = list(argv)
    if "--out-suffix" in args:
        i = args.index("--out-suffix")
        name = "c" + args[i + 1]
        del args[i:i + 2]
    if "--out-folder" in args:
        i = args.index("--out-folder")
        folder = tmp_path / args[i + 1]
        del args[i:i + 2]
    code = run_cli("controller", str(small_dataset), *args, "--out", str(folder / name))
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and match in err[0], err
    assert list(tmp_path.iterdir()) == []


def test_controller_command_on_a_missing_dataset(tmp_path, capsys):
    code = run_cli("controller", str(tmp_path / "none"), "--run", "0", "--trial", "1", "--out", str(tmp_path / "c.npz"))
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "no manifest" in err[0]
    assert list(tmp_path.iterdir()) == []


def test_a_replay_mismatch_says_whether_the_learner_code_differs(small_copy, capsys):
    from teseo_bullet.experiments.manifest import LEARNER_CODE_KEY, learner_code_sha256

    m = json.loads((small_copy / "manifest.json").read_text())
    assert m["versions"][LEARNER_CODE_KEY] == learner_code_sha256()
    run, trial, row = _consuming_step(small_copy, "reward")
    _edit_steps(small_copy, run, "reward", row, -0.125)
    with pytest.raises(DatasetError, match="altered after the dataset was written"):
        Dataset(small_copy).controller(run, trial)
    m = json.loads((small_copy / "manifest.json").read_text())
    m["versions"][LEARNER_CODE_KEY] = "0" * 64
    (small_copy / "manifest.json").write_text(json.dumps(m, indent=1))
    with pytest.raises(DatasetError, match=r"another version of the learner \(code sha256 000000000000…"):
        Dataset(small_copy).controller(run, trial)
