"""scripts/train.py: argument and config validation, and a short end-to-end training run."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import yaml

pytest.importorskip("stable_baselines3")

from iacodwa_bench.commands import train as train_cli  # noqa: E402
from iacodwa_bench.train_config import (  # noqa: E402
    DEFAULT_CONFIG_DIR,
    ConfigError,
    load_config,
    parse_config,
    parse_env_kwargs,
)


def _write_config(tmp_path: Path, algo: str, **changes) -> Path:
    doc = yaml.safe_load((DEFAULT_CONFIG_DIR / f"{algo}.yml").read_text())
    doc["IndoorAGV-v0"].update(changes)
    path = tmp_path / f"{algo}.yml"
    path.write_text(yaml.safe_dump(doc))
    return path


# ----------------------------------------------------------------------------- bad arguments


def test_unknown_algo_exits_nonzero(capsys):
    with pytest.raises(SystemExit) as exc:
        train_cli.main(["--algo", "dqn"])
    assert exc.value.code == 2
    assert "dqn" in capsys.readouterr().err


@pytest.mark.parametrize("steps", ["0", "-5", "abc"])
def test_non_positive_timesteps_exits_nonzero(steps, capsys):
    with pytest.raises(SystemExit) as exc:
        train_cli.main(["--algo", "ppo", "--timesteps", steps])
    assert exc.value.code == 2
    assert "positive integer" in capsys.readouterr().err


def test_missing_env_entry_in_config(tmp_path, capsys):
    path = tmp_path / "ppo.yml"
    path.write_text(yaml.safe_dump({"CartPole-v1": {"n_timesteps": 10, "policy": "MlpPolicy"}}))
    assert train_cli.main(["--algo", "ppo", "--config", str(path)]) == 2
    err = capsys.readouterr().err
    assert "missing config key 'IndoorAGV-v0'" in err and "CartPole-v1" in err


def test_missing_required_key(tmp_path, capsys):
    doc = yaml.safe_load((DEFAULT_CONFIG_DIR / "sac.yml").read_text())
    del doc["IndoorAGV-v0"]["policy"]
    path = tmp_path / "sac.yml"
    path.write_text(yaml.safe_dump(doc))
    assert train_cli.main(["--algo", "sac", "--config", str(path)]) == 2
    assert "missing required key(s) 'policy'" in capsys.readouterr().err


def test_unknown_config_key_is_named(tmp_path, capsys):
    path = _write_config(tmp_path, "ppo", n_step=64)  # typo of n_steps
    assert train_cli.main(["--algo", "ppo", "--config", str(path)]) == 2
    err = capsys.readouterr().err
    assert "'n_step'" in err and "n_steps" in err  # names the key, lists the valid ones


def test_sac_key_in_ppo_config_is_unknown():
    with pytest.raises(ConfigError, match="buffer_size"):
        parse_config({"n_timesteps": 10, "policy": "MlpPolicy", "buffer_size": 100}, "ppo")


def test_missing_config_file(tmp_path, capsys):
    assert train_cli.main(["--algo", "ppo", "--config", str(tmp_path / "none.yml")]) == 2
    assert "none.yml" in capsys.readouterr().err


def test_yaml_exponent_without_dot_is_explained():
    with pytest.raises(ConfigError, match="3.0e-4"):
        parse_config({"n_timesteps": 10, "policy": "MlpPolicy", "learning_rate": "3e-4"}, "ppo")


def test_bad_values_rejected():
    base = {"n_timesteps": 10, "policy": "MlpPolicy"}
    with pytest.raises(ConfigError, match="n_timesteps"):
        parse_config(dict(base, n_timesteps=0), "ppo")
    with pytest.raises(ConfigError, match="policy"):
        parse_config(dict(base, policy="CnnPolicy"), "ppo")
    with pytest.raises(ConfigError, match="activation_fn"):
        parse_config(dict(base, policy_kwargs={"activation_fn": "nn.Tanh"}), "ppo")
    with pytest.raises(ConfigError, match="curriculum"):
        parse_config(dict(base, curriculum={"start": 0.0, "stop": 1.0}), "ppo")


def test_resume_missing_file(tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        train_cli.main(["--algo", "ppo", "--resume", str(tmp_path / "gone.zip")])
    assert exc.value.code == 2
    assert "gone.zip" in capsys.readouterr().err


def test_env_kwargs_parsed_as_yaml_values():
    kw = parse_env_kwargs(["map=caves", "map_size=20", "goal=[1.5, 2.0]", "x=true", "s=1e-3"])
    assert kw == {"map": "caves", "map_size": 20, "goal": [1.5, 2.0], "x": True, "s": "1e-3"}
    with pytest.raises(ValueError, match="KEY=VALUE"):
        parse_env_kwargs(["map"])
    with pytest.raises(ValueError, match="KEY=VALUE"):
        parse_env_kwargs(["=3"])


def test_shipped_configs_are_valid():
    for algo in ("ppo", "sac"):
        cfg = load_config(algo)
        assert cfg.algo == algo and cfg.n_timesteps > 0
        assert cfg.policy in ("MlpPolicy", "MultiInputPolicy")
        # the round trip through YAML gives the same entry back
        assert parse_config(cfg.to_dict()["IndoorAGV-v0"], algo) == cfg


# ------------------------------------------------------------------------- the real env


def _env_or_skip():
    try:
        import gymnasium as gym

        import iacodwa_gym  # noqa: F401

        gym.spec("IndoorAGV-v0")
    except Exception:  # pragma: no cover - until the env lands
        pytest.skip("IndoorAGV-v0 is not registered")


def test_bad_env_kwarg_exits_nonzero(capsys):
    _env_or_skip()
    assert train_cli.main(["--algo", "ppo", "--env-kwargs", "no_such_kwarg=1"]) == 2
    assert "no_such_kwarg" in capsys.readouterr().err
    assert train_cli.main(["--algo", "ppo", "--env-kwargs", "map=volcano"]) == 2
    assert "volcano" in capsys.readouterr().err


@pytest.mark.slow
def test_short_training_run_saves_loads_and_evaluates(tmp_path):
    """A few thousand PPO steps through the CLI, then the saved model plays through evaluate."""
    _env_or_skip()
    from iacodwa_bench.evaluation import EpisodeSpec, evaluate
    from planners.learned import LearnedPolicy

    cfg = _write_config(tmp_path, "ppo", n_steps=256, batch_size=128, n_epochs=2)
    out = tmp_path / "run"
    argv = [
        "--algo", "ppo", "--config", str(cfg), "--timesteps", "1024", "--n-envs", "2",
        "--vec-env", "dummy", "--eval-freq", "512", "--eval-episodes", "2", "--out", str(out),
        "--no-progress", "--env-kwargs", "map=[caves, rectangles]", "map_size=20",
        "max_steps=150",
    ]  # fmt: skip
    assert train_cli.main(argv) == 0
    for name in ("best_model.zip", "last_model.zip", "config.yml", "args.json",
                 "evaluations.npz", "learning_curve.csv", "learning_curve.png",
                 "best_policy.json", "best_policy.pt", "last_policy.json",
                 "last_policy.pt"):  # fmt: skip
        assert (out / name).is_file(), name
    assert any((out / "tb").rglob("events.out.tfevents*"))
    saved = json.loads((out / "args.json").read_text())
    assert saved["argv"] == argv and saved["command"].startswith("python scripts/train.py")
    assert yaml.safe_load((out / "config.yml").read_text())["IndoorAGV-v0"]["n_timesteps"] == 1024
    evals = np.load(out / "evaluations.npz")
    assert evals["timesteps"].tolist() == [512, 1024]

    policy = LearnedPolicy("ppo", model=out)  # a run directory: its safe best_policy.json
    assert policy.path == out / "best_policy.json"
    eps = evaluate(
        [
            EpisodeSpec(
                "ppo", 3, {"map": "caves", "map_size": 20}, {"model": str(out / "last_policy.json")}
            )
        ]
    )
    assert eps[0]["policy"] == "ppo" and isinstance(eps[0]["success"], bool)

    # resuming carries the step count on
    argv2 = argv[:]
    argv2[argv2.index("--timesteps") + 1] = "512"
    resume = ["--resume", str(out / "last_model.zip")]
    assert train_cli.main(argv2 + resume) == 2  # an SB3 zip (pickles) needs --trust-model
    assert train_cli.main(argv2 + resume + ["--trust-model"]) == 0
    from stable_baselines3 import PPO

    assert PPO.load(out / "last_model.zip").num_timesteps >= 1536


@pytest.mark.slow
def test_same_seed_same_run(tmp_path):
    """Two short DummyVecEnv runs under one seed end with the same weights and evaluations."""
    _env_or_skip()
    import torch

    from iacodwa_bench.train_config import with_overrides
    from iacodwa_bench.training import train

    cfg = load_config("ppo", _write_config(tmp_path, "ppo", n_steps=128, batch_size=64, n_epochs=1))
    cfg = with_overrides(
        cfg, n_timesteps=256, n_envs=2, vec_env="dummy", eval_freq=256, n_eval_episodes=1,
        env_kwargs=dict(cfg.env_kwargs, max_steps=60),
    )  # fmt: skip
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        runs = [train(cfg, tmp_path / f"r{i}", seed=7, progress=False) for i in range(2)]
    finally:
        torch.set_num_threads(threads)
    from stable_baselines3 import PPO

    a, b = (PPO.load(r).policy.state_dict() for r in runs)
    assert all(torch.equal(a[k], b[k]) for k in a)
    ea, eb = (np.load(r.parent / "evaluations.npz") for r in runs)
    assert np.array_equal(ea["results"], eb["results"])


def test_rollout_warning_only_below_one_ppo_rollout(tmp_path):
    from iacodwa_bench.train_config import with_overrides
    from iacodwa_bench.training import rollout_warning

    cfg = load_config("ppo", _write_config(tmp_path, "ppo", n_steps=64))
    short = with_overrides(cfg, n_timesteps=100, n_envs=2)
    text = rollout_warning(short)
    assert text is not None and "n_steps 64 x n_envs 2 = 128" in text and "100" in text
    assert rollout_warning(with_overrides(cfg, n_timesteps=128, n_envs=2)) is None
    assert rollout_warning(load_config("sac")) is None


def test_short_run_reports_steps_trained_and_that_no_evaluation_ran(tmp_path, capsys):
    _env_or_skip()
    cfg = _write_config(tmp_path, "ppo", n_steps=32, batch_size=32, n_epochs=1)
    out = tmp_path / "run"
    argv = [
        "--algo", "ppo", "--config", str(cfg), "--timesteps", "10", "--n-envs", "1",
        "--vec-env", "dummy", "--eval-freq", "10000", "--out", str(out), "--no-progress",
        "--env-kwargs", "map=caves", "map_size=20", "max_steps=20",
    ]  # fmt: skip
    assert train_cli.main(argv) == 0
    captured = capsys.readouterr()
    assert "below one PPO rollout (n_steps 32 x n_envs 1 = 32 steps)" in captured.err
    assert "trained ppo for 32 steps (10 asked for" in captured.out
    assert "no evaluation ran" in captured.out and "best model = last model" in captured.out
    assert (out / "best_model.zip").is_file()


# ------------------------------------------------------------------ safe and bounded (#14)
def test_negative_seed_is_a_clean_error(capsys):
    with pytest.raises(SystemExit) as exc:
        train_cli.main(["--algo", "ppo", "--seed", "-1"])
    assert exc.value.code == 2
    assert "expected an integer >= 0" in capsys.readouterr().err


def test_unwritable_out_is_a_one_line_error(tmp_path, capsys):
    afile = tmp_path / "file"
    afile.write_text("x")
    assert train_cli.main(["--algo", "ppo", "--out", str(afile / "run")]) == 2
    err = capsys.readouterr().err
    assert "--out" in err and len(err.strip().splitlines()) == 1 and "Traceback" not in err


def test_resume_from_an_untrusted_zip_is_refused_before_loading(tmp_path, capsys):
    from test_learned import _booby_trapped_zip

    marker = tmp_path / "pwned"
    bad = _booby_trapped_zip(tmp_path / "evil.zip", marker)
    (tmp_path / "evil_replay_buffer.pkl").write_bytes(b"not a pickle")
    rc = train_cli.main(["--algo", "ppo", "--resume", str(bad), "--out", str(tmp_path / "r")])
    assert rc == 2
    err = capsys.readouterr().err
    assert "--trust-model" in err and "pickle" in err and not marker.exists()


def test_convert_command_writes_the_safe_format(tmp_path, capsys):
    import shutil

    models = Path(__file__).resolve().parents[1] / "planners" / "models"
    shutil.copy(models / "sac" / "best_model.zip", tmp_path / "best_model.zip")
    argv = ["--algo", "sac", "--convert", str(tmp_path / "best_model.zip")]
    assert train_cli.main(argv) == 2  # needs --trust-model
    assert "refused" in capsys.readouterr().err
    assert train_cli.main([*argv, "--trust-model"]) == 0
    assert (tmp_path / "best_policy.json").is_file() and (tmp_path / "best_policy.pt").is_file()
    assert train_cli.main(["--algo", "ppo", "--convert", str(tmp_path / "best_model.zip"),
                           "--trust-model"]) == 2  # fmt: skip
    assert "holds a sac model" in capsys.readouterr().err


def test_help_documents_the_exit_codes(capsys):
    with pytest.raises(SystemExit):
        train_cli.main(["--help"])
    assert "exit status:" in capsys.readouterr().out
