"""Speed of one DWA / IDWA control step, as JSON: ``python scripts/bench_dwa.py [--quick]``.

Cases: the article's Table 2 resolutions (a 5 x 11 window), and a 320-rollout window at the
``qbot2e`` limits (8 v x 40 omega samples, 30 steps of 0.1 s each, like the widely used
PythonRobotics example), each with obstacles from the map's distance field and from a
360-beam scan. Targets: <= 1 ms per step at the paper's resolutions, <= 2 ms with 320 rollouts
(map obstacles). The median of repeated steps is reported, in milliseconds.
"""

from __future__ import annotations

import argparse
import json

from iacodwa_bench.cli import exit_codes
from iacodwa_bench.speed import run_dwa


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__.splitlines()[0],
        epilog=exit_codes("(not used: a finished run exits 0)"),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--quick", action="store_true", help="fewer repetitions")
    args = parser.parse_args(argv)
    print(json.dumps(run_dwa(quick=args.quick), indent=2))
    return 0
