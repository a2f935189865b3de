"""scripts/evaluate.py end to end: options, outputs, parallel = serial, bad input."""

import csv
import json
import os
import sqlite3
import zipfile
from pathlib import Path

import pytest

from iacodwa_bench import evaluation, runner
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
    # without Ray in this process, workers are forked (tests/test_backend_ray.py: with it)
    assert evaluation.pool_context().get_start_method() == "fork"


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
        (["--policy", "iacodwa-plus", "--policy-option", "mover_serch=0"], "'mover_search'"),
        (["--policy", "iacodwa-plus", "--policy-option", "mover_search=maybe"], "True or False"),
        (["--policy", "ppo", "--policy-option", "x=1"], "planner policies, not ppo"),
    ],
)
def test_bad_env_arguments_fail_before_any_episode(argv, message, capsys):
    assert evaluate.main([*argv, "--no-progress"]) == 2
    assert message in capsys.readouterr().err


def test_policy_options_reach_the_policy_and_are_reported(tmp_path, capsys):
    out = tmp_path / "e.json"
    argv = ["--policy", "iacodwa-plus", "--map", "aco_classic_20x20", "--episodes", "1"]
    argv += ["--policy-option", "max_replans=0", "--json", str(out), "--no-progress"]
    assert evaluate.main(argv) == 0
    assert "policy options {'max_replans': 0}" in capsys.readouterr().out
    doc = json.loads(out.read_text())
    assert doc["policy_options"] == {"max_replans": 0} and doc["episodes"][0]["replans"] == 0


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


def test_table_has_success_collision_timeout_and_other_reason_columns():
    from iacodwa_bench.evaluation import format_table
    from iacodwa_bench.summary import summarise

    base = {"policy": "p", "collision": False, "path_length": 3.0}
    eps = [
        {**base, "success": True, "reason": "goal"},
        {**base, "success": False, "reason": "timeout"},
        {**base, "success": False, "reason": "stalled"},
        {**base, "success": False, "reason": "collision", "collision": True},
    ]
    summary = summarise(eps)
    assert summary["p"]["reasons"] == {"goal": 1, "timeout": 1, "stalled": 1, "collision": 1}
    lines = format_table(summary).splitlines()
    header = lines[0].split()
    assert header[:6] == ["policy", "stat", "success", "collisions", "timeouts", "stalled"]
    assert lines[2].split()[2:6] == ["1/4", "1", "1", "1"]
    assert not any("model" in line for line in lines)
    summary["p"]["model"] = "runs/ppo/best_model.zip"
    assert format_table(summary).splitlines()[-1] == "p: model runs/ppo/best_model.zip"


def test_progress_goes_to_stderr_and_stdout_keeps_the_table(capsys):
    assert evaluate.main(["--policy", "random", "--map", "rectangles", "--episodes", "2"]) == 0
    out, err = capsys.readouterr()
    assert "episodes: 2/2" in err and "episodes:" not in out
    assert out.splitlines()[1].split()[:5] == [
        "policy",
        "stat",
        "success",
        "collisions",
        "timeouts",
    ]


def test_model_file_is_named_in_the_table_json_and_csv(tmp_path, capsys):
    pytest.importorskip("stable_baselines3")
    from planners.learned import DEFAULT_MODEL_DIR

    # the safe format where it is shipped, else the SB3 .zip (trusted: it is the project's own)
    model = DEFAULT_MODEL_DIR / "ppo" / "best_policy.json"
    extra = []
    if not model.is_file():
        model = DEFAULT_MODEL_DIR / "ppo" / "best_model.zip"
        if "--trust-model" in evaluate.build_parser()._option_string_actions:
            extra = ["--trust-model"]
    out_json, out_csv = tmp_path / "e.json", tmp_path / "e.csv"
    argv = ["--policy", "ppo", "--model", str(model), *extra, *SMALL, "--episodes", "1"]
    rc = evaluate.main([*argv, "--json", str(out_json), "--csv", str(out_csv)])
    if rc == 2 and "refused" in capsys.readouterr().err:
        pytest.skip("this checkout refuses the shipped model without a trust option")
    assert rc == 0
    text = capsys.readouterr().out
    assert f"model {model}" in text.splitlines()[0]
    assert f"ppo: model {model}" in text
    doc = json.loads(out_json.read_text())
    assert doc["model"] == str(model) and doc["summary"]["ppo"]["model"] == str(model)
    assert doc["episodes"][0]["model"] == str(model)
    assert {"timeouts", "collisions", "successes", "reasons"} <= set(doc["summary"]["ppo"])
    row = next(csv.DictReader(out_csv.open()))
    assert row["model"] == str(model) and {"success", "collision", "timeout", "reason"} <= set(row)


