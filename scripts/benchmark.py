"""Speed figures of the project as JSON: `python scripts/benchmark.py [--suite NAME ...]`.

Each suite lives in scripts/bench_<name>.py and exposes ``run(quick: bool) -> dict``.
"""

from iacodwa_bench.commands.benchmark import main

if __name__ == "__main__":
    raise SystemExit(main())
