# SAC on Stable Baselines Jax (train.py --algo sac --library sbx), rl-zoo format.
# The JAX gradient step is several times faster than SB3's on a CPU, so the update
# ratio can be 1/4 with 16 envs (4 gradient steps per vector step of 16 env steps);
# the evaluation return levels off by 400k steps on some seeds and after 600k on others
# (docs/agents_surface.md).
drill_env/DrillString-v0: &drill
  n_envs: 16
  n_timesteps: !!float 1e6
  policy: MlpPolicy
  normalize: true
  learning_rate: !!float 1e-3
  buffer_size: 1000000
  batch_size: 256
  gamma: 0.99
  tau: 0.005
  train_freq: 1
  gradient_steps: 4
  learning_starts: 10000
  policy_kwargs: "dict(net_arch=[64, 64])"
drill_env/DrillRig-v0: *drill
default: *drill
