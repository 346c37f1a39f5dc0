# Rig model calibrated by `python -m drill_env calibrate` on lab-rig-stick-slip.csv.gz.
# Data: F. F. Real, D. M. Lobo, T. G. Ritto, F. A. N. C. Pinto, Experimental analysis of stick-slip in drilling dynamics in a laboratory test-rig, J. Pet. Sci. Eng. 170 (2018) 755-762, doi:10.1016/j.petrol.2018.07.008.
# One parameter set for both ways of running it: replay against a record (validate) and on its own
# (simulate, continuation, envs). Posterior draws: calibrate --samples.
name: rig-calibrated-16s
n_pipe: 1
J_t: 0.0017271401213755462
J_p: 0.0008635700606877731
J_r: 0.0008635700606877731
J_b: 9.07945398417876e-05
c_rt: 0.0001
c_p: 1.1831556782275354
c_r: 1.1831556782275354
c_b: 0.12215748570987332
c_rb: 0.0001
k_p: 1621.0119162852527
k_r: 1621.0119162852527
k_b: 1.6210119162852528
R_b: 0.0125
wob: 575.594
lambda_b: 0.03966621950641911
stribeck_exponent: 1.0
mu_cb: 0.0011700362177987666
mu_sb: 0.41171198165227624
bit_law: paper
velocity_band: 0.001
drive: dc_motor
torque: 0.0
voltage: 6.0
voltage_max: 12.0
armature_resistance: 0.44210159188230425
armature_inductance: 0.001
torque_constant: 0.008198012684008986
emf_constant: 0.008198012684008986
gear_ratio: 30.0
encoder_cpr: 2048
sample_period: 0.001
current_noise_std: 0.02
measurement_delay: 0.0
time_step: 0.0001
