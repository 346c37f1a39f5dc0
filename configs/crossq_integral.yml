# CrossQ on Stable Baselines Jax (train.py --algo crossq --library sbx), trained for the
# model being wrong as configs/ppo_integral.yml is: every episode on a plant drawn around
# the model (the mismatch tier's ranges), half of them with the drift tier's changes within
# the episode, and the episode's integrals of the relative speed and WOB errors in the
# observation (error_integrals), the integral term a policy without memory needs to remove
# the offset a changed plant leaves. Otherwise configs/crossq_sbx.yml, with the reward
# normalised as configs/sac_integral.yml's is (with it raw, seed 0 held the WOB 3-7 % high
# in a quarter of the window's episodes).
drill_env/DrillString-v0: &drill
  n_envs: 16
  n_timesteps: !!float 1e6
  policy: MlpPolicy
  normalize: true
  env_kwargs:
    plant_spread: mismatch
    drift_probability: 0.5
    error_integrals: true
  learning_rate: !!float 1e-3
  buffer_size: 1000000
  batch_size: 256
  gamma: 0.99
  train_freq: 1
  gradient_steps: 4
  learning_starts: 10000
  policy_kwargs: "dict(net_arch=[64, 64])"
default: *drill
