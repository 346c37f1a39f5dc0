# Recurrent PPO with full measurements, trained for the model being wrong: every episode
# on a plant drawn around the model (the mismatch tier's ranges: stiffnesses and inertias
# +-10 %, dampings +-20 %, friction +-3 %, Stribeck decay +-10 %), and every one with the
# drift tier's changes within the episode (friction steps or ramps up to +-5 %, one WOB
# setpoint move). The LSTM can integrate the speed error that the changed plant leaves,
# which a memoryless policy cannot. 2M steps, the learning rate decaying linearly over
# them. With drift in half the episodes the worst of five seeds held 80 % on the drift
# tier (over-speed after the friction fell and the setpoint rose); with drift in all of
# them every seed holds every tier (docs/agents_benchmark.md). Otherwise configs/ppo_lstm.yml.
drill_env/DrillString-v0: &drill
  n_envs: 64
  n_timesteps: !!float 2e6
  policy: MlpLstmPolicy
  normalize: true
  env_kwargs:
    plant_spread: mismatch
    drift_probability: 1.0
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
