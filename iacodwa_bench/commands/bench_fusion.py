"""Fusion policies (global planner + DWA) in IndoorAGV-v0: speed and quality, as JSON.

``python scripts/bench_fusion.py [--quick]`` (or ``scripts/benchmark.py --suite fusion``):
wall time of full ``iacodwa`` episodes on ``paper_50x50`` (target <= 2 s) with a breakdown
(global planning, DWA steps, env steps), and the quality of ``iacodwa`` and ``acodwa`` on
``aco_classic_20x20`` and ``paper_50x50``.

``python scripts/bench_fusion.py --tables [--seeds 3] [--generated 10] [--json FILE]
[--workers N] [--store FILE [--from-store]] [--backend ray [--address ADDR]]``: the
quality tables of docs/DWA.md ("Fusion"): success, collisions, executed length against two
exact references, and turns, for every policy on every shipped map (``--seeds`` episodes each,
random initial heading) and on ``--generated`` fresh maps of every generator family. The
references: "point", the exact any-angle shortest path of the robot's centre on the raw map
(planner ``visibility``), which no robot with a body can drive; "body", the exact shortest
path of a disc of the robot's radius (``visibility`` with ``radius``: every point keeps the
radius from obstacles), the shortest drive there is.

Every episode is one ``gym.make`` + ``reset(seed)``; the reference is planned on the map and
start / goal that ``reset`` returned. Lengths are metres, times seconds.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from iacodwa_bench.bench_fusion import POLICIES, SHIPPED, markdown, quality, run
from iacodwa_bench.cli import add_run_options, exit_codes, run_failure, run_options
from iacodwa_bench.cli_help import HelpFormatter
from iacodwa_bench.progress import add_progress_option
from iacodwa_bench.runner import RUN_ERRORS, RunOptions
from iacodwa_gym.maps.generators import GENERATOR_FAMILIES


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(
        prog="bench_fusion.py",
        description=__doc__.splitlines()[0],
        formatter_class=HelpFormatter,
        epilog=exit_codes("episodes failed twice or a worker died (the rest are stored)"),
    )
    p.add_argument("--quick", action="store_true", help="fewer repetitions")
    p.add_argument("--tables", action="store_true", help="the full quality tables")
    p.add_argument("--seeds", type=int, default=3, help="episodes per shipped map")
    p.add_argument("--generated", type=int, default=10, help="maps per generator family")
    p.add_argument(
        "--policy",
        action="append",
        help=f"policies (repeatable; none given: {', '.join(POLICIES)})",
    )
    p.add_argument(
        "--map", action="append", help="shipped maps / families (repeatable; none given: all)"
    )
    p.add_argument("--robot", default="qbot2e", help="robot preset (qbot2e, paper)")
    p.add_argument("--json", type=Path, help="also write the JSON here")
    add_run_options(p, workers=1)
    add_progress_option(p, "episodes")
    p.add_argument(
        "--progress",
        action="store_true",
        help="accepted for old command lines: progress is on by default (see --no-progress)",
    )
    args = p.parse_args(argv)
    opts = run_options(p, args, not args.no_progress, argv)
    try:
        result, text = _play(args, opts)
    except RUN_ERRORS as err:
        return run_failure(p.prog, err, opts.store)
    print(text)
    if args.json:
        args.json.write_text(json.dumps(result, indent=2) + "\n")
    return 0


def _play(args: argparse.Namespace, opts: RunOptions) -> tuple[dict[str, Any], str]:
    if args.tables:
        chosen = args.map or list(SHIPPED) + list(GENERATOR_FAMILIES)
        maps = tuple(m for m in chosen if m not in GENERATOR_FAMILIES)
        fams = tuple(m for m in chosen if m in GENERATOR_FAMILIES)
        result = quality(
            tuple(args.policy or POLICIES),
            maps,
            args.seeds,
            fams,
            args.generated,
            args.robot,
            opts,
        )
        result["markdown"] = markdown(result)
        print(result["markdown"], file=sys.stderr)
        text = json.dumps({k: v for k, v in result.items() if k != "episodes"}, indent=2)
    else:
        result = run(quick=args.quick, opts=opts)
        text = json.dumps(result, indent=2)
    return result, text
