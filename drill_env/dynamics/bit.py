"""The bit's laws on a parameter set: its load, friction, break-away and the torque the string puts on it.

One home for the bit–rock physics above the kernels. The scalar laws themselves (the WOB
law, the WOB's response, the Stribeck decay, the contact's ageing) are written once, in
:mod:`drill_env.bit_laws`, as numba functions of plain numbers; the kernels inline them on
packed parameters (:mod:`drill_env.dynamics.kernels.laws`) and this module evaluates them on
a :class:`~drill_env.params.ModelParams`. The equilibria, the continuation, the plots, the
baselines and the calibration call these functions, so that every layer evaluates the
simulator's own expressions. :class:`~drill_env.params.ModelParams` holds the fields only.

Adding a law: its scalar form in :mod:`drill_env.bit_laws`, its case in the kernels'
field (:mod:`drill_env.dynamics.kernels.field`), and, if the law adds a field, its
evaluation here (``docs/model.md`` says how).
"""

from __future__ import annotations

import math

import numpy as np

import drill_env.bit_laws as bit_laws
from drill_env.bit_laws import AGEING_DELAYED, AGEING_LOG, AGEING_POWER, AGEING_SATURATING, WOB_LAW_KNEE
from drill_env.dynamics.state import StateIndex
from drill_env.params import ModelParams

__all__ = [
    "bit_load",
    "load_slope",
    "responding_wob",
    "wob_for_load",
    "breakaway_torque",
    "friction_coefficient",
    "steepest_friction_slope",
    "bit_torque_at",
    "steady_memory_coefficient",
    "ageing_factor",
    "ageing_slope",
    "ageing_form",
    "static_friction_coefficient",
    "reaction_torque",
    "twist_for_reaction",
    "state_reaction_torque",
]


def bit_load(params: ModelParams, wob: float) -> float:
    """Normal load the bit-rock friction sees at WOB ``wob`` (N): ``W_ref (W / W_ref)^alpha``.

    Below ``WOB_LAW_KNEE W_ref`` a quadratic through 0 with the power's value and slope at
    the knee (the power's slope is infinite at 0 for ``alpha < 1``). The kernels' own law
    (:func:`drill_env.bit_laws.load_of`); ``wob`` itself for ``wob_exponent = 1``.
    """
    return float(bit_laws.load_of(wob, params.wob_exponent, params.wob_reference))


def load_slope(params: ModelParams, wob: float) -> float:
    """``d bit_load / d W`` at ``wob`` (:func:`drill_env.bit_laws.load_slope`)."""
    return float(bit_laws.load_slope(wob, params.wob_exponent, params.wob_reference))


def responding_wob(params: ModelParams, wob: float, torque: float) -> float:
    """The WOB the bit bears at setpoint ``wob`` with torque on bit ``torque``: ``max(W_set + gain T, 0)`` (N).

    The kernels' own rule (:func:`drill_env.bit_laws.responding_wob`); the setpoint itself
    with ``wob_torque_gain = 0``.
    """
    return float(bit_laws.responding_wob(wob, params.wob_torque_gain, torque))


def wob_for_load(params: ModelParams, load: float) -> float:
    """The WOB (N) at which the friction sees the normal load ``load``: the inverse of :func:`bit_load`."""
    if params.wob_exponent == 1.0:
        return load
    ref, alpha, knee = params.wob_reference, params.wob_exponent, WOB_LAW_KNEE
    y = abs(load) / ref
    if y >= knee**alpha:
        x = y ** (1.0 / alpha)
    else:  # the quadratic below the knee: b x^2 + a x = y, the root in [0, knee]
        a, b = knee ** (alpha - 1.0) * (2.0 - alpha), knee ** (alpha - 2.0) * (alpha - 1.0)
        x = y / a if b == 0.0 else (-a + math.sqrt(a * a + 4.0 * b * y)) / (2.0 * b)
    return math.copysign(ref * x, load)


def breakaway_torque(params: ModelParams) -> float:
    """Static bit torque ``T_0 = mu_sb R_b W_b`` at the nominal WOB (N m).

    With a WOB that answers the bit, the torque at which a fresh contact breaks away: the
    one that bears the WOB it raises (:func:`bit_torque_at`).
    """
    return bit_torque_at(params, params.mu_sb, params.wob)


def friction_coefficient(params: ModelParams, speed: float) -> float:
    """Friction coefficient of the bit in steady sliding at forward speed ``w`` (rad/s).

    ``mu_b(w) = mu_cb + (mu_sb - mu_cb) exp(-(lambda_b w)^delta)``, plus, for friction with
    memory, ``b ln(1 + D_c / (theta_c w))`` (steady sliding holds the contact age at
    ``D_c / w``).
    """
    q = params
    decay = bit_laws.stribeck_decay(q.lambda_b * speed, q.stribeck_exponent)
    return float(q.mu_cb + (q.mu_sb - q.mu_cb) * decay + steady_memory_coefficient(q, speed))


def steepest_friction_slope(params: ModelParams) -> float:
    """A bound on the sliding torque's slope in the bit speed, ``R_b W (mu_sb - mu_cb) lambda_b delta`` (N m s/rad).

    At the nominal WOB: the most that the Stribeck law's velocity weakening adds to (or
    takes from) the bit's damping rate, for a step-size bound.
    """
    q = params
    return q.R_b * bit_load(q, q.wob) * (q.mu_sb - q.mu_cb) * q.lambda_b * q.stribeck_exponent


