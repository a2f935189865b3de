"""Planners that know nothing of pymunk: global planners on an OccupancyGrid, DWA, fusion.

The global planners are exported lazily (importing ``planners.dwa`` does not load them)::

    from planners import make_planner
    result = make_planner("iaco", seed=0).plan(grid, start, goal)
"""

from __future__ import annotations

import importlib
from typing import Any

_EXPORTS = {
    "PlanResult": "planners.base",
    "PlanStatus": "planners.base",
    "GlobalPlanner": "planners.base",
    "AStar": "planners.grid_search",
    "ThetaStar": "planners.grid_search",
    "VisibilityGraph": "planners.grid_search",
    "GridSearchConfig": "planners.grid_search",
    "VisibilityConfig": "planners.grid_search",
    "ACOConfig": "planners.aco",
    "AntColonyPlanner": "planners.aco_colony",
    "key_nodes": "planners.key_nodes",
    "taut_path": "planners.key_nodes",
    "make_planner": "planners.registry",
    "planner_names": "planners.registry",
    "planner_params": "planners.registry",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    if name in _EXPORTS:
        return getattr(importlib.import_module(_EXPORTS[name]), name)
    raise AttributeError(f"module 'planners' has no attribute {name!r}")
