"""The dataset's Arrow schemas, declared once; every table written is checked against them.

``datasets/README.md`` documents every column with its unit. Bump :data:`SCHEMA_VERSION`
whenever a column is added, removed or changes type.
"""

from __future__ import annotations

import pyarrow as pa

from teseo_bullet.task.situation import N_GOAL_UNITS as N_GOAL
from teseo_bullet.task.situation import N_IR, N_SONAR

SCHEMA_VERSION = 3

IR_COLUMNS = [f"ir_{k:02d}" for k in range(N_IR)]
SONAR_COLUMNS = [f"sonar_{k:02d}" for k in range(N_SONAR)]
GOAL_COLUMNS = [f"goal_{k}" for k in range(N_GOAL)]
#: the 40 situation components x(t), in the learner's order (SPEC §4)
SITUATION_COLUMNS = IR_COLUMNS + SONAR_COLUMNS + GOAL_COLUMNS
#: the situation sensed at a trial's end (after its last move), in the trials table
FINAL_SITUATION_COLUMNS = [f"final_{c}" for c in SITUATION_COLUMNS]

_f32 = pa.float32()
# Strings are plain Arrow strings (so pandas gets str, not categorical); on disk Parquet
# dictionary-encodes them (see writer.PARQUET_OPTIONS), which is what keeps them small.
_dict_str = pa.string()


def _floats(names: list[str]) -> list[pa.Field]:
    return [pa.field(n, _f32, nullable=False) for n in names]


STEPS_SCHEMA = pa.schema(
    [
        pa.field("run", pa.int16(), nullable=False),
        pa.field("trial", pa.int16(), nullable=False),
        pa.field("step", pa.int16(), nullable=False),
        pa.field("phase", _dict_str, nullable=False),
        *_floats(["t", "x", "y", "heading", "odo_x", "odo_y", "odo_heading", "goal_x", "goal_y"]),
        *_floats(SITUATION_COLUMNS),
        *_floats(["action_deg", "prototype_deg", "exploration_deg", "mu", "sigma"]),
        pa.field("source", _dict_str, nullable=False),
        pa.field("reflex", _dict_str, nullable=True),
        pa.field("module", pa.int32(), nullable=False),
        # z exactly as the learner got it (float64: it is computed in float64 from the move)
        pa.field("reward", pa.float64(), nullable=False),
        *_floats(["td_error", "b_value"]),
        pa.field("n_exemplars", pa.int32(), nullable=False),
        pa.field("n_modules", pa.int32(), nullable=False),
        pa.field("collision", pa.bool_(), nullable=False),
        pa.field("emergency", pa.bool_(), nullable=False),
        pa.field("bumpers", pa.uint32(), nullable=False),
        pa.field("min_range", _f32, nullable=False),
        pa.field("terminated", pa.bool_(), nullable=False),
        pa.field("truncated", pa.bool_(), nullable=False),
        # added after the agreed layout (so last): which learning case this step was
        pa.field("opportunity", _dict_str, nullable=False),
        # added for replaying the learner (schema 2): the rest of decide()'s inputs, bit-exact
        pa.field("reflex_action_deg", pa.float64(), nullable=False),
        pa.field("b_estimate", pa.float64(), nullable=False),
        # added in schema 3: whose pa the step used (§4.2's k_exp rule can lend another module's)
        pa.field("prototype_module", pa.int32(), nullable=False),
    ]
)

TRIALS_SCHEMA = pa.schema(
    [
        pa.field("run", pa.int16(), nullable=False),
        pa.field("trial", pa.int16(), nullable=False),
        pa.field("phase", _dict_str, nullable=False),
        pa.field("world", _dict_str, nullable=False),
        *_floats(["goal_x", "goal_y", "start_x", "start_y", "final_x", "final_y"]),
        pa.field("steps", pa.int32(), nullable=False),
        pa.field("total_reinforcement", pa.float64(), nullable=False),
        pa.field("reached", pa.bool_(), nullable=False),
        pa.field("truncated", pa.bool_(), nullable=False),
        pa.field("collisions", pa.int32(), nullable=False),
        pa.field("emergencies", pa.int32(), nullable=False),
        pa.field("path_length", pa.float64(), nullable=False),
        pa.field("min_clearance", _f32, nullable=False),
        pa.field("reflex_share", _f32, nullable=False),
        pa.field("n_exemplars", pa.int32(), nullable=False),
        pa.field("n_modules", pa.int32(), nullable=False),
        pa.field("sim_seconds", pa.float64(), nullable=False),
        # added for replaying the learner (schema 2): learn()'s next situation and b̂ at the
        # trial's last step, which no step row holds (the next trial starts from a reset)
        pa.field("final_b_estimate", pa.float64(), nullable=False),
        *_floats(FINAL_SITUATION_COLUMNS),
        # added in schema 3: the share of the network steps whose pa another module lent
        pa.field("lent_share", _f32, nullable=False),
    ]
)

PROBE_SCHEMA = pa.schema(
    [
        pa.field("goal_id", pa.int8(), nullable=False),
        *_floats(["x", "y", "goal_x", "goal_y", "goal_bearing"]),
        *_floats(SITUATION_COLUMNS),
    ]
)

#: file kind -> schema, for the writer and ``validate``
SCHEMAS: dict[str, pa.Schema] = {"steps": STEPS_SCHEMA, "trials": TRIALS_SCHEMA, "probe": PROBE_SCHEMA}


def string_columns(schema: pa.Schema) -> list[str]:
    """Names of the string columns of ``schema`` (dictionary-encoded on disk)."""
    return [f.name for f in schema if pa.types.is_string(f.type)]


def float_columns(schema: pa.Schema) -> list[str]:
    """Names of the floating-point columns of ``schema`` (candidates for byte-stream-split)."""
    return [f.name for f in schema if pa.types.is_floating(f.type)]
