"""Fusion policies (global planner + DWA) in IndoorAGV-v0: speed and quality, as JSON.

``python scripts/bench_fusion.py [--quick]`` (or ``scripts/benchmark.py --suite fusion``):
wall time of full ``iacodwa`` episodes on ``paper_50x50`` (target <= 2 s) with a breakdown
(global planning, DWA steps, env steps), and the quality of ``iacodwa`` and ``acodwa`` on
``aco_classic_20x20`` and ``paper_50x50``.

``python scripts/bench_fusion.py --tables [--seeds 3] [--generated 10] [--json FILE]``: the
quality tables of docs/DWA.md ("Fusion"): success, collisions, executed length against two
exact references, and turns, for every policy on every shipped map (``--seeds`` episodes each,
random initial heading) and on ``--generated`` fresh maps of every generator family. The
references: "point", the exact any-angle shortest path of the robot's centre on the raw map
(planner ``visibility``), which no robot with a body can drive; "body", the exact shortest
path of a disc of the robot's radius (``visibility`` with ``radius``: every point keeps the
radius from obstacles), the shortest drive there is.

Every episode is one ``gym.make`` + ``reset(seed)``; the reference is planned on the map and
start / goal that ``reset`` returned. Lengths are metres, times seconds.
"""

from iacodwa_bench.commands.bench_fusion import main

if __name__ == "__main__":
    raise SystemExit(main())
