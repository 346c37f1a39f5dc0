# DrillRig-v0: the paper's lab rig (12 V gear motor, shaft 1 or 2). The rig has
# no multistable window (continuation: constant rotation loses stability at H ~ 197 N, before
# permanent sticking begins at BEB ~ 572 N), so episodes start as the paper's tests do: from
# rest with the bit stuck, at the WOB of one of the three friction levels.
model:
  preset: rig-shaft1
library: null
wob_levels: [230.5, 588.5, 922.5]   # N: break-away torque 2.305, 5.885, 9.225 N m
control_period: 0.05         # s (20 Hz)
time_step: 0.0001            # s
episode_seconds: 60.0        # 1200 control steps
target_speed: 4.0            # rad/s: the episode's nominal voltage holds this speed at its WOB
drive_span: 0.9              # voltage = V_nom (1 + 0.9 u0), saturating at 12 V
wob_span: 300.0              # N
action_exponent: 3.0         # u = sign(a) |a|^3, as DrillString-v0
wob_max: 1500.0              # N
wob_rate_limit: 200.0        # N/s: the rotary handle under the rock sample
wob_lag: 0.5                 # s
wob_noise_std: 2.0           # N
speed_bound: 40.0            # rad/s
surface_only: false
curriculum_level: 0
reward:
  stick: 2.0
  wob_tracking: 2.0
  bit_speed_tracking: 1.0
  rop: 1.0
  effort: 0.05
  on_target: 1.0
