"""scripts/evaluate.py end to end: options, outputs, parallel = serial, bad input."""

import csv
import json

import pytest

from iacodwa_bench.commands import evaluate

SMALL = ["--map", "rectangles", "--episodes", "2", "--no-progress"]


def test_two_policies_json_csv_plot_and_trajectories(tmp_path, capsys):
    out_json, out_csv, out_png = tmp_path / "e.json", tmp_path / "e.csv", tmp_path / "e.png"
    rc = evaluate.main(
        [
            "--policy",
            "astar-dwa",
            "--policy",
            "random",
            *SMALL,
            "--seed",
            "3",
            "--json",
            str(out_json),
            "--csv",
            str(out_csv),
            "--plot",
            str(out_png),
            "--trajectories",
        ]
    )
    assert rc == 0
    text = capsys.readouterr().out
    assert "astar-dwa" in text and "random" in text and "success" in text
    doc = json.loads(out_json.read_text())
    assert doc["policy"] == ["astar-dwa", "random"] and doc["map"] == "rectangles"
    assert len(doc["episodes"]) == 4
    assert [e["seed"] for e in doc["episodes"]] == [3, 4, 3, 4]
    for ep in doc["episodes"]:
        for key in (
            "success",
            "collision",
            "reason",
            "path_length",
            "turns",
            "min_clearance",
            "mean_clearance",
            "trajectory",
        ):
            assert key in ep
        assert len(ep["trajectory"][0]) == 3
    assert set(doc["summary"]) == {"astar-dwa", "random"}
    assert doc["summary"]["astar-dwa"]["success_rate"] == 1.0
    rows = list(csv.DictReader(out_csv.open()))
    assert len(rows) == 4 and rows[0]["policy"] == "astar-dwa"
    assert out_png.stat().st_size > 10_000


def test_json_without_trajectories_leaves_them_out(tmp_path):
    out = tmp_path / "e.json"
    assert evaluate.main(["--policy", "random", *SMALL, "--json", str(out)]) == 0
    assert all("trajectory" not in e for e in json.loads(out.read_text())["episodes"])


def test_workers_give_the_same_results_as_serial(tmp_path):
    serial, parallel = tmp_path / "s.json", tmp_path / "p.json"
    args = [
        "--policy",
        "iacodwa",
        "--map",
        "caves",
        "--episodes",
        "2",
        "--no-progress",
        "--trajectories",
    ]
    assert evaluate.main([*args, "--json", str(serial)]) == 0
    assert evaluate.main([*args, "--workers", "2", "--json", str(parallel)]) == 0
    a, b = json.loads(serial.read_text()), json.loads(parallel.read_text())
    strip = ("wall_time_s",)
    for ea, eb in zip(a["episodes"], b["episodes"]):
        assert {k: v for k, v in ea.items() if k not in strip} == {
            k: v for k, v in eb.items() if k not in strip
        }


def test_start_goal_and_robot_options(tmp_path):
    out = tmp_path / "e.json"
    rc = evaluate.main(
        [
            "--policy",
            "astar-dwa",
            "--map",
            "aco_classic_20x20",
            "--start",
            "0.5,19.5",
            "--goal",
            "4.5,19.5",
            "--robot",
            "paper",
            "--episodes",
            "1",
            "--no-progress",
            "--json",
            str(out),
        ]
    )
    assert rc == 0
    ep = json.loads(out.read_text())["episodes"][0]
    assert ep["start"][:2] == [0.5, 19.5] and ep["goal"] == [4.5, 19.5]
    assert ep["success"]


def test_video_gif(tmp_path):
    out = tmp_path / "v.gif"
    rc = evaluate.main(
        [
            "--policy",
            "astar-dwa",
            "--map",
            "aco_classic_20x20",
            "--start",
            "0.5,19.5",
            "--goal",
            "0.5,16.5",
            "--episodes",
            "1",
            "--no-progress",
            "--video",
            str(out),
        ]
    )
    assert rc == 0 and out.stat().st_size > 1000


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--policy", "nope"], "invalid choice: 'nope'"),
        (["--start", "1;2"], "expected X,Y in metres"),
        (["--goal", "a,b"], "expected X,Y in metres"),
        (["--episodes", "0"], "positive integer"),
        (["--seed", "-3"], "argument --seed: expected an integer >= 0"),
        (["--policy", "ppo", "--model", "no/such/model.zip"], "file not found"),
    ],
)
def test_bad_cli_input_exits_with_a_clear_message(argv, message, capsys):
    with pytest.raises(SystemExit) as exc:
        evaluate.main(argv)
    assert exc.value.code == 2
    assert message in capsys.readouterr().err


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--map", "no_such_map"], "no_such_map"),
        (["--map", "aco_classic_20x20", "--start", "0.5,5.5"], "start"),
        (["--map", "aco_classic_20x20", "--goal", "50,50"], "goal"),
        (["--robot", "tank"], "tank"),
    ],
)
def test_bad_env_arguments_fail_before_any_episode(argv, message, capsys):
    assert evaluate.main([*argv, "--no-progress"]) == 2
    assert message in capsys.readouterr().err


def test_map_size_and_env_keywords_reach_the_env(tmp_path):
    out = tmp_path / "e.json"
    rc = evaluate.main(
        [
            "--policy",
            "random",
            "--map",
            "caves",
            "--map-size",
            "16",
            "--env",
            "n_beams=32",
            "--env",
            "goal_tolerance=0.3",
            "--episodes",
            "1",
            "--no-progress",
            "--json",
            str(out),
        ]
    )
    assert rc == 0
    doc = json.loads(out.read_text())
    assert doc["env"]["map_size"] == 16 and doc["env"]["n_beams"] == 32
    assert doc["env"]["goal_tolerance"] == 0.3


def test_bad_env_keyword_is_named(capsys):
    assert evaluate.main(["--env", "n_beems=3", "--no-progress"]) == 2
    assert "n_beems" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        evaluate.main(["--env", "no-equals-sign"])


def test_summarise_best_is_the_min_or_the_max_by_metric():
    from iacodwa_bench.summary import summarise

    base = {"policy": "p", "collision": False, "reason": "goal"}
    eps = [
        {**base, "success": True, "path_length": 3.0, "min_clearance": 0.1},
        {**base, "success": True, "path_length": 5.0, "min_clearance": 0.3},
        {**base, "success": False, "reason": "timeout", "path_length": 1.0, "min_clearance": 0.9},
    ]
    row = summarise(eps)["p"]
    assert row["path_length"] == {"best": 3.0, "mean": 4.0, "worst": 5.0}
    assert row["min_clearance"]["best"] == 0.3 and row["min_clearance"]["worst"] == 0.1
    assert row["successes"] == 2 and row["timeouts"] == 1


def test_json_is_strict_when_no_episode_succeeds(tmp_path):
    out = tmp_path / "e.json"
    rc = evaluate.main(
        [
            "--policy",
            "random",
            "--map",
            "paper_50x50",
            "--episodes",
            "1",
            "--env",
            "max_steps=5",
            "--no-progress",
            "--json",
            str(out),
        ]
    )
    assert rc == 0
    text = out.read_text()
    assert "NaN" not in text and "Infinity" not in text
    summary = json.loads(text)["summary"]["random"]
    assert summary["successes"] == 0 and summary["path_length"]["best"] is None
