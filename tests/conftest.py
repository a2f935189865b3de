"""Test-suite settings shared by every module."""

import os

import numpy as np
import pytest
from hypothesis import settings

from iacodwa_gym.maps import MapMeta, OccupancyGrid

# Property tests draw the same examples on every run (CI included), so a run's result depends
# on the code only. Run with HYPOTHESIS_PROFILE=explore to search with fresh random examples.
settings.register_profile("repeatable", derandomize=True)
settings.register_profile("explore", derandomize=False)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "repeatable"))


# Small maps shared by the env's test modules (env, physics, geodesic, rendering): each fixture
# is a builder, so a test can build several (fresh grids, as the env sees new maps).
@pytest.fixture
def open_map():
    """``open_map(h=10, w=10, res=1.0, **meta)``: a free map, origin (0, 0)."""

    def build(h: int = 10, w: int = 10, res: float = 1.0, **meta) -> OccupancyGrid:
        return OccupancyGrid(np.zeros((h, w), dtype=bool), res, (0.0, 0.0), MapMeta(**meta))

    return build


@pytest.fixture
def wall_map():
    """``wall_map()``: 12 x 5 m with a wall along column 10 (x in [10, 11])."""

    def build() -> OccupancyGrid:
        cells = np.zeros((5, 12), dtype=bool)
        cells[:, 10] = True
        return OccupancyGrid(cells, 1.0)

    return build


@pytest.fixture(scope="module")
def local_ray():
    """One local Ray instance of 2 CPUs per test module (tests of the ray backend and of
    train.py --tune), shut down after it: the other modules' process pools then fork a
    process without Ray's threads, as a user's would. Its workers and this process share a
    pinned code version (``IACODWA_CODE_VERSION``, set until the module ends: only store keys
    depend on it): the working tree may be edited while the tests run."""
    import ray  # a test dependency (README's test command installs .[ray])

    from iacodwa_bench.store import CODE_VERSION_ENV

    pinned = "test-ray"
    old = os.environ.get(CODE_VERSION_ENV)
    os.environ[CODE_VERSION_ENV] = pinned
    ray.init(
        num_cpus=2,
        include_dashboard=False,
        log_to_driver=False,
        runtime_env={"env_vars": {CODE_VERSION_ENV: pinned}},
    )
    yield ray
    ray.shutdown()
    if old is None:
        os.environ.pop(CODE_VERSION_ENV, None)
    else:
        os.environ[CODE_VERSION_ENV] = old
