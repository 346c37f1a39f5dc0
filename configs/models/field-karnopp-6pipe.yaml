# A finer chain: six pipe disks sharing the pipe's inertia, segments six times stiffer,
# with the two-sided Karnopp bit law.
preset: field
n_pipe: 6
J_p: 466.6666666666667
k_p: 4200.0
c_p: 900.0
bit_law: karnopp
velocity_band: 0.001
