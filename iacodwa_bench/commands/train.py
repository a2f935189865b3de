"""Train a PPO or SAC policy on IndoorAGV-v0 (hyperparameters in iacodwa_bench/configs/<algo>.yml).

    python scripts/train.py --algo ppo --timesteps 300000 --n-envs 2 --out runs/ppo
    python scripts/train.py --algo sac --env-kwargs map=caves map_size=20 --out runs/sac
    python scripts/train.py --algo ppo --config iacodwa_bench/configs/ppo-guided.yml --out runs/pg
    python scripts/train.py --algo ppo --resume runs/ppo/last_model.zip --timesteps 100000 \
        --out runs/ppo

The run directory receives best_model.zip (best held-apart evaluation), last_model.zip,
checkpoints/, evaluations.npz, learning_curve.{csv,png}, tb/ (TensorBoard: tensorboard --logdir
DIR/tb), monitor/ (per-episode CSVs), config.yml (the resolved entry) and args.json (arguments
and command). Exit status 2 on a bad argument, config or env keyword.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path
from typing import Any

from iacodwa_bench.cli import exit_codes, nonneg_int, positive_int
from iacodwa_bench.cli_help import HelpFormatter
from iacodwa_bench.progress import add_progress_option
from iacodwa_bench.train_config import (
    ConfigError,
    check_env_kwargs,
    load_config,
    parse_env_kwargs,
    with_overrides,
)
from iacodwa_bench.training import convert_model, train_run
from iacodwa_gym.registration import ENV_ID
from planners.learned import ALGOS, SAFE_FILE, inspect_sb3_zip, refuse_untrusted_zip


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        description="Train PPO / SAC on IndoorAGV-v0.",
        formatter_class=HelpFormatter,
        epilog=exit_codes("--tune: trials failed twice (the others are stored)"),
    )
    p.add_argument("--algo", required=True, choices=list(ALGOS), help="the algorithm (required)")
    p.add_argument(
        "--config",
        type=Path,
        help="YAML file (default: the shipped iacodwa_bench/configs/<algo>.yml)",
    )
    p.add_argument("--env-id", default=ENV_ID, help="the config entry to use")
    p.add_argument(
        "--env-kwargs",
        nargs="+",
        default=[],
        metavar="KEY=VALUE",
        help="env keywords over the config's (values read as YAML), e.g. map=caves map_size=20",
    )
    p.add_argument("--timesteps", type=positive_int, help="total steps (default: the config's)")
    p.add_argument(
        "--seed", type=nonneg_int, default=0, help="seeds SB3, the training envs and the eval env"
    )
    p.add_argument("--n-envs", type=positive_int, help="parallel envs (default: the config's)")
    p.add_argument("--vec-env", choices=["subproc", "dummy"], help="default: the config's")
    p.add_argument("--eval-freq", type=positive_int, help="steps between evaluations")
    p.add_argument("--eval-episodes", type=positive_int, help="episodes per evaluation")
    p.add_argument("--out", type=Path, help="run directory (default: runs/<algo>)")
    p.add_argument(
        "--resume",
        type=Path,
        help="SB3 model .zip to continue training from (only with --trust-model)",
    )
    p.add_argument(
        "--trust-model",
        action="store_true",
        help="load an SB3 .zip for --resume / --convert, and the SAC replay buffer beside it"
        " (both hold pickles: loading can run code; trust their source)",
    )
    p.add_argument(
        "--convert",
        type=Path,
        metavar="FILE.zip",
        help="convert an SB3 .zip into the safe model format (FILE.json + FILE.pt, or"
        " best_policy.json for best_model.zip; --out: the folder or .json) and exit",
    )
    p.add_argument(
        "--tune",
        action="append",
        default=[],
        metavar="KEY=V1,V2",
        help="hyperparameter search with Ray Tune (repeatable; the grid of every KEY's"
        " values): each trial one run in --out/trial_NNN, scored by its success rate on"
        " held-apart episodes (pip install '.[ray]')",
    )
    p.add_argument(
        "--tune-episodes",
        type=positive_int,
        default=10,
        help="held-apart episodes per trial (seeds 0..N-1)",
    )
    p.add_argument(
        "--store",
        type=Path,
        help="with --tune: results store (SQLite) of the trials; a stored trial is not rerun",
    )
    p.add_argument("--address", help="with --tune: the Ray cluster to join (default: local)")
    add_progress_option(p, "timesteps")
    p.add_argument("--verbose", type=int, default=0, help="SB3 verbosity (0, 1, 2)")
    return p


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.resume is not None and not args.resume.is_file():
        parser.error(f"--resume: file not found: {args.resume}")
    if args.convert is not None:
        return _convert(args)
    out = args.out if args.out is not None else Path("runs") / args.algo
    try:
        _check_out(out)
        if args.resume is not None:
            inspect_sb3_zip(args.resume, args.algo)
            if not args.trust_model:
                refuse_untrusted_zip(args.resume, args.algo)
    except (ValueError, OSError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2

    try:
        cfg = load_config(args.algo, args.config, args.env_id)
        cli_kwargs = parse_env_kwargs(args.env_kwargs)
    except (ConfigError, FileNotFoundError, ValueError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    cfg = with_overrides(
        cfg,
        n_timesteps=args.timesteps,
        n_envs=args.n_envs,
        vec_env=args.vec_env,
        eval_freq=args.eval_freq,
        n_eval_episodes=args.eval_episodes,
        env_kwargs=dict(cfg.env_kwargs, **cli_kwargs) if cli_kwargs else None,
    )
    try:
        check_env_kwargs(cfg.env_kwargs)
        check_env_kwargs(dict(cfg.env_kwargs, **cfg.eval_env_kwargs))
    except (ValueError, TypeError, KeyError, OSError) as err:  # the env's own validation
        print(f"error: --env-kwargs / env_kwargs rejected by the env: {err}", file=sys.stderr)
        return 2
    if args.tune:
        return _tune(args, cfg, out, argv)
    result = train_run(
        cfg,
        out,
        seed=args.seed,
        resume=args.resume,
        progress=not args.no_progress,
        verbose=args.verbose,
        argv=argv,
        trust_model=args.trust_model,
    )
    extra = (
        ""
        if result.new_timesteps == cfg.n_timesteps
        else f" ({cfg.n_timesteps} asked for: SB3 trains whole rollouts)"
    )
    print(
        f"trained {cfg.algo} for {result.new_timesteps} steps{extra}, {result.timesteps} in all;"
        f" last model: {result.last}"
    )
    if result.evaluations == 0:
        print(
            f"no evaluation ran (--eval-freq {cfg.eval_freq} steps is more than this run's"
            f" {result.new_timesteps})"
            + (
                f": best model = last model: {result.best}"
                if result.best_is_last
                else f"; best model (from an earlier run): {result.best}"
            )
        )
    else:
        print(f"best model ({result.evaluations} evaluation(s)): {result.best}")
    return 0


def _tune(args: argparse.Namespace, cfg: Any, out: Path, argv: list[str]) -> int:
    """``--tune``: the grid search, a table of its trials, best first."""
    from iacodwa_bench.ray_backend import BackendError
    from iacodwa_bench.store import StoreError
    from iacodwa_bench.tune import SearchError, TrialsFailed, parse_space, search, trials_table

    try:
        space = parse_space(args.tune, cfg)
        trials = search(
            cfg,
            space,
            out,
            seed=args.seed,
            episodes=args.tune_episodes,
            store=args.store,
            address=args.address,
            label=" ".join(["train.py", *argv]),
        )
    except (SearchError, StoreError, BackendError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    except TrialsFailed as err:
        print(f"error: {err}", file=sys.stderr)
        return 1
    print(f"{len(trials)} trial(s), held-apart success rate over {args.tune_episodes} episodes:")
    print(trials_table(trials))
    return 0


def _check_out(out: Path) -> None:
    """The run directory can be created and written (checked before training starts)."""
    if out.exists() and not out.is_dir():
        raise ValueError(f"--out {out}: exists and is not a directory")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise ValueError(f"--out {out}: cannot create it: {err.strerror}") from None
    if not os.access(out, os.W_OK | os.X_OK):
        raise ValueError(f"--out {out}: not writable")


def _convert(args: argparse.Namespace) -> int:
    """``--convert FILE.zip``: the safe format, written beside it or to ``--out``."""
    try:
        if not args.convert.is_file():
            raise FileNotFoundError(f"--convert: file not found: {args.convert}")
        if args.out is not None:
            target = args.out if args.out.suffix == ".json" else args.out / SAFE_FILE
            _check_out(target.parent)
        else:
            target = None
        path = convert_model(args.convert, args.algo, target, trust=args.trust_model)
    except (ValueError, OSError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    print(f"converted {args.convert} -> {path} (weights: {path.with_suffix('.pt')})")
    return 0
