"""Speed figures of the project as JSON: `python scripts/benchmark.py [--suite NAME ...]`.

Each suite lives in scripts/bench_<name>.py and exposes ``run(quick: bool) -> dict``.
"""

from __future__ import annotations

import argparse
import importlib
import json
import platform
import sys
import time
from pathlib import Path

SUITES = ("env", "planners", "dwa", "fusion")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--suite", action="append", choices=SUITES, help="run only these suites")
    parser.add_argument("--quick", action="store_true", help="fewer repetitions (smoke test)")
    parser.add_argument("--out", type=Path, help="also write the JSON to this file")
    args = parser.parse_args(argv)
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    report: dict = {
        "machine": {"python": platform.python_version(), "processor": platform.machine()},
        "started": time.strftime("%Y-%m-%dT%H:%M:%S"),
    }
    for name in args.suite or SUITES:
        try:
            module = importlib.import_module(f"bench_{name}")
        except ModuleNotFoundError as err:
            report[name] = {"skipped": f"bench_{name}.py not available: {err}"}
            continue
        run = module.run
        report[name] = run(quick=args.quick) if "quick" in run.__code__.co_varnames else run()
    text = json.dumps(report, indent=2)
    print(text)
    if args.out:
        args.out.write_text(text + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
