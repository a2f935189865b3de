# SAC on IndoorAGV-v0, rl-zoo3 style: one entry per env id, values as plain YAML (no eval).
# Keys: the meta keys of planners.learned.META_KEYS, and SAC constructor arguments.
# Floats need a dot before the exponent (3.0e-4), or YAML reads them as strings.
IndoorAGV-v0:
  n_timesteps: 150000
  policy: MlpPolicy
  n_envs: 2
  vec_env: subproc
  env_kwargs:
    # families drawn uniformly from the list each episode: duplicates weight them
    map: [caves, caves, rectangles, rectangles, rooms]
    map_size: [[20, 30], [20, 30]]   # rows and columns drawn in [20, 30] per episode
  eval_env_kwargs:
    map: [caves, rectangles]          # the target: unseen caves and rectangles, 20-30 cells
  eval_freq: 10000
  n_eval_episodes: 20
  checkpoint_freq: 50000
  learning_rate: 7.3e-4
  buffer_size: 200000
  learning_starts: 5000
  batch_size: 256
  tau: 0.02
  gamma: 0.99
  train_freq: 1
  gradient_steps: 1
  ent_coef: auto
  policy_kwargs:
    net_arch: [128, 128]
    activation_fn: relu
