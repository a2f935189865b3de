"""recurrent-ppo: RecurrentPPO (sb3-contrib) trained, exported to the safe format and played
with its LSTM state carried across steps and started afresh every episode."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("sb3_contrib")

import iacodwa_gym  # noqa: E402, F401  (registers IndoorAGV-v0)
from planners.learned import LearnedPolicy, ModelError  # noqa: E402
from planners.policies import make_policy  # noqa: E402

ENV = {"map": "caves", "map_size": 20, "max_steps": 60}


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    import yaml

    from iacodwa_bench.commands import train as train_cli
    from iacodwa_bench.train_config import DEFAULT_CONFIG_DIR

    doc = yaml.safe_load((DEFAULT_CONFIG_DIR / "recurrent-ppo.yml").read_text())
    doc["IndoorAGV-v0"].update(n_steps=64, batch_size=64, n_epochs=1)
    doc["IndoorAGV-v0"]["policy_kwargs"].update(net_arch=[16], lstm_hidden_size=8)
    doc["IndoorAGV-v0"]["env_kwargs"]["map_size"] = 20
    folder = tmp_path_factory.mktemp("rppo")
    config = folder / "recurrent-ppo.yml"
    config.write_text(yaml.safe_dump(doc))
    out = folder / "run"
    argv = ["--algo", "recurrent-ppo", "--config", str(config), "--timesteps", "256",
            "--n-envs", "2", "--eval-freq", "256", "--eval-episodes", "1", "--out", str(out),
            "--no-progress", "--env-kwargs", "max_steps=100"]  # fmt: skip
    assert train_cli.main(argv) == 0
    return out


def _actions(policy, seed: int = 3, steps: int = 25) -> np.ndarray:
    env = gym.make("IndoorAGV-v0", **ENV)
    obs, info = env.reset(seed=seed)
    policy.reset(obs, info)
    acts = []
    for _ in range(steps):
        a = policy.act(obs)
        acts.append(a)
        obs, _, term, trunc, info = env.step(a)
        policy.observe(info)
        if term or trunc:
            break
    env.close()
    return np.array(acts)


def test_the_safe_copy_keeps_the_lstm_sizes_and_acts_as_the_zip(run_dir):
    doc = json.loads((run_dir / "best_policy.json").read_text())
    assert doc["algo"] == "recurrent-ppo"
    assert doc["policy_class"] == "RecurrentActorCriticPolicy"
    assert doc["policy_kwargs"]["lstm_hidden_size"] == 8
    safe = make_policy("recurrent-ppo", model=run_dir / "best_policy.json")
    zipped = make_policy("recurrent-ppo", model=run_dir / "best_model.zip", trust=True)
    np.testing.assert_allclose(_actions(safe), _actions(zipped), atol=1e-6)


def test_the_state_is_carried_within_and_reset_between_episodes(run_dir):
    policy = LearnedPolicy("recurrent-ppo", model=run_dir)
    first = _actions(policy)
    np.testing.assert_array_equal(_actions(policy), first)  # reset: the same episode again
    # without the carried state (a fresh state every step) the actions differ after step 0
    env = gym.make("IndoorAGV-v0", **ENV)
    obs, _ = env.reset(seed=3)
    stateless = []
    for a in first:
        got, _ = policy.policy.predict(
            obs, state=None, episode_start=np.array([True]), deterministic=True
        )
        stateless.append(np.clip(got, -1, 1))
        obs, *_ = env.step(a)
    env.close()
    np.testing.assert_allclose(stateless[0], first[0], atol=1e-6)
    assert not np.allclose(np.array(stateless[1:]), first[1:], atol=1e-4)


def test_evaluate_plays_it_and_other_algos_models_are_refused(run_dir):
    from iacodwa_bench.evaluation import EpisodeSpec, evaluate

    spec = EpisodeSpec("recurrent-ppo", 0, ENV, {"model": str(run_dir)})
    (episode,) = evaluate([spec])
    assert episode["policy"] == "recurrent-ppo" and episode["steps"] >= 1
    with pytest.raises(ModelError, match="recurrent-ppo"):
        LearnedPolicy("ppo", model=run_dir / "best_policy.json")
    with pytest.raises(FileNotFoundError, match="recurrent-ppo model file not found"):
        make_policy("recurrent-ppo")  # none shipped: the message says how to train one
