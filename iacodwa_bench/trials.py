"""Seeded trials of the registered global planners: the article's Table 1 statistics for one
query (:func:`run_trials`, :func:`format_table`) and the Moving AI scenario check
(:func:`run_scenarios`)."""

from __future__ import annotations

from typing import Any

import numpy as np

from iacodwa_bench.progress import Progress
from iacodwa_bench.summary import stats
from planners.registry import make_planner, planner_params

#: The Table 1 metrics of a run, in the table's order.
TRIAL_METRICS = ("length", "turns", "iterations_to_best", "time_s")


def run_trials(
    name: str,
    grid: Any,
    start: Any,
    goal: Any,
    runs: int = 1,
    seed: int = 0,
    progress: bool = False,
    **params: Any,
) -> dict[str, Any]:
    """Plan ``runs`` times with seeds ``seed, seed + 1, ...``; a JSON-ready report (with
    ``progress``, the runs are counted on stderr).

    Returns:
        ``{"planner", "map", "start", "goal", "params", "runs": [{"seed", "status", "length",
        "turns", "iterations_to_best", "time_s", "path", "key_nodes", "history"}, ...],
        "summary"}`` (see :func:`summarise_trials`); lengths in metres, times in seconds.
    """
    if isinstance(runs, bool) or not isinstance(runs, int) or runs < 1:
        raise ValueError(f"runs must be a positive integer, got {runs!r}")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
    make_planner(name, **params)  # validate once, before any run
    records = []
    bar = Progress(runs, f"{name} runs", enabled=progress and runs > 1)
    for i in range(runs):
        planner = make_planner(name, **{**params, "seed": seed + i})
        res = planner.plan(grid, start, goal)
        bar.update(note=f"seed {seed + i}: {res.status.value}")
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
    bar.close()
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
        "summary": summarise_trials(records),
    }


def summarise_trials(records: list[dict[str, Any]]) -> dict[str, Any]:
    """Best / worst / mean of length, turns, iterations to best and time over found runs.

    "Best" is the smallest value, "worst" the largest (as in the article's Table 1).
    """
    found = [r for r in records if r["status"] == "found"]
    out: dict[str, Any] = {"runs": len(records), "found": len(found)}
    for key in TRIAL_METRICS:
        out[key] = stats(r[key] for r in found)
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
    name: str,
    grid: Any,
    scenarios: list[Any],
    seed: int = 0,
    progress: bool = False,
    first_line: int = 1,
    **params: Any,
) -> dict[str, Any]:
    """Plan every Moving AI scenario line; report the found / optimal length ratio per line.

    The files' optimal lengths are 8-connected without corner cutting, on 1 m cells, so an
    any-angle path (Theta*, the visibility graph) may be shorter: a ratio below 1 is
    expected for them, and counted in ``summary["shorter_than_optimal"]``, not as a failure.
    ``first_line`` is the file's line number of ``scenarios[0]`` (1 = the first); with
    ``progress``, the lines are counted on stderr.
    """
    planner = make_planner(name, **{**params, "seed": seed})
    lines = []
    bar = Progress(len(scenarios), f"{name} scenario lines", enabled=progress)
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
                "line": first_line + i,
                "start": list(sc.start_xy),
                "goal": list(sc.goal_xy),
                "optimal": sc.optimal_length,
                "status": res.status.value,
                "length": length,
                "ratio": ratio,
                "time_s": float(res.time_s),
            }
        )
        bar.update()
    bar.close()
    ratios = np.array([r["ratio"] for r in lines if r["ratio"] is not None], dtype=float)
    summary = {
        "lines": len(lines),
        "found": int(sum(r["status"] == "found" for r in lines)),
        "ratio_mean": float(ratios.mean()) if len(ratios) else None,
        "ratio_min": float(ratios.min()) if len(ratios) else None,
        "ratio_max": float(ratios.max()) if len(ratios) else None,
        "optimal_within_1e-6": int(np.sum(np.abs(ratios - 1.0) <= 1e-6)),
        "shorter_than_optimal": int(np.sum(ratios < 1.0 - 1e-6)),
    }
    used = planner_params(name)
    used.update(params)
    used.pop("seed", None)
    return {"planner": name, "map": grid.name, "params": used, "lines": lines, "summary": summary}


def warm_up(name: str, **params: Any) -> float:
    """Plan once on a tiny free map, so that numba compiles the planner's kernels (or loads
    them from its cache) before any timed run; returns the seconds this took, reported apart
    from the runs' ``time_s`` (which then measure planning, not compilation)."""
    import time

    from iacodwa_gym.maps import OccupancyGrid

    grid = OccupancyGrid(np.zeros((6, 6), dtype=bool), 1.0)
    quick = {k: v for k, v in params.items() if k == "corner_cutting"}
    for key in ("ants", "iterations"):
        if key in planner_params(name):
            quick[key] = 2
    t0 = time.perf_counter()
    make_planner(name, **{**params, **quick, "seed": 0}).plan(grid, (0.5, 0.5), (5.5, 4.5))
    return time.perf_counter() - t0
