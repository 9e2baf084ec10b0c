"""``teseo-bullet validate DATASET``: schema, row counts, checksums and completeness.

Exit 0 with a one-line summary when the dataset is valid; exit 1 with one line naming the
first problem when it is corrupt or incomplete.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("dataset", type=Path, help="dataset folder (with manifest.json)")


def main(args: argparse.Namespace) -> int:
    from teseo_bullet.experiments.validate import CorruptDataset, validate_dataset

    try:
        summary = validate_dataset(args.dataset)
    except CorruptDataset as exc:
        print(f"teseo-bullet validate: invalid: {exc}", file=sys.stderr)
        return 1
    print(summary.line(args.dataset))
    return 0
