"""Table 1: final performance, ours beside the paper's, with path efficiency and clearance.

    python analysis/table1.py DATASET [--out table1.csv] [--robot-radius 0.23]

Prints the table as markdown; ``--out`` also writes it as CSV (the unrounded numbers).
"""

import argparse
import sys
from pathlib import Path

from teseo_bullet.errors import TeseoError


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("dataset", metavar="DATASET")
    parser.add_argument("--out", metavar="CSV", default=None, help="also write the table as CSV")
    parser.add_argument("--robot-radius", type=float, default=0.23, metavar="M", help="planner disc radius (m)")
    args = parser.parse_args(argv)
    try:
        from teseo_bullet.analysis import figures
        from teseo_bullet.analysis.load import open_dataset
        from teseo_bullet.analysis.report import table1_markdown

        table = figures.table1(open_dataset(args.dataset), robot_radius=args.robot_radius)
    except TeseoError as exc:
        print(f"table1.py: error: {exc}", file=sys.stderr)
        return 2
    print(table1_markdown(table))
    if args.out:
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        table.to_csv(args.out, index=False)
        print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
