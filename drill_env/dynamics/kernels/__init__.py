"""Numba kernels of the lumped torsional drill-string with exact stick/slip switching.

Everything here is a pure function over float64 arrays and floats, SI units, no hidden
state. The same vector field and Jacobian serve the integrator and the continuation.

Packed parameters ``p`` (see :func:`drill_env.dynamics.model.pack`) use the ``P_*``
offsets below; the disk inertias, connection stiffnesses and dampings follow at
``P_CHAIN``. Controls ``ctrl = [drive_command, wob]``: the drive command is the table
torque (N m) for the torque drive or the armature voltage (V) for the DC motor.

State layout for a chain of ``N`` disks (table 0, pipe disks, collar ``N-2``, bit ``N-1``)::

    z[0]      y_0   table speed (rad/s)
    z[2i-1]   x_i   twist phi_i - phi_{i-1} of connection i (rad), i = 1..N-1
    z[2i]     y_i   speed of disk i (rad/s)
    z[2N-1]   armature current (A); constant for the torque drive
    z[2N]     table angle phi_t (rad); the bit angle is phi_t + sum(x_i)
    z[2N+1]   contact age theta of the bit-rock contact (s): the friction's memory. With
              ``contact_ageing = 0`` (memoryless laws) it stays where it starts and acts on nothing.

Friction with memory (Dieterich's ageing law): the bit's friction coefficient gains
``b ln(1 + theta / theta_c)`` (or, saturating, ``b (1 - exp(-theta / theta_c))``, which levels
off at ``b``: ``P_AGE_FORM``); the contact age grows at one second per second while the
bit is stuck and relaxes over a slip distance ``D_c``: ``theta' = 1 - theta |w| / D_c``.
The longer the bit sticks, the more torque it takes to break it free; in steady sliding
``theta = D_c / w`` and the friction is ``mu(w) + b ln(1 + D_c / (theta_c w))``.

Modes: ``STICK`` (bit at rest, or inside the Karnopp band below break-away), ``SLIP``
(``SLIP_POS``), and for the Karnopp law ``SLIP_NEG``, ``BAND_FWD``, ``BAND_BWD`` (inside the
band but driven past the static torque).

The package's modules, bottom up: :mod:`.constants` (offsets and codes), :mod:`.laws`
(friction, load, break-away, reaction torque), :mod:`.field` (the field, Jacobian, guards and
transitions on hoisted constants), :mod:`.chain4` (the four-disk register path),
:mod:`.hybrid` (the integrator with exact switching), :mod:`.batch` (parallel drivers) and
:mod:`.flows` (the continuation's flows). Every public name is importable from here.
"""

from __future__ import annotations

from drill_env.bit_laws import (  # noqa: F401
    AGEING_DELAYED,
    AGEING_LOG,
    AGEING_POWER,
    AGEING_SATURATING,
    WOB_LAW_KNEE,
    ageing_factor,
    ageing_slope,
    load_of,
    load_slope,
    responding_wob,
    stribeck_decay,
)
from drill_env.dynamics.kernels.batch import (  # noqa: F401
    advance_batch,
    advance_batch4,
    advance_batch_sampled,
    advance_batch_sampled4,
    advance_batch_serial,
    advance_batch_serial4,
    advance_string,
    simulate_recorded,
    simulate_recorded4,
)
from drill_env.dynamics.kernels.constants import (  # noqa: F401
    BAND_BWD,
    BAND_FWD,
    DRIVE_DC_MOTOR,
    DRIVE_TORQUE,
    LAW_KARNOPP,
    LAW_PAPER,
    MAX_EVENTS_PER_STEP,
    P_AGE_EXP,
    P_AGE_FORM,
    P_AGE_RATE,
    P_AGEING,
    P_CHAIN,
    P_CRB,
    P_CRT,
    P_DELTA,
    P_DRIVE,
    P_DV,
    P_GEAR,
    P_ILIM,
    P_KE,
    P_KT,
    P_LA,
    P_LAMBDA,
    P_LAW,
    P_MUC,
    P_MUS,
    P_N,
    P_RA,
    P_RB,
    P_SLIP_RATE,
    P_VMAX,
    P_WEXP,
    P_WGAIN,
    P_WREF,
    SLIP,
    SLIP_NEG,
    SLIP_POS,
    STICK,
)
from drill_env.dynamics.kernels.field import (  # noqa: F401
    FieldConstants,
    consistent_mode,
    field_constants,
    guards,
    hoisted_field,
    jacobian,
    limited_voltage,
    rk4_step,
    transition,
    vector_field,
)
from drill_env.dynamics.kernels.flows import (  # noqa: F401
    flow_end,
    flow_samples,
    flow_with_sensitivity,
)
from drill_env.dynamics.kernels.hybrid import (  # noqa: F401
    StepRecord,
    SwitchLog,
    advance,
)
from drill_env.dynamics.kernels.laws import (  # noqa: F401
    bit_load,
    bit_wob,
    drive_voltage,
    reaction_torque,
    slip_friction,
    state_dim,
    static_torque,
    steady_memory_torque,
)
