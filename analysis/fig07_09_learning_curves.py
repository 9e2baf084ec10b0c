"""Paper figs 7-9: total reinforcement, steps, exemplars and modules per trial (mean ±1 std over runs).

    python analysis/fig07_09_learning_curves.py DATASET --out learning_curves.png [--run 0]
"""

import sys

from teseo_bullet.analysis import figures
from teseo_bullet.analysis.scripts import run_figure_script


def _args(p):
    p.add_argument("--run", type=int, default=None, help="run drawn thin (default: the first complete run)")


if __name__ == "__main__":
    sys.exit(run_figure_script(__doc__.splitlines()[0], lambda ds, a: figures.learning_curves(ds, a.run),
                               add_arguments=_args, default_out="learning_curves.png"))
