# DrillRigCalibrated-v0: the rig identified from the measured record (Real et al. 2018) by
# `python -m drill_env calibrate`, one posterior draw per episode. The identified rig is fast:
# its bit (J_b ~ 1e-4 kg m^2) sits behind the soft shaft (k_b ~ 1.6 N m/rad), a 20 Hz torsional
# mode, and at 4 rad/s rotation is unstable at the record's WOBs with growth rates of tens to
# hundreds per second. A 20 Hz controller cannot hold it (the full-state oracle fails too, see
# docs/rig.md), so the task runs at the 100 Hz a lab rig's data acquisition gives easily, and
# its targets are WOBs inside the record's own range (mean WOB 526-598 N per 4 s window), where
# the model was identified, rather than the paper's friction levels far outside it.
model:
  preset: rig-calibrated
library: null
posterior: rig-calibrated
posterior_split: eval        # held-out draws by default; training configs ask for 'train'
wob_levels: [530.0, 560.0, 590.0]   # N: inside the record's range
control_period: 0.01         # s (100 Hz)
time_step: null              # the model's own: 1 ms for rig-calibrated (its top assembly is one
                             # rigid body), 0.1 ms for rig-calibrated-16s (four stiff disks)
episode_seconds: 20.0        # 2000 control steps, about 50 stick-slip periods of the record
success_tail_seconds: 10.0   # success is judged on the last 10 s
target_speed: 4.0            # rad/s
drive_span: 0.9
wob_span: 300.0              # N
action_exponent: 3.0
wob_max: 1500.0              # N
wob_rate_limit: 200.0        # N/s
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
