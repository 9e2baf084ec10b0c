"""``teseo-bullet report DATASET [--out DIR]``: the paper's figures and Table 1 for a dataset."""

from __future__ import annotations

import argparse


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("dataset", metavar="DATASET", help="dataset folder written by 'teseo-bullet run'")
    parser.add_argument("--out", metavar="DIR", default=None, help="folder for the figures and report (default: DATASET/report)")
    parser.add_argument("--run", type=int, default=None, help="run whose trajectories and maps are drawn (default: the first complete run)")
    parser.add_argument(
        "--robot-radius", type=float, default=0.23, metavar="M",
        help="radius (m) of the disc the shortest-path planner clears, for path efficiency (default: 0.23)",
    )
    parser.add_argument("--dpi", type=int, default=110, help="resolution of the PNG figures (default: 110)")


def main(args: argparse.Namespace) -> int:
    import matplotlib

    matplotlib.use("Agg")  # files only: never open a window

    from teseo_bullet.analysis.report import build_report
    from teseo_bullet.errors import ConfigError

    if args.robot_radius <= 0:
        raise ConfigError(f"--robot-radius must be > 0 m, got {args.robot_radius}")
    if args.dpi <= 0:
        raise ConfigError(f"--dpi must be > 0, got {args.dpi}")
    report = build_report(args.dataset, args.out, run=args.run, robot_radius=args.robot_radius, dpi=args.dpi)
    print(f"wrote {report.markdown} and {report.html} ({len(report.figures)} figures)")
    for note in report.notes:
        print(f"note: {note}")
    return 0
