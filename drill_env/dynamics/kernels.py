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
"""

from __future__ import annotations

from collections import namedtuple

import numpy as np
from numba import njit, prange, types
from numba.extending import overload

# packed-parameter offsets (kept in this file: numba freezes globals at compile time and
# keys its cache on this file only)
P_N = 0
P_CRT = 1
P_CRB = 2
P_RB = 3
P_LAMBDA = 4
P_MUC = 5
P_MUS = 6
P_LAW = 7
P_DV = 8
P_DRIVE = 9
P_VMAX = 10
P_RA = 11
P_LA = 12  # stored as 1/L
P_KT = 13
P_KE = 14
P_GEAR = 15
P_DELTA = 16  # Stribeck exponent delta of the bit law (1: the paper's exponential)
P_WEXP = 17  # exponent alpha of the WOB in the bit torque (1: proportional, the paper)
P_WREF = 18  # reference WOB of that law (N)
P_AGEING = 19  # contact ageing b: friction coefficient gained per e-fold of contact age (0: no memory)
P_AGE_RATE = 20  # 1 / theta_c (1/s)
P_SLIP_RATE = 21  # 1 / D_c (1/rad)
P_WGAIN = 22  # WOB's response to the torque on bit beta (N per N m; 0: the WOB is the command's)
P_AGE_FORM = 23  # the memory's growth with the contact's age: AGEING_LOG or AGEING_SATURATING
P_CHAIN = 24  # 1/J of each disk, then stiffnesses, then dampings

LAW_PAPER = 0
LAW_KARNOPP = 1
AGEING_LOG = 0  # Dieterich's: b ln(1 + theta / theta_c), without bound
AGEING_SATURATING = 1  # b (1 - exp(-theta / theta_c)): the contact's strength levels off at mu_sb + b
DRIVE_TORQUE = 0
DRIVE_DC_MOTOR = 1

STICK = 0
SLIP = 1
SLIP_POS = 1
SLIP_NEG = 2
BAND_FWD = 3
BAND_BWD = 4

MAX_EVENTS_PER_STEP = 16

WOB_LAW_KNEE = 0.05  # W / W_ref below which the WOB law is a quadratic through 0 (see bit_load)

# IEEE-safe fast-math subset: keeps NaN/inf semantics (no 'nnan'/'ninf') so bad states stay visible
_FAST = {"contract", "arcp", "nsz", "reassoc"}


@njit(cache=True, error_model="numpy", fastmath=_FAST)
def state_dim(n_disks: int) -> int:
    """Length of the state vector for a chain of ``n_disks`` disks."""
    return 2 * n_disks + 2


@njit(cache=True, error_model="numpy", fastmath=_FAST, inline="always")
def reaction_torque(z: np.ndarray, p: np.ndarray) -> float:
    """Torque the string applies to the bit, all but bit-rock friction (N m).

    ``tau_r = -k_b x_b + c_b (y_r - y_b) - c_rb y_b``; with the bit at rest this is the
    paper's ``T_ST = c_b y_r - k_b x_b``.
    """
    n = int(p[P_N])
    kb = p[P_CHAIN + n + n - 2]
    cb = p[P_CHAIN + n + (n - 1) + n - 2]
    yb = z[2 * n - 2]
    return -kb * z[2 * n - 3] + cb * (z[2 * n - 4] - yb) - p[P_CRB] * yb


@njit(cache=True, error_model="numpy", fastmath=_FAST, inline="always")
def bit_load(p: np.ndarray, wob: float) -> float:
    """Normal load the bit-rock friction sees at WOB ``wob`` (N): ``W_ref (W / W_ref)^alpha``.

    ``alpha = 1`` returns ``wob`` itself (the paper's torque, proportional to the WOB).
    Below :data:`WOB_LAW_KNEE` times ``W_ref`` a quadratic through 0 takes over, matching
    the power's value and slope at the knee: ``x^alpha`` has an infinite slope at 0 for
    ``alpha < 1``, which a continuation from zero WOB cannot step through. Odd in ``W``,
    so a step to a WOB just below 0 stays defined.
    """
    return load_of(wob, p[P_WEXP], p[P_WREF])


@njit(cache=True, error_model="numpy", fastmath=_FAST, inline="always")
def load_of(wob: float, alpha: float, ref: float) -> float:
    """:func:`bit_load` on scalars: the WOB law's exponent ``alpha`` and reference ``ref`` given."""
    if alpha == 1.0:
        return wob
    x = abs(wob) / ref
    if x >= WOB_LAW_KNEE:
        g = x**alpha
    else:
        k = WOB_LAW_KNEE
        g = k ** (alpha - 1.0) * x * ((2.0 - alpha) + (alpha - 1.0) * x / k)
    return ref * g if wob >= 0.0 else -(ref * g)


@njit(cache=True, error_model="numpy", fastmath=_FAST, inline="always")
def load_slope(wob: float, alpha: float, ref: float) -> float:
    """``d load_of / d wob``: the WOB law's slope at ``wob`` (1 for the proportional law)."""
    if alpha == 1.0:
        return 1.0
    x = abs(wob) / ref
    k = WOB_LAW_KNEE
    if x >= k:
        return alpha * x ** (alpha - 1.0)
    return k ** (alpha - 1.0) * ((2.0 - alpha) + 2.0 * (alpha - 1.0) * x / k)


@njit(cache=True, error_model="numpy", fastmath=_FAST, inline="always")
def responding_wob(wob: float, gain: float, torque: float) -> float:
    """The WOB the bit bears when it answers the torque on bit: ``max(W_set + beta tau_r, 0)`` (N).

    ``wob`` is the setpoint (the operator's, the env's action), ``gain`` the response
    ``beta`` (N per N m) and ``torque`` the shaft's torque on the bit. ``beta = 0`` returns
    the setpoint: the WOB is an input. The bit cannot pull, so the load stops at 0.
    """
    if gain == 0.0:
        return wob
    return max(wob + gain * torque, 0.0)


@njit(cache=True, error_model="numpy", fastmath=_FAST, inline="always")
def bit_wob(z: np.ndarray, p: np.ndarray, wob: float) -> float:
    """The WOB on the bit at state ``z`` for the setpoint ``wob`` (see :func:`responding_wob`)."""
    gain = p[P_WGAIN]
    if gain == 0.0:
        return wob
    return responding_wob(wob, gain, reaction_torque(z, p))


@njit(cache=True, error_model="numpy", fastmath=_FAST, inline="always")
def slip_friction(speed: float, p: np.ndarray, wob: float) -> float:
    """Sliding bit torque ``R_b W_b mu_b(w)`` for forward sliding at speed ``w`` (N m).

    ``mu_b(w) = mu_cb + (mu_sb - mu_cb) exp(-(lambda_b w)^delta)``. With ``delta = 1`` it
    is the paper's exponential law, evaluated without an absolute value so that the forward
    law is smooth through ``w = 0`` (the continuation's flows need it at break-away);
    ``delta = 2`` is the Gaussian Stribeck law (Armstrong-Helouvry), and other values the
    generalised law of Bo and Pavelescu. Backward sliding uses ``-slip_friction(-w)``.
    """
    load = bit_load(p, wob)
    return p[P_RB] * load * (p[P_MUC] + (p[P_MUS] - p[P_MUC]) * stribeck_decay(p[P_LAMBDA] * speed, p[P_DELTA]))


@njit(cache=True, error_model="numpy", fastmath=_FAST, inline="always")
def stribeck_decay(s: float, delta: float) -> float:
    """Stribeck factor ``exp(-s^delta)`` of the scaled speed ``s = lambda_b w``.

    ``delta = 1`` keeps the paper's ``exp(-s)`` (also for ``s < 0``); other exponents use
    ``|s|``, which is even and smooth through 0 for ``delta >= 1``.
    """
    if delta == 1.0:
        return np.exp(-s)
    return np.exp(-(abs(s) ** delta))


@njit(cache=True, error_model="numpy", fastmath=_FAST, inline="always")
def steady_memory_torque(speed: float, p: np.ndarray, wob: float) -> float:
    """Memory's share of the bit torque in steady sliding at ``speed`` (N m): ``R_b W_b b ln(1 + D_c / (theta_c |w|))``.

    Steady sliding holds the contact age at ``D_c / |w|``; 0 without memory. Diverges
    (slowly) as the speed goes to 0, where steady sliding ends.
    """
    ageing = p[P_AGEING]
    if ageing == 0.0:
        return 0.0
    w = max(abs(speed), 1e-300)
    ratio = p[P_AGE_RATE] / (p[P_SLIP_RATE] * w)  # theta / theta_c at the steady age D_c / |w|
    g = -np.expm1(-ratio) if p[P_AGE_FORM] == AGEING_SATURATING else np.log1p(ratio)
    return p[P_RB] * bit_load(p, wob) * ageing * g


@njit(cache=True, error_model="numpy", fastmath=_FAST, inline="always")
def ageing_factor(theta: float, age_rate: float, form: float = 0.0) -> float:
    """Memory term of the friction coefficient (multiplied by ``b``) at contact age ``theta``.

    ``form`` :data:`AGEING_LOG` (Dieterich's) ``ln(1 + theta / theta_c)``, or
    :data:`AGEING_SATURATING` ``1 - exp(-theta / theta_c)``. A contact age below 0 (a state
    set by hand, or a step of a predictor) counts as 0.
    """
    if form == AGEING_SATURATING:
        return -np.expm1(-max(theta, 0.0) * age_rate)
    return np.log1p(max(theta, 0.0) * age_rate)


@njit(cache=True, error_model="numpy", fastmath=_FAST, inline="always")
def ageing_slope(theta: float, age_rate: float, form: float = 0.0) -> float:
    """Slope of :func:`ageing_factor` in theta (1/s), taken at ``max(theta, 0)``: its slope from above at 0."""
    if form == AGEING_SATURATING:
        return age_rate * np.exp(-max(theta, 0.0) * age_rate)
    return age_rate / (1.0 + max(theta, 0.0) * age_rate)


@njit(cache=True, error_model="numpy", fastmath=_FAST, inline="always")
def static_torque(z: np.ndarray, p: np.ndarray, wob: float) -> float:
    """Break-away torque of the bit at state ``z``: ``R_b W_b (mu_sb + b ln(1 + theta / theta_c))`` (N m)."""
    n = int(p[P_N])
    theta = z[2 * n + 1]
    load = p[P_RB] * bit_load(p, bit_wob(z, p, wob))
    return load * p[P_MUS] + load * p[P_AGEING] * ageing_factor(theta, p[P_AGE_RATE], p[P_AGE_FORM])


@njit(cache=True, error_model="numpy", fastmath=_FAST, inline="always")
def drive_voltage(p: np.ndarray, command: float) -> float:
    """Armature voltage after the drive's saturation (V)."""
    vmax = p[P_VMAX]
    return min(max(command, -vmax), vmax)


# ---------------------------------------------------------------------------------------
# Private cores of the hot path (the public kernels further down are thin wrappers).
#
# Why they look the way they do (measured with perf on the 4-disk ``field`` preset):
#
# * Reference counting dominated the step loop (~60 % of the time, 270 -> 110 ns/step
#   once gone). Every array argument of an ``inline="always"`` helper becomes a fresh IR
#   variable: an ``NRT_incref`` where it is bound and an ``NRT_decref`` after its last use.
#   Numba's refcount pruning removes such a pair only within one basic block or a simple
#   diamond; when the helper touches an array inside a branch (``if mode == ...:
#   g[0] = ...``, ``if drive: ... p[...]``) the decrefs land in several branches and the
#   pair stays: dozens of atomic ``lock inc/dec`` per RK4 step. In ``advance_batch`` all
#   threads also hit the same counters (``params[b]`` etc. share the parent's meminfo),
#   so that cache line bounced between the cores and the batch hardly scaled.
#   Rule kept below: inside these cores arrays are read or written outside branches
#   only, and branches work on scalars. Dispatching to differently specialised inlined
#   copies (``if mode == STICK: _rk4(z, STICK, ...)``) breaks the rule and doubled the
#   step time again, so the mode stays a (well predicted) runtime branch on scalars.
#   Check: ``perf`` shows no ``lock incq/decq`` samples (NRT_incref/decref) in a run.
# * Packed-parameter loads and ``int(p[P_N])`` are hoisted into :class:`FieldConstants`, a named
#   tuple of scalars (registers, no refcount). LLVM must assume that stores to ``dz`` may
#   alias ``p``, so loading parameters inside the field meant reloading them.
# * The chain length: :func:`advance` calls the step loop with a literal ``n = 4`` for
#   the paper's string, so numba compiles a copy where every index is a constant and the
#   loops over the disks and over the state (``d = 2 n + 1``) unroll. Besides saving the
#   index arithmetic, this keeps LLVM from vectorising the length-``d`` RK4 loops: there
#   the 4-wide loads of ``k1..k4``, written a moment earlier by scalar stores, cannot be
#   store-forwarded and each stalls (the hottest instructions in the profile before).
# * ``exp`` is a libm call and all xmm registers are caller-saved: it is evaluated at the
#   top of the field, before the chain's values are live, which avoids spilling them.
# * The guards are returned as scalars instead of going through a scratch array, and the
#   step loop reuses the guards at the end of a step as those at the start of the next.
#
# The expressions are the old ones; the constants only pre-evaluate the leftmost factors
# of the same left-to-right products (``R_b W_b``, ``mu_s R_b W_b``, ``gear K_t``,
# ``K_e gear``, ``mu_s - mu_c``). The ``reassoc``/``contract`` fast-math flags (unchanged)
# let LLVM re-associate and fuse differently depending on the surrounding code, so
# results can differ from the previous build in the last bits (about one ulp per step).

FieldConstants = namedtuple(
    "FieldConstants",
    [
        "n",  # disks in the chain
        "ib",  # index of the bit speed, 2 n - 2
        "j0",  # offset of 1/J_0 in p (1/J_i at j0 + i)
        "k0",  # offset of k_1 in p (k_i at k0 + i - 1)
        "c0",  # offset of c_1 in p (c_i at c0 + i - 1)
        "jt",  # 1/J of the table
        "jb",  # 1/J of the bit
        "kb",  # stiffness collar-bit
        "cb",  # damping collar-bit
        "crt",  # table viscous loss
        "crb",  # bit viscous loss
        "dc",  # True for the DC-motor drive
        "u0",  # table torque command (torque drive)
        "vsat",  # saturated armature voltage (DC motor)
        "gkt",  # gear * K_t
        "keg",  # K_e * gear
        "ra",  # armature resistance
        "la",  # 1/L
        "paper",  # True for the paper's bit law
        "rbw",  # R_b * W_b (W_b: the friction's normal load, bit_load)
        "muc",  # mu_c
        "dmu",  # mu_s - mu_c
        "lam",  # Stribeck decay
        "delta",  # Stribeck exponent
        "tau_s",  # static torque mu_s R_b W_b of a fresh contact
        "dv",  # Karnopp velocity band
        "mem",  # True for friction with memory (contact_ageing > 0)
        "rbwa",  # R_b * W_b * b: torque per unit of the ageing factor
        "age_rate",  # 1 / theta_c
        "slip_rate",  # 1 / D_c
        "age_form",  # AGEING_LOG or AGEING_SATURATING
        "wresp",  # True when the WOB answers the torque on bit (wob_torque_gain != 0)
        "wset",  # WOB setpoint (N), ctrl[1]
        "wgain",  # beta: N of WOB per N m of torque on bit
        "walpha",  # exponent of the WOB law
        "wref",  # reference WOB of the WOB law
        "rb",  # R_b
        "mus",  # mu_s
        "ageing",  # b
    ],
)


@njit(cache=True, error_model="numpy", fastmath=_FAST, inline="always")
def field_constants(p: np.ndarray, ctrl: np.ndarray, n: int) -> FieldConstants:
    """Scalars of ``p`` and ``ctrl`` for a chain of ``n`` disks (see :class:`FieldConstants`).

    ``n`` must be ``int(p[P_N])``; it is an argument so that a compile-time constant can
    be passed (then all offsets fold and the loops over the chain unroll).
    """
    gear = p[P_GEAR]
    vmax = p[P_VMAX]
    wob = bit_load(p, ctrl[1])  # the setpoint's load: the bit's own with no response
    return FieldConstants(
        n,
        2 * n - 2,
        P_CHAIN,
        P_CHAIN + n,
        P_CHAIN + 2 * n - 1,
        p[P_CHAIN],
        p[P_CHAIN + n - 1],
        p[P_CHAIN + n + n - 2],
        p[P_CHAIN + n + (n - 1) + n - 2],
        p[P_CRT],
        p[P_CRB],
        int(p[P_DRIVE]) == DRIVE_DC_MOTOR,
        ctrl[0],
        min(max(ctrl[0], -vmax), vmax),
        gear * p[P_KT],
        p[P_KE] * gear,
        p[P_RA],
        p[P_LA],
        int(p[P_LAW]) == LAW_PAPER,
        p[P_RB] * wob,
        p[P_MUC],
        p[P_MUS] - p[P_MUC],
        p[P_LAMBDA],
        p[P_DELTA],
        p[P_MUS] * p[P_RB] * wob,
        p[P_DV],
        p[P_AGEING] > 0.0,
        p[P_RB] * wob * p[P_AGEING],
        p[P_AGE_RATE],
        p[P_SLIP_RATE],
        p[P_AGE_FORM],
        p[P_WGAIN] != 0.0,
        ctrl[1],
        p[P_WGAIN],
        p[P_WEXP],
        p[P_WREF],
        p[P_RB],
        p[P_MUS],
        p[P_AGEING],
    )


@njit(cache=True, error_model="numpy", fastmath=_FAST, inline="always")
def _consts(p: np.ndarray, ctrl: np.ndarray) -> FieldConstants:
    """Scalars of ``p`` and ``ctrl`` that the field and guards use (see :class:`FieldConstants`)."""
    return field_constants(p, ctrl, int(p[P_N]))


@njit(cache=True, error_model="numpy", fastmath=_FAST, inline="always")
def hoisted_field(z: np.ndarray, mode: int, p: np.ndarray, c: FieldConstants, dz: np.ndarray, row: int) -> None:
    """:func:`vector_field` on hoisted constants, into ``dz[row, row]``; arrays are touched outside branches only.

    ``dz`` is 2-D so that RK4 can keep its four stages in one array and inline the field
    once, in a loop over the stages (four inlined copies per step made compiling slow).
    """
    n = c.n
    ib = c.ib
    yb = z[ib]
    theta = z[2 * n + 1]
    # the Stribeck exponential first: exp is a call, and every xmm register is
    # caller-saved, so calling it before the chain's values are live avoids spills
    if mode == SLIP_POS:
        e = stribeck_decay(c.lam * yb, c.delta)
    elif mode == SLIP_NEG:
        e = stribeck_decay(c.lam * -yb, c.delta)
    else:
        e = 0.0
    # the memory: its torque and the contact age's rate (scalars; zero without memory)
    if c.mem:
        age_f = ageing_factor(theta, c.age_rate, c.age_form)
        # the slip speed |w| with the mode's sign: in forward (backward) slip the speed's
        # own (negated) value, so the field stays smooth through w = 0 where a step's
        # stages or a grazing orbit's Newton iterate cross it before the switch
        if mode == SLIP_POS:
            slip = yb
        elif mode == SLIP_NEG:
            slip = -yb
        else:
            slip = abs(yb)
        age_dot = 1.0 - theta * slip * c.slip_rate
    else:
        age_f = 0.0
        age_dot = 0.0
    # torque transmitted by each connection: acts + on disk i-1, - on disk i
    # (first pass stores it in dz's twist slots, which are overwritten below)
    for i in range(1, n):
        dz[row, 2 * i - 1] = p[c.k0 + i - 1] * z[2 * i - 1] + p[c.c0 + i - 1] * (z[2 * i] - z[2 * i - 2])
    y0 = z[0]
    current = z[2 * n - 1]
    if c.dc:
        u = c.gkt * current
        di = (c.vsat - c.ra * current - c.keg * y0) * c.la
    else:
        u = c.u0
        di = 0.0
    dz[row, 2 * n - 1] = di
    dz[row, 2 * n] = y0
    dz[row, 2 * n + 1] = age_dot
    # accelerations of the table and the inner disks (speed slots are even, torques odd)
    dz[row, 0] = (u - c.crt * y0 + dz[row, 1]) * c.jt
    for i in range(1, n - 1):
        dz[row, 2 * i] = (dz[row, 2 * i + 1] - dz[row, 2 * i - 1]) * p[c.j0 + i]
    # bit: connection torque read before the branch, acceleration written after it
    fb = dz[row, 2 * n - 3]
    if mode == STICK:
        ab = 0.0
    else:
        tau_r = -fb - c.crb * yb
        # the friction's normal load: the setpoint's, or the WOB as it answers the torque
        if c.wresp:
            rbw = c.rb * load_of(responding_wob(c.wset, c.wgain, tau_r), c.walpha, c.wref)
            tau_s = rbw * c.mus
            t_mem = rbw * c.ageing * age_f
        else:
            rbw = c.rbw
            tau_s = c.tau_s
            t_mem = c.rbwa * age_f
        if mode == SLIP_POS:
            tb = rbw * (c.muc + c.dmu * e) + t_mem
        elif mode == SLIP_NEG:
            tb = -(rbw * (c.muc + c.dmu * e) + t_mem)
        elif mode == BAND_FWD:
            tb = tau_s + t_mem
        else:
            tb = -(tau_s + t_mem)
        ab = (tau_r - tb) * c.jb
    dz[row, ib] = ab
    # twist rates last (they overwrite the connection torques)
    for i in range(1, n):
        dz[row, 2 * i - 1] = z[2 * i] - z[2 * i - 2]


@njit(cache=True, error_model="numpy", fastmath=_FAST, inline="always")
def _rk4(
    z: np.ndarray,
    mode: int,
    h: float,
    p: np.ndarray,
    c: FieldConstants,
    out: np.ndarray,
    ks: np.ndarray,
    tmp: np.ndarray,
) -> None:
    """:func:`rk4_step` on hoisted constants; the stage derivatives go to ``ks (4, d)``."""
    # state_dim, not z.shape[0]: with a literal n the trip count is a constant (see above)
    d = 2 * c.n + 2
    for i in range(d):
        tmp[i] = z[i]
    for s in range(4):
        hoisted_field(tmp, mode, p, c, ks, s)
        a = 0.5 * h if s < 2 else h
        for i in range(d):
            tmp[i] = z[i] + a * ks[s, i]
    h6 = h / 6.0
    for i in range(d):
        out[i] = z[i] + h6 * (ks[0, i] + 2.0 * (ks[1, i] + ks[2, i]) + ks[3, i])


@njit(cache=True, error_model="numpy", fastmath=_FAST)
def _field_chain4(
    t0: float, t1: float, t2: float, t3: float, t4: float, t5: float, t6: float, t7: float, t8: float, t9: float,
    mode: int, c: FieldConstants,
    k1: float, k2: float, k3: float, c1: float, c2: float, c3: float, jp: float, jr: float,
) -> tuple[float, float, float, float, float, float, float, float, float, float]:  # fmt: skip
    """:func:`hoisted_field` of the four-disk chain on scalars, for the paper's law without memory.

    State ``(y_t, x_p, y_p, x_r, y_r, x_b, y_b, i, angle, contact age)``; ``mode`` is
    STICK or SLIP. The same expressions as :func:`hoisted_field` for that case; the Karnopp law,
    other Stribeck exponents and memory take the general field (each branch here is
    compiled into every RK4 stage). A real call with scalars only (no reference counts):
    LLVM inlines it into each stage, and numba types it once.
    """
    e = np.exp(-(c.lam * t6)) if mode == SLIP else 0.0
    f1 = k1 * t1 + c1 * (t2 - t0)
    f2 = k2 * t3 + c2 * (t4 - t2)
    f3 = k3 * t5 + c3 * (t6 - t4)
    if c.dc:
        u = c.gkt * t7
        di = (c.vsat - c.ra * t7 - c.keg * t0) * c.la
    else:
        u = c.u0
        di = 0.0
    ab = 0.0 if mode == STICK else (-f3 - c.crb * t6 - c.rbw * (c.muc + c.dmu * e)) * c.jb
    return (
        (u - c.crt * t0 + f1) * c.jt,
        t2 - t0,
        (f2 - f1) * jp,
        t4 - t2,
        (f3 - f2) * jr,
        t6 - t4,
        ab,
        di,
        t0,
        0.0,
    )


@njit(cache=True, error_model="numpy", fastmath=_FAST, inline="always")
def _rk4_chain4_at(
    z0: float, z1: float, z2: float, z3: float, z4: float, z5: float, z6: float, z7: float, z8: float, z9: float,
    mode: int, h: float, c: FieldConstants,
    k1: float, k2: float, k3: float, c1: float, c2: float, c3: float, jp: float, jr: float,
) -> tuple[float, float, float, float, float, float, float, float, float, float]:  # fmt: skip
    """:func:`_rk4` for the four-disk chain with the state in registers.

    The same field and the same sums as :func:`hoisted_field` and :func:`_rk4` (``k1 + 2 (k2 +
    k3) + k4``), as straight-line code on scalars: a stage's argument and its rates never
    go through memory. Through arrays LLVM cannot tell that ``z``, ``out`` and the stage
    rows do not overlap, so every stage stored its values and loaded them back, on the
    critical path of four dependent stages. The chain's parameters come in as scalars
    (:func:`_chain4`).
    """
    r = 0.5 * h
    a0, a1, a2, a3, a4, a5, a6, a7, a8, a9 = _field_chain4(
        z0, z1, z2, z3, z4, z5, z6, z7, z8, z9, mode, c, k1, k2, k3, c1, c2, c3, jp, jr
    )
    b0, b1, b2, b3, b4, b5, b6, b7, b8, b9 = _field_chain4(
        z0 + r * a0, z1 + r * a1, z2 + r * a2, z3 + r * a3, z4 + r * a4,
        z5 + r * a5, z6 + r * a6, z7 + r * a7, z8 + r * a8, z9 + r * a9,
        mode, c, k1, k2, k3, c1, c2, c3, jp, jr,
    )  # fmt: skip
    d0, d1, d2, d3, d4, d5, d6, d7, d8, d9 = _field_chain4(
        z0 + r * b0, z1 + r * b1, z2 + r * b2, z3 + r * b3, z4 + r * b4,
        z5 + r * b5, z6 + r * b6, z7 + r * b7, z8 + r * b8, z9 + r * b9,
        mode, c, k1, k2, k3, c1, c2, c3, jp, jr,
    )  # fmt: skip
    e0, e1, e2, e3, e4, e5, e6, e7, e8, e9 = _field_chain4(
        z0 + h * d0, z1 + h * d1, z2 + h * d2, z3 + h * d3, z4 + h * d4,
        z5 + h * d5, z6 + h * d6, z7 + h * d7, z8 + h * d8, z9 + h * d9,
        mode, c, k1, k2, k3, c1, c2, c3, jp, jr,
    )  # fmt: skip
    h6 = h / 6.0
    return (
        z0 + h6 * (a0 + 2.0 * (b0 + d0) + e0),
        z1 + h6 * (a1 + 2.0 * (b1 + d1) + e1),
        z2 + h6 * (a2 + 2.0 * (b2 + d2) + e2),
        z3 + h6 * (a3 + 2.0 * (b3 + d3) + e3),
        z4 + h6 * (a4 + 2.0 * (b4 + d4) + e4),
        z5 + h6 * (a5 + 2.0 * (b5 + d5) + e5),
        z6 + h6 * (a6 + 2.0 * (b6 + d6) + e6),
        z7 + h6 * (a7 + 2.0 * (b7 + d7) + e7),
        z8 + h6 * (a8 + 2.0 * (b8 + d8) + e8),
        z9 + h6 * (a9 + 2.0 * (b9 + d9) + e9),
    )


@njit(cache=True, error_model="numpy", fastmath=_FAST, inline="always")
def _chain4(p: np.ndarray, c: FieldConstants) -> tuple[float, float, float, float, float, float, float, float]:
    """``(k_1, k_2, k_3, c_1, c_2, c_3, 1/J_p, 1/J_r)`` of a four-disk chain."""
    return p[c.k0], p[c.k0 + 1], p[c.k0 + 2], p[c.c0], p[c.c0 + 1], p[c.c0 + 2], p[c.j0 + 1], p[c.j0 + 2]


@njit(cache=True, error_model="numpy", fastmath=_FAST)
def _free_steps_chain4(
    z: np.ndarray,
    mode: int,
    t: float,
    h: float,
    step0: int,
    max_steps: int,
    p: np.ndarray,
    c: FieldConstants,
    g0_old: float,
    stuck_time: float,
    stuck_since_record: float,
    record_every: int,
    until_record: int,
    n_rec: int,
    rec_t: np.ndarray,
    rec_state: np.ndarray,
    rec_mode: np.ndarray,
    rec_stuck: np.ndarray,
) -> tuple[int, float, float, float, int, int]:
    """Whole steps of a four-disk chain while no guard crosses, the state in registers throughout.

    Takes steps ``step0, step0 + 1, ...`` (at most ``max_steps``) as :func:`advance` takes a
    step without a switch: RK4 with the same sums (on scalars, so its last bits may differ),
    the same guard test, the same sums of the stuck time, the same records. Stops before the
    first step in which the guard crosses,
    ``z`` left at that step's start for :func:`advance` to locate the switch. Returns
    ``(steps taken, stuck_time, stuck_since_record, g0, until_record, n_rec)``. Between
    steps the state never goes through memory (1.3-2x one string's speed). The paper's law
    without memory and with the WOB an input only (the lanes' case, and the bench's); other
    laws return at once and take the general steps.
    """
    if not c.paper or c.mem or c.delta != 1.0 or c.wresp:
        return 0, stuck_time, stuck_since_record, g0_old, until_record, n_rec
    k1, k2, k3, c1, c2, c3, jp, jr = _chain4(p, c)
    z0, z1, z2, z3, z4, z5, z6, z7, z8, z9 = z[0], z[1], z[2], z[3], z[4], z[5], z[6], z[7], z[8], z[9]
    stuck = mode == STICK
    done = 0
    while done < max_steps:
        o0, o1, o2, o3, o4, o5, o6, o7, o8, o9 = _rk4_chain4_at(
            z0, z1, z2, z3, z4, z5, z6, z7, z8, z9, mode, h, c, k1, k2, k3, c1, c2, c3, jp, jr
        )
        # :func:`_guard_values` for the paper's law without memory: one guard
        g0_new = c.tau_s - (-c.kb * o5 + c.cb * (o4 - o6) - c.crb * o6) if stuck else o6
        if g0_old >= 0.0 and g0_new < 0.0:
            break
        z0, z1, z2, z3, z4, z5, z6, z7, z8, z9 = o0, o1, o2, o3, o4, o5, o6, o7, o8, o9
        g0_old = g0_new
        if stuck:
            stuck_time += h
            stuck_since_record += h
        done += 1
        if record_every > 0:
            until_record -= 1
            if until_record == 0:
                until_record = record_every
                n_rec += 1
                rec_t[n_rec] = t + (step0 + done) * h
                rec_state[n_rec, 0], rec_state[n_rec, 1], rec_state[n_rec, 2] = z0, z1, z2
                rec_state[n_rec, 3], rec_state[n_rec, 4], rec_state[n_rec, 5] = z3, z4, z5
                rec_state[n_rec, 6], rec_state[n_rec, 7], rec_state[n_rec, 8] = z6, z7, z8
                rec_state[n_rec, 9] = z9
                rec_mode[n_rec] = mode
                rec_stuck[n_rec] = stuck_since_record
                stuck_since_record = 0.0
    z[0], z[1], z[2], z[3], z[4], z[5], z[6], z[7], z[8], z[9] = z0, z1, z2, z3, z4, z5, z6, z7, z8, z9
    return done, stuck_time, stuck_since_record, g0_old, until_record, n_rec


def _free_steps_n(  # noqa: ANN201
    z, mode, t, h, step0, max_steps, p, c, g0_old, stuck_time, stuck_since_record,  # noqa: ANN001
    record_every, until_record, n_rec, rec_t, rec_state, rec_mode, rec_stuck, n, free,  # noqa: ANN001
):  # fmt: skip
    """:func:`_free_steps_chain4` (same arguments) for literal ``n = 4`` and ``free = 1``; no steps otherwise.

    With no steps taken, the caller takes them the general way.

    Chosen while compiling (the overload below); this Python body runs under ``NUMBA_DISABLE_JIT=1``.
    """
    if n == 4 and free == 1:
        return _free_steps_chain4(
            z, mode, t, h, step0, max_steps, p, c, g0_old, stuck_time, stuck_since_record,
            record_every, until_record, n_rec, rec_t, rec_state, rec_mode, rec_stuck,
        )  # fmt: skip
    return 0, stuck_time, stuck_since_record, g0_old, until_record, n_rec


@overload(_free_steps_n, inline="always", prefer_literal=True)
def _free_steps_n_compiled(  # noqa: ANN202
    z, mode, t, h, step0, max_steps, p, c, g0_old, stuck_time, stuck_since_record,  # noqa: ANN001
    record_every, until_record, n_rec, rec_t, rec_state, rec_mode, rec_stuck, n, free,  # noqa: ANN001
):  # fmt: skip
    four = isinstance(n, types.IntegerLiteral) and n.literal_value == 4
    if four and isinstance(free, types.IntegerLiteral) and free.literal_value == 1:

        def run(  # noqa: ANN202
            z, mode, t, h, step0, max_steps, p, c, g0_old, stuck_time, stuck_since_record,  # noqa: ANN001
            record_every, until_record, n_rec, rec_t, rec_state, rec_mode, rec_stuck, n, free,  # noqa: ANN001
        ):  # fmt: skip
            return _free_steps_chain4(
                z, mode, t, h, step0, max_steps, p, c, g0_old, stuck_time, stuck_since_record,
                record_every, until_record, n_rec, rec_t, rec_state, rec_mode, rec_stuck,
            )  # fmt: skip

        return run

    def none(  # noqa: ANN202
        z, mode, t, h, step0, max_steps, p, c, g0_old, stuck_time, stuck_since_record,  # noqa: ANN001
        record_every, until_record, n_rec, rec_t, rec_state, rec_mode, rec_stuck, n, free,  # noqa: ANN001
    ):  # fmt: skip
        return 0, stuck_time, stuck_since_record, g0_old, until_record, n_rec

    return none


@njit(cache=True, error_model="numpy", fastmath=_FAST, inline="always")
def _guard_values(z: np.ndarray, mode: int, c: FieldConstants) -> tuple[int, float, float]:
    """:func:`guards` as scalars: ``(count, g0, g1)`` (``g1`` is 0 when unused).

    The state is read up front so that the branches below work on scalars only.
    """
    ib = c.ib
    yb = z[ib]
    theta = z[ib + 3]
    # reaction_torque: -k_b x_b + c_b (y_r - y_b) - c_rb y_b
    tau_r = -c.kb * z[ib - 1] + c.cb * (z[ib - 2] - yb) - c.crb * yb
    if c.wresp:  # the break-away's load is the WOB as it answers the torque
        rbw = c.rb * load_of(responding_wob(c.wset, c.wgain, tau_r), c.walpha, c.wref)
        tau_s = rbw * c.mus
        rbwa = rbw * c.ageing
    else:
        tau_s = c.tau_s
        rbwa = c.rbwa
    if c.mem:  # the static torque grows with the contact's age
        tau_s += rbwa * ageing_factor(theta, c.age_rate, c.age_form)
    dv = c.dv
    n_g = 1
    g1 = 0.0
    if c.paper:
        g0 = tau_s - tau_r if mode == STICK else yb
    elif mode == SLIP_POS:
        g0 = yb - dv
    elif mode == SLIP_NEG:
        g0 = -yb - dv
    else:
        n_g = 2
        if mode == STICK:
            g0 = tau_s - tau_r
            g1 = tau_s + tau_r
        elif mode == BAND_FWD:
            g0 = dv - yb
            g1 = tau_r - tau_s
        else:
            g0 = yb + dv
            g1 = -tau_r - tau_s
    return n_g, g0, g1


@njit(cache=True, error_model="numpy", fastmath=_FAST, inline="always")
def vector_field(z: np.ndarray, mode: int, p: np.ndarray, ctrl: np.ndarray, dz: np.ndarray) -> None:
    """Write ``dz = f_mode(z)`` for the chain in relative coordinates."""
    hoisted_field(z, mode, p, _consts(p, ctrl), dz.reshape((1, dz.shape[0])), 0)


@njit(cache=True, error_model="numpy", fastmath=_FAST)
def jacobian(z: np.ndarray, mode: int, p: np.ndarray, ctrl: np.ndarray, jac: np.ndarray) -> None:
    """Write the Jacobian ``df_mode/dz`` (square, ``state_dim``) into ``jac``."""
    n = int(p[P_N])
    j0 = P_CHAIN
    k0 = P_CHAIN + n
    c0 = P_CHAIN + 2 * n - 1
    jac[:, :] = 0.0
    for i in range(1, n):
        jac[2 * i - 1, 2 * i] = 1.0
        jac[2 * i - 1, 2 * i - 2] = -1.0
    # connection torque F_i = k x_i + c (y_i - y_{i-1}) adds +F_i/J to disk i-1, -F_i/J to disk i
    for i in range(1, n):
        k = p[k0 + i - 1]
        c = p[c0 + i - 1]
        # disk i-1 gains +F_i
        jinv = p[j0 + i - 1]
        jac[2 * i - 2, 2 * i - 1] += k * jinv
        jac[2 * i - 2, 2 * i] += c * jinv
        jac[2 * i - 2, 2 * i - 2] -= c * jinv
        # disk i loses F_i, unless it is the stuck bit
        if i == n - 1 and mode == STICK:
            continue
        jinv = 1.0 * p[j0 + i]
        jac[2 * i, 2 * i - 1] -= k * jinv
        jac[2 * i, 2 * i] -= c * jinv
        jac[2 * i, 2 * i - 2] += c * jinv
    jac[0, 0] -= p[P_CRT] * p[j0]
    jac[2 * n, 0] = 1.0
    ageing = p[P_AGEING]
    ia = 2 * n + 1  # contact age
    ib = 2 * n - 2  # bit speed
    if ageing > 0.0:
        theta = z[ia]
        yb = z[ib]
        # theta' = 1 - theta |w| / D_c, |w| with the mode's sign in slip (see hoisted_field)
        if mode == SLIP_POS:
            sign = 1.0
        elif mode == SLIP_NEG:
            sign = -1.0
        else:
            sign = 1.0 if yb > 0.0 else (-1.0 if yb < 0.0 else 0.0)
        jac[ia, ia] = -sign * yb * p[P_SLIP_RATE]
        jac[ia, ib] = -theta * p[P_SLIP_RATE] * sign
        if mode == SLIP_POS or mode == SLIP_NEG or mode == BAND_FWD or mode == BAND_BWD:
            # the bit torque's memory term +-R_b W b g(theta)
            slope_g = ageing_slope(theta, p[P_AGE_RATE], p[P_AGE_FORM])
            dt_dtheta = p[P_RB] * bit_load(p, bit_wob(z, p, ctrl[1])) * ageing * slope_g
            sign = 1.0 if mode == SLIP_POS or mode == BAND_FWD else -1.0
            jac[ib, ia] = -sign * dt_dtheta * p[j0 + n - 1]
    if int(p[P_DRIVE]) == DRIVE_DC_MOTOR:
        gear = p[P_GEAR]
        jac[0, 2 * n - 1] = gear * p[P_KT] * p[j0]
        jac[2 * n - 1, 2 * n - 1] = -p[P_RA] * p[P_LA]
        jac[2 * n - 1, 0] = -p[P_KE] * gear * p[P_LA]
    if mode != STICK:
        jb_inv = p[j0 + n - 1]
        jac[2 * n - 2, 2 * n - 2] -= p[P_CRB] * jb_inv
        if mode == SLIP_POS or mode == SLIP_NEG:
            # forward: T = S(w); backward: T = -S(-w); both give dT/dw = S'(+-w)
            w = z[2 * n - 2] if mode == SLIP_POS else -z[2 * n - 2]
            # d/dw exp(-(lam w)^d) = -d lam (lam w)^(d-1) exp(-(lam w)^d); d = 1 is the paper's law
            s_w = p[P_LAMBDA] * w
            delta = p[P_DELTA]
            slope = 1.0 if delta == 1.0 else delta * abs(s_w) ** (delta - 1.0) * (1.0 if s_w >= 0 else -1.0)
            load = bit_load(p, bit_wob(z, p, ctrl[1]))
            dmu = -p[P_RB] * load * (p[P_MUS] - p[P_MUC]) * p[P_LAMBDA] * slope * stribeck_decay(s_w, delta)
            jac[2 * n - 2, 2 * n - 2] -= dmu * jb_inv
        gain = p[P_WGAIN]
        wob = bit_wob(z, p, ctrl[1])
        if gain != 0.0 and wob > 0.0:
            # the WOB answers the torque on bit: T_b's load moves with tau_r = -k_b x_b + c_b (y_r - y_b) - c_rb y_b
            ib = 2 * n - 2
            age = ageing_factor(z[2 * n + 1], p[P_AGE_RATE], p[P_AGE_FORM]) * p[P_AGEING]
            if mode == SLIP_POS or mode == SLIP_NEG:
                w = z[ib] if mode == SLIP_POS else -z[ib]
                mu = p[P_MUC] + (p[P_MUS] - p[P_MUC]) * stribeck_decay(p[P_LAMBDA] * w, p[P_DELTA]) + age
            else:
                mu = p[P_MUS] + age
            sign = 1.0 if mode == SLIP_POS or mode == BAND_FWD else -1.0
            d_tb = sign * p[P_RB] * load_slope(wob, p[P_WEXP], p[P_WREF]) * mu * gain  # dT_b / dtau_r
            kb = p[k0 + n - 2]
            cb = p[c0 + n - 2]
            jac[ib, ib - 1] -= d_tb * -kb * jb_inv
            jac[ib, ib - 2] -= d_tb * cb * jb_inv
            jac[ib, ib] -= d_tb * -(cb + p[P_CRB]) * jb_inv


@njit(cache=True, error_model="numpy", fastmath=_FAST, inline="always")
def rk4_step(
    z: np.ndarray,
    mode: int,
    h: float,
    p: np.ndarray,
    ctrl: np.ndarray,
    out: np.ndarray,
    ks: np.ndarray,
    tmp: np.ndarray,
) -> None:
    """One classical Runge-Kutta step of size ``h`` within ``mode``; result in ``out``.

    ``ks (4, d)`` is scratch for the stage derivatives.
    """
    _rk4(z, mode, h, p, _consts(p, ctrl), out, ks, tmp)


@njit(cache=True, error_model="numpy", fastmath=_FAST, inline="always")
def guards(z: np.ndarray, mode: int, p: np.ndarray, ctrl: np.ndarray, g: np.ndarray) -> int:
    """Guard functions of ``mode`` (positive inside the mode); returns how many are active."""
    n_g, g0, g1 = _guard_values(z, mode, _consts(p, ctrl))
    g[0] = g0
    if n_g == 2:
        g[1] = g1
    return n_g


@njit(cache=True, error_model="numpy", fastmath=_FAST)
def _band_mode(z: np.ndarray, p: np.ndarray, ctrl: np.ndarray) -> int:
    tau_s = static_torque(z, p, ctrl[1])
    tau_r = reaction_torque(z, p)
    if tau_r > tau_s:
        return BAND_FWD
    if tau_r < -tau_s:
        return BAND_BWD
    return STICK


@njit(cache=True, error_model="numpy", fastmath=_FAST)
def transition(z: np.ndarray, mode: int, guard: int, p: np.ndarray, ctrl: np.ndarray) -> int:
    """Mode after ``guard`` of ``mode`` fires at state ``z``; projects ``z`` onto the switch."""
    n = int(p[P_N])
    ib = 2 * n - 2
    if int(p[P_LAW]) == LAW_PAPER:
        if mode == STICK:
            return SLIP
        z[ib] = 0.0
        if reaction_torque(z, p) < static_torque(z, p, ctrl[1]):
            return STICK
        return SLIP
    dv = p[P_DV]
    if mode == SLIP_POS:
        z[ib] = dv
        return _band_mode(z, p, ctrl)
    if mode == SLIP_NEG:
        z[ib] = -dv
        return _band_mode(z, p, ctrl)
    if mode == STICK:
        return BAND_FWD if guard == 0 else BAND_BWD
    if mode == BAND_FWD:
        if guard == 0:
            z[ib] = dv
            return SLIP_POS
        return STICK
    if guard == 0:
        z[ib] = -dv
        return SLIP_NEG
    return STICK


@njit(cache=True, error_model="numpy", fastmath=_FAST)
def consistent_mode(z: np.ndarray, mode: int, p: np.ndarray, ctrl: np.ndarray) -> int:
    """The mode the state must be in under the current controls.

    Called when controls change (a new WOB can make a stuck bit break away at once).
    A ``mode`` of -1 means unknown: it is inferred from the bit speed and torque.
    """
    n = int(p[P_N])
    yb = z[2 * n - 2]
    tau_s = static_torque(z, p, ctrl[1])
    tau_r = reaction_torque(z, p)
    if int(p[P_LAW]) == LAW_PAPER:
        if yb > 0.0:
            return SLIP
        if mode == SLIP and yb == 0.0 and tau_r >= tau_s:
            return SLIP
        return SLIP if tau_r >= tau_s else STICK
    dv = p[P_DV]
    if yb >= dv:
        return SLIP_POS
    if yb <= -dv:
        return SLIP_NEG
    return _band_mode(z, p, ctrl)


@njit(cache=True, error_model="numpy", fastmath=_FAST)
def advance(
    z: np.ndarray,
    mode: int,
    t: float,
    h: float,
    n_steps: int,
    p: np.ndarray,
    ctrl: np.ndarray,
    n: int,
    work: np.ndarray,
    acc: np.ndarray,
    ev_t: np.ndarray,
    ev_from: np.ndarray,
    ev_to: np.ndarray,
    ev_state: np.ndarray,
    n_ev: int,
    record_every: int,
    rec_t: np.ndarray,
    rec_state: np.ndarray,
    rec_mode: np.ndarray,
    rec_stuck: np.ndarray,
    free_steps: int,
) -> tuple[int, int]:
    """Advance ``z`` (in place) by ``n_steps`` steps of ``h`` from time ``t``, locating switches.

    Each switch inside a step is located on the RK4 solution, the state is moved to it
    and projected onto the switching surface, and the rest of the step is taken in the
    new mode: switches never wait for a step boundary.

    * ``acc[0] += time stuck``, ``acc[1] += stick entries``, ``acc[2] += switches``.
    * Switches are appended to ``ev_*`` from index ``n_ev`` while room remains; the
      returned count goes on past the room, so callers can tell.
    * When ``record_every > 0`` the state after every ``record_every``-th step goes to
      ``rec_*[1 + step // record_every]`` (``rec_stuck`` gets the stuck time since the
      previous record).
    * ``work`` is scratch of shape ``(k, dim)`` with ``k >= 6`` (callers pass 9).

    ``n == int(p[P_N])`` is the chain length. Passed as the literal 4 (from the ``...4``
    kernels) numba compiles a copy of the loop with every index constant and the loops
    over the disks unrolled (~2x per step for the paper's string); passed at run time it
    compiles the general loop. Python picks the kernel, so only the variant in use is
    ever compiled (both in one kernel made a first run compile for most of a minute).

    ``free_steps``, a literal 1 with the literal ``n = 4``, compiles in
    :func:`_free_steps_chain4`: runs of steps without a switch with the state in
    registers (1.3-2x one string's speed, for about a second more of compiling). The
    envs pass 0: a single env's step is a few microseconds of a ~100 us Python step.

    Returns ``(mode, n_ev)``. A real (not inlined) call: its array arguments are bound
    once per call, so the loop does no reference counting; the small kernels it uses are
    inlined into it and written so that none is left (see the note above
    :class:`FieldConstants`).
    """
    out = work[0]
    ks = work[1:5]
    tmp = work[5]
    c = field_constants(p, ctrl, n)
    d = 2 * n + 2  # state_dim (a constant in the n = 4 copy)
    stuck_since_record = 0.0
    stuck_time = acc[0]  # accumulated in a register, same sums in the same order
    n_rec = 0
    until_record = record_every  # countdown instead of a modulo per step
    # guards at the start of the step; after a step without a switch they are the guards
    # at its end (z is a copy of out), so each step evaluates them once. ``fresh`` asks
    # for them again (after a switch): one inlined call site instead of three, and one
    # for RK4 below (each inlined copy is compiled code to pay for at the first call)
    fresh = True
    n_g, g0_old, g1_old = 0, 0.0, 0.0
    # the laws _free_steps_chain4 takes: the paper's, memoryless, the WOB an input
    free_law = c.paper and not c.mem and c.delta == 1.0 and not c.wresp
    step = 0
    while step < n_steps:
        # the four-disk chain takes the steps without a switch in registers (with their
        # records); the step in which a guard crosses is taken the general way below. So is
        # the step after a switch (``fresh``), which evaluates the guards anew (the paper's
        # law has one: g1 stays 0)
        k = n_steps - step
        done = 0
        if not fresh and free_law:
            done, stuck_time, stuck_since_record, g0_old, until_record, n_rec = _free_steps_n(
                z, mode, t, h, step, k, p, c, g0_old, stuck_time, stuck_since_record,
                record_every, until_record, n_rec, rec_t, rec_state, rec_mode, rec_stuck, n, free_steps,
            )  # fmt: skip
        step += done
        if done < k:  # one step the general way: it has a switch, or follows one
            remaining = h
            n_switch = 0
            t_step = t + step * h
            while True:
                if fresh:
                    n_g, g0_old, g1_old = _guard_values(z, mode, c)
                    fresh = False
                # One RK4 call site serves the whole step (each inlined copy of the field is
                # compiled code a first call pays for): the whole remaining step first; when a
                # guard crosses, the trial steps of the Illinois method that locate the switch
                # on the RK4 solution (phase 1, once per crossing guard); then the step to the
                # earliest switch, or (chattering cut-off) the whole step in the current mode
                # (phase 2). The guard is evaluated on the RK4 step itself, so the switch lies
                # on the numerical solution and restarting from it keeps the method's order.
                theta_try = remaining
                phase = 0
                best = np.int64(-1)  # not a literal: ``transition`` is compiled for int64 once
                best_theta = remaining
                chatter = False
                g0_new, g1_new = 0.0, 0.0
                # the Illinois bracket [a, b] of the guard ``which``, its values ga >= 0 > gb
                which, both, g1_lo, g1_hi = 0, False, 0.0, 0.0
                a, b, ga, gb, side, theta, previous, tries = 0.0, remaining, 0.0, 0.0, 0, remaining, 0.0, 0
                while True:
                    _rk4(z, mode, theta_try, p, c, out, ks, tmp)
                    if phase == 2:
                        break
                    _, g0_new, g1_new = _guard_values(out, mode, c)
                    if phase == 0:
                        cross0 = g0_old >= 0.0 and g0_new < 0.0
                        cross1 = n_g == 2 and g1_old >= 0.0 and g1_new < 0.0
                        if not (cross0 or cross1):
                            break
                        # guard 0 first; guard 1 (if it crosses too) from its own bracket after
                        both = cross0 and cross1
                        which = 0 if cross0 else 1
                        ga = g0_old if cross0 else g1_old
                        gb = g0_new if cross0 else g1_new
                        g1_lo, g1_hi = g1_old, g1_new
                        phase = 1
                    else:
                        gt = g0_new if which == 0 else g1_new
                        tries += 1
                        done = gt == 0.0 or abs(theta - previous) <= 1e-13 * remaining
                        if not done:
                            if gt > 0.0:
                                a = theta
                                ga = gt
                                if side == 1:
                                    gb *= 0.5
                                side = 1
                            else:
                                b = theta
                                gb = gt
                                if side == -1:
                                    ga *= 0.5
                                side = -1
                            done = b - a <= 1e-14 * remaining
                        # converged to within 1e-13 of the step (or 100 tries): the state is
                        # projected onto the switching surface below, so which side of the
                        # root the trial lands on does not matter
                        if done or tries == 100:
                            if best < 0 or theta < best_theta:
                                best = which
                                best_theta = theta
                            if which == 0 and both:
                                which, ga, gb = 1, g1_lo, g1_hi
                            else:
                                chatter = n_switch >= MAX_EVENTS_PER_STEP
                                theta_try = remaining if chatter else best_theta
                                phase = 2
                                continue
                            a, b, side, theta, tries = 0.0, remaining, 0, remaining, 0
                    # the next trial: the secant through the bracket, or its midpoint
                    previous = theta
                    theta = (a * gb - b * ga) / (gb - ga)
                    if not (a < theta < b):
                        theta = 0.5 * (a + b)
                    theta_try = theta
                if best < 0 or chatter:
                    for i in range(d):
                        z[i] = out[i]
                    if best < 0:
                        g0_old = g0_new
                        g1_old = g1_new
                    else:
                        fresh = True
                    if mode == STICK:
                        stuck_time += remaining
                        stuck_since_record += remaining
                    break
                for i in range(d):
                    z[i] = out[i]
                if mode == STICK:
                    stuck_time += best_theta
                    stuck_since_record += best_theta
                new_mode = transition(z, mode, best, p, ctrl)
                t_step += best_theta
                remaining -= best_theta
                if new_mode != mode:
                    if new_mode == STICK:
                        acc[1] += 1.0
                    acc[2] += 1.0
                    if n_ev < ev_t.shape[0]:
                        ev_t[n_ev] = t_step
                        ev_from[n_ev] = mode
                        ev_to[n_ev] = new_mode
                        for i in range(d):
                            ev_state[n_ev, i] = z[i]
                    n_ev += 1
                mode = new_mode
                n_switch += 1
                fresh = True  # the state was projected and the mode changed
                if remaining <= 1e-15 * h:
                    break
            if record_every > 0:
                until_record -= 1
                if until_record == 0:
                    until_record = record_every
                    n_rec += 1
                    rec_t[n_rec] = t + (step + 1) * h
                    for i in range(d):
                        rec_state[n_rec, i] = z[i]
                    rec_mode[n_rec] = mode
                    rec_stuck[n_rec] = stuck_since_record
                    stuck_since_record = 0.0
            step += 1
    acc[0] = stuck_time
    return mode, n_ev


@njit(cache=True, error_model="numpy", fastmath=_FAST)
def _simulate_recorded(
    z0: np.ndarray,
    mode0: int,
    p: np.ndarray,
    ctrl: np.ndarray,
    h: float,
    n_steps: int,
    record_every: int,
    max_events: int,
    n_disks: int,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, int, np.ndarray]:
    """Integrate ``n_steps`` steps of ``h`` and record every ``record_every``-th state.

    ``n_disks == int(p[P_N])``: a literal from :func:`simulate_recorded4` (the unrolled
    four-disk loop), a runtime value from :func:`simulate_recorded`.

    Returns ``(t, states, modes, stuck_time_per_record, ev_t, ev_from, ev_to, n_events,
    ev_states)``; ``n_events`` may exceed ``max_events`` (then only the first are kept).
    """
    d = z0.shape[0]
    n_rec = n_steps // record_every + 1
    ts = np.empty(n_rec)
    states = np.empty((n_rec, d))
    modes = np.empty(n_rec, dtype=np.int8)
    stuck = np.zeros(n_rec)
    ev_t = np.empty(max_events)
    ev_from = np.empty(max_events, dtype=np.int8)
    ev_to = np.empty(max_events, dtype=np.int8)
    ev_state = np.empty((max_events, d))
    work = np.empty((9, d))
    acc = np.zeros(3)
    z = z0.copy()
    mode = consistent_mode(z, mode0, p, ctrl)
    ts[0] = 0.0
    for i in range(d):  # element loops: an array-to-slice assignment compiles numba's
        states[0, i] = z[i]  # shape-mismatch message formatting (~4 s of a cold start)
    modes[0] = mode
    mode, n_ev = advance(
        z,
        mode,
        0.0,
        h,
        n_steps,
        p,
        ctrl,
        n_disks,
        work,
        acc,
        ev_t,
        ev_from,
        ev_to,
        ev_state,
        np.int64(0),
        record_every,
        ts,
        states,
        modes,
        stuck,
        1,
    )
    return ts, states, modes, stuck, ev_t, ev_from, ev_to, n_ev, ev_state


_Recorded = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, int, np.ndarray]


