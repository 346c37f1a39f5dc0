# PPO on the wave tier (docs/wave.md), rl-zoo format. The agent is an advisory system on top
# of the rig's Z-Torque drive (mode: setpoint, drive: z-torque): every 0.1 s it sets the
# drive's speed setpoint, w* (1 + u^3), u in [-1, 1] (speed_span 1, action_exponent 3: fine
# steps near the target, up to twice it at the ends), from the surface readings a rig logs
# (top speed and surface torque, 0.1 s late), the last 32 stacked (3.2 s: about Well A's
# first mode). Holding u = 0 is Z-Torque alone, so the policy starts where the best
# industrial drive stands. Episodes start half in the stiff PI's stick-slip, half in
# rotation; the plant is drawn about the well at every reset (plant_spread: mismatch) and
# the side friction drifts mid-episode in half of them, so that training meets the mismatch
# and drift tiers' spreads. Training weighs the speed's tracking 8 times and the on-target
# bump twice (the env's reward: 1 and 1); evaluation, and the choice of the best model, use
# the env's own reward. 16 x 256 rollouts, gamma 0.995 (a 20 s horizon: a break-out and
# its settling), the learning rate decaying linearly to 0.
drill_env/DrillStringWave-v0: &wave
  n_envs: 16
  n_timesteps: !!float 2e6
  policy: MlpPolicy
  normalize: true
  frame_stack: 32
  env_kwargs:
    mode: setpoint
    drive: z-torque
    speed_span: 1.0
    action_exponent: 3.0
    plant_spread: mismatch
    drift_probability: 0.5
    reward: {bit_speed_tracking: 8.0, on_target: 2.0}
  n_steps: 256
  batch_size: 512
  n_epochs: 10
  gamma: 0.995
  gae_lambda: 0.95
  learning_rate: lin_3e-4
  ent_coef: 0.0
  clip_range: 0.2
  policy_kwargs: "dict(net_arch=[64, 64], log_std_init=-1.0)"
