# TQC on Stable Baselines Jax (train.py --algo tqc --library sbx), rl-zoo format.
# The same budget and update ratio as configs/sac_sbx.yml (16 envs, 4 gradient steps per
# vector step, 1M steps). The observations are normalised and the reward is not: a
# running return scale moves the critic's targets as the policy improves.
drill_env/DrillString-v0: &drill
  n_envs: 16
  n_timesteps: !!float 1e6
  policy: MlpPolicy
  normalize: {norm_obs: true, norm_reward: false}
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
