"""Paper fig 11: the learned path, the first trial with an unexpected box on it, and the first after.

    python analysis/fig11_obstacle.py DATASET --out obstacle.png [--run 0]

DATASET must come from the obstacle experiment (phases learn / obstacle / after).
"""

import sys

from teseo_bullet.analysis import figures
from teseo_bullet.analysis.scripts import run_figure_script


def _args(p):
    p.add_argument("--run", type=int, default=None, help="run (default: the first complete run)")


if __name__ == "__main__":
    sys.exit(run_figure_script(__doc__.splitlines()[0], lambda ds, a: figures.obstacle(ds, a.run),
                               add_arguments=_args, default_out="obstacle.png"))
