"""Quality and speed of the global planners as JSON: ``python scripts/bench_planners.py``.

On ``aco_classic_20x20`` and ``paper_50x50`` (their shipped start and goal), 20 seeded runs of
each ant colony planner (seeds 0..19, 50 ants x 100 iterations), with and without corner
cutting, against the exact any-angle shortest path (``visibility``), Theta* and A*; the
comparisons of the article's Table 1 (IACO against the traditional ACO, best against best as
the article computes them, and mean against mean); every path checked for collisions; the
median planning time after a warm-up run; how few turns a path can have at all
(``turns_front``, ``fewest_bends``). Then A* against the optimal lengths of every Moving AI
scenario file in ``../shared/benchmarks/movingai`` (100 evenly spaced lines per file;
``--movingai-lines 0`` checks every line) and Theta* against A*. ``--quick`` (or
``run(quick=True)``) does 3 seeds, one corner-cutting setting and 5 lines per file.
"""

from __future__ import annotations

import math
import time
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np

from iacodwa_bench.evaluation import EpisodeSpec
from iacodwa_bench.runner import RunOptions
from iacodwa_bench.summary import stats
from iacodwa_gym.env import resolve_map
from iacodwa_gym.maps import OccupancyGrid, load_map
from iacodwa_gym.maps.io import read_scen
from planners.grid_search import fewest_bends, turns_front
from planners.registry import make_planner

MAPS = ("aco_classic_20x20", "paper_50x50")
COLONIES = ("aco", "iaco-exp1", "iaco-exp2", "iaco-exp3", "iaco", "iaco-taut")
REFERENCES = ("visibility", "theta", "astar", "astar-key")
ROOT = Path(__file__).resolve().parents[1]
SHARED = ROOT.parent / "shared" / "benchmarks" / "movingai"
# The scenario lines each Moving AI map is checked on by default (``--movingai-lines``).
MOVINGAI_LINES = 100


def collision_free(grid: OccupancyGrid, path: np.ndarray, corner_cutting: bool) -> bool:
    """Exact line of sight, and dense samples off grid lines."""
    if len(path) < 2:
        return True
    if not grid.polyline_free(path, corner_cutting):
        return False
    dense = np.concatenate(
        [np.linspace(p, q, 64) for p, q in zip(path[:-1], path[1:], strict=True)]
    )
    off_lines = dense[~np.isclose(np.mod(dense, grid.resolution), 0.0, atol=1e-9).any(axis=1)]
    return not grid.is_blocked(off_lines).any()


def _grid_convergence(history: np.ndarray) -> int:
    h = np.asarray(history, dtype=float)
    return int(np.argmax(h <= h[-1] + 1e-9)) + 1


def _reduction(base: float, new: float) -> float:
    return float((base - new) / base) if base else 0.0


#: The kinds of this benchmark's rows in a results store (part of their keys).
PLAN_KIND = "plan"
MOVINGAI_KIND = "movingai-check"


@cache
def _warmed_up(planner: str, name: str, corner_cutting: bool) -> bool:
    """Plan once (seed 0) in this process, so that no timed run pays the compilation."""
    grid = load_map(name)
    make_planner(planner, seed=0, corner_cutting=corner_cutting).plan(
        grid, grid.meta.start, grid.meta.goal
    )
    return True


def plan_row(spec: EpisodeSpec) -> dict[str, Any]:
    """One seeded run of the planner ``spec.policy`` on the shipped map ``spec.env_kwargs
    ["map"]`` (its start and goal), after a warm-up in this process: the runner's episode
    function for the rows of kind :data:`PLAN_KIND`."""
    grid = resolve_map(spec.env_kwargs["map"])  # the worker gives a named map loaded once
    cc = bool(spec.policy_kwargs["corner_cutting"])
    _warmed_up(spec.policy, grid.meta.name, cc)
    planner = make_planner(spec.policy, seed=spec.seed, corner_cutting=cc)
    r = planner.plan(grid, grid.meta.start, grid.meta.goal)
    return {
        "policy": spec.policy,
        "seed": spec.seed,
        "found": bool(r.found),
        "length": float(r.length),
        "grid_length": float(r.history[-1]) if r.found else math.nan,
        "turns": int(r.turns),
        "iterations_to_best": int(r.iterations_to_best),
        "grid_iterations_to_best": _grid_convergence(r.history) if r.found else -1,
        "time_s": float(r.time_s),
        "collision_free": bool(r.found and collision_free(grid, r.path, cc)),
    }