# ------------------------------------------------ safe, bounded, no work lost (#14)
MODELS = Path(__file__).resolve().parents[1] / "planners" / "models"
TINY = ["--policy", "random", "--map", "aco_classic_20x20", "--env", "max_steps=5", "--no-progress"]


def _one_line_error(capsys) -> str:
    err = capsys.readouterr().err
    assert "Traceback" not in err
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1, err
    return lines[0]


def test_booby_trapped_model_zip_is_refused_and_runs_nothing(tmp_path, capsys):
    from test_learned import _booby_trapped_zip

    marker = tmp_path / "pwned"
    bad = _booby_trapped_zip(tmp_path / "evil.zip", marker)
    rc = evaluate.main(["--policy", "ppo", "--model", str(bad), "--episodes", "1", "--no-progress"])
    assert rc == 2
    line = _one_line_error(capsys)
    assert "pickle" in line and "--trust-model" in line and "--convert" in line
    assert not marker.exists()


@pytest.mark.parametrize("what", ["empty zip", "sac zip as ppo", "dict observation"])
def test_bad_models_are_clean_errors(tmp_path, capsys, what):
    argv = ["--policy", "ppo", "--episodes", "1", "--no-progress", "--trust-model"]
    if what == "empty zip":
        path = tmp_path / "e.zip"
        zipfile.ZipFile(path, "w").close()
        argv += ["--model", str(path)]
        message = "not a stable-baselines3 model"
    elif what == "sac zip as ppo":
        argv += ["--model", str(MODELS / "sac" / "best_model.zip")]
        message = "holds a sac model, not a ppo model"
    else:
        argv += ["--env", "observation=dict"]
        message = "trained on observations"
    assert evaluate.main(argv) == 2
    assert message in _one_line_error(capsys)


def test_model_with_a_policy_that_takes_none_is_an_error(capsys):
    with pytest.raises(SystemExit) as exc:
        evaluate.main(["--policy", "random", "--model", str(MODELS / "ppo"), "--no-progress"])
    assert exc.value.code == 2
    assert "take no model" in capsys.readouterr().err


def test_too_many_workers_is_an_error_and_extra_workers_are_not_started(capsys, monkeypatch):
    n = 4 * (os.cpu_count() or 1) + 1
    assert evaluate.main([*TINY, "--workers", str(n)]) == 2
    assert "more than 4 x" in _one_line_error(capsys)
    seen = {}

    def spy(specs, workers=1, **kw):
        seen["workers"] = workers
        return real(specs, workers=workers, **kw)

    real = evaluation.evaluate
    monkeypatch.setattr(runner, "evaluate", spy)
    assert evaluate.main([*TINY, "--episodes", "2", "--workers", "8"]) == 0
    assert seen["workers"] == 2  # clamped to the episodes


