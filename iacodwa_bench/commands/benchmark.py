"""Speed figures of the project as JSON: `python scripts/benchmark.py [--suite NAME ...]`.

The suites are :data:`iacodwa_bench.speed.SUITES`, run in this process.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from iacodwa_bench.cli import exit_codes
from iacodwa_bench.progress import add_progress_option
from iacodwa_bench.speed import SUITES, benchmark_report


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__.splitlines()[0],
        epilog=exit_codes("(not used: a finished run exits 0)"),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--suite", action="append", choices=SUITES, help="run only these suites")
    parser.add_argument("--quick", action="store_true", help="fewer repetitions (smoke test)")
    parser.add_argument("--out", type=Path, help="also write the JSON to this file")
    add_progress_option(parser, "suites")
    args = parser.parse_args(argv)
    report = benchmark_report(args.suite, quick=args.quick, progress=not args.no_progress)
    text = json.dumps(report, indent=2)
    print(text)
    if args.out:
        args.out.write_text(text + "\n")
    return 0
