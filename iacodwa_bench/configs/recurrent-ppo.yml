# RecurrentPPO (sb3-contrib, an LSTM policy) on IndoorAGV-v0: the reactive observation of `ppo`
# (scan, goal, velocity; no map) with memory, for rooms and mazes (docs/RL.md "recurrent-ppo").
# Train: OMP_NUM_THREADS=1 python scripts/train.py --algo recurrent-ppo --seed 0
# Keys: the meta keys of iacodwa_bench.train_config.META_KEYS, and RecurrentPPO arguments.
# Floats need a dot before the exponent (3.0e-4), or YAML reads them as strings.
IndoorAGV-v0:
  n_timesteps: 1000000
  policy: MlpLstmPolicy
  n_envs: 8
  vec_env: dummy
  env_kwargs:
    map: mixed                       # the four generator families, uniformly
    map_size: [[20, 40], [20, 40]]
    corner_fraction: 0.5             # half the episodes from a far corner to the opposite one
    reward_weights: {collision: 20.0}
  eval_env_kwargs:
    corner_fraction: 1.0
  eval_freq: 100000
  n_eval_episodes: 24
  checkpoint_freq: 100000
  n_steps: 256              # x 8 envs = 2048 steps per update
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
    net_arch: {pi: [128], vf: [128]}
    activation_fn: tanh
    log_std_init: -0.5
    lstm_hidden_size: 128
