# PPO on Stable Baselines Jax (train.py --algo ppo --library sbx): configs/ppo_integral.yml
# (randomised plants, drift in half the episodes, the error integrals in the observation),
# with one more policy keyword, as configs/ppo_sbx.yml has it: ortho_init=True gives the
# action layer SB3's initialisation (orthogonal, gain 0.01), without which sbx's PPO loses
# seeds (docs/agents_benchmark.md, "PPO on JAX"). Its rollout is 128 strings of 32 steps, the
# same 4096 samples as 64 of 64 in half the vector steps: sbx's per-step costs (the policy's
# call, its noise key, the wrappers) are per vector step, so a million steps take about two
# thirds of the time (bench --suite training), with the same success.
drill_env/DrillString-v0: &drill
  n_envs: 128
  n_timesteps: !!float 1e6
  policy: MlpPolicy
  normalize: true
  env_kwargs:
    plant_spread: mismatch
    drift_probability: 0.5
    error_integrals: true
  n_steps: 32
  batch_size: 1024
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: lin_3e-4
  ent_coef: 0.0
  clip_range: 0.2
  policy_kwargs: "dict(net_arch=[64, 64], log_std_init=-0.5, ortho_init=True)"
default: *drill
