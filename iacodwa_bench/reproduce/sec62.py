"""Section 6.2 of the article (Figures 3/8 and 4/9): traditional DWA against the improved
obstacle term (Eq. 24) and the key-node term (Eq. 25) on ``paper_env2_20x20``, closed loop
with :func:`iacodwa_bench.closed_loop.simulate` and the article's robot (Table 2)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from iacodwa_bench.closed_loop import simulate
from iacodwa_bench.evaluation import EpisodeSpec
from iacodwa_bench.figures import dwa_figures
from iacodwa_bench.reproduce.config import (
    ReproConfig,
    iacodwa_planner,
    robot_text,
    task_of,
    write_table,
)
from iacodwa_bench.summary import fmt_cell, stats, write_csv
from iacodwa_gym.maps import OccupancyGrid, load_map
from iacodwa_gym.metrics import clearance, count_turns, smoothness
from iacodwa_gym.robot import get_preset
from planners.dwa import DWAConfig, DWAPlanner
from planners.registry import make_planner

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
#: The kind of the Section 6.2 rows in a results store (part of their keys).
ROW_KIND = "dwa-sec6.2"


def dwa_spec(task: str, label: str, seed: int, heading: float | None) -> EpisodeSpec:
    """The spec of one Section 6.2 run: variant ``label`` (of :data:`DWA_VARIANTS`) on
    ``task`` of paper_env2_20x20; heading None is the article's initial heading (towards the
    first target), else the given one, radians."""
    return EpisodeSpec(label, seed, {"map": "paper_env2_20x20", "task": task, "heading": heading})


def dwa_run(spec: EpisodeSpec) -> dict[str, Any]:
    """One closed-loop run of :func:`dwa_spec` (the runner's episode function); poses and
    key nodes as lists, as the results store gives them back."""
    label, seed = spec.policy, spec.seed
    task, heading = spec.env_kwargs["task"], spec.env_kwargs["heading"]
    _, overrides, tracks = next(v for v in DWA_VARIANTS if v[0] == label)
    grid = load_map("paper_env2_20x20")
    start, goal = task_of(grid, task)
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
        "poses": poses[:, :2].tolist(),
        "key_nodes": None if key_nodes is None else np.asarray(key_nodes).tolist(),
    }


def _iaco_key_nodes(
    grid: OccupancyGrid, start: Any, goal: Any, seed: int, radius: float
) -> np.ndarray | None:
    """Key nodes of the iacodwa preset's global path (IACO, R = 0.5), planned on the map
    inflated by ``radius`` as the fusion policy does (the raw map if inflation disconnects
    the task)."""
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
    n = cfg.n_runs(20, 1)
    specs = []
    for task in DWA_TASKS:
        for label, _, _ in DWA_VARIANTS:
            specs.append(dwa_spec(task, label, cfg.seed, None))
            for i in range(n):
                heading = float(np.random.default_rng(cfg.seed + i).uniform(-math.pi, math.pi))
                specs.append(dwa_spec(task, label, cfg.seed + i, heading))
    results = cfg.play(specs, episode_fn=dwa_run, kind=ROW_KIND)
    for r in results:  # arrays for the figures, whether played now or read from the store
        r["poses"] = np.asarray(r["poses"], dtype=float)
        if r["key_nodes"] is not None:
            r["key_nodes"] = np.asarray(r["key_nodes"], dtype=float)
    tables, rows = dwa_tables(cfg, n, results)
    grid = load_map("paper_env2_20x20")
    tasks = {task: task_of(grid, task) for task in DWA_TASKS}
    figures = dwa_figures(cfg.out, grid, tasks, DWA_VARIANTS, results)
    return {"runs": n, "rows": rows, "tables": tables, "figures": figures}


def dwa_tables(
    cfg: ReproConfig, n: int, results: list[dict[str, Any]]
) -> tuple[dict[str, str], dict[str, dict[str, Any]]]:
    """Per task and variant: the summary row; write ``tables/dwa_sec6_2.{md,csv}`` and
    ``dwa_sec6_2_runs.csv``. Returns the Markdown texts by block name and the rows."""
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
                "path_length": stats((r["path_length"] for r in ok), finite_only=True),
                "time_s": stats((r["time_s"] for r in ok), finite_only=True),
                "turns": stats((r["turns"] for r in ok), finite_only=True),
                "min_clearance": stats((r["min_clearance"] for r in ok), True, finite_only=True),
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
                    fmt_cell(row["path_length"]["best"]),
                    fmt_cell(row["path_length"]["mean"]),
                    fmt_cell(row["time_s"]["mean"], ".1f"),
                    fmt_cell(row["turns"]["mean"], ".1f"),
                    fmt_cell(row["min_clearance"]["worst"], ".3f"),
                    fmt_cell(row["final_distance_mean"], ".2f"),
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
        + robot_text(get_preset("paper"))
        + ", forecast 3 s, goal reached within 0.05 m, at most 120 s, closed loop with"
        " `iacodwa_bench.closed_loop.simulate` (no physics)."
        f" {n} run(s) per row with a random initial"
        f" heading (seeds {cfg.seed}-{cfg.seed + n - 1}) plus one nominal run facing the first"
        " target. Length, time, turns and clearance over the runs that reached the goal;"
        " final distance over all runs. Key nodes: the iacodwa preset's global planner"
        f" (`{planner_name}`{planner_args}) on the map inflated by the robot radius."
    )
    tables = {
        "dwa": write_table(cfg, "dwa_sec6_2", caption, headers, md_rows, csv_headers, csv_rows)
    }
    write_csv(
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
    return tables, rows
