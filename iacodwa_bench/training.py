"""Training of the learned baselines (PPO, SAC with stable-baselines3) on IndoorAGV-v0: the
callbacks (progress bar, seeded held-apart evaluation with a learning curve, checkpoints,
curriculum), the run behind ``scripts/train.py`` (:func:`train`), the learning-curve figures and
the conversion of SB3 zips to the safe model format (:func:`convert_model`). The configuration
(:class:`TrainConfig`, :func:`load_config`) is :mod:`iacodwa_bench.train_config`'s.

The training env is :class:`iacodwa_gym.wrappers.RandomMapEnv` (a fresh map every episode);
the trained model plays as :class:`planners.learned.LearnedPolicy`. torch and SB3 are imported
only when a run starts or a config names a torch activation.
"""

from __future__ import annotations

import csv
import json
import math
import sys
import time
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import yaml

from iacodwa_bench.figures import pyplot
from iacodwa_bench.train_config import TrainConfig, algo_kwargs
from iacodwa_gym.wrappers import EVAL_SEEDS, TRAIN_SEEDS, RandomMapEnv
from planners.guidance import GuidanceConfig, GuidedObservation
from planners.learned import (
    MODEL_FILE,
    SAFE_FILE,
    algo_class,
    check_algo,
    export_policy,
    inspect_sb3_zip,
    refuse_untrusted_zip,
)

__all__ = [
    "EVAL_SEEDS",
    "TRAIN_SEEDS",
    "convert_model",
    "plot_learning_curve",
    "plot_seed_curves",
    "rollout_warning",
    "train",
    "train_run",
]

# --------------------------------------------------------------------------------------------
# Training.


def make_train_env(
    env_kwargs: Mapping[str, Any],
    seed_range: tuple[int, int] = TRAIN_SEEDS,
    guidance: Mapping[str, Any] | None = None,
) -> gym.Env:
    """The training (or periodic evaluation) env of a config: :class:`RandomMapEnv`, in
    :class:`planners.guidance.GuidedObservation` when the config has ``guidance``."""
    env: gym.Env = RandomMapEnv(seed_range=seed_range, **env_kwargs)
    if guidance is not None:
        env = GuidedObservation(env, GuidanceConfig.from_dict(guidance))
    return env


def _make_env_fn(
    env_kwargs: dict[str, Any],
    seed_range: tuple[int, int],
    guidance: Mapping[str, Any] | None = None,
):
    def make() -> gym.Env:
        return make_train_env(env_kwargs, seed_range, guidance)

    return make


