# PPO for the rig's surface variant, rl-zoo format: motor current, the top encoder and the
# WOB load cell only (no bit encoder, so no twist reading either), every reading one control
# period (0.05 s) late, as `agents.compare --surface-only` evaluates. configs/ppo_rig.yml's
# settings, with the last 8 readings stacked (0.4 s): what a memoryless policy needs to
# tell the shaft's wind-up from the current's noise.
drill_env/DrillRig-v0: &rig
  n_envs: 16
  n_timesteps: !!float 5e5
  policy: MlpPolicy
  normalize: true
  frame_stack: 8
  env_kwargs:
    surface_only: true
    curriculum_level: 2
    overrides:
      measurement_delay: 0.05
  n_steps: 256
  batch_size: 512
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: !!float 3e-4
  ent_coef: 0.0
  clip_range: 0.2
  policy_kwargs: "dict(net_arch=[64, 64], log_std_init=-0.5)"
default: *rig
