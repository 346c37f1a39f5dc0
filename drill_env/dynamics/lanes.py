"""Batched four-disk strings across SIMD lanes: :func:`advance_batch4_lanes`.

:func:`drill_env.dynamics.kernels.advance_batch4` steps each string on its own: one
string's RK4 is a chain of dependent operations, so a core waits on latencies and its
vector units stay idle. Here the strings go in groups of :data:`LANES`, their states side
by side (structure of arrays: state ``i`` of every lane in one row), and every RK4 stage
is one loop over the lanes that LLVM compiles to AVX2 instructions, four strings per
instruction.

What stays exactly the scalar kernels':

* **The switches.** After each trial step the guards are compared lane by lane (the
  scalar kernel's own test: a guard that was ``>= 0`` at the start and is ``< 0`` at the
  end). A lane whose guard crossed is put back to the step's start and takes that step
  with the scalar :func:`~drill_env.dynamics.kernels.advance`, which locates the switch
  on its RK4 solution and finishes the step in the new mode. A stick-slip cycle has two
  switches and hundreds of steps, so that is a small share of steps (0.06 % of the
  string-steps in the bench's batch).
* **The model.** Groups the lanes cannot take (a Karnopp law, friction with memory, a
  Stribeck exponent other than 1, or a short last group) run the scalar kernel string by
  string.

What differs, within rounding: the Stribeck factor ``exp(-lambda w)`` is
:func:`exp_lanes` (a Cody–Waite reduction and a degree-13 polynomial, within 2 ulp of
libm over the range used), since a libm call would stop the loop from vectorising; the
RK4 sum is accumulated stage by stage, ``((k1 + 2 k2) + 2 k3) + k4``; and LLVM may fuse
multiply-adds differently. A string's trajectory therefore agrees with the scalar
kernel's to rounding per step (``tests/dynamics/test_lanes.py``), as the scalar kernels
agree with themselves across builds (see the note above
:class:`~drill_env.dynamics.kernels.FieldConstants`).
"""

from __future__ import annotations

import numpy as np
from llvmlite import ir
from numba import njit, prange, types
from numba.extending import intrinsic, overload

from drill_env.dynamics import kernels as K

__all__ = ["LANES", "advance_batch4_lanes", "exp_lanes", "lanes_eligible"]

LANES = 8
"""Strings per group: two AVX2 registers of four doubles, so two independent chains per stage."""

# contraction (fused multiply-add) only: exp_lanes' rounding trick must not be re-associated away
_FLAGS = {"contract"}

_N = 4  # disks
_D = 2 * _N + 2  # state length
_IB = 2 * _N - 2  # bit speed


@intrinsic
def _bitcast_to_float(typingctx, bits):  # noqa: ANN001, ANN202 - a numba intrinsic
    sig = types.float64(types.int64)

    def codegen(context, builder, signature, args):  # noqa: ANN001, ANN202
        return builder.bitcast(args[0], ir.DoubleType())

    return sig, codegen


@intrinsic
def _bitcast_to_int(typingctx, x):  # noqa: ANN001, ANN202 - a numba intrinsic
    sig = types.int64(types.float64)

    def codegen(context, builder, signature, args):  # noqa: ANN001, ANN202
        return builder.bitcast(args[0], ir.IntType(64))

    return sig, codegen


def _bits_to_float(bits: int) -> float:
    """The float64 whose bit pattern is the int64 ``bits`` (compiled: a register move)."""
    return float(np.array(bits, dtype=np.int64).view(np.float64))


def _float_to_bits(x: float) -> int:
    """The int64 bit pattern of the float64 ``x`` (compiled: a register move)."""
    return int(np.array(x, dtype=np.float64).view(np.int64))


# compiled code takes the intrinsics; with NUMBA_DISABLE_JIT=1 the Python versions above run
@overload(_bits_to_float)
def _bits_to_float_compiled(bits):  # noqa: ANN001, ANN202
    return lambda bits: _bitcast_to_float(bits)


@overload(_float_to_bits)
def _float_to_bits_compiled(x):  # noqa: ANN001, ANN202
    return lambda x: _bitcast_to_int(x)


