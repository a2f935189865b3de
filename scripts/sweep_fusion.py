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

from iacodwa_bench.commands.sweep_fusion import main

if __name__ == "__main__":
    raise SystemExit(main())
