# PPO for the lab rigs, rl-zoo format. The rig keeps configs/ppo.yml's 16 x 256 rollout
# (the field string's 64 x 64 held the rig's WOB 26 % off target) and adds what a rig with
# two encoders reads for free: the twist between them (twist_observation). Without it the
# policy sees speeds and current only, and PPO held one friction level at a time
# (docs/rig.md, "Why PPO learned one level": that ablation and the curriculum fix).
drill_env/DrillRig-v0: &rig
  n_envs: 16
  n_timesteps: !!float 8e5
  policy: MlpPolicy
  normalize: true
  env_kwargs:
    twist_observation: true
  n_steps: 256
  batch_size: 512
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: !!float 3e-4
  ent_coef: 0.0
  clip_range: 0.2
  policy_kwargs: "dict(net_arch=[64, 64], log_std_init=-0.5)"
# The calibrated rig at 100 Hz: training on the posterior's train draws, evaluation on the
# held-out ones (the env's default split).
drill_env/DrillRigCalibrated-v0:
  <<: *rig
  env_kwargs:
    twist_observation: true
    posterior_split: train
default: *rig
