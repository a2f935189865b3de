"""Learned baselines: a PPO or SAC model (stable-baselines3), or a RecurrentPPO one (sb3-contrib,
an LSTM policy), trained on IndoorAGV-v0, played as a :class:`planners.policy.Policy`
(``LearnedPolicy``).

torch, SB3 and sb3-contrib are imported only when a model is loaded (``import planners`` never
pulls them in). The training itself is the harness's (``iacodwa_bench.training``,
``scripts/train.py``).

Model files (docs/RL.md, docs/RELIABILITY.md). An SB3 ``.zip`` holds pickled objects (its
``data`` entry), and unpickling a stranger's file can run any code; so the models are kept in
a safe format of our own, a pair of files:

* ``<name>.json``: the description (``algo``, the SB3 policy class, the observation and action
  spaces with their bounds, the policy keywords: ``net_arch``, the activation, ...; the
  normalisation, none for our runs; the weights' SHA-256 and the training provenance);
* ``<name>.pt``: the policy's ``state_dict``, written by ``torch.save`` and read only with
  ``torch.load(..., weights_only=True)`` (tensors, nothing callable).

``LearnedPolicy("ppo")`` loads the shipped ``planners/models/ppo/best_policy.json`` (package
data, ``DEFAULT_MODEL_DIR``); ``model=`` may name a ``.json`` file, a run directory holding
``best_policy.json`` (or ``best_model.zip``) or an SB3 ``.zip``. An SB3 ``.zip`` loads only
with ``trust=True`` (``--trust-model`` on the command line); otherwise it is refused with a
``ModelError`` saying why and how to convert it (:func:`export_policy`,
``python scripts/train.py --algo ALGO --convert FILE.zip --trust-model``).
"""

from __future__ import annotations

import hashlib
import json
import math
import zipfile
from importlib.resources import files
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from iacodwa_gym.validation import ConfigError
from planners.guidance import Guidance, GuidanceConfig, guided_observation
from planners.policy import Policy

ALGOS: tuple[str, ...] = ("ppo", "sac", "recurrent-ppo")
#: The algos whose policy keeps a state across the steps of an episode (an LSTM's).
RECURRENT_ALGOS: tuple[str, ...] = ("recurrent-ppo",)
#: The shipped guided model's folder under ``DEFAULT_MODEL_DIR`` (a PPO model).
GUIDED_MODEL = "ppo-guided"
#: The shipped models: ``planners/models/<algo>/`` (package data).
DEFAULT_MODEL_DIR = Path(str(files("planners") / "models"))
MODEL_FILE = "best_model.zip"  # what SB3's EvalCallback writes in a run directory
SAFE_FILE = "best_policy.json"  # the safe description; its weights: best_policy.pt
FORMAT = "iacodwa-policy"
FORMAT_VERSION = 1
#: The SB3 policy classes a description may name, per algo (``module``, class name).
POLICY_CLASSES: dict[str, dict[str, tuple[str, str]]] = {
    "ppo": {
        "ActorCriticPolicy": ("stable_baselines3.common.policies", "ActorCriticPolicy"),
        "MultiInputActorCriticPolicy": (
            "stable_baselines3.common.policies",
            "MultiInputActorCriticPolicy",
        ),
    },
    "sac": {
        "SACPolicy": ("stable_baselines3.sac.policies", "SACPolicy"),
        "MultiInputPolicy": ("stable_baselines3.sac.policies", "MultiInputPolicy"),
    },
    "recurrent-ppo": {
        "RecurrentActorCriticPolicy": (
            "sb3_contrib.common.recurrent.policies",
            "RecurrentActorCriticPolicy",
        ),
    },
}
#: The module of the policy class in an SB3 zip's ``data``, per algo.
_ZIP_POLICY_MODULES = {
    "ppo": "stable_baselines3.common.policies",
    "sac": "stable_baselines3.sac.policies",
    "recurrent-ppo": "sb3_contrib.common.recurrent.policies",
}
#: Classes a description may name in the policy keywords, by keyword (looked up by name).
_CLASS_KEYWORDS: dict[str, tuple[str, tuple[str, ...]]] = {
    "activation_fn": (
        "torch.nn",
        ("ReLU", "Tanh", "ELU", "LeakyReLU", "GELU", "SiLU", "Sigmoid", "Identity", "Softplus"),
    ),
    "features_extractor_class": (
        "stable_baselines3.common.torch_layers",
        ("FlattenExtractor", "CombinedExtractor", "NatureCNN"),
    ),
    "optimizer_class": ("torch.optim", ("Adam", "AdamW", "SGD", "RMSprop")),
}
_DROPPED_KEYWORDS = ("lr_schedule",)  # rebuilt: a prediction needs no learning rate


