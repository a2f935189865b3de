"""Run a global planner on a map and print the article's Table 1 statistics.

Examples::

    python scripts/plan.py --planner iaco --map aco_classic_20x20 --runs 20 --plot iaco.png
    python scripts/plan.py --planner aco --map maps/foo.txt --start 0.5,19.5 --goal 19.5,0.5
    python scripts/plan.py --planner astar --scen shared/benchmarks/movingai/mapf/\
room-32-32-4-random-1.scen --limit 50
    python scripts/plan.py --planner theta --scen FILE.scen --line 7 --plot line7.png

With ``--scen`` the ratio is the found length over the file's optimum, which is 8-connected:
an any-angle planner (theta, visibility, ...) may be shorter, which is expected, not a failure.
"""

from __future__ import annotations

import argparse
import ast
import sys
from pathlib import Path
from typing import Any

from iacodwa_bench.cli import exit_codes, join_points, nonneg_int, point, positive_int
from iacodwa_bench.figures import plot_report
from iacodwa_bench.outputs import (
    OutputError,
    atomic_path,
    atomic_write_text,
    check_output,
    strict_json,
)
from iacodwa_bench.progress import add_progress_option
from iacodwa_bench.trials import format_table, run_scenarios, run_trials, warm_up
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
        prog="plan.py",
        description=__doc__.splitlines()[0],
        allow_abbrev=False,
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog=exit_codes("no path found (a run or a scenario line)")
        + "\n\nTimes exclude numba's JIT compilation: the planner first plans once on a tiny"
        "\nmap (its time is reported apart, as compile_time_s).",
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
    p.add_argument(
        "--line",
        type=positive_int,
        metavar="K",
        help="with --scen: plan only line K of the file (1 = the first scenario line), as one"
        " query (--runs, --plot apply), its start and goal converted from Moving AI cells",
    )
    add_progress_option(p, "runs or scenario lines")
    return p


def _load(spec: str) -> Any:
    return load_map(spec)


def _failed_runs_and_outputs(report: dict[str, Any], grid: Any, args: argparse.Namespace) -> None:
    """Print the runs that found no path, then write the ``--json`` and ``--plot`` outputs."""
    for r in report["runs"]:
        if r["status"] != "found":
            print(f"seed {r['seed']}: {r['status']}: {r['message']}")
    if args.json:
        atomic_write_text(args.json, strict_json(report, indent=1) + "\n")
    if args.plot:
        with atomic_path(args.plot) as tmp:
            plot_report(grid, report, tmp)


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(join_points(sys.argv[1:] if argv is None else argv))
    params = dict(args.param)
    if "corner_cutting" in params and args.corner_cutting:
        parser.error("give corner cutting either as --corner-cutting or --param, not both")
    params.setdefault("corner_cutting", args.corner_cutting)
    try:
        for option, path in (("--json", args.json), ("--plot", args.plot)):
            if path is not None:
                check_output(path, option, force=True)
    except OutputError as err:
        print(f"plan.py: error: {err}", file=sys.stderr)
        return 2
    try:
        if args.scen is not None:
            return _main_scen(args, params)
        if args.map is None:
            parser.error("--map is required (unless --scen is given)")
        if args.limit is not None:
            parser.error("--limit only applies with --scen")
        if args.line is not None:
            parser.error("--line only applies with --scen")
        grid = _load(args.map)
        start = args.start if args.start is not None else grid.meta.start
        goal = args.goal if args.goal is not None else grid.meta.goal
        if start is None or goal is None:
            parser.error(f"map {args.map!r} has no default start/goal: give --start and --goal")
        compile_s = warm_up(args.planner, **params)
        report = run_trials(
            args.planner,
            grid,
            start,
            goal,
            args.runs,
            args.seed,
            progress=not args.no_progress,
            **params,
        )
    except (ValueError, OSError) as err:  # MapError is a ValueError
        print(f"plan.py: error: {err}", file=sys.stderr)
        return 2
    report["map"] = args.map
    report["compile_time_s"] = compile_s
    print(
        f"{args.planner} on {args.map}: start {tuple(report['start'])} goal"
        f" {tuple(report['goal'])}, corner cutting {'on' if params['corner_cutting'] else 'off'}"
    )
    print(format_table(args.planner, report["summary"]))
    print(f"warm-up (numba JIT compilation, not in the times): {compile_s:.3f} s")
    _failed_runs_and_outputs(report, grid, args)
    invalid = [r for r in report["runs"] if r["status"] == "invalid query"]
    if invalid:  # a start or goal outside the map or blocked: bad input, not "no path"
        print(f"plan.py: error: {invalid[0]['message']}", file=sys.stderr)
        return 2
    return 0 if report["summary"]["found"] == report["summary"]["runs"] else 1


