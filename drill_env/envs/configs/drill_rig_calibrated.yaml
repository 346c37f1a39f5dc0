# DrillRigCalibrated-v0: the rig identified from the measured record (Real et al. 2018), run
# free as the record's rig ran: preset rig-calibrated-free, the structure closed-loop block
# cross-validation selects (`python -m drill_env free-run`, docs/free_run.md), one draw of its
# free-running posterior per episode. The identified rig is fast: its bit (J_b 1e-4 kg m^2) sits
# behind the soft shaft (k_b ~ 1.9 N m/rad), a 20 Hz torsional mode, and its rotation is
# unstable at the record's WOBs with growth rates of tens per second. A 20 Hz controller cannot
# hold it, so the task runs at the 100 Hz a lab rig's data acquisition gives easily. Its targets
# lie at the record's operating point, where the model was identified: WOBs inside the
# record's range (mean WOB 526-598 N per 4 s window) and the bit at the record's mean top speed
# (8.2 rad/s at 6 V). The record's rig never slides steadily; at half that speed the model-based
# controllers, which saturate the drive at the start, see the first break-away throw the bit to
# about 15 rad/s and lose it there (docs/rig.md has the table at 4 rad/s). The earlier presets
# stay one keyword away: model=rig-calibrated posterior=rig-calibrated target_speed=4.0
model:
  preset: rig-calibrated-free
library: null
posterior: rig-calibrated-free
posterior_split: eval        # held-out draws by default; training configs ask for 'train'
wob_levels: [530.0, 560.0, 590.0]   # N: inside the record's range
control_period: 0.01         # s (100 Hz)
time_step: null              # the model's own: 0.25 ms for rig-calibrated-free (its bit's 1e-4
                             # kg m^2), 1 ms for rig-calibrated, 0.1 ms for rig-calibrated-16s
episode_seconds: 20.0        # 2000 control steps, about 50 stick-slip periods of the record
success_tail_seconds: 10.0   # success is judged on the last 10 s
target_speed: 8.0            # rad/s: the record's mean top speed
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
