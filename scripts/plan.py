"""Run a global planner on a map and print the article's Table 1 statistics.

Examples::

    python scripts/plan.py --planner iaco --map aco_classic_20x20 --runs 20 --plot iaco.png
    python scripts/plan.py --planner aco --map maps/foo.txt --start 0.5,19.5 --goal 19.5,0.5
    python scripts/plan.py --planner astar --scen shared/benchmarks/movingai/mapf/\
room-32-32-4-random-1.scen --limit 50
"""

from iacodwa_bench.commands.plan import main

if __name__ == "__main__":
    raise SystemExit(main())
