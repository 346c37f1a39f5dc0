"""Linear models and state estimation of the DC-motor rig, on the kernels' own Jacobian.

* :func:`linearise_rig`: the sliding vector field about a constant rotation, sampled with a
  zero-order hold at a control period (the input column is exact: the armature voltage
  enters the current equation linearly);
* :func:`kalman_gain`: the steady-state Kalman gain of such a model for a set of readings.

Model-based controllers (``agents.model_based``) and the envs' bit-speed observer
(``drill_env.envs.observer``) both build on these.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sl

from drill_env.dynamics import kernels as K
from drill_env.dynamics.model import StateIndex, equilibrium_state, pack
from drill_env.params import ModelParams

__all__ = ["RigLinearisation", "linearise_rig", "kalman_gain"]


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

    memory: bool = False  # friction with memory: the contact age is a state of the linear model

    @property
    def keep(self) -> np.ndarray:
        """Kernel state entries the linear model uses (all but the table angle and a memoryless law's contact age)."""
        return linear_states(self.index, self.memory)

    def deviation(self, z: np.ndarray) -> np.ndarray:
        """Deviation of a full kernel state ``z`` from the equilibrium, in the model's states."""
        keep = self.keep
        return z[keep] - self.z_eq[keep]


def linear_states(index: StateIndex, memory: bool) -> np.ndarray:
    """Kernel state entries of the rig's linear model: speeds, twists, current, and the contact age with memory."""
    drop = {index.table_angle} | (set() if memory else {index.contact_age})
    return np.array([i for i in range(index.dim) if i not in drop])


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
    index = StateIndex(params.n_disks)
    keep = linear_states(index, params.memory)
    a, b = jac[np.ix_(keep, keep)], (f1 - f0)[keep][:, None]
    m = len(keep)
    block = np.zeros((m + 1, m + 1))
    block[:m, :m], block[:m, m:] = a, b
    e = sl.expm(block * dt)
    return RigLinearisation(e[:m, :m], e[:m, m:], z, float(voltage), index, dt, params.memory)


def kalman_gain(lin: RigLinearisation, c: np.ndarray, meas_std: np.ndarray, speed_std: float) -> np.ndarray:
    """Steady-state Kalman filter gain ``M`` of the sampled model with outputs ``y = C x``.

    The measurement update is ``x[k|k] = x[k|k-1] + M (y[k] - C x[k|k-1])``. The process
    noise is a white change of ``speed_std`` (rad/s per step) in every disk's speed, what
    unmodelled torques do to the model's prediction; ``meas_std`` is the readings' noise
    (their units).
    """
    m = lin.A.shape[0]
    w = np.zeros((m, m))
    speeds = set(range(lin.index.dim)[lin.index.speeds()])
    for k, entry in enumerate(lin.keep):
        if entry in speeds:
            w[k, k] = speed_std**2
    v = np.diag(np.asarray(meas_std, dtype=float) ** 2)
    p = sl.solve_discrete_are(lin.A.T, c.T, w, v)
    return p @ c.T @ np.linalg.inv(c @ p @ c.T + v)
