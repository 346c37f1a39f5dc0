"""Model-based rig controllers: LQR on the linearised rig, with the true state or an observer.

Both design on the linearisation of the sliding (bit turning) vector field about the
episode's target rotation, the same kernels' Jacobian the continuation uses, sampled
with a zero-order hold at the env's control period:

* ``oracle``: discrete LQR on the **true state** of the simulated rig (it reads the
  env's batch, so it is a reference row, not a deployable controller). It shows that a
  task is solvable: where the oracle fails, the task (target, drive limits, control
  rate) is wrong, not the learner.
* ``lqr-observer``: the same gain on an estimate from the surface signals a rig has
  (top encoder speed and motor current): the env's **model** (not the plant) run by the
  hybrid simulator under the applied voltage, corrected each step with the
  steady-state Kalman gain of this linearisation (:func:`kalman_gain`).

The design rule (documented in ``docs/rig.md``): state weights ``1`` per SI unit on
every speed, twist and the current, ``q_bit`` on the bit speed error, ``r`` per V^2 on
the voltage. Nothing is tuned on evaluation episodes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sl

from drill_env.dynamics import kernels as K
from drill_env.dynamics.model import StateIndex, equilibrium_state, pack
from drill_env.params import ModelParams

__all__ = ["RigLinearisation", "linearise_rig", "lqr_gain", "kalman_gain"]

Q_BIT_SPEED = 100.0
"""LQR weight on the bit-speed error (per (rad/s)^2); every other state weighs 1 per SI unit^2."""

R_VOLTAGE = 1.0
"""LQR weight on the voltage deviation (per V^2)."""


@dataclass(frozen=True)
class RigLinearisation:
    """Sampled linear model of the sliding rig about a constant rotation.

    States are the kernel's without the table angle (speeds, twists, current);
    ``x[k+1] = A x[k] + B v[k]`` with ``v`` the voltage deviation from ``voltage`` (V).
    """

    A: np.ndarray
    B: np.ndarray
    z_eq: np.ndarray  # equilibrium state, full kernel layout (table angle 0)
    voltage: float  # voltage holding the rotation (V)
    index: StateIndex
    dt: float  # sampling period (s)

    @property
    def keep(self) -> np.ndarray:
        """Kernel state entries the linear model uses (all but the table angle)."""
        return np.arange(self.index.dim - 1)

    def deviation(self, z: np.ndarray) -> np.ndarray:
        """Deviation of a full kernel state ``z`` from the equilibrium, in the model's states."""
        keep = self.keep
        return z[keep] - self.z_eq[keep]


def linearise_rig(params: ModelParams, wob: float, speed: float, voltage: float, dt: float) -> RigLinearisation:
    """Zero-order-hold discretisation over ``dt`` of the sliding rig about rotation at ``speed``.

    ``voltage`` must hold that rotation at ``wob`` (the env's nominal drive does). The
    input column is exact: the armature voltage enters the current equation linearly.
    """
    if params.drive != "dc_motor":
        raise ValueError(f"drive = {params.drive!r}: the rig controllers need drive = 'dc_motor'")
    p = pack(params)
    z = equilibrium_state(params, speed, wob)
    ctrl = np.array([voltage, wob])
    n = len(z)
    jac = np.zeros((n, n))
    K.jacobian(z, K.SLIP, p, ctrl, jac)
    f0, f1 = np.zeros(n), np.zeros(n)
    K.vector_field(z, K.SLIP, p, ctrl, f0)
    K.vector_field(z, K.SLIP, p, np.array([voltage + 1.0, wob]), f1)
    keep = np.arange(n - 1)
    a, b = jac[np.ix_(keep, keep)], (f1 - f0)[keep][:, None]
    m = len(keep)
    block = np.zeros((m + 1, m + 1))
    block[:m, :m], block[:m, m:] = a, b
    e = sl.expm(block * dt)
    return RigLinearisation(e[:m, :m], e[:m, m:], z, float(voltage), StateIndex(params.n_disks), dt)


def lqr_gain(lin: RigLinearisation, q_bit: float = Q_BIT_SPEED, r: float = R_VOLTAGE) -> np.ndarray:
    """Discrete LQR gain ``G`` (``v = -G x``) with the weights of the module's design rule."""
    q = np.eye(lin.A.shape[0])
    q[lin.index.bit_speed, lin.index.bit_speed] = q_bit
    rr = np.array([[r]])
    p = sl.solve_discrete_are(lin.A, lin.B, q, rr)
    return np.linalg.solve(rr + lin.B.T @ p @ lin.B, lin.B.T @ p @ lin.A)


def kalman_gain(lin: RigLinearisation, c: np.ndarray, meas_std: np.ndarray, speed_std: float) -> np.ndarray:
    """Steady-state Kalman filter gain ``M`` of the sampled model with outputs ``y = C x``.

    The measurement update is ``x[k|k] = x[k|k-1] + M (y[k] - C x[k|k-1])``. The process
    noise is a white change of ``speed_std`` (rad/s per step) in every disk's speed, what
    unmodelled torques do to the model's prediction; ``meas_std`` is the readings' noise
    (their units).
    """
    m = lin.A.shape[0]
    w = np.zeros((m, m))
    for k in range(0, m, 2):  # speeds sit at the even entries
        w[k, k] = speed_std**2
    v = np.diag(np.asarray(meas_std, dtype=float) ** 2)
    p = sl.solve_discrete_are(lin.A.T, c.T, w, v)
    return p @ c.T @ np.linalg.inv(c @ p @ c.T + v)