_LOG2E = 1.4426950408889634
_LN2_HI = 6.93147180369123816490e-01  # ln 2 split in two (fdlibm): k ln2_hi is exact for |k| < 2^20
_LN2_LO = 1.90821492927058770002e-10
_SHIFT = 6755399441055744.0  # 1.5 * 2^52: adding it rounds to an integer held in the low bits
_SHIFT_BITS = 0x4338000000000000
# 1/k!, k = 0..13: the Taylor series of exp on |r| <= ln2 / 2 (remainder below 1e-17)
_C = (
    1.0,
    1.0,
    0.5,
    1.0 / 6.0,
    1.0 / 24.0,
    1.0 / 120.0,
    1.0 / 720.0,
    1.0 / 5040.0,
    1.0 / 40320.0,
    1.0 / 362880.0,
    1.0 / 3628800.0,
    1.0 / 39916800.0,
    1.0 / 479001600.0,
    1.0 / 6227020800.0,
)


@njit(cache=True, error_model="numpy", fastmath=_FLAGS, inline="always")
def exp_lanes(x: float) -> float:
    """``exp(x)`` without a library call, so that a loop over lanes vectorises.

    ``x = k ln2 + r`` with ``|r| <= ln2 / 2``; ``exp(r)`` by its Taylor polynomial,
    ``2^k`` built in the exponent bits. Below -708 the result is that of -708 (about
    3e-308; the friction law adds it to a coefficient of order 0.1), above 709 that of
    709 (the law never asks: its argument is ``-lambda w <= 0`` while sliding). NaN stays NaN.
    """
    # clamped by comparisons that keep a NaN (max() would replace it)
    if x < -708.0:
        x = -708.0
    if x > 709.0:
        x = 709.0
    t = x * _LOG2E + _SHIFT
    k = t - _SHIFT  # x / ln2 rounded to an integer
    r = (x - k * _LN2_HI) - k * _LN2_LO
    # Estrin's scheme: four levels of multiply-adds instead of Horner's thirteen in a row
    r2 = r * r
    r4 = r2 * r2
    r8 = r4 * r4
    s0 = (_C[0] + _C[1] * r) + (_C[2] + _C[3] * r) * r2
    s1 = (_C[4] + _C[5] * r) + (_C[6] + _C[7] * r) * r2
    s2 = (_C[8] + _C[9] * r) + (_C[10] + _C[11] * r) * r2
    s3 = _C[12] + _C[13] * r
    p = (s0 + s1 * r4) + (s2 + s3 * r4) * r8
    ki = _float_to_bits(t) - _SHIFT_BITS
    return p * _bits_to_float((ki + 1023) << 52)


@njit(cache=True, error_model="numpy", fastmath=_FLAGS)
def lanes_eligible(params: np.ndarray, b0: int) -> bool:
    """True when strings ``b0 .. b0 + LANES - 1`` are ones the lanes can step.

    Four disks, the paper's bit law with the exponential Stribeck factor, no memory, the WOB an input, no
    current limit.
    """
    ok = True
    for lane in range(LANES):
        p = params[b0 + lane]
        if int(p[K.P_N]) != _N or int(p[K.P_LAW]) != K.LAW_PAPER or p[K.P_DELTA] != 1.0 or p[K.P_AGEING] != 0.0:
            ok = False
        if p[K.P_WGAIN] != 0.0:  # the lanes hold the friction's load constant over a step
            ok = False
        if p[K.P_ILIM] > 0.0:  # the lanes' drive has no current limit
            ok = False
    return ok


# One scratch array ``W`` (row ``r``, lane ``l`` at ``r * LANES + l``) holds everything a
# group steps with, at constant row offsets. LLVM can then see that a loop over the lanes
# never stores where it loads (the rows are LANES apart, from one base); with separate
# arrays it could not rule out aliasing, and left the loops scalar.
_JT, _J1, _J2, _JB, _K1, _K2, _K3, _C1, _C2, _C3, _CRT, _CRB = range(12)
_GKT, _U0, _VSAT, _RA, _KEG, _LA, _RBW, _MUC, _DMU, _LAM, _TAUS = range(12, 23)
_N_CONST = 23
_RZ = 0  # a state: the step's start on even steps, its end on odd ones
_RO = _RZ + _D  # the other state (two blocks: a step never copies its result back)
_RT = _RO + _D  # a stage's argument
_RK = _RT + _D  # the stages' weighted sum k1 + 2 k2 + 2 k3 + k4
_RC = _RK + _D  # the constants, rows _JT ..
_RS = _RC + _N_CONST  # 1 while sliding, 0 while stuck
_RGZ = _RS + 1  # guard at the state in block _RZ
_RGO = _RGZ + 1  # guard at the state in block _RO
_RSTUCK = _RGO + 1  # time stuck in this call (s)
_ROWS = _RSTUCK + 1


