# The field string driven by its DC top drive at the nominal voltage (the environments' model).
preset: field
drive: dc_motor
