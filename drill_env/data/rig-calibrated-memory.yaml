# Rig model calibrated by `python -m drill_env calibrate` on lab-rig-stick-slip-long.csv.gz.
# Data: F. F. Real, D. M. Lobo, T. G. Ritto, F. A. N. C. Pinto, Experimental analysis of stick-slip in drilling dynamics in a laboratory test-rig, J. Pet. Sci. Eng. 170 (2018) 755-762, doi:10.1016/j.petrol.2018.07.008.
# One parameter set for both ways of running it: replay against a record (validate) and on its own
# (simulate, continuation, envs). The top assembly (table, pipe disk, collar) is one rigid body
# (rigid_joint_ratio), so the simulator steps at the shaft's time scale; rigid_joint_ratio: 0 restores
# the stiff springs of the fit (same results within the posterior spread).
# Posterior draws: calibrate --samples.
name: rig-calibrated-memory
n_pipe: 1
J_t: 0.0012353549688061576
J_p: 0.0006176774844030788
J_r: 0.0006176774844030788
J_b: 7.05799079643111e-05
c_rt: 0.0001
c_p: 1.066740288687811
c_r: 1.066740288687811
c_b: 0.102321822412792
c_rb: 0.0001
k_p: 1842.2799474542128
k_r: 1842.2799474542128
k_b: 1.8422799474542129
rigid_joint_ratio: 100.0
R_b: 0.0125
wob: 584.965
lambda_b: 0.042760400726703174
stribeck_exponent: 1.0
wob_exponent: 0.32637127805685484
wob_reference: 585.0
contact_ageing: 0.047322220856242846
ageing_time: 0.010484268103822813
memory_slip: 0.4357897360363172
mu_cb: 0.0004724510721627454
mu_sb: 0.30366991304103214
bit_law: paper
velocity_band: 0.001
drive: dc_motor
torque: 0.0
voltage: 6.0
voltage_max: 12.0
armature_resistance: 0.48303695386231127
armature_inductance: 0.001
torque_constant: 0.01087187515503709
emf_constant: 0.01087187515503709
gear_ratio: 30.0
encoder_cpr: 2048
sample_period: 0.001
current_noise_std: 0.02
measurement_delay: 0.0
time_step: 0.001
