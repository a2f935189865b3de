"""What each refinement of iacodwa-plus buys: the ablation table of docs/DWA.md.

``python scripts/ablate_fusion.py [--seeds 2] [--generated 2] [--workers 2] [--json FILE]``
prints the Markdown table (stdout): the article's ``iacodwa``, each of our refinements
(``planners.fusion.REFINEMENTS``) switched on alone, ``iacodwa-plus`` (ours, every
refinement), and each switched off alone, on every shipped map and on fresh generated maps.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from iacodwa_bench.ablation import markdown, run
from iacodwa_bench.cli import exit_codes, nonneg_int, positive_int
from iacodwa_bench.progress import add_progress_option
from iacodwa_bench.summary import to_json

EPILOG = exit_codes("(not used: a finished run exits 0)")


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(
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
    p.add_argument("--workers", type=positive_int, default=1, help="worker processes (default: 1)")
    p.add_argument("--json", type=Path, help="also write every episode and summary here")
    add_progress_option(p, "episodes")
    args = p.parse_args(argv)
    result = run(args.seeds, args.generated, args.workers, progress=not args.no_progress)
    print(markdown(result))
    if args.json:
        args.json.write_text(json.dumps(to_json(result), indent=2, allow_nan=False) + "\n")
    return 0
