"""The map hypothesis test (:mod:`iacodwa_bench.reproduce.map_hypothesis`, its report and
``scripts/map_hypothesis.py``): the orientations, the scoring on hand-made records, the
command on a tiny run."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from iacodwa_bench.commands.map_hypothesis import main
from iacodwa_bench.reproduce.map_hypothesis import (
    ACO_READINGS,
    COLONY_RUNS,
    ORIENTATIONS,
    TABLE1_FIGURES,
    TABLE3_FIGURES,
    Job,
    candidate_grid,
    candidate_maps,
    evaluate_job,
    fits,
    orient,
    score_candidates,
    score_task,
    task_points,
    twin,
    violations,
)
from iacodwa_bench.reproduce.map_hypothesis_report import BEGIN, END, discussion
from iacodwa_gym.maps import load_map

PROBE = np.arange(6).reshape(3, 2)  # asymmetric: every orientation gives a different array


def test_the_eight_orientations_are_distinct_bijections() -> None:
    seen = set()
    for name in ORIENTATIONS:
        out = orient(PROBE, name)
        assert out.shape in ((3, 2), (2, 3)), name
        assert sorted(out.ravel().tolist()) == list(range(6)), name  # a permutation of cells
        seen.add((out.shape, tuple(out.ravel().tolist())))
    assert len(seen) == 8
    assert (orient(PROBE, "flipud") == PROBE[::-1]).all()
    assert (orient(PROBE, "transpose") == PROBE.T).all()
    assert orient(PROBE, "anti-transpose")[0, 0] == PROBE[-1, -1]


def test_twin_is_flipud_composed_and_mirrors_the_points() -> None:
    for name in ORIENTATIONS:
        assert (np.flipud(orient(PROBE, name)) == orient(PROBE, twin(name))).all(), name
        assert twin(twin(name)) == name
    assert twin("identity") == "flipud"
    assert task_points("table1", "mirrored") == ((0.5, 0.5), (19.5, 19.5))
    assert task_points("table3", "printed") == ((1.5, 0.5), (18.5, 18.5))
    with pytest.raises(ValueError, match="convention"):
        task_points("table1", "upside")


def test_candidate_grid_keeps_the_name_and_the_maps_are_listed() -> None:
    g = candidate_grid("aco_classic_20x20", "flipud")
    assert g.name == "aco_classic_20x20/flipud" and g.resolution == 1.0
    assert (g.cells == load_map("aco_classic_20x20").cells[::-1]).all()
    roles = {m["map"]: m for m in candidate_maps()}
    assert {"aco_classic_20x20", "iqaco_map_base_20", "winsleo_improved_ant_20x20"} <= set(roles)
    assert roles["paper_env2_20x20"]["role"] == "control"
    assert roles["aco_classic_20x20"]["role"] == "literature"
    assert "paper_50x50" not in roles  # not 20 x 20


def test_a_blocked_goal_is_recorded_not_planned() -> None:
    # fliplr puts an obstacle on the printed Table 3 goal (18.5, 18.5) of aco_classic_20x20.
    rec = evaluate_job(Job("aco_classic_20x20", "fliplr", True, "table3", "printed", 1))
    assert rec["status"] == "goal blocked" and rec["planners"] == {}
    assert violations({"table3": rec}, tasks=("table3",)) == ["table3 query: goal blocked"]


def _planner(best: float, turns: int, at_best: int | None = None) -> dict:
    return {
        "runs": 20,
        "found": 20,
        "best": best,
        "best_hits": 1,
        "turns_best": turns,
        "turns_at_best": turns if at_best is None else at_best,
        "lengths": [best, 29.799],
    }


def _record(task: str, astar: float, visibility: float, **colony: dict) -> dict:
    planners = {"astar": _planner(astar, 4), "visibility": _planner(visibility, 3)}
    planners["theta"] = _planner(visibility + 0.1, 3)
    for label in COLONY_RUNS[task]:
        planners[label] = colony.get(label.replace("-", "_"), _planner(40.0, 20))
    return {
        "map": "toy",
        "orientation": "identity",
        "corner_cutting": True,
        "task": task,
        "convention": "printed",
        "start": [0.5, 19.5],
        "goal": [19.5, 0.5],
        "status": "ok",
        "planners": planners,
    }


def test_scoring_a_hand_made_case() -> None:
    t1 = _record(
        "table1",
        28.6274,
        27.4115,
        iaco_exp2=_planner(30.3848, 4, at_best=5),  # length, and turns of the shortest run
        iaco=_planner(28.6595, 3),
        aco_goal_tau8=_planner(32.0416, 9),  # only this ACO reading matches the length
    )
    sc = score_task(t1, TABLE1_FIGURES)
    assert sc["matched"] == [
        "Experiment 2 length",
        "Experiment 2 turns",
        "ACO length",
        "IACO length",
        "IACO turns",
    ]
    assert sc["aco"] == "aco-goal-tau8" and list(ACO_READINGS)[1] == "aco-goal-tau8"
    assert 29.799 in sc["seen"] and 30.3848 in sc["seen"]
    t3 = _record("table3", 28.5563, 25.4)
    assert score_task(t3, TABLE3_FIGURES)["matched"] == ["[33] length"]
    assert violations({"table1": t1, "table3": t3}) == []
    # A grid optimum above a reported grid length (29.799), an any-angle optimum above
    # IACO-DWA's trajectory (27.546): both are violations.
    bad1, bad3 = _record("table1", 30.0, 27.4115), _record("table3", 28.5563, 27.6)
    assert violations({"table1": bad1, "table3": bad3}) == ["T1 grid", "T3 any-angle"]
    cands = score_candidates(
        [
            {**t1, "corner_cutting": cc, "convention": conv}
            for cc in (False, True)
            for conv in ("printed", "mirrored")
        ]
        + [
            {**t3, "corner_cutting": cc, "convention": conv}
            for cc in (False, True)
            for conv in ("printed", "mirrored")
        ]
    )
    assert len(cands) == 16 and all(c["score"] == 6 for c in cands)
    assert not any(fits(c) for c in cands)  # 5 of 10 Table 1 figures: not most of them
    text = discussion(cands, [{"map": "toy", "role": "literature", "copy_of": ""}], 20)
    assert "No candidate fits" in text and "score 6/13" in text


def test_the_command_writes_the_tables(tmp_path, capsys) -> None:
    rc = main(
        ["--seeds", "1", "--maps", "paper_env2_20x20", "--out", str(tmp_path), "--no-progress"]
    )
    assert rc == 0
    assert "128 candidates" in capsys.readouterr().out
    md = (tmp_path / "tables" / "map_hypothesis.md").read_text()
    assert md.startswith("Command: `python scripts/map_hypothesis.py --seeds 1")
    rows = list(csv.DictReader((tmp_path / "tables" / "map_hypothesis.csv").open()))
    assert len(rows) == 128 and rows[0]["rank"] == "1"
    assert {r["map"] for r in rows} == {"paper_env2_20x20"}
    keys = [(r["violations"] != "", -int(r["score"]), -int(r["seen"])) for r in rows]
    assert keys == sorted(keys)  # no violation first, then by score, then by lengths seen
    doc = (tmp_path / "MAP_HYPOTHESIS.md").read_text()
    assert BEGIN.split(" (")[0] in doc and END in doc and "What the numbers say" in doc
    saved = json.loads((tmp_path / "tables" / "map_hypothesis_records.json").read_text())
    assert saved["seeds"] == 1 and len(saved["records"]) == 64
    # Rescoring the saved records reproduces the table; text outside the block is kept.
    (tmp_path / "MAP_HYPOTHESIS.md").write_text("# Head\n\nprose\n\n" + doc[doc.index(BEGIN) :])
    assert main(["--rescore", "--maps", "paper_env2_20x20", "--out", str(tmp_path)]) == 0
    assert (tmp_path / "tables" / "map_hypothesis.md").read_text() == md
    assert (tmp_path / "MAP_HYPOTHESIS.md").read_text().startswith("# Head\n\nprose\n\n")


def test_an_unknown_map_is_refused(tmp_path, capsys) -> None:
    assert main(["--maps", "paper_50x50", "--out", str(tmp_path)]) == 2
    assert "not a shipped 20x20 map: paper_50x50" in capsys.readouterr().err
