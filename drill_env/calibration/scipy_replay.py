"""An independent replay with SciPy: ``solve_ivp`` with events, for tests and the benchmark.

The bit side written out from the equations (not from the kernels): twist ``x = phi_top -
phi_bit`` of the shaft and bit speed ``w`` under a prescribed top speed ``w_top(t)``
(linear between samples) and WOB ``W(t)``::

    x' = w_top - w
    J_b w' = k_b x + c_b (w_top - w) - c_rb w - R_b W (mu_b(w) + m(a))      while slipping
    w = 0,   slip again when  k_b x + c_b w_top >= R_b W (mu_sb + m(a))     while stuck

With friction with memory the contact age ``a`` is a third state, ``a' = 1 - a |w| / D_c``
(Dieterich's ageing law: 1 s per s while stuck), and ``m(a) = b ln(1 + a / theta_c)``;
without memory ``m = 0``.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp

from drill_env.dynamics import bit
from drill_env.dynamics.scipy_reference import memory_growth
from drill_env.params import ModelParams

__all__ = ["scipy_replay"]


def scipy_replay(
    q: ModelParams,
    t: np.ndarray,
    top_speed: np.ndarray,
    wob: np.ndarray,
    start: tuple[float, float],
    rtol: float = 1e-9,
    atol: float = 1e-11,
) -> np.ndarray:
    """Bit speed at the samples ``t`` (``start`` = first bit speed and torque on bit)."""
    k, c, j, crb = q.k_b, q.c_b, q.J_b, q.c_rb

    def top(s: float) -> float:
        return float(np.interp(s, t, top_speed))

    def weight(s: float) -> float:
        # the normal load the law sees at the WOB of that instant (the WOB itself when proportional)
        return bit.bit_load(q, float(np.interp(s, t, wob)))

    def memory(age: float) -> float:
        if not q.memory:
            return 0.0
        return q.contact_ageing * memory_growth(q, age)  # SciPy's write-out, not the params' or the kernels'

    def law(w: float, s: float, age: float) -> float:
        decay = math.exp(-(abs(q.lambda_b * w) ** q.stribeck_exponent))
        return q.R_b * weight(s) * (q.mu_cb + (q.mu_sb - q.mu_cb) * decay + memory(age))

    def static(s: float, age: float) -> float:
        return q.R_b * weight(s) * (q.mu_sb + memory(age))

    def slip(s: float, y: np.ndarray) -> list[float]:
        x, w, age = y
        age_rate = 1.0 - age * abs(w) / q.memory_slip if q.memory else 0.0
        return [top(s) - w, (k * x + c * (top(s) - w) - crb * w - law(w, s, age)) / j, age_rate]

    def stick(s: float, y: np.ndarray) -> list[float]:
        return [top(s), 0.0, 1.0 if q.memory else 0.0]

    def stops(s: float, y: np.ndarray) -> float:
        return y[1]

    def breaks(s: float, y: np.ndarray) -> float:
        return k * y[0] + c * top(s) - static(s, y[2])

    stops.terminal, stops.direction = True, -1  # type: ignore[attr-defined]
    breaks.terminal, breaks.direction = True, 1  # type: ignore[attr-defined]
    w0, tq0 = start
    w0 = w0 if w0 > 0.05 else 0.0
    # a sliding contact starts at the age steady sliding holds (as the kernels' replay does)
    age0 = q.memory_slip / w0 if (q.memory and w0 > 0) else 0.0
    y = [(tq0 - c * (top_speed[0] - w0) + crb * w0) / k, w0, age0]
    mode = "slip" if w0 > 0 else "stick"
    out = np.zeros(len(t))
    t0, t_end = float(t[0]), float(t[-1])
    while t0 < t_end - 1e-12:
        fun, event = (slip, stops) if mode == "slip" else (stick, breaks)
        sel = (t >= t0) & (t <= t_end)
        sol = solve_ivp(fun, (t0, t_end), y, events=event, t_eval=t[sel], rtol=rtol, atol=atol, method="LSODA")
        idx = np.flatnonzero(sel)[: len(sol.t)]
        out[idx] = sol.y[1] if mode == "slip" else 0.0
        if sol.status != 1:
            break
        t0, y = float(sol.t_events[0][0]), list(sol.y_events[0][0])
        if mode == "slip":
            y[1] = 0.0
            mode = "stick" if k * y[0] + c * top(t0) < static(t0, y[2]) else "slip"
        else:
            mode = "slip"
    return out
