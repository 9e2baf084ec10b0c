"""The committed sample dataset stays valid and readable by the loader and the report code."""

from __future__ import annotations

from pathlib import Path

from teseo_bullet.experiments.dataset import Dataset
from teseo_bullet.experiments.validate import validate_dataset

SAMPLE = Path(__file__).resolve().parents[2] / "datasets" / "sample"


def test_the_sample_validates_and_loads():
    # Regenerate with the command in datasets/README.md when the layout changes.
    validate_dataset(SAMPLE)
    ds = Dataset(SAMPLE)
    trials = ds.trials()
    assert sorted(ds.runs) == [0, 1] and len(trials) == 6
    steps = ds.steps(runs=[1], trials=[2])
    assert len(steps) == int(trials.query("run == 1 and trial == 2").steps.iloc[0])
    assert ds.controller(run=0, trial=3).n_exemplars == int(trials.query("run == 0 and trial == 3").n_exemplars.iloc[0])
