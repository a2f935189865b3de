"""Is a shipped 20x20 literature map the article's map? A systematic test (issue 13, item 4).

The article (Xiao et al. 2022) does not publish its 20x20 map, but its Tables 1 and 3 report
numbers any candidate map must be consistent with. This module builds every candidate, runs
the planners on the article's tasks and scores each candidate against those numbers.

A candidate is a shipped 20x20 map, one of the 8 orientations of its cells array
(:data:`ORIENTATIONS`), a corner model (diagonal moves past a blocked corner or not) and,
for each of the two tasks, a start/goal convention: the points as printed, or mirrored in y
(y -> height - y, for a MATLAB plot with row 1 at the bottom).

For each candidate and task it computes what the article reports: the grid optimum (A*), the
any-angle optimum (the visibility graph), Theta*, and the best length and the fewest turns
over ``seeds`` seeded runs of each colony planner (:data:`COLONY_RUNS`). The score counts the
article's figures matched (:data:`TABLE1_FIGURES`, :data:`TABLE3_FIGURES`: lengths within
:data:`LENGTH_TOL`, turns exactly) and lists the constraints violated
(:data:`CONSTRAINTS`: no reported length below the optimum it cannot beat).

Choices:
    * The article's "best" turns may be the column best (the fewest turns over the runs) or
      the turns of the shortest run; the article does not say, so a turns figure matches if
      either equals it.
    * The article's ACO row is compared with three readings of traditional ACO (the
      published MATLAB heuristic 1/d_je with tau0 = 1 Q/L_ref or tau0 = 8 absolute as in the
      MATLAB code, and the edge heuristic 1/d_ij of Eq. 1); the reading matching most figures
      counts (ties: the first of :data:`ACO_READINGS`) and is named in the table.
    * [33]'s 28.5563 m is compared with the grid optimum (it is a + b sqrt 2 with a, b whole,
      a grid path's length, and no grid path is shorter than A*'s); its 9 turns are not
      scored (many grid paths have the optimal length). [35] and IACO-DWA are robot
      trajectories: they only bound the any-angle optimum from above.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from typing import Any

import numpy as np

from iacodwa_bench.evaluation import pool_context
from iacodwa_bench.progress import Progress
from iacodwa_bench.reproduce.numbers import PAPER_CLAIMS, PAPER_TABLE1
from iacodwa_gym.maps import OccupancyGrid, list_maps, load_map
from iacodwa_gym.maps.grid import MapMeta
from planners.registry import make_planner

#: The 8 orientations of a cells array (the dihedral group of the square).
ORIENTATIONS: dict[str, Callable[[np.ndarray], np.ndarray]] = {
    "identity": lambda a: a,
    "rot90": lambda a: np.rot90(a, 1),
    "rot180": lambda a: np.rot90(a, 2),
    "rot270": lambda a: np.rot90(a, 3),
    "flipud": np.flipud,
    "fliplr": np.fliplr,
    "transpose": lambda a: a.T,
    "anti-transpose": lambda a: a[::-1, ::-1].T,
}

#: The article's tasks as printed: Table 1 (Section 6.1) and Table 3 (Section 6.3.1), metres.
TASKS: dict[str, tuple[tuple[float, float], tuple[float, float]]] = {
    "table1": ((0.5, 19.5), (19.5, 0.5)),
    "table3": ((1.5, 0.5), (18.5, 18.5)),
}
CONVENTIONS = ("printed", "mirrored")

#: Matching tolerance of a length, metres (the article prints 4 decimals).
LENGTH_TOL = 1e-3

#: Traditional ACO readings: label -> registry overrides.
ACO_READINGS: dict[str, dict[str, Any]] = {
    "aco-goal": {"heuristic": "goal"},
    "aco-goal-tau8": {"heuristic": "goal", "tau0": 8.0, "tau_unit": "absolute"},
    "aco-edge": {"heuristic": "edge"},
}

#: The seeded planners of each task: label -> (registry name, overrides).
COLONY_RUNS: dict[str, dict[str, tuple[str, dict[str, Any]]]] = {
    "table1": {
        **{k: ("aco", v) for k, v in ACO_READINGS.items()},
        "iaco-exp1": ("iaco-exp1", {}),
        "iaco-exp2": ("iaco-exp2", {}),
        "iaco-exp3": ("iaco-exp3", {}),
        "iaco": ("iaco", {}),
    },
    "table3": {
        **{k: ("aco", v) for k, v in ACO_READINGS.items()},
        "iaco": ("iaco", {"R": 0.5}),  # Section 6.3.1: R is 0.5
    },
}
DETERMINISTIC = ("astar", "visibility", "theta")


@dataclass(frozen=True)
class Figure:
    """One figure of the article: the row, what is measured, our planner label(s), value."""

    table: str
    row: str
    metric: str  # "length" or "turns"
    planners: tuple[str, ...]
    value: float


def _table1_figures() -> tuple[Figure, ...]:
    rows = {
        "Experiment 1": ("iaco-exp1",),
        "Experiment 2": ("iaco-exp2",),
        "Experiment 3": ("iaco-exp3",),
        "ACO": tuple(ACO_READINGS),
        "IACO": ("iaco",),
    }
    out = []
    for row, planners in rows.items():
        lengths, turns = PAPER_TABLE1[row][0], PAPER_TABLE1[row][1]
        out.append(Figure("table1", row, "length", planners, lengths[0]))
        out.append(Figure("table1", row, "turns", planners, turns[0]))
    return tuple(out)


#: Table 3 of the article, Section 6.3.1 (best of 20 runs). [33] and [35] are not in
#: :mod:`iacodwa_bench.reproduce.numbers`.
PAPER_TABLE3: dict[str, tuple[float, int]] = {
    "ACO": (PAPER_CLAIMS["table3"]["aco_length"], int(PAPER_CLAIMS["table3"]["aco_turns"])),
    "[33]": (28.5563, 9),
    "[35]": (28.4260, 4),
    "IACO-DWA": (
        PAPER_CLAIMS["table3"]["iacodwa_length"],
        int(PAPER_CLAIMS["table3"]["iacodwa_turns"]),
    ),
}

TABLE1_FIGURES = _table1_figures()
TABLE3_FIGURES = (
    Figure("table3", "ACO", "length", tuple(ACO_READINGS), PAPER_TABLE3["ACO"][0]),
    Figure("table3", "ACO", "turns", tuple(ACO_READINGS), PAPER_TABLE3["ACO"][1]),
    Figure("table3", "[33]", "length", ("astar",), PAPER_TABLE3["[33]"][0]),
)

#: Grid path lengths reported per task (none may be below A*'s optimum) and any-angle or
#: trajectory lengths (none may be below the visibility graph's optimum).
_T1_GRID = [
    PAPER_TABLE1[r][0][k]
    for r in ("Experiment 1", "Experiment 2", "Experiment 3", "ACO")
    for k in (0, 1)
]
CONSTRAINTS: dict[str, tuple[str, str, float]] = {
    "T1 grid": ("table1", "astar", min(_T1_GRID)),
    "T1 any-angle": ("table1", "visibility", min(PAPER_TABLE1["IACO"][0][:2])),
    "T3 grid": ("table3", "astar", min(PAPER_TABLE3["ACO"][0], PAPER_TABLE3["[33]"][0])),
    "T3 any-angle": (
        "table3",
        "visibility",
        min(PAPER_TABLE3["[35]"][0], PAPER_TABLE3["IACO-DWA"][0]),
    ),
}

#: Distinct article lengths looked for among every run of a task ("seen").
SEEN_LENGTHS: dict[str, tuple[float, ...]] = {
    "table1": tuple(sorted({v for r in PAPER_TABLE1.values() for v in r[0][:2]})),
    "table3": (PAPER_TABLE3["ACO"][0], PAPER_TABLE3["[33]"][0]),
}


# --------------------------------------------------------------------- candidates
def orient(cells: np.ndarray, orientation: str) -> np.ndarray:
    """``cells`` in ``orientation`` (a key of :data:`ORIENTATIONS`), as a new C array."""
    return np.ascontiguousarray(ORIENTATIONS[orientation](np.asarray(cells)))


def twin(orientation: str) -> str:
    """The orientation T' with T'(a) = flipud(T(a)): the y-mirrored points on T are the
    printed points on T' mirrored, so the two candidates are the same query up to a
    reflection (same optima; the colonies differ only by their random draws)."""
    probe = np.arange(6).reshape(3, 2)
    target = np.flipud(orient(probe, orientation))
    return next(
        k
        for k in ORIENTATIONS
        if orient(probe, k).shape == target.shape and (orient(probe, k) == target).all()
    )


def task_points(
    task: str, convention: str, height: float = 20.0
) -> tuple[tuple[float, float], tuple[float, float]]:
    """The start and goal of ``task`` under ``convention`` ("mirrored": y -> height - y)."""
    s, g = TASKS[task]
    if convention == "mirrored":
        return (s[0], height - s[1]), (g[0], height - g[1])
    if convention != "printed":
        raise ValueError(f"convention must be one of {CONVENTIONS}, got {convention!r}")
    return s, g


def candidate_grid(map_name: str, orientation: str) -> OccupancyGrid:
    """The shipped map ``map_name`` in ``orientation``, named ``"<map>/<orientation>"``."""
    src = load_map(map_name)
    meta = MapMeta(
        name=f"{map_name}/{orientation}",
        source=f"{orientation} of the cells of {map_name}",
        licence=src.meta.licence,
    )
    return OccupancyGrid(orient(src.cells, orientation), resolution=1.0, meta=meta)


def candidate_maps() -> list[dict[str, str]]:
    """The shipped 20x20 maps: name, role ("literature" or "control": made or generated by
    this project), source, and the maps skipped as a re-oriented copy of an earlier one."""
    out: list[dict[str, str]] = []
    kept: list[tuple[str, OccupancyGrid]] = []
    for name in list_maps():
        grid = load_map(name)
        if grid.shape != (20, 20):
            continue
        copy_of = next(
            (
                f"{k}/{o}"
                for k, g in kept
                for o in ORIENTATIONS
                if (orient(g.cells, o) == grid.cells).all()
            ),
            "",
        )
        src = " ".join(grid.meta.source.split())
        made = "iacodwa-gym" in src or src.startswith("generated")
        out.append(
            {
                "map": name,
                "role": "control" if made else "literature",
                "source": src,
                "copy_of": copy_of,
            }
        )
        if not copy_of:
            kept.append((name, grid))
    return out


@dataclass(frozen=True)
class Job:
    """One (map, orientation, corner model, task, convention) to evaluate."""

    map_name: str
    orientation: str
    corner_cutting: bool
    task: str
    convention: str
    seeds: int


def jobs_for(maps: Iterable[str], seeds: int) -> list[Job]:
    """Every job of ``maps``: 8 orientations x 2 corner models x 2 tasks x 2 conventions."""
    return [
        Job(m, o, cc, t, c, seeds)
        for m in maps
        for o in ORIENTATIONS
        for cc in (False, True)
        for t in TASKS
        for c in CONVENTIONS
    ]


def _summary(results: list[Any]) -> dict[str, Any]:
    found = [r for r in results if r.found]
    lengths = [round(float(r.length), 4) for r in found]
    best = min(lengths) if lengths else None
    return {
        "runs": len(results),
        "found": len(found),
        "best": best,
        "best_hits": sum(abs(v - best) <= LENGTH_TOL for v in lengths) if found else 0,
        "turns_best": min(int(r.turns) for r in found) if found else None,
        "turns_at_best": min(int(r.turns) for r, v in zip(found, lengths) if v == best)
        if found
        else None,
        "lengths": sorted(set(lengths)),
    }


def evaluate_job(job: Job) -> dict[str, Any]:
    """Run the planners of ``job``'s task; a JSON-ready record (``status`` "ok", or why the
    query was skipped: "start blocked", "goal blocked", "not connected")."""
    grid = candidate_grid(job.map_name, job.orientation)
    start, goal = task_points(job.task, job.convention, grid.height)
    rec: dict[str, Any] = {
        "map": job.map_name,
        "orientation": job.orientation,
        "corner_cutting": job.corner_cutting,
        "task": job.task,
        "convention": job.convention,
        "start": list(start),
        "goal": list(goal),
        "status": "ok",
        "planners": {},
    }
    for label, p in (("start", start), ("goal", goal)):
        if bool(grid.is_blocked(np.asarray(p))):
            rec["status"] = f"{label} blocked"
            return rec
    if not grid.connected(np.asarray(start), np.asarray(goal), job.corner_cutting):
        rec["status"] = "not connected"
        return rec
    cc = job.corner_cutting
    for name in DETERMINISTIC:
        rec["planners"][name] = _summary(
            [make_planner(name, corner_cutting=cc).plan(grid, start, goal)]
        )
    for label, (name, kw) in COLONY_RUNS[job.task].items():
        runs = [
            make_planner(name, seed=s, corner_cutting=cc, **kw).plan(grid, start, goal)
            for s in range(job.seeds)
        ]
        rec["planners"][label] = _summary(runs)
    return rec


def run_jobs(jobs: list[Job], workers: int = 1, progress: bool = True) -> list[dict[str, Any]]:
    """:func:`evaluate_job` of every job, in a pool of ``workers`` processes (1: in-process);
    progress on stderr."""
    out: list[dict[str, Any]] = []
    with Progress(len(jobs), "map hypothesis jobs", enabled=progress) as prog:
        if workers <= 1:
            for job in jobs:
                out.append(evaluate_job(job))
                prog.update(note=f"{job.map_name}/{job.orientation}")
        else:
            with ProcessPoolExecutor(max_workers=workers, mp_context=pool_context()) as pool:
                for job, rec in zip(jobs, pool.map(evaluate_job, jobs)):
                    out.append(rec)
                    prog.update(note=f"{job.map_name}/{job.orientation}")
    return out


# --------------------------------------------------------------------- scoring
def _value(planner: dict[str, Any], metric: str) -> float | None:
    return planner["best"] if metric == "length" else planner["turns_best"]


def _matches(fig: Figure, planner: dict[str, Any]) -> bool:
    v = _value(planner, fig.metric)
    if v is None:
        return False
    if fig.metric == "length":
        return abs(v - fig.value) <= LENGTH_TOL
    return fig.value in (v, planner["turns_at_best"])


def score_task(rec: dict[str, Any], figures: Iterable[Figure]) -> dict[str, Any]:
    """The article's figures of one task record matched: ``{"matched": [row metric, ...],
    "aco": the ACO reading used, "seen": [article lengths among any run]}``."""
    figures = tuple(figures)
    if rec["status"] != "ok":
        return {"matched": [], "aco": "", "seen": []}
    pl = rec["planners"]
    aco_figs = [f for f in figures if f.row == "ACO"]
    aco = max(ACO_READINGS, key=lambda r: sum(_matches(f, pl[r]) for f in aco_figs))
    matched = []
    for f in figures:
        label = aco if f.row == "ACO" else f.planners[0]
        if _matches(f, pl[label]):
            matched.append(f"{f.row} {f.metric}")
    every = {v for p in pl.values() for v in p["lengths"]}
    seen = [v for v in SEEN_LENGTHS[rec["task"]] if any(abs(v - w) <= LENGTH_TOL for w in every)]
    return {"matched": matched, "aco": aco, "seen": seen}


def violations(recs: dict[str, dict[str, Any]], tasks: tuple[str, ...] = tuple(TASKS)) -> list[str]:
    """Constraints of :data:`CONSTRAINTS` on ``tasks`` violated by the task records
    ``{task: record}`` (a skipped query violates "<task> query")."""
    out = [f"{t} query: {recs[t]['status']}" for t in tasks if recs[t]["status"] != "ok"]
    for name, (task, planner, bound) in CONSTRAINTS.items():
        if task not in tasks or recs[task]["status"] != "ok":
            continue
        opt = recs[task]["planners"][planner]["best"]
        if opt is None or opt > bound + LENGTH_TOL:
            out.append(name)
    return out


def score_candidates(records: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Combine task records into candidates and score them, sorted: candidates without a
    violation first, then by score (figures matched), then by article lengths seen.

    A candidate is a map and orientation with, for each task, a corner model and a
    convention (Table 3 comes from the fusion experiment, possibly other code than Table
    1's gradient experiment, so the two may differ; ``same_corners`` says whether they do).
    """
    by_key = {
        (r["map"], r["orientation"], r["task"], r["corner_cutting"], r["convention"]): r
        for r in records
    }
    order = list(ORIENTATIONS)
    grids = sorted({k[:2] for k in by_key}, key=lambda k: (k[0], order.index(k[1])))
    setups = [(cc, conv) for cc in (False, True) for conv in CONVENTIONS]
    out = []
    for m, o in grids:
        for cc1, c1 in setups:
            for cc3, c3 in setups:
                t1, t3 = by_key[(m, o, "table1", cc1, c1)], by_key[(m, o, "table3", cc3, c3)]
                s1, s3 = score_task(t1, TABLE1_FIGURES), score_task(t3, TABLE3_FIGURES)
                out.append(
                    {
                        "map": m,
                        "orientation": o,
                        "cc1": cc1,
                        "t1": c1,
                        "cc3": cc3,
                        "t3": c3,
                        "same_corners": cc1 == cc3,
                        "twin": twin(o),
                        "table1": t1,
                        "table3": t3,
                        "s1": s1,
                        "s3": s3,
                        "score": len(s1["matched"]) + len(s3["matched"]),
                        "seen": len(s1["seen"]) + len(s3["seen"]),
                        "violations": violations({"table1": t1, "table3": t3}),
                    }
                )
    out.sort(key=lambda c: (bool(c["violations"]), -c["score"], -c["seen"]))
    return out


def fits(c: dict[str, Any]) -> bool:
    """The fit rule: no violated constraint and most (over half) of Table 1's figures."""
    return not c["violations"] and 2 * len(c["s1"]["matched"]) > len(TABLE1_FIGURES)
