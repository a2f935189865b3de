IndoorAGV-v0:
  n_timesteps: 150000
  policy: MlpPolicy
  n_envs: 2
  vec_env: dummy
  env_kwargs:
    map:
    - caves
    - caves
    - rectangles
    - rectangles
    - rooms
    map_size:
    - - 20
      - 30
    - - 20
      - 30
  eval_env_kwargs:
    map:
    - caves
    - rectangles
  eval_freq: 10000
  n_eval_episodes: 20
  checkpoint_freq: 50000
  learning_rate: 0.00073
  buffer_size: 200000
  learning_starts: 5000
  batch_size: 256
  tau: 0.02
  gamma: 0.99
  train_freq: 1
  gradient_steps: 1
  ent_coef: auto
  policy_kwargs:
    net_arch:
    - 128
    - 128
    activation_fn: relu
