"""scripts/reproduce_paper.py and iacodwa_bench.reproduce: the quick run end to end, the BARN
and Moving AI readers against the third-party data, and the helpers."""

from __future__ import annotations

import csv
import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest

from iacodwa_bench.commands import reproduce_paper
from iacodwa_bench.reproduce.barn_ros import barn_ros_quality
from iacodwa_bench.reproduce.numbers import PAPER_CLAIMS
from iacodwa_bench.reproduce.quality import (
    _octile_length,
    barn_quality,
    barn_score,
    movingai_quality,
)
from iacodwa_bench.reproduce.report import (
    ReproConfig,
    fill_doc_blocks,
    fill_docs_from_tables,
    reproduce,
)
from iacodwa_bench.reproduce.sec62 import DWA_VARIANTS, dwa_run, dwa_spec
from iacodwa_bench.reproduce.table1 import TABLE1_ROWS
from iacodwa_bench.reproduce.tables34 import FUSION_ROWS
from iacodwa_bench.summary import markdown_table, stats
from iacodwa_gym.maps.io import BARN_GOAL, BARN_ROS_GOAL, BARN_START, barn_ros_world, barn_world
from iacodwa_gym.metrics import path_length

ROOT = Path(__file__).resolve().parents[1]
SHARED = ROOT.parent / "shared"
BARN = SHARED / "benchmarks" / "barn"


def _rows(path: Path) -> list[dict[str, str]]:
    with path.open() as f:
        return list(csv.DictReader(f))


def _num(text: str) -> float:
    return float(text) if text not in ("", "None") else math.nan


