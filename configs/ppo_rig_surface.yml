# PPO for the rig's surface variant, rl-zoo format: motor current, the top encoder and the
# WOB load cell only (no bit encoder, so no twist reading either), every reading one control
# period (0.05 s) late, as `agents.compare --surface-only` evaluates. configs/ppo_rig.yml's
# settings, with the last 8 readings stacked (0.4 s), and the bit observer's estimates
# (observer: true, drill_env.envs.observer): the model-based estimate of the bit speed and
# the twist from those same readings, which the stack alone did not let PPO infer
# (33 % on seed 0 without it; docs/rig.md has the ablation).
drill_env/DrillRig-v0: &rig
  n_envs: 16
  # 1.2M steps on 15 s training episodes (the env's are 60 s; evaluation and the choice of
  # best_model.zip use those), the learning rate decaying linearly to 0. Every episode starts
  # from rest, and breaking the bit free at the third friction level (922.5 N) is what the
  # policies learn last: short episodes hold four times as many break-aways per sample. At
  # 1M steps on 60 s episodes and a constant rate the five seeds' IQM was 67 % (four failed
  # that level); at 2M steps on 60 s episodes it was 100 %, in 450 s of learn() a seed
  # against the 300 s target (bench --suite training).
  n_timesteps: !!float 1.2e6
  policy: MlpPolicy
  normalize: true
  frame_stack: 8
  env_kwargs:
    surface_only: true
    observer: true
    curriculum_level: 2
    episode_seconds: 15.0
    success_tail_seconds: 7.5
    overrides:
      measurement_delay: 0.05
  n_steps: 256
  batch_size: 512
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: lin_3e-4
  ent_coef: 0.0
  clip_range: 0.2
  policy_kwargs: "dict(net_arch=[64, 64], log_std_init=-0.5)"
default: *rig
