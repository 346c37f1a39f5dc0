"""The four-disk chain's register path: the paper's string stepped with every index a constant (the envs' hot loop)."""

from __future__ import annotations

import numpy as np
from numba import njit, types
from numba.extending import overload

from drill_env.bit_laws import shaft_torque, stribeck_decay
from drill_env.dynamics.kernels.constants import _FAST, SLIP, STICK
from drill_env.dynamics.kernels.field import FieldConstants


@njit(cache=True, error_model="numpy", fastmath=_FAST)
def _field_chain4(
    t0: float, t1: float, t2: float, t3: float, t4: float, t5: float, t6: float, t7: float, t8: float, t9: float,
    mode: int, c: FieldConstants,
    k1: float, k2: float, k3: float, c1: float, c2: float, c3: float, jp: float, jr: float,
) -> tuple[float, float, float, float, float, float, float, float, float, float]:  # fmt: skip
    """:func:`hoisted_field` of the four-disk chain on scalars, for the paper's law without memory.

    State ``(y_t, x_p, y_p, x_r, y_r, x_b, y_b, i, angle, contact age)``; ``mode`` is
    STICK or SLIP. The same expressions as :func:`hoisted_field` for that case; the Karnopp law,
    other Stribeck exponents and memory take the general field (each branch here is
    compiled into every RK4 stage). A real call with scalars only (no reference counts):
    LLVM inlines it into each stage, and numba types it once.
    """
    e = stribeck_decay(c.lam * t6, 1.0) if mode == SLIP else 0.0
    f1 = k1 * t1 + c1 * (t2 - t0)
    f2 = k2 * t3 + c2 * (t4 - t2)
    f3 = k3 * t5 + c3 * (t6 - t4)
    if c.dc:
        u = c.gkt * t7
        di = (c.vsat - c.ra * t7 - c.keg * t0) * c.la
    else:
        u = c.u0
        di = 0.0
    ab = 0.0 if mode == STICK else (-f3 - c.crb * t6 - c.rbw * (c.muc + c.dmu * e)) * c.jb
    return (
        (u - c.crt * t0 + f1) * c.jt,
        t2 - t0,
        (f2 - f1) * jp,
        t4 - t2,
        (f3 - f2) * jr,
        t6 - t4,
        ab,
        di,
        t0,
        0.0,
    )


@njit(cache=True, error_model="numpy", fastmath=_FAST, inline="always")
def _rk4_chain4_at(
    z0: float, z1: float, z2: float, z3: float, z4: float, z5: float, z6: float, z7: float, z8: float, z9: float,
    mode: int, h: float, c: FieldConstants,
    k1: float, k2: float, k3: float, c1: float, c2: float, c3: float, jp: float, jr: float,
) -> tuple[float, float, float, float, float, float, float, float, float, float]:  # fmt: skip
    """:func:`_rk4` for the four-disk chain with the state in registers.

    The same field and the same sums as :func:`hoisted_field` and :func:`_rk4` (``k1 + 2 (k2 +
    k3) + k4``), as straight-line code on scalars: a stage's argument and its rates never
    go through memory. Through arrays LLVM cannot tell that ``z``, ``out`` and the stage
    rows do not overlap, so every stage stored its values and loaded them back, on the
    critical path of four dependent stages. The chain's parameters come in as scalars
    (:func:`_chain4`).
    """
    r = 0.5 * h
    a0, a1, a2, a3, a4, a5, a6, a7, a8, a9 = _field_chain4(
        z0, z1, z2, z3, z4, z5, z6, z7, z8, z9, mode, c, k1, k2, k3, c1, c2, c3, jp, jr
    )
    b0, b1, b2, b3, b4, b5, b6, b7, b8, b9 = _field_chain4(
        z0 + r * a0, z1 + r * a1, z2 + r * a2, z3 + r * a3, z4 + r * a4,
        z5 + r * a5, z6 + r * a6, z7 + r * a7, z8 + r * a8, z9 + r * a9,
        mode, c, k1, k2, k3, c1, c2, c3, jp, jr,
    )  # fmt: skip
    d0, d1, d2, d3, d4, d5, d6, d7, d8, d9 = _field_chain4(
        z0 + r * b0, z1 + r * b1, z2 + r * b2, z3 + r * b3, z4 + r * b4,
        z5 + r * b5, z6 + r * b6, z7 + r * b7, z8 + r * b8, z9 + r * b9,
        mode, c, k1, k2, k3, c1, c2, c3, jp, jr,
    )  # fmt: skip
    e0, e1, e2, e3, e4, e5, e6, e7, e8, e9 = _field_chain4(
        z0 + h * d0, z1 + h * d1, z2 + h * d2, z3 + h * d3, z4 + h * d4,
        z5 + h * d5, z6 + h * d6, z7 + h * d7, z8 + h * d8, z9 + h * d9,
        mode, c, k1, k2, k3, c1, c2, c3, jp, jr,
    )  # fmt: skip
    h6 = h / 6.0
    return (
        z0 + h6 * (a0 + 2.0 * (b0 + d0) + e0),
        z1 + h6 * (a1 + 2.0 * (b1 + d1) + e1),
        z2 + h6 * (a2 + 2.0 * (b2 + d2) + e2),
        z3 + h6 * (a3 + 2.0 * (b3 + d3) + e3),
        z4 + h6 * (a4 + 2.0 * (b4 + d4) + e4),
        z5 + h6 * (a5 + 2.0 * (b5 + d5) + e5),
        z6 + h6 * (a6 + 2.0 * (b6 + d6) + e6),
        z7 + h6 * (a7 + 2.0 * (b7 + d7) + e7),
        z8 + h6 * (a8 + 2.0 * (b8 + d8) + e8),
        z9 + h6 * (a9 + 2.0 * (b9 + d9) + e9),
    )


