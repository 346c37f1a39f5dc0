# Residual PPO on the calibrated rig (agents.residual): the policy's output, scaled by 0.5,
# is added to the action of the LQR with an observer, the best classical controller there
# (89 %, stick time 0.0028; docs/rig.md). A policy that outputs 0 is that controller, so
# training starts from its success and learns what it lacks: the WOB channel (the LQR holds
# the WOB at its target) and the draws its nominal-model observer misreads.
# configs/ppo_rig.yml's calibrated entry otherwise, with a smaller initial exploration
# (log_std_init -1: a spread of 0.18 in the summed action instead of 0.30).
drill_env/DrillRigCalibrated-v0: &rig
  n_envs: 16
  n_timesteps: !!float 1e6
  policy: MlpPolicy
  normalize: true
  frame_stack: 8
  residual: lqr-observer
  residual_scale: 0.5
  env_kwargs:
    twist_observation: true
    curriculum_level: 2
    posterior_split: train
  n_steps: 256
  batch_size: 512
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: lin_3e-4
  ent_coef: 0.0
  clip_range: 0.2
  policy_kwargs: "dict(net_arch=[64, 64], log_std_init=-1.0)"
default: *rig
