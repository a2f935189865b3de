"""docs/BENCHMARKS.md's speed tables: short, one row per figure, rendered from the JSON."""

from __future__ import annotations

import json
from pathlib import Path

from iacodwa_bench.speed_report import speed_markdown

ROOT = Path(__file__).resolve().parents[1]


def _report() -> dict:
    return json.loads((ROOT / "docs" / "tables" / "benchmark.json").read_text())


def test_speed_tables_are_short_and_name_their_targets() -> None:
    report = _report()
    text = speed_markdown(report, "test cpu")
    assert "(test cpu)" in text
    # no flattened JSON paths, no duplicated rows
    assert "maps[" not in text and "/steps_per_s" not in text
    rows = [line for line in text.splitlines() if line.startswith("| ")]
    assert len(rows) == len(set(rows))
    # one env row per beam count and wrapping, with its target and verdict
    env = report["env"]["beams_64_unwrapped"]
    assert f"| beams 64 unwrapped | {env['steps_per_s']:.0f} |" in text
    # one timing row per planner, one column per map and corner model
    planners = {n for case in report["planners"]["maps"] for n in case["planners"]}
    timing = [r for r in rows if r.split("|")[1].strip().strip("`") in planners]
    assert len(timing) == len(planners)
    assert "(PASS <= 0.05 s)" in text or "(FAIL <= 0.05 s)" in text
    # a target that differs per map is written in each cell
    assert "per column" in text


def test_a_skipped_suite_is_said_so() -> None:
    report = {"machine": {}, "started": "now", "env": {"skipped": "no pymunk"}}
    assert "**env**: skipped (no pymunk)." in speed_markdown(report)


def test_a_failed_target_reads_fail() -> None:
    report = _report()
    report["dwa"]["cases"]["paper/map"]["meets_target"] = False
    assert "| FAIL |" in speed_markdown(report)


def test_rates_times_and_targets_of_a_small_report() -> None:
    report = {
        "machine": {"python": "3.11", "processor": "x86_64"},
        "started": "now",
        "env": {
            "unit": "steps/s",
            "case": {"steps_per_s": 1234.5, "target": 1000, "meets_target": True, "note": "x"},
        },
        "planners": {
            "maps": [
                {"map": "m1", "planners": {"aco": {"time_s": {"median": 0.01, "best": 0.009}}}}
            ],
            "targets_summary": ["m1 aco time PASS"],
        },
        "fusion": {"skipped": "bench_fusion.py not available"},
    }
    text = speed_markdown(report)
    assert "| case | 1234 |" in text or "| case | 1235 |" in text
    assert "| 1000 | PASS |" in text
    assert "| `aco` | 0.01 |" in text
    assert "0.009" not in text  # only the median of a time
    assert "- m1 aco time PASS" in text
    assert "**fusion**: skipped (bench_fusion.py not available)." in text
