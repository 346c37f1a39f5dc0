# PPO for the lab rigs, rl-zoo format (docs/rig.md, "Agents on the rig").
# * every friction level from the first update (curriculum_level: 2): the target WOB is an
#   observation, and a curriculum that starts on one level gives VecNormalize a constant
#   there; the next level then arrives at tens of standard deviations (clipped at 10), and
#   the policy never broke the bit free at 588.5 N;
# * the twist between the two encoders (twist_observation), which a rig with both reads;
# * configs/ppo.yml's 16 x 256 rollout (the field string's 64 x 64 held the rig's WOB 26 %
#   off target).
drill_env/DrillRig-v0: &rig
  n_envs: 16
  n_timesteps: !!float 5e5
  policy: MlpPolicy
  normalize: true
  env_kwargs:
    twist_observation: true
    curriculum_level: 2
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
# held-out ones (the env's default split). Its encoders read speed in steps of 0.31 rad/s
# over a 10 ms period, so the last 8 readings are stacked (80 ms); without the stack seed 0
# reached 11 % at 500 k steps and 44 % at 1M. It trains for 2M steps with the learning rate
# decaying linearly to 0 (lin_3e-4): at 1M steps and a constant rate the five seeds' IQM
# was 78 % (docs/rig.md).
drill_env/DrillRigCalibrated-v0:
  <<: *rig
  n_timesteps: !!float 2e6
  learning_rate: lin_3e-4
  frame_stack: 8
  env_kwargs:
    twist_observation: true
    curriculum_level: 2
    posterior_split: train
default: *rig
