"""The hybrid integrator: RK4 steps between exactly located stick/slip switches, for any chain."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from drill_env.dynamics.kernels.chain4 import _free_steps_n
from drill_env.dynamics.kernels.constants import _FAST, MAX_EVENTS_PER_STEP, STICK
from drill_env.dynamics.kernels.field import _guard_values, _rk4, field_constants, transition


class SwitchLog(NamedTuple):
    """Where :func:`advance` writes the switches it locates: room for ``len(t)`` of them."""

    t: np.ndarray
    """Time of each switch (s)."""
    from_mode: np.ndarray
    """Mode before it (int8)."""
    to_mode: np.ndarray
    """Mode after it (int8)."""
    state: np.ndarray
    """State at it, shape ``(room, dim)``."""


class StepRecord(NamedTuple):
    """Where :func:`advance` writes the state every ``record_every`` steps (row 0 is the caller's)."""

    t: np.ndarray
    """Time of each record (s)."""
    state: np.ndarray
    """State at it, shape ``(records, dim)``."""
    mode: np.ndarray
    """Mode at it (int8)."""
    stuck: np.ndarray
    """Time stuck since the previous record (s)."""


@njit(cache=True, error_model="numpy", fastmath=_FAST)
def advance(
    z: np.ndarray,
    mode: int,
    t: float,
    h: float,
    n_steps: int,
    p: np.ndarray,
    ctrl: np.ndarray,
    n: int,
    work: np.ndarray,
    acc: np.ndarray,
    switches: SwitchLog,
    n_ev: int,
    record_every: int,
    record: StepRecord,
    free_steps: int,
) -> tuple[int, int]:
    """Advance ``z`` (in place) by ``n_steps`` steps of ``h`` from time ``t``, locating switches.

    Each switch inside a step is located on the RK4 solution, the state is moved to it
    and projected onto the switching surface, and the rest of the step is taken in the
    new mode: switches never wait for a step boundary.

    * ``acc[0] += time stuck``, ``acc[1] += stick entries``, ``acc[2] += switches``.
    * Switches are appended to ``switches`` (:class:`SwitchLog`) from index ``n_ev`` while
      room remains; the returned count goes on past the room, so callers can tell.
    * When ``record_every > 0`` the state after every ``record_every``-th step goes to
      row ``1 + step // record_every`` of ``record`` (:class:`StepRecord`, whose ``stuck``
      gets the stuck time since the previous record).
    * ``work`` is scratch of shape ``(k, dim)`` with ``k >= 6`` (callers pass 9).

    ``n == int(p[P_N])`` is the chain length. Passed as the literal 4 (from the ``...4``
    kernels) numba compiles a copy of the loop with every index constant and the loops
    over the disks unrolled (~2x per step for the paper's string); passed at run time it
    compiles the general loop. Python picks the kernel, so only the variant in use is
    ever compiled (both in one kernel made a first run compile for most of a minute).

    ``free_steps``, a literal 1 with the literal ``n = 4``, compiles in
    :func:`_free_steps_chain4`: runs of steps without a switch with the state in
    registers (1.3-2x one string's speed, for about a second more of compiling). The
    envs pass 0: a single env's step is a few microseconds of a ~100 us Python step.

    Returns ``(mode, n_ev)``. A real (not inlined) call: its array arguments are bound
    once per call, so the loop does no reference counting; the small kernels it uses are
    inlined into it and written so that none is left (see the note above
    :class:`FieldConstants`).
    """
    # the groups' arrays bound once, as the loop below reads them
    ev_t, ev_from, ev_to, ev_state = switches
    rec_t, rec_state, rec_mode, rec_stuck = record
    out = work[0]
    ks = work[1:5]
    tmp = work[5]
    c = field_constants(p, ctrl, n)
    d = 2 * n + 2  # state_dim (a constant in the n = 4 copy)
    stuck_since_record = 0.0
    stuck_time = acc[0]  # accumulated in a register, same sums in the same order
    n_rec = 0
    until_record = record_every  # countdown instead of a modulo per step
    # guards at the start of the step; after a step without a switch they are the guards
    # at its end (z is a copy of out), so each step evaluates them once. ``fresh`` asks
    # for them again (after a switch): one inlined call site instead of three, and one
    # for RK4 below (each inlined copy is compiled code to pay for at the first call)
    fresh = True
    n_g, g0_old, g1_old = 0, 0.0, 0.0
    # the laws _free_steps_chain4 takes: the paper's, memoryless, the WOB an input, no current limit
    free_law = c.paper and not c.mem and c.delta == 1.0 and not c.wresp and not c.climit
    step = 0
    while step < n_steps:
        # the four-disk chain takes the steps without a switch in registers (with their
        # records); the step in which a guard crosses is taken the general way below. So is
        # the step after a switch (``fresh``), which evaluates the guards anew (the paper's
        # law has one: g1 stays 0)
        k = n_steps - step
        done = 0
        if not fresh and free_law:
            done, stuck_time, stuck_since_record, g0_old, until_record, n_rec = _free_steps_n(
                z, mode, t, h, step, k, p, c, g0_old, stuck_time, stuck_since_record,
                record_every, until_record, n_rec, rec_t, rec_state, rec_mode, rec_stuck, n, free_steps,
            )  # fmt: skip
        step += done
        if done < k:  # one step the general way: it has a switch, or follows one
            remaining = h
            n_switch = 0
            t_step = t + step * h
            while True:
                if fresh:
                    n_g, g0_old, g1_old = _guard_values(z, mode, c)
                    fresh = False
                # One RK4 call site serves the whole step (each inlined copy of the field is
                # compiled code a first call pays for): the whole remaining step first; when a
                # guard crosses, the trial steps of the Illinois method that locate the switch
                # on the RK4 solution (phase 1, once per crossing guard); then the step to the
                # earliest switch, or (chattering cut-off) the whole step in the current mode
                # (phase 2). The guard is evaluated on the RK4 step itself, so the switch lies
                # on the numerical solution and restarting from it keeps the method's order.
                theta_try = remaining
                phase = 0
                best = np.int64(-1)  # not a literal: ``transition`` is compiled for int64 once
                best_theta = remaining
                chatter = False
                g0_new, g1_new = 0.0, 0.0
                # the Illinois bracket [a, b] of the guard ``which``, its values ga >= 0 > gb
                which, both, g1_lo, g1_hi = 0, False, 0.0, 0.0
                a, b, ga, gb, side, theta, previous, tries = 0.0, remaining, 0.0, 0.0, 0, remaining, 0.0, 0
                while True:
                    _rk4(z, mode, theta_try, p, c, out, ks, tmp)
                    if phase == 2:
                        break
                    _, g0_new, g1_new = _guard_values(out, mode, c)
                    if phase == 0:
                        cross0 = g0_old >= 0.0 and g0_new < 0.0
                        cross1 = n_g == 2 and g1_old >= 0.0 and g1_new < 0.0
                        if not (cross0 or cross1):
                            break
                        # guard 0 first; guard 1 (if it crosses too) from its own bracket after
                        both = cross0 and cross1
                        which = 0 if cross0 else 1
                        ga = g0_old if cross0 else g1_old
                        gb = g0_new if cross0 else g1_new
                        g1_lo, g1_hi = g1_old, g1_new
                        phase = 1
                    else:
                        gt = g0_new if which == 0 else g1_new
                        tries += 1
                        done = gt == 0.0 or abs(theta - previous) <= 1e-13 * remaining
                        if not done:
                            if gt > 0.0:
                                a = theta
                                ga = gt
                                if side == 1:
                                    gb *= 0.5
                                side = 1
                            else:
                                b = theta
                                gb = gt
                                if side == -1:
                                    ga *= 0.5
                                side = -1
                            done = b - a <= 1e-14 * remaining
                        # converged to within 1e-13 of the step (or 100 tries): the state is
                        # projected onto the switching surface below, so which side of the
                        # root the trial lands on does not matter
                        if done or tries == 100:
                            if best < 0 or theta < best_theta:
                                best = which
                                best_theta = theta
                            if which == 0 and both:
                                which, ga, gb = 1, g1_lo, g1_hi
                            else:
                                chatter = n_switch >= MAX_EVENTS_PER_STEP
                                theta_try = remaining if chatter else best_theta
                                phase = 2
                                continue
                            a, b, side, theta, tries = 0.0, remaining, 0, remaining, 0
                    # the next trial: the secant through the bracket, or its midpoint
                    previous = theta
                    theta = (a * gb - b * ga) / (gb - ga)
                    if not (a < theta < b):
                        theta = 0.5 * (a + b)
                    theta_try = theta
                if best < 0 or chatter:
                    for i in range(d):
                        z[i] = out[i]
                    if best < 0:
                        g0_old = g0_new
                        g1_old = g1_new
                    else:
                        fresh = True
                    if mode == STICK:
                        stuck_time += remaining
                        stuck_since_record += remaining
                    break
                for i in range(d):
                    z[i] = out[i]
                if mode == STICK:
                    stuck_time += best_theta
                    stuck_since_record += best_theta
                new_mode = transition(z, mode, best, p, ctrl)
                t_step += best_theta
                remaining -= best_theta
                if new_mode != mode:
                    if new_mode == STICK:
                        acc[1] += 1.0
                    acc[2] += 1.0
                    if n_ev < ev_t.shape[0]:
                        ev_t[n_ev] = t_step
                        ev_from[n_ev] = mode
                        ev_to[n_ev] = new_mode
                        for i in range(d):
                            ev_state[n_ev, i] = z[i]
                    n_ev += 1
                mode = new_mode
                n_switch += 1
                fresh = True  # the state was projected and the mode changed
                if remaining <= 1e-15 * h:
                    break
            if record_every > 0:
                until_record -= 1
                if until_record == 0:
                    until_record = record_every
                    n_rec += 1
                    rec_t[n_rec] = t + (step + 1) * h
                    for i in range(d):
                        rec_state[n_rec, i] = z[i]
                    rec_mode[n_rec] = mode
                    rec_stuck[n_rec] = stuck_since_record
                    stuck_since_record = 0.0
            step += 1
    acc[0] = stuck_time
    return mode, n_ev