def _callbacks(cfg: TrainConfig, out: Path, eval_env: Any, seed: int, total: int) -> list[Any]:
    from stable_baselines3.common.callbacks import BaseCallback, CheckpointCallback, EvalCallback

    class ProgressBar(BaseCallback):
        """The run's timesteps on stderr: a tqdm bar on a terminal, else a line every 5 %
        (SB3's own bar needs ``rich``)."""

        def _on_training_start(self) -> None:
            from iacodwa_bench.progress import Progress

            self.bar = Progress(
                total, "timesteps", stream=sys.stderr, initial=self.model.num_timesteps
            )

        def _on_step(self) -> bool:
            self.bar.update(self.training_env.num_envs)
            return True

        def _on_training_end(self) -> None:
            self.bar.close()

    class SeededEval(EvalCallback):
        """EvalCallback on the same held-apart episodes every time, plus a learning curve CSV."""

        def _on_training_start(self) -> None:
            super()._on_training_start()
            self.t0 = time.perf_counter()

        def _on_step(self) -> bool:
            due = self.eval_freq > 0 and self.n_calls % self.eval_freq == 0
            if due:
                self.eval_env.seed(seed)
            result = super()._on_step()
            if due:
                train_success = (
                    float(np.mean(self.model.ep_success_buffer))
                    if len(self.model.ep_success_buffer)
                    else math.nan
                )
                train_return = (
                    float(np.mean([e["r"] for e in self.model.ep_info_buffer]))
                    if len(self.model.ep_info_buffer)
                    else math.nan
                )
                row = {
                    "timesteps": self.num_timesteps,
                    "wall_s": round(time.perf_counter() - self.t0, 1),
                    "train_return": train_return,
                    "train_success_rate": train_success,
                    "eval_return": float(self.last_mean_reward),
                    "eval_success_rate": (
                        float(np.mean(self._is_success_buffer))
                        if self._is_success_buffer
                        else math.nan
                    ),
                    "eval_episode_length": float(np.mean(self.evaluations_length[-1])),
                }
                _append_csv(out / "learning_curve.csv", row)
            return result

    # freq counts calls of _on_step, one per vector step
    per = max(cfg.n_envs, 1)
    cbs: list[Any] = [
        ProgressBar(),
        SeededEval(
            eval_env,
            n_eval_episodes=cfg.n_eval_episodes,
            eval_freq=max(cfg.eval_freq // per, 1),
            log_path=str(out),
            best_model_save_path=str(out),
            deterministic=True,
            verbose=0,
        ),
        CheckpointCallback(
            save_freq=max(cfg.checkpoint_freq // per, 1),
            save_path=str(out / "checkpoints"),
            name_prefix=cfg.algo,
            save_replay_buffer=False,
        ),
    ]
    if cfg.curriculum is not None:

        class Curriculum(BaseCallback):
            """Raises the generators' difficulty linearly from start to end."""

            def _on_step(self) -> bool:
                c = cfg.curriculum
                assert c is not None
                frac = min(self.num_timesteps / (c["fraction"] * total), 1.0)
                level = c["start"] + (c["end"] - c["start"]) * frac
                if abs(level - getattr(self, "level", -1.0)) >= 0.01:
                    self.training_env.env_method("set_difficulty", level)
                    self.level = level
                    self.logger.record("curriculum/difficulty", level)
                return True

        cbs.append(Curriculum())
    return cbs


def _append_csv(path: Path, row: dict[str, Any]) -> None:
    new = not path.exists()
    with path.open("a", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(row))
        if new:
            writer.writeheader()
        writer.writerow(row)


def plot_learning_curve(csv_path: str | Path, png_path: str | Path, title: str = "") -> None:
    """Success rates (train rolling, held-apart eval) and returns against timesteps."""
    plt = pyplot()
    with Path(csv_path).open() as f:
        rows = list(csv.DictReader(f))
    if not rows:
        return
    t = np.array([float(r["timesteps"]) for r in rows])

    def col(name: str) -> np.ndarray:
        return np.array([float(r[name]) for r in rows])

    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 3.6))
    a.plot(t, col("eval_success_rate"), "o-", label="eval (held-apart maps)")
    a.plot(t, col("train_success_rate"), "-", alpha=0.7, label="train (last 100 episodes)")
    a.set_xlabel("timesteps")
    a.set_ylabel("success rate")
    a.set_ylim(-0.02, 1.02)
    a.legend(loc="lower right")
    a.grid(alpha=0.3)
    b.plot(t, col("eval_return"), "o-", label="eval")
    b.plot(t, col("train_return"), "-", alpha=0.7, label="train")
    b.set_xlabel("timesteps")
    b.set_ylabel("episode return")
    b.legend(loc="lower right")
    b.grid(alpha=0.3)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(png_path, dpi=90)
    plt.close(fig)


