IndoorAGV-v0:
  n_timesteps: 1000000
  policy: MlpPolicy
  n_envs: 8
  vec_env: dummy
  env_kwargs:
    map: mixed
    map_size:
    - - 20
      - 60
    - - 20
      - 60
    corner_fraction: 0.5
    reward_weights:
      collision: 20.0
  eval_env_kwargs:
    corner_fraction: 1.0
  eval_freq: 100000
  n_eval_episodes: 24
  checkpoint_freq: 100000
  guidance:
    n_waypoints: 5
    spacing: 0.75
    window: 2.0
  n_steps: 512
  batch_size: 512
  n_epochs: 5
  learning_rate: lin_3.0e-4
  gamma: 0.995
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.003
  vf_coef: 0.5
  max_grad_norm: 0.5
  target_kl: 0.03
  policy_kwargs:
    net_arch:
      pi:
      - 256
      - 256
      vf:
      - 256
      - 256
    activation_fn: tanh
    log_std_init: -0.5
