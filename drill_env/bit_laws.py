"""The bit's laws on plain numbers, written once.

Its load under the WOB, the WOB's response to the torque, the Stribeck decay, the
contact's ageing, the break-away torque and the shaft's torque on the bit. They are numba
functions of floats, so the simulator's kernels inline them
(:mod:`drill_env.dynamics.kernels.laws` reads their arguments off the packed parameters) and
:mod:`drill_env.dynamics.bit` calls them on a parameter set's fields: the equilibria, the
continuation and the calibration all evaluate the same expressions as the simulator, and a
new law is added here and nowhere else. No physics state lives here: every argument is a number.
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = [
    "WOB_LAW_KNEE",
    "AGEING_LOG",
    "AGEING_SATURATING",
    "AGEING_DELAYED",
    "AGEING_POWER",
    "FAST_MATH",
    "knee_power",
    "knee_power_slope",
    "load_of",
    "load_slope",
    "responding_wob",
    "stribeck_decay",
    "ageing_factor",
    "ageing_slope",
    "shaft_torque",
    "static_torque_of",
]

WOB_LAW_KNEE = 0.05
"""``W / W_ref`` below which the WOB law is a quadratic through 0 (see :func:`load_of`)."""
AGEING_LOG = 0
"""The memory's growth with the contact's age after Dieterich: ``b ln(1 + theta / theta_c)``, without bound."""
AGEING_SATURATING = 1
"""The memory's growth that levels off: ``b (1 - exp(-theta / theta_c))``, the strength bounded by ``mu_sb + b``."""
AGEING_DELAYED = 2
"""The memory's growth with an onset: ``b (1 - exp(-(theta / theta_c)^2))``. Flat at first (a contact younger
than a fraction of ``theta_c`` has hardly strengthened), steepest about ``theta_c / sqrt 2``, bounded by ``mu_sb + b``:
a short stick breaks away at about ``mu_sb``, a long one (a stall) holds up to ``mu_sb + b``."""
AGEING_POWER = 3
"""The memory's growth as a power of the contact's age that levels off: ``b (theta / (theta + theta_c))^p``.
A contact much younger than ``theta_c`` strengthens as ``(theta / theta_c)^p``, its relative growth
``d ln g / d ln theta = p theta_c / (theta + theta_c)`` near ``p`` (the logarithmic law's is at most 1 and
falls as its age passes ``theta_c`` alike, but it cannot be steep and bounded at once), and an old one holds
up to ``mu_sb + b``: short sticks' break-away can grow steeply with their duration while a stall's
contact, once older than ``theta_c``, holds a bounded torque that a small drop of the WOB releases. Where
``theta / (theta + theta_c)`` is below :data:`WOB_LAW_KNEE` a quadratic through 0 takes over, as for the WOB
law: ``r^p`` has an infinite slope at 0 for ``p < 1``."""
FAST_MATH = {"contract", "arcp", "nsz", "reassoc"}
"""numba's IEEE-safe fast-math subset: keeps NaN/inf semantics (no 'nnan'/'ninf') so bad states stay visible."""


@njit(cache=True, error_model="numpy", fastmath=FAST_MATH, inline="always")
def knee_power(x: float, exponent: float) -> float:
    """``x^exponent`` for ``x >= 0``, with a quadratic through 0 below :data:`WOB_LAW_KNEE`.

    The quadratic matches the power's value and slope at the knee, so the law is C1 and its
    slope finite at 0 (``x^a`` for ``a < 1`` has none there): a Jacobian or a continuation
    taken at a fresh contact or at zero WOB stays defined.
    """
    k = WOB_LAW_KNEE
    if x >= k:
        return x**exponent
    return k ** (exponent - 1.0) * x * ((2.0 - exponent) + (exponent - 1.0) * x / k)


@njit(cache=True, error_model="numpy", fastmath=FAST_MATH, inline="always")
def knee_power_slope(x: float, exponent: float) -> float:
    """``d knee_power / d x`` at ``x >= 0``."""
    k = WOB_LAW_KNEE
    if x >= k:
        return exponent * x ** (exponent - 1.0)
    return k ** (exponent - 1.0) * ((2.0 - exponent) + 2.0 * (exponent - 1.0) * x / k)


@njit(cache=True, error_model="numpy", fastmath=FAST_MATH, inline="always")
def load_of(wob: float, alpha: float, ref: float) -> float:
    """Normal load the bit-rock friction sees at WOB ``wob`` (N): ``W_ref (W / W_ref)^alpha``.

    ``alpha = 1`` returns ``wob`` itself (the paper's torque, proportional to the WOB).
    Below :data:`WOB_LAW_KNEE` times ``W_ref`` a quadratic through 0 takes over, matching
    the power's value and slope at the knee: ``x^alpha`` has an infinite slope at 0 for
    ``alpha < 1``, which a continuation from zero WOB cannot step through. Odd in ``W``,
    so a step to a WOB just below 0 stays defined.
    """
    if alpha == 1.0:
        return wob
    g = knee_power(abs(wob) / ref, alpha)
    return ref * g if wob >= 0.0 else -(ref * g)


