"""Learned baselines: a PPO or SAC model (stable-baselines3) trained on IndoorAGV-v0, played
as a :class:`planners.policy.Policy` (``LearnedPolicy``).

torch and SB3 are imported only when a model is loaded (``import planners`` never pulls them
in). The training itself is the harness's (``iacodwa_bench.training``, ``scripts/train.py``).

Model files. ``LearnedPolicy("ppo")`` loads the shipped ``planners/models/ppo/best_model.zip``
(package data, ``DEFAULT_MODEL_DIR``); ``model=`` may name a ``.zip`` file or a run directory
holding ``best_model.zip``. See docs/RL.md.
"""

from __future__ import annotations

from importlib.resources import files
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from planners.policy import Policy

ALGOS: tuple[str, ...] = ("ppo", "sac")
#: The shipped models: ``planners/models/<algo>/`` (package data).
DEFAULT_MODEL_DIR = Path(str(files("planners") / "models"))
MODEL_FILE = "best_model.zip"


def check_algo(algo: str) -> str:
    """``algo`` if it is one of ``ALGOS``.

    Raises:
        ValueError: naming the valid algos.
    """
    if algo not in ALGOS:
        raise ValueError(f"unknown algo {algo!r}; valid algos: {', '.join(ALGOS)}")
    return algo


def algo_class(algo: str) -> Any:
    """The SB3 class of ``algo`` (imported here, on first use: SB3 pulls in torch)."""
    check_algo(algo)
    from stable_baselines3 import PPO, SAC

    return {"ppo": PPO, "sac": SAC}[algo]


def default_model_path(algo: str) -> Path:
    """The shipped model of ``algo``: ``planners/models/<algo>/best_model.zip``."""
    return DEFAULT_MODEL_DIR / check_algo(algo) / MODEL_FILE


def resolve_model_path(algo: str, model: str | Path | None) -> Path:
    """The model file for ``model`` (None: the shipped one; a directory: its best_model.zip).

    Raises:
        FileNotFoundError: naming the path looked for, when it does not exist.
    """
    path = default_model_path(algo) if model is None else Path(model)
    if path.is_dir():
        path = path / MODEL_FILE
    if not path.is_file():
        hint = "" if model is not None else f" (train one: python scripts/train.py --algo {algo})"
        raise FileNotFoundError(f"{algo} model file not found: {path}{hint}")
    return path


class LearnedPolicy(Policy):
    """A trained SB3 model as a policy: ``act(obs)`` is ``model.predict(obs, deterministic)``.

    The file is checked when the policy is built (a clear ``FileNotFoundError`` naming the path);
    the model itself, and torch with it, is loaded on first use.

    Args:
        algo: ``"ppo"`` or ``"sac"``.
        model: path to a ``.zip`` saved by SB3, or a run directory with ``best_model.zip``;
            None loads the shipped ``planners/models/<algo>/best_model.zip``.
        seed: kept for the ``Policy`` interface (deterministic actions use no randomness).
        deterministic: act with the mean action (True) or sample from the policy.
        device: torch device to load the model on.
        **load_kwargs: passed on to ``PPO.load`` / ``SAC.load``.
    """

    def __init__(
        self,
        algo: str,
        model: str | Path | None = None,
        seed: int | None = None,
        deterministic: bool = True,
        device: str = "cpu",
        **load_kwargs: Any,
    ) -> None:
        super().__init__(seed=seed)
        self.algo = check_algo(algo)
        self.path = resolve_model_path(algo, model)
        self.deterministic = bool(deterministic)
        self.device = device
        self.load_kwargs = load_kwargs
        self._model: Any = None

    @property
    def model(self) -> Any:
        """The SB3 model, loaded on first access."""
        if self._model is None:
            cls = algo_class(self.algo)
            self._model = cls.load(str(self.path), device=self.device, **self.load_kwargs)
            if self.seed is not None:
                self._model.set_random_seed(self.seed)
        return self._model

    @property
    def observation_space(self) -> gym.Space:
        """The observation space the model was trained on."""
        return self.model.observation_space

    def act(self, obs: Any) -> np.ndarray:
        """The model's action in ``[-1, 1]^2`` for one observation."""
        action, _ = self.model.predict(obs, deterministic=self.deterministic)
        return np.clip(np.asarray(action, dtype=np.float32), -1.0, 1.0)

    def predict(
        self,
        observation: Any,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        """SB3-style; a batch (as from a VecEnv) goes to the model in one call."""
        action, state = self.model.predict(
            observation, state=state, episode_start=episode_start, deterministic=deterministic
        )
        return np.clip(np.asarray(action, dtype=np.float32), -1.0, 1.0), state
