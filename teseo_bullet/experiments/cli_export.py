"""``teseo-bullet export DATASET --to minari [--name NAME] [--out DIR]``: the dataset in another library's format.

``--to minari`` writes a Minari dataset (``minari.load_dataset(ID)`` reads it), one episode
per trial, in run and trial order; see :mod:`teseo_bullet.experiments.export` and
``docs/export.md``. Needs the ``export`` extra (``pip install "teseo-bullet[export]"``).
"""

from __future__ import annotations

import argparse
from pathlib import Path

FORMATS = ("minari",)


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("dataset", type=Path, help="dataset folder (with manifest.json)")
    parser.add_argument("--to", required=True, choices=FORMATS, help="format to write: minari")
    parser.add_argument("--name", default=None,
                        help="Minari dataset id: NAME (becomes teseo_bullet/NAME-v0), NAME-vN or NAMESPACE/NAME-vN "
                             "(default: the dataset folder's name)")
    parser.add_argument("--out", type=Path, default=None,
                        help="Minari datasets folder to write into (default: $MINARI_DATASETS_PATH, else "
                             "~/.minari/datasets); the dataset lands in OUT/NAMESPACE/NAME-vN")


def main(args: argparse.Namespace) -> int:
    from teseo_bullet.experiments.export import export_minari, plan_minari

    ds, did, root = plan_minari(args.dataset, args.name, args.out)
    result = export_minari(ds, did, root)
    hint = "" if args.out is None else f" (with MINARI_DATASETS_PATH={root})"
    print(f"wrote Minari dataset {result.dataset_id} at {result.path}: {result.episodes} episodes, "
          f"{result.steps} steps, {result.bytes / 1024:.0f} KiB in {result.seconds:.1f} s; "
          f"read it with minari.load_dataset({result.dataset_id!r}){hint}")
    return 0
