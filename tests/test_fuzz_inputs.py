"""Bad input, everywhere: generated malformed world files and command lines.

Every case runs the real command line in this process (``teseo_bullet.cli.main``) inside a
folder holding a valid world, a dataset and a few traps, and must

- exit with status 2,
- print exactly one non-empty line on stderr, ``teseo-bullet ...: error: ...``, naming what
  is wrong (the case says which words the line must hold), and no traceback,
- print nothing on stdout,
- leave every file and folder as it was (names, kinds, sizes and modification times).

The world-file cases are mutations of one valid file: every number the file holds replaced
by values it must refuse (nan, inf, 400-digit integers, 1e308, out-of-range, wrong types),
plus structural mistakes. Which command reads each mutated file is drawn from a seeded
Generator, so the suite is the same on every run. The checks fire before any work, so no
case starts a simulation.
"""

from __future__ import annotations

import os
import shutil
import stat
from pathlib import Path

import numpy as np
import pytest

from teseo_bullet.cli import main as cli_main
from teseo_bullet.errors import ConfigError, WorldError

ROOT = Path(__file__).resolve().parents[1]

# A valid world: every number is a {field} the mutations replace.
TEMPLATE = """\
name = "fuzz"
description = "a room with a crate and a pillar"
bounds = [{b0}, {b1}, {b2}, {b3}]
goal_radius = {goal_radius}

[start]
x = {start_x}
y = {start_y}
heading_deg = {heading}

[goal]
x = {goal_x}
y = {goal_y}

[regions]
office = [0.0, 0.0, 8.0, 6.0]
probe = [{p0}, 0.0, 8.0, 6.0]

[[obstacle]]
name = "crate"
kind = "box"
center = [{cx}, {cy}]
size = [{sx}, {sy}]
yaw_deg = {yaw}
height = {height}

[[obstacle]]
name = "pillar"
kind = "furniture"
shape = "cylinder"
center = [6.0, 1.5]
diameter = {diameter}
"""
GOOD = {"b0": "0.0", "b1": "0.0", "b2": "8.0", "b3": "6.0", "goal_radius": "0.25", "start_x": "1.0",
        "start_y": "1.0", "heading": "45.0", "goal_x": "7.0", "goal_y": "5.0", "p0": "0.0", "cx": "4.0",
        "cy": "3.0", "sx": "1.0", "sy": "0.5", "yaw": "30.0", "height": "0.8", "diameter": "0.4"}
GOOD_TEXT = TEMPLATE.format(**GOOD)

HUGE = "9" * 400
NOT_NUMBERS = ["true", '"1.0"', "[1.0]", "{ a = 1 }"]
NOT_FINITE = ["nan", "inf", "-inf", "1e400"]
# field -> (the key the message must name, values the loader must refuse)
FIELDS = {
    "b0": ("bounds", NOT_FINITE + NOT_NUMBERS + [HUGE, "-" + HUGE, "-1e308", "-20000.0", "9.0"]),
    "b2": ("bounds", NOT_FINITE + [HUGE, "1e308", "20000.0", "-1.0"]),
    "b3": ("bounds", ["nan", "inf", "-" + HUGE, "1e308", "0.0", "true"]),
    "start_x": ("start", NOT_FINITE + NOT_NUMBERS + [HUGE, "-" + HUGE, "1e308", "-1e308", "20000.0", "12.0"]),
    "start_y": ("start", NOT_FINITE + [HUGE, "1e308", "-20000.0", "-0.5"]),
    "heading": ("start.heading_deg", NOT_FINITE + NOT_NUMBERS + [HUGE, "1e308", "1e5", "-3601.0"]),
    "goal_x": ("goal", NOT_FINITE + NOT_NUMBERS + [HUGE, "-" + HUGE, "1e308", "20000.0", "9.0", "-3.0"]),
    "goal_y": ("goal", ["nan", "-inf", HUGE, "-1e308", "6.5"]),
    "goal_radius": ("goal_radius", NOT_FINITE + NOT_NUMBERS + ["0", "-0.25", "1e-9", "1e300", HUGE]),
    "p0": ("regions.probe", ["nan", "inf", HUGE, "-1e308", "-1.0", "9.0", "false"]),
    "cx": ('obstacle[0] "crate".center', NOT_FINITE + NOT_NUMBERS + [HUGE, "-" + HUGE, "1e308", "20000.0"]),
    "cy": ('obstacle[0] "crate"', ["nan", "-inf", "1e308", "5.9"]),
    "sx": ('obstacle[0] "crate".size', NOT_FINITE + NOT_NUMBERS + ["0", "-1.0", "1e-9", "1e300", HUGE]),
    "sy": ('obstacle[0] "crate".size', ["nan", "0.0", "-0.5", "1e-7", HUGE, '"wide"']),
    "yaw": ('obstacle[0] "crate".yaw_deg', NOT_FINITE + NOT_NUMBERS + [HUGE, "1e308", "-1e5", "3600.5"]),
    "height": ('obstacle[0] "crate".height', NOT_FINITE + NOT_NUMBERS + ["0", "-0.8", "1e-6", "1000.0", HUGE]),
    "diameter": ('obstacle[1] "pillar".diameter', NOT_FINITE + ["0", "-0.4", "1e-5", "1e300", HUGE, '"big"']),
}