@njit(cache=True, error_model="numpy", fastmath=_FAST)
def simulate_recorded(
    z0: np.ndarray,
    mode0: int,
    p: np.ndarray,
    ctrl: np.ndarray,
    h: float,
    n_steps: int,
    record_every: int,
    max_events: int,
) -> _Recorded:
    """:func:`_simulate_recorded` for any chain length (read from ``p``)."""
    return _simulate_recorded(z0, mode0, p, ctrl, h, n_steps, record_every, max_events, int(p[P_N]))


@njit(cache=True, error_model="numpy", fastmath=_FAST)
def simulate_recorded4(
    z0: np.ndarray,
    mode0: int,
    p: np.ndarray,
    ctrl: np.ndarray,
    h: float,
    n_steps: int,
    record_every: int,
    max_events: int,
) -> _Recorded:
    """:func:`simulate_recorded` for the paper's four-disk string (``n_pipe = 1``).

    The literal 4 compiles a copy of the step loop with every index constant and the
    loops over the disks unrolled (~2x per step). Callers choose the variant in Python
    (:func:`drill_env.dynamics.model.simulate`), so only the one in use is compiled.
    """
    return _simulate_recorded(z0, mode0, p, ctrl, h, n_steps, record_every, max_events, 4)


@njit(cache=True, error_model="numpy", fastmath=_FAST, inline="always")
def advance_string(
    b: int,
    states: np.ndarray,
    modes: np.ndarray,
    params: np.ndarray,
    ctrls: np.ndarray,
    h: float,
    n_steps: int,
    stats: np.ndarray,
    n_disks: int,
    free_steps: int,
) -> None:
    """Advance string ``b`` of a batch (the body shared by the batch kernels and the envs).

    ``free_steps`` as in :func:`advance` (the envs pass 0).
    """
    d = states.shape[1]
    z = states[b]
    p = params[b]
    ctrl = ctrls[b]
    work = np.empty((9, d))
    acc = np.zeros(3)
    no_t = np.empty(0)
    no_i = np.empty(0, dtype=np.int8)
    no_s = np.empty((0, d))
    mode = consistent_mode(z, int(modes[b]), p, ctrl)
    # runtime zeros, not literals: a literal would compile another copy of the step loop
    zero = np.int64(0)
    mode, _ = advance(
        z,
        mode,
        0.0,
        h,
        n_steps,
        p,
        ctrl,
        n_disks,
        work,
        acc,
        no_t,
        no_i,
        no_i,
        no_s,
        zero,
        zero,
        no_t,
        no_s,
        no_i,
        no_t,
        free_steps,
    )
    modes[b] = mode
    stats[b, 0] = acc[0]
    stats[b, 1] = acc[1]
    stats[b, 2] = acc[2]


