"""An independent SciPy implementation of the paper's four-disk model, for checking.

Written straight from the equations of MODEL.md section 2 (``f_SL``, ``f_ST`` and the
switching rules), sharing no code with the numba kernels. ``solve_ivp`` integrates one
mode at a time and stops at the located switch (``events`` with a direction), where the
state is projected and integration restarts in the other mode. The torque drive, or the DC
motor with its armature current as the last state (and a current limit's kink located as an
event too, so that every integration segment is smooth).

State: ``z = (y_t, x_p, y_p, x_r, y_r, x_b, y_b)``, and for friction with memory
(``contact_ageing > 0``) the contact age ``theta`` after them: the bit's friction
coefficient gains ``b ln(1 + theta / theta_c)``, and ``theta' = 1 - theta |y_b| / D_c``
(1 while stuck).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from drill_env.params import ModelParams

__all__ = ["ReferenceRun", "memory_growth", "simulate_reference", "settled_period", "slip_field", "stick_field"]


def memory_growth(q: ModelParams, theta: float) -> float:
    """The memory's growth with the contact's age, written out here (not the kernels' or the params')."""
    x = max(theta, 0.0) / q.ageing_time
    if q.ageing_law == "delayed":
        return 1.0 - math.exp(-x * x)
    if q.ageing_law == "power":  # r^p, r = x / (1 + x); below r = 0.05 the quadratic with r^p's value and slope there
        p, k, r = q.ageing_exponent, 0.05, x / (1.0 + x)
        return r**p if r >= k else k**p * (r / k) * ((2.0 - p) + (p - 1.0) * r / k)
    return 1.0 - math.exp(-x) if q.ageing_law == "saturating" else math.log(1.0 + x)


def slip_field(q: ModelParams, wob: float, u: float):  # noqa: ANN201 - a closure for solve_ivp
    """``f(t, z)``: the slip-mode field at WOB ``wob`` and table torque ``u``."""

    def f(_t: float, z: np.ndarray) -> list[float]:
        y_t, x_p, y_p, x_r, y_r, x_b, y_b = z[:7]
        # the law written out here (not the kernel's), so the reference stays independent;
        # a WOB that answers the bit bears the setpoint plus gain x the shaft's torque on it
        w = max(wob + q.wob_torque_gain * (q.c_b * (y_r - y_b) - q.c_rb * y_b - q.k_b * x_b), 0.0)
        load = w if q.wob_exponent == 1.0 else q.wob_reference * (w / q.wob_reference) ** q.wob_exponent
        decay = math.exp(-(abs(q.lambda_b * y_b) ** q.stribeck_exponent))
        t_sl = q.R_b * load * (q.mu_cb + (q.mu_sb - q.mu_cb) * decay)
        memory = []
        if len(z) == 8:  # friction with memory: Dieterich's ageing law
            theta = z[7]
            t_sl += q.R_b * load * q.contact_ageing * memory_growth(q, theta)
            memory = [1.0 - theta * abs(y_b) / q.memory_slip]
        return [
            (u - q.c_rt * y_t + q.k_p * x_p + q.c_p * (y_p - y_t)) / q.J_t,
            y_p - y_t,
            (q.k_r * x_r - q.k_p * x_p + q.c_p * (y_t - y_p) + q.c_r * (y_r - y_p)) / q.J_p,
            y_r - y_p,
            (q.k_b * x_b - q.k_r * x_r + q.c_b * (y_b - y_r) + q.c_r * (y_p - y_r)) / q.J_r,
            y_b - y_r,
            (q.c_b * (y_r - y_b) - q.c_rb * y_b - q.k_b * x_b - t_sl) / q.J_b,
            *memory,
        ]

    return f


def stick_field(q: ModelParams, u: float):  # noqa: ANN201
    """``f(t, z)``: the stick-mode field (bit held) at table torque ``u``."""

    def f(_t: float, z: np.ndarray) -> list[float]:
        y_t, x_p, y_p, x_r, y_r, x_b, _y_b = z[:7]
        return [
            (u - q.c_rt * y_t + q.k_p * x_p + q.c_p * (y_p - y_t)) / q.J_t,
            y_p - y_t,
            (q.k_r * x_r - q.k_p * x_p + q.c_p * (y_t - y_p) + q.c_r * (y_r - y_p)) / q.J_p,
            y_r - y_p,
            (q.k_b * x_b - q.k_r * x_r - q.c_b * y_r + q.c_r * (y_p - y_r)) / q.J_r,
            -y_r,
            0.0,
            *([1.0] if len(z) == 8 else []),  # the contact ages while the bit is held
        ]

    return f


@dataclass(frozen=True)
class ReferenceRun:
    """Switch times and kinds (``"slip->stick"`` / ``"stick->slip"``) and the final state."""

    event_t: np.ndarray
    event_kind: list[str]
    final_state: np.ndarray
    n_rhs: int


def simulate_reference(
    q: ModelParams,
    t_end: float,
    wob: float | None = None,
    rtol: float = 1e-11,
    atol: float = 1e-11,
    method: str = "DOP853",
) -> ReferenceRun:
    """Integrate the four-disk model from rest for ``t_end`` seconds.

    The drive is ``q.drive``'s: a constant table torque, or the DC motor (its armature
    current the last state entry; with ``current_limit`` the amplifier applies the voltage
    whose steady current is the limit, the kink an event). With memory the state carries
    the contact age (entry 8) and the bit breaks away when
    the reaction torque reaches ``R_b W (mu_sb + b ln(1 + theta / theta_c))``. With
    ``wob_torque_gain`` the bit bears ``W = max(W_set + gain tau_r, 0)``, ``tau_r`` the
    shaft's torque on it.
    """
    if q.n_pipe != 1 or q.bit_law != "paper":
        raise ValueError("the SciPy reference covers the paper's model: n_pipe=1, bit_law='paper'")
    wob = q.wob if wob is None else wob
    memory = q.contact_ageing > 0.0
    dc = q.drive == "dc_motor"
    n_chain = 8 if memory else 7
    volts = min(max(q.voltage, -q.voltage_max), q.voltage_max)
    gkt = q.gear_ratio * q.torque_constant

    def armature_voltage(z: np.ndarray) -> float:
        # a current limit: the amplifier applies the voltage whose steady current is i_max
        emf = q.emf_constant * q.gear_ratio * z[0]
        if q.current_limit > 0.0:
            drop = q.armature_resistance * q.current_limit
            return min(max(volts, emf - drop), emf + drop)
        return volts

    def with_drive(field):  # noqa: ANN001, ANN202 - wraps the chain's field factory with the drive
        if not dc:
            return field(q.torque)

        def f(t: float, z: np.ndarray) -> list[float]:
            i = z[n_chain]
            di = (armature_voltage(z) - q.armature_resistance * i - q.emf_constant * q.gear_ratio * z[0]) / (
                q.armature_inductance
            )
            return [*field(gkt * i)(t, z[:n_chain]), di]

        return f

    def break_torque(z: np.ndarray) -> float:
        # the stuck bit's WOB: the setpoint plus gain x the torque the shaft holds it with
        w = max(wob + q.wob_torque_gain * (q.c_b * z[4] - q.k_b * z[5]), 0.0)
        load = q.R_b * (w if q.wob_exponent == 1.0 else q.wob_reference * (w / q.wob_reference) ** q.wob_exponent)
        aged = q.contact_ageing * memory_growth(q, z[7]) if memory else 0.0
        return load * (q.mu_sb + aged)

    f_sl = with_drive(lambda u: slip_field(q, wob, u))
    f_st = with_drive(lambda u: stick_field(q, u))

    def limit_kink(_t: float, z: np.ndarray) -> float:
        # where the current limit takes over or lets go (forward): V - K_e N w = R i_max
        emf = q.emf_constant * q.gear_ratio * z[0]
        return volts - emf - q.armature_resistance * q.current_limit

    limit_kink.terminal = True  # type: ignore[attr-defined]
    kinks = [limit_kink] if dc and q.current_limit > 0.0 else []

    def to_stick(_t: float, z: np.ndarray) -> float:
        return z[6]

    to_stick.terminal = True  # type: ignore[attr-defined]
    to_stick.direction = -1  # type: ignore[attr-defined]

    def to_slip(_t: float, z: np.ndarray) -> float:
        return (q.c_b * z[4] - q.k_b * z[5]) - break_torque(z)

    to_slip.terminal = True  # type: ignore[attr-defined]
    to_slip.direction = 1  # type: ignore[attr-defined]

    z = np.zeros(n_chain + (1 if dc else 0))
    t = 0.0
    stuck = True
    times: list[float] = []
    kinds: list[str] = []
    n_rhs = 0
    while t < t_end:
        sol = solve_ivp(
            f_st if stuck else f_sl,
            (t, t_end),
            z,
            method=method,
            rtol=rtol,
            atol=atol,
            events=[to_slip if stuck else to_stick, *kinks],
        )
        n_rhs += sol.nfev
        if sol.status == 1 and not len(sol.t_events[0]):  # the drive's kink: restart on its other side
            t = float(sol.t_events[1][0])
            z = np.array(sol.y_events[1][0], dtype=float)
            continue
        if sol.status == 1 and len(sol.t_events[0]):
            t = float(sol.t_events[0][0])
            z = np.array(sol.y_events[0][0], dtype=float)
            if stuck:
                stuck = False
                times.append(t)
                kinds.append("stick->slip")
            else:
                z[6] = 0.0
                if q.c_b * z[4] - q.k_b * z[5] < break_torque(z):
                    stuck = True
                    times.append(t)
                    kinds.append("slip->stick")
                else:
                    # grazing with enough torque to keep sliding: step past the touch point
                    z[6] = 1e-300
        else:
            t = t_end
            z = sol.y[:, -1]
    return ReferenceRun(np.array(times), kinds, z, n_rhs)


def settled_period(event_t: np.ndarray, event_kind: list[str], t_from: float) -> float:
    """Mean time between break-aways after ``t_from`` (s)."""
    breaks = np.array([t for t, k in zip(event_t, event_kind) if k == "stick->slip" and t >= t_from])
    if len(breaks) < 2:
        raise ValueError("fewer than two break-aways after t_from: no settled stick-slip period")
    return float((breaks[-1] - breaks[0]) / (len(breaks) - 1))
