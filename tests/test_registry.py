"""The planner registry: planners.registry."""

from __future__ import annotations

import pytest

from iacodwa_gym.validation import ConfigError
from planners.registry import make_planner, planner_names, planner_params


# --------------------------------------------------------------------- registry
def test_registry_names_params_and_errors():
    names = planner_names()
    for n in (
        "astar",
        "astar-key",
        "theta",
        "visibility",
        "aco",
        "iaco-exp1",
        "iaco-exp2",
        "iaco-exp3",
        "iaco",
    ):
        assert n in names
    assert planner_params("iaco")["R"] == 0.95
    assert make_planner("iaco", R=0.5).config.R == 0.5
    assert make_planner("astar", seed=3, corner_cutting=True).config.corner_cutting
    with pytest.raises(ValueError, match="unknown planner 'dijkstra'.*valid: astar"):
        make_planner("dijkstra")
    with pytest.raises(ValueError, match="unknown parameter.*betta.*valid:.*beta"):
        make_planner("aco", betta=3)
    with pytest.raises(ValueError, match="corner_cutting"):
        make_planner("theta", corner_cutting="yes")


def test_registry_errors_are_config_errors_naming_the_valid_choices():
    with pytest.raises(ConfigError, match="did you mean 'iaco'"):
        make_planner("iac")
    with pytest.raises(ConfigError, match="unknown parameter 'ants2'.*valid: .*ants"):
        make_planner("iaco", ants2=3)
    with pytest.raises(ConfigError, match="rho"):
        make_planner("aco", rho=2.0)
    with pytest.raises(ConfigError, match="radius"):
        make_planner("visibility", radius=-1.0)
    assert planner_params("astar") == {"corner_cutting": False, "key_nodes": False, "seed": None}
    assert planner_params("astar-key")["key_nodes"] is True
