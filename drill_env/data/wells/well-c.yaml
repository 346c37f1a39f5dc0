# Well C of Aarsnes & Shor: a deeper well with a 60 deg tangent, the stick-dominated field case.
# Source: U. J. F. Aarsnes, R. J. Shor, "Torsional vibrations with bit off bottom: modeling,
# characterization and field data validation", J. Petroleum Sci. Eng. 163 (2018) 712-721,
# section 5.4 and its survey sketch: kick-off at 300 m, building at 3 deg/30 m to a 60 deg
# tangent, dropping at 2 deg/30 m to 35 deg below 1550 m; the bit off bottom at 2953 m, one of
# the two depths the paper fits; the same 230 m 5 3/4 in BHA and monodiameter drill pipe as its
# other wells; "a lower RPM". The paper gives neither the pipe sizes nor the friction factors
# fitted there: they are Well A's (drill_env/data/wells/well-a.yaml), and the speed is the
# 40 rpm of the authors' open model. A reconstruction: docs/wave.md says what is assumed.
name: well-c
source: Aarsnes & Shor (2018) Well C, reconstructed from its survey sketch; string, mud and friction as well-a
survey:
  - [0, 0, 0]
  - [300, 0, 0]
  - [900, 60, 0]
  - [1550, 60, 0]
  - [1925, 35, 0]
  - [2953, 35, 0]
sections:
  - {name: drill pipe, length: 2723, outer_diameter: 0.127, inner_diameter: 0.10861}
  - {name: BHA, length: 230, outer_diameter: 0.14605, inner_diameter: 0.071438}
casing_shoe: 1000
friction: {cased_static: 0.40, cased_kinetic: 0.22, open_static: 0.45, open_kinetic: 0.25}
side_weakening: step
weakening_speed: 1.0
mud_density: 1200
mud_damping: 0.1
top_drive_inertia: 2000
top_drive_torque_max: 60000
rpm: 40
wob: 0
cell_size: 10
