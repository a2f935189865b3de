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

from iacodwa_bench.commands.train import main

if __name__ == "__main__":
    raise SystemExit(main())
