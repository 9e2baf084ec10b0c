"""Recorder, schema checks, Parquet encoding and atomic writes on synthetic rows."""

from __future__ import annotations

import io
import zipfile

import numpy as np
import pyarrow.parquet as pq
import pytest

from teseo_bullet.errors import ConfigError, DatasetError
from teseo_bullet.experiments.config import experiment_config, total_trials
from teseo_bullet.experiments.recorder import Recorder
from teseo_bullet.experiments.manifest import first_difference
from teseo_bullet.experiments.rollout import trial_row_groups
from teseo_bullet.experiments.schema import SITUATION_COLUMNS, STEPS_SCHEMA, TRIALS_SCHEMA
from teseo_bullet.experiments.snapshots import normalise_zip
from teseo_bullet.experiments.writer import (
    TMP_PREFIX,
    atomic_write,
    parquet_bytes,
    remove_debris,
    sha256_bytes,
    write_row_groups,
)


def _step_row(i: int, trial: int = 1) -> dict:
    row = {f.name: 0 for f in STEPS_SCHEMA if f.name not in SITUATION_COLUMNS}
    row.update(run=3, trial=trial, step=i, phase="learn", source="reflex" if i % 2 else "network",
               reflex="move_to_goal" if i % 2 else None, t=0.5 * i, x=0.1 * i, reward=-0.25 * i,
               collision=bool(i % 3 == 0), emergency=False, terminated=False, truncated=False,
               bumpers=(1 << 19) | i, module=-1 if i % 2 else 4,
               opportunity="unexperienced" if i % 2 else "within")
    row["situation"] = np.linspace(0, 1, 40) * (i + 1) / 10
    return row


def test_recorder_grows_and_keeps_values():
    rec = Recorder(STEPS_SCHEMA, capacity=2, blocks={"situation": SITUATION_COLUMNS})
    for i in range(7):
        rec.append(_step_row(i))
    t = rec.table()
    assert t.schema.equals(STEPS_SCHEMA)
    assert t.num_rows == 7
    assert t.column("step").to_pylist() == list(range(7))
    assert t.column("reflex").to_pylist() == [None, "move_to_goal"] * 3 + [None]
    assert t.column("bumpers").to_pylist()[5] == (1 << 19) | 5
    # the 40-vector lands in ir_00 .. goal_7, float32
    np.testing.assert_array_equal(t.column("goal_7").to_numpy(), np.float32([(i + 1) / 10 for i in range(7)]))
    assert t.column("sonar_00").to_numpy()[6] == np.float32(16 / 39 * 0.7)


def test_recorder_rejects_missing_and_unknown_columns():
    rec = Recorder(STEPS_SCHEMA, blocks={"situation": SITUATION_COLUMNS})
    row = _step_row(0)
    del row["td_error"]
    with pytest.raises(DatasetError, match="td_error"):
        rec.append(row)
    row = _step_row(0)
    row["situation"] = np.zeros(39)
    with pytest.raises(DatasetError, match="situation"):
        rec.append(row)


