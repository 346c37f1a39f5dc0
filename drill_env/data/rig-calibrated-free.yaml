# Rig model fitted free-running by `python -m drill_env free-run` (structure drive+bit,
# selected by closed-loop block cross-validation) on lab-rig-stick-slip-long.csv.gz.
# Data: F. F. Real, D. M. Lobo, T. G. Ritto, F. A. N. C. Pinto, Experimental analysis of stick-slip in drilling dynamics in a laboratory test-rig, J. Pet. Sci. Eng. 170 (2018) 755-762, doi:10.1016/j.petrol.2018.07.008.
# The bit side's start: the replay fit rig-generalised-wob-ageing.yaml. No posterior draws.
# Made by (see docs/free_run.md):
#   python -m drill_env calibrate --data drill_env/data/lab-rig-stick-slip-long.csv.gz \
#       --laws generalised-wob-ageing,generalised-wob,exponential-wob-ageing --steps 0 --no-closed-loop \
#       --save-model rig-generalised-wob-ageing.yaml
#   python -m drill_env free-run --model rig-generalised-wob-ageing.yaml \
#       --data drill_env/data/lab-rig-stick-slip-long.csv.gz --structures drive,drive+wob,drive+bit,drive+bit+wob \
#       --generations 20 --save-model rig-calibrated-free.yaml --name rig-calibrated-free
name: rig-calibrated-free
n_pipe: 1
J_t: 0.0011736727476492406
J_p: 0.0005868363738246203
J_r: 0.0005868363738246203
J_b: 0.00031021852333521616
c_rt: 0.0001
c_p: 1.06205153551796
c_r: 1.06205153551796
c_b: 0.13514574853429054
c_rb: 0.0001
k_p: 1922.091939776645
k_r: 1922.091939776645
k_b: 1.1740448709016325
rigid_joint_ratio: 100.0
R_b: 0.0125
wob: 584.965
lambda_b: 0.064547312766564
stribeck_exponent: 1.678597167501814
wob_exponent: 0.41759022628366327
wob_reference: 585.0
contact_ageing: 0.04062714337710215
ageing_time: 0.00828341752818948
ageing_law: logarithmic
memory_slip: 0.7980163577204229
wob_torque_gain: 0.0
mu_cb: 0.0006987291916994764
mu_sb: 0.27265336706863924
bit_law: paper
velocity_band: 0.001
drive: dc_motor
torque: 0.0
voltage: 6.0
voltage_max: 12.0
armature_resistance: 0.4821295680807415
armature_inductance: 0.001
torque_constant: 0.010765256807840998
emf_constant: 0.010765256807840998
gear_ratio: 30.0
encoder_cpr: 2048
sample_period: 0.001
current_noise_std: 0.02
measurement_delay: 0.0
time_step: 0.001
