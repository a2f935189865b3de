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


def test_colony_runs_and_scenario_checks_rebuild_from_the_store(tmp_path, monkeypatch):
    from iacodwa_bench.runner import RunOptions, run

    monkeypatch.setattr(bench, "COLONIES", ("aco", "iaco", "iaco-taut"))
    store = tmp_path / "p.sqlite"
    played = bench.bench_map("aco_classic_20x20", 2, False, RunOptions(store=store))
    assert [played["planners"][p]["found"] for p in ("aco", "iaco", "iaco-taut")] == [2, 2, 2]
    again = bench.bench_map("aco_classic_20x20", 2, False, RunOptions(store=store, from_store=True))
    assert again["planners"] == played["planners"]  # the stored times too: nothing replayed
    assert again["comparisons"] == played["comparisons"]
    cells = np.zeros((3, 4), dtype=bool)
    (tmp_path / "w.map").write_bytes(format_movingai(cells))
    (tmp_path / "w.scen").write_text("version 1\n0\tw.map\t4\t3\t0\t0\t3\t0\t3.00000000\n")
    kw = {"map": str(tmp_path / "w.map"), "scenarios": str(tmp_path / "w.scen"), "lines": 0}
    spec = bench.EpisodeSpec("astar+theta", 0, kw)
    first = run([spec], store=store, episode_fn=bench.scenario_row, kind=bench.MOVINGAI_KIND)
    assert first.played == 1 and first.episodes[0]["astar_exact"]
    second = run([spec], store=store, episode_fn=pytest.fail, kind=bench.MOVINGAI_KIND)
    assert second.played == 0 and second.episodes == first.episodes