def plot_seed_curves(
    run_dirs: Sequence[str | Path | Sequence[str | Path]], png_path: str | Path, title: str = ""
) -> dict[str, list[float]]:
    """The held-apart success rate of several runs (seeds of one config) against timesteps:
    each run's curve, and their mean over the timesteps all of them reached.

    Args:
        run_dirs: run directories; an entry may be a list of them, a run and its resumed
            continuations, whose curves are joined in order.
        png_path: the figure.
        title: its title.

    Returns:
        ``{"timesteps": [...], "mean": [...], "min": [...], "max": [...]}`` over the common
        evaluations.
    """
    plt = pyplot()
    curves = []
    for run in run_dirs:
        parts = [run] if isinstance(run, (str, Path)) else list(run)
        rows = []
        for part in parts:
            with (Path(part) / "learning_curve.csv").open() as f:
                rows += list(csv.DictReader(f))
        curves.append(
            (
                Path(parts[0]).name,
                np.array([float(r["timesteps"]) for r in rows]),
                np.array([float(r["eval_success_rate"]) for r in rows]),
            )
        )
    n = min(len(t) for _, t, _ in curves)
    t = curves[0][1][:n]
    stack = np.stack([v[:n] for _, _, v in curves])
    fig, ax = plt.subplots(figsize=(6, 3.6))
    for name, ts, v in curves:
        ax.plot(ts, v, "-", alpha=0.5, label=name)
    ax.plot(t, stack.mean(axis=0), "k-o", label=f"mean of {len(curves)}")
    ax.set_xlabel("timesteps")
    ax.set_ylabel("held-apart success rate")
    ax.set_ylim(-0.02, 1.02)
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right")
    ax.set_title(title)
    fig.tight_layout()
    fig.savefig(png_path, dpi=90)
    plt.close(fig)
    return {
        "timesteps": t.tolist(),
        "mean": stack.mean(axis=0).tolist(),
        "min": stack.min(axis=0).tolist(),
        "max": stack.max(axis=0).tolist(),
    }


@dataclass(frozen=True)
class TrainResult:
    """What a run did.

    Attributes:
        last: the last model's path.
        best: the best model's path (``best_model.zip``).
        requested: the timesteps asked for (``cfg.n_timesteps``).
        timesteps: the timesteps the model has actually trained (``model.num_timesteps``;
            a resumed run counts its earlier steps too).
        new_timesteps: the timesteps this run added.
        evaluations: held-apart evaluations this run made.
        best_is_last: no evaluation picked a best model, so best_model.zip is the last model.
        warnings: what the run warned about (also printed on stderr).
    """

    last: Path
    best: Path
    requested: int
    timesteps: int
    new_timesteps: int
    evaluations: int
    best_is_last: bool
    warnings: tuple[str, ...] = ()


def rollout_warning(cfg: TrainConfig) -> str | None:
    """A warning when ``cfg.n_timesteps`` is below one PPO rollout (``n_steps x n_envs``):
    SB3 collects whole rollouts, so such a run trains one full rollout anyway."""
    if cfg.algo != "ppo":
        return None
    n_steps = int(cfg.hyperparams.get("n_steps", 2048))  # SB3's PPO default
    rollout = n_steps * max(cfg.n_envs, 1)
    if cfg.n_timesteps >= rollout:
        return None
    return (
        f"--timesteps {cfg.n_timesteps} is below one PPO rollout (n_steps {n_steps} x"
        f" n_envs {cfg.n_envs} = {rollout} steps): PPO collects whole rollouts, so it trains"
        f" {rollout} steps"
    )


def train(
    cfg: TrainConfig,
    out: str | Path,
    seed: int = 0,
    resume: str | Path | None = None,
    progress: bool = True,
    verbose: int = 0,
    argv: Sequence[str] | None = None,
    trust_model: bool = False,
) -> Path:
    """:func:`train_run`, returning the last model's path."""
    return train_run(cfg, out, seed, resume, progress, verbose, argv, trust_model).last


