"""The learner: Millán & Torras's modular, growing actor-critic (SPEC §7), in pure numpy.

Imports neither pybullet nor gymnasium, so snapshots load and maps are drawn without the
simulator.
"""

from __future__ import annotations

from teseo_bullet.learner.config import LEARNER_PRESETS, LearnerConfig, learner_preset
from teseo_bullet.learner.controller import Controller, wrap_deg
from teseo_bullet.learner.records import Decision, DecisionKind, Greedy, Learning, Opportunity

__all__ = ["LEARNER_PRESETS", "Controller", "Decision", "DecisionKind", "Greedy", "Learning", "LearnerConfig",
           "Opportunity", "learner_preset", "wrap_deg"]
