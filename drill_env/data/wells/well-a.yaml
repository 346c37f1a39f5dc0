# Well A of Aarsnes & Shor: a 2500 m directional well with the bit off bottom.
# Sources:
#   the well's path and BHA: U. J. F. Aarsnes, R. J. Shor, "Torsional vibrations with bit off
#   bottom: modeling, characterization and field data validation", J. Petroleum Sci. Eng. 163
#   (2018) 712-721 (vertical to 1500 m, building at 3 deg/30 m to 60 deg, a 60 deg section to
#   the bit at 2500 m; a 230 m 5 3/4 in BHA below monodiameter drill pipe; 60 rpm);
#   the rest (pipe sizes, steel, mud, casing shoe, friction factors per hole section, the mud's
#   drag, the top drive's inertia): the public reconstruction of Well A in romanshor/DrillPyze
#   (config.py, well_a). docs/wave.md lists where the authors' own open model
#   (Open-Source-Drilling-Community/Aarsnes-and-Shor-Torsional-Model) differs.
name: well-a
source: Aarsnes & Shor (2018) Well A; pipe, mud and friction as the public reconstruction (DrillPyze) has them
survey:            # [measured depth m, inclination deg, azimuth deg]
  - [0, 0, 0]
  - [1500, 0, 0]
  - [2100, 60, 0]
  - [2500, 60, 0]
sections:          # from the top drive down
  - {name: drill pipe, length: 2270, outer_diameter: 0.127, inner_diameter: 0.10861}
  - {name: BHA, length: 230, outer_diameter: 0.14605, inner_diameter: 0.071438}
casing_shoe: 1000
friction: {cased_static: 0.40, cased_kinetic: 0.22, open_static: 0.45, open_kinetic: 0.25}
side_weakening: step
weakening_speed: 1.0
mud_density: 1200
mud_damping: 0.1
top_drive_inertia: 2000
top_drive_torque_max: 60000
rpm: 60
wob: 0
cell_size: 10
