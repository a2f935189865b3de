"""The article's experiments redone on this project's maps, and quality runs on third-party data.

``python scripts/reproduce_paper.py`` is the command line; everything it does lives here:

* :func:`gradient_experiment` -- Table 1 and Figures 6-7 (Section 6.1): the gradient steps
  Experiment 1-3, ACO and IACO, with A* and Theta* as modern references, ``runs`` seeded runs
  each on ``aco_classic_20x20``.
* :func:`dwa_experiment` -- Section 6.2 (Figures 3/8 and 4/9): traditional DWA against the
  improved obstacle term (Eq. 24) and the key-node term (Eq. 25) on ``paper_env2_20x20``,
  closed loop with :func:`planners.dwa.simulate` and the article's robot (Table 2).
* :func:`fusion_experiment` -- Tables 3-4 and Figures 10-11 (Section 6.3): DWA, ACO, the
  ACO-DWA fusion stand-in, IACO-DWA and A*-DWA played in IndoorAGV-v0.
* :func:`headline_claims` -- the abstract's 9.9 / 14.1 % shorter paths and 60.0 / 54.8 % fewer
  turns against ACO, ours beside them.
* :func:`movingai_quality` -- global planners on Moving AI scenarios (ratio to the octile
  optimum of the ``.scen`` files).
* :func:`barn_quality` -- the policies on the BARN worlds (success, collisions, BARN score).

Choices where the article (or the issue) leaves room are marked "choice:" and listed in
docs/REPRODUCTION.md with their reasons.
"""

from __future__ import annotations

import csv
import dataclasses
import json
import math
import platform
import re
import subprocess
import sys
import time
import warnings
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from iacodwa_gym.maps import MapMeta, OccupancyGrid
from iacodwa_gym.metrics import clearance, count_turns, path_length, path_metrics, smoothness
from planners.evaluation import to_json

__all__ = [
    "BARN_GOAL",
    "BARN_START",
    "DWA_VARIANTS",
    "FUSION_ROWS",
    "IACODWA_PLANNER",
    "PAPER_CLAIMS",
    "PARTS",
    "ReproConfig",
    "TABLE1_ROWS",
    "barn_quality",
    "barn_score",
    "barn_world",
    "dwa_experiment",
    "fill_doc_blocks",
    "fill_docs_from_tables",
    "fusion_experiment",
    "gradient_experiment",
    "headline_claims",
    "iacodwa_planner",
    "markdown_table",
    "movingai_quality",
    "reproduce",
    "speed_benchmark",
    "speed_markdown",
]

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_SHARED = ROOT.parent / "shared"
PARTS = ("speed", "table1", "dwa", "fusion", "movingai", "barn")

# --------------------------------------------------------------------- the article's numbers
#: Quoted from the article (Xiao et al. 2022): the abstract and Sections 6.3.1-6.3.2. The
#: "vs [35]" values are computed from Tables 3-4 (the text gives 3.1 % for the 20x20 map).
PAPER_CLAIMS: dict[str, dict[str, float]] = {
    "table3": {
        "length_vs_aco_pct": 9.9,
        "turns_vs_aco_pct": 60.0,
        "length_vs_fusion35_pct": 3.1,
        "aco_length": 30.5563,
        "aco_turns": 10,
        "iacodwa_length": 27.5460,
        "iacodwa_turns": 4,
    },
    "table4": {
        "length_vs_aco_pct": 14.1,
        "turns_vs_aco_pct": 54.8,
        "length_vs_fusion35_pct": 100.0 * (64.7160 - 63.6731) / 64.7160,
        "aco_length": 74.1543,
        "aco_turns": 31,
        "iacodwa_length": 63.6731,
        "iacodwa_turns": 14,
    },
}

#: Table 1 of the article (its own 20x20 map, not public): best / worst / mean.
PAPER_TABLE1: dict[str, tuple[tuple[float, float, float], ...]] = {
    "Experiment 1": (
        (30.6274, 32.6274, 31.4528),
        (7, 14, 9),
        (24, 34, 26),
        (7.3519, 8.1519, 7.7435),
    ),
    "Experiment 2": (
        (30.3848, 32.0416, 30.7660),
        (5, 9, 5),
        (21, 30, 22),
        (8.1400, 8.5116, 8.4083),
    ),
    "Experiment 3": ((29.7990, 29.7990, 29.7990), (4, 4, 4), (4, 10, 7), (4.5592, 5.4723, 4.8123)),
    "ACO": ((32.0416, 36.4558, 32.9850), (8, 16, 11), (27, 40, 32), (10.0538, 12.2822, 10.7681)),
    "IACO": ((28.6595, 28.6595, 28.6595), (3, 3, 3), (4, 9, 6), (8.2838, 9.7868, 8.8456)),
}

# --------------------------------------------------------------------- experiment set-up
#: Table 1 rows: label, planner registry name.
TABLE1_ROWS: tuple[tuple[str, str], ...] = (
    ("Experiment 1", "iaco-exp1"),
    ("Experiment 2", "iaco-exp2"),
    ("Experiment 3", "iaco-exp3"),
    ("ACO", "aco"),
    ("IACO", "iaco"),
    ("A*", "astar"),
    ("Theta*", "theta"),
)

#: Stands for the global planner (and its parameters) of the ``iacodwa`` fusion preset.
IACODWA_PLANNER = "<iacodwa planner>"

#: Tables 3-4 rows: label, kind ("policy" played in the env or "planner": the global path
#: scored with path_metrics), registry name, registry parameters.
FUSION_ROWS: tuple[tuple[str, str, str, dict[str, Any]], ...] = (
    ("DWA", "policy", "dwa", {}),
    ("ACO", "planner", "aco", {}),
    # The global planner of the iacodwa preset (planners/fusion.py), whatever it is.
    ("IACO (global path)", "planner", IACODWA_PLANNER, {}),
    ("ACO-DWA ([35] stand-in)", "policy", "acodwa", {}),
    ("IACO-DWA", "policy", "iacodwa", {}),
    ("A*-DWA", "policy", "astar-dwa", {}),
)

#: Section 6.2 variants: label, DWAConfig overrides, whether the robot tracks the key nodes
#: of an IACO global path.
DWA_VARIANTS: tuple[tuple[str, dict[str, Any], bool], ...] = (
    ("DWA (Eq. 23)", {"improved": False}, False),
    ("DWA + Iodist (Eq. 24)", {"improved": True, "epsilon": 0.0}, False),
    ("IDWA on key nodes, no sgdist", {"improved": True, "epsilon": 0.0}, True),
    ("IDWA (Eq. 26, with sgdist)", {"improved": True}, True),
)

#: Section 6.2 tasks of paper_env2_20x20: task name -> the article's figures.
DWA_TASKS: dict[str, str] = {
    "detour": "Figures 3 and 8 (start (2.5, 0.5), goal (17.5, 11.5))",
    "goal_near_obstacle": "Figures 4 and 9 (start (2.5, 0.5), goal (9.5, 12.5))",
}

GOAL_TOLERANCE = 0.05  # metres: Section 6.2, "less than 0.05 m"
NEAR_GOAL = 0.2  # metres: "came near the goal" column of Tables 3-4 (the env's default tolerance)


def iacodwa_planner() -> tuple[str, dict[str, Any]]:
    """The registry name and parameters of the ``iacodwa`` preset's global planner."""
    from planners.fusion import PRESETS

    preset = PRESETS["iacodwa"]
    return str(preset.planner), dict(preset.planner_params)


# BARN (shared/benchmarks/barn/README.md).
BARN_RES = 0.15  # metres per cell
BARN_START = (-2.25, 3.0, 1.57)  # x, y metres; heading radians (+y)
BARN_GOAL = (-2.25, 13.0)
BARN_GOAL_RADIUS = 1.0  # metres
BARN_TIME_LIMIT = 100.0  # seconds
# Extra BARN rows: a preset with FusionConfig overrides, under "preset, field" labels.
BARN_VARIANTS: dict[str, tuple[str, dict[str, Any]]] = {
    f"{name}, switch_needs_sight": (name, {"switch_needs_sight": True})
    for name in ("acodwa", "iacodwa")
}
BARN_CHALLENGE_SPEED = 2.0  # m/s, the speed the challenge's score uses for its robot
BARN_CONTAINMENT_ROWS = 33  # grid columns before column 0 in the dataset's pgm
BARN_AFTER_ROWS = 30  # free columns added after column 29 so the goal lies on the map

MOVINGAI_MAPF = (
    "room-32-32-4",
    "maze-32-32-2",
    "random-32-32-20",
    "random-64-64-20",
    "room-64-64-8",
    "den312d",
    "warehouse-10-20-10-2-1",
    "Berlin_1_256",
)
MOVINGAI_GRID = (
    "arena2",
    "8room_000",
    "maze512-1-0",
    "random512-10-0",
    "Berlin_0_512",
    "AR0011SR",
)
#: choice: the ant colonies run on maps of at most this many cells (50 ants x 100
#: iterations on a 512 x 512 map would take hours on the CI machine).
ACO_MAX_CELLS = 64 * 64 * 2


