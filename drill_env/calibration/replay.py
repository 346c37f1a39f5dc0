"""Replay: the bit side of the model driven by a measured top speed and a measured WOB.

In a calibrated rig model (:mod:`drill_env.calibration.fit`) the motor, gearbox and
couplings are the chain's top assembly (table, pipe disk and collar, joined stiffly), the
flexible shaft is the collar-to-bit connection ``k_b, c_b``, and the BHA with the bit is
the bit disk ``J_b``. Replay prescribes the collar's speed, sample by sample (linear
between samples), with the measured top speed: the state is the shaft's twist and the bit's
speed in the simulator's own layout (a two-disk chain), and the vector field is the
simulator's own (:func:`drill_env.dynamics.kernels.vector_field`); only the driving
disk's row is replaced by the measurement. Stick and slip switch exactly as in
the simulator: the bit sticks when its speed falls to zero with the reaction torque
below break-away, and breaks away when the reaction torque reaches ``mu_sb R_b W``
(here with the WOB of that instant). Switches are located inside a step by linear
interpolation of the guard, and the step is finished in the new mode.

:func:`replay_batch` replays many parameter sets against one record in one parallel
call: that is what makes the posterior sampling cheap.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit, prange

from drill_env.dynamics import kernels as K
from drill_env.dynamics.model import StateIndex, pack
from drill_env.params import ModelParams

__all__ = [
    "ReplayResult",
    "bit_side_rate",
    "pack_bit_side",
    "replay",
    "replay_batch",
    "replay_initial_state",
    "replay_substeps",
]


@njit(cache=True, error_model="numpy", inline="always")
def _stage(z: np.ndarray, mode: int, p: np.ndarray, ctrl: np.ndarray, dz: np.ndarray) -> None:
    K.vector_field(z, mode, p, ctrl, dz)
    dz[0] = 0.0  # the table speed is prescribed


@njit(cache=True, error_model="numpy")
def _rk4_driven(
    z: np.ndarray,
    mode: int,
    h: float,
    y0a: float,
    y0b: float,
    wa: float,
    wb: float,
    p: np.ndarray,
    ctrl: np.ndarray,
    out: np.ndarray,
    k1: np.ndarray,
    k2: np.ndarray,
    k3: np.ndarray,
    k4: np.ndarray,
    tmp: np.ndarray,
) -> None:
    """RK4 step of size ``h`` with table speed and WOB going linearly from (y0a, wa) to (y0b, wb)."""
    d = z.shape[0]
    ym = 0.5 * (y0a + y0b)
    wm = 0.5 * (wa + wb)
    for i in range(d):
        tmp[i] = z[i]
    tmp[0] = y0a
    ctrl[1] = wa
    _stage(tmp, mode, p, ctrl, k1)
    for i in range(d):
        tmp[i] = z[i] + 0.5 * h * k1[i]
    tmp[0] = ym
    ctrl[1] = wm
    _stage(tmp, mode, p, ctrl, k2)
    for i in range(d):
        tmp[i] = z[i] + 0.5 * h * k2[i]
    tmp[0] = ym
    _stage(tmp, mode, p, ctrl, k3)
    for i in range(d):
        tmp[i] = z[i] + h * k3[i]
    tmp[0] = y0b
    ctrl[1] = wb
    _stage(tmp, mode, p, ctrl, k4)
    h6 = h / 6.0
    for i in range(d):
        out[i] = z[i] + h6 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i])
    out[0] = y0b


@njit(cache=True, error_model="numpy")
def _guard(z: np.ndarray, mode: int, p: np.ndarray, wob: float, ib: int) -> float:
    """Positive inside the mode: bit speed while slipping, break-away margin while stuck."""
    if mode == K.STICK:
        return K.static_torque(z, p, wob) - K.reaction_torque(z, p)
    return z[ib]


@njit(cache=True, error_model="numpy")
def replay_string(
    p: np.ndarray,
    top_speed: np.ndarray,
    wob: np.ndarray,
    dt: float,
    substeps: int,
    z0: np.ndarray,
    mode0: int,
    bit_speed_out: np.ndarray,
    torque_out: np.ndarray,
    mode_out: np.ndarray,
) -> int:
    """Replay one parameter set over the record; writes bit speed, bit torque and mode per sample.

    Returns the number of located switches.
    """
    n = int(p[K.P_N])
    ib = 2 * n - 2
    d = z0.shape[0]
    z = z0.copy()
    z[0] = top_speed[0]
    out = np.empty(d)
    ze = np.empty(d)
    k1 = np.empty(d)
    k2 = np.empty(d)
    k3 = np.empty(d)
    k4 = np.empty(d)
    tmp = np.empty(d)
    ctrl = np.zeros(2)
    mode = mode0
    h = dt / substeps
    n_events = 0
    n_samples = top_speed.shape[0]
    for k in range(n_samples):
        # record sample k
        bit_speed_out[k] = z[ib]
        mode_out[k] = mode
        # torque on bit as a rig's sensor reads it: what the string applies to the bit
        # (the friction torque while stuck; friction plus the bit's inertia while slipping)
        torque_out[k] = K.reaction_torque(z, p)
        if k == n_samples - 1:
            break
        for s in range(substeps):
            fa = s / substeps
            fb = (s + 1) / substeps
            ya = top_speed[k] + fa * (top_speed[k + 1] - top_speed[k])
            yb = top_speed[k] + fb * (top_speed[k + 1] - top_speed[k])
            wa = wob[k] + fa * (wob[k + 1] - wob[k])
            wb = wob[k] + fb * (wob[k + 1] - wob[k])
            _rk4_driven(z, mode, h, ya, yb, wa, wb, p, ctrl, out, k1, k2, k3, k4, tmp)
            g0 = _guard(z, mode, p, wa, ib)
            g1 = _guard(out, mode, p, wb, ib)
            if g1 < 0.0 and g0 > 0.0:
                theta = g0 / (g0 - g1)
                ym = ya + theta * (yb - ya)
                wm = wa + theta * (wb - wa)
                _rk4_driven(z, mode, theta * h, ya, ym, wa, wm, p, ctrl, ze, k1, k2, k3, k4, tmp)
                n_events += 1
                if mode == K.STICK:
                    mode = K.SLIP
                else:
                    ze[ib] = 0.0
                    if K.reaction_torque(ze, p) < K.static_torque(ze, p, wm):
                        mode = K.STICK
                _rk4_driven(ze, mode, (1.0 - theta) * h, ym, yb, wm, wb, p, ctrl, out, k1, k2, k3, k4, tmp)
                if mode == K.SLIP and out[ib] < 0.0:
                    out[ib] = 0.0
            elif mode == K.SLIP and g1 < 0.0:
                out[ib] = 0.0
            for i in range(d):
                z[i] = out[i]
    return n_events


@njit(cache=True, parallel=True, error_model="numpy")
def replay_batch_kernel(
    params: np.ndarray,
    top_speed: np.ndarray,
    wob: np.ndarray,
    dt: float,
    substeps: np.ndarray,
    z0: np.ndarray,
    mode0: np.ndarray,
    bit_speed_out: np.ndarray,
    torque_out: np.ndarray,
    mode_out: np.ndarray,
) -> None:
    """:func:`replay_string` for every row of ``params`` (one thread per parameter set)."""
    for b in prange(params.shape[0]):
        replay_string(
            params[b], top_speed, wob, dt, substeps[b], z0[b], mode0[b], bit_speed_out[b], torque_out[b], mode_out[b]
        )


def pack_bit_side(params: ModelParams) -> np.ndarray:
    """Packed parameters of the two-disk chain collar -> bit (the collar's speed is the input).

    Same layout as :func:`drill_env.dynamics.model.pack`, torque drive (unused), so the
    simulator's kernels evaluate it unchanged.
    """
    full = pack(params.replace(drive="torque", torque=0.0))
    head = full[: K.P_CHAIN].copy()
    head[K.P_N] = 2
    head[K.P_CRT] = 0.0
    return np.concatenate([head, [1.0 / params.J_r, 1.0 / params.J_b, params.k_b, params.c_b]])


def replay_substeps(params: ModelParams, dt: float) -> int:
    """Steps per sample so that RK4 resolves the bit side's fastest rate (``h |lambda|max <= 1``).

    The bound of :func:`~drill_env.calibration.fit.bit_side_rate` is set by damping (a
    real, fast-decaying rate), where RK4 at ``h |lambda| = 1`` is within 2 % of the exact
    decay; the replay's own check is SciPy (``tests/calibration/test_replay.py``).
    """
    return max(1, int(np.ceil(dt * bit_side_rate(params))))


def bit_side_rate(params: ModelParams) -> float:
    """A bound (1/s) on the bit side's rates: shaft twist and bit speed with the collar held.

    ``(c_b + c_rb + |dT/dw|max) / J_b + sqrt(k_b / J_b)``, where the friction law's
    steepest slope ``R_b W (mu_sb - mu_cb) lambda_b delta`` bounds what velocity weakening
    adds to the damping rate (in either sign).
    """
    q = params
    slope = q.R_b * q.bit_load(q.wob) * (q.mu_sb - q.mu_cb) * q.lambda_b * q.stribeck_exponent
    return (q.c_b + q.c_rb + slope) / q.J_b + math.sqrt(q.k_b / q.J_b)


def replay_initial_state(
    top_speed: float, bit_speed: float, bit_torque: float, params: ModelParams
) -> tuple[np.ndarray, int]:
    """A start consistent with the first sample.

    The bit turns at its measured speed, or is stuck if it hardly turns; the shaft's twist
    makes the torque on bit, ``-k_b x + c_b (w_top - w_bit) - c_rb w_bit``, the measured one.
    """
    z = np.zeros(StateIndex(2).dim)
    z[0] = top_speed
    w = bit_speed if bit_speed > 0.05 else 0.0
    z[2] = w
    z[1] = (params.c_b * (top_speed - w) - params.c_rb * w - bit_torque) / params.k_b
    if params.memory and w > 0:
        z[StateIndex(2).contact_age] = params.memory_slip / w  # the age steady sliding holds
    return z, (K.SLIP if w > 0 else K.STICK)


@dataclass(frozen=True)
class ReplayResult:
    """Replayed bit speed (rad/s), torque on bit (N m) and mode per sample, shape ``(B, n)`` or ``(n,)``."""

    bit_speed: np.ndarray
    bit_torque: np.ndarray
    mode: np.ndarray


def replay_batch(
    params: list[ModelParams],
    top_speed: np.ndarray,
    wob: np.ndarray,
    dt: float,
    start: tuple[float, float],
) -> ReplayResult:
    """Replay every parameter set against one record (``start`` = first bit speed and torque).

    All sets must share ``n_pipe``. Returns arrays of shape ``(len(params), len(top_speed))``.
    """
    top_speed = np.ascontiguousarray(top_speed, dtype=np.float64)
    wob = np.ascontiguousarray(wob, dtype=np.float64)
    if top_speed.shape != wob.shape:
        raise ValueError(f"top_speed {top_speed.shape} and wob {wob.shape} must have the same length")
    n_b, n = len(params), len(top_speed)
    packed = np.stack([pack_bit_side(q) for q in params])
    starts = [replay_initial_state(top_speed[0], start[0], start[1], q) for q in params]
    z0 = np.stack([s[0] for s in starts])
    mode0 = np.array([s[1] for s in starts], dtype=np.int64)
    substeps = np.array([replay_substeps(q, dt) for q in params], dtype=np.int64)
    bit = np.empty((n_b, n))
    torque = np.empty((n_b, n))
    mode = np.empty((n_b, n), dtype=np.int64)
    if n_b == 1:
        replay_string(packed[0], top_speed, wob, dt, int(substeps[0]), z0[0], int(mode0[0]), bit[0], torque[0], mode[0])
    else:
        replay_batch_kernel(packed, top_speed, wob, dt, substeps, z0, mode0, bit, torque, mode)
    return ReplayResult(bit, torque, mode)


def replay(
    params: ModelParams, top_speed: np.ndarray, wob: np.ndarray, dt: float, start: tuple[float, float]
) -> ReplayResult:
    """:func:`replay_batch` for one parameter set; arrays of shape ``(n,)``."""
    r = replay_batch([params], top_speed, wob, dt, start)
    return ReplayResult(r.bit_speed[0], r.bit_torque[0], r.mode[0])
