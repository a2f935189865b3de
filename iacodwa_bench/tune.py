"""Hyperparameter search of ``train.py`` with Ray Tune: ``--tune KEY=V1,V2`` (repeatable) is a
grid; each trial is one SB3 run (:func:`iacodwa_bench.training.train_run`) scored by the
success rate of its best model on held-apart episodes, played through the runner. Each
finished trial is a row of the results store's ``trials`` table, keyed like an episode (a
hash of the trial's spec and the code version), so a rerun plays only the trials not stored.

The held-apart episodes: seeds ``0 .. episodes - 1`` (disjoint from the training seeds and
from the periodic evaluation's, ``iacodwa_gym.wrappers.TRAIN_SEEDS`` / ``EVAL_SEEDS``), the
evaluation families of the config taken in turn (episode j: family ``j mod len``), each map
``map_size`` cells a side (a range ``[lo, hi]`` is played at its middle).
"""

from __future__ import annotations

import hashlib
import itertools
import json
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import yaml

from iacodwa_bench.evaluation import EpisodeSpec
from iacodwa_bench.runner import run
from iacodwa_bench.store import ResultStore, code_version
from iacodwa_bench.train_config import TrainConfig
from iacodwa_bench.training import train_run

#: TrainConfig fields a search may set besides the algorithm's hyperparameters.
META_KEYS = ("n_timesteps",)


class SearchError(ValueError):
    """A bad search space (unknown key, no values)."""


def parse_space(pairs: Sequence[str], cfg: TrainConfig) -> dict[str, list[Any]]:
    """``["learning_rate=1.0e-3,3.0e-4", "n_steps=64,128"]`` -> ``{key: [values]}`` (each
    value read as YAML).

    Raises:
        SearchError: not ``KEY=V1,V2``, or a key that is neither a hyperparameter of the
            config nor one of ``META_KEYS`` (the message lists the valid ones).
    """
    space: dict[str, list[Any]] = {}
    valid = sorted(set(cfg.hyperparams) | set(META_KEYS))
    for pair in pairs:
        key, sep, values = pair.partition("=")
        key = key.strip()
        if not sep or not key or not values.strip():
            raise SearchError(f"--tune {pair!r}: expected KEY=V1,V2,...")
        if key not in valid:
            raise SearchError(f"--tune {key}: not a key of the {cfg.algo} config; valid: {valid}")
        space[key] = [yaml.safe_load(v) for v in values.split(",")]
    return space


def grid(space: dict[str, list[Any]]) -> list[dict[str, Any]]:
    """Every combination of the space's values, keys in sorted order."""
    keys = sorted(space)
    return [dict(zip(keys, combo)) for combo in itertools.product(*(space[k] for k in keys))]


def trial_config(cfg: TrainConfig, params: dict[str, Any]) -> TrainConfig:
    """``cfg`` with the trial's values (hyperparameters, and ``META_KEYS`` fields)."""
    meta = {k: v for k, v in params.items() if k in META_KEYS}
    hyper = {**cfg.hyperparams, **{k: v for k, v in params.items() if k not in META_KEYS}}
    return replace(cfg, hyperparams=hyper, **meta)


def held_apart_specs(cfg: TrainConfig, model: Path, episodes: int) -> list[EpisodeSpec]:
    """The held-apart episodes of a trained model (see the module docstring)."""
    env = {**cfg.env_kwargs, **cfg.eval_env_kwargs}
    families = env.pop("map", "caves")
    families = [families] if isinstance(families, str) else list(families)
    size = env.pop("map_size", None)
    env.pop("generator_kwargs", None)
    specs = []
    for j in range(episodes):
        kwargs = dict(env, map=families[j % len(families)])
        if size is not None:
            kwargs["map_size"] = _middle(size, j % len(families))
        specs.append(EpisodeSpec(cfg.algo, j, kwargs, {"model": str(model), "trust": True}))
    return specs