@dataclass(frozen=True)
class ReproConfig:
    """What :func:`reproduce` runs.

    Attributes:
        out: output folder; tables go to ``out/tables``, figures to ``out/figures``.
        runs: seeded runs per row (the article: 20); None: 20, or 2-3 with ``quick``.
        seed: run i uses seed ``seed + i``.
        workers: processes for the episodes (1 = serial). Table 1's timings always run
            serially.
        quick: CI mode: a few runs per row and small maps.
        shared: the folder holding ``benchmarks/`` (Moving AI, BARN); None: the ``shared``
            folder beside the repository. The quality parts are skipped if it is absent.
        parts: which parts to run, a subset of ``PARTS``.
        command: the command line to print above each table.
        progress: print one line per finished part to stderr.
    """

    out: Path = Path("docs")
    runs: int | None = None
    seed: int = 0
    workers: int = 1
    quick: bool = False
    shared: Path | None = None
    parts: tuple[str, ...] = PARTS
    command: str = "python scripts/reproduce_paper.py"
    progress: bool = True

    def __post_init__(self) -> None:
        object.__setattr__(self, "out", Path(self.out))
        if self.shared is not None:
            object.__setattr__(self, "shared", Path(self.shared))
        if self.runs is not None and (
            isinstance(self.runs, bool) or not isinstance(self.runs, int) or self.runs < 1
        ):
            raise ValueError(f"ReproConfig.runs must be a positive integer, got {self.runs!r}")
        for name in ("seed", "workers"):
            value = getattr(self, name)
            low = 0 if name == "seed" else 1
            if isinstance(value, bool) or not isinstance(value, int) or value < low:
                raise ValueError(f"ReproConfig.{name} must be an integer >= {low}, got {value!r}")
        unknown = sorted(set(self.parts) - set(PARTS))
        if unknown:
            raise ValueError(f"ReproConfig.parts: unknown part(s) {unknown}; valid: {list(PARTS)}")

    def n_runs(self, full: int = 20, quick: int = 2) -> int:
        """Runs per row: ``runs`` if given, else ``quick`` in quick mode, else ``full``."""
        if self.runs is not None:
            return self.runs
        return quick if self.quick else full

    @property
    def shared_dir(self) -> Path:
        return DEFAULT_SHARED if self.shared is None else self.shared


# --------------------------------------------------------------------- small helpers
def _parallel_map(fn: Callable[[Any], Any], items: Sequence[Any], workers: int) -> list[Any]:
    """``[fn(x) for x in items]``, in ``workers`` processes when > 1 (order kept)."""
    if workers <= 1 or len(items) <= 1:
        return [fn(x) for x in items]
    with ProcessPoolExecutor(max_workers=min(workers, len(items))) as pool:
        return list(pool.map(fn, items))


def _stats(values: Iterable[float], larger_better: bool = False) -> dict[str, float | None]:
    """Best / worst / mean of finite values (None when there are none)."""
    v = np.array([x for x in values if x is not None and math.isfinite(float(x))], dtype=float)
    if len(v) == 0:
        return {"best": None, "worst": None, "mean": None}
    best, worst = (v.max(), v.min()) if larger_better else (v.min(), v.max())
    return {"best": float(best), "worst": float(worst), "mean": float(v.mean())}


def _fmt(value: Any, fmt: str = ".2f") -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "-"
    return format(value, fmt)


def markdown_table(headers: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    """A GitHub Markdown table (cells converted with ``str``)."""
    lines = ["| " + " | ".join(headers) + " |", "|" + "|".join("---" for _ in headers) + "|"]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


def _write_csv(path: Path, headers: Sequence[str], rows: Sequence[Sequence[Any]]) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(headers)
        for row in rows:
            writer.writerow(["" if c is None else c for c in row])


def _write_table(
    cfg: ReproConfig,
    name: str,
    caption: str,
    headers: Sequence[str],
    md_rows: Sequence[Sequence[Any]],
    csv_headers: Sequence[str],
    csv_rows: Sequence[Sequence[Any]],
) -> str:
    """Write ``tables/<name>.md`` (command, caption, table) and ``tables/<name>.csv``."""
    text = f"Command: `{cfg.command}`\n\n{caption}\n\n" + markdown_table(headers, md_rows) + "\n"
    folder = cfg.out / "tables"
    folder.mkdir(parents=True, exist_ok=True)
    (folder / f"{name}.md").write_text(text)
    _write_csv(folder / f"{name}.csv", csv_headers, csv_rows)
    return text


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig: Any, cfg: ReproConfig, name: str) -> str:
    folder = cfg.out / "figures"
    folder.mkdir(parents=True, exist_ok=True)
    fig.savefig(folder / name, dpi=110)
    _pyplot().close(fig)
    return f"figures/{name}"


def _robot_text(robot: Any) -> str:
    """The robot preset's limits, for captions."""
    return (
        f"robot `{robot.name}` (v_max {robot.v_max:g} m/s, omega_max"
        f" {math.degrees(robot.omega_max):g} deg/s, v_a {robot.lin_acc:g} m/s^2, omega_a"
        f" {math.degrees(robot.ang_acc):g} deg/s^2, radius {robot.radius:g} m, dt {robot.dt:g} s)"
    )


def _task(grid: OccupancyGrid, task: str | None) -> tuple[tuple[float, float], tuple[float, float]]:
    if task is None:
        if grid.meta.start is None or grid.meta.goal is None:
            raise ValueError(f"map {grid.meta.name!r} has no default start and goal")
        return tuple(grid.meta.start), tuple(grid.meta.goal)
    if task not in grid.meta.tasks:
        raise ValueError(
            f"map {grid.meta.name!r} has no task {task!r}; tasks: {', '.join(grid.meta.tasks)}"
        )
    return grid.meta.tasks[task]


def _log(cfg: ReproConfig, text: str) -> None:
    if cfg.progress:
        print(text, file=sys.stderr, flush=True)


# --------------------------------------------------------------------- Table 1, Figs 6-7
def gradient_experiment(cfg: ReproConfig) -> dict[str, Any]:
    """Table 1 (gradient experiment) and Figures 6-7 on ``aco_classic_20x20``, task table1.

    Every planner of ``TABLE1_ROWS`` runs ``cfg.n_runs(20, 3)`` times with seeds
    ``cfg.seed + i``, serially (the computing-time column is wall time per query).

    Returns:
        ``{"map", "task", "runs", "rows": {label: summary}, "tables", "figures"}``.
    """
    from iacodwa_gym.maps import load_map
    from planners.registry import run_trials

    grid = load_map("aco_classic_20x20")
    start, goal = _task(grid, "table1")
    n = cfg.n_runs(20, 3)
    reports: dict[str, dict[str, Any]] = {}
    for label, name in TABLE1_ROWS:
        reports[label] = run_trials(name, grid, start, goal, runs=n, seed=cfg.seed)
    md_rows, csv_rows, run_rows = [], [], []
    for label, name in TABLE1_ROWS:
        s = reports[label]["summary"]
        iterative = name not in ("astar", "theta")

        def trio(key: str, fmt: str, s: dict[str, Any] = s, on: bool = True) -> list[str]:
            return [_fmt(s[key][k], fmt) if on else "-" for k in ("best", "worst", "mean")]

        md_rows.append(
            [label, f"`{name}`", f"{s['found']}/{s['runs']}"]
            + trio("length", ".4f")
            + trio("turns", ".0f")[:2]
            + [_fmt(s["turns"]["mean"], ".1f")]
            + trio("iterations_to_best", ".0f", on=iterative)[:2]
            + ([_fmt(s["iterations_to_best"]["mean"], ".1f")] if iterative else ["-"])
            + trio("time_s", ".4f")
        )
        csv_rows.append(
            [label, name, s["found"], s["runs"]]
            + [
                s[k][stat]
                for k in ("length", "turns", "iterations_to_best", "time_s")
                for stat in ("best", "worst", "mean")
            ]
        )
        for r in reports[label]["runs"]:
            run_rows.append(
                [
                    label,
                    name,
                    r["seed"],
                    r["status"],
                    r["length"],
                    r["turns"],
                    r["iterations_to_best"],
                    r["time_s"],
                ]
            )
    headers = (
        ["algorithm", "planner", "found"]
        + [f"length m {k}" for k in ("best", "worst", "mean")]
        + [f"turns {k}" for k in ("best", "worst", "mean")]
        + [f"iterations {k}" for k in ("best", "worst", "mean")]
        + [f"time s {k}" for k in ("best", "worst", "mean")]
    )
    csv_headers = ["algorithm", "planner", "found", "runs"] + [
        f"{k}_{stat}"
        for k in ("length_m", "turns", "iterations_to_best", "time_s")
        for stat in ("best", "worst", "mean")
    ]
    caption = (
        f"Table 1 (gradient experiment): `aco_classic_20x20`, start {start}, goal {goal},"
        f" {n} runs per row (seeds {cfg.seed}-{cfg.seed + n - 1}), m 50, NC 100, no corner"
        " cutting. Length and turns are those of the returned path (IACO: the key-node path),"
        " iterations = first iteration that found the run's final best, time = wall time of"
        f" one query on {platform.machine()} ({_cpu_name()})."
    )
    tables = {
        "table1": _write_table(cfg, "table1", caption, headers, md_rows, csv_headers, csv_rows)
    }
    _write_csv(
        cfg.out / "tables" / "table1_runs.csv",
        [
            "algorithm",
            "planner",
            "seed",
            "status",
            "length_m",
            "turns",
            "iterations_to_best",
            "time_s",
        ],
        run_rows,
    )
    paper_rows = [
        [label]
        + [_fmt(v, ".4f") for v in vals[0]]
        + [_fmt(v, ".0f") for v in vals[1]]
        + [_fmt(v, ".0f") for v in vals[2]]
        + [_fmt(v, ".4f") for v in vals[3]]
        for label, vals in PAPER_TABLE1.items()
    ]
    tables["table1_paper"] = (
        "Quoted from the article's Table 1 (its own 20x20 map, MATLAB R2019a on an i7-7500U;"
        " not comparable cell by cell with ours).\n\n"
        + markdown_table(["algorithm"] + headers[3:], paper_rows)
        + "\n"
    )
    (cfg.out / "tables" / "table1_paper.md").write_text(tables["table1_paper"])
    figures = _gradient_figures(cfg, grid, start, goal, reports)
    summary = {label: reports[label]["summary"] for label, _ in TABLE1_ROWS}
    return {
        "map": grid.meta.name,
        "task": "table1",
        "start": start,
        "goal": goal,
        "runs": n,
        "rows": summary,
        "tables": tables,
        "figures": figures,
    }


def _best_run(report: dict[str, Any]) -> dict[str, Any] | None:
    found = [r for r in report["runs"] if r["status"] == "found"]
    if not found:
        return None
    return min(found, key=lambda r: (r["length"], r["turns"], r["seed"]))


