"""``teseo-bullet report DATASET [--out DIR]``: the paper's figures and Table 1 for a dataset."""

from __future__ import annotations

import argparse
from pathlib import Path

from teseo_bullet.checks import MAX_DPI, MAX_ROBOT_RADIUS, MIN_DPI
from teseo_bullet.nomad import ROBOT_RADIUS_M


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("dataset", metavar="DATASET", help="dataset folder written by 'teseo-bullet run'")
    parser.add_argument("--out", metavar="DIR", default=None,
                        help="folder for the figures and report, existing or creatable (default: DATASET/report)")
    parser.add_argument("--run", type=int, default=None, help="run whose trajectories and maps are drawn (default: the first complete run)")
    parser.add_argument(
        "--robot-radius", type=float, default=ROBOT_RADIUS_M, metavar="M",
        help=f"radius (m) of the disc the shortest-path planner clears, for path efficiency, "
             f"above 0 and at most {MAX_ROBOT_RADIUS:g} (default: {ROBOT_RADIUS_M:g})",
    )
    parser.add_argument("--dpi", type=int, default=110,
                        help=f"resolution of the PNG figures, {MIN_DPI} to {MAX_DPI} (default: 110)")


def main(args: argparse.Namespace) -> int:
    import matplotlib

    matplotlib.use("Agg")  # files only: never open a window

    from teseo_bullet import checks
    from teseo_bullet.analysis.report import build_report

    checks.number("--robot-radius", args.robot_radius, 0.0, MAX_ROBOT_RADIUS, above=True)
    checks.integer("--dpi", args.dpi, MIN_DPI, MAX_DPI)
    if args.out is not None:
        checks.output_folder("--out", args.out)
    elif Path(args.dataset).is_dir():  # the default, DATASET/report, must be writable too
        checks.output_folder("--out (default DATASET/report)", Path(args.dataset) / "report")
    report = build_report(args.dataset, args.out, run=args.run, robot_radius=args.robot_radius, dpi=args.dpi)
    print(f"wrote {report.markdown} and {report.html} ({len(report.figures)} figures)")
    for note in report.notes:
        print(f"note: {note}")
    return 0
