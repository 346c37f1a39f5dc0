# The paper's four-disk field string (Liu et al. 2017, Fig. 3), constant table torque.
preset: field
wob: 30000.0        # N
torque: 3200.0      # N m
