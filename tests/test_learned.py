"""planners.learned: the shipped PPO / SAC models, LearnedPolicy, and the training env."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

import iacodwa_gym  # noqa: E402,F401  (registers IndoorAGV-v0)
from iacodwa_gym.wrappers import EVAL_SEEDS, TRAIN_SEEDS, RandomMapEnv  # noqa: E402
from planners.learned import DEFAULT_MODEL_DIR, LearnedPolicy, default_model_path  # noqa: E402
from planners.policies import make_policy  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
MODELS = ROOT / "planners" / "models"


def _real_observations(n: int = 20) -> list[np.ndarray]:
    """Observations along a random walk on a shipped map and a generated cave."""
    out = []
    for kwargs in ({"map": "aco_classic_20x20"}, {"map": "caves", "map_size": 24}):
        env = gym.make("IndoorAGV-v0", **kwargs)
        obs, _ = env.reset(seed=1)
        rng = np.random.default_rng(0)
        for _ in range(n):
            out.append(obs)
            obs, _, term, trunc, _ = env.step(rng.uniform(-1, 1, 2).astype(np.float32))
            if term or trunc:
                obs, _ = env.reset()
        env.close()
    return out


# ------------------------------------------------------------------ the shipped models


@pytest.mark.parametrize("algo", ["ppo", "sac"])
def test_shipped_model_loads_and_acts(algo):
    path = default_model_path(algo)
    assert (
        path == MODELS / algo / "best_policy.json" == DEFAULT_MODEL_DIR / algo / "best_policy.json"
    )
    assert path.is_file(), f"shipped model missing: {path}"
    policy = make_policy(algo, seed=0)
    assert isinstance(policy, LearnedPolicy) and policy.path == path
    space = gym.make("IndoorAGV-v0").observation_space
    assert policy.observation_space.shape == space.shape
    obs = _real_observations()
    actions = np.array([policy.act(o) for o in obs])
    assert actions.shape == (len(obs), 2) and actions.dtype == np.float32
    assert np.all(np.isfinite(actions)) and np.all(np.abs(actions) <= 1.0)
    assert np.ptp(actions, axis=0).max() > 1e-3  # reacts to what it sees
    # deterministic, and the batched (VecEnv) call gives the same actions
    assert np.array_equal(policy.act(obs[3]), actions[3])
    batch, _ = policy.predict(np.stack(obs[:5]))
    np.testing.assert_allclose(batch, actions[:5], atol=1e-5)  # batched matmul rounding


def test_shipped_model_files_are_small_and_documented():
    for algo in ("ppo", "sac"):
        folder = MODELS / algo
        assert (folder / "best_model.zip").stat().st_size < 3_000_000  # PPO [256, 256]: 2.1 MB
        assert (folder / "best_policy.pt").stat().st_size < 1_000_000  # weights only
        for name in (
            "config.yml",
            "args.json",
            "learning_curve.csv",
            "learning_curve.png",
            "best_policy.json",
        ):
            assert (folder / name).is_file(), folder / name


def test_shipped_ppo_plays_an_episode_through_the_evaluation_loop():
    from iacodwa_bench.evaluation import EpisodeSpec, run_episode

    ep = run_episode(EpisodeSpec("ppo", 0, {"map": "caves", "map_size": 20}))
    assert ep["policy"] == "ppo"
    assert ep["reason"] in ("goal", "collision", "timeout")
    assert isinstance(ep["success"], bool) and ep["success"] == (ep["reason"] == "goal")


# ------------------------------------------------------------------ LearnedPolicy


def test_missing_model_names_the_path(tmp_path):
    missing = tmp_path / "nope.zip"
    with pytest.raises(FileNotFoundError, match="nope.zip"):
        LearnedPolicy("ppo", model=missing)
    with pytest.raises(FileNotFoundError, match="best_model.zip"):
        LearnedPolicy("sac", model=tmp_path)  # a directory without best_model.zip


def test_unknown_algo():
    with pytest.raises(ValueError, match="valid algos: ppo, sac"):
        LearnedPolicy("dqn")


def test_run_directory_resolves_to_best_model():
    policy = LearnedPolicy("ppo", model=MODELS / "ppo")
    assert policy.path.name == "best_policy.json"  # the safe format first
    assert policy._model is None and policy._policy is None  # lazy: nothing loaded yet


def test_no_torch_on_plain_imports():
    code = (
        "import sys, iacodwa_gym, planners, planners.policies, planners.learned, "
        "iacodwa_bench.evaluation, iacodwa_bench.training, iacodwa_bench.reproduce.report\n"
        "bad = [m for m in ('torch', 'stable_baselines3') if m in sys.modules]\n"
        "assert not bad, bad"
    )
    subprocess.run([sys.executable, "-c", code], check=True, cwd=ROOT)


# ------------------------------------------------------------------ the training env


def _maps_of(env: RandomMapEnv, seed: int, n: int) -> list[tuple[str, bytes, tuple]]:
    out = []
    obs, info = env.reset(seed=seed)
    for _ in range(n):
        out.append((info["family"], info["grid"].cells.tobytes(), info["start"], obs.tobytes()))
        obs, info = env.reset()
    return out


def test_random_map_env_is_deterministic_and_randomises():
    env = RandomMapEnv(map=["caves", "rectangles"], map_size=[[20, 24], [20, 24]])
    a = _maps_of(env, 5, 6)
    b = _maps_of(env, 5, 6)
    assert a == b
    assert len({m[1] for m in a}) == 6  # a fresh map every episode
    assert {m[0] for m in a} == {"caves", "rectangles"}
    shapes = set()
    obs, info = env.reset(seed=9)
    for _ in range(8):
        shapes.add(info["grid"].cells.shape)
        assert all(20 <= s <= 24 for s in info["grid"].cells.shape)
        assert TRAIN_SEEDS[0] <= info["episode_seed"] < TRAIN_SEEDS[1]
        obs, info = env.reset()
    assert len(shapes) > 1
    assert env.observation_space.contains(obs)
    env.close()


def test_eval_seeds_are_held_apart_from_training_seeds():
    assert TRAIN_SEEDS[0] >= EVAL_SEEDS[1] or EVAL_SEEDS[0] >= TRAIN_SEEDS[1]
    env = RandomMapEnv(map="caves", seed_range=EVAL_SEEDS)
    _, info = env.reset(seed=0)
    assert EVAL_SEEDS[0] <= info["episode_seed"] < EVAL_SEEDS[1]


def test_curriculum_opens_the_maps():
    env = RandomMapEnv(map="rectangles", map_size=30)
    fractions = {}
    for level in (0.0, 1.0):
        env.set_difficulty(level)
        _, info = env.reset(seed=3)
        fractions[level] = info["grid"].cells.mean()
    assert fractions[0.0] < fractions[1.0] - 0.05
    with pytest.raises(ValueError, match="difficulty"):
        env.set_difficulty(1.5)


def test_random_map_env_rejects_bad_input():
    with pytest.raises(ValueError, match="volcano"):
        RandomMapEnv(map=["caves", "volcano"])
    with pytest.raises(ValueError, match="no_such"):
        RandomMapEnv(map="caves", no_such=1)
    with pytest.raises(ValueError, match="seed_range"):
        RandomMapEnv(map="caves", seed_range=(5, 5))
    with pytest.raises(ValueError, match="unknown argument 'bogus'"):
        RandomMapEnv(map="caves", generator_kwargs={"caves": {"bogus": 1}})


def test_fixed_map_passes_through():
    env = RandomMapEnv(map="aco_classic_20x20")
    _, info = env.reset(seed=0)
    assert info["family"] is None and info["grid"].cells.shape == (20, 20)


# ------------------------------------------------------------------ safe model files (#14)


@pytest.mark.parametrize("algo", ["ppo", "sac"])
def test_safe_format_acts_exactly_as_the_sb3_zip(algo):
    safe = LearnedPolicy(algo)
    old = LearnedPolicy(algo, model=MODELS / algo / "best_model.zip", trust=True)
    obs = _real_observations(8)
    for o in obs:
        assert np.array_equal(safe.act(o), old.act(o))
    a, _ = safe.predict(np.stack(obs))
    b, _ = old.predict(np.stack(obs))
    np.testing.assert_allclose(a, b, atol=1e-6, rtol=0)
    assert safe.observation_space == old.observation_space


def test_safe_description_names_what_rebuilds_the_policy():
    import json

    doc = json.loads((MODELS / "ppo" / "best_policy.json").read_text())
    assert doc["format"] == "iacodwa-policy" and doc["algo"] == "ppo"
    assert doc["policy_class"] == "ActorCriticPolicy"
    assert doc["observation_space"]["shape"] == [69] and doc["action_space"]["shape"] == [2]
    assert doc["policy_kwargs"]["net_arch"] == {"pi": [256, 256], "vf": [256, 256]}
    assert doc["policy_kwargs"]["activation_fn"] == "Tanh" and doc["normalisation"] is None
    prov = doc["provenance"]
    assert prov["converted_from"] == "best_model.zip" and prov["model"]["num_timesteps"] > 0
    assert prov["args.json"]["command"].startswith("python scripts/train.py")


def test_weights_are_read_with_weights_only(monkeypatch):
    import torch

    seen = {}
    real = torch.load

    def spy(*args, **kwargs):
        seen.update(kwargs)
        return real(*args, **kwargs)

    monkeypatch.setattr(torch, "load", spy)
    LearnedPolicy("sac").act(_real_observations(1)[0])
    assert seen.get("weights_only") is True


def _booby_trapped_zip(path: Path, marker: Path) -> Path:
    """An SB3-looking zip whose data would, when unpickled, create ``marker``."""
    import base64
    import json
    import pickle
    import zipfile

    class Trap:
        def __reduce__(self):
            return (open, (str(marker), "w"))

    payload = base64.b64encode(pickle.dumps(Trap())).decode()
    data = {
        "policy_class": {
            ":type:": "<class 'abc.ABCMeta'>",
            ":serialized:": payload,
            "__module__": "stable_baselines3.common.policies",
        },
        "observation_space": {":type:": "x", ":serialized:": payload},
    }
    with zipfile.ZipFile(path, "w") as z:
        z.writestr("data", json.dumps(data))
        z.writestr("policy.pth", b"")
    return path


def test_booby_trapped_zip_is_refused_and_runs_nothing(tmp_path):
    from planners.learned import ModelError

    marker = tmp_path / "pwned"
    bad = _booby_trapped_zip(tmp_path / "evil.zip", marker)
    with pytest.raises(ModelError, match="pickle.*--trust-model.*--convert"):
        LearnedPolicy("ppo", model=bad)
    assert not marker.exists()


def test_a_run_directory_with_only_a_zip_is_refused_without_trust(tmp_path):
    import shutil

    from planners.learned import ModelError

    shutil.copy(MODELS / "sac" / "best_model.zip", tmp_path / "best_model.zip")
    with pytest.raises(ModelError, match="refused"):
        LearnedPolicy("sac", model=tmp_path)
    assert LearnedPolicy("sac", model=tmp_path, trust=True).path.name == "best_model.zip"


@pytest.mark.parametrize("what", ["empty zip", "not a zip", "sac as ppo", "sac json as ppo"])
def test_bad_model_files_are_model_errors(tmp_path, what):
    import zipfile

    from planners.learned import ModelError

    if what == "empty zip":
        path = tmp_path / "e.zip"
        zipfile.ZipFile(path, "w").close()
        message = "not a stable-baselines3 model"
    elif what == "not a zip":
        path = tmp_path / "t.zip"
        path.write_text("hello")
        message = "not a stable-baselines3 model file"
    elif what == "sac as ppo":
        path = MODELS / "sac" / "best_model.zip"
        message = "holds a sac model, not a ppo model"
    else:
        path = MODELS / "sac" / "best_policy.json"
        message = "holds a 'sac' model, not a ppo model"
    for trust in (False, True):
        with pytest.raises(ModelError, match=message):
            LearnedPolicy("ppo", model=path, trust=trust)


def test_tampered_weights_are_refused(tmp_path):
    import shutil

    from planners.learned import ModelError

    for name in ("best_policy.json", "best_policy.pt"):
        shutil.copy(MODELS / "ppo" / name, tmp_path / name)
    with (tmp_path / "best_policy.pt").open("ab") as f:
        f.write(b"x")
    policy = LearnedPolicy("ppo", model=tmp_path)
    with pytest.raises(ModelError, match="SHA-256"):
        policy.act(_real_observations(1)[0])


def test_convert_model_needs_trust_and_round_trips(tmp_path):
    import shutil

    from iacodwa_bench.training import convert_model
    from planners.learned import ModelError

    shutil.copy(MODELS / "ppo" / "best_model.zip", tmp_path / "m.zip")
    with pytest.raises(ModelError, match="refused"):
        convert_model(tmp_path / "m.zip", "ppo")
    out = convert_model(tmp_path / "m.zip", "ppo", trust=True)
    assert out == tmp_path / "m.json" and (tmp_path / "m.pt").is_file()
    o = _real_observations(1)[0]
    assert np.array_equal(LearnedPolicy("ppo", model=out).act(o), LearnedPolicy("ppo").act(o))
