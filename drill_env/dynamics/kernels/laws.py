"""The bit's friction, its load and break-away, the reaction torque and the drive voltage: the field's laws."""

from __future__ import annotations

import numpy as np
from numba import njit

from drill_env.dynamics.kernels.constants import (
    _FAST,
    AGEING_SATURATING,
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
    WOB_LAW_KNEE,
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
