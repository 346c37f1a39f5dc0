"""The vector field, its Jacobian, the guards and the mode transitions, on constants hoisted out of the parameters."""

from __future__ import annotations

from collections import namedtuple

import numpy as np
from numba import njit

from drill_env.bit_laws import (
    ageing_factor,
    ageing_slope,
    load_of,
    load_slope,
    responding_wob,
    shaft_torque,
    stribeck_decay,
)
from drill_env.dynamics.kernels.constants import (
    _FAST,
    BAND_BWD,
    BAND_FWD,
    DRIVE_DC_MOTOR,
    LAW_PAPER,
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
from drill_env.dynamics.kernels.laws import bit_load, bit_wob, drive_voltage, reaction_torque, static_torque

# ---------------------------------------------------------------------------------------
# Private cores of the hot path (the public kernels further down are thin wrappers).
# The rules they keep, and why:
#
# * No reference counting in the step loop. Every array argument of an ``inline="always"``
#   helper becomes a fresh IR variable with an ``NRT_incref``/``NRT_decref`` pair, which
#   numba prunes only within one basic block or a simple diamond; in ``advance_batch`` all
#   threads would also hit the same counters. So inside these cores arrays are read or
#   written outside branches only, branches work on scalars, and the mode stays a runtime
#   branch on scalars (dispatching to specialised inlined copies breaks the rule). Check:
#   ``perf`` shows no ``lock incq/decq`` samples (NRT_incref/decref) in a run.
# * Packed-parameter loads and ``int(p[P_N])`` are hoisted into :class:`FieldConstants`, a
#   named tuple of scalars (registers): LLVM must assume that stores to ``dz`` may alias
#   ``p``, so loads inside the field would be repeated.
# * :func:`advance` calls the step loop with a literal ``n = 4`` for the paper's string, so
#   numba compiles a copy with every index constant and the disk loops unrolled; that also
#   keeps LLVM from vectorising the length-``d`` RK4 loops, whose loads of ``k1..k4`` right
#   after scalar stores cannot be store-forwarded.
# * ``exp`` (a libm call; every xmm register is caller-saved) is evaluated at the top of
#   the field, before the chain's values are live, so none is spilled.
# * The guards are returned as scalars, and a step's end guards are the next step's start.
#
# The constants pre-evaluate the leftmost factors of the same left-to-right products
# (``R_b W_b``, ``mu_s R_b W_b``, ``gear K_t``, ``K_e gear``, ``mu_s - mu_c``). The
# ``reassoc``/``contract`` fast-math flags let LLVM re-associate and fuse depending on the
# surrounding code, so a change of the code around an expression can move results in the
# last bits (about one ulp per step).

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
        "age_form",  # an AGEING_* code of drill_env.bit_laws
        "age_exp",  # exponent p of the power-law memory
        "wresp",  # True when the WOB answers the torque on bit (wob_torque_gain != 0)
        "wset",  # WOB setpoint (N), ctrl[1]
        "wgain",  # beta: N of WOB per N m of torque on bit
        "walpha",  # exponent of the WOB law
        "wref",  # reference WOB of the WOB law
        "rb",  # R_b
        "mus",  # mu_s
        "ageing",  # b
        "climit",  # True when the drive's current is limited (current_limit > 0)
        "rilim",  # R i_max: the voltage drop at the current limit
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
        p[P_AGE_EXP],
        p[P_WGAIN] != 0.0,
        ctrl[1],
        p[P_WGAIN],
        p[P_WEXP],
        p[P_WREF],
        p[P_RB],
        p[P_MUS],
        p[P_AGEING],
        p[P_ILIM] > 0.0,
        p[P_ILIM],
    )


@njit(cache=True, error_model="numpy", fastmath=_FAST, inline="always")
def limited_voltage(vsat: float, rilim: float, back_emf: float) -> float:
    """The armature voltage a current-limited amplifier applies: ``vsat`` within ``back_emf +- R i_max``.

    The amplifier's current loop lowers the voltage to the one whose steady current is the
    limit at this speed, ``K_e N w + R i_max`` (and raises it to ``K_e N w - R i_max`` in
    reverse); the current then relaxes to the limit with the armature's ``L / R``. The field
    stays continuous (a kink where the limit takes over): no event is needed for its
    switching, and the saltation matrix across the kink is the identity.
    """
    return min(max(vsat, back_emf - rilim), back_emf + rilim)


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
        age_f = ageing_factor(theta, c.age_rate, c.age_form, c.age_exp)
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
        if c.climit:
            di = (limited_voltage(c.vsat, c.rilim, c.keg * y0) - c.ra * current - c.keg * y0) * c.la
        else:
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


@njit(cache=True, error_model="numpy", fastmath=_FAST, inline="always")
def _guard_values(z: np.ndarray, mode: int, c: FieldConstants) -> tuple[int, float, float]:
    """:func:`guards` as scalars: ``(count, g0, g1)`` (``g1`` is 0 when unused).

    The state is read up front so that the branches below work on scalars only.
    """
    ib = c.ib
    yb = z[ib]
    theta = z[ib + 3]
    tau_r = shaft_torque(z[ib - 1], z[ib - 2], yb, c.kb, c.cb, c.crb)
    if c.wresp:  # the break-away's load is the WOB as it answers the torque
        rbw = c.rb * load_of(responding_wob(c.wset, c.wgain, tau_r), c.walpha, c.wref)
        tau_s = rbw * c.mus
        rbwa = rbw * c.ageing
    else:
        tau_s = c.tau_s
        rbwa = c.rbwa
    if c.mem:  # the static torque grows with the contact's age
        tau_s += rbwa * ageing_factor(theta, c.age_rate, c.age_form, c.age_exp)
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
            slope_g = ageing_slope(theta, p[P_AGE_RATE], p[P_AGE_FORM], p[P_AGE_EXP])
            dt_dtheta = p[P_RB] * bit_load(p, bit_wob(z, p, ctrl[1])) * ageing * slope_g
            sign = 1.0 if mode == SLIP_POS or mode == BAND_FWD else -1.0
            jac[ib, ia] = -sign * dt_dtheta * p[j0 + n - 1]
    if int(p[P_DRIVE]) == DRIVE_DC_MOTOR:
        gear = p[P_GEAR]
        jac[0, 2 * n - 1] = gear * p[P_KT] * p[j0]
        jac[2 * n - 1, 2 * n - 1] = -p[P_RA] * p[P_LA]
        jac[2 * n - 1, 0] = -p[P_KE] * gear * p[P_LA]
        if p[P_ILIM] > 0.0:
            vsat = drive_voltage(p, ctrl[0])
            if limited_voltage(vsat, p[P_ILIM], p[P_KE] * gear * z[0]) != vsat:
                # the current loop holds the voltage at back EMF + R i_max: the speed's term cancels
                jac[2 * n - 1, 0] = 0.0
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
            age = ageing_factor(z[2 * n + 1], p[P_AGE_RATE], p[P_AGE_FORM], p[P_AGE_EXP]) * p[P_AGEING]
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