def _gradient_figures(
    cfg: ReproConfig,
    grid: OccupancyGrid,
    start: Any,
    goal: Any,
    reports: dict[str, dict[str, Any]],
) -> list[str]:
    from planners.plotting import COLOURS, draw_grid

    plt = _pyplot()
    out = []
    # Figure 6: the best path of each gradient step.
    fig, axes = plt.subplots(1, 4, figsize=(16, 4.4))
    for ax, label in zip(axes, ("Experiment 1", "Experiment 2", "Experiment 3", "IACO")):
        draw_grid(ax, grid)
        best = _best_run(reports[label])
        title = label
        if best is not None:
            p = np.asarray(best["path"])
            ax.plot(p[:, 0], p[:, 1], "-", color="tab:red", lw=2)
            if label == "IACO":
                kn = np.asarray(best["key_nodes"])
                ax.plot(kn[:, 0], kn[:, 1], "*", color="tab:blue", ms=10)
            title += f": {best['length']:.2f} m, {best['turns']} turns (seed {best['seed']})"
        ax.plot(*start, "o", color="black", ms=7)
        ax.plot(*goal, "X", color="black", ms=8)
        ax.set_title(title, fontsize=9)
    fig.suptitle("Figure 6 (ours): best path of each gradient step, aco_classic_20x20")
    fig.tight_layout()
    out.append(_save(fig, cfg, "fig6_gradient_paths.png"))

    # Figure 7(a): the best path of every algorithm; 7(b): convergence.
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(13, 5.6))
    draw_grid(ax, grid)
    for colour, (label, _) in zip(COLOURS, TABLE1_ROWS):
        best = _best_run(reports[label])
        if best is None:
            continue
        p = np.asarray(best["path"])
        ax.plot(
            p[:, 0],
            p[:, 1],
            "-",
            color=colour,
            lw=1.8,
            label=f"{label} ({best['length']:.2f} m, {best['turns']} turns)",
        )
    ax.plot(*start, "o", color="black", ms=7)
    ax.plot(*goal, "X", color="black", ms=8)
    ax.legend(fontsize=7, loc="lower left", framealpha=0.9)
    ax.set_title("(a) best path of each algorithm")
    for colour, (label, name) in zip(COLOURS, TABLE1_ROWS):
        if name in ("astar", "theta"):
            continue
        hist = np.array(
            [[np.nan if h is None else h for h in r["history"]] for r in reports[label]["runs"]],
            dtype=float,
        )
        if hist.size == 0:
            continue
        it = np.arange(1, hist.shape[1] + 1)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # iterations before any path
            mean = np.nanmean(hist, axis=0)
            low, high = np.nanmin(hist, axis=0), np.nanmax(hist, axis=0)
        # IACO's colony is Experiment 3's (same seeds): the curves coincide, IACO dashed.
        bx.plot(it, mean, "--" if name == "iaco" else "-", color=colour, lw=1.6, label=label)
        bx.fill_between(it, low, high, color=colour, alpha=0.12)
    astar = reports["A*"]["summary"]["length"]["best"]
    if astar is not None:
        bx.axhline(astar, color="black", ls=":", lw=1.2, label="A* (grid optimum)")
    bx.set_xlabel("iteration")
    bx.set_ylabel("best grid-path length so far (m)")
    bx.set_title(
        f"(b) convergence: mean over {len(next(iter(reports.values()))['runs'])} runs,"
        " band = min-max"
    )
    bx.legend(fontsize=7)
    fig.tight_layout()
    out.append(_save(fig, cfg, "fig7_paths_convergence.png"))
    return out


def _cpu_name() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown CPU"


# --------------------------------------------------------------------- Section 6.2
def _dwa_run(item: tuple[str, str, int, int, float | None]) -> dict[str, Any]:
    """One closed-loop run of a Section 6.2 variant (a process-pool task).

    ``item = (task, variant label, variant index, seed, heading or None)``: heading None is
    the article's initial heading (towards the first target), else the given one.
    """
    from iacodwa_gym.maps import load_map
    from iacodwa_gym.robot import get_preset
    from planners.dwa import DWAConfig, DWAPlanner, simulate

    task, label, index, seed, heading = item
    _, overrides, tracks = DWA_VARIANTS[index]
    grid = load_map("paper_env2_20x20")
    start, goal = _task(grid, task)
    robot = get_preset("paper")
    cfg = DWAConfig.from_robot(robot, **overrides)
    key_nodes = _iaco_key_nodes(grid, start, goal, seed, robot.radius) if tracks else None
    first = goal if key_nodes is None else key_nodes[1]
    nominal = math.atan2(first[1] - start[1], first[0] - start[0])
    theta = nominal if heading is None else heading
    res = simulate(
        DWAPlanner(cfg, grid=grid),
        (start[0], start[1], theta),
        goal,
        key_nodes=key_nodes,
        goal_tolerance=GOAL_TOLERANCE,
    )
    poses = res.poses
    c = clearance(poses, grid, robot.radius)
    sm = smoothness(poses)
    return {
        "task": task,
        "variant": label,
        "seed": seed,
        "nominal_heading": heading is None,
        "heading": float(theta),
        "reached": bool(res.reached),
        "collided": bool(res.collided),
        "time_s": float(res.time_s),
        "path_length": float(res.path_length),
        "turns": count_turns(poses),
        "total_heading_change": sm["total_heading_change"],
        "min_clearance": c["min_clearance"],
        "final_distance": float(np.hypot(*(poses[-1, :2] - np.asarray(goal)))),
        "fallback_steps": int(res.fallback_steps),
        "poses": poses[:, :2],
        "key_nodes": None if key_nodes is None else np.asarray(key_nodes),
    }


def _iaco_key_nodes(
    grid: OccupancyGrid, start: Any, goal: Any, seed: int, radius: float
) -> np.ndarray | None:
    """Key nodes of the iacodwa preset's global path (IACO, R = 0.5), planned on the map
    inflated by ``radius`` as the fusion policy does (the raw map if inflation disconnects
    the task)."""
    from planners.registry import make_planner

    name, params = iacodwa_planner()
    planner = make_planner(name, seed=seed, **params)
    for g in (grid.inflate(radius), grid):
        res = planner.plan(g, start, goal)
        if res.found:
            return np.asarray(res.key_nodes, dtype=float)
    return None


def dwa_experiment(cfg: ReproConfig) -> dict[str, Any]:
    """Section 6.2: the DWA variants of ``DWA_VARIANTS`` on both tasks of paper_env2_20x20.

    choice: the article's runs are deterministic once the map and start pose are fixed, yet
    it runs each experiment 20 times; here run i starts with a heading drawn uniformly from
    [-pi, pi) by ``np.random.default_rng(seed + i)`` (and tracks the key nodes of IACO run
    ``seed + i``), and one more "nominal" run starts facing the first target (the article's
    initial heading, Section 4.2).
    """
    from iacodwa_gym.robot import get_preset

    n = cfg.n_runs(20, 1)
    items = []
    for task in DWA_TASKS:
        for index, (label, _, _) in enumerate(DWA_VARIANTS):
            items.append((task, label, index, cfg.seed, None))
            for i in range(n):
                heading = float(np.random.default_rng(cfg.seed + i).uniform(-math.pi, math.pi))
                items.append((task, label, index, cfg.seed + i, heading))
    results = _parallel_map(_dwa_run, items, cfg.workers)
    md_rows, csv_rows, run_rows = [], [], []
    rows: dict[str, dict[str, Any]] = {}
    for task in DWA_TASKS:
        for label, _, _ in DWA_VARIANTS:
            runs = [r for r in results if r["task"] == task and r["variant"] == label]
            nominal = next(r for r in runs if r["nominal_heading"])
            drawn = [r for r in runs if not r["nominal_heading"]]
            ok = [r for r in drawn if r["reached"]]
            row = {
                "runs": len(drawn),
                "reached": len(ok),
                "collisions": sum(r["collided"] for r in drawn),
                "path_length": _stats(r["path_length"] for r in ok),
                "time_s": _stats(r["time_s"] for r in ok),
                "turns": _stats(r["turns"] for r in ok),
                "min_clearance": _stats((r["min_clearance"] for r in ok), larger_better=True),
                "final_distance_mean": float(np.mean([r["final_distance"] for r in drawn])),
                "nominal": {
                    k: nominal[k]
                    for k in (
                        "reached",
                        "collided",
                        "time_s",
                        "path_length",
                        "turns",
                        "final_distance",
                    )
                },
            }
            rows[f"{task}/{label}"] = row
            nm = row["nominal"]
            md_rows.append(
                [
                    f"`{task}`",
                    label,
                    f"{'yes' if nm['reached'] else 'no'}"
                    f" ({nm['path_length']:.2f} m, {nm['time_s']:.1f} s)",
                    f"{row['reached']}/{row['runs']}",
                    row["collisions"],
                    _fmt(row["path_length"]["best"]),
                    _fmt(row["path_length"]["mean"]),
                    _fmt(row["time_s"]["mean"], ".1f"),
                    _fmt(row["turns"]["mean"], ".1f"),
                    _fmt(row["min_clearance"]["worst"], ".3f"),
                    _fmt(row["final_distance_mean"], ".2f"),
                ]
            )
            csv_rows.append(
                [
                    task,
                    label,
                    nm["reached"],
                    nm["path_length"],
                    nm["time_s"],
                    row["reached"],
                    row["runs"],
                    row["collisions"],
                    row["path_length"]["best"],
                    row["path_length"]["mean"],
                    row["time_s"]["mean"],
                    row["turns"]["mean"],
                    row["min_clearance"]["worst"],
                    row["final_distance_mean"],
                ]
            )
            for r in runs:
                run_rows.append(
                    [
                        r[k]
                        for k in (
                            "task",
                            "variant",
                            "seed",
                            "nominal_heading",
                            "heading",
                            "reached",
                            "collided",
                            "time_s",
                            "path_length",
                            "turns",
                            "min_clearance",
                            "final_distance",
                            "fallback_steps",
                        )
                    ]
                )
    headers = [
        "task",
        "variant",
        "nominal run: reached",
        "reached",
        "collisions",
        "length m best",
        "length m mean",
        "time s mean",
        "turns mean",
        "min clearance m worst",
        "final distance m mean",
    ]
    csv_headers = [
        "task",
        "variant",
        "nominal_reached",
        "nominal_length_m",
        "nominal_time_s",
        "reached",
        "runs",
        "collisions",
        "length_best_m",
        "length_mean_m",
        "time_mean_s",
        "turns_mean",
        "min_clearance_worst_m",
        "final_distance_mean_m",
    ]
    planner_name, planner_params = iacodwa_planner()
    planner_args = "".join(f" {k}={v}" for k, v in planner_params.items())
    caption = (
        "Section 6.2 (DWA evaluation terms): `paper_env2_20x20`, "
        + _robot_text(get_preset("paper"))
        + ", forecast 3 s, goal reached within 0.05 m, at most 120 s, closed loop with"
        f" `planners.dwa.simulate` (no physics). {n} run(s) per row with a random initial"
        f" heading (seeds {cfg.seed}-{cfg.seed + n - 1}) plus one nominal run facing the first"
        " target. Length, time, turns and clearance over the runs that reached the goal;"
        " final distance over all runs. Key nodes: the iacodwa preset's global planner"
        f" (`{planner_name}`{planner_args}) on the map inflated by the robot radius."
    )
    tables = {
        "dwa": _write_table(cfg, "dwa_sec6_2", caption, headers, md_rows, csv_headers, csv_rows)
    }
    _write_csv(
        cfg.out / "tables" / "dwa_sec6_2_runs.csv",
        [
            "task",
            "variant",
            "seed",
            "nominal_heading",
            "heading_rad",
            "reached",
            "collided",
            "time_s",
            "path_length_m",
            "turns",
            "min_clearance_m",
            "final_distance_m",
            "fallback_steps",
        ],
        run_rows,
    )
    figures = _dwa_figures(cfg, results)
    return {"runs": n, "rows": rows, "tables": tables, "figures": figures}


