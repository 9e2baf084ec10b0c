"""The seams between the driver, the backends and the per-run rollout."""

from __future__ import annotations

import dataclasses
import subprocess
import sys

from teseo_bullet.experiments.backends import Task, TaskKind
from teseo_bullet.experiments.rollout import StepRecord
from teseo_bullet.experiments.schema import SITUATION_COLUMNS, STEPS_SCHEMA


def test_a_step_record_holds_exactly_the_steps_tables_columns_in_order():
    names = []
    for f in dataclasses.fields(StepRecord):
        names += SITUATION_COLUMNS if f.name == "situation" else [f.name]
    assert names == STEPS_SCHEMA.names


def test_tasks_are_typed():
    assert Task(TaskKind.RUN, 3).run == 3 and Task(TaskKind.PROBE).kind == "probe"


def test_the_rollout_imports_neither_the_driver_nor_the_backends():
    code = ("import sys, teseo_bullet.experiments.rollout, teseo_bullet.experiments.backends; "
            "print(sorted(m for m in sys.modules if m in ('teseo_bullet.experiments.runner', "
            "'teseo_bullet.experiments.backends', 'teseo_bullet.experiments.rollout')))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "['teseo_bullet.experiments.backends', 'teseo_bullet.experiments.rollout']"
