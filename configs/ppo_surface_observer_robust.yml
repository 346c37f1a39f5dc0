# PPO on the field string with surface sensors only (no bit encoder, readings one control
# period late, as `agents.compare --surface-only` evaluates), the bit observer's estimates
# (observer: true), a randomised plant and drift, rl-zoo format. 2M steps with the
# learning rate decaying linearly to 0 (lin_3e-4): at 1M steps and a constant rate the
# drift tier reached 83 % (docs/agents_surface.md).
drill_env/DrillString-v0: &drill
  n_envs: 64
  n_timesteps: !!float 2e6
  policy: MlpPolicy
  normalize: true
  frame_stack: 4
  env_kwargs:
    surface_only: true
    observer: true
    plant_spread: mismatch
    drift_probability: 0.5
    overrides:
      measurement_delay: 0.25
  n_steps: 64
  batch_size: 1024
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: lin_3e-4
  ent_coef: 0.0
  clip_range: 0.2
  policy_kwargs: "dict(net_arch=[64, 64], log_std_init=-0.5)"
default: *drill
