"""What each refinement of iacodwa-plus buys: the ablation table of docs/DWA.md.

``python scripts/ablate_fusion.py [--seeds 2] [--generated 2] [--workers 2] [--json FILE]
[--store FILE [--from-store]] [--backend ray [--address ADDR]]`` prints the Markdown table
(stdout): the article's ``iacodwa``, each of our refinements
(``planners.fusion.REFINEMENTS``) switched on alone, ``iacodwa-plus`` (ours, every
refinement), and each switched off alone, on every shipped map and on fresh generated maps.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from iacodwa_bench.ablation import markdown, run
from iacodwa_bench.cli import (
    add_run_options,
    exit_codes,
    nonneg_int,
    positive_int,
    run_failure,
    run_options,
)
from iacodwa_bench.progress import add_progress_option
from iacodwa_bench.runner import RUN_ERRORS
from iacodwa_bench.summary import to_json

EPILOG = exit_codes("episodes failed twice or a worker died (the rest are stored)")


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(
        prog="ablate_fusion.py",
        description=__doc__.splitlines()[0],
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument(
        "--seeds", type=positive_int, default=2, help="episodes per shipped map (default: 2)"
    )
    p.add_argument(
        "--generated",
        type=nonneg_int,
        default=2,
        help="fresh maps per generator family (default: 2)",
    )
    p.add_argument("--json", type=Path, help="also write every episode and summary here")
    add_run_options(p, workers=1)
    add_progress_option(p, "episodes")
    args = p.parse_args(argv)
    opts = run_options(p, args, not args.no_progress, argv)
    try:
        result = run(args.seeds, args.generated, opts)
    except RUN_ERRORS as err:
        return run_failure(p.prog, err, opts.store)
    print(markdown(result))
    if args.json:
        args.json.write_text(json.dumps(to_json(result), indent=2, allow_nan=False) + "\n")
    return 0