@njit(cache=True, error_model="numpy", fastmath=_FLAGS, inline="always")
def _stage(W: np.ndarray, src: int, dst: int, z: int, a: float, kind: int) -> None:
    """One RK4 stage of every lane at the states in rows ``src ..`` (branch-free in the lanes).

    ``kind`` (a constant where it is inlined) says what the stage's derivative ``f`` feeds,
    in the same pass: 0 and 1 (first; second or third stage) add ``f`` (weights 1; 2) to
    the sum ``k1 + 2 k2 + 2 k3 + k4`` in rows ``_RK ..`` and write the next stage's argument
    ``Z + a f`` from the state in rows ``z ..``; 3 (the last stage) writes the step's result
    ``Z + a (sum + f)`` into rows ``dst ..``. The sum is taken left to right, so it rounds
    differently from the scalar kernel's ``k1 + 2 (k2 + k3) + k4``.
    """
    for lane in range(LANES):
        y0 = W[(src + 0) * LANES + lane]
        x1 = W[(src + 1) * LANES + lane]
        y1 = W[(src + 2) * LANES + lane]
        x2 = W[(src + 3) * LANES + lane]
        y2 = W[(src + 4) * LANES + lane]
        x3 = W[(src + 5) * LANES + lane]
        yb = W[(src + 6) * LANES + lane]
        cur = W[(src + 7) * LANES + lane]
        e = exp_lanes(-W[(_RC + _LAM) * LANES + lane] * yb)
        f1 = W[(_RC + _K1) * LANES + lane] * x1 + W[(_RC + _C1) * LANES + lane] * (y1 - y0)
        f2 = W[(_RC + _K2) * LANES + lane] * x2 + W[(_RC + _C2) * LANES + lane] * (y2 - y1)
        f3 = W[(_RC + _K3) * LANES + lane] * x3 + W[(_RC + _C3) * LANES + lane] * (yb - y2)
        # drive: DC motor (gkt I, the current's rate) or a torque (u0, no current)
        u = W[(_RC + _GKT) * LANES + lane] * cur + W[(_RC + _U0) * LANES + lane]
        di = (
            W[(_RC + _VSAT) * LANES + lane] - W[(_RC + _RA) * LANES + lane] * cur - W[(_RC + _KEG) * LANES + lane] * y0
        ) * W[(_RC + _LA) * LANES + lane]
        tau_r = -f3 - W[(_RC + _CRB) * LANES + lane] * yb
        tb = W[(_RC + _RBW) * LANES + lane] * (W[(_RC + _MUC) * LANES + lane] + W[(_RC + _DMU) * LANES + lane] * e)
        ab = (tau_r - tb) * W[(_RC + _JB) * LANES + lane]
        d = (
            (u - W[(_RC + _CRT) * LANES + lane] * y0 + f1) * W[(_RC + _JT) * LANES + lane],
            y1 - y0,
            (f2 - f1) * W[(_RC + _J1) * LANES + lane],
            y2 - y1,
            (f3 - f2) * W[(_RC + _J2) * LANES + lane],
            yb - y2,
            ab if W[_RS * LANES + lane] > 0.5 else 0.0,
            di,
            y0,
            0.0,
        )
        if kind == 0:  # the first stage starts the weighted sum k1 + 2 k2 + 2 k3 + k4
            for i in range(_D):
                W[(_RK + i) * LANES + lane] = d[i]
        elif kind == 1:
            for i in range(_D):
                W[(_RK + i) * LANES + lane] += 2.0 * d[i]
        if kind < 3:  # the next stage's argument
            for i in range(_D):
                W[(_RT + i) * LANES + lane] = W[(z + i) * LANES + lane] + a * d[i]
        else:  # the step's result, a = h / 6
            for i in range(_D):
                W[(dst + i) * LANES + lane] = W[(z + i) * LANES + lane] + a * (W[(_RK + i) * LANES + lane] + d[i])


@njit(cache=True, error_model="numpy", fastmath=_FLAGS, inline="always")
def _rk4(W: np.ndarray, z: int, out: int, h: float) -> None:
    """One RK4 step of every lane from the state in rows ``z ..`` to rows ``out ..`` (the stages written out)."""
    h2 = 0.5 * h
    h6 = h / 6.0
    _stage(W, z, out, z, h2, 0)
    _stage(W, _RT, out, z, h2, 1)
    _stage(W, _RT, out, z, h, 1)
    _stage(W, _RT, out, z, h6, 3)