@njit(cache=True, parallel=True, error_model="numpy", fastmath=_FAST)
def advance_batch(
    states: np.ndarray,
    modes: np.ndarray,
    params: np.ndarray,
    ctrls: np.ndarray,
    h: float,
    n_steps: int,
    stats: np.ndarray,
) -> None:
    """Advance many independent strings by ``n_steps`` steps of ``h``, in parallel.

    ``states (B, dim)`` and ``modes (B,)`` are updated in place; each string has its own
    packed parameters ``params (B, n_p)`` and constant controls ``ctrls (B, 2)``, and all
    have the same chain length. ``stats (B, 3)`` is overwritten with the stuck time (s),
    stick entries and switches of the call. Mode is re-checked first, so a stuck bit
    breaks away at once if a new WOB lowers its static torque below the reaction torque.
    """
    n_disks = int(params[0, P_N])
    for b in prange(states.shape[0]):
        # prange indices are unsigned: cast, so every batch kernel shares advance_string
        advance_string(np.int64(b), states, modes, params, ctrls, h, n_steps, stats, n_disks, 1)


@njit(cache=True, parallel=True, error_model="numpy", fastmath=_FAST)
def advance_batch4(
    states: np.ndarray,
    modes: np.ndarray,
    params: np.ndarray,
    ctrls: np.ndarray,
    h: float,
    n_steps: int,
    stats: np.ndarray,
) -> None:
    """:func:`advance_batch` for four-disk strings (the unrolled loop, see :func:`simulate_recorded4`)."""
    for b in prange(states.shape[0]):
        advance_string(np.int64(b), states, modes, params, ctrls, h, n_steps, stats, 4, 1)