def bench_map(
    name: str, seeds: int, corner_cutting: bool, opts: RunOptions | None = None
) -> dict[str, Any]:
    """Every reference and every ant colony on the shipped map ``name`` (its start and goal):
    lengths, turns, times, collision checks, comparisons and targets. The colonies' seeded
    runs go through the runner with ``opts`` (default: this process, nothing stored)."""
    grid = load_map(name)
    start, goal = grid.meta.start, grid.meta.goal
    out: dict[str, Any] = {
        "map": name,
        "start": start,
        "goal": goal,
        "corner_cutting": corner_cutting,
        "seeds": seeds,
        "reference": {},
    }
    for ref in REFERENCES:
        r = make_planner(ref, corner_cutting=corner_cutting).plan(grid, start, goal)
        t0 = time.perf_counter()
        r = make_planner(ref, corner_cutting=corner_cutting).plan(grid, start, goal)
        out["reference"][ref] = {
            "length": r.length,
            "turns": r.turns,
            "time_s": time.perf_counter() - t0,
            "collision_free": collision_free(grid, r.path, corner_cutting),
        }
    exact = out["reference"]["visibility"]["length"]
    theta_turns = out["reference"]["theta"]["turns"]
    front = turns_front(grid, start, goal, corner_cutting)
    out["turns_front"] = {str(k): v for k, v in front.items()}
    # The fewest turns a corner-bending path within the mean-length target (5 %) can have.
    out["fewest_turns_within_5pct"] = min(k for k, v in front.items() if v <= 1.05 * exact)
    out["fewest_bends"] = fewest_bends(grid, start, goal, corner_cutting)
    specs = [
        EpisodeSpec(planner, s, {"map": name}, {"corner_cutting": corner_cutting})
        for planner in COLONIES
        for s in range(seeds)
    ]
    rows = (opts or RunOptions()).play(specs, episode_fn=plan_row, kind=PLAN_KIND)
    colonies: dict[str, Any] = {}
    for i, planner in enumerate(COLONIES):
        found = [r for r in rows[i * seeds : (i + 1) * seeds] if r["found"]]
        lengths = [r["length"] for r in found]
        colonies[planner] = {
            "found": len(found),
            "length": stats(lengths),
            "grid_length": stats([r["grid_length"] for r in found]),
            "turns": stats([r["turns"] for r in found]),
            "iterations_to_best": stats([r["iterations_to_best"] for r in found]),
            # The first iteration whose best-so-far grid length equals the final one (the
            # colony's own convergence; iterations_to_best is that of the returned path).
            "grid_iterations_to_best": stats([r["grid_iterations_to_best"] for r in found]),
            "time_s": {
                **stats([r["time_s"] for r in found]),
                "median": float(np.median([r["time_s"] for r in found])),
            },
            "length_over_exact": {
                "best": min(lengths) / exact - 1,
                "mean": float(np.mean(lengths)) / exact - 1,
            },
            "runs_with_no_more_turns_than_theta": int(
                sum(r["turns"] <= theta_turns for r in found)
            ),
            "collision_free_runs": (free := sum(r["collision_free"] for r in found)),
            "all_collision_free": free == len(found),
        }
    out["planners"] = colonies
    aco = colonies["aco"]
    comparisons = {}
    for planner in ("iaco", "iaco-taut"):
        c = colonies[planner]
        comparisons[f"{planner}_vs_aco"] = {
            stat: {
                "length_reduction": _reduction(aco["length"][stat], c["length"][stat]),
                "turns_reduction": _reduction(aco["turns"][stat], c["turns"][stat]),
                "iterations_reduction": _reduction(
                    aco["iterations_to_best"][stat], c["iterations_to_best"][stat]
                ),
            }
            for stat in ("best", "mean")
        }
    out["comparisons"] = comparisons
    out["targets"] = targets_of(
        colonies, comparisons, exact, theta_turns, grid.shape, out["fewest_turns_within_5pct"]
    )
    return out


