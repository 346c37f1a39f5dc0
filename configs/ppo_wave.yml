# PPO on the wave tier (docs/wave.md), rl-zoo format: the agent is the top drive's controller
# (mode: torque), fed the surface readings a rig logs (top speed and surface torque, 0.1 s
# late), the last 8 stacked (0.8 s: a quarter of Well A's first mode). Episodes start half
# in the stiff PI's stick-slip, half in rotation; the plant is drawn about the well at every
# reset (plant_spread: mismatch) so that the policy meets the mismatch tier's spread in
# training. 16 x 256 rollouts, the learning rate decaying linearly to 0.
drill_env/DrillStringWave-v0: &wave
  n_envs: 16
  n_timesteps: !!float 1e6
  policy: MlpPolicy
  normalize: true
  frame_stack: 8
  env_kwargs:
    mode: torque
    plant_spread: mismatch
  n_steps: 256
  batch_size: 512
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: lin_3e-4
  ent_coef: 0.0
  clip_range: 0.2
  policy_kwargs: "dict(net_arch=[64, 64], log_std_init=-0.5)"