class ModelError(ValueError):
    """A model file that cannot be used: refused (not trusted), malformed, or for another
    algorithm or observation. The message names the file."""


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
    if algo == "recurrent-ppo":
        try:
            from sb3_contrib import RecurrentPPO
        except ImportError:
            raise ModuleNotFoundError(
                "recurrent-ppo needs sb3-contrib: python -m pip install -e '.[rl]'"
            ) from None
        return RecurrentPPO
    from stable_baselines3 import PPO, SAC

    return {"ppo": PPO, "sac": SAC}[algo]


def default_model_path(algo: str) -> Path:
    """The shipped model of ``algo``: ``planners/models/<algo>/best_policy.json``."""
    return DEFAULT_MODEL_DIR / check_algo(algo) / SAFE_FILE


def resolve_model_path(algo: str, model: str | Path | None) -> Path:
    """The model file for ``model`` (None: the shipped one; a directory: its
    ``best_policy.json``, else its ``best_model.zip``).

    Raises:
        FileNotFoundError: naming the path looked for, when it does not exist.
    """
    path = default_model_path(algo) if model is None else Path(model)
    if path.is_dir():
        path = path / SAFE_FILE if (path / SAFE_FILE).is_file() else path / MODEL_FILE
    if not path.is_file():
        hint = "" if model is not None else f" (train one: python scripts/train.py --algo {algo})"
        raise FileNotFoundError(f"{algo} model file not found: {path}{hint}")
    return path


def weights_path(json_path: str | Path) -> Path:
    """The weights file beside a description: ``X.json`` -> ``X.pt``."""
    return Path(json_path).with_suffix(".pt")


def convert_hint(algo: str, path: str | Path) -> str:
    """The command that converts an SB3 zip into the safe format."""
    return (
        f"python scripts/train.py --algo {algo} --convert {path} --trust-model"
        f" --out {Path(path).parent}"
    )


# --------------------------------------------------------------------- SB3 zips (inspected)
def inspect_sb3_zip(path: str | Path, algo: str) -> dict[str, Any]:
    """Check an SB3 ``.zip`` without unpickling anything: a zip archive with the ``data``
    (JSON) and ``policy.pth`` entries whose policy class belongs to ``algo``.

    Returns:
        the plain (not pickled) entries of ``data``: ``num_timesteps``, ``seed``, ...

    Raises:
        ModelError: naming the file and what is wrong.
    """
    path = Path(path)
    where = f"{algo} model {path}"
    try:
        with zipfile.ZipFile(path) as z:
            names = set(z.namelist())
            missing = [n for n in ("data", "policy.pth") if n not in names]
            if missing:
                raise ModelError(
                    f"{where}: not a stable-baselines3 model (no {' or '.join(missing)} entry)"
                )
            info = z.getinfo("data")
            if info.file_size > 16 * 2**20:
                raise ModelError(f"{where}: its data entry is too large ({info.file_size} bytes)")
            data = json.loads(z.read("data").decode("utf-8"))
    except ModelError:
        raise
    except (zipfile.BadZipFile, OSError, UnicodeDecodeError, ValueError, RuntimeError) as err:
        raise ModelError(f"{where}: not a stable-baselines3 model file: {err}") from None
    if not isinstance(data, dict):
        raise ModelError(f"{where}: not a stable-baselines3 model (data is not a JSON object)")
    cls = data.get("policy_class")
    module = cls.get("__module__") if isinstance(cls, dict) else None
    if module != _ZIP_POLICY_MODULES[algo]:
        other = [a for a, m in _ZIP_POLICY_MODULES.items() if m == module]
        what = f"a {other[0]} model" if other else f"policy class module {module!r}"
        raise ModelError(f"{where}: the file holds {what}, not a {algo} model")
    return {k: v for k, v in data.items() if isinstance(v, (int, float, str, bool, type(None)))}


