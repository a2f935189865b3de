"""One registry of global planners by name: ``make_planner(name, **params)``.

=============  ==============================================================================
name           planner
=============  ==============================================================================
astar          A*, 8-connected, octile heuristic (optimal on the grid)
astar-key      A* followed by the key-node shortening of Section 3.2.4
theta          Theta* (any-angle)
visibility     exact any-angle shortest path (visibility graph over obstacle corners)
aco            traditional ACO, Eqs. (1)-(4): m 50, NC 100, alpha 1, beta 7, rho 0.3, Q 1,
               eta = 1/d_je (the reading that reproduces the article's ACO results)
aco-edge       the same with eta = 1/d_ij, Eq. (1) as printed (no diagonal moves at beta 7)
iaco-exp1      + pseudo-random transition (Eq. 7), adaptive q0 (Eq. 8), alpha/beta (Eq. 9)
iaco-exp2      + the heuristic of Eqs. (5)-(6), a 0.7, b 0.3
iaco-exp3      + dynamic grading, differentiated update, reward/penalty (Eqs. 10-17), R 0.95
iaco           + key-node path optimisation (Section 3.2.4): the article's full IACO
iaco-taut      iaco + documented refinements (extensions, not in the article): ants ranked
               by key-node length, pheromone bounded to [0.1, 10] Q/L_ref, every
               iteration's best path key-noded and pulled taut over obstacle corners; the
               shortest wins, fewer turns breaking near-ties (1.5% length slack)
iaco-fusion    the global planner of IACO-DWA: the same preset as iaco-taut, under a name
               the fusion keeps even if the best variant changes
=============  ==============================================================================

Every planner accepts ``seed`` (ignored by the deterministic ones) and ``corner_cutting``.
Use ``R=0.5`` for the article's fusion experiments (Section 6.3).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any

from iacodwa_gym.validation import reject_unknown
from planners.aco import ACOConfig
from planners.aco_colony import AntColonyPlanner
from planners.base import GlobalPlanner
from planners.grid_search import (
    AStar,
    GridSearchConfig,
    ThetaStar,
    VisibilityConfig,
    VisibilityGraph,
)

_IACO_EXP1: dict[str, Any] = {
    "pseudo_random": True,
    "adaptive_q0": True,
    "adaptive_weights": True,
    "q0": 0.9,
    "alpha_min": 0.5,
    "alpha_max": 1.5,
    "beta_min": 2.5,
    "beta_max": 8.5,
}
_IACO_EXP2 = {**_IACO_EXP1, "heuristic": "paper", "a": 0.7, "b": 0.3}
_IACO_EXP3 = {**_IACO_EXP2, "graded_update": True, "elite_update": True, "R": 0.95}
_IACO = {**_IACO_EXP3, "key_nodes": True}
# Refinements (docs/PLANNERS.md, "Extensions"): ants ranked and rewarded by their key-node
# length, pheromone bounded to [0.1, 10] x Q/L_ref; choose among every iteration's best path by
# the length after key nodes + taut pulling; within 1.5% of the shortest, fewer turns win.
_IACO_TAUT = {
    **_IACO,
    "fitness": "key_nodes",
    "tau_min": 0.1,
    "tau_max": 10.0,
    "taut": True,
    "select": "taut",
    "turn_tolerance": 0.015,
}


@dataclasses.dataclass(frozen=True)
class PlannerSpec:
    """How a registry name builds its planner: a class, its config class, preset values."""

    factory: Callable[[Any], GlobalPlanner]
    config_cls: type
    preset: dict[str, Any]
    summary: str


PLANNERS: dict[str, PlannerSpec] = {
    "astar": PlannerSpec(AStar, GridSearchConfig, {}, "A*, 8-connected"),
    "astar-key": PlannerSpec(
        AStar, GridSearchConfig, {"key_nodes": True}, "A* + key-node shortening"
    ),
    "theta": PlannerSpec(ThetaStar, GridSearchConfig, {}, "Theta*, any-angle"),
    "visibility": PlannerSpec(
        VisibilityGraph, VisibilityConfig, {}, "exact any-angle shortest path"
    ),
    "aco": PlannerSpec(AntColonyPlanner, ACOConfig, {}, "traditional ACO, Eqs. (1)-(4)"),
    "aco-edge": PlannerSpec(
        AntColonyPlanner, ACOConfig, {"heuristic": "edge"}, "ACO, eta = 1/d_ij as printed"
    ),
    "iaco-exp1": PlannerSpec(
        AntColonyPlanner, ACOConfig, _IACO_EXP1, "ACO + Eqs. (7)-(9) (gradient experiment 1)"
    ),
    "iaco-exp2": PlannerSpec(
        AntColonyPlanner, ACOConfig, _IACO_EXP2, "exp1 + Eqs. (5)-(6) (experiment 2)"
    ),
    "iaco-exp3": PlannerSpec(
        AntColonyPlanner, ACOConfig, _IACO_EXP3, "exp2 + Eqs. (10)-(17) (experiment 3)"
    ),
    "iaco": PlannerSpec(AntColonyPlanner, ACOConfig, _IACO, "exp3 + key nodes: full IACO"),
    "iaco-taut": PlannerSpec(
        AntColonyPlanner, ACOConfig, _IACO_TAUT, "IACO + taut key-node paths (extension)"
    ),
    "iaco-fusion": PlannerSpec(
        AntColonyPlanner, ACOConfig, _IACO_TAUT, "IACO-DWA's global planner (= iaco-taut)"
    ),
}


def planner_names() -> list[str]:
    """The registered planner names."""
    return list(PLANNERS)


def _spec(name: str) -> PlannerSpec:
    reject_unknown("make_planner", [name], PLANNERS, what="planner")
    return PLANNERS[name]


def planner_params(name: str) -> dict[str, Any]:
    """The parameters ``make_planner(name, ...)`` accepts, with their values for ``name``."""
    spec = _spec(name)
    defaults = {f.name: f.default for f in dataclasses.fields(spec.config_cls)}
    defaults.update(spec.preset)
    defaults.setdefault("seed", None)
    return defaults


def make_planner(name: str, **params: Any) -> GlobalPlanner:
    """Build the planner registered as ``name``, overriding its preset with ``params``.

    Args:
        name: one of :func:`planner_names`.
        **params: fields of the planner's config (see :func:`planner_params`). ``seed`` is
            accepted by every planner; deterministic ones ignore it.

    Raises:
        ConfigError: for an unknown name or parameter (listing the valid ones) or an invalid
            value (naming the field); a ValueError.
    """
    spec = _spec(name)
    valid = {f.name for f in dataclasses.fields(spec.config_cls)}
    reject_unknown(f"planner {name!r}", params, sorted(valid | {"seed"}), what="parameter")
    values = {**spec.preset, **params}
    if "seed" not in valid:
        values.pop("seed", None)
    return spec.factory(spec.config_cls(**values))
