# SAC hyperparameters, rl-zoo format: one entry per env id, plus a default.
drill_env/DrillString-v0: &drill
  n_envs: 8
  n_timesteps: !!float 3e5
  policy: MlpPolicy
  normalize: true
  learning_rate: !!float 3e-4
  buffer_size: 200000
  batch_size: 256
  gamma: 0.99
  tau: 0.01
  train_freq: 1
  gradient_steps: 1
  learning_starts: 2000
  policy_kwargs: "dict(net_arch=[64, 64])"
drill_env/DrillRig-v0: *drill
default: *drill
