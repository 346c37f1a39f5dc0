# PPO without memory, trained for the model being wrong on the robust recurrent PPO's
# randomised plants (every episode on a plant drawn around the model: the mismatch tier's
# ranges; half of them with the drift tier's changes within the episode), and given the episode's integrals of
# the relative speed and WOB errors in its observation (error_integrals): what the LSTM
# learns to remember, a PI controller's integral term, as two observation entries. The
# randomised PPO without them loses episodes on every tier. 1M steps, the budget of
# configs/ppo.yml, the learning rate decaying linearly over them (2M steps did no better).
drill_env/DrillString-v0: &drill
  n_envs: 64
  n_timesteps: !!float 1e6
  policy: MlpPolicy
  normalize: true
  env_kwargs:
    plant_spread: mismatch
    drift_probability: 0.5
    error_integrals: true
  n_steps: 64
  batch_size: 1024
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: lin_3e-4
  ent_coef: 0.0
  clip_range: 0.2
  policy_kwargs: "dict(net_arch=[64, 64], log_std_init=-0.5)"
default: *drill