def _target(measured: float, op: str, limit: float, unit: str = "") -> dict[str, Any]:
    met = measured <= limit + 1e-12 if op == "<=" else measured >= limit - 1e-12
    return {"measured": measured, "target": f"{op} {limit:g}{unit}", "pass": bool(met)}


def targets_of(
    colonies: dict[str, Any],
    comparisons: dict[str, Any],
    exact: float,
    theta_turns: int,
    shape: tuple[int, int],
    fewest_turns: int,
) -> dict[str, Any]:
    """Every quality target of the issue, measured against its threshold, per IACO variant.

    The reductions against ACO compare the best of the runs with the best, as the article's
    Table 1 does (its 10.6 %, 62.5 % and 85.2 % are 1 - 28.6595/32.0416, 1 - 3/8 and 1 - 4/27,
    all from the Best columns); the mean-vs-mean reductions stay in ``comparisons``, as
    information. A turns target is marked ``feasible: False`` where it asks for fewer turns than
    any corner-bending path within 5 % of the exact length has (``fewest_turns``, see
    :func:`turns_front`): a path returned by key nodes cannot meet it and the length targets
    together."""
    limit = 0.05 if shape == (20, 20) else 0.3
    targets: dict[str, Any] = {}
    for planner in ("iaco", "iaco-taut"):
        c = colonies[planner]
        best = comparisons[f"{planner}_vs_aco"]["best"]
        targets[planner] = {
            "best_length_over_exact": _target(c["length_over_exact"]["best"], "<=", 0.02),
            "mean_length_over_exact": _target(c["length_over_exact"]["mean"], "<=", 0.05),
            "best_turns_vs_theta": _target(c["turns"]["best"], "<=", theta_turns),
            "mean_turns_vs_theta": _target(c["turns"]["mean"], "<=", theta_turns),
            "collision_free_runs": _target(
                c["found"] - c["collision_free_runs"], "<=", 0, " colliding runs"
            ),
            "length_reduction_vs_aco_best": _target(best["length_reduction"], ">=", 0.10),
            "turns_reduction_vs_aco_best": _target(best["turns_reduction"], ">=", 0.60),
            "iterations_reduction_vs_aco_best": _target(best["iterations_reduction"], ">=", 0.80),
            "median_time_s": _target(c["time_s"]["median"], "<=", limit, " s"),
        }
        need = (1 - 0.60) * colonies["aco"]["turns"]["best"]
        targets[planner]["turns_reduction_vs_aco_best"]["feasible"] = fewest_turns <= need
        targets[planner]["all_pass"] = all(v["pass"] for v in targets[planner].values())
    return targets


def scenario_files() -> list[tuple[Path, Path]]:
    """Every ``.scen`` file under ``../shared/benchmarks/movingai`` with the map it names."""
    pairs = []
    for scen in sorted(SHARED.rglob("*.scen")):
        first = read_scen(scen)[0]
        pairs.append((scen.parent / first.map_name, scen))
    return pairs