@njit(cache=True, error_model="numpy", fastmath=_FAST, inline="always")
def _chain4(p: np.ndarray, c: FieldConstants) -> tuple[float, float, float, float, float, float, float, float]:
    """``(k_1, k_2, k_3, c_1, c_2, c_3, 1/J_p, 1/J_r)`` of a four-disk chain."""
    return p[c.k0], p[c.k0 + 1], p[c.k0 + 2], p[c.c0], p[c.c0 + 1], p[c.c0 + 2], p[c.j0 + 1], p[c.j0 + 2]


@njit(cache=True, error_model="numpy", fastmath=_FAST)
def _free_steps_chain4(
    z: np.ndarray,
    mode: int,
    t: float,
    h: float,
    step0: int,
    max_steps: int,
    p: np.ndarray,
    c: FieldConstants,
    g0_old: float,
    stuck_time: float,
    stuck_since_record: float,
    record_every: int,
    until_record: int,
    n_rec: int,
    rec_t: np.ndarray,
    rec_state: np.ndarray,
    rec_mode: np.ndarray,
    rec_stuck: np.ndarray,
) -> tuple[int, float, float, float, int, int]:
    """Whole steps of a four-disk chain while no guard crosses, the state in registers throughout.

    Takes steps ``step0, step0 + 1, ...`` (at most ``max_steps``) as :func:`advance` takes a
    step without a switch: RK4 with the same sums (on scalars, so its last bits may differ),
    the same guard test, the same sums of the stuck time, the same records. Stops before the
    first step in which the guard crosses,
    ``z`` left at that step's start for :func:`advance` to locate the switch. Returns
    ``(steps taken, stuck_time, stuck_since_record, g0, until_record, n_rec)``. Between
    steps the state never goes through memory (1.3-2x one string's speed). The paper's law
    without memory and with the WOB an input only (the lanes' case, and the bench's); other
    laws return at once and take the general steps.
    """
    if not c.paper or c.mem or c.delta != 1.0 or c.wresp:
        return 0, stuck_time, stuck_since_record, g0_old, until_record, n_rec
    k1, k2, k3, c1, c2, c3, jp, jr = _chain4(p, c)
    z0, z1, z2, z3, z4, z5, z6, z7, z8, z9 = z[0], z[1], z[2], z[3], z[4], z[5], z[6], z[7], z[8], z[9]
    stuck = mode == STICK
    done = 0
    while done < max_steps:
        o0, o1, o2, o3, o4, o5, o6, o7, o8, o9 = _rk4_chain4_at(
            z0, z1, z2, z3, z4, z5, z6, z7, z8, z9, mode, h, c, k1, k2, k3, c1, c2, c3, jp, jr
        )
        # :func:`_guard_values` for the paper's law without memory: one guard
        g0_new = c.tau_s - shaft_torque(o5, o4, o6, c.kb, c.cb, c.crb) if stuck else o6
        if g0_old >= 0.0 and g0_new < 0.0:
            break
        z0, z1, z2, z3, z4, z5, z6, z7, z8, z9 = o0, o1, o2, o3, o4, o5, o6, o7, o8, o9
        g0_old = g0_new
        if stuck:
            stuck_time += h
            stuck_since_record += h
        done += 1
        if record_every > 0:
            until_record -= 1
            if until_record == 0:
                until_record = record_every
                n_rec += 1
                rec_t[n_rec] = t + (step0 + done) * h
                rec_state[n_rec, 0], rec_state[n_rec, 1], rec_state[n_rec, 2] = z0, z1, z2
                rec_state[n_rec, 3], rec_state[n_rec, 4], rec_state[n_rec, 5] = z3, z4, z5
                rec_state[n_rec, 6], rec_state[n_rec, 7], rec_state[n_rec, 8] = z6, z7, z8
                rec_state[n_rec, 9] = z9
                rec_mode[n_rec] = mode
                rec_stuck[n_rec] = stuck_since_record
                stuck_since_record = 0.0
    z[0], z[1], z[2], z[3], z[4], z[5], z[6], z[7], z[8], z[9] = z0, z1, z2, z3, z4, z5, z6, z7, z8, z9
    return done, stuck_time, stuck_since_record, g0_old, until_record, n_rec