def train_run(
    cfg: TrainConfig,
    out: str | Path,
    seed: int = 0,
    resume: str | Path | None = None,
    progress: bool = True,
    verbose: int = 0,
    argv: Sequence[str] | None = None,
    trust_model: bool = False,
) -> TrainResult:
    """Train ``cfg.algo`` and save into ``out``: best_model.zip, last_model.zip, checkpoints/,
    evaluations.npz, learning_curve.{csv,png}, tb/ (TensorBoard), config.yml, args.json, and
    for SAC last_model_replay_buffer.pkl (``resume`` loads ``<stem>_replay_buffer.pkl`` beside
    the model when there is one).

    Args:
        cfg: the validated configuration (CLI overrides already applied).
        out: the run directory (created).
        seed: seeds SB3 (torch, numpy), the training envs (seed + rank) and the eval env.
        resume: a model .zip to continue from (its timestep count carries on); SB3 zips
            hold pickles, so it (and its replay buffer) is loaded only with ``trust_model``.
        progress: show a progress bar.
        verbose: SB3 verbosity.
        argv: the command-line arguments, saved with the run.
        trust_model: the ``resume`` zip's source is trusted (else ``ModelError``).

    Returns:
        The :class:`TrainResult` (paths, the timesteps actually trained, evaluations).
    """
    warned = [w for w in (rollout_warning(cfg),) if w]
    for w in warned:
        print(f"warning: {w}", file=sys.stderr, flush=True)
    # stable-baselines3 (and torch) load only when a run starts: ``import iacodwa_bench``
    # stays free of them.
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.utils import set_random_seed
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    if resume is None:  # a resumed run appends to its learning curve
        (out / "learning_curve.csv").unlink(missing_ok=True)
    (out / "config.yml").write_text(yaml.safe_dump(cfg.to_dict(), sort_keys=False))
    (out / "args.json").write_text(
        json.dumps(
            {
                "argv": list(argv) if argv is not None else None,
                "command": " ".join(["python", "scripts/train.py", *(argv or [])]),
                "algo": cfg.algo,
                "seed": seed,
                "resume": str(resume) if resume else None,
                "train_seed_range": TRAIN_SEEDS,
                "eval_seed_range": EVAL_SEEDS,
            },
            indent=1,
        )
    )

    set_random_seed(seed)
    vec_cls = SubprocVecEnv if (cfg.vec_env == "subproc" and cfg.n_envs > 1) else DummyVecEnv
    monitor = {"info_keywords": ("is_success",)}
    env = make_vec_env(
        _make_env_fn(cfg.env_kwargs, TRAIN_SEEDS, cfg.guidance),
        n_envs=cfg.n_envs,
        seed=seed,
        vec_env_cls=vec_cls,
        monitor_dir=str(out / "monitor"),
        monitor_kwargs=monitor,
    )
    eval_kwargs = dict(cfg.env_kwargs, **cfg.eval_env_kwargs)
    eval_env = make_vec_env(
        _make_env_fn(eval_kwargs, EVAL_SEEDS, cfg.guidance),
        n_envs=1,
        seed=seed,
        vec_env_cls=DummyVecEnv,
    )
    cls = algo_class(cfg.algo)
    try:
        if resume is not None:
            inspect_sb3_zip(resume, cfg.algo)
            if not trust_model:
                refuse_untrusted_zip(resume, cfg.algo)
            model = cls.load(str(resume), env=env, device="cpu", tensorboard_log=str(out / "tb"))
            buffer = Path(resume).with_name(Path(resume).stem + "_replay_buffer.pkl")
            if cfg.algo == "sac":
                if buffer.is_file():
                    model.load_replay_buffer(str(buffer))
                else:  # an empty buffer: refill it before the updates start again
                    model.learning_starts = model.num_timesteps + model.learning_starts
            model.set_random_seed(seed)
        else:
            kwargs = algo_kwargs(cfg.hyperparams, "config")
            model = cls(
                cfg.policy,
                env,
                seed=seed,
                device="cpu",
                verbose=verbose,
                tensorboard_log=str(out / "tb"),
                **kwargs,
            )
        before = model.num_timesteps if resume is not None else 0
        total = cfg.n_timesteps + before
        callbacks = _callbacks(cfg, out, eval_env, seed, total)
        evaluator = callbacks[1]
        if not progress:
            callbacks = callbacks[1:]
        with warnings.catch_warnings():  # SubprocVecEnv for training, DummyVecEnv for eval
            warnings.filterwarnings("ignore", message="Training and eval env are not of the same")
            model.learn(
                total_timesteps=cfg.n_timesteps,
                callback=callbacks,
                reset_num_timesteps=resume is None,
                tb_log_name=cfg.algo,
            )
        last = out / "last_model.zip"
        model.save(str(last))
        if hasattr(model, "save_replay_buffer"):  # off-policy: what --resume needs to go on
            model.save_replay_buffer(str(out / "last_model_replay_buffer.pkl"))
        export_policy(
            model, cfg.algo, out / "last_policy.json", {"run": str(out)}, guidance=cfg.guidance
        )
        evaluations = len(getattr(evaluator, "evaluations_timesteps", []))
        best_is_last = not (out / MODEL_FILE).exists()
        if best_is_last:  # no evaluation happened: last is the best we have
            model.save(str(out / MODEL_FILE))
        # the safe copy of the best model (this run wrote the zip: trusted)
        convert_model(out / MODEL_FILE, cfg.algo, out / SAFE_FILE, trust=True)
        if (out / "learning_curve.csv").exists():
            plot_learning_curve(
                out / "learning_curve.csv",
                out / "learning_curve.png",
                f"{cfg.algo.upper()} on {cfg.env_id}",
            )
        return TrainResult(
            last=last,
            best=out / MODEL_FILE,
            requested=cfg.n_timesteps,
            timesteps=int(model.num_timesteps),
            new_timesteps=int(model.num_timesteps) - before,
            evaluations=evaluations,
            best_is_last=best_is_last,
            warnings=tuple(warned),
        )
    finally:
        env.close()
        eval_env.close()


