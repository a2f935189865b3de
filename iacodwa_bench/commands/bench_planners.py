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

import argparse
import json
from pathlib import Path

from iacodwa_bench.bench_planners import MOVINGAI_LINES, bench_movingai, run
from iacodwa_bench.cli import exit_codes
from iacodwa_bench.progress import add_progress_option


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__.splitlines()[0],
        epilog=exit_codes("(not used: a finished run exits 0)"),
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
    parser.add_argument(
        "--workers", type=int, default=1, help="processes for the Moving AI check (default 1)"
    )
    parser.add_argument("--out", type=Path, help="also write the JSON here")
    add_progress_option(parser, "maps and scenario files")
    args = parser.parse_args(argv)
    if args.movingai_lines < 0 or args.workers < 1:
        parser.error("--movingai-lines must be >= 0 and --workers >= 1")
    if args.movingai_only:
        result = bench_movingai(args.movingai_lines, args.workers, not args.no_progress)
    else:
        result = run(args.quick, args.movingai_lines, args.workers, not args.no_progress)
    text = json.dumps(result, indent=1)
    print(text)
    if args.out:
        args.out.write_text(text + "\n")
    return 0