def _dwa_figures(cfg: ReproConfig, results: list[dict[str, Any]]) -> list[str]:
    from iacodwa_gym.maps import load_map
    from planners.plotting import draw_grid

    plt = _pyplot()
    grid = load_map("paper_env2_20x20")
    out = []
    pairs = {
        "detour": ((0, "Figure 3"), (1, "Figure 8")),
        "goal_near_obstacle": ((1, "Figure 4"), (3, "Figure 9")),
    }
    for task, panels in pairs.items():
        start, goal = _task(grid, task)
        indices = [p[0] for p in panels] + [
            i for i in range(len(DWA_VARIANTS)) if i not in [p[0] for p in panels]
        ]
        fig, axes = plt.subplots(1, len(indices), figsize=(4.6 * len(indices), 4.9))
        for ax, index in zip(axes, indices):
            label = DWA_VARIANTS[index][0]
            fig_name = next((name for i, name in panels if i == index), "extra")
            runs = [r for r in results if r["task"] == task and r["variant"] == label]
            draw_grid(ax, grid)
            for r in runs:
                if r["nominal_heading"]:
                    continue
                p = r["poses"]
                ax.plot(
                    p[:, 0],
                    p[:, 1],
                    "-",
                    lw=0.7,
                    alpha=0.5,
                    color="tab:green" if r["reached"] else "tab:orange",
                )
            nominal = next(r for r in runs if r["nominal_heading"])
            p = nominal["poses"]
            ax.plot(p[:, 0], p[:, 1], "-", lw=2.2, color="tab:red")
            if nominal["key_nodes"] is not None:
                kn = nominal["key_nodes"]
                ax.plot(kn[:, 0], kn[:, 1], "--*", color="tab:blue", lw=0.8, ms=8)
            ax.plot(*start, "o", color="black", ms=7)
            ax.plot(*goal, "X", color="black", ms=8)
            drawn = [r for r in runs if not r["nominal_heading"]]
            reached = sum(r["reached"] for r in drawn)
            state = "reached" if nominal["reached"] else "NOT reached"
            ax.set_title(
                f"{label}\n({fig_name}) nominal: {state}"
                f", {reached}/{len(drawn)} random-heading runs reached",
                fontsize=8,
            )
        fig.suptitle(
            f"Section 6.2, task {task}: red = nominal run, green/orange = random-heading"
            " runs that did / did not reach the goal",
            fontsize=9,
        )
        fig.tight_layout()
        out.append(_save(fig, cfg, f"dwa_{task}.png"))
    return out


# --------------------------------------------------------------------- Tables 3-4
def _planner_row_runs(
    name: str,
    params: dict[str, Any],
    grid: OccupancyGrid,
    start: Any,
    goal: Any,
    runs: int,
    seed: int,
    radius: float,
) -> list[dict[str, Any]]:
    """A global planner's paths scored like an executed trajectory (choice: on the raw map,
    as the article's ACO; clearance measured from a body of ``radius``)."""
    from planners.registry import make_planner

    out = []
    for i in range(runs):
        res = make_planner(name, seed=seed + i, **params).plan(grid, start, goal)
        rec: dict[str, Any] = {
            "policy": name,
            "seed": seed + i,
            "success": res.found,
            "collision": False,
            "reason": "goal" if res.found else "no path",
        }
        if res.found:
            rec["closest_m"] = 0.0
            rec.update(path_metrics(res.path, grid, robot_radius=radius))
            rec["trajectory"] = np.asarray(res.path).tolist()
            rec["global_path"] = rec["trajectory"]
            rec["key_nodes"] = np.asarray(res.key_nodes).tolist()
        out.append(rec)
    return out


_FUSION_METRICS = (
    ("path_length", False),
    ("turns", False),
    ("total_heading_change", False),
    ("max_curvature", False),
    ("min_clearance", True),
    ("mean_clearance", True),
    ("time_s", False),
)


def _summarise_rows(episodes: list[dict[str, Any]]) -> dict[str, Any]:
    ok = [e for e in episodes if e["success"]]
    row: dict[str, Any] = {
        "runs": len(episodes),
        "reached": len(ok),
        "collisions": sum(bool(e.get("collision")) for e in episodes),
        "timeouts": sum(e.get("reason") == "timeout" for e in episodes),
        # Runs whose path came within NEAR_GOAL of the goal (reached or not).
        "near_goal": sum(e.get("closest_m", math.inf) <= NEAR_GOAL for e in episodes),
    }
    for metric, larger in _FUSION_METRICS:
        row[metric] = _stats((e.get(metric) for e in ok), larger_better=larger)
    return row


