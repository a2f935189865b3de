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
    assert f"| 64 | unwrapped | {env['steps_per_s']:.0f} |" in text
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
