"""Beyond the paper: which module wins where, for several snapshots of a run side by side.

    python analysis/module_territories.py DATASET --out module_territories.png [--run 0] [--trials 1 5 10 15]
"""

import sys

from teseo_bullet.analysis import figures
from teseo_bullet.analysis.scripts import run_figure_script


def _args(p):
    p.add_argument("--run", type=int, default=None, help="run (default: the first complete run)")
    p.add_argument("--trials", type=int, nargs="+", default=None, help="snapshots (default: up to 4 spread over the run)")


if __name__ == "__main__":
    sys.exit(run_figure_script(__doc__.splitlines()[0], lambda ds, a: figures.module_territories(ds, a.run, a.trials),
                               add_arguments=_args, default_out="module_territories.png"))
