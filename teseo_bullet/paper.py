"""What the chapter reports, in one place, for the runner's printout, the analysis and the benches."""

from __future__ import annotations

# The chapter's Table 1, "final performances", mean and standard deviation over its runs. Its
# standard deviations are population ones (ddof=0): for the integer columns (steps, modules)
# only sum-of-squares/n reproduces the printed decimals over ten runs, so they are kept here
# to the precision that reproduces them; the table prints them to two decimals.
PAPER_TABLE1: dict[str, tuple[float, float]] = {
    "total_reinforcement": (-6.52, 0.2108),
    "steps": (42.8, 0.8718),
    "n_exemplars": (88.6, 2.0010),
    "n_modules": (47.6, 1.9596),
}