def bit_torque_at(params: ModelParams, mu: float, wob: float) -> float:
    """The bit's torque ``T = R_b mu load(W)`` at friction coefficient ``mu`` and WOB setpoint ``wob`` (N m).

    With a WOB that answers the bit (``wob_torque_gain``) the load depends on the torque
    itself, ``W = max(W_set + gain T, 0)``: Newton's method on ``T - R_b mu load(W(T))`` from
    the setpoint's torque. Raises ``ValueError`` where no torque balances (the load grows
    faster than the torque: ``R_b mu gain load' >= 1``, the bit locks).
    """
    q = params
    torque = q.R_b * mu * bit_load(q, wob)
    gain = q.wob_torque_gain
    if gain == 0.0 or mu == 0.0:
        return torque
    for _ in range(100):
        w = responding_wob(q, wob, torque)
        slope = 0.0 if w <= 0.0 else q.R_b * mu * gain * load_slope(q, w)
        g = torque - q.R_b * mu * bit_load(q, w)
        if slope >= 1.0:
            raise ValueError(
                f"wob_torque_gain = {gain:g} N/(N m): at WOB {w:.4g} N the load answers the torque faster "
                f"than the torque grows (R_b mu gain dload/dW = {slope:.3g} >= 1); no torque balances"
            )
        step = g / (1.0 - slope)
        torque -= step
        if abs(step) <= 1e-13 * max(1.0, abs(torque)):
            return torque
    raise ValueError(f"bit torque at mu = {mu:g}, wob = {wob:g} N: Newton's method did not converge")


def steady_memory_coefficient(params: ModelParams, speed: float) -> float:
    """The memory's share of the steady friction coefficient at ``speed``: ``b ln(1 + D_c / (theta_c |w|))``.

    Steady sliding holds the contact age at ``D_c / |w|``; 0 for a memoryless law.
    """
    if params.contact_ageing == 0.0:
        return 0.0
    return params.contact_ageing * ageing_factor(params, params.memory_slip / max(abs(speed), 1e-300))


def ageing_factor(params: ModelParams, contact_age: float) -> float:
    """The memory term's growth ``g(theta)`` at ``contact_age`` (s), multiplied by ``b`` in the coefficient.

    ``ln(1 + theta / theta_c)`` (``ageing_law='logarithmic'``), ``1 - exp(-theta / theta_c)``
    (``'saturating'``), ``1 - exp(-(theta / theta_c)^2)`` (``'delayed'``) or ``(theta / (theta + theta_c))^p``
    (``'power'``, ``p`` the ``ageing_exponent``; a quadratic where the ratio is below 0.05); an age below 0 counts
    as 0 (:func:`drill_env.bit_laws.ageing_factor`).
    """
    return float(
        bit_laws.ageing_factor(contact_age, 1.0 / params.ageing_time, ageing_form(params), params.ageing_exponent)
    )


def ageing_slope(params: ModelParams, contact_age: float) -> float:
    """Slope of :func:`ageing_factor` in theta (1/s), at ``max(contact_age, 0)`` (the kernels' law)."""
    return float(
        bit_laws.ageing_slope(contact_age, 1.0 / params.ageing_time, ageing_form(params), params.ageing_exponent)
    )


def ageing_form(params: ModelParams) -> int:
    """The memory's growth as the kernels code it: an ``AGEING_*`` code of :mod:`drill_env.bit_laws`."""
    codes = {"saturating": AGEING_SATURATING, "delayed": AGEING_DELAYED, "power": AGEING_POWER}
    return codes.get(params.ageing_law, AGEING_LOG)


def static_friction_coefficient(params: ModelParams, contact_age: float = 0.0) -> float:
    """Break-away friction coefficient after the bit has been stuck for ``contact_age`` (s).

    ``mu_sb + b ln(1 + theta / theta_c)``: ``mu_sb`` for a fresh contact or a memoryless law.
    """
    return params.mu_sb + params.contact_ageing * ageing_factor(params, contact_age)


def reaction_torque(
    params: ModelParams,
    twist: float | np.ndarray,
    collar_speed: float | np.ndarray,
    bit_speed: float | np.ndarray,
) -> float | np.ndarray:
    """Torque the string applies to the bit, all but bit-rock friction (N m): the torque on bit.

    ``tau_r = -k_b x_b + c_b (y_r - y_b) - c_rb y_b`` (``x_b`` the collar-to-bit twist), on
    scalars or arrays: NumPy's evaluation of :func:`drill_env.bit_laws.shaft_torque`, the
    same expression in the same order (numba's fast math may fuse its products, so the
    kernels' form stands apart; ``tests/test_law_homes.py`` keeps the two equal).
    """
    q = params
    return -q.k_b * twist + q.c_b * (collar_speed - bit_speed) - q.c_rb * bit_speed


def twist_for_reaction(params: ModelParams, torque: float, collar_speed: float, bit_speed: float) -> float:
    """The collar-to-bit twist ``x_b`` (rad) at which :func:`reaction_torque` is ``torque``."""
    q = params
    return (q.c_b * (collar_speed - bit_speed) - q.c_rb * bit_speed - torque) / q.k_b


def state_reaction_torque(params: ModelParams, z: np.ndarray) -> float | np.ndarray:
    """:func:`reaction_torque` read off a kernel state ``z`` (or a stack of them, states last)."""
    idx = StateIndex(params.n_disks)
    z = np.asarray(z)
    return reaction_torque(params, z[..., idx.bit_twist], z[..., idx.collar_speed], z[..., idx.bit_speed])
