# Reactive PPO for far-corner trips (issue 17's reactive target): the observation of `ppo`
# (scan, goal, velocity; no map), trained on caves and rectangles of 20-60 cells with half the
# episodes from a far corner to the opposite one (docs/RL.md "Reactive PPO on far corners").
# Train: python scripts/train.py --algo ppo --config iacodwa_bench/configs/ppo-corners.yml --seed 0
IndoorAGV-v0:
  n_timesteps: 1500000
  policy: MlpPolicy
  n_envs: 8                 # 8 envs in one process: more maps per update, repeatable
  vec_env: dummy
  env_kwargs:
    # the target families only (rooms dropped: 1/20 either way, it diluted the batches)
    map: [caves, rectangles]
    map_size: [[20, 60], [20, 60]]   # rows and columns drawn in [20, 60] per episode
    corner_fraction: 0.5             # half the episodes from a far corner to the opposite one
    reward_weights: {collision: 20.0}   # a contact costs 20 m of progress (as ppo-guided)
  eval_env_kwargs:
    map: [caves, rectangles]          # the target: unseen caves and rectangles
    corner_fraction: 1.0              # from far corners
  eval_freq: 100000
  n_eval_episodes: 24
  checkpoint_freq: 100000
  # open maps first: clutter rises from difficulty 0.5 to 1 over the first 20% of the run
  curriculum: {start: 0.5, end: 1.0, fraction: 0.2}
  n_steps: 1024             # x 8 envs = 8192 steps per update
  batch_size: 512
  n_epochs: 5
  learning_rate: lin_3.0e-4   # linear decay to 0
  gamma: 0.995               # 0.99 with [128, 128]: 68/120 on the docs/RL.md test; this: 92/120
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.003
  vf_coef: 0.5
  max_grad_norm: 0.5
  target_kl: 0.03           # stop an update's epochs early when it moves the policy too far
  policy_kwargs:
    net_arch: {pi: [256, 256], vf: [256, 256]}   # best_model.zip 2.1 MB (Adam state included)
    activation_fn: tanh
    log_std_init: -0.5
