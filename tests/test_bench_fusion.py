"""iacodwa_bench.bench_fusion (scores against both references) and iacodwa_bench.sweep (the
suite of scripts/sweep_fusion.py)."""

from __future__ import annotations

import json
import sqlite3

import numpy as np
import pytest

from iacodwa_bench import bench_fusion, sweep
from iacodwa_bench.commands import sweep_fusion
from iacodwa_gym.maps import OccupancyGrid


def test_bench_fusion_scores_against_both_references():
    cells = np.zeros((6, 9), dtype=bool)
    cells[1:5, 4] = True
    grid = OccupancyGrid(cells, 1.0)
    refs = bench_fusion.references(grid, (0.5, 3.0), (8.5, 3.0), 0.177)
    assert refs["reference"] == "visibility"
    assert refs["body_reference_length"] > refs["reference_length"] > 8.0
    episode = bench_fusion.with_ratios({"path_length": 9.0, "to_goal_m": 0.2}, refs)
    assert episode["length_ratio"] == pytest.approx(9.2 / refs["reference_length"])
    assert episode["body_length_ratio"] == pytest.approx(9.2 / refs["body_reference_length"])


def test_play_profiles_an_episode_and_scores_it():
    ep = bench_fusion.play("iacodwa", {"map": "aco_classic_20x20"}, 0, profile=True)
    assert ep["success"] and ep["reference"] == "visibility"
    assert ep["length_ratio"] >= 1.0 - 1e-9
    prof = ep["profile_s"]
    assert prof["steps"] > 0 and prof["policy_act"] + prof["env_step"] <= ep["wall_time_s"]


@pytest.mark.parametrize(("where", "seed"), [("aco_classic_20x20", 0), ("maze", 1002)])
def test_iacodwa_plus_drives_within_3_percent_of_the_body_path_in_1m_corridors(where, seed):
    # Issue 13's target, on the two worst cases of docs/DWA.md's fusion table before the
    # refinements safety_distance and corner_speed at 0.01 m (1.046 and 1.062 then).
    ep = bench_fusion.play("iacodwa-plus", {"map": where, "robot": "qbot2e"}, seed)
    assert ep["success"] and not ep["collision"]
    assert 1.0 <= ep["body_length_ratio"] <= 1.03


def test_sweep_builds_its_suite_and_rejects_bad_settings(capsys):
    suite = sweep.cases({"corner_tolerance": 0.1})
    assert len(suite) == 7 * 3 + 10 + 2 * 2 * 20
    assert all(c[-1] == {"corner_tolerance": 0.1} for c in suite)
    with pytest.raises(SystemExit) as err:
        sweep_fusion.main(["--set", "no_equals_sign"])
    assert err.value.code == 2 and "KEY=VALUE" in capsys.readouterr().err


def test_tables_go_through_the_store_and_rebuild_from_it(tmp_path, capsys):
    from iacodwa_bench.commands import bench_fusion as bench_fusion_cli

    store = tmp_path / "b.sqlite"
    argv = ["--tables", "--policy", "dwa", "--map", "paper_env2_20x20", "--seeds", "2"]
    argv += ["--store", str(store), "--no-progress"]
    assert bench_fusion_cli.main(argv) == 0
    played = capsys.readouterr().out
    table = json.loads(played)["table"]["paper_env2_20x20"]["dwa"]
    assert table["episodes"] == 2 and table["wall_mean_s"] > 0
    with sqlite3.connect(store) as db:
        kinds = db.execute("SELECT policy, count(*) FROM episodes GROUP BY policy").fetchall()
    assert sorted(kinds) == [("dwa", 2), ("references", 2)]
    assert bench_fusion_cli.main([*argv, "--from-store"]) == 0  # nothing played: equal JSON
    assert capsys.readouterr().out == played
    more = [*argv[:-3], "--seeds", "3", "--store", str(store), "--from-store", "--no-progress"]
    assert bench_fusion_cli.main(more) == 2
    assert "1 of 3 episode(s)" in capsys.readouterr().err


def test_bench_fusion_run_options_are_checked(tmp_path, capsys):
    from iacodwa_bench.commands import bench_fusion as bench_fusion_cli

    for bad, said in (
        (["--from-store"], "needs a store"),
        (["--address", "auto"], "ray"),
        (["--store", str(tmp_path / "none.sqlite"), "--from-store"], "no such file"),
    ):
        with pytest.raises(SystemExit) as err:
            bench_fusion_cli.main(["--tables", *bad])
        assert err.value.code == 2 and said in capsys.readouterr().err
