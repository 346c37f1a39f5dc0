# PPO trained on mismatched plants (domain randomisation over the mismatch tier's ranges:
# stiffnesses and inertias +-10 %, dampings +-20 %, friction +-3 %, Stribeck decay +-10 %).
# 64 envs x 64 steps keep the 4096-sample rollout of 16 x 256 but call the policy a
# quarter as often, and 1024-sample minibatches halve the gradient steps: learn() runs
# about twice as fast on 2 cores with the same success (docs/agents_benchmark.md, docs/benchmarks.md).
drill_env/DrillString-v0: &drill
  n_envs: 64
  n_timesteps: !!float 1e6
  policy: MlpPolicy
  env_kwargs:
    plant_spread: mismatch
  normalize: true
  n_steps: 64
  batch_size: 1024
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: !!float 3e-4
  ent_coef: 0.0
  clip_range: 0.2
  policy_kwargs: "dict(net_arch=[64, 64], log_std_init=-0.5)"
drill_env/DrillRig-v0: *drill
default: *drill