def fusion_experiment(cfg: ReproConfig, table: str) -> dict[str, Any]:
    """Table 3 (``table="table3"``) or Table 4 (``"table4"``) and Figure 10 or 11.

    Table 3: aco_classic_20x20, task sec_6_3_1 (start (1.5, 0.5), goal (18.5, 18.5)).
    Table 4: paper_50x50, start (3.5, 0.5), goal (47.5, 45.5); in quick mode the 20x20
    paper_env2_20x20 (task detour) stands in for it. Policies are played in IndoorAGV-v0 with
    the ``paper`` robot and a goal tolerance of 0.05 m; episode i uses seed ``seed + i``
    (the env draws the initial heading from it, the planners their seeds).
    """
    from iacodwa_gym.maps import load_map
    from iacodwa_gym.robot import get_preset
    from planners.evaluation import EpisodeSpec, evaluate

    if table == "table3":
        map_name, task, figure = "aco_classic_20x20", "sec_6_3_1", "Figure 10"
    elif table == "table4":
        map_name, task, figure = (
            ("paper_env2_20x20", "detour", "Figure 11")
            if cfg.quick
            else ("paper_50x50", None, "Figure 11")
        )
    else:
        raise ValueError(f"fusion_experiment: table must be 'table3' or 'table4', got {table!r}")
    grid = load_map(map_name)
    start, goal = _task(grid, task)
    spec_rows = [
        (label, kind, *(iacodwa_planner() if name == IACODWA_PLANNER else (name, params)))
        for label, kind, name, params in FUSION_ROWS
    ]
    robot = get_preset("paper")
    n = cfg.n_runs(20, 2)
    env_kwargs = {
        "map": map_name,
        "start": tuple(start),
        "goal": tuple(goal),
        "robot": "paper",
        "goal_tolerance": GOAL_TOLERANCE,
    }
    specs = [
        EpisodeSpec(name, cfg.seed + i, env_kwargs, dict(params), record_trajectory=True)
        for _, kind, name, params in spec_rows
        if kind == "policy"
        for i in range(n)
    ]
    episodes = evaluate(specs, workers=cfg.workers)
    for e in episodes:
        traj = np.asarray(e.get("trajectory") or np.zeros((0, 2)), dtype=float)
        e["closest_m"] = (
            float(np.hypot(traj[:, 0] - goal[0], traj[:, 1] - goal[1]).min())
            if len(traj)
            else math.inf
        )
    by_label: dict[str, list[dict[str, Any]]] = {}
    for label, kind, name, params in spec_rows:
        if kind == "policy":
            by_label[label] = [e for e in episodes if e["policy"] == name]
        else:
            by_label[label] = _planner_row_runs(
                name, params, grid, start, goal, n, cfg.seed, robot.radius
            )
    rows = {label: _summarise_rows(eps) for label, eps in by_label.items()}
    md_rows, csv_rows, run_rows = [], [], []
    deg = 180.0 / math.pi
    for label, kind, name, params in spec_rows:
        r = rows[label]
        shown = f"`{name}`" + "".join(f" {k}={v}" for k, v in params.items())
        scale = deg
        md_rows.append(
            [
                label,
                shown + (" (path)" if kind == "planner" else ""),
                f"{r['reached']}/{r['runs']}",
                "-" if kind == "planner" else str(r["collisions"]),
                "-" if kind == "planner" else f"{r['near_goal']}/{r['runs']}",
                _fmt(r["path_length"]["best"], ".2f"),
                _fmt(r["path_length"]["mean"], ".2f"),
                _fmt(r["turns"]["best"], ".0f"),
                _fmt(r["turns"]["mean"], ".1f"),
                _fmt(_scaled(r["total_heading_change"]["mean"], scale), ".0f"),
                _fmt(r["max_curvature"]["mean"], ".2f"),
                _fmt(r["min_clearance"]["worst"], ".3f"),
                _fmt(r["min_clearance"]["mean"], ".3f"),
                "-" if kind == "planner" else _fmt(r["time_s"]["mean"], ".1f"),
            ]
        )
        csv_rows.append(
            [label, name, kind, r["reached"], r["runs"], r["collisions"], r["timeouts"]]
            + [r["near_goal"]]
            + [r[m][s] for m, _ in _FUSION_METRICS for s in ("best", "worst", "mean")]
        )
        for e in by_label[label]:
            run_rows.append(
                [label, name, e["seed"], e["success"], e.get("collision"), e.get("reason")]
                + [e.get(m) for m, _ in _FUSION_METRICS]
                + [e.get("replans", ""), e.get("closest_m")]
            )
    headers = [
        "algorithm",
        "registry name",
        "reached",
        "collisions",
        f"within {NEAR_GOAL:g} m",
        "length m best",
        "length m mean",
        "turns best",
        "turns mean",
        "heading change deg mean",
        "max curvature 1/m mean",
        "min clearance m worst",
        "min clearance m mean",
        "time s mean",
    ]
    csv_headers = [
        "algorithm",
        "name",
        "kind",
        "reached",
        "runs",
        "collisions",
        "timeouts",
        "near_goal",
    ] + [f"{m}_{s}" for m, _ in _FUSION_METRICS for s in ("best", "worst", "mean")]
    number = "3" if table == "table3" else "4"
    where = f"`{map_name}`" + (f" task `{task}`" if task else "")
    caption = (
        f"Table {number}: {where}, start {tuple(start)}, goal {tuple(goal)}; {n} runs per row"
        f" (seeds {cfg.seed}-{cfg.seed + n - 1}). Policies played in IndoorAGV-v0 (pymunk),"
        f" {_robot_text(robot)}, goal tolerance 0.05 m,"
        " random initial heading per seed; planner rows (path) are the global path itself"
        " scored with `path_metrics` on the raw map. Geometric columns are over the runs that"
        ' reached the goal (best = the article\'s "optimal value of the 20 times");'
        f" clearance = distance from the {robot.radius:g} m body to the nearest obstacle"
        " (negative = overlap); heading change = total |heading change| along the path;"
        f' "within {NEAR_GOAL:g} m" = runs whose path came that close to the goal, reached or'
        " not."
    )
    if cfg.quick and table == "table4":
        caption += " QUICK MODE: a 20x20 map stands in for the 50x50 map."
    tables = {table: _write_table(cfg, table, caption, headers, md_rows, csv_headers, csv_rows)}
    _write_csv(
        cfg.out / "tables" / f"{table}_runs.csv",
        ["algorithm", "name", "seed", "success", "collision", "reason"]
        + [m for m, _ in _FUSION_METRICS]
        + ["replans", "closest_to_goal_m"],
        run_rows,
    )
    fig_name = f"fig{10 if table == 'table3' else 11}_{map_name}.png"
    figures = [_fusion_figure(cfg, grid, start, goal, by_label, figure, fig_name)]
    return {
        "map": map_name,
        "task": task,
        "start": start,
        "goal": goal,
        "runs": n,
        "rows": rows,
        "tables": tables,
        "figures": figures,
    }


def _scaled(value: float | None, scale: float) -> float | None:
    return None if value is None else value * scale


def _best_episode(eps: list[dict[str, Any]]) -> dict[str, Any] | None:
    ok = [e for e in eps if e["success"]]
    if ok:
        return min(ok, key=lambda e: (e["path_length"], e["turns"], e["seed"]))
    return eps[0] if eps else None


def _fusion_figure(
    cfg: ReproConfig,
    grid: OccupancyGrid,
    start: Any,
    goal: Any,
    by_label: dict[str, list[dict[str, Any]]],
    figure: str,
    name: str,
) -> str:
    from planners.plotting import draw_grid

    plt = _pyplot()
    fig, axes = plt.subplots(1, 4, figsize=(20, 5.4))

    def traj(ax: Any, label: str, colour: str, lw: float = 2.0, show_global: bool = False):
        e = _best_episode(by_label[label])
        if e is None or not e.get("trajectory"):
            return
        p = np.asarray(e["trajectory"])
        state = "" if e["success"] else f", NOT reached ({e['reason']})"
        text = (
            f"{label}: {e['path_length']:.2f} m, {e['turns']} turns{state}"
            if e["success"]
            else f"{label} (seed {e['seed']}){state}"
        )
        ax.plot(p[:, 0], p[:, 1], "-", color=colour, lw=lw, label=text)
        if show_global and e.get("global_path"):
            gp = np.asarray(e["global_path"])
            ax.plot(gp[:, 0], gp[:, 1], "--", color="black", lw=0.9, label="IACO global path")
            kn = np.asarray(e.get("key_nodes") or np.zeros((0, 2)))
            if len(kn):
                ax.plot(kn[:, 0], kn[:, 1], "*", color="black", ms=9, label="key nodes")

    panels = (
        ("(a) DWA", [("DWA", "tab:orange")], False),
        ("(b) IACO-DWA", [("IACO-DWA", "tab:red")], True),
        ("(c) IACO-DWA vs ACO", [("ACO", "tab:blue"), ("IACO-DWA", "tab:red")], False),
        (
            "(d) IACO-DWA vs fusions",
            [
                ("ACO-DWA ([35] stand-in)", "tab:purple"),
                ("A*-DWA", "tab:green"),
                ("IACO-DWA", "tab:red"),
            ],
            False,
        ),
    )
    for ax, (title, lines, show_global) in zip(axes, panels):
        draw_grid(ax, grid)
        if title.startswith("(a)"):
            for e in by_label["DWA"]:
                if e.get("trajectory"):
                    p = np.asarray(e["trajectory"])
                    ax.plot(p[:, 0], p[:, 1], "-", color="tab:orange", lw=0.6, alpha=0.4)
        for label, colour in lines:
            traj(ax, label, colour, show_global=show_global)
        ax.plot(*start, "o", color="black", ms=7)
        ax.plot(*goal, "X", color="black", ms=8)
        ax.set_title(title, fontsize=10)
        ax.legend(fontsize=7, loc="upper left", framealpha=0.9)
    fig.suptitle(
        f"{figure} (ours): best run of each algorithm on {grid.meta.name}"
        " (thin lines in (a): all DWA runs)",
        fontsize=10,
    )
    fig.tight_layout()
    return _save(fig, cfg, name)


# --------------------------------------------------------------------- headline claims
def headline_claims(cfg: ReproConfig, fusion: dict[str, dict[str, Any]]) -> dict[str, Any]:
    """Path-length and turn reductions of IACO-DWA against ACO (and the [35] stand-in).

    As in the article, the reductions compare the best values of the runs ("all values in
    Table 3 represent the optimal value of the 20 times"); the mean-based ones are given too.
    """

    def pct(ref: float | None, new: float | None) -> float | None:
        if ref is None or new is None or ref == 0:
            return None
        return 100.0 * (ref - new) / ref

    out: dict[str, Any] = {}
    md_rows, csv_rows = [], []
    for table, res in fusion.items():
        rows = res["rows"]
        ours, aco, other = rows["IACO-DWA"], rows["ACO"], rows["ACO-DWA ([35] stand-in)"]
        paper = PAPER_CLAIMS[table]
        claims = {
            "length_vs_aco_pct": (
                pct(aco["path_length"]["best"], ours["path_length"]["best"]),
                pct(aco["path_length"]["mean"], ours["path_length"]["mean"]),
            ),
            "turns_vs_aco_pct": (
                pct(aco["turns"]["best"], ours["turns"]["best"]),
                pct(aco["turns"]["mean"], ours["turns"]["mean"]),
            ),
            "length_vs_fusion35_pct": (
                pct(other["path_length"]["best"], ours["path_length"]["best"]),
                pct(other["path_length"]["mean"], ours["path_length"]["mean"]),
            ),
        }
        out[table] = {
            k: {"paper": paper[k], "ours_best": b, "ours_mean": m} for k, (b, m) in claims.items()
        }
        what = {
            "length_vs_aco_pct": "path length vs ACO",
            "turns_vs_aco_pct": "turns vs ACO",
            "length_vs_fusion35_pct": "path length vs ACO-DWA ([35] / stand-in)",
        }
        for key, (best, mean) in claims.items():
            md_rows.append(
                [
                    f"Table {table[-1]} ({res['map']})",
                    what[key],
                    f"{paper[key]:.1f} %",
                    _pct(best),
                    _pct(mean),
                ]
            )
            csv_rows.append([table, res["map"], key, paper[key], best, mean])
    caption = (
        "Headline claims (abstract, Sections 6.3.1-6.3.2): reduction = (reference - IACO-DWA)"
        " / reference, of the best values over the runs (as the article), and of the means."
        ' Positive = IACO-DWA shorter / fewer turns. The paper\'s "vs [35]" for the 50x50 map'
        " is computed from its Table 4 (64.7160 -> 63.6731 m). `-` = a row without any run"
        " that reached the goal."
    )
    out["tables"] = {
        "claims": _write_table(
            cfg,
            "claims",
            caption,
            ["experiment", "reduction of", "article", "ours (best of runs)", "ours (means)"],
            md_rows,
            ["table", "map", "claim", "paper_pct", "ours_best_pct", "ours_mean_pct"],
            csv_rows,
        )
    }
    return out


def _pct(value: float | None) -> str:
    return "-" if value is None else f"{value:+.1f} %"


