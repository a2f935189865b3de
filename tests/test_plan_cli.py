"""End-to-end runs of scripts/plan.py."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from iacodwa_bench.commands import plan

ROOT = Path(__file__).resolve().parents[1]
SHARED = ROOT.parent / "shared"
MAPF = SHARED / "benchmarks" / "movingai" / "mapf"




@pytest.fixture()
def map_file(tmp_path: Path) -> Path:
    cells = np.zeros((8, 10), dtype=int)
    cells[2:6, 4] = 1
    cells[5, 6:9] = 1
    path = tmp_path / "small.txt"
    path.write_text("\n".join("".join(str(v) for v in row) for row in cells) + "\n")
    return path


def test_runs_table_json_and_plot(map_file, tmp_path, capsys):
    out_json = tmp_path / "r.json"
    out_png = tmp_path / "r.png"
    rc = plan.main(
        [
            "--planner",
            "iaco",
            "--map",
            str(map_file),
            "--start",
            "0.5,0.5",
            "--goal",
            "9.5,7.5",
            "--runs",
            "3",
            "--seed",
            "4",
            "--json",
            str(out_json),
            "--plot",
            str(out_png),
            "--param",
            "iterations=10",
            "--param",
            "ants=8",
        ]
    )
    assert rc == 0
    text = capsys.readouterr().out
    assert "path length/m" in text and "number of turns" in text and "iterations to best" in text
    assert "corner cutting off" in text
    report = json.loads(out_json.read_text())
    assert set(report) >= {"planner", "map", "start", "goal", "params", "runs", "summary"}
    assert report["planner"] == "iaco" and report["start"] == [0.5, 0.5]
    assert report["params"]["iterations"] == 10 and report["params"]["corner_cutting"] is False
    assert [r["seed"] for r in report["runs"]] == [4, 5, 6]
    for r in report["runs"]:
        assert set(r) >= {
            "seed",
            "status",
            "length",
            "turns",
            "iterations_to_best",
            "time_s",
            "path",
            "history",
        }
        assert r["status"] == "found" and len(r["history"]) == 10
        assert r["path"][0] == [0.5, 0.5] and r["path"][-1] == [9.5, 7.5]
    lengths = [r["length"] for r in report["runs"]]
    s = report["summary"]["length"]
    assert s["best"] == min(lengths) and s["worst"] == max(lengths)
    assert s["mean"] == pytest.approx(np.mean(lengths))
    assert out_png.stat().st_size > 10_000


def test_corner_cutting_flag_and_deterministic_planner(map_file, tmp_path, capsys):
    out_json = tmp_path / "a.json"
    rc = plan.main(
        [
            "--planner",
            "astar",
            "--map",
            str(map_file),
            "--start",
            "0.5,0.5",
            "--goal",
            "9.5,7.5",
            "--corner-cutting",
            "--runs",
            "2",
            "--json",
            str(out_json),
        ]
    )
    assert rc == 0
    assert "corner cutting on" in capsys.readouterr().out
    report = json.loads(out_json.read_text())
    assert report["params"]["corner_cutting"] is True
    a, b = report["runs"]
    assert a["path"] == b["path"] and a["history"] == []


@pytest.mark.parametrize(
    "argv,msg",
    [
        (["--planner", "nope", "--map", "x.txt"], "invalid choice"),
        (
            [
                "--planner",
                "astar",
                "--map",
                "/does/not/exist.txt",
                "--start",
                "1,1",
                "--goal",
                "2,2",
            ],
            "no such map",
        ),
        (["--planner", "astar", "--map", "MAP", "--start", "1;1", "--goal", "2,2"], "X,Y"),
        (["--planner", "astar", "--map", "MAP", "--start", "1,1,1", "--goal", "2,2"], "X,Y"),
        (["--planner", "astar", "--map", "MAP"], "start/goal"),
        (
            [
                "--planner",
                "aco",
                "--map",
                "MAP",
                "--start",
                "0.5,0.5",
                "--goal",
                "9.5,7.5",
                "--param",
                "betta=2",
            ],
            "unknown parameter",
        ),
        (
            [
                "--planner",
                "aco",
                "--map",
                "MAP",
                "--start",
                "0.5,0.5",
                "--goal",
                "9.5,7.5",
                "--runs",
                "0",
            ],
            "positive integer",
        ),
        (["--planner", "astar", "--map", "MAP", "--start", "4.5,4.5", "--goal", "9.5,7.5"], None),
    ],
)
def test_bad_input_exits_nonzero(map_file, argv, msg, capsys):
    argv = [str(map_file) if a == "MAP" else a for a in argv]
    try:
        rc = plan.main(argv)
    except SystemExit as exc:  # argparse errors
        rc = exc.code
    assert rc != 0
    err = capsys.readouterr()
    if msg is not None:
        assert msg in err.err
    else:  # a start in a blocked cell: a failed run, reported on stdout
        assert "invalid query" in err.out


@pytest.mark.skipif(not MAPF.is_dir(), reason="shared/benchmarks not present")
def test_scenario_file(tmp_path, capsys):
    out_json = tmp_path / "s.json"
    rc = plan.main(
        [
            "--planner",
            "astar",
            "--scen",
            str(MAPF / "room-32-32-4-random-1.scen"),
            "--limit",
            "6",
            "--json",
            str(out_json),
        ]
    )
    assert rc == 0
    report = json.loads(out_json.read_text())
    assert len(report["lines"]) == 6
    assert all(line["ratio"] == pytest.approx(1.0, abs=1e-7) for line in report["lines"])
    assert report["summary"]["optimal_within_1e-6"] == 6
    assert "ratio" in capsys.readouterr().out
    rc = plan.main(
        [
            "--planner",
            "theta",
            "--scen",
            str(MAPF / "room-32-32-4-random-1.scen"),
            "--limit",
            "6",
            "--json",
            str(out_json),
        ]
    )
    assert rc == 0
    report = json.loads(out_json.read_text())
    assert all(line["ratio"] <= 1.0 + 1e-9 for line in report["lines"])


def test_scenario_file_errors(tmp_path, map_file, capsys):
    bad = tmp_path / "bad.scen"
    bad.write_text("version 1\n0\tsmall.txt\t10\t8\t0\t0\t9\n")
    assert plan.main(["--planner", "astar", "--scen", str(bad), "--map", str(map_file)]) == 2
    assert "expected 9 fields" in capsys.readouterr().err
    wrong = tmp_path / "wrong.scen"
    wrong.write_text("version 1\n0\tsmall.txt\t32\t32\t0\t0\t9\t7\t10.0\n")
    assert plan.main(["--planner", "astar", "--scen", str(wrong), "--map", str(map_file)]) == 2
    assert "32x32" in capsys.readouterr().err
