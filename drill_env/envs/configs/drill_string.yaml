# DrillString-v0: the paper's field string driven by its soft DC top drive at the nominal
# voltage (647.5 V); multistable window 27.20 - 29.90 kN (continuation, see README).
model:
  preset: field
  drive: dc_motor
  encoder_cpr: 4096          # counts/rev after quadrature decoding, top and bottom
  current_noise_std: 2.0     # A
library: field-dc-motor      # attractor library the curriculum samples initial states from
map_starts: field-dc-motor   # states across the stability map's multistable band (reset option region)
curriculum_region: null      # 'multistable': every reset draws (WOB, voltage) across the band
control_period: 0.25         # s (4 Hz)
time_step: 0.025             # s, integrator step (switches located inside steps)
episode_seconds: 300.0       # 1200 control steps: room to leave the window and come back
drive_span: 0.3              # voltage = nominal * (1 + 0.3 u0)
wob_span: 8000.0             # N: WOB command = target + 8000 u1
action_exponent: 3.0         # u = sign(a) |a|^3: fine steps near the target, full span at |a| = 1
wob_max: 60000.0             # N
wob_rate_limit: 2000.0       # N/s: hook load cannot jump
wob_lag: 1.0                 # s: first-order lag of the WOB actuator
wob_noise_std: 50.0          # N: hook-load sensor noise
speed_bound: 20.0            # rad/s: encoder speed range in the observation
surface_only: false
curriculum_level: 0
reward:
  stick: 2.0                 # per unit fraction of the interval stuck
  wob_tracking: 2.0          # per unit relative WOB error
  bit_speed_tracking: 1.0    # per unit relative error to the rotation speed at the target WOB
  rop: 1.0                   # per unit of (WOB x bit speed) relative to its target value, capped at 1
  effort: 0.05               # per unit squared change of the action
  on_target: 1.0            # bump exp(-(dW/W* / 2 %)^2 - (dw/w* / 5 %)^2), while not stuck