# --------------------------------------------------------------------- Moving AI
def _octile_length(cells: np.ndarray) -> float | None:
    """Length of an 8-connected cell path in cells (None if a step is not one grid move,
    e.g. the sparse vertices Theta* reports)."""
    c = np.asarray(cells, dtype=float)
    if len(c) < 2:
        return 0.0 if len(c) else None
    d = np.abs(np.diff(c, axis=0))
    if (d.max(axis=1) > 1).any() or (d.sum(axis=1) == 0).any():
        return None
    return float(np.sum(np.where(d.sum(axis=1) == 2, math.sqrt(2.0), 1.0)))


def _movingai_task(item: tuple[str, str, str, list[int], int]) -> dict[str, Any]:
    """All sampled lines of one map for one planner (a process-pool task)."""
    from iacodwa_gym.maps import load_map
    from planners.grid_search import read_scen
    from planners.registry import make_planner

    map_path, scen_path, planner_name, line_ids, seed = item
    grid = load_map(map_path)
    scen = read_scen(scen_path)
    planner = make_planner(planner_name, seed=seed)
    records = []
    for line in line_ids:
        sc = scen[line]
        s, g = sc.start_goal_m(grid)
        res = planner.plan(grid, s, g)
        rec = {
            "line": line + 1,
            "optimal": sc.optimal_length,
            "status": res.status.value,
            "time_s": float(res.time_s),
            "ratio": None,
            "grid_ratio": None,
        }
        if res.found and sc.optimal_length > 0:
            rec["ratio"] = float(res.length) / grid.resolution / sc.optimal_length
            # Theta* and the visibility graph report sparse vertices, not a grid path.
            grid_path = planner_name not in ("theta", "visibility") and len(res.grid_path)
            grid_len = _octile_length(res.grid_path) if grid_path else None
            if grid_len is not None:
                rec["grid_ratio"] = grid_len / sc.optimal_length
        records.append(rec)
    return {"map": Path(map_path).stem, "planner": planner_name, "records": records}


def movingai_quality(cfg: ReproConfig) -> dict[str, Any]:
    """Global planners on a sample of Moving AI scenario lines: length / octile optimum.

    choice: per map, ``k`` lines evenly spaced through the ``.scen`` file (the files are
    sorted by length bucket, so the sample spans short to long queries), skipping lines with
    start == goal. ACO and IACO run only on maps of at most ``ACO_MAX_CELLS`` cells.
    """
    root = cfg.shared_dir / "benchmarks" / "movingai"
    if not root.is_dir():
        return {"skipped": f"Moving AI data not found at {root} (pass --shared DIR)"}
    from planners.grid_search import read_scen

    if cfg.quick:
        maps = [("mapf", "room-32-32-4")]
        planners_ = ("astar", "theta", "iaco")
        k = 3
    else:
        maps = [("mapf", m) for m in MOVINGAI_MAPF] + [("grid", m) for m in MOVINGAI_GRID]
        planners_ = ("astar", "theta", "visibility", "aco", "iaco")
        k = 10
    items = []
    for sub, name in maps:
        map_path = root / sub / f"{name}.map"
        scen_path = (
            root / sub / f"{name}-random-1.scen"
            if sub == "mapf"
            else root / sub / f"{name}.map.scen"
        )
        if not (map_path.is_file() and scen_path.is_file()):
            continue
        scen = read_scen(scen_path)
        valid = [i for i, sc in enumerate(scen) if sc.optimal_length > 0]
        ids = [valid[int(j)] for j in np.linspace(0, len(valid) - 1, min(k, len(valid)))]
        cells = scen[0].width * scen[0].height
        for p in planners_:
            if p in ("aco", "iaco") and cells > ACO_MAX_CELLS:
                continue
            if p == "visibility" and cells > 256 * 256:
                continue  # choice: the visibility graph of a 512 x 512 map is too slow here
            items.append((str(map_path), str(scen_path), p, ids, cfg.seed))
    results = _parallel_map(_movingai_task, items, cfg.workers)
    md_rows, csv_rows, run_rows = [], [], []
    rows = {}
    for res in results:
        recs = res["records"]
        ratios = [r["ratio"] for r in recs if r["ratio"] is not None]
        gratios = [r["grid_ratio"] for r in recs if r["grid_ratio"] is not None]
        row = {
            "lines": len(recs),
            "found": sum(r["status"] == "found" for r in recs),
            "ratio": _stats(ratios),
            "grid_ratio": _stats(gratios),
            "optimal": sum(abs(x - 1.0) <= 1e-6 for x in gratios if x is not None),
            "time_s_mean": float(np.mean([r["time_s"] for r in recs])) if recs else None,
        }
        rows[f"{res['map']}/{res['planner']}"] = row
        any_angle = res["planner"] in ("theta", "visibility", "iaco")
        md_rows.append(
            [
                f"`{res['map']}`",
                f"`{res['planner']}`",
                f"{row['found']}/{row['lines']}",
                _fmt(row["ratio"]["mean"], ".4f"),
                _fmt(row["ratio"]["best"], ".4f"),
                _fmt(row["ratio"]["worst"], ".4f"),
                _fmt(row["grid_ratio"]["mean"], ".4f") if gratios else "-",
                f"{row['optimal']}/{len(gratios)}" if gratios else "-",
                _fmt(row["time_s_mean"], ".4f"),
                "yes" if any_angle else "no",
            ]
        )
        csv_rows.append(
            [
                res["map"],
                res["planner"],
                row["found"],
                row["lines"],
                row["ratio"]["mean"],
                row["ratio"]["best"],
                row["ratio"]["worst"],
                row["grid_ratio"]["mean"],
                row["optimal"],
                row["time_s_mean"],
            ]
        )
        for r in recs:
            run_rows.append(
                [
                    res["map"],
                    res["planner"],
                    r["line"],
                    r["optimal"],
                    r["status"],
                    r["ratio"],
                    r["grid_ratio"],
                    r["time_s"],
                ]
            )
    caption = (
        f"Moving AI: {k} scenario lines per map, evenly spaced through the `.scen` file"
        " (`random-1` for the MAPF maps); ratio = returned path length / the file's optimal"
        " length (8-connected, no corner cutting); grid ratio = the raw grid path's octile"
        " length / optimal, for planners that report an 8-connected grid path (A*, the ant"
        " colonies; `optimal` counts grid ratios within 1e-6 of 1)."
        " Any-angle outputs (Theta*, visibility graph, IACO's key-node path) can be shorter"
        " than the octile optimum, so a ratio below 1 is expected for them."
        f" ACO/IACO only on maps of at most {ACO_MAX_CELLS} cells; visibility graph up to"
        " 256 x 256. Planner seed " + str(cfg.seed) + "."
    )
    headers = [
        "map",
        "planner",
        "found",
        "ratio mean",
        "ratio min",
        "ratio max",
        "grid ratio mean",
        "grid path optimal",
        "time s mean",
        "any-angle",
    ]
    tables = {
        "movingai": _write_table(
            cfg,
            "movingai",
            caption,
            headers,
            md_rows,
            [
                "map",
                "planner",
                "found",
                "lines",
                "ratio_mean",
                "ratio_min",
                "ratio_max",
                "grid_ratio_mean",
                "grid_optimal",
                "time_mean_s",
            ],
            csv_rows,
        )
    }
    _write_csv(
        cfg.out / "tables" / "movingai_lines.csv",
        ["map", "planner", "line", "optimal", "status", "ratio", "grid_ratio", "time_s"],
        run_rows,
    )
    return {"lines_per_map": k, "rows": rows, "tables": tables}


# --------------------------------------------------------------------- BARN
def barn_world(folder: Path, world_id: int) -> tuple[OccupancyGrid, np.ndarray, float]:
    """A BARN world as an OccupancyGrid in the challenge's world frame, and its reference path.

    The dataset's 30 x 30 grid ``grid_N.npy`` (index [r, c]: r across the corridor = world x,
    c along the travel direction = world +y; cell centre x = 0.15 r - 4.425,
    y = 0.15 c + 5.175) is placed with ``BARN_CONTAINMENT_ROWS`` cells of the start
    containment area before column 0 (closed at the bottom, as in the dataset's pgm) and
    ``BARN_AFTER_ROWS`` free cells after column 29, so that the start (-2.25, 3.0) and the
    goal (-2.25, 13.0) lie on the map. choice: the side walls (r = 0 and 29) run the whole
    length of the map; the challenge world is open beyond the obstacle field.

    Returns:
        (grid, reference polyline start -> path_N -> goal in metres, its length in metres).

    Raises:
        FileNotFoundError: if the world's files are missing.
    """
    folder = Path(folder)
    cells_rc = np.load(folder / "grid_files" / f"grid_{world_id}.npy").astype(bool)
    path_rc = np.load(folder / "path_files" / f"path_{world_id}.npy")
    n_r, n_c = cells_rc.shape
    before, after = BARN_CONTAINMENT_ROWS, BARN_AFTER_ROWS
    along = np.zeros((before + n_c + after, n_r), dtype=bool)  # [c + before, r], c up
    along[before : before + n_c] = cells_rc.T
    along[:, 0] = True
    along[:, n_r - 1] = True
    along[0, :] = True  # the containment area's closed end
    cells = along[::-1].copy()  # row 0 on top
    origin = (-4.425 - BARN_RES / 2, 5.175 - BARN_RES / 2 - before * BARN_RES)
    meta = MapMeta(
        name=f"barn_{world_id}",
        source=f"BARN world {world_id} (Perille et al. 2020), shared/benchmarks/barn",
        licence="MIT (Daffan/the-barn-challenge redistribution)",
        start=BARN_START[:2],
        goal=BARN_GOAL,
    )
    grid = OccupancyGrid(cells, resolution=BARN_RES, origin=origin, meta=meta)
    xy = np.stack([BARN_RES * path_rc[:, 0] - 4.425, BARN_RES * path_rc[:, 1] + 5.175], axis=1)
    ref = np.vstack([np.array(BARN_START[:2]), xy, np.array(BARN_GOAL)])
    return grid, ref, path_length(ref)