def _free_steps_n(  # noqa: ANN201
    z, mode, t, h, step0, max_steps, p, c, g0_old, stuck_time, stuck_since_record,  # noqa: ANN001
    record_every, until_record, n_rec, rec_t, rec_state, rec_mode, rec_stuck, n, free,  # noqa: ANN001
):  # fmt: skip
    """:func:`_free_steps_chain4` (same arguments) for literal ``n = 4`` and ``free = 1``; no steps otherwise.

    With no steps taken, the caller takes them the general way.

    Chosen while compiling (the overload below); this Python body runs under ``NUMBA_DISABLE_JIT=1``.
    """
    if n == 4 and free == 1:
        return _free_steps_chain4(
            z, mode, t, h, step0, max_steps, p, c, g0_old, stuck_time, stuck_since_record,
            record_every, until_record, n_rec, rec_t, rec_state, rec_mode, rec_stuck,
        )  # fmt: skip
    return 0, stuck_time, stuck_since_record, g0_old, until_record, n_rec


@overload(_free_steps_n, inline="always", prefer_literal=True)
def _free_steps_n_compiled(  # noqa: ANN202
    z, mode, t, h, step0, max_steps, p, c, g0_old, stuck_time, stuck_since_record,  # noqa: ANN001
    record_every, until_record, n_rec, rec_t, rec_state, rec_mode, rec_stuck, n, free,  # noqa: ANN001
):  # fmt: skip
    four = isinstance(n, types.IntegerLiteral) and n.literal_value == 4
    if four and isinstance(free, types.IntegerLiteral) and free.literal_value == 1:

        def run(  # noqa: ANN202
            z, mode, t, h, step0, max_steps, p, c, g0_old, stuck_time, stuck_since_record,  # noqa: ANN001
            record_every, until_record, n_rec, rec_t, rec_state, rec_mode, rec_stuck, n, free,  # noqa: ANN001
        ):  # fmt: skip
            return _free_steps_chain4(
                z, mode, t, h, step0, max_steps, p, c, g0_old, stuck_time, stuck_since_record,
                record_every, until_record, n_rec, rec_t, rec_state, rec_mode, rec_stuck,
            )  # fmt: skip

        return run

    def none(  # noqa: ANN202
        z, mode, t, h, step0, max_steps, p, c, g0_old, stuck_time, stuck_since_record,  # noqa: ANN001
        record_every, until_record, n_rec, rec_t, rec_state, rec_mode, rec_stuck, n, free,  # noqa: ANN001
    ):  # fmt: skip
        return 0, stuck_time, stuck_since_record, g0_old, until_record, n_rec

    return none
