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

from iacodwa_bench.commands.bench_planners import main

if __name__ == "__main__":
    raise SystemExit(main())
