# PPO on Stable Baselines Jax (train.py --algo ppo --library sbx), rl-zoo format.
# configs/ppo.yml's hyperparameters, and one more policy keyword: ortho_init=True gives
# the action layer SB3's initialisation (orthogonal, gain 0.01: every first action near the
# middle of its range). sbx's default initialises it as any other layer; with it two seeds
# of five learned to hold the bit out of stick-slip in 35 % of the episodes
# (docs/agents_benchmark.md, "PPO on JAX").
drill_env/DrillString-v0: &drill
  n_envs: 64
  n_timesteps: !!float 1e6
  policy: MlpPolicy
  normalize: true
  n_steps: 64
  batch_size: 1024
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: !!float 3e-4
  ent_coef: 0.0
  clip_range: 0.2
  policy_kwargs: "dict(net_arch=[64, 64], log_std_init=-0.5, ortho_init=True)"
default: *drill
