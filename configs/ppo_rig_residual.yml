# Residual PPO on the calibrated rig (agents.residual): the policy's output, scaled by 0.5,
# is added to the action of the LQR with an observer, the best classical controller there
# (56 %, stick time 0.0027; five seeds of this entry: 100 %, 0.0026; docs/rig.md). A policy that outputs 0 is that controller, so
# training starts from its success and learns what it lacks: the WOB channel (the LQR holds
# the WOB at its target), the draws its nominal-model observer misreads, and the first
# break-away, which the observer's model often predicts too early (it lowers the voltage
# while the bit is still stuck; the bit encoder shows it).
# * Training episodes last 2.5 s instead of 20 s (episode_seconds; evaluation, and the
#   choice of best_model.zip, use the env's own 20 s episodes): every episode starts from
#   rest, so each sample holds eight times as many break-aways. On 20 s episodes the policy
#   stuck longer than the LQR (on 0.4's drive: 0.0030 against 0.0028 at 500k steps, 0.0033
#   at 1M).
# * 700k steps: at 500k two seeds of five still ran 5-7 % too fast on some draws (67 % and
#   56 %); at 700k both hold the speed band.
# * configs/ppo_rig.yml's calibrated entry otherwise, with a smaller initial exploration
#   (log_std_init -1: a spread of 0.18 in the summed action instead of 0.30).
drill_env/DrillRigCalibrated-v0: &rig
  n_envs: 16
  n_timesteps: !!float 7e5
  policy: MlpPolicy
  normalize: true
  frame_stack: 8
  residual: lqr-observer
  residual_scale: 0.5
  env_kwargs:
    twist_observation: true
    curriculum_level: 2
    posterior_split: train
    episode_seconds: 2.5
    success_tail_seconds: 1.0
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
