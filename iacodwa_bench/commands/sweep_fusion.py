"""Sweep one fusion setting over a fixed suite of episodes: ``python scripts/sweep_fusion.py``.

``--set KEY=VALUE`` (repeatable, values read as YAML) overrides ``FusionConfig`` fields of
every fused policy, e.g. ``--set corner_tolerance=0.15`` or ``--set align_tolerance=null``.
The suite is the one the choices in docs/DWA.md ("Fusion") were measured on:

* qbot2e: every shipped map (seeds 0-2) plus 5 ``maze`` and 5 ``rooms`` maps (seeds
  1000-1004), ``iacodwa``; executed length (completed to the goal) over the exact point and
  body references of ``scripts/bench_fusion.py``;
* the article's Tables 3-4 set-ups (``paper`` robot, goal within 0.05 m, seeds 0-19),
  ``iacodwa`` and ``acodwa``.

Prints one JSON object: per part, goals, collisions, re-plans, mean length (or ratio), turns
and episode time.
"""

from __future__ import annotations

import argparse
import json

from iacodwa_bench.cli import parse_key_values
from iacodwa_bench.sweep import sweep


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    p.add_argument("--workers", type=int, default=2)
    args = p.parse_args(argv)
    try:
        overrides = parse_key_values(args.set, "--set")
    except ValueError as err:
        p.error(str(err))
    print(json.dumps(sweep(overrides, args.workers), indent=1))
    return 0