@njit(cache=True, error_model="numpy", fastmath=_FAST, inline="always")
def _sample_string(
    b: int,
    states: np.ndarray,
    modes: np.ndarray,
    params: np.ndarray,
    ctrls: np.ndarray,
    h: float,
    per: int,
    stats: np.ndarray,
    cols: np.ndarray,
    samples: np.ndarray,
    wob_series: np.ndarray,
    n_disks: int,
) -> None:
    for k in range(samples.shape[1]):
        for j in range(cols.shape[0]):
            samples[b, k, j] = states[b, cols[j]]
        # the WOB of sample k, held over its steps (no branch: see the note on reference counts)
        ctrls[b, 1] = wob_series[b, k]
        advance_string(b, states, modes, params, ctrls, h, per, stats, n_disks, 1)


@njit(cache=True, parallel=True, error_model="numpy", fastmath=_FAST)
def advance_batch_sampled(
    states: np.ndarray,
    modes: np.ndarray,
    params: np.ndarray,
    ctrls: np.ndarray,
    h: float,
    per: int,
    stats: np.ndarray,
    cols: np.ndarray,
    samples: np.ndarray,
    wob_series: np.ndarray,
) -> None:
    """``samples.shape[1]`` calls of :func:`advance_batch` of ``per`` steps, in one call.

    Before each, the state columns ``cols`` go to ``samples[b, k]`` (shape ``(B, n,
    len(cols))``). ``wob_series`` of shape ``(B, n)`` sets ``ctrls[b, 1]``, the WOB, to
    ``wob_series[b, k]`` before call ``k`` (a measured WOB replayed into a free run; the
    mode is re-checked at each call, so a stuck bit answers a WOB change at once); a
    constant WOB is a constant row. Each string takes exactly the calls a Python loop over
    :func:`advance_batch` would make, so the numbers are the same, without a launch per
    sample (that loop was most of a closed-loop calibration's time).
    """
    n_disks = int(params[0, P_N])
    for b in prange(states.shape[0]):
        _sample_string(np.int64(b), states, modes, params, ctrls, h, per, stats, cols, samples, wob_series, n_disks)


