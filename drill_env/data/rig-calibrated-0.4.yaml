# Rig model calibrated by `python -m drill_env calibrate` on lab-rig-stick-slip-long.csv.gz.
# Data: F. F. Real, D. M. Lobo, T. G. Ritto, F. A. N. C. Pinto, Experimental analysis of stick-slip in drilling dynamics in a laboratory test-rig, J. Pet. Sci. Eng. 170 (2018) 755-762, doi:10.1016/j.petrol.2018.07.008.
# One parameter set for both ways of running it: replay against a record (validate) and on its own
# (simulate, continuation, envs). The top assembly (table, pipe disk, collar) is one rigid body
# (rigid_joint_ratio), so the simulator steps at the shaft's time scale; rigid_joint_ratio: 0 restores
# the stiff springs of the fit (same results within the posterior spread).
# Posterior draws: calibrate --samples.
# drill_env 0.4's rig-calibrated, kept by name: its drive (J_top, motor damping) was fitted in closed
# loop at the record's median WOB held constant; 0.5 fits it on free runs of every 4 s window at the
# record's measured WOB. The bit side is the same; its posterior draws as 0.4 shipped them are
# `posterior: rig-calibrated-0.4` (rig-calibrated's differ from them in the ninth digit).
name: rig-calibrated-0.4
n_pipe: 1
J_t: 0.002147912784748266
J_p: 0.001073956392374133
J_r: 0.001073956392374133
J_b: 0.00012997234811486659
c_rt: 0.0001
c_p: 1.169984037491068
c_r: 1.169984037491068
c_b: 0.10713129097337476
c_rb: 0.0001
k_p: 1274.5979796794502
k_r: 1274.5979796794502
k_b: 1.2745979796794502
rigid_joint_ratio: 100.0
R_b: 0.0125
wob: 584.965
lambda_b: 0.03478352049354603
stribeck_exponent: 1.0
wob_exponent: 0.26997042166677165
wob_reference: 585.0
mu_cb: 0.002093425035340873
mu_sb: 0.4037275426527265
bit_law: paper
velocity_band: 0.001
drive: dc_motor
torque: 0.0
voltage: 6.0
voltage_max: 12.0
armature_resistance: 0.41102330411604593
armature_inductance: 0.001
torque_constant: 0.007290125871922644
emf_constant: 0.007290125871922644
gear_ratio: 30.0
encoder_cpr: 2048
sample_period: 0.001
current_noise_std: 0.02
measurement_delay: 0.0
time_step: 0.001
