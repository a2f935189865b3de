# PPO on IndoorAGV-v0, rl-zoo3 style: one entry per env id, values as plain YAML (no eval).
# Keys: the meta keys of planners.learned.META_KEYS, and PPO constructor arguments.
# Floats need a dot before the exponent (3.0e-4), or YAML reads them as strings.
IndoorAGV-v0:
  n_timesteps: 500000
  policy: MlpPolicy
  n_envs: 2
  vec_env: subproc
  env_kwargs:
    # families drawn uniformly from the list each episode: duplicates weight them
    map: [caves, caves, rectangles, rectangles, rooms]
    map_size: [[20, 30], [20, 30]]   # rows and columns drawn in [20, 30] per episode
  eval_env_kwargs:
    map: [caves, rectangles]          # the target: unseen caves and rectangles, 20-30 cells
  eval_freq: 25000
  n_eval_episodes: 20
  checkpoint_freq: 50000
  # open maps first: clutter rises from difficulty 0.5 to 1 over the first 20% of the run
  curriculum: {start: 0.5, end: 1.0, fraction: 0.2}
  n_steps: 2048
  batch_size: 256
  n_epochs: 5
  learning_rate: lin_3.0e-4   # linear decay to 0
  gamma: 0.995
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs:
    net_arch: {pi: [128, 128], vf: [128, 128]}
    activation_fn: tanh
    log_std_init: -0.5