def check_scenarios(map_path: OccupancyGrid | Path, scen_path: Path, lines: int) -> dict[str, Any]:
    """A* against a scenario file's optimal lengths, and Theta* against A*, on ``lines`` evenly
    spaced lines of the file (0: every line); the map as its file or already loaded."""
    grid = resolve_map(map_path)
    scen = read_scen(scen_path)
    sample = scen if lines <= 0 else scen[:: max(1, len(scen) // lines)][:lines]
    astar, theta = make_planner("astar"), make_planner("theta")
    worst_err, not_found, theta_longer, t_a, t_t = 0.0, 0, 0, 0.0, 0.0
    ratios = []
    for sc in sample:
        s, g = sc.start_goal_m(grid)
        a = astar.plan(grid, s, g)
        t = theta.plan(grid, s, g)
        t_a += a.time_s
        t_t += t.time_s
        if not a.found:
            not_found += 1
            continue
        worst_err = max(worst_err, abs(a.length - sc.optimal_length))
        theta_longer += int(not t.found or t.length > a.length + 1e-9)
        if sc.optimal_length > 0:
            ratios.append(t.length / sc.optimal_length)
    return {
        "scenario_file": f"{scen_path.parent.name}/{scen_path.name}",
        "map_shape": list(grid.shape),
        "lines": len(sample),
        "lines_in_file": len(scen),
        "astar_not_found": not_found,
        "astar_max_abs_error": worst_err,
        "astar_exact": not_found == 0 and worst_err <= 1e-6,
        "theta_longer_than_astar": theta_longer,
        "theta_over_optimal_mean": float(np.mean(ratios)) if ratios else None,
        "astar_mean_time_s": t_a / max(len(sample), 1),
        "theta_mean_time_s": t_t / max(len(sample), 1),
    }


def scenario_row(spec: EpisodeSpec) -> dict[str, Any]:
    """:func:`check_scenarios` of ``spec.env_kwargs`` (``map``, ``scenarios``, ``lines``):
    the runner's episode function for the rows of kind :data:`MOVINGAI_KIND`."""
    kw = spec.env_kwargs
    return check_scenarios(kw["map"], Path(kw["scenarios"]), int(kw["lines"]))


def bench_movingai(lines_per_map: int, opts: RunOptions | None = None) -> dict[str, Any]:
    """:func:`check_scenarios` on every scenario file of the shared Moving AI data, one row
    per file through the runner with ``opts`` (default: this process, nothing stored)."""
    if not SHARED.is_dir():
        return {"skipped": f"{SHARED} not present"}
    specs = [
        EpisodeSpec("astar+theta", 0, {"map": str(m), "scenarios": str(s), "lines": lines_per_map})
        for m, s in scenario_files()
    ]
    results = (opts or RunOptions()).play(specs, episode_fn=scenario_row, kind=MOVINGAI_KIND)
    out: dict[str, Any] = {
        Path(r["scenario_file"]).name.removesuffix(".scen").removesuffix(".map"): r for r in results
    }
    out["all_exact"] = all(r["astar_exact"] for r in results)
    out["theta_never_longer"] = all(r["theta_longer_than_astar"] == 0 for r in results)
    out["lines_checked"] = sum(r["lines"] for r in results)
    return out


def run(
    quick: bool = False,
    movingai_lines: int = MOVINGAI_LINES,
    opts: RunOptions | None = None,
) -> dict[str, Any]:
    """All figures as a JSON-ready dict (``quick``: 3 seeds, no corner cutting, 5 lines per
    scenario file; ``movingai_lines`` 0: every line), the runs through the runner with
    ``opts`` (``workers``, ``store``, ...; default: this process, nothing stored)."""
    seeds = 3 if quick else 20
    t0 = time.perf_counter()
    settings = [(cc, name) for cc in ((False,) if quick else (False, True)) for name in MAPS]
    maps = [bench_map(name, seeds, cc, opts) for cc, name in settings]
    summary = [
        f"{m['map']} cc={m['corner_cutting']} {p} {k}: {v['measured']:.4g} (target {v['target']})"
        f" {'PASS' if v['pass'] else 'FAIL'}"
        + ("" if v.get("feasible", True) else " (no corner-bending path meets it within 5%)")
        for m in maps
        for p, tv in m["targets"].items()
        for k, v in tv.items()
        if k != "all_pass"
    ]
    return {
        "targets_summary": summary,
        "maps": maps,
        "movingai": bench_movingai(5 if quick else movingai_lines, opts),
        "wall_time_s": time.perf_counter() - t0,
        "note": "lengths in metres; 'best'/'worst' are the min/max over seeded runs;"
        " reductions are (aco - iaco) / aco",
    }