def refuse_untrusted_zip(path: str | Path, algo: str) -> None:
    """Raise the ``ModelError`` for an SB3 zip loaded without trust (why, and how)."""
    raise ModelError(
        f"{algo} model {path}: refused: an SB3 .zip holds pickled Python objects, and"
        " unpickling a file can run any code. Load it only if you trust its source"
        f" (--trust-model, or LearnedPolicy(..., trust=True)), or convert it once to the safe"
        f" format: {convert_hint(algo, path)}"
    )


# --------------------------------------------------------------------- the safe format
def _space_to_json(space: gym.Space) -> dict[str, Any]:
    if isinstance(space, gym.spaces.Box):

        def num(a: np.ndarray) -> list[Any]:
            return [
                float(v) if math.isfinite(v) else ("inf" if v > 0 else "-inf") for v in a.ravel()
            ]

        return {
            "type": "Box",
            "shape": list(space.shape),
            "dtype": str(space.dtype),
            "low": num(space.low),
            "high": num(space.high),
        }
    if isinstance(space, gym.spaces.Dict):
        return {"type": "Dict", "spaces": {k: _space_to_json(v) for k, v in space.spaces.items()}}
    raise ModelError(f"cannot describe a {type(space).__name__} space (only Box and Dict)")


def _space_from_json(doc: Any, where: str) -> gym.Space:
    if not isinstance(doc, dict) or doc.get("type") not in ("Box", "Dict"):
        raise ModelError(f"{where}: a space must be a Box or Dict description, got {doc!r:.80}")
    if doc["type"] == "Dict":
        sub = doc.get("spaces")
        if not isinstance(sub, dict):
            raise ModelError(f"{where}: a Dict space needs 'spaces'")
        return gym.spaces.Dict({str(k): _space_from_json(v, where) for k, v in sub.items()})
    try:
        shape = tuple(int(n) for n in doc["shape"])
        dtype = np.dtype(str(doc["dtype"]))
        if dtype.kind != "f":
            raise ValueError(f"dtype {dtype} is not a float type")
        low = np.array([float(v) for v in doc["low"]], dtype=dtype).reshape(shape)
        high = np.array([float(v) for v in doc["high"]], dtype=dtype).reshape(shape)
        return gym.spaces.Box(low=low, high=high, shape=shape, dtype=dtype)
    except (KeyError, TypeError, ValueError) as err:
        raise ModelError(f"{where}: malformed Box space: {err}") from None


