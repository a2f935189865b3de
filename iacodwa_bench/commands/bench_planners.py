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
``run(quick=True)``) does 3 seeds, one corner-cutting setting and 5 lines per file. Every
seeded run and scenario file is one row through the experiment runner: ``--workers N``,
``--store FILE [--from-store]``, ``--backend ray [--address ADDR]``. A run's ``time_s`` is
measured where it ran (a row read back from the store keeps the time it was played in).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from iacodwa_bench.bench_planners import MOVINGAI_LINES, bench_movingai, run
from iacodwa_bench.cli import add_run_options, exit_codes, run_failure, run_options
from iacodwa_bench.progress import add_progress_option
from iacodwa_bench.runner import RUN_ERRORS


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="bench_planners.py",
        description=__doc__.splitlines()[0],
        epilog=exit_codes("runs failed twice or a worker died (the rest are stored)"),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--quick", action="store_true", help="3 seeds, fewer cases")
    parser.add_argument(
        "--movingai-lines",
        type=int,
        default=MOVINGAI_LINES,
        metavar="N",
        help=f"scenario lines per Moving AI file (default {MOVINGAI_LINES}; 0: every line)",
    )
    parser.add_argument(
        "--movingai-only", action="store_true", help="only the Moving AI check (no colonies)"
    )
    parser.add_argument("--out", type=Path, help="also write the JSON here")
    add_run_options(parser, workers=1)
    add_progress_option(parser, "planner runs and scenario files")
    args = parser.parse_args(argv)
    if args.movingai_lines < 0:
        parser.error("--movingai-lines must be >= 0")
    opts = run_options(parser, args, not args.no_progress, argv)
    try:
        if args.movingai_only:
            result = bench_movingai(args.movingai_lines, opts)
        else:
            result = run(args.quick, args.movingai_lines, opts)
    except RUN_ERRORS as err:
        return run_failure(parser.prog, err, opts.store)
    text = json.dumps(result, indent=1)
    print(text)
    if args.out:
        args.out.write_text(text + "\n")
    return 0
