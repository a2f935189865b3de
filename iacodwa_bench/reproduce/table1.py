"""Table 1 and Figures 6-7 of the article (Section 6.1, the gradient experiment): the gradient
steps Experiment 1-3, ACO and IACO, with A* and Theta* as modern references, seeded runs each on
``aco_classic_20x20``."""

from __future__ import annotations

import platform
from typing import Any

from iacodwa_bench.figures import gradient_figures
from iacodwa_bench.reproduce.config import ReproConfig, cpu_name, task_of, write_table
from iacodwa_bench.reproduce.numbers import PAPER_TABLE1
from iacodwa_bench.summary import fmt_cell, markdown_table, write_csv
from iacodwa_bench.trials import run_trials
from iacodwa_gym.maps import load_map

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


def run_table1(grid: Any, start: Any, goal: Any, runs: int, seed: int) -> dict[str, dict[str, Any]]:
    """Per row of ``TABLE1_ROWS``: :func:`iacodwa_bench.trials.run_trials` with ``runs``
    seeds from ``seed``, serially (the computing-time column is wall time per query)."""
    return {
        label: run_trials(name, grid, start, goal, runs=runs, seed=seed)
        for label, name in TABLE1_ROWS
    }


def table1_tables(
    cfg: ReproConfig, start: Any, goal: Any, n: int, reports: dict[str, dict[str, Any]]
) -> dict[str, str]:
    """Write ``tables/table1.{md,csv}``, ``table1_runs.csv`` and ``table1_paper.md``; return
    the Markdown texts by block name."""
    md_rows, csv_rows, run_rows = [], [], []
    for label, name in TABLE1_ROWS:
        s = reports[label]["summary"]
        iterative = name not in ("astar", "theta")

        def trio(key: str, fmt: str, s: dict[str, Any] = s, on: bool = True) -> list[str]:
            return [fmt_cell(s[key][k], fmt) if on else "-" for k in ("best", "worst", "mean")]

        md_rows.append(
            [label, f"`{name}`", f"{s['found']}/{s['runs']}"]
            + trio("length", ".4f")
            + trio("turns", ".0f")[:2]
            + [fmt_cell(s["turns"]["mean"], ".1f")]
            + trio("iterations_to_best", ".0f", on=iterative)[:2]
            + ([fmt_cell(s["iterations_to_best"]["mean"], ".1f")] if iterative else ["-"])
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
        f" one query on {platform.machine()} ({cpu_name()})."
    )
    tables = {
        "table1": write_table(cfg, "table1", caption, headers, md_rows, csv_headers, csv_rows)
    }
    write_csv(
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
        + [fmt_cell(v, ".4f") for v in vals[0]]
        + [fmt_cell(v, ".0f") for v in vals[1]]
        + [fmt_cell(v, ".0f") for v in vals[2]]
        + [fmt_cell(v, ".4f") for v in vals[3]]
        for label, vals in PAPER_TABLE1.items()
    ]
    tables["table1_paper"] = (
        "Quoted from the article's Table 1 (its own 20x20 map, MATLAB R2019a on an i7-7500U;"
        " not comparable cell by cell with ours).\n\n"
        + markdown_table(["algorithm"] + headers[3:], paper_rows)
        + "\n"
    )
    (cfg.out / "tables" / "table1_paper.md").write_text(tables["table1_paper"])
    return tables


def gradient_experiment(cfg: ReproConfig) -> dict[str, Any]:
    """Table 1 (gradient experiment) and Figures 6-7 on ``aco_classic_20x20``, task table1.

    Every planner of ``TABLE1_ROWS`` runs ``cfg.n_runs(20, 3)`` times with seeds
    ``cfg.seed + i``, serially (the computing-time column is wall time per query).

    Returns:
        ``{"map", "task", "runs", "rows": {label: summary}, "tables", "figures"}``.
    """
    grid = load_map("aco_classic_20x20")
    start, goal = task_of(grid, "table1")
    n = cfg.n_runs(20, 3)
    reports = run_table1(grid, start, goal, n, cfg.seed)
    tables = table1_tables(cfg, start, goal, n, reports)
    figures = gradient_figures(cfg.out, grid, start, goal, reports, TABLE1_ROWS)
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
