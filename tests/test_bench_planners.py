"""The planner benchmark's Moving AI scenario check (iacodwa_bench.bench_planners)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from iacodwa_bench import bench_planners as bench
from iacodwa_bench.commands import bench_planners as bench_cli
from iacodwa_gym.maps.formats import format_movingai


def test_scenario_check_reports_a_wrong_optimum_and_reads_every_line(tmp_path):
    cells = np.zeros((5, 7), dtype=bool)
    cells[1:4, 3] = True
    (tmp_path / "w.map").write_bytes(format_movingai(cells))
    s2 = math.sqrt(2.0)
    # Octile lengths around the wall: (0,2) -> (6,2) goes over the wall's top end or under
    # its bottom end: 2 diagonals up, 2 straight, 2 diagonals down = 4 sqrt(2) + 2.
    good = [(0, 0, 6, 0, 6.0), (0, 2, 6, 2, 4 * s2 + 2), (1, 1, 5, 3, 4 + 2 * s2)]
    lines = ["version 1"] + [
        f"0\tw.map\t7\t5\t{sx}\t{sy}\t{gx}\t{gy}\t{opt:.8f}" for sx, sy, gx, gy, opt in good
    ]
    (tmp_path / "good.scen").write_text("\n".join(lines) + "\n")
    r = bench.check_scenarios(tmp_path / "w.map", tmp_path / "good.scen", 0)
    assert r["lines"] == 3 and r["astar_exact"] and r["theta_longer_than_astar"] == 0
    (tmp_path / "bad.scen").write_text("\n".join(lines[:2]) + "\n" + lines[2][:-10] + "9.0\n")
    r = bench.check_scenarios(tmp_path / "w.map", tmp_path / "bad.scen", 0)
    assert not r["astar_exact"] and r["astar_max_abs_error"] > 0.1
    assert bench.check_scenarios(tmp_path / "w.map", tmp_path / "good.scen", 1)["lines"] == 1
    for bad in (["--movingai-lines", "-1"], ["--workers", "0"]):
        with pytest.raises(SystemExit) as exit_info:
            bench_cli.main(bad)
        assert exit_info.value.code == 2
