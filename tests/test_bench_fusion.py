"""iacodwa_bench.bench_fusion (scores against both references) and iacodwa_bench.sweep (the
suite of scripts/sweep_fusion.py)."""

from __future__ import annotations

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


def test_sweep_builds_its_suite_and_rejects_bad_settings(capsys):
    suite = sweep.cases({"corner_tolerance": 0.1})
    assert len(suite) == 7 * 3 + 10 + 2 * 2 * 20
    assert all(c[-1] == {"corner_tolerance": 0.1} for c in suite)
    with pytest.raises(SystemExit) as err:
        sweep_fusion.main(["--set", "no_equals_sign"])
    assert err.value.code == 2 and "KEY=VALUE" in capsys.readouterr().err
