"""``teseo-bullet video DATASET --run R --trial T``: watch one recorded trial (MP4 or GIF).

The robot's recorded poses are replayed in a headless PyBullet scene and rendered with
TinyRenderer (``--view``), or, with ``--map``, drawn on the top-down map with the path
growing; see :mod:`teseo_bullet.analysis.video` and ``docs/export.md``. MP4 needs the
``video`` extra (``pip install "teseo-bullet[video]"``); GIF needs only Pillow.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from teseo_bullet.analysis.video import MAX_FPS, VIEWS


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("dataset", type=Path, help="dataset folder (with manifest.json)")
    parser.add_argument("--run", type=int, required=True, help="run number (0-based): a complete run of the dataset")
    parser.add_argument("--trial", type=int, required=True, help="trial number (1-based) within the run")
    parser.add_argument("--view", default=None, choices=VIEWS,
                        help="3-D camera: follow (behind the robot, default), top or overview")
    parser.add_argument("--map", action="store_true", help="animate the top-down map instead of the 3-D scene")
    parser.add_argument("--fps", type=int, default=4, help=f"frames (recorded poses) per second, 1 to {MAX_FPS} (default 4)")
    parser.add_argument("--size", default=None,
                        help="frame size WIDTHxHEIGHT, each 16 to 4096 (default 640x480, with --map 800x340)")
    parser.add_argument("--out", type=Path, default=None,
                        help="file to write, .mp4 or .gif, in an existing folder "
                             "(default: run-R-trial-T.mp4, or .gif with --map)")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")


def main(args: argparse.Namespace) -> int:
    import matplotlib

    matplotlib.use("Agg")

    from teseo_bullet import checks
    from teseo_bullet.analysis.load import open_dataset
    from teseo_bullet.analysis.video import SUFFIXES, check_format, render_trial
    from teseo_bullet.errors import ConfigError
    from teseo_bullet.sim.cli import parse_size

    checks.integer("--run", args.run, 0, 998)
    checks.integer("--trial", args.trial, 1, 99)
    checks.integer("--fps", args.fps, 1, MAX_FPS)
    size = parse_size(args.size if args.size is not None else "800x340" if args.map else "640x480")
    if args.map and args.view is not None:
        raise ConfigError("--view chooses the 3-D camera; the --map animation has none: give one of them")
    default = f"run-{args.run}-trial-{args.trial}{'.gif' if args.map else '.mp4'}"
    out = checks.output_file("--out", args.out if args.out is not None else default, SUFFIXES)
    check_format(out, size)
    ds = open_dataset(args.dataset)
    frames, poses = render_trial(ds, args.run, args.trial, out, view=args.view, use_map=args.map, fps=args.fps,
                                 size=size, progress=not args.quiet)
    what = "map" if args.map else f"{args.view or 'follow'} view"
    print(f"wrote {out}: run {args.run} trial {args.trial} ({frames} frames at {args.fps} fps, {size[0]}x{size[1]}, "
          f"{what}; {out.stat().st_size / 1024:.0f} KiB)")
    return 0
