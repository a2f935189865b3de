"""Test-suite settings shared by every module."""

import os

from hypothesis import settings

# Property tests draw the same examples on every run (CI included), so a run's result depends
# on the code only. Run with HYPOTHESIS_PROFILE=explore to search with fresh random examples.
settings.register_profile("repeatable", derandomize=True)
settings.register_profile("explore", derandomize=False)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "repeatable"))
