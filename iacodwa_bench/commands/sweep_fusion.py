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
import sys
import textwrap

from iacodwa_bench.cli import (
    add_run_options,
    exit_codes,
    parse_key_values,
    run_failure,
    run_options,
)
from iacodwa_bench.cli_help import HelpFormatter
from iacodwa_bench.progress import add_progress_option
from iacodwa_bench.runner import RUN_ERRORS
from iacodwa_bench.sweep import SWEPT_POLICIES, check_overrides, fusion_keys, preset_values, sweep


def keys_epilog() -> str:
    """Every FusionConfig key, its default and meaning (the text of ``--help``)."""
    lines = [
        "FusionConfig keys for --set (default, then the swept presets' own value where it"
        f" differs; {', '.join(SWEPT_POLICIES)}):"
    ]
    for name, default, meaning in fusion_keys():
        presets = "".join(f", {p}: {v!r}" for p, v in preset_values(name).items())
        head = f"  {name} (default {default!r}{presets}): "
        lines += textwrap.wrap(
            head + meaning, width=96, subsequent_indent="      ", break_on_hyphens=False
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(
        prog="sweep_fusion.py",
        description=__doc__.splitlines()[0],
        epilog=keys_epilog()
        + "\n\n"
        + exit_codes("episodes failed twice or a worker died (the rest are stored)"),
        formatter_class=HelpFormatter,
    )
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override one FusionConfig field of every swept policy (repeatable; value read"
        " as YAML); the keys are listed below",
    )
    add_run_options(p, workers=2)
    add_progress_option(p, "episodes")
    args = p.parse_args(argv)
    opts = run_options(p, args, not args.no_progress, argv)
    try:
        overrides = parse_key_values(args.set, "--set")
    except ValueError as err:
        p.error(str(err))
    try:
        check_overrides(overrides)  # a bad key fails here, before any worker starts
    except ValueError as err:
        print(f"sweep_fusion.py: error: {' '.join(str(err).split())}", file=sys.stderr)
        return 2
    try:
        doc = sweep(overrides, opts)
    except RUN_ERRORS as err:
        return run_failure(p.prog, err, opts.store)
    print(json.dumps(doc, indent=1))
    return 0