@njit(cache=True, parallel=True, error_model="numpy", fastmath=_FAST)
def advance_batch_sampled4(
    states: np.ndarray,
    modes: np.ndarray,
    params: np.ndarray,
    ctrls: np.ndarray,
    h: float,
    per: int,
    stats: np.ndarray,
    cols: np.ndarray,
    samples: np.ndarray,
    wob_series: np.ndarray,
) -> None:
    """:func:`advance_batch_sampled` for four-disk strings (the unrolled loop)."""
    for b in prange(states.shape[0]):
        _sample_string(np.int64(b), states, modes, params, ctrls, h, per, stats, cols, samples, wob_series, 4)


@njit(cache=True, error_model="numpy", fastmath=_FAST)
def advance_batch_serial(
    states: np.ndarray,
    modes: np.ndarray,
    params: np.ndarray,
    ctrls: np.ndarray,
    h: float,
    n_steps: int,
    stats: np.ndarray,
) -> None:
    """:func:`advance_batch` on one thread.

    For small batches (a single env): a parallel launch waits on the thread pool, which
    costs milliseconds on a loaded machine, more than the work itself.
    """
    n_disks = int(params[0, P_N])
    for b in range(states.shape[0]):
        advance_string(b, states, modes, params, ctrls, h, n_steps, stats, n_disks, 1)


