"""A plain scalar RK4 of the four-disk string: the floor the simulator bench measures ours against.

``bench --suite simulator`` runs this kernel beside the project's own on one string, in
the same run, and prints the ratio. It is the model a newcomer would write in an
afternoon: the torque drive, the paper's exponential Stribeck law, a fixed-step RK4 and
the switch test at the end of each step (no located switches, no Karnopp band, no DC
motor, no memory), over NumPy arrays with one function for the field. Nothing else in
the package uses it.

State ``z = [y_t, x_p, y_p, x_r, y_r, x_b, y_b]``: the table speed, then for each of the
pipe, collar and bit the twist of the connection above it and its speed (rad, rad/s),
as in the kernels' layout without the current, angle and contact age.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from drill_env.params import ModelParams

__all__ = ["plain_parameters", "plain_rk4"]


def plain_parameters(params: ModelParams, wob: float) -> np.ndarray:
    """The floor kernel's parameter vector for a four-disk string on the torque drive at ``wob`` (N)."""
    if params.n_disks != 4 or params.drive != "torque" or params.bit_law != "paper":
        raise ValueError("the floor kernel is the four-disk string on the torque drive with the paper's bit law")
    q = params
    return np.array(
        [
            q.J_t,
            q.J_p,
            q.J_r,
            q.J_b,
            q.k_p,
            q.k_r,
            q.k_b,
            q.c_p,
            q.c_r,
            q.c_b,
            q.c_rt,
            q.c_rb,
            q.torque,
            q.R_b * wob * q.mu_cb,
            q.R_b * wob * q.mu_sb,
            q.lambda_b,
        ]
    )


@njit(cache=True)
def _field(z: np.ndarray, stuck: bool, p: np.ndarray, dz: np.ndarray) -> None:
    t1 = p[4] * z[1] + p[7] * (z[2] - z[0])  # torque in the table-pipe connection
    t2 = p[5] * z[3] + p[8] * (z[4] - z[2])
    t3 = p[6] * z[5] + p[9] * (z[6] - z[4])
    dz[0] = (p[12] - p[10] * z[0] + t1) / p[0]
    dz[1] = z[2] - z[0]
    dz[2] = (t2 - t1) / p[1]
    dz[3] = z[4] - z[2]
    dz[4] = (t3 - t2) / p[2]
    dz[5] = z[6] - z[4]
    if stuck:
        dz[6] = 0.0
    else:
        friction = p[13] + (p[14] - p[13]) * np.exp(-p[15] * z[6])
        dz[6] = (-t3 - p[11] * z[6] - friction) / p[3]


@njit(cache=True)
def plain_rk4(z: np.ndarray, p: np.ndarray, h: float, n_steps: int) -> tuple[float, float]:
    """Advance ``z`` (in place) by ``n_steps`` RK4 steps of ``h``; returns (time stuck, bit turn) in s and rad.

    The bit sticks when a step ends with it turning backwards (its speed is set to 0), and
    breaks away when the shaft's torque on it exceeds the static torque at a step's start.
    """
    k1 = np.empty(7)
    k2 = np.empty(7)
    k3 = np.empty(7)
    k4 = np.empty(7)
    s = np.empty(7)
    stuck = z[6] <= 0.0
    stuck_time = 0.0
    turn = 0.0
    for _ in range(n_steps):
        if stuck:
            reaction = -(p[6] * z[5] + p[9] * (0.0 - z[4]))
            if reaction > p[14]:
                stuck = False
        _field(z, stuck, p, k1)
        for i in range(7):
            s[i] = z[i] + 0.5 * h * k1[i]
        _field(s, stuck, p, k2)
        for i in range(7):
            s[i] = z[i] + 0.5 * h * k2[i]
        _field(s, stuck, p, k3)
        for i in range(7):
            s[i] = z[i] + h * k3[i]
        _field(s, stuck, p, k4)
        for i in range(7):
            z[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
        if stuck:
            stuck_time += h
        elif z[6] < 0.0:
            z[6] = 0.0
            stuck = True
        turn += h * z[6]
    return stuck_time, turn
