"""Beyond the paper: each world's learning curve from `teseo-bullet bench learning --csv` rows.

    python analysis/learning_by_world.py TRIALS.csv --out learning_by_world.png

One panel per seed and per generated office: steps per trial over the planner's shortest
path (each run thin, the mean thick, log axis), the dashed line at 1.25 ×, a cross where a
trial missed the goal. The same figure as `bench learning --plot`, without re-running.
"""

import argparse
import sys
from pathlib import Path


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("csv", metavar="TRIALS.csv", help="rows written by 'teseo-bullet bench learning --csv'")
    parser.add_argument("--out", metavar="PNG", default="learning_by_world.png",
                        help="output image, .png, .pdf or .svg (default: learning_by_world.png)")
    args = parser.parse_args(argv)
    prog = Path(sys.argv[0]).name
    from teseo_bullet import checks
    from teseo_bullet.errors import TeseoError

    try:
        import matplotlib

        matplotlib.use("Agg")
        from teseo_bullet.experiments.bench_learning import PLOT_SUFFIXES, read_trials_csv, save_plot, shortest_for_rows

        out = checks.output_file("--out", args.out, PLOT_SUFFIXES)
        trials = read_trials_csv(args.csv)
        save_plot(trials, shortest_for_rows(trials), out)
    except TeseoError as exc:
        print(f"{prog}: error: {exc}", file=sys.stderr)
        return 2
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