@njit(cache=True, error_model="numpy", fastmath=_FAST)
def advance_batch_serial4(
    states: np.ndarray,
    modes: np.ndarray,
    params: np.ndarray,
    ctrls: np.ndarray,
    h: float,
    n_steps: int,
    stats: np.ndarray,
) -> None:
    """:func:`advance_batch_serial` for four-disk strings (the unrolled loop)."""
    for b in range(states.shape[0]):
        advance_string(b, states, modes, params, ctrls, h, n_steps, stats, 4, 1)


@njit(cache=True, error_model="numpy", fastmath=_FAST)
def flow_with_sensitivity(
    z0: np.ndarray,
    mode: int,
    p: np.ndarray,
    ctrl: np.ndarray,
    duration: float,
    n_steps: int,
    phi: np.ndarray,
) -> np.ndarray:
    """Flow of one mode for ``duration`` (no switching) and its state sensitivity.

    Integrates ``z' = f(z)`` with ``Phi' = Df(z) Phi``, ``Phi(0) = I``, by RK4 with
    ``n_steps`` equal steps; writes ``Phi(duration)`` into ``phi`` and returns
    ``z(duration)``. Used by the continuation's shooting and segment conditions.
    """
    d = z0.shape[0]
    h = duration / n_steps
    z = z0.copy()
    for i in range(d):
        for j in range(d):
            phi[i, j] = 1.0 if i == j else 0.0
    jac = np.empty((d, d))
    kz = np.empty((4, d))
    kp = np.empty((4, d, d))
    zt = np.empty(d)
    pt = np.empty((d, d))
    dz = np.empty(d)
    weights = (0.0, 0.5, 0.5, 1.0)
    for _ in range(n_steps):
        for s in range(4):
            c = weights[s] * h
            if s == 0:  # element loops, not slice assignment (see _simulate_recorded)
                for i in range(d):
                    zt[i] = z[i]
                    for j in range(d):
                        pt[i, j] = phi[i, j]
            else:
                for i in range(d):
                    zt[i] = z[i] + c * kz[s - 1, i]
                for i in range(d):
                    for j in range(d):
                        pt[i, j] = phi[i, j] + c * kp[s - 1, i, j]
            vector_field(zt, mode, p, ctrl, dz)
            jacobian(zt, mode, p, ctrl, jac)
            # kp[s] = jac @ pt over jac's non-zeros (at most four a row): a BLAS call and
            # an allocation per stage were most of the continuation's time
            for i in range(d):
                kz[s, i] = dz[i]
                for j in range(d):
                    kp[s, i, j] = 0.0
                for m in range(d):
                    a = jac[i, m]
                    if a != 0.0:
                        for j in range(d):
                            kp[s, i, j] += a * pt[m, j]
        for i in range(d):
            z[i] += h / 6.0 * (kz[0, i] + 2.0 * kz[1, i] + 2.0 * kz[2, i] + kz[3, i])
        for i in range(d):
            for j in range(d):
                phi[i, j] += h / 6.0 * (kp[0, i, j] + 2.0 * kp[1, i, j] + 2.0 * kp[2, i, j] + kp[3, i, j])
    return z


