"""Shared test fixtures and the Hypothesis profiles.

The default profile is derandomised: every run of the suite tries the same examples, so a
test that passes on this machine passes in CI (the project's "same seed, same bytes" rule
applied to its tests). ``HYPOTHESIS_PROFILE=explore`` draws fresh random examples and tries
more of them, for hunting new counterexamples.
"""

import os

from hypothesis import settings

settings.register_profile("default", derandomize=True, print_blob=True)
settings.register_profile("explore", derandomize=False, max_examples=1000, print_blob=True)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "default"))
