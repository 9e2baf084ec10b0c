"""Paper figs 5-6: trials 1, 10 and the last trial of a run on the office map.

    python analysis/fig05_06_trajectories.py DATASET --out trajectories.png [--run 0] [--trials 1 10 15]
"""

import sys

from teseo_bullet.analysis import figures
from teseo_bullet.analysis.scripts import run_figure_script


def _args(p):
    p.add_argument("--run", type=int, default=None, help="run to draw (default: the first complete run)")
    p.add_argument("--trials", type=int, nargs="+", default=None, help="trials to draw (default: 1, 10 and the last)")


if __name__ == "__main__":
    sys.exit(run_figure_script(__doc__.splitlines()[0], lambda ds, a: figures.trajectories(ds, a.run, a.trials),
                               add_arguments=_args, default_out="trajectories.png"))