# Whole-file mistakes: (id, text or bytes, words the message must hold)
STRUCTURAL = [
    ("unknown key", GOOD_TEXT.replace("[goal]", "[gaol]"), ["gaol: unknown key", "did you mean 'goal'"]),
    ("unknown obstacle key", GOOD_TEXT.replace('kind = "box"', 'kind = "box"\ncolour = "red"'), ["colour"]),
    ("missing bounds", GOOD_TEXT.replace("bounds = [0.0, 0.0, 8.0, 6.0]\n", ""), ["bounds: missing"]),
    ("missing start.x", GOOD_TEXT.replace("x = 1.0\n", "", 1), ["start: missing key 'x'"]),
    ("duplicate name", GOOD_TEXT.replace('name = "pillar"', 'name = "crate"'), ["duplicate name 'crate'"]),
    ("newline in a name", GOOD_TEXT.replace('name = "pillar"', 'name = "pil\\nlar"'), ["obstacle[1].name", "control"]),
    ("tab in the world name", GOOD_TEXT.replace('name = "fuzz"', 'name = "fu\\tzz"'), ["name:", "control"]),
    ("newline in a region name", GOOD_TEXT.replace("office = [", '"off\\nice" = ['), ["regions.", "control"]),
    ("a name of 500 characters", GOOD_TEXT.replace('name = "pillar"', f'name = "{"p" * 500}"'),
     ["obstacle[1].name", "at most 200 characters"]),
    ("5000-digit integer", GOOD_TEXT.replace("x = 1.0", "x = " + "9" * 5000, 1), ["out of range", "4300 digits"]),
    ("arrays nested 100,000 deep", "bounds = " + "[" * 100_000 + "]" * 100_000 + "\n", ["nested too deeply"]),
    ("not UTF-8", b'name = "\xff\xfe"\n', ["not UTF-8"]),
    ("empty file", "", ["bounds: missing"]),
    ("TOML syntax error", GOOD_TEXT.replace("[regions]", "[regions"), ["TOML syntax error"]),
    ("unknown extends", 'extends = "offfice"\n' + GOOD_TEXT, ["extends: unknown world 'offfice'", "did you mean"]),
    ("extends itself", 'extends = "bad.toml"\n' + GOOD_TEXT, ["cycle of extends"]),
    ("remove a missing obstacle", 'extends = "office"\nremove = ["sofa"]\n', ["remove: no obstacle 'sofa'"]),
    ("remove not a list", 'extends = "office"\nremove = "table"\n', ["remove: expected a list"]),
    ("obstacle not an array", "obstacle = 3\n" + GOOD_TEXT.split("[[obstacle]]")[0], ["obstacle: expected an array"]),
    ("regions not a table", GOOD_TEXT.replace("[regions]\n", "regions = 3\n[regions2]\n"), ["regions"]),
    ("unknown kind", GOOD_TEXT.replace('kind = "box"', 'kind = "boxx"'), [".kind: expected one of", "did you mean 'box'"]),
    ("unknown shape", GOOD_TEXT.replace('shape = "cylinder"', 'shape = "sphere"'), [".shape: expected one of"]),
    ("size on a cylinder", GOOD_TEXT.replace("diameter = 0.4", "size = [0.4, 0.4]"), ['.size: only for shape = "box"']),
    ("three sizes", GOOD_TEXT.replace("size = [1.0, 0.5]", "size = [1.0, 0.5, 0.2]"), [".size: expected two"]),
    ("obstacle outside the bounds", GOOD_TEXT.replace("center = [6.0, 1.5]", "center = [7.9, 1.5]"),
     ["footprint", "outside the bounds"]),
    ("start inside the crate", GOOD_TEXT.replace("x = 1.0\ny = 1.0", "x = 4.0\ny = 3.0"), ["start:", "inside obstacle 'crate'"]),
    ("goal beside the pillar", GOOD_TEXT.replace("x = 7.0\ny = 5.0", "x = 6.3\ny = 1.5"), ["goal:", "m from obstacle 'pillar'"]),
    ("region outside the bounds", GOOD_TEXT.replace("office = [0.0, 0.0, 8.0, 6.0]", "office = [0.0, 0.0, 9.0, 6.0]"),
     ["regions.office", "outside the bounds"]),
    ("region the wrong way round", GOOD_TEXT.replace("office = [0.0, 0.0, 8.0, 6.0]", "office = [8.0, 0.0, 0.0, 6.0]"),
     ["regions.office: expected [xmin, ymin, xmax, ymax]"]),
]

