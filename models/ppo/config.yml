IndoorAGV-v0:
  n_timesteps: 500000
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
  eval_freq: 25000
  n_eval_episodes: 20
  checkpoint_freq: 50000
  curriculum:
    start: 0.5
    end: 1.0
    fraction: 0.2
  n_steps: 2048
  batch_size: 256
  n_epochs: 5
  learning_rate: lin_3.0e-4
  gamma: 0.995
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs:
    net_arch:
      pi:
      - 128
      - 128
      vf:
      - 128
      - 128
    activation_fn: tanh
    log_std_init: -0.5
