"""Test whether the shipped 20x20 literature maps are the article's map (Tables 1 and 3).

Every shipped 20x20 map, in its 8 orientations, with and without corner cutting, with the
article's start/goal points as printed and mirrored in y (per table), is scored against the
article's figures (:mod:`iacodwa_bench.reproduce.map_hypothesis`). Writes
``OUT/tables/map_hypothesis.{md,csv}`` and the generated block of ``OUT/MAP_HYPOTHESIS.md``.

Examples::

    python scripts/map_hypothesis.py                          # 20 seeds, into docs/
    python scripts/map_hypothesis.py --workers 2
    python scripts/map_hypothesis.py --seeds 1 --maps aco_classic_20x20 --out /tmp/mh
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from iacodwa_bench.cli import exit_codes, positive_int
from iacodwa_bench.progress import add_progress_option
from iacodwa_bench.reproduce.map_hypothesis import (
    candidate_maps,
    fits,
    jobs_for,
    run_jobs,
    score_candidates,
)
from iacodwa_bench.reproduce.map_hypothesis_report import write_outputs


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="map_hypothesis.py",
        description=__doc__.splitlines()[0],
        allow_abbrev=False,
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog=exit_codes("(not used: a finished run exits 0)"),
    )
    p.add_argument(
        "--seeds",
        type=positive_int,
        default=20,
        help="seeded runs per colony planner and task (seeds 0..N-1; default 20)",
    )
    p.add_argument(
        "--out",
        type=Path,
        default=Path("docs"),
        help="folder of MAP_HYPOTHESIS.md and tables/ (default docs/)",
    )
    p.add_argument(
        "--workers", type=positive_int, default=1, help="processes (default 1: in-process)"
    )
    p.add_argument(
        "--maps",
        nargs="+",
        metavar="NAME",
        help="only these shipped 20x20 maps (default: all of them)",
    )
    p.add_argument(
        "--rescore",
        action="store_true",
        help="score OUT/tables/map_hypothesis_records.json of an earlier run again (no planning)",
    )
    add_progress_option(p, "jobs (map, orientation, corner model, task, convention)")
    return p


def main(argv: list[str] | None = None) -> int:
    """Command line entry point; returns the exit status."""
    argv = sys.argv[1:] if argv is None else list(argv)
    args = build_parser().parse_args(argv)
    maps = candidate_maps()
    known = [m["map"] for m in maps]
    if args.maps:
        unknown = sorted(set(args.maps) - set(known))
        if unknown:
            print(
                f"error: not a shipped 20x20 map: {', '.join(unknown)}; choose from"
                f" {', '.join(known)}",
                file=sys.stderr,
            )
            return 2
        maps = [m for m in maps if m["map"] in args.maps]
    names = [m["map"] for m in maps if not m["copy_of"]]
    records_file = args.out / "tables" / "map_hypothesis_records.json"
    if args.rescore:
        saved = json.loads(records_file.read_text())
        records, wall, command = saved["records"], saved["wall_s"], saved["command"]
        seeds = saved["seeds"]
        records = [r for r in records if r["map"] in names]
    else:
        t0 = time.perf_counter()
        records = run_jobs(jobs_for(names, args.seeds), args.workers, not args.no_progress)
        wall = time.perf_counter() - t0
        command = " ".join(["python scripts/map_hypothesis.py", *argv])
        seeds = args.seeds
        records_file.parent.mkdir(parents=True, exist_ok=True)
        records_file.write_text(
            json.dumps({"command": command, "seeds": seeds, "wall_s": wall, "records": records})
            + "\n"
        )
    cands = score_candidates(records)
    paths = write_outputs(args.out, cands, maps, seeds, command, wall)
    paths["records"] = records_file
    for path in paths.values():
        print(path)
    fitting = [c for c in cands if fits(c)]
    print(f"{len(cands)} candidates, {len(fitting)} fit; wall time {wall:.0f} s")
    return 0
