"""Replay: the bit side of the model driven by a measured top speed and a measured WOB.

In a calibrated rig model (:mod:`drill_env.calibration.rig_model`) the motor, gearbox and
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

import numba
import numpy as np
from numba import njit, prange

from drill_env.bit_laws import shaft_torque, static_torque_of
from drill_env.dynamics import bit
from drill_env.dynamics import kernels as K
from drill_env.dynamics.model import StateIndex, pack
from drill_env.params import ModelParams

__all__ = [
    "ReplayResult",
    "balanced_order",
    "bit_side_rate",
    "pack_bit_side",
    "replay",
    "replay_batch",
    "replay_initial_state",
    "replay_substeps",
]


# The replay's hot path follows the simulator's rules (see the notes above
# ``drill_env.dynamics.kernels.FieldConstants``): the friction law's load (a power of the WOB) is
# evaluated once per WOB value in :class:`~drill_env.dynamics.kernels.FieldConstants`, not once per
# stage and guard; the chain length is the literal 2, so offsets fold and loops unroll; and
# the inlined helpers touch arrays outside branches only, which keeps the reference counts
# out of the loop (they also made the threads of a batch fight over one cache line). The
# arithmetic is the same expressions in the same order as the plain field, compiled without
# fast-math, so a replay is bit for bit what it was: ``calibrate`` writes the shipped
# presets and samples files byte for byte, as it did before this kernel
# (``tests/calibration/test_replay.py`` checks the replay against SciPy).

_N = 2  # the bit side is a two-disk chain: collar (driven) and bit
_IB = 2 * _N - 2  # index of the bit speed


@njit(cache=True, error_model="numpy", inline="always")
def _consts_at(p: np.ndarray, ctrl: np.ndarray, wob: float) -> K.FieldConstants:
    """The field's constants at WOB ``wob`` (the load's power evaluated here, once)."""
    ctrl[1] = wob
    return K.field_constants(p, ctrl, _N)


@njit(cache=True, error_model="numpy", inline="always")
def _rk4_driven(
    z: np.ndarray,
    mode: int,
    h: float,
    ya: float,
    yb: float,
    ca: K.FieldConstants,
    cm: K.FieldConstants,
    cb: K.FieldConstants,
    p: np.ndarray,
    out: np.ndarray,
    ks: np.ndarray,
    tmp: np.ndarray,
) -> None:
    """RK4 step of size ``h``, the collar's speed going linearly from ``ya`` to ``yb``.

    ``ca``, ``cm`` and ``cb`` are the field's constants at the WOB of the step's start,
    midpoint and end.
    """
    d = 2 * _N + 2
    ym = 0.5 * (ya + yb)
    for i in range(d):
        tmp[i] = z[i]
    for s in range(4):
        if s == 0:
            c, y = ca, ya
        elif s < 3:
            c, y = cm, ym
        else:
            c, y = cb, yb
        tmp[0] = y
        K.hoisted_field(tmp, mode, p, c, ks, s)
        ks[s, 0] = 0.0  # the collar's speed is prescribed
        a = 0.5 * h if s < 2 else h
        for i in range(d):
            tmp[i] = z[i] + a * ks[s, i]
    h6 = h / 6.0
    for i in range(d):
        out[i] = z[i] + h6 * (ks[0, i] + 2.0 * (ks[1, i] + ks[2, i]) + ks[3, i])
    out[0] = yb


@njit(cache=True, error_model="numpy", inline="always")
def _margin(yr: float, x: float, yb: float, theta: float, c: K.FieldConstants, mu_s: float, ageing: float) -> float:
    """Break-away margin ``static_torque - reaction_torque`` (the kernels' expressions, on scalars)."""
    tau_s = static_torque_of(c.rbw, mu_s, ageing, K.ageing_factor(theta, c.age_rate, c.age_form, c.age_exp))
    return tau_s - shaft_torque(x, yr, yb, c.kb, c.cb, c.crb)


@njit(cache=True, error_model="numpy", inline="always")
def _guard(z: np.ndarray, mode: int, c: K.FieldConstants, mu_s: float, ageing: float) -> float:
    """Positive inside the mode: bit speed while slipping, break-away margin while stuck.

    The state is read up front so that the branch works on scalars only.
    """
    yr = z[0]
    x = z[_IB - 1]
    yb = z[_IB]
    theta = z[2 * _N + 1]
    if mode == K.STICK:
        return _margin(yr, x, yb, theta, c, mu_s, ageing)
    return yb


@njit(cache=True, error_model="numpy", nogil=True)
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

    ``p`` is a two-disk chain (:func:`pack_bit_side`). Returns the number of located switches.
    """
    d = 2 * _N + 2
    z = z0.copy()
    z[0] = top_speed[0]
    out = np.empty(d)
    ze = np.empty(d)
    ks = np.empty((4, d))
    tmp = np.empty(d)
    ctrl = np.zeros(2)
    mu_s = p[K.P_MUS]
    ageing = p[K.P_AGEING]
    mode = mode0
    h = dt / substeps
    n_events = 0
    n_samples = top_speed.shape[0]
    c0 = _consts_at(p, ctrl, wob[0])
    c_last = c0
    w_last = wob[0]
    for k in range(n_samples):
        # record sample k; the torque on bit as a rig's sensor reads it: what the string
        # applies to the bit (the friction torque while stuck; friction plus the bit's
        # inertia while slipping)
        yb_k = z[_IB]
        bit_speed_out[k] = yb_k
        mode_out[k] = mode
        torque_out[k] = shaft_torque(z[_IB - 1], z[_IB - 2], yb_k, c0.kb, c0.cb, c0.crb)
        if k == n_samples - 1:
            break
        y_k = top_speed[k]
        dy = top_speed[k + 1] - y_k
        w_k = wob[k]
        dw = wob[k + 1] - w_k
        for s in range(substeps):
            fa = s / substeps
            fb = (s + 1) / substeps
            ya = y_k + fa * dy
            yb = y_k + fb * dy
            wa = w_k + fa * dw
            wb = w_k + fb * dw
            # the end of the last step is the start of this one: its constants are reused
            # when the WOB is bit for bit the same (always inside a sample)
            ca = c_last if wa == w_last else _consts_at(p, ctrl, wa)
            cm = _consts_at(p, ctrl, 0.5 * (wa + wb))
            cb = _consts_at(p, ctrl, wb)
            c_last = cb
            w_last = wb
            g0 = _guard(z, mode, ca, mu_s, ageing)
            if mode == K.STICK and g0 <= 0.0:
                # stuck past the break-away threshold: the margin ran out in the part of a
                # step after a switch, or with the WOB between samples. The bit breaks away
                # here; a bit that stayed stuck would wind the shaft up without end
                mode = K.SLIP
                n_events += 1
                g0 = z[_IB]
            _rk4_driven(z, mode, h, ya, yb, ca, cm, cb, p, out, ks, tmp)
            g1 = _guard(out, mode, cb, mu_s, ageing)
            if g1 < 0.0 and g0 > 0.0:
                theta = g0 / (g0 - g1)
                ym = ya + theta * (yb - ya)
                wm = wa + theta * (wb - wa)
                c_e = _consts_at(p, ctrl, wm)
                c_1 = _consts_at(p, ctrl, 0.5 * (wa + wm))
                _rk4_driven(z, mode, theta * h, ya, ym, ca, c_1, c_e, p, ze, ks, tmp)
                n_events += 1
                if mode == K.STICK:
                    mode = K.SLIP
                else:
                    ze[_IB] = 0.0
                    if _margin(ze[0], ze[_IB - 1], 0.0, ze[2 * _N + 1], c_e, mu_s, ageing) > 0.0:
                        mode = K.STICK
                c_2 = _consts_at(p, ctrl, 0.5 * (wm + wb))
                _rk4_driven(ze, mode, (1.0 - theta) * h, ym, yb, c_e, c_2, cb, p, out, ks, tmp)
                if mode == K.SLIP and out[_IB] < 0.0:
                    out[_IB] = 0.0
            elif mode == K.SLIP and g1 < 0.0:
                out[_IB] = 0.0
            for i in range(d):
                z[i] = out[i]
    return n_events


@njit(cache=True, parallel=True, error_model="numpy", nogil=True)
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
    order: np.ndarray,
) -> None:
    """:func:`replay_string` for every row of ``params``, taken in ``order`` (each thread a contiguous share of it)."""
    for k in prange(params.shape[0]):
        b = order[k]
        replay_string(
            params[b], top_speed, wob, dt, substeps[b], z0[b], mode0[b], bit_speed_out[b], torque_out[b], mode_out[b]
        )


def pack_bit_side(params: ModelParams) -> np.ndarray:
    """Packed parameters of the two-disk chain collar -> bit (the collar's speed is the input).

    Same layout as :func:`drill_env.dynamics.model.pack`, torque drive (unused), so the
    simulator's kernels evaluate it unchanged. A WOB that answers the bit
    (``wob_torque_gain``) is off: a replay feeds the law the measured WOB, which is the
    response already.
    """
    full = pack(params.replace(drive="torque", torque=0.0))
    head = full[: K.P_CHAIN].copy()
    head[K.P_N] = 2
    head[K.P_CRT] = 0.0
    # the record's WOB is the load cell's, the WOB as it already answers the bit: the law takes it as it is
    head[K.P_WGAIN] = 0.0
    return np.concatenate([head, [1.0 / params.J_r, 1.0 / params.J_b, params.k_b, params.c_b]])


def replay_substeps(params: ModelParams, dt: float) -> int:
    """Steps per sample so that RK4 resolves the bit side's fastest rate (``h |lambda|max <= 1``).

    The bound of :func:`bit_side_rate` is set by damping (a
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
    return (q.c_b + q.c_rb + bit.steepest_friction_slope(q)) / q.J_b + math.sqrt(q.k_b / q.J_b)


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
    z[1] = bit.twist_for_reaction(params, bit_torque, top_speed, w)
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
        return ReplayResult(bit, torque, mode)
    # each thread takes a contiguous share of the rows: order them so that the shares
    # cost alike (a posterior's walkers need 2 to 20 substeps a sample); every row is its
    # own replay, so the numbers do not depend on the order
    order = balanced_order(substeps, numba.get_num_threads())
    replay_batch_kernel(packed, top_speed, wob, dt, substeps, z0, mode0, bit, torque, mode, order)
    return ReplayResult(bit, torque, mode)


def balanced_order(cost: np.ndarray, shares: int) -> np.ndarray:
    """An order of the rows whose ``shares`` contiguous parts (sizes as equal as can be) cost alike.

    Greedy: the dearest row first, each to the cheapest part that has room. Returns the
    row indices, part after part.
    """
    cost = np.asarray(cost, dtype=float)
    n = len(cost)
    shares = max(1, min(int(shares), n))
    sizes = [n // shares + (1 if j < n % shares else 0) for j in range(shares)]
    parts: list[list[int]] = [[] for _ in range(shares)]
    totals = [0.0] * shares
    for i in np.argsort(-cost, kind="stable"):
        j = min((j for j in range(shares) if len(parts[j]) < sizes[j]), key=lambda j: totals[j])
        parts[j].append(int(i))
        totals[j] += float(cost[i])
    return np.array([i for part in parts for i in part], dtype=np.int64)


def replay(
    params: ModelParams, top_speed: np.ndarray, wob: np.ndarray, dt: float, start: tuple[float, float]
) -> ReplayResult:
    """:func:`replay_batch` for one parameter set; arrays of shape ``(n,)``."""
    r = replay_batch([params], top_speed, wob, dt, start)
    return ReplayResult(r.bit_speed[0], r.bit_torque[0], r.mode[0])