@njit(cache=True, error_model="numpy", fastmath=_FLAGS, inline="always")
def _step(W: np.ndarray, z: int, out: int, gz: int, gout: int, h: float) -> int:
    """RK4 from block ``z`` to block ``out``, the guards there into row ``gout``; returns how many crossed.

    Every lane is charged ``h`` of stuck time if it started stuck; :func:`_switches`
    corrects the lanes that switched.
    """
    _rk4(W, z, out, h)
    _guards(W, out, gout)
    crossed = 0
    for lane in range(LANES):
        crossed += 1 if (W[gz * LANES + lane] >= 0.0) & (W[gout * LANES + lane] < 0.0) else 0
        W[_RSTUCK * LANES + lane] += h * (1.0 - W[_RS * LANES + lane])
    return crossed


@njit(cache=True, error_model="numpy", fastmath=_FLAGS)
def _load_constants(params: np.ndarray, ctrls: np.ndarray, b0: int, W: np.ndarray) -> None:
    """The field's constants (:func:`~drill_env.dynamics.kernels.field_constants`) of each lane, into their rows."""
    for lane in range(LANES):
        p = params[b0 + lane]
        c = K.field_constants(p, ctrls[b0 + lane], _N)
        dc = 1.0 if c.dc else 0.0  # a torque drive: u = u0 and no current
        values = (
            c.jt,
            p[c.j0 + 1],
            p[c.j0 + 2],
            c.jb,
            p[c.k0],
            p[c.k0 + 1],
            p[c.k0 + 2],
            p[c.c0],
            p[c.c0 + 1],
            p[c.c0 + 2],
            c.crt,
            c.crb,
            c.gkt * dc,
            0.0 if c.dc else c.u0,
            c.vsat * dc,
            c.ra * dc,
            c.keg * dc,
            c.la * dc,
            c.rbw,
            c.muc,
            c.dmu,
            c.lam,
            c.tau_s,
        )
        for j in range(_N_CONST):
            W[(_RC + j) * LANES + lane] = values[j]


@njit(cache=True, error_model="numpy", fastmath=_FLAGS, inline="always")
def _guards(W: np.ndarray, src: int, dst: int) -> None:
    """Paper-law guard of each lane at the states in rows ``src ..`` into row ``dst``.

    The break-away margin while stuck, the bit speed while sliding.
    """
    for lane in range(LANES):
        yb = W[(src + _IB) * LANES + lane]
        tau_r = (
            -W[(_RC + _K3) * LANES + lane] * W[(src + _IB - 1) * LANES + lane]
            + W[(_RC + _C3) * LANES + lane] * (W[(src + _IB - 2) * LANES + lane] - yb)
            - W[(_RC + _CRB) * LANES + lane] * yb
        )
        margin = W[(_RC + _TAUS) * LANES + lane] - tau_r
        W[dst * LANES + lane] = yb if W[_RS * LANES + lane] > 0.5 else margin


@njit(cache=True, error_model="numpy", fastmath=_FLAGS)
def _switches(
    W: np.ndarray,
    z: int,
    out: int,
    gz: int,
    gout: int,
    M: np.ndarray,
    counts: np.ndarray,
    b0: int,
    params: np.ndarray,
    ctrls: np.ndarray,
    h: float,
) -> None:
    """Redo, with the scalar kernel, the step of each lane whose guard crossed (a real call: rare).

    From the step's start in block ``z``: the scalar :func:`~drill_env.dynamics.kernels.advance`
    locates the switch and finishes the step; its state goes to block ``out``, its mode,
    stuck time, stick entries and switches to the lane. The guards of block ``out`` are
    evaluated again (the modes changed).
    """
    zl = np.empty(_D)
    work = np.empty((9, _D))
    acc = np.zeros(3)
    no_t = np.empty(0)
    no_i = np.empty(0, dtype=np.int8)
    no_s = np.empty((0, _D))
    zero = np.int64(0)
    one = np.int64(1)
    for lane in range(LANES):
        if W[gz * LANES + lane] >= 0.0 and W[gout * LANES + lane] < 0.0:
            b = b0 + lane
            for i in range(_D):
                zl[i] = W[(z + i) * LANES + lane]
            acc[0] = 0.0
            acc[1] = 0.0
            acc[2] = 0.0
            mode, _ = K.advance(
                zl, M[lane], 0.0, h, one, params[b], ctrls[b], 4, work, acc,
                K.SwitchLog(no_t, no_i, no_i, no_s), zero, zero, K.StepRecord(no_t, no_s, no_i, no_t), 1,
            )  # fmt: skip
            # _step charged h if the lane started stuck: the scalar kernel's own figure instead
            W[_RSTUCK * LANES + lane] += acc[0] - h * (1.0 - W[_RS * LANES + lane])
            M[lane] = mode
            W[_RS * LANES + lane] = 0.0 if mode == K.STICK else 1.0
            counts[0, lane] += acc[1]
            counts[1, lane] += acc[2]
            for i in range(_D):
                W[(out + i) * LANES + lane] = zl[i]
    _guards(W, out, gout)


