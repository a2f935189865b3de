"""IndoorAGV-v0 speed: env.step per second with random actions on a 50 x 50 map.

``python scripts/bench_env.py [--quick]`` prints JSON; ``scripts/benchmark.py`` calls
:func:`iacodwa_bench.speed.run_env`. Figures are medians over several runs in one process;
each run plays
``steps`` random actions (drawn beforehand from a seeded generator), resetting whenever an
episode ends, so reset and the final-step metrics are included ("unwrapped": the env class,
"gym_make": through gym.make's checker wrappers). Random actions hit a wall every ~100
steps; "no_resets" drives on through contacts (``on_collision="continue"``) for the cost of
a step alone. The targets apply to the default configuration ("unwrapped").
"""

from __future__ import annotations

import argparse
import json

from iacodwa_bench.cli import exit_codes
from iacodwa_bench.speed import run_env


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__.splitlines()[0],
        epilog=exit_codes("(not used: a finished run exits 0)"),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--quick", action="store_true", help="fewer and shorter runs")
    args = parser.parse_args(argv)
    print(json.dumps(run_env(quick=args.quick), indent=2))
    return 0