def _middle(size: Any, i: int) -> Any:
    """``map_size`` of one episode: an int, ``[rows, cols]``, or ranges ``[[lo, hi], ...]``
    (per family, or one for all) at their middle."""
    if isinstance(size, int):
        return size
    size = list(size)
    if size and all(isinstance(v, int) for v in size):
        return tuple(size) if len(size) == 2 else size[0]
    pair = size[i] if len(size) > i and isinstance(size[i], (list, tuple)) else size[0]
    lo, hi = pair
    return int((lo + hi) // 2)


def trial_key(cfg: TrainConfig, params: dict[str, Any], seed: int, episodes: int) -> str:
    """The store key of a trial: the config it trains, its seed, its held-apart suite and the
    code version."""
    doc = {"config": trial_config(cfg, params).to_dict(), "seed": seed, "episodes": episodes}
    text = json.dumps(doc, sort_keys=True, default=str)
    return hashlib.sha256(f"{code_version()}\ntrial\n{text}".encode()).hexdigest()


def _trial(config: dict[str, Any], cfg: TrainConfig, grid_: list[dict[str, Any]],
           out: str, seed: int, episodes: int) -> None:  # fmt: skip
    """One Tune trial: train, play the held-apart episodes, report the success rate."""
    from ray import tune

    i = int(config["trial"])
    params = grid_[i]
    run_dir = Path(out) / f"trial_{i:03d}"
    result = train_run(trial_config(cfg, params), run_dir, seed=seed, progress=False)
    eps = run(held_apart_specs(trial_config(cfg, params), result.best, episodes)).episodes
    successes = sum(bool(e["success"]) for e in eps)
    tune.report(
        {
            "success_rate": successes / len(eps),
            "successes": successes,
            "episodes": len(eps),
            "collisions": sum(bool(e["collision"]) for e in eps),
            "timesteps": result.timesteps,
            "run_dir": str(run_dir),
        }
    )


@dataclass(frozen=True)
class Trial:
    """A finished trial: its values, held-apart metrics, run folder, whether it was stored."""

    params: dict[str, Any]
    metrics: dict[str, Any]
    run_dir: str
    stored: bool


class TrialsFailed(RuntimeError):
    """Trials that failed on both attempts (the others are stored)."""


def search(
    cfg: TrainConfig,
    space: dict[str, list[Any]],
    out: Path,
    *,
    seed: int = 0,
    episodes: int = 10,
    store: Path | None = None,
    address: str | None = None,
    label: str = "",
) -> list[Trial]:
    """Run the grid of ``space`` with Ray Tune (trials not in ``store`` only), best first.

    Args:
        cfg: the base config (``train.py``'s, with its command-line overrides).
        space: ``{key: [values]}`` (:func:`parse_space`).
        out: the trials' run folders (``out/trial_NNN``) and Tune's own (``out/tune``).
        seed: the training seed of every trial.
        episodes: held-apart episodes per trial.
        store: the results store (its ``trials`` table); None: nothing stored.
        address: the Ray cluster to join; None: the Ray instance of this process, else a
            new local one.

    Raises:
        TrialsFailed: naming the trials that failed twice.
    """
    from ray import tune

    from iacodwa_bench.ray_backend import ray_session

    points = grid(space)
    keys = [trial_key(cfg, p, seed, episodes) for p in points]
    db = ResultStore(store, run=label, backend="ray") if store is not None else None
    try:
        done = db.get_trials(keys) if db is not None else {}
        todo = [i for i, k in enumerate(keys) if k not in done]
        trials = {
            i: Trial(points[i], done[k]["metrics"], done[k]["run_dir"], stored=True)
            for i, k in enumerate(keys)
            if k in done
        }
        failed: dict[int, str] = {}
        if todo:
            out = Path(out).resolve()
            with ray_session(address, None):
                trainable = tune.with_resources(
                    tune.with_parameters(
                        _trial, cfg=cfg, grid_=points, out=str(out), seed=seed, episodes=episodes
                    ),
                    {"cpu": 1},
                )
                tuner = tune.Tuner(
                    trainable,
                    param_space={"trial": tune.grid_search(todo)},
                    tune_config=tune.TuneConfig(metric="success_rate", mode="max"),
                    run_config=tune.RunConfig(
                        name="search",
                        storage_path=str(out / "tune"),
                        failure_config=tune.FailureConfig(max_failures=1),
                        verbose=0,
                    ),
                )
                for result in tuner.fit():
                    i = int(result.config["trial"])
                    if result.error is not None or not result.metrics:
                        failed[i] = f"{type(result.error).__name__}: {result.error}"
                        continue
                    metrics = {
                        k: result.metrics[k]
                        for k in ("success_rate", "successes", "episodes", "collisions",
                                  "timesteps")
                    }  # fmt: skip
                    run_dir = str(result.metrics["run_dir"])
                    if db is not None:
                        spec = {"config": trial_config(cfg, points[i]).to_dict(), "seed": seed,
                                "episodes": episodes}  # fmt: skip
                        db.put_trial(keys[i], cfg.algo, seed, points[i], spec, metrics, run_dir)
                    trials[i] = Trial(points[i], metrics, run_dir, stored=False)
        if failed:
            names = "; ".join(f"{points[i]}: {err}" for i, err in failed.items())
            raise TrialsFailed(f"{len(failed)} trial(s) failed twice: {names}")
    finally:
        if db is not None:
            db.close()
    return sorted(trials.values(), key=lambda t: -float(t.metrics["success_rate"]))


def trials_table(trials: Sequence[Trial]) -> str:
    """A plain-text table of the trials, best first."""
    lines = []
    for t in trials:
        m = t.metrics
        where = "stored" if t.stored else "played"
        lines.append(
            f"{m['successes']}/{m['episodes']} ({100 * m['success_rate']:.0f} %)  "
            + ", ".join(f"{k}={v!r}" for k, v in t.params.items())
            + f"  [{where}] {t.run_dir}"
        )
    return "\n".join(lines) if lines else "(no trials)"
