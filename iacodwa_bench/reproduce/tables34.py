"""Tables 3-4 and Figures 10-11 of the article (Section 6.3): DWA, ACO, the ACO-DWA fusion
stand-in, IACO-DWA and A*-DWA played in IndoorAGV-v0; and the abstract's headline claims (9.9 /
14.1 % shorter paths and 60.0 / 54.8 % fewer turns against ACO), ours beside them."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from iacodwa_bench.evaluation import EpisodeSpec
from iacodwa_bench.figures import fusion_figure
from iacodwa_bench.reproduce.config import (
    ReproConfig,
    iacodwa_planner,
    robot_text,
    task_of,
    write_table,
)
from iacodwa_bench.reproduce.numbers import PAPER_CLAIMS, PAPER_FUSION
from iacodwa_bench.reproduce.sec62 import GOAL_TOLERANCE
from iacodwa_bench.summary import fmt_cell, stats, write_csv
from iacodwa_gym.maps import OccupancyGrid, load_map
from iacodwa_gym.metrics import path_metrics
from iacodwa_gym.robot import get_preset
from planners.registry import make_planner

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
    ("IACO-DWA-plus (ours)", "policy", "iacodwa-plus", {}),
    ("A*-DWA (ours)", "policy", "astar-dwa", {}),
)

#: The article's row (numbers.PAPER_FUSION) each of ours stands beside.
ARTICLE_ROW = {
    "DWA": "DWA",
    "ACO": "ACO",
    "ACO-DWA ([35] stand-in)": "[35]",
    "IACO-DWA": "IACO-DWA",
    "IACO-DWA-plus (ours)": "IACO-DWA",
}

NEAR_GOAL = 0.2  # metres: "came near the goal" column of Tables 3-4 (the env's default tolerance)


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
        row[metric] = stats((e.get(metric) for e in ok), larger, finite_only=True)
    return row


def fusion_experiment(cfg: ReproConfig, table: str) -> dict[str, Any]:
    """Table 3 (``table="table3"``) or Table 4 (``"table4"``) and Figure 10 or 11.

    Table 3: aco_classic_20x20, task sec_6_3_1 (start (1.5, 0.5), goal (18.5, 18.5)).
    Table 4: paper_50x50, start (3.5, 0.5), goal (47.5, 45.5); in quick mode the 20x20
    paper_env2_20x20 (task detour) stands in for it. Policies are played in IndoorAGV-v0 with
    the ``paper`` robot and a goal tolerance of 0.05 m; episode i uses seed ``seed + i``
    (the env draws the initial heading from it, the planners their seeds).
    """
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
    start, goal = task_of(grid, task)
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
    episodes = cfg.play(specs)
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
    tables = fusion_tables(
        cfg, table, map_name, task, start, goal, n, robot, spec_rows, by_label, rows
    )
    fig_name = f"fig{10 if table == 'table3' else 11}_{map_name}.png"
    figures = [fusion_figure(cfg.out, grid, start, goal, by_label, figure, fig_name)]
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


def fusion_tables(
    cfg: ReproConfig,
    table: str,
    map_name: str,
    task: str | None,
    start: Any,
    goal: Any,
    n: int,
    robot: Any,
    spec_rows: list[tuple[str, str, str, dict[str, Any]]],
    by_label: dict[str, list[dict[str, Any]]],
    rows: dict[str, dict[str, Any]],
) -> dict[str, str]:
    """Write ``tables/<table>.{md,csv}`` and ``<table>_runs.csv``; return the Markdown text."""
    md_rows, csv_rows, run_rows = [], [], []
    deg = 180.0 / math.pi
    for label, kind, name, params in spec_rows:
        r = rows[label]
        shown = f"`{name}`" + "".join(f" {k}={v}" for k, v in params.items())
        scale = deg
        article = PAPER_FUSION[table].get(ARTICLE_ROW.get(label, ""))
        if article is None:
            article_cells = ["", ""]
        elif article[0] is None:
            article_cells = ["not reached", "-"]
        else:
            article_cells = [f"{article[0]:.4f}", str(article[1])]
        md_rows.append(
            [
                label,
                shown + (" (path)" if kind == "planner" else ""),
                *article_cells,
                f"{r['reached']}/{r['runs']}",
                "-" if kind == "planner" else str(r["collisions"]),
                "-" if kind == "planner" else f"{r['near_goal']}/{r['runs']}",
                fmt_cell(r["path_length"]["best"], ".2f"),
                fmt_cell(r["path_length"]["mean"], ".2f"),
                fmt_cell(r["turns"]["best"], ".0f"),
                fmt_cell(r["turns"]["mean"], ".1f"),
                fmt_cell(_scaled(r["total_heading_change"]["mean"], scale), ".0f"),
                fmt_cell(r["max_curvature"]["mean"], ".2f"),
                fmt_cell(r["min_clearance"]["worst"], ".3f"),
                fmt_cell(r["min_clearance"]["mean"], ".3f"),
                "-" if kind == "planner" else fmt_cell(r["time_s"]["mean"], ".1f"),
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
        "article: length m",
        "article: turns",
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
        f" {robot_text(robot)}, goal tolerance 0.05 m,"
        " random initial heading per seed; planner rows (path) are the global path itself"
        " scored with `path_metrics` on the raw map. Geometric columns are over the runs that"
        ' reached the goal (best = the article\'s "optimal value of the 20 times");'
        f" clearance = distance from the {robot.radius:g} m body to the nearest obstacle"
        " (negative = overlap); heading change = total |heading change| along the path;"
        f' "within {NEAR_GOAL:g} m" = runs whose path came that close to the goal, reached or'
        " not. The article's columns: its Table " + number + " (its own map, not public), beside"
        " the row that stands for it; `iacodwa` is the article's method, `iacodwa-plus` our"
        " refinement of it, `astar-dwa` a baseline of ours."
    )
    if cfg.quick and table == "table4":
        caption += " QUICK MODE: a 20x20 map stands in for the 50x50 map."
    tables = {table: write_table(cfg, table, caption, headers, md_rows, csv_headers, csv_rows)}
    write_csv(
        cfg.out / "tables" / f"{table}_runs.csv",
        ["algorithm", "name", "seed", "success", "collision", "reason"]
        + [m for m, _ in _FUSION_METRICS]
        + ["replans", "closest_to_goal_m"],
        run_rows,
    )
    return tables


def _scaled(value: float | None, scale: float) -> float | None:
    return None if value is None else value * scale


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
        aco, other = rows["ACO"], rows["ACO-DWA ([35] stand-in)"]
        paper = PAPER_CLAIMS[table]
        per_policy = {
            policy: _claims(pct, rows[label], aco, other) for policy, label in CLAIMED.items()
        }
        out[table] = {
            policy: {
                k: {"paper": paper[k], "ours_best": b, "ours_mean": m}
                for k, (b, m) in claims.items()
            }
            for policy, claims in per_policy.items()
        }
        what = {
            "length_vs_aco_pct": "path length vs ACO",
            "turns_vs_aco_pct": "turns vs ACO",
            "length_vs_fusion35_pct": "path length vs ACO-DWA ([35] / stand-in)",
        }
        for key in what:
            cells = [f"Table {table[-1]} ({res['map']})", what[key], f"{paper[key]:.1f} %"]
            for policy in CLAIMED:
                best, mean = per_policy[policy][key]
                cells += [_pct(best), _pct(mean)]
                csv_rows.append([table, res["map"], policy, key, paper[key], best, mean])
            md_rows.append(cells)
    caption = (
        "Headline claims (abstract, Sections 6.3.1-6.3.2): reduction = (reference - ours)"
        " / reference, of the best values over the runs (as the article), and of the means,"
        " for the article's method (`iacodwa`) and our refinement (`iacodwa-plus`)."
        " Positive = shorter / fewer turns. ACO is the traditional ACO with eta = 1/d_je (the"
        " reading that reproduces the article's ACO results, docs/PLANNERS.md). The paper's"
        ' "vs [35]" for the 50x50 map is computed from its Table 4 (64.7160 -> 63.6731 m).'
        " `-` = a row without any run that reached the goal."
    )
    headers = ["experiment", "reduction of", "article"]
    for policy in CLAIMED:
        headers += [f"`{policy}` (best of runs)", f"`{policy}` (means)"]
    out["tables"] = {
        "claims": write_table(
            cfg,
            "claims",
            caption,
            headers,
            md_rows,
            ["table", "map", "policy", "claim", "paper_pct", "ours_best_pct", "ours_mean_pct"],
            csv_rows,
        )
    }
    return out


#: The policies whose reductions the claims table gives, and their rows in Tables 3-4.
CLAIMED = {"iacodwa": "IACO-DWA", "iacodwa-plus": "IACO-DWA-plus (ours)"}


def _claims(pct: Any, ours: dict, aco: dict, other: dict) -> dict[str, tuple[Any, Any]]:
    return {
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


def _pct(value: float | None) -> str:
    return "-" if value is None else f"{value:+.1f} %"