WORLD_COMMANDS = [
    ["world"],
    ["run", "--out", "new_ds", "--world"],
    ["trial", "--plot", "t.png", "--world"],
    ["snapshot", "--out", "s.png", "--world"],
    ["bench", "sim", "--world"],
]


def _world_cases() -> list:
    rng = np.random.default_rng(18)  # which command reads each file: deterministic
    cases = []
    for field, (key, values) in FIELDS.items():
        for value in values:
            text = TEMPLATE.format(**{**GOOD, field: value})
            short = value if len(value) < 12 else f"{value[:4]}..({len(value)})"
            cases.append(pytest.param(text, WORLD_COMMANDS[rng.integers(len(WORLD_COMMANDS))], ["bad.toml", key],
                                      id=f"{field}={short}"))
    for name, text, words in STRUCTURAL:
        cases.append(pytest.param(text, WORLD_COMMANDS[rng.integers(len(WORLD_COMMANDS))], ["bad.toml", *words],
                                  id=name))
    return cases


# Command lines: (argv, words the message must hold). Paths are relative to the arena
# (see the fixture): good.toml, noprobe.toml, nooffice.toml, huge.toml, a_file.txt, a folder
# `dir.png`, an empty folder `empty`, a folder `notes` holding a file, and the sample dataset `ds`.
COMMAND_LINES = [
    # the top level and argparse
    ([], ["the following arguments are required"]),
    (["nosuchcommand"], ["invalid choice"]),
    (["world", "--bogus"], ["unrecognized arguments"]),
    (["world", "--cell", "abc"], ["--cell", "invalid float"]),
    (["trial", "--seed", "1.5"], ["--seed", "invalid int"]),
    # world
    (["world", "--cell", "1e-4"], ["--cell", "from 0.001 to 20"]),
    (["world", "--cell", "0"], ["--cell"]),
    (["world", "--cell", "-1"], ["--cell"]),
    (["world", "--cell", "nan"], ["--cell"]),
    (["world", "--cell", "inf"], ["--cell"]),
    (["world", "--cell", "100"], ["--cell"]),
    (["world", "huge.toml"], ["--cell 0.05", "huge.toml", "use a cell of at least"]),
    (["world", "huge.toml", "--cell", "0.5"], ["--cell 0.5", "at most 4,000,000"]),
    (["world", "--robot-radius", "-1"], ["--robot-radius"]),
    (["world", "--robot-radius", "nan"], ["--robot-radius"]),
    (["world", "--robot-radius", "1e9"], ["--robot-radius"]),
    (["world", "--map", "missing/m.png"], ["--map", "does not exist"]),
    (["world", "--map", "a_file.txt/m.png"], ["--map", "is not a folder"]),
    (["world", "--map", "m.txt"], ["--map", ".png"]),
    (["world", "--map", "dir.png"], ["--map", "is a folder"]),
    (["world", "--glb", "w.png"], ["--glb", ".glb"]),
    (["world", "--toml", "w.json"], ["--toml", ".toml"]),
    (["world", "--toml", "missing/w.toml"], ["--toml", "does not exist"]),
    (["world", "nosuchworld"], ["no such built-in world"]),
    (["world", "gen:abc"], ["gen:abc", "expected gen:N"]),
    (["world", "gen:-1"], ["gen:-1", "expected gen:N"]),
    (["world", "generate"], ["--seed N is required"]),
    (["world", "generate", "--seed", "-1"], ["--seed N is required"]),
    (["world", "generate", "--seed", "1", "--out", "missing/w.toml"], ["does not exist"]),
    (["world", "generate", "--seed", "1", "--out", "good.toml"], ["good.toml: already exists"]),
    (["world", "office", "--seed", "3"], ["--seed, --out and --count belong to"]),
    (["run", "--world", "gen:x", "--out", "new_ds"], ["expected gen:N"]),
    (["world", "missing.toml"], ["missing.toml: no such world file"]),
    (["world", "dir.toml"], ["dir.toml: no such world file"]),
    (["world", "two\nlines.toml"], ["two lines.toml: no such world file"]),  # one line, whatever the name
    (["run", "--world", "two\nlines.toml", "--out", "new_ds"], ["lines.toml: no such world file"]),
    # trial
    (["trial", "--seed", "-1"], ["--seed", "from 0"]),
    (["trial", "--seed", HUGE], ["--seed"]),
    (["trial", "--max-steps", "0"], ["--max-steps"]),
    (["trial", "--max-steps", "1000000000"], ["--max-steps", "100,000"]),
    (["trial", "--plot", "missing/t.png"], ["--plot", "does not exist"]),
    (["trial", "--plot", "a_file.txt/t.png"], ["--plot", "is not a folder"]),
    (["trial", "--plot", "t.jpeg"], ["--plot", ".png"]),
    (["trial", "--plot", "dir.png"], ["--plot", "is a folder"]),
    (["trial", "--world", "nooffice.toml", "--random-start"], ["nooffice.toml", "no region 'office'"]),
    (["trial", "--world", "nosuch.toml"], ["nosuch.toml: no such world file"]),
    (["trial", "--env-set", "reflexes.track_range_m=-1"], ["--env-set reflexes.track_range_m=-1", "must be a finite number >= 0"]),
    (["trial", "--env-set", "ir_reading=log"], ["ir_reading must be one of linear, intensity"]),
    (["route-probe", "--env-set", "ir_falloff_m=0"], ["--env-set ir_falloff_m=0", "ir_falloff_m must be a finite number > 0"]),
    # snapshot
    (["snapshot", "--size", "0x0"], ["--size"]),
    (["snapshot", "--size", "10000x10"], ["--size"]),
    (["snapshot", "--size", "big"], ["--size"]),
    (["snapshot", "--out", "s.jpg"], ["--out", ".png"]),
    (["snapshot", "--out", "missing/s.png"], ["--out", "does not exist"]),
    (["snapshot", "--out", "dir.png"], ["--out", "is a folder"]),
    (["snapshot", "--pose", "1,2"], ["--pose"]),
    (["snapshot", "--pose", "nan,1,0"], ["--pose"]),
    (["snapshot", "--pose", "1e9,1,0"], ["--pose", "outside the bounds"]),
    (["snapshot", "--world", "good.toml", "--pose", "4,3,0"], ["--pose", "inside obstacle 'crate'"]),
    (["snapshot", "--view", "side"], ["--view", "invalid choice"]),
    # bench
    (["bench", "sim", "--steps", "5"], ["--steps"]),
    (["bench", "sim", "--steps", "1000000000000"], ["--steps"]),
    (["bench", "sim", "--seed", "-1"], ["--seed"]),
    (["bench", "learner", "--sizes", "0"], ["--sizes"]),
    (["bench", "learner", "--sizes", "100", "1000000000"], ["--sizes"]),
    (["bench", "learner", "--steps", "0"], ["--steps"]),
    (["bench", "learner", "--repeats", "0"], ["--repeats"]),
    (["bench", "learner", "--seed", "-5"], ["--seed"]),
    (["bench", "nothing"], ["invalid choice"]),
    (["bench", "reflexes", "--workers", "0"], ["--workers"]),
    (["bench", "reflexes", "--worlds", "0"], ["--worlds"]),
    (["bench", "reflexes", "--noise-seeds", "0"], ["--noise-seeds"]),
    (["bench", "reflexes", "--csv", "missing/r.csv"], ["--csv"]),
    (["bench", "reflexes", "--csv", "a_file.txt"], ["--csv", "exists"]),
    (["bench", "reflexes", "--world", "bad\nname.toml"], ["bad name.toml: no such world file"]),
    (["bench", "learning", "--seeds", "0,x"], ["--seeds", "integers separated by commas"]),
    (["bench", "learning", "--seeds", "-1"], ["--seeds"]),
    (["bench", "learning", "--runs", "0"], ["--runs"]),
    (["bench", "learning", "--world-runs", "0"], ["--world-runs"]),
    (["bench", "learning", "--generated", "-1"], ["--generated"]),
    (["bench", "learning", "--world", "nosuchworld"], ["no such built-in world"]),
    (["bench", "learning", "--csv", "a_file.txt"], ["--csv", "exists"]),
    (["bench", "learning", "--learner-set", "k_z=0.5"], ["--learner-set k_z=0.5", "k_z must be a negative"]),
    # the learner and env overrides (run refuses them before creating the dataset folder)
    (["run", "--learner-set", "kz=-1", "--out", "new_ds"], ["--learner-set kz=-1", "no field 'kz'", "did you mean 'k_z'"]),
    (["run", "--learner-set", "k_z", "--out", "new_ds"], ["--learner-set", "expected KEY=VALUE"]),
    (["run", "--learner-set", "=3", "--out", "new_ds"], ["--learner-set", "expected KEY=VALUE"]),
    (["run", "--learner-set", "growth_overlap=cube", "--out", "new_ds"], ["growth_overlap must be one of"]),
    (["run", "--learner-set", "k_exp=true", "--out", "new_ds"], ["k_exp must be a positive integer"]),
    (["run", "--learner-set", "k_d.x=1", "--out", "new_ds"], ["LearnerConfig.k_d has no fields to set"]),
    (["run", "--env-set", "reinforcement=1", "--out", "new_ds"], ["reinforcement is a group"]),
    (["run", "--env-set", "reinforcement.step_cost=-1", "--out", "new_ds"], ["step_cost must be a finite number >= 0"]),
    (["run", "--env-set", "reinforcement.clearance_m=0.1", "--out", "new_ds"], ["clearance_m (0.1) must exceed"]),
    (["run", "--env-set", "sim.sensing.ir_max_range=x", "--out", "new_ds"], ["ir_max_range"]),
    (["run", "--env-set", "nosuch.field=1", "--out", "new_ds"], ["OfficeEnvConfig has no field 'nosuch'"]),
    # run
    (["run", "papr"], ["did you mean 'paper'"]),
    (["run", "--seed", "-1", "--out", "new_ds"], ["--seed"]),
    (["run", "--seed", str(2**64), "--out", "new_ds"], ["--seed"]),
    (["run", "--runs", "0", "--out", "new_ds"], ["--runs"]),
    (["run", "--runs", "1000", "--out", "new_ds"], ["--runs"]),
    (["run", "--trials", "100", "--out", "new_ds"], ["--trials"]),
    (["run", "goal-change", "--trials", "95", "--out", "new_ds"], ["at most 99 trials"]),
    (["run", "--max-steps", "0", "--out", "new_ds"], ["--max-steps"]),
    (["run", "--max-steps", "1000000000", "--out", "new_ds"], ["--max-steps"]),
    (["run", "--workers", "0", "--out", "new_ds"], ["--workers"]),
    (["run", "--workers", "100000", "--out", "new_ds"], ["--workers"]),
    (["run", "--out", "a_file.txt/sub"], ["--out", "a_file.txt", "is a file"]),
    (["run", "--out", "a_file.txt"], ["--out", "not a folder"]),
    (["run", "--resume", "--out", "missing"], ["--resume", "nothing to resume", "does not exist"]),
    (["run", "--resume", "--out", "empty"], ["--resume", "nothing to resume"]),
    (["run", "--resume", "--out", "notes"], ["--resume", "nothing to resume"]),
    (["run", "--out", "ds"], ["--out", "--resume", "--overwrite"]),
    (["run", "--overwrite", "--out", "notes"], ["--out", "not a dataset"]),
    (["run", "obstacle", "--resume", "--out", "ds"], ["--resume", "experiment"]),
    (["run", "--world", "noprobe.toml", "--out", "new_ds"], ["noprobe.toml", "regions.probe", "missing"]),
    (["run", "--world", "bigprobe.toml", "--out", "new_ds"], ["bigprobe.toml", "regions.probe", "probe locations"]),
    (["run", "--world", "nosuch.toml", "--out", "new_ds"], ["nosuch.toml: no such world file"]),
    (["run", "--world", "offfice", "--out", "new_ds"], ["did you mean"]),
    (["run", "--backend", "slurm", "--out", "new_ds"], ["--backend"]),
    (["run", "--ray-address", "x:1", "--out", "new_ds"], ["--ray-address needs --backend ray"]),
    (["run", "--snapshots", "none", "--out", "new_ds"], ["--snapshots"]),
    (["run", "--learner", "tuned", "--out", "new_ds"], ["--learner", "unknown learner preset"]),
    (["run", "--resume", "--overwrite"], ["not allowed with"]),
    (["run"], ["--out datasets/paper", "--resume"]),  # the default folder holds a dataset here
    # race (every check fires before the extra is imported or a file is made)
    (["race", "--algo", "dqn"], ["--algo", "expected one of ppo, sac", "'dqn'"]),
    (["race", "--env-steps", "0"], ["--env-steps", "from 1"]),
    (["race", "--env-steps", "x"], ["--env-steps", "invalid int value"]),
    (["race", "--env-steps", "1000000000000"], ["--env-steps", "100,000,000"]),
    (["race", "--seeds", "0"], ["--seeds", "from 1 to 100"]),
    (["race", "--eval-every", "0"], ["--eval-every"]),
    (["race", "--env-steps", "100", "--eval-every", "1000"], ["--eval-every", "from 1 to 100,"]),
    (["race", "--teseo-trials", "100"], ["--teseo-trials", "1 to 99"]),
    (["race", "--max-steps", "0"], ["--max-steps"]),
    (["race", "--workers", "0"], ["--workers"]),
    (["race", "--world", "nosuch.toml"], ["nosuch.toml: no such world file"]),
    (["race", "--world", "offfice"], ["did you mean 'office'"]),
    (["race", "--out", "a_file.txt"], ["--out", "not a folder"]),
    (["race", "--out", "a_file.txt/sub"], ["--out", "is a file"]),
    (["race", "--out", "ds"], ["--out ds", "--resume", "--overwrite"]),
    (["race", "--resume", "--out", "missing"], ["--resume", "nothing to resume", "does not exist"]),
    (["race", "--resume", "--out", "ds"], ["--resume ds", "not a race"]),
    (["race", "--overwrite", "--out", "ds"], ["--overwrite ds", "not a race"]),
    (["race", "--overwrite", "--out", "notes"], ["--out notes", "not a dataset"]),
    (["race", "--resume", "--overwrite"], ["not allowed with"]),
    # validate, controller, report: dataset folders
    (["validate", "missing"], ["missing", "no such dataset folder"]),
    (["validate", "a_file.txt"], ["a_file.txt", "not a folder"]),
    (["validate", "empty"], ["empty", "manifest"]),
    (["validate", "notes"], ["notes", "manifest"]),
    (["controller", "ds", "--run", "5", "--trial", "1", "--out", "c.npz"], ["no complete run"]),
    (["controller", "ds", "--run", "-1", "--trial", "1", "--out", "c.npz"], ["--run"]),
    (["controller", "ds", "--run", "0", "--trial", "0", "--out", "c.npz"], ["--trial"]),
    (["controller", "ds", "--run", "0", "--trial", "99", "--out", "c.npz"], ["--trial"]),
    (["controller", "ds", "--run", "0", "--trial", "1", "--out", "c.txt"], ["--out", ".npz"]),
    (["controller", "ds", "--run", "0", "--trial", "1", "--out", "missing/c.npz"], ["--out", "does not exist"]),
    (["controller", "ds", "--run", "0", "--trial", "1", "--out", "dir.npz"], ["--out", "is a folder"]),
    (["controller", "missing", "--run", "0", "--trial", "1", "--out", "c.npz"], ["missing"]),
    (["controller", "ds", "--trial", "1", "--out", "c.npz"], ["--run", "required"]),
    (["report", "missing"], ["missing", "no such dataset folder"]),
    (["report", "a_file.txt"], ["a_file.txt", "not a folder"]),
    (["report", "empty"], ["empty", "manifest"]),
    (["report", "ds", "--run", "7"], ["--run", "no complete run 7"]),
    (["report", "ds", "--dpi", "0"], ["--dpi"]),
    (["report", "ds", "--dpi", "100000"], ["--dpi"]),
    (["report", "ds", "--robot-radius", "nan"], ["--robot-radius"]),
    (["report", "ds", "--robot-radius", "-1"], ["--robot-radius"]),
    (["report", "ds", "--out", "a_file.txt"], ["--out", "not a folder"]),
    (["report", "ds", "--out", "a_file.txt/sub"], ["--out", "is a file"]),
    # export
    (["export", "missing", "--to", "minari", "--out", "mx"], ["missing", "no such dataset folder"]),
    (["export", "empty", "--to", "minari", "--out", "mx"], ["empty", "manifest"]),
    (["export", "ds", "--to", "csv", "--out", "mx"], ["--to", "invalid choice"]),
    (["export", "ds", "--out", "mx"], ["--to", "required"]),
    (["export", "ds", "--to", "minari", "--name", "a b", "--out", "mx"], ["--name", "'a b'"]),
    (["export", "ds", "--to", "minari", "--name", "x/", "--out", "mx"], ["--name"]),
    (["export", "ds", "--to", "minari", "--out", "a_file.txt"], ["--out", "not a folder"]),
    (["export", "ds", "--to", "minari", "--out", "a_file.txt/sub"], ["--out", "is a file"]),
    # video
    (["video", "missing", "--run", "0", "--trial", "1", "--out", "v.gif"], ["missing", "no such dataset folder"]),
    (["video", "ds", "--run", "5", "--trial", "1", "--out", "v.gif"], ["--run 5", "no complete run 5"]),
    (["video", "ds", "--run", "0", "--trial", "9", "--out", "v.gif"], ["--trial 9", "trials 1..3"]),
    (["video", "ds", "--run", "0", "--trial", "0", "--out", "v.gif"], ["--trial"]),
    (["video", "ds", "--run", "-1", "--trial", "1", "--out", "v.gif"], ["--run"]),
    (["video", "ds", "--trial", "1"], ["--run", "required"]),
    (["video", "ds", "--run", "0", "--trial", "1", "--out", "v.avi"], ["--out", ".mp4 or .gif"]),
    (["video", "ds", "--run", "0", "--trial", "1", "--out", "dir.png"], ["--out", ".mp4 or .gif"]),
    (["video", "ds", "--run", "0", "--trial", "1", "--out", "missing/v.gif"], ["--out", "does not exist"]),
    (["video", "ds", "--run", "0", "--trial", "1", "--view", "side"], ["--view", "invalid choice"]),
    (["video", "ds", "--run", "0", "--trial", "1", "--map", "--view", "top"], ["--view", "--map"]),
    (["video", "ds", "--run", "0", "--trial", "1", "--fps", "0"], ["--fps"]),
    (["video", "ds", "--run", "0", "--trial", "1", "--fps", "1000"], ["--fps"]),
    (["video", "ds", "--run", "0", "--trial", "1", "--size", "big"], ["--size"]),
    (["video", "ds", "--run", "0", "--trial", "1", "--size", "641x480", "--out", "v.mp4"], ["--size", "even"]),
]