def barn_score(success: bool, time_s: float, optimal_time_s: float) -> float:
    """The BARN score: success x t_opt / clip(t, 2 t_opt, 8 t_opt) (at most 0.5)."""
    if not success:
        return 0.0
    return float(optimal_time_s / np.clip(time_s, 2.0 * optimal_time_s, 8.0 * optimal_time_s))


def barn_quality(cfg: ReproConfig) -> dict[str, Any]:
    """The policies on the BARN worlds: success, collisions, timeouts and the BARN score.

    Robot ``qbot2e`` (v_max 0.7 m/s), start (-2.25, 3.0) heading +y, goal
    (-2.25, 13.0) within 1 m, 100 s limit, a contact ends the episode (a failure). The score
    uses t_opt = reference path length / the robot's maximum speed; the score with
    the challenge's 2 m/s is reported beside it.
    """
    from iacodwa_gym.robot import get_preset
    from planners.evaluation import EpisodeSpec, evaluate

    folder = cfg.shared_dir / "benchmarks" / "barn"
    if not (folder / "grid_files").is_dir():
        return {"skipped": f"BARN data not found at {folder} (pass --shared DIR)"}
    ids = sorted(int(p.stem.split("_")[1]) for p in (folder / "grid_files").glob("grid_*.npy"))
    if cfg.quick:
        ids, policies = ids[:2], ("dwa", "iacodwa")
    else:
        policies = ("dwa", "idwa", "acodwa", "iacodwa", "astar-dwa", "theta-dwa")
        # The shipped learned baselines (planners/learned.py), where their models exist.
        policies += tuple(a for a in ("ppo", "sac") if (ROOT / "models" / a).is_dir())
    rows_of = {name: (name, {}) for name in policies}
    if not cfg.quick:
        rows_of.update(BARN_VARIANTS)
    robot = get_preset("qbot2e")
    worlds = {i: barn_world(folder, i) for i in ids}
    dt = robot.dt
    specs = []
    for name, overrides in rows_of.values():
        for i in ids:
            env_kwargs = {
                "map": worlds[i][0],
                "start": BARN_START,
                "goal": BARN_GOAL,
                "robot": "qbot2e",
                "goal_tolerance": BARN_GOAL_RADIUS,
                "max_steps": int(round(BARN_TIME_LIMIT / dt)),
            }
            specs.append(EpisodeSpec(name, cfg.seed, env_kwargs, overrides, record_trajectory=True))
    episodes = evaluate(specs, workers=cfg.workers)
    k = 0
    per_world = []
    for name in rows_of:
        for i in ids:
            e = episodes[k]
            e["policy"] = name  # the row's label
            k += 1
            ref_len = worlds[i][2]
            t_opt = ref_len / robot.v_max
            t_opt2 = ref_len / BARN_CHALLENGE_SPEED
            e["world"] = i
            e["score"] = barn_score(e["success"], e["time_s"], t_opt)
            e["score_2mps"] = barn_score(e["success"], e["time_s"], t_opt2)
            per_world.append(
                [
                    name,
                    i,
                    e["success"],
                    e["collision"],
                    e["reason"],
                    e["time_s"],
                    e["path_length"],
                    ref_len,
                    e["score"],
                    e["score_2mps"],
                ]
            )
    rows = {}
    md_rows, csv_rows = [], []
    for name in rows_of:
        eps = [e for e in episodes if e["policy"] == name]
        ok = [e for e in eps if e["success"]]
        row = {
            "worlds": len(eps),
            "success_rate": len(ok) / len(eps),
            "collisions": sum(bool(e["collision"]) for e in eps),
            "timeouts": sum(e["reason"] == "timeout" for e in eps),
            "score": float(np.mean([e["score"] for e in eps])),
            "score_2mps": float(np.mean([e["score_2mps"] for e in eps])),
            "time_s_mean": float(np.mean([e["time_s"] for e in ok])) if ok else None,
            "min_clearance_mean": (
                float(np.mean([e["min_clearance"] for e in ok])) if ok else None
            ),
        }
        rows[name] = row
        md_rows.append(
            [
                f"`{name}`",
                f"{len(ok)}/{len(eps)}",
                f"{100 * row['success_rate']:.0f} %",
                row["collisions"],
                row["timeouts"],
                f"{row['score']:.4f}",
                f"{row['score_2mps']:.4f}",
                _fmt(row["time_s_mean"], ".1f"),
                _fmt(row["min_clearance_mean"], ".3f"),
            ]
        )
        csv_rows.append(
            [
                name,
                len(ok),
                len(eps),
                row["success_rate"],
                row["collisions"],
                row["timeouts"],
                row["score"],
                row["score_2mps"],
                row["time_s_mean"],
                row["min_clearance_mean"],
            ]
        )
    caption = (
        f"BARN: {len(ids)} worlds (ids {ids[0]}-{ids[-1]}), {_robot_text(robot)} in"
        " IndoorAGV-v0 on the 0.15 m grid, start (-2.25, 3.0) heading +y, goal (-2.25, 13.0)"
        " within 1 m, 100 s limit, a contact ends the episode. Score = mean over worlds of"
        " success x t_opt / clip(t, 2 t_opt, 8 t_opt) (at most 0.5), t_opt = reference path"
        f" length (start -> path_N -> goal) / {robot.v_max:g} m/s (the robot's maximum"
        ' speed); "score at 2 m/s" uses the challenge\'s 2 m/s instead. Policies see'
        " the map (obstacles from its distance field); `ppo`/`sac` are the shipped learned"
        f" models (models/), which see only their observation. Seed {cfg.seed}."
    )
    if not cfg.quick:
        caption += (
            ' Rows "P, switch_needs_sight": preset P with `switch_needs_sight=True`'
            " (FusionConfig: a key node is kept until the body fits along the line to the"
            " next one)."
        )
    tables = {
        "barn": _write_table(
            cfg,
            "barn",
            caption,
            [
                "policy",
                "reached",
                "success rate",
                "collisions",
                "timeouts",
                f"score ({robot.v_max:g} m/s)",
                "score at 2 m/s",
                "time s mean (successes)",
                "min clearance m mean",
            ],
            md_rows,
            [
                "policy",
                "successes",
                "worlds",
                "success_rate",
                "collisions",
                "timeouts",
                "score",
                "score_2mps",
                "time_mean_s",
                "min_clearance_mean_m",
            ],
            csv_rows,
        )
    }
    _write_csv(
        cfg.out / "tables" / "barn_worlds.csv",
        [
            "policy",
            "world",
            "success",
            "collision",
            "reason",
            "time_s",
            "path_length_m",
            "reference_length_m",
            "score",
            "score_2mps",
        ],
        per_world,
    )
    figures = [_barn_figure(cfg, worlds, episodes, ids[:3], policies)]
    return {
        "worlds": ids,
        "robot": "qbot2e",
        "speed_for_score": robot.v_max,
        "rows": rows,
        "tables": tables,
        "figures": figures,
    }


def _barn_figure(
    cfg: ReproConfig,
    worlds: dict[int, Any],
    episodes: list[dict[str, Any]],
    ids: list[int],
    policies: Sequence[str],
) -> str:
    from planners.plotting import COLOURS, draw_grid

    plt = _pyplot()
    fig, axes = plt.subplots(1, len(ids), figsize=(4.2 * len(ids), 8))
    axes = np.atleast_1d(axes)
    for ax, i in zip(axes, ids):
        grid, ref, ref_len = worlds[i]
        draw_grid(ax, grid)
        ax.plot(
            ref[:, 0], ref[:, 1], ":", color="black", lw=1.2, label=f"reference ({ref_len:.2f} m)"
        )
        for colour, name in zip(COLOURS, policies):
            e = next(e for e in episodes if e["policy"] == name and e["world"] == i)
            p = np.asarray(e.get("trajectory") or np.zeros((0, 2)))
            if len(p):
                ax.plot(
                    p[:, 0],
                    p[:, 1],
                    "-",
                    color=colour,
                    lw=1.5,
                    label=f"{name}: {e['reason']}, {e['time_s']:.1f} s",
                )
        ax.plot(*BARN_START[:2], "o", color="black", ms=6)
        ax.plot(*BARN_GOAL, "X", color="black", ms=8)
        ax.set_title(f"BARN world {i}", fontsize=9)
        ax.legend(fontsize=6, loc="lower left", framealpha=0.9)
    fig.tight_layout()
    return _save(fig, cfg, "barn_examples.png")


# --------------------------------------------------------------------- speed (benchmark.py)
def _flatten(obj: Any, prefix: str = "") -> list[tuple[str, Any]]:
    out: list[tuple[str, Any]] = []
    if isinstance(obj, dict):
        for k, v in obj.items():
            out += _flatten(v, f"{prefix}/{k}" if prefix else str(k))
    elif isinstance(obj, list) and obj and all(isinstance(x, dict) for x in obj):
        for i, item in enumerate(obj):
            name = item.get("map", item.get("name", i))
            out += _flatten(item, f"{prefix}[{name}]")
    elif isinstance(obj, (bool, int, float, str)):
        out.append((prefix, obj))
    return out


_SPEED_KEYS = ("per_s", "ms", "time_s", "target", "meets", "rollouts", "steps")


def _is_speed_leaf(key: str) -> bool:
    parts = key.split("/")
    if any(t in parts[-1] for t in _SPEED_KEYS):
        return True
    # e.g. planners/[map]/planners/aco/time_s/median
    return (
        len(parts) >= 2
        and any(t in parts[-2] for t in _SPEED_KEYS)
        and parts[-1] in ("median", "mean")
    )


def _speed_value(v: Any) -> str:
    if isinstance(v, float):
        return f"{v:.0f}" if abs(v) >= 1000 else f"{v:.4g}"
    return str(v)


