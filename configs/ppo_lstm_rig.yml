# RecurrentPPO (sb3-contrib, the rl-zoo's `ppo_lstm`) for the calibrated rig, full rig
# sensors: configs/ppo_rig.yml's calibrated entry with an LSTM in place of the 8-reading
# stack. The encoders read speed in steps of 0.31 rad/s over the 10 ms period, and the
# LSTM carries the average a single reading lacks. 16 envs x 256 steps (2.56 s sequences),
# learning rate decaying linearly to 0 (lin_3e-4), 1M steps.
drill_env/DrillRigCalibrated-v0: &rig
  n_envs: 16
  n_timesteps: !!float 1e6
  policy: MlpLstmPolicy
  normalize: true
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
  policy_kwargs: "dict(net_arch=[64, 64], log_std_init=-0.5, lstm_hidden_size=64)"
default: *rig
