"""IndoorAGV-v0 speed: env.step per second with random actions on a 50 x 50 map.

``python scripts/bench_env.py [--quick]`` prints JSON; ``scripts/benchmark.py`` calls
:func:`run`. Figures are medians over several runs in one process; each run plays
``steps`` random actions (drawn beforehand from a seeded generator), resetting whenever an
episode ends, so reset and the final-step metrics are included ("unwrapped": the env class,
"gym_make": through gym.make's checker wrappers). Random actions hit a wall every ~100
steps; "no_resets" drives on through contacts (``on_collision="continue"``) for the cost of
a step alone. The targets apply to the default configuration ("unwrapped").
"""

from iacodwa_bench.commands.bench_env import main

if __name__ == "__main__":
    raise SystemExit(main())
