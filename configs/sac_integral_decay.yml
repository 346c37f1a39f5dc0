# SAC on Stable Baselines Jax (train.py --algo sac --library sbx), as configs/sac_integral.yml
# (the randomised plant and drift, the error integrals in the observation), with two changes:
# * the learning rate decays linearly from 1e-3 to 0 over the run (lin_1e-3). At a constant
#   rate the failing seeds held the bit 5-12 % too fast at the window's three highest WOBs,
#   where the target speed is lowest (docs/agents_surface.md);
# * select_best: final: the model at the end is the one kept, the rate having decayed to 0.
#   The checkpoint of the highest evaluation return (SB3's rule) counts the escape from
#   stick-slip as well as the tail the success is judged on, and held the target less well.
# Five seeds, every tier: results/field-sac-integral-decay.json (docs/agents_surface.md).
drill_env/DrillString-v0: &drill
  n_envs: 16
  n_timesteps: !!float 1e6
  policy: MlpPolicy
  normalize: true
  env_kwargs:
    plant_spread: mismatch
    drift_probability: 0.5
    error_integrals: true
  learning_rate: lin_1e-3
  buffer_size: 1000000
  batch_size: 256
  gamma: 0.99
  tau: 0.005
  train_freq: 1
  gradient_steps: 4
  learning_starts: 10000
  policy_kwargs: "dict(net_arch=[64, 64])"
  select_best: final
default: *drill
