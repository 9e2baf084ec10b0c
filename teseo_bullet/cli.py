"""The ``teseo-bullet`` command line.

Each subcommand lives in the module of the layer it belongs to and exposes two functions,
``configure(parser)`` (add its arguments) and ``main(args) -> int``. Those modules import
their heavy dependencies (pybullet, pandas, ray) inside ``main`` so that, for example,
``teseo-bullet report`` never imports pybullet.

User mistakes raise :class:`teseo_bullet.errors.TeseoError`; they are printed here as one
line, with exit status 2, and no traceback.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

from teseo_bullet.errors import TeseoError

# name -> (module, one-line help)
COMMANDS: dict[str, tuple[str, str]] = {
    "run": ("teseo_bullet.experiments.cli_run", "run an experiment (paper, obstacle, goal-change) into a Parquet dataset"),
    "validate": ("teseo_bullet.experiments.cli_validate",
                 "check a dataset's schema, row counts, checksums and completeness; replay its learner snapshots"),
    "controller": ("teseo_bullet.experiments.cli_controller",
                   "write the learner after a trial of a dataset as a .npz file (replayed from the steps if not stored)"),
    "report": ("teseo_bullet.analysis.cli", "write the paper's figures and Table 1 for a dataset"),
    "export": ("teseo_bullet.experiments.cli_export",
               "write a dataset in another library's format: --to minari (one Minari episode per trial)"),
    "video": ("teseo_bullet.analysis.cli_video",
              "replay one trial of a dataset as a video (MP4 or GIF): the robot in 3-D, or --map on the map"),
    "trial": ("teseo_bullet.envs.cli", "drive one reflex-only trial in a world; print its outcome and plot it"),
    "route-probe": ("teseo_bullet.envs.route_probe",
                    "hold a deviation for n decisions from a world's start, then the reflexes: is the shortcut gradual?"),
    "world": ("teseo_bullet.world_cli", "check a world file, draw its map, export it as GLB"),
    "snapshot": ("teseo_bullet.sim.cli", "render a headless 3-D picture of the robot in a world"),
    "race": ("teseo_bullet.experiments.cli_race",
             "train PPO and SAC (Stable-Baselines3) beside Teseo's learner in a world: steps to goal against env steps"),
    "bench": ("teseo_bullet.bench", "benchmarks: 'bench sim' (decision steps/s), 'bench learner' (µs per decision), 'bench reflexes' (reflex quality), 'bench learning' (the learner's targets)"),
}


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, exit 2, like every other user error
        self.exit(2, f"{self.prog}: error: {' '.join(message.splitlines())}\n")


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The parser; only the module of ``command`` is imported (none for the top-level help)."""
    parser = _Parser(prog="teseo-bullet", description=__doc__.splitlines()[0])
    from teseo_bullet import __version__

    parser.add_argument("--version", action="version", version=f"teseo-bullet {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    for name, (module_name, help_text) in COMMANDS.items():
        p = sub.add_parser(name, help=help_text, description=help_text)
        if name == command:
            module = importlib.import_module(module_name)
            module.configure(p)
            p.set_defaults(_main=module.main)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    # Import only the chosen command's module: `report` must not pull in pybullet.
    command = next((a for a in argv if not a.startswith("-")), None)
    parser = build_parser(command if command in COMMANDS else None)
    args = parser.parse_args(argv)
    try:
        return int(args._main(args) or 0)
    except TeseoError as exc:
        # one line, whatever a message quotes (a file name or a value may hold a newline)
        message = " ".join(str(exc).splitlines())
        print(f"teseo-bullet {args.command}: error: {message}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"teseo-bullet {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