def speed_markdown(report: dict[str, Any]) -> str:
    """Markdown tables of the speed figures in a ``scripts/benchmark.py`` JSON report.

    Per suite: every numeric or boolean leaf whose name mentions a rate, a time, a target or
    a size (``_SPEED_KEYS``), and the suite's ``targets_summary`` lines if it has them.
    """
    parts = []
    machine = report.get("machine", {})
    parts.append(
        f"Machine: Python {machine.get('python', '?')}, {machine.get('processor', '?')}"
        f" ({_cpu_name()}), started {report.get('started', '?')}."
    )
    for suite, body in report.items():
        if suite in ("machine", "started") or not isinstance(body, dict):
            continue
        if "skipped" in body:
            parts.append(f"**{suite}**: skipped ({body['skipped']}).")
            continue
        leaves = [(k, v) for k, v in _flatten(body) if not isinstance(v, str) and _is_speed_leaf(k)]
        unit = body.get("unit")
        text = f"**{suite}**" + (f" ({unit})" if isinstance(unit, str) else "")
        if leaves:
            rows = [[f"`{k}`", _speed_value(v)] for k, v in leaves]
            text += "\n\n" + markdown_table(["figure", "value"], rows)
        summary = body.get("targets_summary")
        if isinstance(summary, list) and summary:
            text += "\n\nTargets:\n\n" + "\n".join(f"- {line}" for line in summary)
        parts.append(text)
    return "\n\n".join(parts) + "\n"


def speed_benchmark(cfg: ReproConfig) -> dict[str, Any]:
    """Run ``scripts/benchmark.py`` (``--quick`` in quick mode) in a subprocess, first and
    alone, keep its JSON as ``tables/benchmark.json`` and render it (:func:`speed_markdown`).

    A failing benchmark is reported as skipped (with its exit status and last output), not
    raised: the speed figures are another suite's business.
    """
    script = ROOT / "scripts" / "benchmark.py"
    if not script.is_file():
        return {"skipped": f"{script} not found"}
    folder = cfg.out / "tables"
    folder.mkdir(parents=True, exist_ok=True)
    target = folder / "benchmark.json"
    args = [sys.executable, str(script), "--out", str(target)] + (["--quick"] if cfg.quick else [])
    try:
        proc = subprocess.run(
            args, cwd=ROOT, capture_output=True, text=True, timeout=300 if cfg.quick else 3600
        )
    except (OSError, subprocess.SubprocessError) as err:
        return {"skipped": f"scripts/benchmark.py could not run: {err}"}
    if proc.returncode != 0 or not target.is_file():
        tail = (proc.stderr or proc.stdout).strip().splitlines()[-3:]
        return {"skipped": f"scripts/benchmark.py exited {proc.returncode}: {' | '.join(tail)}"}
    report = json.loads(target.read_text())
    command = "python scripts/benchmark.py" + (" --quick" if cfg.quick else "")
    text = f"Command: `{command}` (run by `{cfg.command}`)\n\n" + speed_markdown(report)
    (folder / "speed.md").write_text(text)
    return {
        "suites": [k for k in report if k not in ("machine", "started")],
        "tables": {"speed": text},
    }


# --------------------------------------------------------------------- docs, driver
_BLOCK = re.compile(
    r"(<!-- repro:(?P<name>[\w-]+) -->\n)(?P<body>.*?)(<!-- /repro:(?P=name) -->)", re.DOTALL
)


def fill_doc_blocks(path: Path, blocks: dict[str, str]) -> list[str]:
    """Replace the text between ``<!-- repro:NAME -->`` and ``<!-- /repro:NAME -->`` lines.

    Blocks whose name is not in ``blocks`` are left as they are.

    Returns:
        The names of the blocks that were filled.
    """
    text = Path(path).read_text()
    filled: list[str] = []

    def repl(m: re.Match[str]) -> str:
        name = m.group("name")
        if name not in blocks:
            return m.group(0)
        filled.append(name)
        return m.group(1) + blocks[name].rstrip("\n") + "\n" + m.group(4)

    new = _BLOCK.sub(repl, text)
    if new != text:
        Path(path).write_text(new)
    return filled


def fill_docs_from_tables(out: Path) -> dict[str, list[str]]:
    """Refresh the ``repro:NAME`` blocks of ``out/REPRODUCTION.md`` and ``out/BENCHMARKS.md``
    from the tables already written under ``out/tables`` (``NAME.md``), without running
    anything.

    Returns:
        Per document, the names of the blocks that were filled.
    """
    out = Path(out)
    bench, speed = out / "tables" / "benchmark.json", out / "tables" / "speed.md"
    if bench.is_file() and speed.is_file():
        # Re-render the speed figures from the kept JSON, under the original command line.
        header = speed.read_text().split("\n", 1)[0]
        speed.write_text(header + "\n\n" + speed_markdown(json.loads(bench.read_text())))
    blocks = {p.stem: p.read_text() for p in sorted((out / "tables").glob("*.md"))}
    aliases = {"dwa_sec6_2": "dwa"}  # table file -> block name
    for stem, name in aliases.items():
        if stem in blocks:
            blocks[name] = blocks[stem]
    filled = {}
    for doc_name in ("REPRODUCTION.md", "BENCHMARKS.md"):
        path = out / doc_name
        if path.is_file():
            filled[doc_name] = fill_doc_blocks(path, blocks)
    return filled


def _git(*args: str) -> str:
    try:
        proc = subprocess.run(["git", *args], cwd=ROOT, capture_output=True, text=True, timeout=10)
        return proc.stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return ""


def _git_commit() -> str:
    return _git("rev-parse", "--short", "HEAD") or "unknown"


def _code_state() -> dict[str, Any]:
    """The commit and the code files that differ from it (the code a part really ran)."""
    changed = _git(
        "status",
        "--porcelain",
        "--untracked-files=no",
        "--",
        "planners",
        "iacodwa_gym",
        "scripts",
        "maps",
    )
    return {
        "git_commit": _git_commit(),
        "modified_files": [
            line.split(maxsplit=1)[1] for line in changed.splitlines() if line.strip()
        ],
    }


def reproduce(cfg: ReproConfig) -> dict[str, Any]:
    """Run the selected parts, write tables, figures and ``results.json`` under ``cfg.out``.

    Markdown files ``REPRODUCTION.md`` and ``BENCHMARKS.md`` found in ``cfg.out`` get their
    ``<!-- repro:NAME -->`` blocks refreshed with the new tables (see :func:`fill_doc_blocks`).
    An existing ``results.json`` keeps the parts not run this time; every part records its
    command, start time, git commit and the code files modified against it (``meta``).

    Returns:
        The results document (also written to ``out/results.json``).
    """
    cfg.out.mkdir(parents=True, exist_ok=True)
    t_all = time.perf_counter()
    doc: dict[str, Any] = {
        "command": cfg.command,
        "config": {k: v for k, v in dataclasses.asdict(cfg).items() if k != "progress"},
        **_code_state(),
        "machine": {
            "python": platform.python_version(),
            "numpy": np.__version__,
            "cpu": _cpu_name(),
            "machine": platform.machine(),
        },
        "started": time.strftime("%Y-%m-%dT%H:%M:%S"),
        "elapsed_s": {},
    }
    blocks: dict[str, str] = {}

    def part(name: str, fn: Callable[[], dict[str, Any]]) -> dict[str, Any]:
        t0 = time.perf_counter()
        _log(cfg, f"[reproduce] {name} ...")
        meta = {"command": cfg.command, "started": time.strftime("%Y-%m-%dT%H:%M:%S")}
        meta.update(_code_state())
        res = fn()
        doc["elapsed_s"][name] = round(time.perf_counter() - t0, 1)
        meta["elapsed_s"] = doc["elapsed_s"][name]
        res["meta"] = meta
        for key, text in res.get("tables", {}).items():
            blocks[key] = text
        if "skipped" in res:
            blocks[name] = f"Skipped: {res['skipped']}.\n"
            _log(cfg, f"[reproduce] {name} skipped: {res['skipped']}")
        else:
            _log(cfg, f"[reproduce] {name} done in {doc['elapsed_s'][name]} s")
        return res

    if "speed" in cfg.parts:
        doc["speed"] = part("speed", lambda: speed_benchmark(cfg))
    if "table1" in cfg.parts:
        doc["table1"] = part("table1", lambda: gradient_experiment(cfg))
    if "dwa" in cfg.parts:
        doc["dwa"] = part("dwa", lambda: dwa_experiment(cfg))
    if "fusion" in cfg.parts:
        fusion = {t: part(t, lambda t=t: fusion_experiment(cfg, t)) for t in ("table3", "table4")}
        doc.update(fusion)
        doc["claims"] = part("claims", lambda: headline_claims(cfg, fusion))
    if "movingai" in cfg.parts:
        doc["movingai"] = part("movingai", lambda: movingai_quality(cfg))
    if "barn" in cfg.parts:
        doc["barn"] = part("barn", lambda: barn_quality(cfg))
    doc["elapsed_s"]["total"] = round(time.perf_counter() - t_all, 1)
    doc["finished"] = time.strftime("%Y-%m-%dT%H:%M:%S")
    slim = {
        k: ({kk: vv for kk, vv in v.items() if kk != "tables"} if isinstance(v, dict) else v)
        for k, v in doc.items()
    }
    # Parts not run this time keep their earlier results (each part carries its own meta).
    target = cfg.out / "results.json"
    merged: dict[str, Any] = {}
    if target.is_file():
        try:
            merged = json.loads(target.read_text())
        except json.JSONDecodeError:
            merged = {}
    elapsed = {**merged.get("elapsed_s", {}), **slim.get("elapsed_s", {})}
    merged.update(slim)
    merged["elapsed_s"] = elapsed
    target.write_text(json.dumps(to_json(merged), indent=1) + "\n")
    filled = {}
    for doc_name in ("REPRODUCTION.md", "BENCHMARKS.md"):
        path = cfg.out / doc_name
        if path.is_file():
            filled[doc_name] = fill_doc_blocks(path, blocks)
    doc["filled_blocks"] = filled
    return doc
