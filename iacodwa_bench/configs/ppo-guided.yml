# ppo-guided on IndoorAGV-v0: PPO whose observation adds the next waypoints of an A* path
# planned on the reset map (planners/guidance.py; docs/RL.md "ppo-guided").
# Train: python scripts/train.py --algo ppo --config iacodwa_bench/configs/ppo-guided.yml --seed 0
# Keys: the meta keys of iacodwa_bench.training.META_KEYS, and PPO constructor arguments.
# Floats need a dot before the exponent (3.0e-4), or YAML reads them as strings.
IndoorAGV-v0:
  n_timesteps: 1000000
  policy: MlpPolicy
  n_envs: 8                 # 8 envs in one process: more maps per update, repeatable
  vec_env: dummy
  guidance: {n_waypoints: 5, spacing: 0.75, window: 2.0}   # 10 features after the 69 flat ones
  env_kwargs:
    map: mixed                       # the four generator families, uniformly
    map_size: [[20, 60], [20, 60]]   # rows and columns drawn in [20, 60] per episode
    corner_fraction: 0.5             # half the episodes from a far corner to the opposite one
    reward_weights: {collision: 20.0}   # a contact costs 20 m of progress (default 10)
  eval_env_kwargs:
    corner_fraction: 1.0             # the target: far-corner starts, all four families
  eval_freq: 100000
  n_eval_episodes: 24
  checkpoint_freq: 100000
  n_steps: 512              # x 8 envs = 4096 steps per update
  batch_size: 512
  n_epochs: 5
  learning_rate: lin_3.0e-4   # linear decay to 0
  gamma: 0.995
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.003
  vf_coef: 0.5
  max_grad_norm: 0.5
  target_kl: 0.03
  policy_kwargs:
    net_arch: {pi: [256, 256], vf: [256, 256]}
    activation_fn: tanh
    log_std_init: -0.5