def _main_scen(args: argparse.Namespace, params: dict[str, Any]) -> int:
    scenarios = read_scen(args.scen)
    if args.line is not None:
        if args.limit is not None:
            raise ValueError("give --line or --limit, not both")
        if args.line > len(scenarios):
            raise ValueError(f"--line {args.line}: {args.scen} has {len(scenarios)} lines")
        return _main_scen_line(args, params, scenarios[args.line - 1])
    if args.limit is not None:
        scenarios = scenarios[: args.limit]
    if not scenarios:
        raise ValueError(f"{args.scen}: no scenario lines")
    map_spec = args.map or str(args.scen.parent / scenarios[0].map_name)
    grid = _load(map_spec)
    compile_s = warm_up(args.planner, **params)
    report = run_scenarios(
        args.planner, grid, scenarios, args.seed, progress=not args.no_progress, **params
    )
    report["compile_time_s"] = compile_s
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
    if s["shorter_than_optimal"]:
        print(
            f"{s['shorter_than_optimal']} line(s) shorter than the file's optimum: {ANY_ANGLE_NOTE}"
        )
    if args.json:
        atomic_write_text(args.json, strict_json(report, indent=1) + "\n")
    if args.plot:
        print("plan.py: --plot with --scen needs --line K; no figure drawn", file=sys.stderr)
    return 0 if s["found"] == s["lines"] else 1


ANY_ANGLE_NOTE = "any-angle: shorter than the 8-connected optimum is expected"


def _main_scen_line(args: argparse.Namespace, params: dict[str, Any], sc: Any) -> int:
    """One line of a .scen file as one query: runs, table, ratio to the optimum, figure."""
    map_spec = args.map or str(args.scen.parent / sc.map_name)
    grid = _load(map_spec)
    if (sc.width, sc.height) != (grid.width, grid.height):
        raise ValueError(
            f"scenario line {args.line} is for a {sc.width}x{sc.height} map,"
            f" the map is {grid.width}x{grid.height}"
        )
    start, goal = sc.start_goal_m(grid)
    report = run_trials(
        args.planner,
        grid,
        start,
        goal,
        args.runs,
        args.seed,
        progress=not args.no_progress,
        **params,
    )
    report.update(map=map_spec, scen=str(args.scen), line=args.line, optimal=sc.optimal_length)
    print(
        f"{args.planner} on {map_spec}, line {args.line} of {args.scen.name}: cells"
        f" {sc.start_xy} -> {sc.goal_xy} (Moving AI x, y), start {tuple(report['start'])} goal"
        f" {tuple(report['goal'])} m, corner cutting {'on' if params['corner_cutting'] else 'off'}"
    )
    print(format_table(args.planner, report["summary"]))
    best = report["summary"]["length"]["best"]
    if best is not None and sc.optimal_length > 0:
        ratio = best / grid.resolution / sc.optimal_length
        report["ratio"] = ratio
        note = f" ({ANY_ANGLE_NOTE})" if ratio < 1.0 - 1e-6 else ""
        print(f"best length / the file's optimum {sc.optimal_length:.4f}: ratio {ratio:.3f}{note}")
    _failed_runs_and_outputs(report, grid, args)
    return 0 if report["summary"]["found"] == report["summary"]["runs"] else 1