def _tree(root: Path) -> dict[str, tuple[int, int, int]]:
    """Every path under ``root``: (kind, size, modification time in ns)."""
    out = {}
    for folder, dirs, files in os.walk(root):
        for name in dirs + files:
            p = os.path.join(folder, name)
            st = os.lstat(p)
            out[os.path.relpath(p, root)] = (stat.S_IFMT(st.st_mode), st.st_size, st.st_mtime_ns)
    return out


@pytest.fixture(scope="module")
def arena(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("arena")
    (root / "good.toml").write_text(GOOD_TEXT, encoding="utf-8")
    (root / "noprobe.toml").write_text(GOOD_TEXT.replace("probe = [0.0, 0.0, 8.0, 6.0]\n", ""), encoding="utf-8")
    (root / "nooffice.toml").write_text(GOOD_TEXT.replace("office = [0.0, 0.0, 8.0, 6.0]\n", ""), encoding="utf-8")
    # valid files beyond what the planner's grid and the probe grid allow
    (root / "huge.toml").write_text(GOOD_TEXT.replace("bounds = [0.0, 0.0, 8.0, 6.0]", "bounds = [-9000.0, -9000.0, 9000.0, 9000.0]"),
                                    encoding="utf-8")
    (root / "bigprobe.toml").write_text(
        GOOD_TEXT.replace("bounds = [0.0, 0.0, 8.0, 6.0]", "bounds = [0.0, 0.0, 800.0, 600.0]")
        .replace("probe = [0.0, 0.0, 8.0, 6.0]", "probe = [0.0, 0.0, 800.0, 600.0]"), encoding="utf-8")
    (root / "a_file.txt").write_text("not a folder\n")
    (root / "dir.png").mkdir()
    (root / "dir.npz").mkdir()
    (root / "dir.toml").mkdir()
    (root / "empty").mkdir()
    (root / "notes").mkdir()
    (root / "notes" / "todo.txt").write_text("a folder that is not a dataset\n")
    shutil.copytree(ROOT / "datasets" / "sample", root / "ds")
    shutil.copytree(ROOT / "datasets" / "sample", root / "datasets" / "paper")
    return root


def _run(argv: list[str]) -> int:
    try:
        return cli_main(argv)
    except SystemExit as exc:  # argparse's errors
        return int(exc.code or 0)


def _assert_refused(arena: Path, monkeypatch, capsys, argv: list[str], words: list[str]) -> None:
    monkeypatch.chdir(arena)  # default outputs (trial.png, datasets/...) would land here
    before = _tree(arena)
    code = _run(argv)
    out, err = capsys.readouterr()
    lines = [line for line in err.splitlines() if line.strip()]
    assert code == 2, err
    assert len(lines) == 1, err
    assert "Traceback" not in err and lines[0].startswith("teseo-bullet") and "error: " in lines[0], err
    for word in words:
        assert word in lines[0], (word, lines[0])
    assert out == "", out
    assert _tree(arena) == before, "the disk changed"


@pytest.mark.parametrize(("text", "command", "words"), _world_cases())
def test_a_bad_world_file_is_one_line_exit_2_and_nothing_written(arena, monkeypatch, capsys, text, command, words):
    path = arena / "bad.toml"
    path.write_bytes(text if isinstance(text, bytes) else text.encode("utf-8"))
    try:
        _assert_refused(arena, monkeypatch, capsys, [*command, "bad.toml"], words)
    finally:
        path.unlink()


@pytest.mark.parametrize(("argv", "words"), COMMAND_LINES, ids=[" ".join(a)[:60] or "(none)" for a, _ in COMMAND_LINES])
def test_a_bad_command_line_is_one_line_exit_2_and_nothing_written(arena, monkeypatch, capsys, argv, words):
    _assert_refused(arena, monkeypatch, capsys, argv, words)


def test_the_suite_has_more_than_a_hundred_cases():
    assert len(_world_cases()) + len(COMMAND_LINES) >= 100


def test_limits_on_obstacle_count_and_file_size(tmp_path, monkeypatch):
    # the real limits (100,000 obstacles, 64 MiB) take seconds to reach: lowered here
    from teseo_bullet import world

    path = tmp_path / "w.toml"
    path.write_text(GOOD_TEXT, encoding="utf-8")
    monkeypatch.setattr(world, "MAX_OBSTACLES", 1)
    with pytest.raises(WorldError, match=r"w.toml: obstacle: 2 obstacles; a world holds at most 1$"):
        world.load_world(path)
    monkeypatch.setattr(world, "MAX_FILE_BYTES", 100)
    with pytest.raises(WorldError, match=r"w.toml: \d+ bytes; a world file holds at most 100$"):
        world.load_world(path)


def test_the_env_checks_its_arguments_and_reset_options_first(tmp_path):
    from teseo_bullet.envs.office import OfficeEnv

    (tmp_path / "good.toml").write_text(GOOD_TEXT, encoding="utf-8")
    good = tmp_path / "good.toml"
    bad_args = [
        ({"world": tmp_path / "missing.toml"}, WorldError, "no such world file"),
        ({"world": good, "start": (1e9, 1.0, 0.0)}, ConfigError, "OfficeEnv: start: .* is outside the bounds"),
        ({"world": good, "start": (4.0, 3.0, 0.0)}, ConfigError, "OfficeEnv: start: .* inside obstacle 'crate'"),
        ({"world": good, "goal": (float("nan"), 1.0)}, ConfigError, "OfficeEnv: goal must be finite"),
        ({"world": good, "goal": (6.1, 1.5)}, ConfigError, "OfficeEnv: goal: .* obstacle 'pillar'"),
        ({"world": good, "start": "here"}, ConfigError, "OfficeEnv: start must be"),
        ({"world": good, "sensor_noise": -1.0}, ConfigError, "sensor_noise"),
        ({"world": good, "render_mode": "movie"}, ConfigError, "render_mode"),
    ]
    for kwargs, error, match in bad_args:
        with pytest.raises(error, match=match) as info:
            OfficeEnv(**kwargs)
        assert "\n" not in str(info.value)
    env = OfficeEnv(world=good)
    try:
        bad_resets = [
            ({"seed": -1}, "seed must be None or an integer"),
            ({"seed": 2**64}, "seed must be None or an integer"),
            ({"seed": 1.5}, "seed must be None or an integer"),
            ({"seed": True}, "seed must be None or an integer"),
            ({"options": [("start", (1, 1, 0))]}, "options must be a dict"),
            ({"options": {"strat": (1, 1, 0)}}, "unknown option 'strat'"),
            ({"options": {"random_start": "yes"}}, "random_start must be True or False"),
            ({"options": {"random_start": True, "start": (1.0, 1.0, 0.0)}}, "either start or random_start"),
            ({"options": {"start": (100.0, 1.0, 0.0)}}, "OfficeEnv: start: .* outside the bounds"),
            ({"options": {"start": (1.0, 1.0)}}, "OfficeEnv: start must be"),
            ({"options": {"goal": (4.0, 3.0)}}, "OfficeEnv: goal: .* inside obstacle 'crate'"),
            ({"options": {"goal": (float("inf"), 3.0)}}, "OfficeEnv: goal must be finite"),
        ]
        for kwargs, match in bad_resets:
            with pytest.raises(ConfigError, match=match) as info:
                env.reset(**kwargs)
            assert "\n" not in str(info.value)
    finally:
        env.close()
    no_office = tmp_path / "nooffice.toml"
    no_office.write_text(GOOD_TEXT.replace("office = [0.0, 0.0, 8.0, 6.0]\n", ""), encoding="utf-8")
    env = OfficeEnv(world=no_office)
    try:
        with pytest.raises(WorldError, match="no region 'office'"):
            env.reset(seed=0, options={"random_start": True})
    finally:
        env.close()


@pytest.mark.parametrize(("argv", "words"), [
    (["run", "--out", "new_ds"], ["--out", "permission denied"]),
    (["report", "ds"], ["--out (default DATASET/report)", "permission denied"]),
    (["world", "--map", "m.png"], ["--map", "is not writable"]),
    (["trial", "--plot", "t.png"], ["--plot", "is not writable"]),
])
def test_an_unwritable_folder_is_refused_first(arena, monkeypatch, capsys, argv, words):
    # this suite may run as root, who can write anywhere: the folders are made to look read-only
    from teseo_bullet import checks

    monkeypatch.setattr(checks.os, "access", lambda path, mode: False)
    _assert_refused(arena, monkeypatch, capsys, argv, words)