def convert_model(
    zip_path: str | Path, algo: str, out: str | Path | None = None, trust: bool = False
) -> Path:
    """Convert an SB3 ``.zip`` into the safe format of :mod:`planners.learned` (a ``.json``
    description and the ``.pt`` weights beside it), keeping its provenance: the source file
    and its SHA-256, the SB3 version, the model's plain entries (``num_timesteps``, ``seed``,
    ...) and the run's ``args.json`` / ``config.yml`` when they sit beside the zip (for a
    zip in a run's ``checkpoints/``: the run's); a guided run's ``guidance`` (its
    ``config.yml``) goes into the description.

    Loading the zip unpickles it (which can run code), so ``trust`` must be True.

    Args:
        zip_path: the SB3 model file.
        algo: ``"ppo"`` or ``"sac"`` (checked against the file).
        out: the description to write (default: ``best_policy.json`` for ``best_model.zip``,
            else ``<stem>.json``, beside the zip); a directory gets ``best_policy.json``.
        trust: the caller trusts the zip's source.

    Returns:
        the description's path.

    Raises:
        ModelError: not an SB3 file of ``algo``, or ``trust`` not given.
    """
    import hashlib
    import zipfile

    zip_path = Path(zip_path)
    plain = inspect_sb3_zip(zip_path, check_algo(algo))
    if not trust:
        refuse_untrusted_zip(zip_path, algo)
    if out is None:
        name = SAFE_FILE if zip_path.name == MODEL_FILE else zip_path.stem + ".json"
        out = zip_path.with_name(name)
    out = Path(out)
    if out.is_dir() or out.suffix != ".json":
        out = out / SAFE_FILE
    with zipfile.ZipFile(zip_path) as z:
        version = (
            z.read("_stable_baselines3_version").decode("utf-8", "replace").strip()
            if "_stable_baselines3_version" in z.namelist()
            else None
        )
    provenance: dict[str, Any] = {
        "converted_from": zip_path.name,
        "source_sha256": hashlib.sha256(zip_path.read_bytes()).hexdigest(),
        "stable_baselines3": version,
        "model": {k: plain[k] for k in sorted(plain) if k != "tensorboard_log"},
    }
    for name, read in (("args.json", json.loads), ("config.yml", yaml.safe_load)):
        beside = zip_path.with_name(name)
        if not beside.is_file() and zip_path.parent.name == "checkpoints":
            beside = zip_path.parent.parent / name  # a checkpoint: its run's files
        if beside.is_file():
            try:
                provenance[name] = read(beside.read_text())
            except (ValueError, yaml.YAMLError):
                provenance[name] = None
    entry = provenance.get("config.yml")
    guidance = None
    if isinstance(entry, Mapping):  # a guided run's features go with its model
        guidance = next(
            (e["guidance"] for e in entry.values() if isinstance(e, Mapping) and e.get("guidance")),
            None,
        )
    model = algo_class(algo).load(str(zip_path), device="cpu")
    return export_policy(
        model, algo, out, json.loads(json.dumps(provenance, default=str)), guidance=guidance
    )
