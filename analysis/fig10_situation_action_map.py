"""Paper fig 10: the learned controller's greedy move at every probe location (no simulator).

    python analysis/fig10_situation_action_map.py DATASET --out situation_action_map.png [--run 0] [--trial 15] [--goal-id 0]
"""

import sys

from teseo_bullet.analysis import figures
from teseo_bullet.analysis.scripts import run_figure_script


def _args(p):
    p.add_argument("--run", type=int, default=None, help="run (default: the first complete run)")
    p.add_argument("--trial", type=int, default=None, help="snapshot after this trial (default: the last learning trial)")
    p.add_argument("--goal-id", type=int, default=0, help="probe goal: 0 = the world's goal, 1 = the second goal")


if __name__ == "__main__":
    sys.exit(run_figure_script(__doc__.splitlines()[0],
                               lambda ds, a: figures.situation_action(ds, a.run, a.trial, goal_id=a.goal_id),
                               add_arguments=_args, default_out="situation_action_map.png"))
