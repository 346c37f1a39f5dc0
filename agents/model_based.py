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

import numpy as np
import scipy.linalg as sl

from drill_env.dynamics.estimation import RigLinearisation, kalman_gain, linearise_rig

__all__ = ["RigLinearisation", "linearise_rig", "lqr_gain", "kalman_gain"]

Q_BIT_SPEED = 100.0
"""LQR weight on the bit-speed error (per (rad/s)^2); every other state weighs 1 per SI unit^2."""

R_VOLTAGE = 1.0
"""LQR weight on the voltage deviation (per V^2)."""


def lqr_gain(lin: RigLinearisation, q_bit: float = Q_BIT_SPEED, r: float = R_VOLTAGE) -> np.ndarray:
    """Discrete LQR gain ``G`` (``v = -G x``) with the weights of the module's design rule."""
    q = np.eye(lin.A.shape[0])
    q[lin.index.bit_speed, lin.index.bit_speed] = q_bit
    rr = np.array([[r]])
    p = sl.solve_discrete_are(lin.A, lin.B, q, rr)
    return np.linalg.solve(rr + lin.B.T @ p @ lin.B, lin.B.T @ p @ lin.A)
