"""iacodwa_bench.summary: the statistics and the table writers."""

from __future__ import annotations

import json
import math

import numpy as np

from iacodwa_bench.summary import fmt_cell, markdown_table, stats, to_json, write_table


def test_stats_best_is_min_or_max():
    assert stats([3, 1, 2]) == {"best": 1.0, "worst": 3.0, "mean": 2.0}
    assert stats([3, 1, 2], larger_better=True)["best"] == 3.0
    assert stats([]) == {"best": None, "worst": None, "mean": None}
    assert math.isnan(stats([], empty=math.nan)["mean"])
    assert stats([1.0, None, math.inf, 3.0], finite_only=True)["mean"] == 2.0


def test_tables_and_json(tmp_path):
    assert fmt_cell(None) == "-" and fmt_cell(math.nan) == "-" and fmt_cell(1.234) == "1.23"
    assert markdown_table(["a"], [[1]]) == "| a |\n|---|\n| 1 |"
    text = write_table(tmp_path, "t", "cmd", "cap", ["a", "b"], [[1, 2]], ["a"], [[None]])
    assert text.startswith("Command: `cmd`\n\ncap\n\n| a | b |")
    assert (tmp_path / "t.md").read_text() == text
    assert (tmp_path / "t.csv").read_text().splitlines() == ["a", '""'] or (
        tmp_path / "t.csv"
    ).read_text().splitlines()[0] == "a"
    doc = to_json({"x": np.float32(1.5), "y": [math.nan], "z": np.arange(2)})
    assert json.dumps(doc, allow_nan=False) == '{"x": 1.5, "y": [null], "z": [0, 1]}'
