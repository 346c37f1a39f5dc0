"""Flows for the continuation: a mode's flow with its sensitivity, its end point and its samples."""

from __future__ import annotations

import numpy as np
from numba import njit

from drill_env.dynamics.kernels.constants import _FAST
from drill_env.dynamics.kernels.field import jacobian, rk4_step, vector_field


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
