"""``teseo-bullet bench sim|learner|reflexes|learning``: figures quoted in the README (never asserted by tests)."""

from __future__ import annotations

import argparse
import importlib
from collections.abc import Callable, Sequence
from typing import Any, TypeVar

T = TypeVar("T")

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


def ordered_map(fn: Callable[[Any], T], items: Sequence[Any], workers: int, *, desc: str, unit: str,
                progress: bool = True) -> list[T]:
    """``[fn(i) for i in items]`` on ``workers`` spawned processes (1: in this process), in order,
    with a progress bar (``fn`` must be a module-level function)."""
    from tqdm import tqdm

    bar = tqdm(total=len(items), desc=desc, unit=unit, disable=not progress, leave=False)
    out: list[T] = []
    try:
        if workers <= 1:
            for item in items:
                out.append(fn(item))
                bar.update()
        else:
            import multiprocessing as mp

            with mp.get_context("spawn").Pool(workers) as pool:
                for result in pool.imap(fn, items):
                    out.append(result)
                    bar.update()
    finally:
        bar.close()
    return out
