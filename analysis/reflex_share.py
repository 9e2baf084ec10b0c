"""Beyond the paper: the share of steps where a reflex acted, per trial (mean ±1 std over runs).

    python analysis/reflex_share.py DATASET --out reflex_share.png
"""

import sys

from teseo_bullet.analysis import figures
from teseo_bullet.analysis.scripts import run_figure_script

if __name__ == "__main__":
    sys.exit(run_figure_script(__doc__.splitlines()[0], lambda ds, a: figures.reflex_share(ds), default_out="reflex_share.png"))
