"""Run a global planner on a map and print the article's Table 1 statistics.

Examples::

    python scripts/plan.py --planner iaco --map aco_classic_20x20 --runs 20 --plot iaco.png
    python scripts/plan.py --planner aco --map maps/foo.txt --start 0.5,19.5 --goal 19.5,0.5
    python scripts/plan.py --planner astar --scen shared/benchmarks/movingai/mapf/\
room-32-32-4-random-1.scen --limit 50
"""

from __future__ import annotations

import argparse
import ast
import json
import sys
from pathlib import Path
from typing import Any

from iacodwa_bench.cli import nonneg_int, point, positive_int
from iacodwa_bench.figures import plot_report
from iacodwa_bench.trials import format_table, run_scenarios, run_trials
from iacodwa_gym.maps import load_map
from iacodwa_gym.maps.io import read_scen
from planners.registry import planner_names


def _param(text: str) -> tuple[str, Any]:
    key, sep, value = text.partition("=")
    if not sep or not key.strip():
        raise argparse.ArgumentTypeError(f"expected KEY=VALUE, got {text!r}")
    try:
        parsed: Any = ast.literal_eval(value)
    except (ValueError, SyntaxError):
        parsed = value  # a bare word, e.g. heuristic=goal
    return key.strip(), parsed


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="plan.py", description=__doc__.splitlines()[0], allow_abbrev=False
    )
    p.add_argument(
        "--planner",
        required=True,
        choices=planner_names(),
        metavar="NAME",
        help=f"one of: {', '.join(planner_names())}",
    )
    p.add_argument(
        "--map",
        help="map file or shipped map name (default with --scen: the"
        " scenario's map beside the .scen file)",
    )
    p.add_argument("--start", type=point, help="X,Y in metres (default: the map's)")
    p.add_argument("--goal", type=point, help="X,Y in metres (default: the map's)")
    p.add_argument("--runs", type=positive_int, default=1, help="seeded runs (seeds S, S+1, ...)")
    p.add_argument("--seed", type=nonneg_int, default=0, help="first seed")
    p.add_argument(
        "--corner-cutting",
        action="store_true",
        help="allow diagonal moves past blocked corners (default: not allowed)",
    )
    p.add_argument(
        "--param",
        type=_param,
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="planner parameter, e.g. --param R=0.5 (repeatable)",
    )
    p.add_argument("--json", type=Path, metavar="FILE", help="write the full report as JSON")
    p.add_argument(
        "--plot",
        type=Path,
        metavar="FILE.png",
        help="draw the map, paths and key nodes, and the convergence curves",
    )
    p.add_argument(
        "--scen",
        type=Path,
        metavar="FILE.scen",
        help="run a Moving AI scenario file instead of one query",
    )
    p.add_argument("--limit", type=positive_int, metavar="K", help="first K scenario lines only")
    return p


def _load(spec: str) -> Any:
    return load_map(spec)


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    params = dict(args.param)
    if "corner_cutting" in params and args.corner_cutting:
        parser.error("give corner cutting either as --corner-cutting or --param, not both")
    params.setdefault("corner_cutting", args.corner_cutting)
    try:
        if args.scen is not None:
            return _main_scen(args, params)
        if args.map is None:
            parser.error("--map is required (unless --scen is given)")
        if args.limit is not None:
            parser.error("--limit only applies with --scen")
        grid = _load(args.map)
        start = args.start if args.start is not None else grid.meta.start
        goal = args.goal if args.goal is not None else grid.meta.goal
        if start is None or goal is None:
            parser.error(f"map {args.map!r} has no default start/goal: give --start and --goal")
        report = run_trials(args.planner, grid, start, goal, args.runs, args.seed, **params)
    except (ValueError, OSError) as err:  # MapError is a ValueError
        print(f"plan.py: error: {err}", file=sys.stderr)
        return 2
    report["map"] = args.map
    print(
        f"{args.planner} on {args.map}: start {tuple(report['start'])} goal"
        f" {tuple(report['goal'])}, corner cutting {'on' if params['corner_cutting'] else 'off'}"
    )
    print(format_table(args.planner, report["summary"]))
    for r in report["runs"]:
        if r["status"] != "found":
            print(f"seed {r['seed']}: {r['status']}: {r['message']}")
    if args.json:
        args.json.write_text(json.dumps(report, indent=1) + "\n")
    if args.plot:
        plot_report(grid, report, args.plot)
    return 0 if report["summary"]["found"] == report["summary"]["runs"] else 1


def _main_scen(args: argparse.Namespace, params: dict[str, Any]) -> int:
    scenarios = read_scen(args.scen)
    if args.limit is not None:
        scenarios = scenarios[: args.limit]
    if not scenarios:
        raise ValueError(f"{args.scen}: no scenario lines")
    map_spec = args.map or str(args.scen.parent / scenarios[0].map_name)
    grid = _load(map_spec)
    report = run_scenarios(args.planner, grid, scenarios, args.seed, **params)
    report["map"] = map_spec
    report["scen"] = str(args.scen)
    print(
        f"{args.planner} on {map_spec} ({len(scenarios)} lines of {args.scen.name}),"
        f" corner cutting {'on' if params['corner_cutting'] else 'off'}"
    )
    print(f"{'line':>5} {'start':>11} {'goal':>11} {'optimal':>11} {'found':>11} {'ratio':>9}")
    for r in report["lines"]:
        found = "-" if r["length"] is None else f"{r['length']:.4f}"
        ratio = "-" if r["ratio"] is None else f"{r['ratio']:.6f}"
        print(
            f"{r['line']:>5} {str(tuple(r['start'])):>11} {str(tuple(r['goal'])):>11}"
            f" {r['optimal']:>11.4f} {found:>11} {ratio:>9}"
        )
    s = report["summary"]
    print(
        f"found {s['found']}/{s['lines']}; ratio mean {s['ratio_mean']}, min {s['ratio_min']},"
        f" max {s['ratio_max']}; {s['optimal_within_1e-6']} lines optimal within 1e-6"
    )
    if args.json:
        args.json.write_text(json.dumps(report, indent=1) + "\n")
    if args.plot:
        print("plan.py: --plot is ignored with --scen", file=sys.stderr)
    return 0 if s["found"] == s["lines"] else 1
