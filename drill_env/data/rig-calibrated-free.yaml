# Rig model fitted free-running by `python -m drill_env free-run` (structure drive+bit,
# selected by closed-loop block cross-validation, fed the record's median WOB held) on lab-rig-stick-slip-long.csv.gz.
# Data: F. F. Real, D. M. Lobo, T. G. Ritto, F. A. N. C. Pinto, Experimental analysis of stick-slip in drilling dynamics in a laboratory test-rig, J. Pet. Sci. Eng. 170 (2018) 755-762, doi:10.1016/j.petrol.2018.07.008.
# The bit side's start: the saturating-memory replay fit with the bit's inertia held.
# Posterior draws (2400, the free run's cost read as a likelihood): rig-calibrated-free-samples.csv.
# Made by (see docs/free_run.md): the replay fit, the cross-validation that selects drive+bit,
# then its whole-record fit alone (the same fit, bit for bit) with its posterior:
#   python -m drill_env calibrate --data drill_env/data/lab-rig-stick-slip-long.csv.gz \
#       --laws generalised-wob-saturating --hold J_b=1e-4 --steps 0 --no-cv --no-closed-loop \
#       --save-model rig-saturating-held.yaml
#   python -m drill_env free-run --model rig-saturating-held.yaml \
#       --data drill_env/data/lab-rig-stick-slip-long.csv.gz --structures drive,drive+bit --wob held \
#       --generations 20
#   python -m drill_env free-run --model rig-saturating-held.yaml \
#       --data drill_env/data/lab-rig-stick-slip-long.csv.gz --structures drive+bit --wob held --folds 0 \
#       --generations 20 --save-model rig-calibrated-free.yaml --name rig-calibrated-free \
#       --samples rig-calibrated-free-samples.csv
name: rig-calibrated-free
n_pipe: 1
J_t: 0.00102564899541391
J_p: 0.000512824497706955
J_r: 0.000512824497706955
J_b: 0.0001
c_rt: 0.0001
c_p: 1.0375089163120443
c_r: 1.0375089163120443
c_b: 0.10852280330198412
c_rb: 0.0001
k_p: 2099.011954850288
k_r: 2099.011954850288
k_b: 1.909635526167938
rigid_joint_ratio: 100.0
R_b: 0.0125
wob: 584.965
lambda_b: 0.08811909873178926
stribeck_exponent: 1.2013379833637137
wob_exponent: 0.23646934602157194
wob_reference: 585.0
contact_ageing: 0.24136919847094587
ageing_time: 0.03157606086509519
ageing_law: saturating
memory_slip: 0.40470719790787824
wob_torque_gain: 0.0
mu_cb: 0.00010799755576498945
mu_sb: 0.16631633914109828
bit_law: paper
velocity_band: 0.001
drive: dc_motor
torque: 0.0
voltage: 6.0
voltage_max: 12.0
armature_resistance: 0.4640006023175277
armature_inductance: 0.001
torque_constant: 0.009410871473910894
emf_constant: 0.009410871473910894
gear_ratio: 30.0
encoder_cpr: 2048
sample_period: 0.001
current_noise_std: 0.02
measurement_delay: 0.0
time_step: 0.00025