def test_parquet_bytes_are_deterministic_and_checked():
    rec = Recorder(STEPS_SCHEMA, blocks={"situation": SITUATION_COLUMNS})
    for i in range(30):
        rec.append(_step_row(i, trial=1 + i // 10))
    t = rec.table()
    groups = [t.slice(0, 10), t.slice(10, 10), t.slice(20, 10)]
    a = write_row_groups(groups, STEPS_SCHEMA, "steps")
    b = write_row_groups([g for g in groups], STEPS_SCHEMA, "steps")
    assert a == b
    f = pq.ParquetFile(io.BytesIO(a))
    assert f.metadata.num_row_groups == 3
    back = pq.read_table(io.BytesIO(a))
    assert back.equals(t)
    # only the row group of trial 2 survives a trial filter
    assert pq.read_table(io.BytesIO(a), filters=[("trial", "=", 2)]).column("step").to_pylist() == list(range(10, 20))
    with pytest.raises(DatasetError, match="schema"):
        parquet_bytes(t.drop_columns(["td_error"]), STEPS_SCHEMA, "steps")
    with pytest.raises(DatasetError, match="schema"):
        parquet_bytes(t, TRIALS_SCHEMA, "trials")


def test_atomic_write_and_debris(tmp_path):
    entry = atomic_write(tmp_path / "a" / "f.bin", b"hello", rows=None)
    assert (tmp_path / "a" / "f.bin").read_bytes() == b"hello"
    assert entry.sha256 == sha256_bytes(b"hello") == "2cf24dba5fb0a30e26e83b2ac5b9e29e1b161e5c1fa7425e73043362938b9824"
    assert entry.bytes == 5
    (tmp_path / "a" / f"{TMP_PREFIX}g.bin.123").write_bytes(b"x")
    assert remove_debris(tmp_path) == 1
    assert sorted(p.name for p in (tmp_path / "a").iterdir()) == ["f.bin"]


def test_normalise_zip_removes_timestamps():
    def make(ts):
        buf = io.BytesIO()
        with zipfile.ZipFile(buf, "w") as z:
            z.writestr(zipfile.ZipInfo("a.npy", date_time=ts), b"abc")
        return buf.getvalue()

    a, b = make((2020, 1, 1, 0, 0, 0)), make((2024, 5, 6, 7, 8, 10))
    assert a != b
    assert normalise_zip(a) == normalise_zip(b)
    assert zipfile.ZipFile(io.BytesIO(normalise_zip(a))).read("a.npy") == b"abc"


def test_experiment_configs():
    assert total_trials(experiment_config("paper")) == 15
    obstacle = experiment_config("obstacle", trials=4, world="office")
    assert [(p.name, p.trials, p.world) for p in obstacle.phases] == [
        ("learn", 4, "office"), ("obstacle", 3, "office-box"), ("after", 2, "office")]
    assert [p.name for p in experiment_config("goal-change").phases] == ["learn", "goal2", "goal1"]
    with pytest.raises(ConfigError, match="did you mean 'goal-change'"):
        experiment_config("goal_change")
    with pytest.raises(ConfigError, match="--runs"):
        experiment_config("paper", runs=0)
    with pytest.raises(ConfigError, match="--trials"):
        experiment_config("paper", trials=-1)


def testfirst_difference():
    assert first_difference({"a": {"b": [1, 2]}}, {"a": {"b": [1, 2]}}) is None
    assert first_difference({"a": {"b": [1, 2]}}, {"a": {"b": [1, 3]}}) == "a.b.1"
    assert first_difference({"a": 1}, {"a": 1, "c": 2}) == "c"


def test_trial_row_groups_hold_whole_trials():
    # trials start at rows 0, 10, 30, 35 of 50; groups of at most 30 rows
    assert trial_row_groups([0, 10, 30, 35], 50, 30) == [(0, 30), (30, 50)]
    assert trial_row_groups([0, 10, 30, 35], 50, 100) == [(0, 50)]
    # a trial longer than the limit is a group of its own
    assert trial_row_groups([0, 40, 45], 50, 30) == [(0, 40), (40, 50)]


def test_the_learner_code_hash_covers_what_the_learner_imports(tmp_path):
    import shutil
    from pathlib import Path

    import teseo_bullet
    from teseo_bullet.experiments.manifest import learner_code_files, learner_code_sha256

    root = tmp_path / "teseo_bullet"
    shutil.copytree(Path(teseo_bullet.__file__).parent, root,
                    ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
    files = learner_code_files(root)
    # the controller's lane test and its decoding of the 40-vector run in every replay
    assert {"learner/controller.py", "task/reflexes.py", "task/situation.py", "errors.py"} <= set(files)
    assert "sim/simulation.py" not in files and "__init__.py" not in files
    before = learner_code_sha256(root)
    assert learner_code_sha256(root) == before
    with open(root / "sim" / "simulation.py", "a", encoding="utf-8") as f:
        f.write("\n# not the learner's\n")
    assert learner_code_sha256(root) == before
    with open(root / "task" / "situation.py", "a", encoding="utf-8") as f:
        f.write("\n# the learner's\n")
    assert learner_code_sha256(root) != before