def test_unwritable_outputs_fail_before_the_first_episode(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(evaluation, "run_episode", lambda spec: pytest.fail("played"))
    afile = tmp_path / "file"
    afile.write_text("x")
    for option in ("--json", "--csv", "--plot"):
        assert evaluate.main([*TINY, option, str(afile / "sub" / "out.x")]) == 2
        assert option in _one_line_error(capsys)
    assert evaluate.main([*TINY, "--json", str(tmp_path)]) == 2  # a directory
    assert "is a directory" in _one_line_error(capsys)


def test_existing_output_needs_force(tmp_path, capsys):
    out = tmp_path / "e.json"
    out.write_text("precious")
    assert evaluate.main([*TINY, "--json", str(out)]) == 2
    assert "exists; give --force" in _one_line_error(capsys)
    assert out.read_text() == "precious"
    assert evaluate.main([*TINY, "--json", str(out), "--force"]) == 0
    assert json.loads(out.read_text())["episodes"][0]["policy"] == "random"


def _stored_seeds(store):
    with sqlite3.connect(store) as db:
        return sorted(r[0] for r in db.execute("SELECT seed FROM episodes"))


def test_episodes_are_stored_and_a_rerun_resumes(tmp_path, monkeypatch):
    out = tmp_path / "e.json"
    store = tmp_path / "e.sqlite"  # the default store beside --json
    assert evaluate.main([*TINY, "--episodes", "2", "--json", str(out)]) == 0
    assert _stored_seeds(store) == [0, 1]
    with sqlite3.connect(store) as db:
        texts = [r[0] for r in db.execute("SELECT episode FROM episodes")]
    assert all(json.loads(t)["policy"] == "random" for t in texts)
    assert all("NaN" not in t for t in texts)
    first = json.loads(out.read_text())
    out.unlink()  # as if the run had died before its summary
    played = []
    real = evaluation.run_episode
    monkeypatch.setattr(
        evaluation, "run_episode", lambda spec: played.append(spec.seed) or real(spec)
    )
    assert evaluate.main([*TINY, "--episodes", "4", "--json", str(out)]) == 0
    assert played == [2, 3]  # seeds 0, 1 came from the store
    doc = json.loads(out.read_text())
    assert [e["seed"] for e in doc["episodes"]] == [0, 1, 2, 3]
    assert doc["episodes"][:2] == first["episodes"]
    assert _stored_seeds(store) == [0, 1, 2, 3]


def test_from_store_rebuilds_the_table_without_playing(tmp_path, monkeypatch, capsys):
    store = tmp_path / "s.sqlite"
    assert evaluate.main([*TINY, "--episodes", "3", "--store", str(store)]) == 0
    table = capsys.readouterr().out
    monkeypatch.setattr(evaluation, "run_episode", lambda spec: pytest.fail("played"))
    argv = [*TINY, "--episodes", "3", "--store", str(store), "--from-store"]
    assert evaluate.main(argv) == 0
    assert capsys.readouterr().out == table  # the stored rows, wall times included
    # one episode more than stored: an error naming the store, nothing played
    argv = [*TINY, "--episodes", "4", "--store", str(store), "--from-store"]
    assert evaluate.main(argv) == 2
    line = _one_line_error(capsys)
    assert str(store) in line and "1 of 4 episode(s)" in line and "random seed 3" in line


def test_ctrl_c_keeps_finished_episodes(tmp_path, monkeypatch, capsys):
    store = tmp_path / "j.sqlite"
    real = evaluation.run_episode

    def interrupt_at_seed_2(spec):
        if spec.seed == 2:
            raise KeyboardInterrupt
        return real(spec)

    monkeypatch.setattr(evaluation, "run_episode", interrupt_at_seed_2)
    assert evaluate.main([*TINY, "--episodes", "4", "--store", str(store)]) == 130
    assert "2 finished episode(s) kept" in capsys.readouterr().err
    assert _stored_seeds(store) == [0, 1]


@pytest.mark.parametrize("what", ["text file", "other sqlite"])
def test_a_file_that_is_not_a_store_is_a_one_line_error(tmp_path, capsys, what):
    bad = tmp_path / "bad.sqlite"
    if what == "text file":
        bad.write_text("precious notes\n" * 100)
    else:
        with sqlite3.connect(bad) as db:
            db.execute("CREATE TABLE t (x)")
    before = bad.read_bytes()
    assert evaluate.main([*TINY, "--store", str(bad)]) == 2
    line = _one_line_error(capsys)
    assert str(bad) in line and "not a results store" in line
    assert bad.read_bytes() == before


_REAL_RUN_EPISODE = evaluation.run_episode


def _die_on_seed_1(spec):
    """An episode that kills its worker process (kill -9) on seed 1."""
    if spec.seed == 1:
        os.kill(os.getpid(), 9)
    return _REAL_RUN_EPISODE(spec)


def test_a_killed_worker_loses_no_finished_episode(tmp_path, monkeypatch, capsys):
    specs = [
        evaluation.EpisodeSpec("random", s, {"map": "aco_classic_20x20", "max_steps": 5})
        for s in (0, 2, 1)
    ]
    kept = {}
    with pytest.raises(evaluation.EpisodesLost) as exc:
        evaluation.evaluate(specs, workers=2, on_result=kept.__setitem__, episode_fn=_die_on_seed_1)
    assert 2 in exc.value.lost and set(exc.value.results) == set(kept)
    assert set(exc.value.results) | set(exc.value.lost) == {0, 1, 2}
    # end to end: exit 1, the finished episodes kept in the store, a rerun plays the rest
    store, out = tmp_path / "k.sqlite", tmp_path / "k.json"
    argv = [*TINY, "--episodes", "3", "--workers", "2", "--store", str(store), "--json", str(out)]
    monkeypatch.setattr(evaluation, "run_episode", _die_on_seed_1)
    assert evaluate.main(argv) == 1
    err = capsys.readouterr().err
    assert "a worker process died" in err and "random seed 1" in err and "Traceback" not in err
    assert not out.exists()
    finished = _stored_seeds(store)
    assert 1 not in finished
    monkeypatch.setattr(evaluation, "run_episode", _REAL_RUN_EPISODE)
    assert evaluate.main(argv) == 0
    assert [e["seed"] for e in json.loads(out.read_text())["episodes"]] == [0, 1, 2]


def test_caves_with_a_fixed_start_checks_every_seed_first(monkeypatch, capsys):
    monkeypatch.setattr(evaluation, "run_episode", lambda spec: pytest.fail("played"))
    argv = ["--policy", "random", "--map", "caves", "--map-size", "20", "--start", "1.5,1.5"]
    argv += ["--goal", "17.5,17.5", "--episodes", "3", "--no-progress"]
    assert evaluate.main(argv) == 2
    assert "seed 1:" in _one_line_error(capsys)


@pytest.mark.parametrize("start", [["--start", "-2.25,3.0"], ["--start", "-2.25", "3.0"]])
def test_negative_coordinates_reach_the_env(start, capsys):
    assert evaluate.main([*TINY, *start]) == 2
    line = _one_line_error(capsys)
    assert "(-2.25, 3.0)" in line or "-2.25" in line  # the env's own check, not argparse's


def test_help_documents_the_exit_codes(capsys):
    with pytest.raises(SystemExit):
        evaluate.main(["--help"])
    out = capsys.readouterr().out
    assert "exit status:" in out and "0  done" in out and "2  bad input" in out


def test_atomic_outputs_are_readable_like_plain_files_and_keep_the_old_on_error(tmp_path):
    import os

    from iacodwa_bench.outputs import atomic_path, atomic_write_text

    old = os.umask(0o022)
    try:
        atomic_write_text(tmp_path / "a.json", "{}")
    finally:
        os.umask(old)
    assert (tmp_path / "a.json").stat().st_mode & 0o777 == 0o644
    with pytest.raises(RuntimeError), atomic_path(tmp_path / "a.json") as tmp:
        tmp.write_text("half")
        raise RuntimeError("crash")
    assert (tmp_path / "a.json").read_text() == "{}"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.json"]
