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


@pytest.mark.skipif(not MAPF.is_dir(), reason="shared/benchmarks not present")
def test_scenario_line_is_planned_plotted_and_any_angle_is_no_failure(tmp_path, capsys):
    from iacodwa_gym.maps.io import read_scen

    scen = MAPF / "room-32-32-4-random-1.scen"
    line = 7
    sc = read_scen(scen)[line - 1]
    png, out_json = tmp_path / "l.png", tmp_path / "l.json"
    argv = ["--planner", "theta", "--scen", str(scen), "--line", str(line)]
    rc = plan.main([*argv, "--plot", str(png), "--json", str(out_json), "--no-progress"])
    assert rc == 0
    text = capsys.readouterr().out
    report = json.loads(out_json.read_text())
    grid_start, grid_goal = report["start"], report["goal"]
    # Moving AI (x = column, y = row from the top) -> metres (y up), cell centres
    assert grid_start == [sc.start_xy[0] + 0.5, sc.height - sc.start_xy[1] - 0.5]
    assert grid_goal == [sc.goal_xy[0] + 0.5, sc.height - sc.goal_xy[1] - 0.5]
    assert report["line"] == line and report["ratio"] < 1.0
    assert "any-angle: shorter than the 8-connected optimum is expected" in text
    assert "fail" not in text.lower()
    assert png.read_bytes()[:4] == b"\x89PNG"
    with pytest.raises(SystemExit):
        plan.main(["--planner", "astar", "--map", "aco_classic_20x20", "--line", "2"])
    assert plan.main([*argv[:4], "--line", "999999", "--no-progress"]) == 2
    assert "lines" in capsys.readouterr().err


@pytest.mark.skipif(not MAPF.is_dir(), reason="shared/benchmarks not present")
def test_scenario_file_counts_any_angle_lines_apart(tmp_path, capsys):
    scen = MAPF / "room-32-32-4-random-1.scen"
    out_json = tmp_path / "s.json"
    argv = ["--planner", "theta", "--scen", str(scen), "--limit", "10", "--json", str(out_json)]
    assert plan.main(argv) == 0
    out, err = capsys.readouterr()
    s = json.loads(out_json.read_text())["summary"]
    assert s["shorter_than_optimal"] >= 1 and s["found"] == s["lines"]
    assert "expected" in out and "scenario lines: 10/10" in err


# ------------------------------------------------ exit codes, outputs, times (#14)
def test_exit_codes_no_path_is_1_bad_input_is_2(tmp_path, capsys):
    cells = tmp_path / "split.txt"
    cells.write_text("0010\n0010\n0010\n")  # two halves: no path
    argv = ["--planner", "astar", "--map", str(cells), "--no-progress"]
    assert plan.main([*argv, "--start", "0.5,0.5", "--goal", "3.5,0.5"]) == 1
    assert plan.main([*argv, "--start", "2.5,0.5", "--goal", "3.5,0.5"]) == 2  # blocked start
    assert "plan.py: error:" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        plan.main(["--help"])
    assert "exit status:" in capsys.readouterr().out


@pytest.mark.parametrize("option", ["--json", "--plot"])
def test_unwritable_output_is_a_one_line_error_before_planning(
    tmp_path, capsys, option, monkeypatch
):
    import iacodwa_bench.commands.plan as plan_mod

    monkeypatch.setattr(plan_mod, "run_trials", lambda *a, **k: pytest.fail("planned"))
    afile = tmp_path / "file"
    afile.write_text("x")
    argv = ["--planner", "astar", "--map", "aco_classic_20x20", option, str(afile / "x" / "o.png")]
    assert plan.main(argv) == 2
    err = capsys.readouterr().err
    assert option in err and len(err.strip().splitlines()) == 1 and "Traceback" not in err


def test_numba_compilation_is_warmed_up_and_reported_apart(tmp_path, monkeypatch):
    import iacodwa_bench.commands.plan as plan_mod

    order = []
    real_warm, real_trials = plan_mod.warm_up, plan_mod.run_trials
    monkeypatch.setattr(
        plan_mod, "warm_up", lambda *a, **k: order.append("warm") or real_warm(*a, **k)
    )
    monkeypatch.setattr(
        plan_mod, "run_trials", lambda *a, **k: order.append("runs") or real_trials(*a, **k)
    )
    out = tmp_path / "r.json"
    argv = ["--planner", "iaco", "--map", "aco_classic_20x20", "--param", "iterations=3"]
    assert plan.main([*argv, "--param", "ants=5", "--json", str(out), "--no-progress"]) == 0
    assert order == ["warm", "runs"]
    report = json.loads(out.read_text())
    assert report["compile_time_s"] >= 0 and "compile_time_s" not in report["runs"][0]


def test_negative_coordinates_as_typed(tmp_path):
    from iacodwa_gym.maps import OccupancyGrid, save_map

    grid = OccupancyGrid(np.zeros((4, 6), dtype=bool), 1.0, origin=(-4.0, 1.0))
    path = save_map(grid, tmp_path / "neg.npy")
    base = ["--planner", "astar", "--map", str(path), "--no-progress", "--json"]
    for i, start in enumerate((["--start", "-2.5,3.5"], ["--start", "-2.5", "3.5"])):
        out = tmp_path / f"n{i}.json"
        assert plan.main([*base, str(out), *start, "--goal", "1.5,1.5"]) == 0
        assert json.loads(out.read_text())["start"] == [-2.5, 3.5]


def test_scen_with_nan_optimal_length_is_a_clean_error(tmp_path, capsys):
    (tmp_path / "m.map").write_text("type octile\nheight 2\nwidth 2\nmap\n..\n..\n")
    scen = tmp_path / "m.scen"
    scen.write_text("version 1\n0\tm.map\t2\t2\t0\t0\t1\t1\tnan\n")
    assert plan.main(["--planner", "astar", "--scen", str(scen), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert "m.scen:2" in err and "finite" in err and "Traceback" not in err
