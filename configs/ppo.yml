# PPO hyperparameters, rl-zoo format: one entry per env id, plus a default.
# 64 envs x 64 steps keep the 4096-sample rollout of 16 x 256 but call the policy a
# quarter as often, and 1024-sample minibatches halve the gradient steps: learn() runs
# about twice as fast on 2 cores with the same success (docs/agents_benchmark.md, docs/benchmarks.md).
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
  policy_kwargs: "dict(net_arch=[64, 64], log_std_init=-0.5)"
# The rig keeps the previous hyperparameters: its results (docs/rig.md) were trained with
# them, and the field string's 64 x 64 setting held the rig's WOB 26 % off target (0 %
# success on seed 0; the 16 x 256 setting gave 67 % and 11 %).
drill_env/DrillRig-v0:
  <<: *drill
  n_envs: 16
  n_steps: 256
  batch_size: 512
default: *drill
