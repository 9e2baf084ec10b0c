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


def test_the_veto_refuses_an_environment_that_codes_the_ranges_otherwise():
    import dataclasses as dc

    import pytest

    from teseo_bullet.envs.office import OfficeEnvConfig
    from teseo_bullet.errors import ConfigError
    from teseo_bullet.experiments.config import TeseoConfig, experiment_config
    from teseo_bullet.learner import LearnerConfig

    exp = experiment_config("paper", runs=1, trials=1, seed=0)
    other = dc.replace(OfficeEnvConfig(), ir_reading="intensity")
    with pytest.raises(ConfigError, match="veto_blocked decodes the 40-vector's ranges with the default ir_reading"):
        TeseoConfig(experiment=exp, env=other, learner=LearnerConfig(veto_blocked=True))
    TeseoConfig(experiment=exp, env=other, learner=LearnerConfig())                       # veto off: any coding
    TeseoConfig(experiment=exp, env=dc.replace(OfficeEnvConfig(), goal_decay_m=6.0),     # the goal units: no matter
                learner=LearnerConfig(veto_blocked=True))
