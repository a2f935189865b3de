"""The training configuration: rl-zoo3 style hyperparameters (YAML keyed by env id) validated
into a :class:`TrainConfig` (:func:`load_config`, :func:`parse_config`), and the training env's
keywords (:func:`parse_env_kwargs`, :func:`check_env_kwargs`). The shipped configs are package
data: ``iacodwa_bench/configs/<name>.yml`` (``DEFAULT_CONFIG_DIR``). The run itself:
:mod:`iacodwa_bench.training`.
"""

from __future__ import annotations

import inspect
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from importlib.resources import files
from pathlib import Path
from typing import Any

import yaml

from iacodwa_bench.cli import parse_key_values
from iacodwa_gym.registration import ENV_ID
from iacodwa_gym.validation import ConfigError, reject_unknown
from iacodwa_gym.wrappers import RandomMapEnv
from planners.guidance import GuidanceConfig
from planners.learned import algo_class, check_algo

__all__ = [
    "DEFAULT_CONFIG_DIR",
    "META_KEYS",
    "ConfigError",
    "TrainConfig",
    "check_env_kwargs",
    "load_config",
    "parse_config",
    "parse_env_kwargs",
    "with_overrides",
]

DEFAULT_CONFIG_DIR = Path(str(files("iacodwa_bench") / "configs"))

# --------------------------------------------------------------------------------------------
# Configuration.

#: Keys of an iacodwa_bench/configs/<algo>.yml entry that are not algorithm constructor arguments.
META_KEYS: dict[str, str] = {
    "n_timesteps": "total environment steps (int > 0)",
    "policy": "SB3 policy name: MlpPolicy or MultiInputPolicy (recurrent-ppo: MlpLstmPolicy)",
    "n_envs": "parallel training envs (int > 0)",
    "vec_env": "subproc or dummy",
    "env_kwargs": "IndoorAGV-v0 keywords for training (map may be 'mixed' or a list)",
    "eval_env_kwargs": "overrides of env_kwargs for the periodic evaluation",
    "eval_freq": "evaluate every this many steps (total over all envs)",
    "n_eval_episodes": "episodes per evaluation",
    "checkpoint_freq": "save a checkpoint every this many steps (total over all envs)",
    "curriculum": "{start: d0, end: d1, fraction: f}: difficulty from d0 to d1 over f of the run",
    "guidance": "{n_waypoints, spacing, window}: the guided observation (ppo-guided,"
    " planners.guidance), or null",
}
REQUIRED_KEYS: tuple[str, ...] = ("n_timesteps", "policy")
#: The SB3 policy names a config may give, per algo.
POLICY_NAMES: dict[str, tuple[str, ...]] = {
    "ppo": ("MlpPolicy", "MultiInputPolicy"),
    "sac": ("MlpPolicy", "MultiInputPolicy"),
    "recurrent-ppo": ("MlpLstmPolicy", "MultiInputLstmPolicy"),
}
# constructor arguments the training script sets itself
_RESERVED = {
    "self",
    "policy",
    "env",
    "verbose",
    "seed",
    "tensorboard_log",
    "device",
    "_init_setup_model",
}
_ACTIVATIONS = ("tanh", "relu", "elu", "leaky_relu", "gelu", "silu")


@dataclass(frozen=True)
class TrainConfig:
    """One validated iacodwa_bench/configs/<algo>.yml entry.

    Attributes:
        algo: one of ``planners.learned.ALGOS``.
        env_id: the entry's key.
        n_timesteps: total environment steps.
        policy: SB3 policy name.
        n_envs: parallel training envs.
        vec_env: ``"subproc"`` or ``"dummy"``.
        env_kwargs: training env keywords.
        eval_env_kwargs: overrides for the evaluation env.
        eval_freq: steps between evaluations (total over all envs).
        n_eval_episodes: episodes per evaluation.
        checkpoint_freq: steps between checkpoints (total over all envs).
        curriculum: ``{"start", "end", "fraction"}`` or None.
        guidance: the :class:`planners.guidance.GuidanceConfig` mapping: the envs are
            wrapped in :class:`planners.guidance.GuidedObservation` (``ppo-guided``); None:
            the env's observation as it is.
        hyperparams: the algorithm's constructor arguments, as in the YAML.
    """

    algo: str
    env_id: str
    n_timesteps: int
    policy: str
    n_envs: int = 2
    vec_env: str = "subproc"
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    eval_env_kwargs: dict[str, Any] = field(default_factory=dict)
    eval_freq: int = 10_000
    n_eval_episodes: int = 20
    checkpoint_freq: int = 50_000
    curriculum: dict[str, float] | None = None
    guidance: dict[str, Any] | None = None
    hyperparams: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """The entry as YAML would hold it (meta keys and hyperparameters in one mapping)."""
        doc: dict[str, Any] = {
            "n_timesteps": self.n_timesteps,
            "policy": self.policy,
            "n_envs": self.n_envs,
            "vec_env": self.vec_env,
            "env_kwargs": self.env_kwargs,
            "eval_env_kwargs": self.eval_env_kwargs,
            "eval_freq": self.eval_freq,
            "n_eval_episodes": self.n_eval_episodes,
            "checkpoint_freq": self.checkpoint_freq,
        }
        if self.curriculum is not None:
            doc["curriculum"] = self.curriculum
        if self.guidance is not None:
            doc["guidance"] = self.guidance
        doc.update(self.hyperparams)
        return {self.env_id: doc}


