"""Goal change: total reinforcement and steps per trial, by phase (learn, goal2, goal1).

    python analysis/goal_change.py DATASET --out goal_change.png
"""

import sys

from teseo_bullet.analysis import figures
from teseo_bullet.analysis.scripts import run_figure_script

if __name__ == "__main__":
    sys.exit(run_figure_script(__doc__.splitlines()[0], lambda ds, a: figures.phase_curves(ds), default_out="goal_change.png"))
