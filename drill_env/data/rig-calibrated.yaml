# Rig model calibrated by `python -m drill_env calibrate` on lab-rig-stick-slip-long.csv.gz.
# Data: F. F. Real, D. M. Lobo, T. G. Ritto, F. A. N. C. Pinto, Experimental analysis of stick-slip in drilling dynamics in a laboratory test-rig, J. Pet. Sci. Eng. 170 (2018) 755-762, doi:10.1016/j.petrol.2018.07.008.
# One parameter set for both ways of running it: replay against a record (validate) and on its own
# (simulate, continuation, envs). The top assembly (table, pipe disk, collar) is one rigid body
# (rigid_joint_ratio), so the simulator steps at the shaft's time scale; rigid_joint_ratio: 0 restores
# the stiff springs of the fit (same results within the posterior spread).
# Posterior draws: calibrate --samples.
name: rig-calibrated
n_pipe: 1
J_t: 0.0019107636324951981
J_p: 0.0009553818162475991
J_r: 0.0009553818162475991
J_b: 0.00012997235094774602
c_rt: 0.0001
c_p: 1.1035070151508335
c_r: 1.1035070151508335
c_b: 0.10713129098168414
c_rb: 0.0001
k_p: 1274.5979793397205
k_r: 1274.5979793397205
k_b: 1.2745979793397204
rigid_joint_ratio: 100.0
R_b: 0.0125
wob: 584.965
lambda_b: 0.03478352048304715
stribeck_exponent: 1.0
wob_exponent: 0.2699704177039621
wob_reference: 585.0
contact_ageing: 0.0
ageing_time: 0.05
memory_slip: 0.05
mu_cb: 0.002093425035649541
mu_sb: 0.4037275427122735
bit_law: paper
velocity_band: 0.001
drive: dc_motor
torque: 0.0
voltage: 6.0
voltage_max: 12.0
armature_resistance: 0.46420840151812787
armature_inductance: 0.001
torque_constant: 0.00942250270987637
emf_constant: 0.00942250270987637
gear_ratio: 30.0
encoder_cpr: 2048
sample_period: 0.001
current_noise_std: 0.02
measurement_delay: 0.0
time_step: 0.001