@njit(cache=True, error_model="numpy", fastmath=_FAST)
def flow_end(z0: np.ndarray, mode: int, p: np.ndarray, ctrl: np.ndarray, duration: float, n_steps: int) -> np.ndarray:
    """:func:`flow_with_sensitivity`'s end state without the sensitivity (the same arithmetic, bit for bit).

    The continuation's residuals need only the state; its finite-difference columns call
    them twice for every Jacobian.
    """
    d = z0.shape[0]
    h = duration / n_steps
    z = z0.copy()
    kz = np.empty((4, d))
    zt = np.empty(d)
    dz = np.empty(d)
    weights = (0.0, 0.5, 0.5, 1.0)
    for _ in range(n_steps):
        for s in range(4):
            c = weights[s] * h
            if s == 0:
                for i in range(d):
                    zt[i] = z[i]
            else:
                for i in range(d):
                    zt[i] = z[i] + c * kz[s - 1, i]
            vector_field(zt, mode, p, ctrl, dz)
            for i in range(d):
                kz[s, i] = dz[i]
        for i in range(d):
            z[i] += h / 6.0 * (kz[0, i] + 2.0 * kz[1, i] + 2.0 * kz[2, i] + kz[3, i])
    return z


@njit(cache=True, error_model="numpy", fastmath=_FAST)
def flow_samples(
    z0: np.ndarray, mode: int, p: np.ndarray, ctrl: np.ndarray, duration: float, n_steps: int
) -> np.ndarray:
    """States along one mode's flow at ``n_steps + 1`` equally spaced times (RK4, no switching)."""
    d = z0.shape[0]
    h = duration / n_steps
    out = np.empty((n_steps + 1, d))
    work = np.empty((6, d))
    z = z0.copy()
    for i in range(d):  # element loops, not slice assignment (see _simulate_recorded)
        out[0, i] = z0[i]
    for k in range(n_steps):
        rk4_step(z, mode, h, p, ctrl, work[0], work[1:5], work[5])
        for i in range(d):
            z[i] = work[0, i]
            out[k + 1, i] = z[i]
    return out
