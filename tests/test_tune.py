"""train.py --tune: a tiny grid search with Ray Tune on the session's local Ray; each trial
one SB3 run scored on held-apart episodes and stored, a rerun training nothing."""

import sqlite3

import pytest
from ray import tune as ray_tune

from iacodwa_bench import tune
from iacodwa_bench.runner import run
from iacodwa_bench.train_config import load_config, with_overrides

pytestmark = pytest.mark.slow


def tiny_config():
    cfg = load_config("ppo")
    env = {"map": "caves", "map_size": 12, "max_steps": 40}
    return with_overrides(
        cfg,
        n_timesteps=64,
        n_envs=1,
        vec_env="dummy",
        eval_freq=10**6,
        n_eval_episodes=1,
        env_kwargs=env,
        eval_env_kwargs={"map": "caves"},
    )


def test_a_search_space_names_bad_keys():
    cfg = tiny_config()
    assert tune.parse_space(["learning_rate=1.0e-3,3.0e-4", "n_steps=32"], cfg) == {
        "learning_rate": [1e-3, 3e-4],
        "n_steps": [32],
    }
    with pytest.raises(tune.SearchError, match="no_such_key: not a key of the ppo config"):
        tune.parse_space(["no_such_key=1"], cfg)
    with pytest.raises(tune.SearchError, match="expected KEY=V1"):
        tune.parse_space(["learning_rate"], cfg)
    assert len(tune.grid({"a": [1, 2], "b": [3, 4, 5]})) == 6


def test_a_tiny_search_stores_its_trials_and_a_rerun_trains_nothing(
    local_ray, tmp_path, monkeypatch
):
    cfg = tiny_config()
    space = {"learning_rate": [1e-3, 3e-4], "n_steps": [32], "batch_size": [32]}
    store = tmp_path / "trials.sqlite"
    trials = tune.search(cfg, space, tmp_path / "runs", episodes=2, store=store)
    assert len(trials) == 2 and not any(t.stored for t in trials)
    assert {t.params["learning_rate"] for t in trials} == {1e-3, 3e-4}
    rates = [t.metrics["success_rate"] for t in trials]
    assert rates == sorted(rates, reverse=True)  # best first
    with sqlite3.connect(store) as db:
        rows = db.execute("SELECT params, success_rate, episodes, run_dir FROM trials").fetchall()
    assert len(rows) == 2 and all(r[2] == 2 for r in rows)
    # the stored metric is the held-apart success rate of the trial's best model
    best = trials[0]
    model = tmp_path / "runs" / best.run_dir.rsplit("/", 1)[-1] / "best_model.zip"
    assert model.is_file()
    again = run(tune.held_apart_specs(tune.trial_config(cfg, best.params), model, 2)).episodes
    assert sum(e["success"] for e in again) / 2 == best.metrics["success_rate"]
    assert [e["seed"] for e in again] == [0, 1] and again[0]["policy"] == "ppo"
    # a rerun: every trial from the store, Tune not even started
    monkeypatch.setattr(ray_tune, "Tuner", lambda *a, **k: pytest.fail("Tune started"))
    rerun = tune.search(cfg, space, tmp_path / "runs", episodes=2, store=store)
    assert all(t.stored for t in rerun)
    assert [t.metrics for t in rerun] == [t.metrics for t in trials]
    # another value is another trial
    assert tune.trial_key(cfg, {**best.params, "learning_rate": 1e-4}, 0, 2) != tune.trial_key(
        cfg, best.params, 0, 2
    )
