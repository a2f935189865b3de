"""One registry of global planners by name: ``make_planner(name, **params)``.

=============  ==============================================================================
name           planner
=============  ==============================================================================
astar          A*, 8-connected, octile heuristic (optimal on the grid)
astar-key      A* followed by the key-node shortening of Section 3.2.4
theta          Theta* (any-angle)
visibility     exact any-angle shortest path (visibility graph over obstacle corners)
aco            traditional ACO, Eqs. (1)-(4): m 50, NC 100, alpha 1, beta 7, rho 0.3, Q 1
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

import numpy as np

from planners.aco import ACOConfig, AntColonyPlanner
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
    if name not in PLANNERS:
        raise ValueError(f"unknown planner {name!r}; valid names: {', '.join(PLANNERS)}")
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
        ValueError: for an unknown name or parameter (listing the valid ones) or an invalid
            value (naming the field).
    """
    spec = _spec(name)
    valid = {f.name for f in dataclasses.fields(spec.config_cls)}
    unknown = sorted(set(params) - valid - {"seed"})
    if unknown:
        raise ValueError(
            f"planner {name!r}: unknown parameter(s) {', '.join(unknown)};"
            f" valid: {', '.join(sorted(valid | {'seed'}))}"
        )
    values = {**spec.preset, **params}
    if "seed" not in valid:
        values.pop("seed", None)
    return spec.factory(spec.config_cls(**values))


# --------------------------------------------------------------------- experiments
_METRICS = ("length", "turns", "iterations_to_best", "time_s")


def run_trials(
    name: str,
    grid: Any,
    start: Any,
    goal: Any,
    runs: int = 1,
    seed: int = 0,
    **params: Any,
) -> dict[str, Any]:
    """Plan ``runs`` times with seeds ``seed, seed + 1, ...``; a JSON-ready report.

    Returns:
        ``{"planner", "map", "start", "goal", "params", "runs": [{"seed", "status", "length",
        "turns", "iterations_to_best", "time_s", "path", "key_nodes", "history"}, ...],
        "summary"}`` (see :func:`summarize`); lengths in metres, times in seconds.
    """
    if isinstance(runs, bool) or not isinstance(runs, int) or runs < 1:
        raise ValueError(f"runs must be a positive integer, got {runs!r}")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
    make_planner(name, **params)  # validate once, before any run
    records = []
    for i in range(runs):
        planner = make_planner(name, **{**params, "seed": seed + i})
        res = planner.plan(grid, start, goal)
        records.append(
            {
                "seed": seed + i,
                "status": res.status.value,
                "length": float(res.length) if res.found else None,
                "turns": int(res.turns) if res.found else None,
                "iterations_to_best": int(res.iterations_to_best),
                "time_s": float(res.time_s),
                "path": np.asarray(res.path, dtype=float).tolist(),
                "key_nodes": np.asarray(res.key_nodes, dtype=float).tolist(),
                "history": [float(h) if np.isfinite(h) else None for h in res.history],
                "message": res.message,
            }
        )
    used = planner_params(name)
    used.update(params)
    used.pop("seed", None)
    return {
        "planner": name,
        "map": getattr(grid, "name", ""),
        "start": [float(v) for v in np.asarray(start, dtype=float)],
        "goal": [float(v) for v in np.asarray(goal, dtype=float)],
        "params": used,
        "runs": records,
        "summary": summarize(records),
    }


def summarize(records: list[dict[str, Any]]) -> dict[str, Any]:
    """Best / worst / mean of length, turns, iterations to best and time over found runs.

    "Best" is the smallest value, "worst" the largest (as in the article's Table 1).
    """
    found = [r for r in records if r["status"] == "found"]
    out: dict[str, Any] = {"runs": len(records), "found": len(found)}
    for key in _METRICS:
        vals = np.array([r[key] for r in found], dtype=float)
        out[key] = (
            {"best": float(vals.min()), "worst": float(vals.max()), "mean": float(vals.mean())}
            if len(vals)
            else {"best": None, "worst": None, "mean": None}
        )
    return out


def format_table(name: str, summary: dict[str, Any]) -> str:
    """The article's Table 1 layout for one planner's summary."""
    head = (
        f"{'algorithm':<12} {'path length/m':^26} {'number of turns':^20}"
        f" {'iterations to best':^20} {'computing time/s':^26}"
    )
    sub = f"{'':<12}" + "".join(
        f" {'best':>{w}} {'worst':>{w}} {'mean':>{w}}" for w in (8, 6, 6, 8)
    )

    def cell(key: str, w: int, fmt: str) -> str:
        s = summary[key]
        return "".join(
            f" {'-':>{w}}" if s[k] is None else f" {format(s[k], fmt):>{w}}"
            for k in ("best", "worst", "mean")
        )

    row = (
        f"{name:<12}"
        + cell("length", 8, ".4f")
        + cell("turns", 6, ".4g")
        + cell("iterations_to_best", 6, ".4g")
        + cell("time_s", 8, ".4f")
    )
    tail = f"found a path in {summary['found']} of {summary['runs']} runs"
    return "\n".join([head, sub, row, tail])


def run_scenarios(
    name: str, grid: Any, scenarios: list[Any], seed: int = 0, **params: Any
) -> dict[str, Any]:
    """Plan every Moving AI scenario line; report the found / optimal length ratio per line.

    The files' optimal lengths are 8-connected without corner cutting, on 1 m cells.
    """
    planner = make_planner(name, **{**params, "seed": seed})
    lines = []
    for i, sc in enumerate(scenarios):
        if (sc.width, sc.height) != (grid.width, grid.height):
            raise ValueError(
                f"scenario line {i + 1} is for a {sc.width}x{sc.height} map,"
                f" the map is {grid.width}x{grid.height}"
            )
        s, g = sc.start_goal_m(grid)
        res = planner.plan(grid, s, g)
        length = float(res.length) / grid.resolution if res.found else None
        if length is None:
            ratio = None
        elif sc.optimal_length == 0:
            ratio = 1.0 if length == 0 else None
        else:
            ratio = length / sc.optimal_length
        lines.append(
            {
                "line": i + 1,
                "start": list(sc.start_xy),
                "goal": list(sc.goal_xy),
                "optimal": sc.optimal_length,
                "status": res.status.value,
                "length": length,
                "ratio": ratio,
                "time_s": float(res.time_s),
            }
        )
    ratios = np.array([r["ratio"] for r in lines if r["ratio"] is not None], dtype=float)
    summary = {
        "lines": len(lines),
        "found": int(sum(r["status"] == "found" for r in lines)),
        "ratio_mean": float(ratios.mean()) if len(ratios) else None,
        "ratio_min": float(ratios.min()) if len(ratios) else None,
        "ratio_max": float(ratios.max()) if len(ratios) else None,
        "optimal_within_1e-6": int(np.sum(np.abs(ratios - 1.0) <= 1e-6)),
    }
    used = planner_params(name)
    used.update(params)
    used.pop("seed", None)
    return {"planner": name, "map": grid.name, "params": used, "lines": lines, "summary": summary}
