"""Train a PPO or SAC policy on IndoorAGV-v0 (hyperparameters in iacodwa_bench/configs/<algo>.yml).

    python scripts/train.py --algo ppo --timesteps 300000 --n-envs 2 --out runs/ppo
    python scripts/train.py --algo sac --env-kwargs map=caves map_size=20 --out runs/sac
    python scripts/train.py --algo ppo --resume runs/ppo/last_model.zip --timesteps 100000 \
        --out runs/ppo

The run directory receives best_model.zip (best held-apart evaluation), last_model.zip,
checkpoints/, evaluations.npz, learning_curve.{csv,png}, tb/ (TensorBoard: tensorboard --logdir
DIR/tb), monitor/ (per-episode CSVs), config.yml (the resolved entry) and args.json (arguments
and command). Exit status 2 on a bad argument, config or env keyword.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from iacodwa_bench.cli import positive_int
from iacodwa_bench.training import (
    ConfigError,
    check_env_kwargs,
    load_config,
    parse_env_kwargs,
    train,
    with_overrides,
)
from iacodwa_gym.registration import ENV_ID


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        description="Train PPO / SAC on IndoorAGV-v0.",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    p.add_argument("--algo", required=True, choices=["ppo", "sac"])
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
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--n-envs", type=positive_int, help="parallel envs (default: the config's)")
    p.add_argument("--vec-env", choices=["subproc", "dummy"], help="default: the config's")
    p.add_argument("--eval-freq", type=positive_int, help="steps between evaluations")
    p.add_argument("--eval-episodes", type=positive_int, help="episodes per evaluation")
    p.add_argument("--out", type=Path, help="run directory (default: runs/<algo>)")
    p.add_argument("--resume", type=Path, help="model .zip to continue training from")
    p.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    p.add_argument("--verbose", type=int, default=0, help="SB3 verbosity (0, 1, 2)")
    return p


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.resume is not None and not args.resume.is_file():
        parser.error(f"--resume: file not found: {args.resume}")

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
    out = args.out if args.out is not None else Path("runs") / args.algo
    last = train(
        cfg,
        out,
        seed=args.seed,
        resume=args.resume,
        progress=not args.no_progress,
        verbose=args.verbose,
        argv=argv,
    )
    print(
        f"trained {cfg.algo} for {cfg.n_timesteps} steps; last model: {last}; "
        f"best model: {out / 'best_model.zip'}"
    )
    return 0