def _positive_int(value: Any, name: str, where: str) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or value != int(value):
        raise ConfigError(f"{where}: {name} must be a positive integer, got {value!r}")
    if int(value) < 1:
        raise ConfigError(f"{where}: {name} must be a positive integer, got {value!r}")
    return int(value)


def parse_config(
    entry: Mapping[str, Any], algo: str, env_id: str = ENV_ID, where: str = "config"
) -> TrainConfig:
    """Validate one config entry (the mapping under the env id).

    Raises:
        ConfigError: a missing required key, an unknown key (naming the valid ones), or a value
            of the wrong type.
    """
    check_algo(algo)
    if not isinstance(entry, Mapping):
        raise ConfigError(f"{where}: the entry for {env_id!r} must be a mapping")
    cls_params = set(inspect.signature(algo_class(algo).__init__).parameters) - _RESERVED
    valid = set(META_KEYS) | cls_params
    reject_unknown(f"{where} ({algo})", sorted(entry), sorted(valid))
    missing = [k for k in REQUIRED_KEYS if k not in entry]
    if missing:
        raise ConfigError(f"{where}: missing required key(s) {', '.join(map(repr, missing))}")
    policy = entry["policy"]
    valid = POLICY_NAMES[algo]
    if policy not in valid:
        names = " or ".join(valid)
        raise ConfigError(f"{where}: policy must be {names} for {algo}, got {policy!r}")
    vec_env = entry.get("vec_env", "subproc")
    if vec_env not in ("subproc", "dummy"):
        raise ConfigError(f"{where}: vec_env must be 'subproc' or 'dummy', got {vec_env!r}")
    for key in ("env_kwargs", "eval_env_kwargs"):
        if not isinstance(entry.get(key, {}), Mapping):
            raise ConfigError(f"{where}: {key} must be a mapping, got {entry[key]!r}")
    curriculum = entry.get("curriculum")
    if curriculum is not None:
        curriculum = _parse_curriculum(curriculum, where)
    guidance = entry.get("guidance")
    if guidance is not None:
        guidance = GuidanceConfig.from_dict(guidance, f"{where}: guidance").to_dict()
        if policy != "MlpPolicy":
            raise ConfigError(f"{where}: guidance needs policy MlpPolicy (the flat observation)")
    hyper = {k: v for k, v in entry.items() if k not in META_KEYS}
    algo_kwargs(hyper, where)  # type-check now, build objects later
    return TrainConfig(
        algo=algo,
        env_id=env_id,
        n_timesteps=_positive_int(entry["n_timesteps"], "n_timesteps", where),
        policy=policy,
        n_envs=_positive_int(entry.get("n_envs", 2), "n_envs", where),
        vec_env=vec_env,
        env_kwargs=dict(entry.get("env_kwargs", {})),
        eval_env_kwargs=dict(entry.get("eval_env_kwargs", {})),
        eval_freq=_positive_int(entry.get("eval_freq", 10_000), "eval_freq", where),
        n_eval_episodes=_positive_int(entry.get("n_eval_episodes", 20), "n_eval_episodes", where),
        checkpoint_freq=_positive_int(
            entry.get("checkpoint_freq", 50_000), "checkpoint_freq", where
        ),
        curriculum=curriculum,
        guidance=guidance,
        hyperparams=hyper,
    )


