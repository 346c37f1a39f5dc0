# RecurrentPPO (sb3-contrib, the rl-zoo's `ppo_lstm`) for the benchmark's surface variant:
# no bit encoder, every reading 0.25 s late. The LSTM carries what a memoryless policy
# lacks there: whether the string has already been brought back to rotation.
# 64 envs x 64 steps (the LSTM sees 16 s sequences), 1024-sample minibatches and a
# learning rate decaying linearly to 0 over 2M steps ("lin_3e-4", the rl-zoo's schedule
# syntax): the evaluation return no longer collapses late in training. 2M steps take
# 11-18 min on one core; at 1M steps two seeds in five reached 90 %, at 2M three.
drill_env/DrillString-v0: &drill
  n_envs: 64
  n_timesteps: !!float 2e6
  policy: MlpLstmPolicy
  normalize: true
  env_kwargs:
    surface_only: true
    overrides:
      measurement_delay: 0.25
  n_steps: 64
  batch_size: 1024
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: lin_3e-4
  ent_coef: 0.0
  clip_range: 0.2
  policy_kwargs: "dict(net_arch=[64, 64], log_std_init=-0.5, lstm_hidden_size=64)"
default: *drill