@njit(cache=True, error_model="numpy", fastmath=FAST_MATH, inline="always")
def load_slope(wob: float, alpha: float, ref: float) -> float:
    """``d load_of / d wob``: the WOB law's slope at ``wob`` (1 for the proportional law)."""
    if alpha == 1.0:
        return 1.0
    return knee_power_slope(abs(wob) / ref, alpha)


@njit(cache=True, error_model="numpy", fastmath=FAST_MATH, inline="always")
def responding_wob(wob: float, gain: float, torque: float) -> float:
    """The WOB the bit bears when it answers the torque on bit: ``max(W_set + beta tau_r, 0)`` (N).

    ``wob`` is the setpoint (the operator's, the env's action), ``gain`` the response
    ``beta`` (N per N m) and ``torque`` the shaft's torque on the bit. ``beta = 0`` returns
    the setpoint: the WOB is an input. The bit cannot pull, so the load stops at 0.
    """
    if gain == 0.0:
        return wob
    return max(wob + gain * torque, 0.0)


@njit(cache=True, error_model="numpy", fastmath=FAST_MATH, inline="always")
def stribeck_decay(s: float, delta: float) -> float:
    """Stribeck factor ``exp(-s^delta)`` of the scaled speed ``s = lambda_b w``.

    ``delta = 1`` keeps the paper's ``exp(-s)`` (also for ``s < 0``); other exponents use
    ``|s|``, which is even and smooth through 0 for ``delta >= 1``.
    """
    if delta == 1.0:
        return np.exp(-s)
    return np.exp(-(abs(s) ** delta))


@njit(cache=True, error_model="numpy", fastmath=FAST_MATH, inline="always")
def ageing_factor(theta: float, age_rate: float, form: float = 0.0, exponent: float = 1.0) -> float:
    """Memory term of the friction coefficient (multiplied by ``b``) at contact age ``theta``.

    ``form`` :data:`AGEING_LOG` (Dieterich's) ``ln(1 + theta / theta_c)``,
    :data:`AGEING_SATURATING` ``1 - exp(-theta / theta_c)``, :data:`AGEING_DELAYED`
    ``1 - exp(-(theta / theta_c)^2)`` or :data:`AGEING_POWER` ``(theta / (theta + theta_c))^p``
    (``exponent`` is ``p``, unused by the other forms); ``age_rate`` is ``1 / theta_c``. A
    contact age below 0 (a state set by hand, or a step of a predictor) counts as 0.
    """
    r = max(theta, 0.0) * age_rate
    if form == AGEING_SATURATING:
        return -np.expm1(-r)
    if form == AGEING_DELAYED:
        return -np.expm1(-r * r)
    if form == AGEING_POWER:
        return knee_power(r / (1.0 + r), exponent)
    return np.log1p(r)


@njit(cache=True, error_model="numpy", fastmath=FAST_MATH, inline="always")
def ageing_slope(theta: float, age_rate: float, form: float = 0.0, exponent: float = 1.0) -> float:
    """Slope of :func:`ageing_factor` in theta (1/s), taken at ``max(theta, 0)``: its slope from above at 0."""
    r = max(theta, 0.0) * age_rate
    if form == AGEING_SATURATING:
        return age_rate * np.exp(-r)
    if form == AGEING_DELAYED:
        return 2.0 * r * age_rate * np.exp(-r * r)
    if form == AGEING_POWER:
        s = 1.0 + r
        return age_rate * knee_power_slope(r / s, exponent) / (s * s)
    return age_rate / (1.0 + r)


@njit(cache=True, error_model="numpy", fastmath=FAST_MATH, inline="always")
def shaft_torque(twist: float, collar_speed: float, bit_speed: float, k_b: float, c_b: float, c_rb: float) -> float:
    """Torque the string applies to the bit, all but bit-rock friction (N m): the torque on bit.

    ``tau_r = -k_b x_b + c_b (y_r - y_b) - c_rb y_b``, with ``x_b`` the collar-to-bit twist,
    ``y_r`` the collar's speed and ``y_b`` the bit's; with the bit at rest the paper's
    ``T_ST = c_b y_r - k_b x_b``.
    """
    return -k_b * twist + c_b * (collar_speed - bit_speed) - c_rb * bit_speed


@njit(cache=True, error_model="numpy", fastmath=FAST_MATH, inline="always")
def static_torque_of(load_torque: float, mu_s: float, ageing: float, age_factor: float) -> float:
    """Break-away torque ``R_b W_b (mu_sb + b g(theta))`` from ``load_torque = R_b W_b`` (N m).

    ``ageing`` is the memory's ``b`` and ``age_factor`` its growth :func:`ageing_factor` at the
    contact's age; ``mu_s`` the fresh contact's coefficient.
    """
    return load_torque * mu_s + load_torque * ageing * age_factor
