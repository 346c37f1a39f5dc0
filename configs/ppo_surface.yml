# PPO for the benchmark's surface variant, rl-zoo format: the hyperparameters of
# configs/ppo.yml with the variant's env keywords (no bit encoder, every reading 0.25 s
# late). A [256, 256] network was tried too: 70, 35 and 40 % success on three seeds,
# against 50, 60 and 40 % with [64, 64] (README, Agents).
drill_env/DrillString-v0: &drill
  n_envs: 16
  n_timesteps: !!float 1e6
  policy: MlpPolicy
  normalize: true
  env_kwargs:
    surface_only: true
    overrides:
      measurement_delay: 0.25
  n_steps: 256
  batch_size: 512
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: !!float 3e-4
  ent_coef: 0.0
  clip_range: 0.2
  policy_kwargs: "dict(net_arch=[64, 64], log_std_init=-0.5)"
default: *drill
