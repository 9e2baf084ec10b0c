"""``teseo-bullet bench sim|learner|reflexes|learning``: figures quoted in the README (never asserted by tests)."""

from __future__ import annotations

import argparse
import importlib

_TARGETS = {
    "sim": "teseo_bullet.sim.bench",
    "learner": "teseo_bullet.learner.bench",
    "reflexes": "teseo_bullet.envs.bench",
    "learning": "teseo_bullet.experiments.bench_learning",
}


def configure(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest="target", metavar="TARGET", parser_class=type(parser))
    sub.required = True
    for name, module_name in _TARGETS.items():
        module = importlib.import_module(module_name)
        p = sub.add_parser(name, help=(module.__doc__ or "").splitlines()[0])
        module.configure(p)
        p.set_defaults(_bench_main=module.main)


def main(args: argparse.Namespace) -> int:
    return int(args._bench_main(args) or 0)