def _kwargs_to_json(kwargs: dict[str, Any]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in kwargs.items():
        if key in _DROPPED_KEYWORDS or key in ("observation_space", "action_space"):
            continue
        if key in _CLASS_KEYWORDS:
            names = _CLASS_KEYWORDS[key][1]
            if getattr(value, "__name__", None) not in names:
                raise ModelError(f"policy keyword {key}={value!r} is not one of {', '.join(names)}")
            out[key] = value.__name__
            continue
        try:
            json.dumps(value, allow_nan=False)
        except (TypeError, ValueError):
            raise ModelError(f"policy keyword {key}={value!r} cannot be written as JSON") from None
        out[key] = value
    return out


def _kwargs_from_json(doc: Any, where: str) -> dict[str, Any]:
    import importlib

    if not isinstance(doc, dict):
        raise ModelError(f"{where}: policy_kwargs must be a JSON object")
    out = dict(doc)
    for key, (module, names) in _CLASS_KEYWORDS.items():
        if key in out:
            if out[key] not in names:
                raise ModelError(f"{where}: {key} {out[key]!r} is not one of {', '.join(names)}")
            out[key] = getattr(importlib.import_module(module), out[key])
    return out


#: RecurrentActorCriticPolicy keywords that its ``_get_constructor_parameters`` leaves out
#: (sb3-contrib 2.x); taken from the model's ``policy_kwargs`` instead.
_LSTM_KEYWORDS = ("lstm_hidden_size", "n_lstm_layers", "shared_lstm", "enable_critic_lstm")


def _constructor_kwargs(model: Any) -> dict[str, Any]:
    """What rebuilds ``model.policy``: SB3's constructor parameters, plus the LSTM's sizes for
    a recurrent policy (refused when it was built with ``lstm_kwargs``, which the safe format
    does not describe)."""
    kwargs = dict(model.policy._get_constructor_parameters())
    if hasattr(model.policy, "lstm_actor"):
        given = dict(getattr(model, "policy_kwargs", None) or {})
        if given.get("lstm_kwargs"):
            raise ModelError("cannot export a recurrent policy built with lstm_kwargs")
        kwargs.update({k: given[k] for k in _LSTM_KEYWORDS if k in given})
    return kwargs


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def export_policy(
    model: Any,
    algo: str,
    json_path: str | Path,
    provenance: dict[str, Any] | None = None,
    guidance: dict[str, Any] | None = None,
) -> Path:
    """Write the policy of a loaded SB3 ``model`` in the safe format: ``json_path`` and its
    ``.pt`` weights beside it (see the module docstring). Returns ``json_path``.

    ``guidance``: the :class:`planners.guidance.GuidanceConfig` mapping of a model trained on
    the guided observation (``ppo-guided``), written as the description's ``guidance`` (None:
    the plain observation, ``"guidance": null``)."""
    import torch

    check_algo(algo)
    if guidance is not None:
        guidance = GuidanceConfig.from_dict(guidance).to_dict()
    policy = model.policy
    name = type(policy).__name__
    if name not in POLICY_CLASSES[algo]:
        raise ModelError(f"cannot export a {name} policy as {algo}")
    json_path = Path(json_path)
    pt = weights_path(json_path)
    json_path.parent.mkdir(parents=True, exist_ok=True)
    state = {k: v.detach().cpu().clone() for k, v in policy.state_dict().items()}
    torch.save(state, pt)
    doc = {
        "format": FORMAT,
        "version": FORMAT_VERSION,
        "algo": algo,
        "policy_class": name,
        "observation_space": _space_to_json(policy.observation_space),
        "action_space": _space_to_json(policy.action_space),
        "policy_kwargs": _kwargs_to_json(_constructor_kwargs(model)),
        "normalisation": None,  # our runs use no VecNormalize: observations are in [0, 1]/[-1, 1]
        "guidance": guidance,
        "weights": pt.name,
        "weights_sha256": _sha256(pt),
        "provenance": provenance or {},
    }
    json_path.write_text(json.dumps(doc, indent=1, allow_nan=False) + "\n")
    return json_path


def read_description(path: str | Path, algo: str) -> dict[str, Any]:
    """The checked JSON description of a safe model file (no torch needed).

    Raises:
        ModelError: naming the file: not JSON, another format or algo, missing weights.
    """
    path = Path(path)
    where = f"{algo} model {path}"
    try:
        if path.stat().st_size > 16 * 2**20:
            raise ModelError(f"{where}: too large for a model description")
        doc = json.loads(path.read_text(encoding="utf-8"))
    except ModelError:
        raise
    except (OSError, UnicodeDecodeError, ValueError) as err:
        raise ModelError(f"{where}: not a model description (JSON): {err}") from None
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        raise ModelError(f'{where}: not an {FORMAT} description (no "format": "{FORMAT}")')
    if doc.get("version") != FORMAT_VERSION:
        raise ModelError(f"{where}: format version {doc.get('version')!r} is not {FORMAT_VERSION}")
    if doc.get("algo") != algo:
        raise ModelError(f"{where}: the file holds a {doc.get('algo')!r} model, not a {algo} model")
    if doc.get("policy_class") not in POLICY_CLASSES[algo]:
        raise ModelError(
            f"{where}: policy class {doc.get('policy_class')!r} is not one of"
            f" {', '.join(POLICY_CLASSES[algo])}"
        )
    if doc.get("normalisation") is not None:
        raise ModelError(f"{where}: observation normalisation is not supported")
    if doc.get("guidance") is not None:
        try:
            GuidanceConfig.from_dict(doc["guidance"], f"{where}: guidance")
        except ConfigError as err:
            raise ModelError(str(err)) from None
    if not weights_path(path).is_file():
        raise ModelError(f"{where}: its weights file {weights_path(path)} was not found")
    return doc


def load_safe_policy(path: str | Path, algo: str, device: str = "cpu") -> Any:
    """The SB3 policy (``torch.nn.Module``) rebuilt from a safe description, its weights read
    with ``torch.load(..., weights_only=True)`` and checked against their SHA-256."""
    import importlib

    import torch

    path = Path(path)
    where = f"{algo} model {path}"
    doc = read_description(path, algo)
    obs_space = _space_from_json(doc.get("observation_space"), where)
    act_space = _space_from_json(doc.get("action_space"), where)
    kwargs = _kwargs_from_json(doc.get("policy_kwargs", {}), where)
    pt = weights_path(path)
    if doc.get("weights_sha256") != _sha256(pt):
        raise ModelError(f"{where}: the weights {pt} do not match the description's SHA-256")
    module, cls_name = POLICY_CLASSES[algo][doc["policy_class"]]
    cls = getattr(importlib.import_module(module), cls_name)
    try:
        policy = cls(obs_space, act_space, lambda _: 0.0, **kwargs)
        state = torch.load(pt, map_location=device, weights_only=True)
        policy.load_state_dict(state, strict=True)
    except (TypeError, ValueError, RuntimeError, KeyError, OSError) as err:
        msg = str(err).strip().splitlines()[0] if str(err).strip() else type(err).__name__
        raise ModelError(f"{where}: cannot rebuild the policy: {msg}") from None
    policy = policy.to(device)
    policy.set_training_mode(False)
    return policy


class LearnedPolicy(Policy):
    """A trained SB3 policy: ``act(obs)`` is ``policy.predict(obs, deterministic)``; for a
    recurrent model (``recurrent-ppo``) the LSTM state is carried from step to step and
    started afresh by ``reset`` (SB3's ``episode_start``).

    The file is checked when the policy is built (a clear ``FileNotFoundError`` naming the
    path; a ``ModelError`` for a malformed description, another algo's model, or an SB3 zip
    without ``trust``); the weights, and torch with them, are loaded on first use.

    Args:
        algo: ``"ppo"``, ``"sac"`` or ``"recurrent-ppo"``.
        model: a safe description ``.json`` (weights in the ``.pt`` beside it), a run
            directory with ``best_policy.json`` (or ``best_model.zip``), or an SB3 ``.zip``
            (only with ``trust=True``); None loads the shipped
            ``planners/models/<algo>/best_policy.json``.
        seed: seeds the sampling of ``deterministic=False`` actions (SB3's
            ``set_random_seed``).
        deterministic: act with the mean action (True) or sample from the policy.
        device: torch device to load the model on.
        trust: allow an SB3 ``.zip`` (unpickling it can run code: trust its source).
        **load_kwargs: passed on to ``PPO.load`` / ``SAC.load`` (SB3 zips only).
    """

    #: Whether the model reads the guided observation (:class:`GuidedPolicy`).
    guided = False

    def __init__(
        self,
        algo: str,
        model: str | Path | None = None,
        seed: int | None = None,
        deterministic: bool = True,
        device: str = "cpu",
        trust: bool = False,
        **load_kwargs: Any,
    ) -> None:
        super().__init__(seed=seed)
        self.algo = check_algo(algo)
        self.path = resolve_model_path(algo, model)
        self.deterministic = bool(deterministic)
        self.device = device
        self.trust = bool(trust)
        self.load_kwargs = load_kwargs
        self.is_zip = self.path.suffix.lower() == ".zip"
        self._description: dict[str, Any] | None = None
        if self.is_zip:
            inspect_sb3_zip(self.path, algo)  # safe: reads the JSON, unpickles nothing
            if not self.trust:
                refuse_untrusted_zip(self.path, algo)
        else:
            self._description = read_description(self.path, algo)
            if self._description.get("guidance") is not None and not self.guided:
                raise ModelError(
                    f"{algo} model {self.path}: it was trained on the guided observation"
                    f" (global-path waypoints): play it as {GUIDED_MODEL}"
                    f" (make_policy({GUIDED_MODEL!r}, model=...))"
                )
        self._model: Any = None
        self._policy: Any = None
        self.recurrent = algo in RECURRENT_ALGOS
        self._state: Any = None
        self._episode_start = True

    @property
    def model(self) -> Any:
        """The SB3 model of a trusted ``.zip`` (loaded on first access); None for the safe
        format, which rebuilds only the policy (:attr:`policy`)."""
        if self.is_zip and self._model is None:
            cls = algo_class(self.algo)
            try:
                self._model = cls.load(str(self.path), device=self.device, **self.load_kwargs)
            except ModelError:
                raise
            except Exception as err:  # noqa: BLE001 - SB3 fails on a bad zip in many ways
                raise ModelError(
                    f"{self.algo} model {self.path}: SB3 cannot load it: {type(err).__name__}:"
                    f" {err}"
                ) from None
            if self.seed is not None:
                self._model.set_random_seed(self.seed)
        return self._model

    @property
    def policy(self) -> Any:
        """The SB3 policy network, loaded on first access."""
        if self._policy is None:
            if self.is_zip:
                self._policy = self.model.policy
            else:
                self._policy = load_safe_policy(self.path, self.algo, self.device)
                if self.seed is not None:
                    from stable_baselines3.common.utils import set_random_seed

                    set_random_seed(self.seed)
                    self._policy.action_space.seed(self.seed)
        return self._policy

    @property
    def observation_space(self) -> gym.Space:
        """The observation space the model was trained on (read from the description, without
        torch, for the safe format)."""
        if self._description is not None:
            where = f"{self.algo} model {self.path}"
            return _space_from_json(self._description.get("observation_space"), where)
        return self.model.observation_space

    @property
    def env_observation_space(self) -> gym.Space:
        """The env observation the policy takes (the model's, for a plain model)."""
        return self.observation_space

    def reset(self, obs: Any, info: dict[str, Any]) -> None:
        """Start an episode (a recurrent model's state starts afresh)."""
        super().reset(obs, info)
        self._state = None
        self._episode_start = True

    def act(self, obs: Any) -> np.ndarray:
        """The model's action in ``[-1, 1]^2`` for one observation."""
        if self.recurrent:
            action, self._state = self.policy.predict(
                obs,
                state=self._state,
                episode_start=np.array([self._episode_start]),
                deterministic=self.deterministic,
            )
            self._episode_start = False
        else:
            action, _ = self.policy.predict(obs, deterministic=self.deterministic)
        return np.clip(np.asarray(action, dtype=np.float32), -1.0, 1.0)

    def predict(
        self,
        observation: Any,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        """SB3-style; a batch (as from a VecEnv) goes to the model in one call."""
        action, state = self.policy.predict(
            observation, state=state, episode_start=episode_start, deterministic=deterministic
        )
        return np.clip(np.asarray(action, dtype=np.float32), -1.0, 1.0), state


class GuidedPolicy(LearnedPolicy):
    """``ppo-guided``: a PPO model that reads the env's flat observation plus the next
    waypoints of an A* path planned on the map of ``reset``'s info
    (:mod:`planners.guidance`, the same features as the training wrapper
    :class:`planners.guidance.GuidedObservation`).

    ``reset(obs, info)`` plans the path, ``observe(info)`` moves the robot's projection on it,
    ``act(obs)`` feeds ``obs`` and the step's features to the model. The features' settings
    come from the model's description (``"guidance"``), or, for a trusted SB3 zip, from the
    ``config.yml`` beside it.

    Args:
        model: as for :class:`LearnedPolicy`; None loads the shipped
            ``planners/models/ppo-guided/best_policy.json``.
        **kwargs: the other :class:`LearnedPolicy` arguments (``seed``, ``deterministic``,
            ``device``, ``trust``, SB3 load keywords).
    """

    needs_info = True
    guided = True

    def __init__(self, model: str | Path | None = None, **kwargs: Any) -> None:
        if model is None:
            model = DEFAULT_MODEL_DIR / GUIDED_MODEL / SAFE_FILE
            if not Path(model).is_file():
                raise FileNotFoundError(
                    f"{GUIDED_MODEL} model file not found: {model} (train one: python"
                    " scripts/train.py --algo ppo --config iacodwa_bench/configs/ppo-guided.yml)"
                )
        super().__init__("ppo", model=model, **kwargs)
        where = f"{GUIDED_MODEL} model {self.path}"
        if self._description is not None:
            doc = self._description.get("guidance")
        else:
            doc = _zip_guidance(self.path)
        if doc is None:
            raise ModelError(
                f"{where}: not a guided model (its description has no guidance; a plain PPO"
                " model plays as ppo)"
            )
        try:
            self.guidance_config = GuidanceConfig.from_dict(doc, f"{where}: guidance")
        except ConfigError as err:
            raise ModelError(str(err)) from None
        self.guidance = Guidance(self.guidance_config)
        self._features: np.ndarray | None = None

    @property
    def env_observation_space(self) -> gym.Space:
        """The env's flat observation: the model's space less the waypoint features."""
        space = self.observation_space
        k = self.guidance_config.size
        return gym.spaces.Box(space.low[:-k], space.high[:-k], dtype=space.dtype)

    def reset(self, obs: Any, info: dict[str, Any]) -> None:
        """Plan the episode's global path on ``info``'s map."""
        super().reset(obs, info)
        self._features = self.guidance.reset(info)
        self.global_path = self.guidance.path

    def observe(self, info: dict[str, Any]) -> None:
        """Take the step's pose and move the projection on the path."""
        super().observe(info)
        self._features = self.guidance.update(info["pose"])

    def model_input(self, obs: Any) -> np.ndarray:
        """The model's input for the env's observation ``obs``."""
        if self._features is None:
            raise RuntimeError(
                f"{GUIDED_MODEL}: act before reset: call policy.reset(obs, info) after every"
                " env.reset and policy.observe(info) after every env.step"
            )
        return guided_observation(obs, self._features)

    def act(self, obs: Any) -> np.ndarray:
        """The model's action for ``obs`` and the step's waypoints, in ``[-1, 1]^2``."""
        return super().act(self.model_input(obs))

    def predict(
        self,
        observation: Any,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        """One env (a batch of one at most): the features belong to one episode."""
        return Policy.predict(self, observation, state, episode_start, deterministic)


def _zip_guidance(path: Path) -> Any:
    """The ``guidance`` of the run's ``config.yml`` beside an SB3 zip (None if none)."""
    import yaml

    cfg = path.with_name("config.yml")
    if not cfg.is_file():
        return None
    try:
        doc = yaml.safe_load(cfg.read_text())
    except yaml.YAMLError:
        return None
    if not isinstance(doc, dict):
        return None
    for entry in doc.values():
        if isinstance(entry, dict) and entry.get("guidance") is not None:
            return entry["guidance"]
    return None
