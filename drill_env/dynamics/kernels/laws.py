"""The bit's friction, its load and break-away, the reaction torque and the drive voltage: the field's laws."""

from __future__ import annotations

import numpy as np
from numba import njit

from drill_env.bit_laws import (
    AGEING_DELAYED,
    AGEING_POWER,
    AGEING_SATURATING,
    ageing_factor,
    knee_power,
    load_of,
    responding_wob,
    shaft_torque,
    static_torque_of,
    stribeck_decay,
)
from drill_env.dynamics.kernels.constants import (
    _FAST,
    P_AGE_EXP,
    P_AGE_FORM,
    P_AGE_RATE,
    P_AGEING,
    P_CHAIN,
    P_CRB,
    P_DELTA,
    P_LAMBDA,
    P_MUC,
    P_MUS,
    P_N,
    P_RB,
    P_SLIP_RATE,
    P_VMAX,
    P_WEXP,
    P_WGAIN,
    P_WREF,
)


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
    return shaft_torque(z[2 * n - 3], z[2 * n - 4], z[2 * n - 2], kb, cb, p[P_CRB])


@njit(cache=True, error_model="numpy", fastmath=_FAST, inline="always")
def bit_load(p: np.ndarray, wob: float) -> float:
    """Normal load the bit-rock friction sees at WOB ``wob`` (N): ``W_ref (W / W_ref)^alpha``.

    ``alpha = 1`` returns ``wob`` itself (the paper's torque, proportional to the WOB).
    Below :data:`drill_env.bit_laws.WOB_LAW_KNEE` times ``W_ref`` a quadratic through 0 takes over, matching
    the power's value and slope at the knee: ``x^alpha`` has an infinite slope at 0 for
    ``alpha < 1``, which a continuation from zero WOB cannot step through. Odd in ``W``,
    so a step to a WOB just below 0 stays defined.
    """
    return load_of(wob, p[P_WEXP], p[P_WREF])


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
def steady_memory_torque(speed: float, p: np.ndarray, wob: float) -> float:
    """Memory's bit torque in steady sliding at ``speed`` (N m): ``R_b W_b b g(D_c / |w|)`` (g: its growth).

    Steady sliding holds the contact age at ``D_c / |w|``; 0 without memory. Diverges
    (slowly) as the speed goes to 0, where steady sliding ends.
    """
    ageing = p[P_AGEING]
    if ageing == 0.0:
        return 0.0
    w = max(abs(speed), 1e-300)
    ratio = p[P_AGE_RATE] / (p[P_SLIP_RATE] * w)  # theta / theta_c at the steady age D_c / |w|
    # bit_laws.ageing_factor's growth at the steady age, written out: computed through it
    # (theta = 1 / (slip rate |w|)) the ratio rounds otherwise, and routed through a shared
    # helper LLVM folds this select otherwise; either moves the continuation with memory
    # in its last bits (measured)
    form = p[P_AGE_FORM]
    if form == AGEING_SATURATING:
        g = -np.expm1(-ratio)
    elif form == AGEING_DELAYED:
        g = -np.expm1(-ratio * ratio)
    elif form == AGEING_POWER:
        g = knee_power(ratio / (1.0 + ratio), p[P_AGE_EXP])
    else:
        g = np.log1p(ratio)
    return p[P_RB] * bit_load(p, wob) * ageing * g


@njit(cache=True, error_model="numpy", fastmath=_FAST, inline="always")
def static_torque(z: np.ndarray, p: np.ndarray, wob: float) -> float:
    """Break-away torque of the bit at state ``z``: ``R_b W_b (mu_sb + b ln(1 + theta / theta_c))`` (N m)."""
    n = int(p[P_N])
    theta = z[2 * n + 1]
    load = p[P_RB] * bit_load(p, bit_wob(z, p, wob))
    growth = ageing_factor(theta, p[P_AGE_RATE], p[P_AGE_FORM], p[P_AGE_EXP])
    return static_torque_of(load, p[P_MUS], p[P_AGEING], growth)


@njit(cache=True, error_model="numpy", fastmath=_FAST, inline="always")
def drive_voltage(p: np.ndarray, command: float) -> float:
    """Armature voltage after the drive's saturation (V)."""
    vmax = p[P_VMAX]
    return min(max(command, -vmax), vmax)