def _parse_curriculum(value: Any, where: str) -> dict[str, float]:
    keys = {"start", "end", "fraction"}
    if not isinstance(value, Mapping) or set(value) - keys:
        raise ConfigError(f"{where}: curriculum must be a mapping with keys {sorted(keys)}")
    out = {"start": 0.0, "end": 1.0, "fraction": 0.5}
    for k, v in value.items():
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not 0.0 <= v <= 1.0:
            raise ConfigError(f"{where}: curriculum.{k} must be a number in [0, 1], got {v!r}")
        out[k] = float(v)
    if out["fraction"] <= 0.0:
        raise ConfigError(f"{where}: curriculum.fraction must be > 0")
    return out


def _schedule(value: Any, name: str, where: str) -> Any:
    """A float, or ``"lin_<float>"`` for a linear decay to 0 (rl-zoo3 style, parsed by float())."""
    if isinstance(value, str) and value.startswith("lin_"):
        try:
            start = float(value[4:])
        except ValueError:
            raise ConfigError(f"{where}: {name}: bad linear schedule {value!r}") from None

        def linear(progress_remaining: float) -> float:
            return progress_remaining * start

        return linear
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(
            f"{where}: {name} must be a number or 'lin_<number>', got {value!r} "
            "(YAML reads 3e-4 as a string: write 3.0e-4)"
        )
    return float(value)


def algo_kwargs(hyper: Mapping[str, Any], where: str) -> dict[str, Any]:
    """YAML values -> constructor arguments (activation names -> torch classes, schedules)."""
    kwargs = dict(hyper)
    for key in ("learning_rate", "clip_range"):
        if key in kwargs:
            kwargs[key] = _schedule(kwargs[key], key, where)
    if isinstance(kwargs.get("train_freq"), list):
        kwargs["train_freq"] = tuple(kwargs["train_freq"])
    pk = kwargs.get("policy_kwargs")
    if pk is not None:
        if not isinstance(pk, Mapping):
            raise ConfigError(f"{where}: policy_kwargs must be a mapping, got {pk!r}")
        pk = dict(pk)
        act = pk.get("activation_fn")
        if act is not None:
            if act not in _ACTIVATIONS:
                raise ConfigError(
                    f"{where}: policy_kwargs.activation_fn {act!r} unknown; "
                    f"valid: {', '.join(_ACTIVATIONS)}"
                )
            import torch.nn as nn

            pk["activation_fn"] = {
                "tanh": nn.Tanh,
                "relu": nn.ReLU,
                "elu": nn.ELU,
                "leaky_relu": nn.LeakyReLU,
                "gelu": nn.GELU,
                "silu": nn.SiLU,
            }[act]
        kwargs["policy_kwargs"] = pk
    return kwargs


def load_config(algo: str, path: str | Path | None = None, env_id: str = ENV_ID) -> TrainConfig:
    """Read and validate the shipped ``iacodwa_bench/configs/<algo>.yml`` (or ``path``), the
    entry keyed by ``env_id``.

    Raises:
        FileNotFoundError: the file does not exist.
        ConfigError: bad YAML, no entry for ``env_id``, or a bad entry (see ``parse_config``).
    """
    check_algo(algo)
    path = Path(path) if path is not None else DEFAULT_CONFIG_DIR / f"{algo}.yml"
    if not path.is_file():
        raise FileNotFoundError(f"config file not found: {path}")
    try:
        doc = yaml.safe_load(path.read_text())
    except yaml.YAMLError as err:
        raise ConfigError(f"{path}: not valid YAML: {err}") from None
    if not isinstance(doc, Mapping) or env_id not in doc:
        keys = ", ".join(map(str, doc)) if isinstance(doc, Mapping) else "none"
        raise ConfigError(f"{path}: missing config key {env_id!r} (entries: {keys})")
    return parse_config(doc[env_id], algo, env_id, where=f"{path} [{env_id}]")


def parse_env_kwargs(pairs: Sequence[str]) -> dict[str, Any]:
    """``["map=caves", "map_size=20"]`` -> ``{"map": "caves", "map_size": 20}`` (YAML values).

    Raises:
        ValueError: a pair without ``=``, an empty key, or a value YAML cannot read.
    """
    return parse_key_values(pairs, option="--env-kwargs")


def check_env_kwargs(env_kwargs: Mapping[str, Any]) -> None:
    """Build the training env once and reset it, so that the env validates every keyword.

    Raises:
        ValueError / TypeError: what the env raised, naming the bad keyword.
    """
    env = RandomMapEnv(**env_kwargs)
    try:
        env.reset(seed=0)
    finally:
        env.close()


def with_overrides(cfg: TrainConfig, **changes: Any) -> TrainConfig:
    """A copy of ``cfg`` with fields replaced (None values are ignored)."""
    return replace(cfg, **{k: v for k, v in changes.items() if v is not None})