@njit(cache=True, error_model="numpy", fastmath=_FLAGS)
def _advance_group(
    b0: int,
    states: np.ndarray,
    modes: np.ndarray,
    params: np.ndarray,
    ctrls: np.ndarray,
    h: float,
    n_steps: int,
    stats: np.ndarray,
) -> None:
    """Advance strings ``b0 .. b0 + LANES - 1`` by ``n_steps`` steps of ``h`` (see the module docstring).

    The state alternates between two blocks of rows, so no step copies its result back.
    """
    W = np.zeros(_ROWS * LANES)
    _load_constants(params, ctrls, b0, W)
    M = np.empty(LANES, dtype=np.int64)
    counts = np.zeros((2, LANES))  # stick entries, switches
    for lane in range(LANES):
        b = b0 + lane
        for i in range(_D):
            W[(_RZ + i) * LANES + lane] = states[b, i]
        M[lane] = K.consistent_mode(states[b], int(modes[b]), params[b], ctrls[b])
        W[_RS * LANES + lane] = 0.0 if M[lane] == K.STICK else 1.0
    _guards(W, _RZ, _RGZ)
    for _pair in range(n_steps // 2):
        if _step(W, _RZ, _RO, _RGZ, _RGO, h) > 0:
            _switches(W, _RZ, _RO, _RGZ, _RGO, M, counts, b0, params, ctrls, h)
        if _step(W, _RO, _RZ, _RGO, _RGZ, h) > 0:
            _switches(W, _RO, _RZ, _RGO, _RGZ, M, counts, b0, params, ctrls, h)
    if n_steps % 2 == 1:
        if _step(W, _RZ, _RO, _RGZ, _RGO, h) > 0:
            _switches(W, _RZ, _RO, _RGZ, _RGO, M, counts, b0, params, ctrls, h)
        for i in range(_D):
            for lane in range(LANES):
                W[(_RZ + i) * LANES + lane] = W[(_RO + i) * LANES + lane]
    for lane in range(LANES):
        b = b0 + lane
        for i in range(_D):
            states[b, i] = W[(_RZ + i) * LANES + lane]
        modes[b] = M[lane]
        stats[b, 0] = W[_RSTUCK * LANES + lane]
        stats[b, 1] = counts[0, lane]
        stats[b, 2] = counts[1, lane]


@njit(cache=True, parallel=True, error_model="numpy", fastmath=_FLAGS)
def advance_batch4_lanes(
    states: np.ndarray,
    modes: np.ndarray,
    params: np.ndarray,
    ctrls: np.ndarray,
    h: float,
    n_steps: int,
    stats: np.ndarray,
) -> None:
    """:func:`~drill_env.dynamics.kernels.advance_batch4` with the strings in groups of :data:`LANES` SIMD lanes.

    Same arguments and results (within rounding, see the module docstring). Groups the
    lanes cannot take, and the strings past the last whole group, run the scalar kernel.
    """
    n_b = states.shape[0]
    n_groups = n_b // LANES
    for g in prange(n_groups + (n_b - n_groups * LANES)):
        if g < n_groups:
            b0 = np.int64(g) * LANES
            if lanes_eligible(params, b0):
                _advance_group(b0, states, modes, params, ctrls, h, n_steps, stats)
            else:
                for lane in range(LANES):
                    K.advance_string(b0 + lane, states, modes, params, ctrls, h, n_steps, stats, 4, 1)
        else:
            b = n_groups * LANES + (np.int64(g) - n_groups)
            K.advance_string(b, states, modes, params, ctrls, h, n_steps, stats, 4, 1)