@pytest.fixture(scope="module")
def quick(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("repro")
    argv = ["--quick", "--out", str(out), "--quiet", "--store", str(out / "store.sqlite")]
    assert reproduce_paper.main(argv) == 0
    return out


def test_quick_tables_rebuild_from_the_store(quick: Path, tmp_path: Path) -> None:
    again = tmp_path / "again"
    argv = ["--quick", "--out", str(again), "--quiet", "--store", str(quick / "store.sqlite")]
    assert reproduce_paper.main([*argv, "--from-store"]) == 0
    made = sorted(p.name for p in (again / "tables").glob("*.csv"))
    assert {"dwa_sec6_2.csv", "dwa_sec6_2_runs.csv", "table3.csv", "table4.csv"} <= set(made)
    assert "table1.csv" not in made  # a timing part: not rebuilt from rows
    if (SHARED / "benchmarks" / "movingai").is_dir():
        assert "movingai.csv" in made
    for name in made:  # every stored part, the measured times included: the same rows
        assert (again / "tables" / name).read_text() == (quick / "tables" / name).read_text(), name


# --------------------------------------------------------------------- the quick run
def test_quick_run_writes_every_table_and_figure(quick: Path) -> None:
    for name in ("table1", "table1_paper", "dwa_sec6_2", "table3", "table4", "claims"):
        text = (quick / "tables" / f"{name}.md").read_text()
        assert "|---|" in text, name
    for name in ("table1", "dwa_sec6_2", "table3", "table4", "claims"):
        text = (quick / "tables" / f"{name}.md").read_text()
        assert text.startswith("Command: `python scripts/reproduce_paper.py --quick --out ")
        assert (quick / "tables" / f"{name}.csv").stat().st_size > 0
    for name in (
        "fig6_gradient_paths.png",
        "fig7_paths_convergence.png",
        "dwa_detour.png",
        "dwa_goal_near_obstacle.png",
        "fig10_aco_classic_20x20.png",
    ):
        data = (quick / "figures" / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000, name
    doc = json.loads((quick / "results.json").read_text())
    assert doc["config"]["quick"] is True
    # The speed part runs the benchmarks of scripts/benchmark.py --quick; a failing suite is
    # reported, not raised.
    if "skipped" in doc["speed"]:
        assert "benchmark.py" in doc["speed"]["skipped"]
    else:
        assert json.loads((quick / "tables" / "benchmark.json").read_text())["machine"]
        assert (
            "Command: `python scripts/benchmark.py --quick`"
            in (quick / "tables" / "speed.md").read_text()
        )
    assert set(doc["elapsed_s"]) >= {"table1", "dwa", "table3", "table4", "claims", "total"}


def test_quick_table1_values_are_sane(quick: Path) -> None:
    rows = {r["algorithm"]: r for r in _rows(quick / "tables" / "table1.csv")}
    assert list(rows) == [label for label, _ in TABLE1_ROWS]
    straight = math.hypot(19.0, 19.0)
    for label, r in rows.items():
        assert int(r["found"]) == int(r["runs"]) == 3, label
        best, worst, mean = (_num(r[f"length_m_{k}"]) for k in ("best", "worst", "mean"))
        assert straight - 1e-9 <= best <= mean <= worst, label
        assert _num(r["time_s_best"]) > 0
    # A* is optimal on the 8-connected grid; Theta* and the key-node IACO are any-angle.
    astar = _num(rows["A*"]["length_m_best"])
    assert _num(rows["A*"]["length_m_worst"]) == pytest.approx(astar)
    assert _num(rows["Theta*"]["length_m_best"]) <= astar + 1e-9
    for label in ("ACO", "Experiment 1", "Experiment 2", "Experiment 3"):
        assert _num(rows[label]["length_m_best"]) >= astar - 1e-9, label
    for label in ("ACO", "IACO"):
        it = _num(rows[label]["iterations_to_best_best"])
        assert 1 <= it <= 100


def test_quick_dwa_runs_are_consistent(quick: Path) -> None:
    runs = _rows(quick / "tables" / "dwa_sec6_2_runs.csv")
    # One nominal + one random-heading run per variant and task.
    assert len(runs) == 2 * len(DWA_VARIANTS) * 2
    for r in runs:
        reached = r["reached"] == "True"
        final = _num(r["final_distance_m"])
        if reached:
            # Within the 0.05 m tolerance, give or take the last step's travel (1 m/s x 0.1 s).
            assert final <= 0.05 + 0.1 + 1e-9
            assert _num(r["time_s"]) < 120.0
        else:
            assert final > 0.05 - 1e-9
        if r["collided"] != "True":
            assert _num(r["min_clearance_m"]) > 0 or not reached


def test_quick_fusion_tables_are_sane(quick: Path) -> None:
    labels = [label for label, *_ in FUSION_ROWS]
    for table, goal_xy, start_xy in (
        ("table3", (18.5, 18.5), (1.5, 0.5)),
        ("table4", (17.5, 11.5), (2.5, 0.5)),  # quick: paper_env2_20x20 stands in
    ):
        rows = {r["algorithm"]: r for r in _rows(quick / "tables" / f"{table}.csv")}
        assert list(rows) == labels
        straight = math.hypot(goal_xy[0] - start_xy[0], goal_xy[1] - start_xy[1])
        for label, r in rows.items():
            assert 0 <= int(r["reached"]) <= int(r["near_goal"]) <= int(r["runs"]) == 2
            if int(r["reached"]):
                assert _num(r["path_length_best"]) >= straight - 0.06, (table, label)
                assert _num(r["turns_best"]) >= 0
        # The global planners always find the (connected) task's path.
        assert int(rows["ACO"]["reached"]) == 2
        assert int(rows["IACO (global path)"]["reached"]) == 2
    runs = _rows(quick / "tables" / "table3_runs.csv")
    assert {r["seed"] for r in runs} == {"0", "1"}


def test_quick_claims_quote_the_article(quick: Path) -> None:
    rows = _rows(quick / "tables" / "claims.csv")
    assert len(rows) == 12  # 2 tables x 3 claims x (iacodwa, iacodwa-plus)
    assert {r["policy"] for r in rows} == {"iacodwa", "iacodwa-plus"}
    paper = {(r["table"], r["claim"]): _num(r["paper_pct"]) for r in rows}
    assert paper[("table3", "length_vs_aco_pct")] == 9.9
    assert paper[("table4", "length_vs_aco_pct")] == 14.1
    assert paper[("table3", "turns_vs_aco_pct")] == 60.0
    assert paper[("table4", "turns_vs_aco_pct")] == 54.8
    # The quoted numbers are consistent with the article's own Tables 3-4.
    for t in ("table3", "table4"):
        c = PAPER_CLAIMS[t]
        pct = 100 * (c["aco_length"] - c["iacodwa_length"]) / c["aco_length"]
        assert pct == pytest.approx(c["length_vs_aco_pct"], abs=0.05)
        pct = 100 * (c["aco_turns"] - c["iacodwa_turns"]) / c["aco_turns"]
        assert pct == pytest.approx(c["turns_vs_aco_pct"], abs=0.05)
    # Ours is recomputed from Table 3's rows, for the article's method and for ours.
    t3 = {r["algorithm"]: r for r in _rows(quick / "tables" / "table3.csv")}
    for policy, label in (("iacodwa", "IACO-DWA"), ("iacodwa-plus", "IACO-DWA-plus (ours)")):
        mine = next(
            r
            for r in rows
            if r["table"] == "table3"
            and r["claim"] == "length_vs_aco_pct"
            and r["policy"] == policy
        )
        aco, ours = _num(t3["ACO"]["path_length_best"]), _num(t3[label]["path_length_best"])
        if math.isfinite(ours):
            assert _num(mine["ours_best_pct"]) == pytest.approx(100 * (aco - ours) / aco)


@pytest.mark.skipif(not SHARED.is_dir(), reason="shared/ benchmarks not beside the repo")
def test_quick_quality_parts_use_the_shared_data(quick: Path) -> None:
    rows = {r["planner"]: r for r in _rows(quick / "tables" / "movingai.csv")}
    assert int(rows["astar"]["found"]) == int(rows["astar"]["lines"]) == 3
    # A* reproduces the Moving AI optimal lengths (octile, no corner cutting).
    assert _num(rows["astar"]["ratio_max"]) == pytest.approx(1.0, abs=1e-6)
    assert _num(rows["theta"]["ratio_max"]) <= 1.0 + 1e-6
    for r in _rows(quick / "tables" / "barn_worlds.csv"):
        score = _num(r["score"])
        assert 0.0 <= score <= 0.5
        assert (score > 0) == (r["success"] == "True")
        assert _num(r["score_2mps"]) <= score + 1e-12


# --------------------------------------------------------------------- helpers
def test_barn_score_follows_the_challenge_formula() -> None:
    assert barn_score(False, 10.0, 5.0) == 0.0
    assert barn_score(True, 1.0, 5.0) == pytest.approx(0.5)  # clipped to 2 t_opt
    assert barn_score(True, 20.0, 5.0) == pytest.approx(0.25)
    assert barn_score(True, 100.0, 5.0) == pytest.approx(0.125)  # clipped to 8 t_opt


@pytest.mark.skipif(not BARN.is_dir(), reason="shared/benchmarks/barn not beside the repo")
@pytest.mark.parametrize("world", [0, 6, 294])
def test_barn_world_matches_the_dataset(world: int) -> None:
    grid, ref = barn_world(BARN, world)
    ref_len = path_length(ref)
    cells = np.load(BARN / "grid_files" / f"grid_{world}.npy").astype(bool)
    r, c = np.meshgrid(np.arange(30), np.arange(30), indexing="ij")
    centres = np.stack([0.15 * r.ravel() - 4.425, 0.15 * c.ravel() + 5.175], axis=1)
    blocked = np.array([grid.is_blocked(p) for p in centres])
    assert np.array_equal(blocked, cells.ravel())
    assert not grid.is_blocked(BARN_START[:2]) and not grid.is_blocked(BARN_GOAL)
    grid.check_query(BARN_START[:2], BARN_GOAL)
    # The reference length agrees with the derived table of the shared data.
    derived = {int(row["world_id"]): row for row in _rows(BARN / "barn_paths_derived.csv")}
    legs = np.hypot(*(ref[1] - ref[0])) + np.hypot(*(ref[-1] - ref[-2]))
    cells_len = float(derived[world]["ref_path_len_cells"])
    assert ref_len - legs == pytest.approx(0.15 * cells_len, rel=1e-6)


@pytest.mark.skipif(not BARN.is_dir(), reason="shared/benchmarks/barn not beside the repo")
@pytest.mark.parametrize("world", [0, 30, 294])
def test_barn_ros_world_is_the_dataset_grid_in_the_pgm_frame(world: int) -> None:
    grid, ref = barn_ros_world(BARN, world)
    cells = np.load(BARN / "grid_files" / f"grid_{world}.npy").astype(bool)
    r, c = np.meshgrid(np.arange(30), np.arange(30), indexing="ij")
    # The pgm frame: column c centred at y = 0.15 c + 5.025 (0.15 m below the world files).
    centres = np.stack([0.15 * r.ravel() - 4.425, 0.15 * c.ravel() + 5.025], axis=1)
    blocked = np.array([grid.is_blocked(p) for p in centres])
    assert np.array_equal(blocked, cells.ravel())
    assert grid.cells.shape == (66, 30) and grid.resolution == pytest.approx(0.15)
    # The goal lies past the obstacle field (column 29 ends at y = 9.45), on the map.
    assert BARN_ROS_GOAL[1] > 0.15 * 29 + 5.025 + 0.075
    grid.check_query(BARN_START[:2], BARN_ROS_GOAL)
    assert grid.meta.start == BARN_START[:2] and grid.meta.goal == BARN_ROS_GOAL
    assert not any(grid.is_blocked(p) for p in ref)
    assert np.array_equal(ref[0], BARN_START[:2]) and np.array_equal(ref[-1], BARN_ROS_GOAL)


def test_quality_parts_skip_cleanly_without_shared(tmp_path: Path) -> None:
    cfg = ReproConfig(out=tmp_path, shared=tmp_path / "absent", quick=True, progress=False)
    for fn in (movingai_quality, barn_quality, barn_ros_quality):
        res = fn(cfg)
        assert "not found" in res["skipped"] and "--shared" in res["skipped"]
    assert not (tmp_path / "tables").exists()


def test_dwa_run_is_deterministic() -> None:
    spec = dwa_spec("detour", DWA_VARIANTS[1][0], 3, 0.7)
    a, b = dwa_run(spec), dwa_run(spec)
    assert a["reached"] == b["reached"]
    assert np.array_equal(a["poses"], b["poses"])
    assert a["heading"] == 0.7 and a["key_nodes"] is None


def test_fill_doc_blocks_replaces_only_named_blocks(tmp_path: Path) -> None:
    doc = tmp_path / "DOC.md"
    doc.write_text(
        "intro\n<!-- repro:a -->\nold a\n<!-- /repro:a -->\nmiddle\n"
        "<!-- repro:b -->\nold b\n<!-- /repro:b -->\nend\n"
    )
    assert fill_doc_blocks(doc, {"a": "new a\n", "c": "unused"}) == ["a"]
    assert doc.read_text() == (
        "intro\n<!-- repro:a -->\nnew a\n<!-- /repro:a -->\nmiddle\n"
        "<!-- repro:b -->\nold b\n<!-- /repro:b -->\nend\n"
    )


def test_fill_docs_from_tables_uses_the_written_tables(quick: Path, tmp_path: Path) -> None:
    (tmp_path / "tables").mkdir()
    for name in ("table1", "dwa_sec6_2"):
        text = (quick / "tables" / f"{name}.md").read_text()
        (tmp_path / "tables" / f"{name}.md").write_text(text)
    doc = tmp_path / "REPRODUCTION.md"
    doc.write_text(
        "<!-- repro:table1 -->\n<!-- /repro:table1 -->\n"
        "<!-- repro:dwa -->\nx\n<!-- /repro:dwa -->\n"
    )
    assert fill_docs_from_tables(tmp_path) == {"REPRODUCTION.md": ["table1", "dwa"]}
    text = doc.read_text()
    assert "Table 1 (gradient experiment)" in text and "Section 6.2" in text
    assert reproduce_paper.main(["--fill-docs", "--out", str(tmp_path)]) == 0


def test_octile_length_only_for_8_connected_paths() -> None:
    assert _octile_length(np.array([[0, 0], [1, 1], [1, 2]])) == pytest.approx(math.sqrt(2) + 1)
    assert _octile_length(np.array([[0, 0], [3, 1]])) is None  # Theta*'s sparse vertices
    assert _octile_length(np.array([[0, 0], [0, 0]])) is None


def test_results_json_keeps_parts_not_rerun(tmp_path: Path) -> None:
    cfg = ReproConfig(out=tmp_path, quick=True, runs=1, parts=("table1",), progress=False)
    reproduce(cfg)
    reproduce(dataclasses.replace(cfg, parts=("movingai",), command="second"))
    doc = json.loads((tmp_path / "results.json").read_text())
    assert doc["table1"]["meta"]["command"] == "python scripts/reproduce_paper.py"
    assert doc["movingai"]["meta"]["command"] == "second"
    assert set(doc["elapsed_s"]) >= {"table1", "movingai"}
    assert doc["table1"]["rows"]["A*"]["found"] == 1
    assert isinstance(doc["table1"]["meta"]["modified_files"], list)


def test_small_helpers() -> None:
    assert markdown_table(["x", "y"], [[1, "a"]]) == "| x | y |\n|---|---|\n| 1 | a |"
    assert stats([3.0, 1.0, float("nan"), 2.0], finite_only=True) == {
        "best": 1.0,
        "worst": 3.0,
        "mean": 2.0,
    }
    assert stats([3.0, 1.0], larger_better=True)["best"] == 3.0
    assert stats([]) == {"best": None, "worst": None, "mean": None}


@pytest.mark.parametrize(
    ("kwargs", "word"),
    [({"runs": 0}, "runs"), ({"workers": 0}, "workers"), ({"parts": ("tabel1",)}, "tabel1")],
)
def test_config_rejects_bad_values(kwargs: dict, word: str) -> None:
    with pytest.raises(ValueError, match=word):
        ReproConfig(**kwargs)


@pytest.mark.parametrize(
    "argv", [["--runs", "0"], ["--workers", "x"], ["--part", "nope"], ["--seed", "-1"]]
)
def test_cli_rejects_bad_arguments(argv: list[str], capsys: pytest.CaptureFixture) -> None:
    with pytest.raises(SystemExit) as err:
        reproduce_paper.main(argv)
    assert err.value.code == 2
    assert "error" in capsys.readouterr().err
