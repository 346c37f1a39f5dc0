"""Batch drivers: many strings advanced in parallel, recorded or sampled while they run.

Each driver stands twice, on purpose: ``advance_batch`` and ``advance_batch4``,
``advance_batch_sampled`` and ``advance_batch_sampled4``, ``advance_batch_serial`` and
``advance_batch_serial4``, ``simulate_recorded`` and ``simulate_recorded4``. The twins share
one body (``advance_string``, ``_sample_string``, ``_simulate_recorded``) and differ only in
passing the chain length as the literal 4 instead of ``int(p[P_N])``: numba then compiles the
four-disk chain's loops unrolled, with its state in registers (the paper's string: docs/benchmarks.md,
"One string in registers"), while the general twin serves every other chain. A copy-finder lists them
as duplicates; they are a compile-time specialisation, and ``dynamics.model`` picks the twin
for a chain (``batch_kernel``, ``sampled_batch_kernel``).
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from drill_env.dynamics.kernels.constants import _FAST, P_N
from drill_env.dynamics.kernels.field import consistent_mode
from drill_env.dynamics.kernels.hybrid import StepRecord, SwitchLog, advance


@njit(cache=True, error_model="numpy", fastmath=_FAST)
def _simulate_recorded(
    z0: np.ndarray,
    mode0: int,
    p: np.ndarray,
    ctrl: np.ndarray,
    h: float,
    n_steps: int,
    record_every: int,
    max_events: int,
    n_disks: int,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, int, np.ndarray]:
    """Integrate ``n_steps`` steps of ``h`` and record every ``record_every``-th state.

    ``n_disks == int(p[P_N])``: a literal from :func:`simulate_recorded4` (the unrolled
    four-disk loop), a runtime value from :func:`simulate_recorded`.

    Returns ``(t, states, modes, stuck_time_per_record, ev_t, ev_from, ev_to, n_events,
    ev_states)``; ``n_events`` may exceed ``max_events`` (then only the first are kept).
    """
    d = z0.shape[0]
    n_rec = n_steps // record_every + 1
    ts = np.empty(n_rec)
    states = np.empty((n_rec, d))
    modes = np.empty(n_rec, dtype=np.int8)
    stuck = np.zeros(n_rec)
    ev_t = np.empty(max_events)
    ev_from = np.empty(max_events, dtype=np.int8)
    ev_to = np.empty(max_events, dtype=np.int8)
    ev_state = np.empty((max_events, d))
    work = np.empty((9, d))
    acc = np.zeros(3)
    z = z0.copy()
    mode = consistent_mode(z, mode0, p, ctrl)
    ts[0] = 0.0
    for i in range(d):  # element loops: an array-to-slice assignment compiles numba's
        states[0, i] = z[i]  # shape-mismatch message formatting (~4 s of a cold start)
    modes[0] = mode
    mode, n_ev = advance(
        z,
        mode,
        0.0,
        h,
        n_steps,
        p,
        ctrl,
        n_disks,
        work,
        acc,
        SwitchLog(ev_t, ev_from, ev_to, ev_state),
        np.int64(0),
        record_every,
        StepRecord(ts, states, modes, stuck),
        1,
    )
    return ts, states, modes, stuck, ev_t, ev_from, ev_to, n_ev, ev_state


_Recorded = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, int, np.ndarray]


@njit(cache=True, error_model="numpy", fastmath=_FAST)
def simulate_recorded(
    z0: np.ndarray,
    mode0: int,
    p: np.ndarray,
    ctrl: np.ndarray,
    h: float,
    n_steps: int,
    record_every: int,
    max_events: int,
) -> _Recorded:
    """:func:`_simulate_recorded` for any chain length (read from ``p``)."""
    return _simulate_recorded(z0, mode0, p, ctrl, h, n_steps, record_every, max_events, int(p[P_N]))


@njit(cache=True, error_model="numpy", fastmath=_FAST)
def simulate_recorded4(
    z0: np.ndarray,
    mode0: int,
    p: np.ndarray,
    ctrl: np.ndarray,
    h: float,
    n_steps: int,
    record_every: int,
    max_events: int,
) -> _Recorded:
    """:func:`simulate_recorded` for the paper's four-disk string (``n_pipe = 1``).

    The literal 4 compiles a copy of the step loop with every index constant and the
    loops over the disks unrolled (~2x per step). Callers choose the variant in Python
    (:func:`drill_env.dynamics.model.simulate`), so only the one in use is compiled.
    """
    return _simulate_recorded(z0, mode0, p, ctrl, h, n_steps, record_every, max_events, 4)


@njit(cache=True, error_model="numpy", fastmath=_FAST, inline="always")
def advance_string(
    b: int,
    states: np.ndarray,
    modes: np.ndarray,
    params: np.ndarray,
    ctrls: np.ndarray,
    h: float,
    n_steps: int,
    stats: np.ndarray,
    n_disks: int,
    free_steps: int,
) -> None:
    """Advance string ``b`` of a batch (the body shared by the batch kernels and the envs).

    ``free_steps`` as in :func:`advance` (the envs pass 0).
    """
    d = states.shape[1]
    z = states[b]
    p = params[b]
    ctrl = ctrls[b]
    work = np.empty((9, d))
    acc = np.zeros(3)
    no_t = np.empty(0)
    no_i = np.empty(0, dtype=np.int8)
    no_s = np.empty((0, d))
    mode = consistent_mode(z, int(modes[b]), p, ctrl)
    # runtime zeros, not literals: a literal would compile another copy of the step loop
    zero = np.int64(0)
    mode, _ = advance(
        z,
        mode,
        0.0,
        h,
        n_steps,
        p,
        ctrl,
        n_disks,
        work,
        acc,
        SwitchLog(no_t, no_i, no_i, no_s),
        zero,
        zero,
        StepRecord(no_t, no_s, no_i, no_t),
        free_steps,
    )
    modes[b] = mode
    stats[b, 0] = acc[0]
    stats[b, 1] = acc[1]
    stats[b, 2] = acc[2]


@njit(cache=True, parallel=True, error_model="numpy", fastmath=_FAST)
def advance_batch(
    states: np.ndarray,
    modes: np.ndarray,
    params: np.ndarray,
    ctrls: np.ndarray,
    h: float,
    n_steps: int,
    stats: np.ndarray,
) -> None:
    """Advance many independent strings by ``n_steps`` steps of ``h``, in parallel.

    ``states (B, dim)`` and ``modes (B,)`` are updated in place; each string has its own
    packed parameters ``params (B, n_p)`` and constant controls ``ctrls (B, 2)``, and all
    have the same chain length. ``stats (B, 3)`` is overwritten with the stuck time (s),
    stick entries and switches of the call. Mode is re-checked first, so a stuck bit
    breaks away at once if a new WOB lowers its static torque below the reaction torque.
    """
    n_disks = int(params[0, P_N])
    for b in prange(states.shape[0]):
        # prange indices are unsigned: cast, so every batch kernel shares advance_string
        advance_string(np.int64(b), states, modes, params, ctrls, h, n_steps, stats, n_disks, 1)


@njit(cache=True, parallel=True, error_model="numpy", fastmath=_FAST)
def advance_batch4(
    states: np.ndarray,
    modes: np.ndarray,
    params: np.ndarray,
    ctrls: np.ndarray,
    h: float,
    n_steps: int,
    stats: np.ndarray,
) -> None:
    """:func:`advance_batch` for four-disk strings (the unrolled loop, see :func:`simulate_recorded4`)."""
    for b in prange(states.shape[0]):
        advance_string(np.int64(b), states, modes, params, ctrls, h, n_steps, stats, 4, 1)


@njit(cache=True, error_model="numpy", fastmath=_FAST, inline="always")
def _sample_string(
    b: int,
    states: np.ndarray,
    modes: np.ndarray,
    params: np.ndarray,
    ctrls: np.ndarray,
    h: float,
    per: int,
    stats: np.ndarray,
    cols: np.ndarray,
    samples: np.ndarray,
    wob_series: np.ndarray,
    n_disks: int,
) -> None:
    for k in range(samples.shape[1]):
        for j in range(cols.shape[0]):
            samples[b, k, j] = states[b, cols[j]]
        # the WOB of sample k, held over its steps (no branch: see the note on reference counts)
        ctrls[b, 1] = wob_series[b, k]
        advance_string(b, states, modes, params, ctrls, h, per, stats, n_disks, 1)


@njit(cache=True, parallel=True, error_model="numpy", fastmath=_FAST)
def advance_batch_sampled(
    states: np.ndarray,
    modes: np.ndarray,
    params: np.ndarray,
    ctrls: np.ndarray,
    h: float,
    per: int,
    stats: np.ndarray,
    cols: np.ndarray,
    samples: np.ndarray,
    wob_series: np.ndarray,
) -> None:
    """``samples.shape[1]`` calls of :func:`advance_batch` of ``per`` steps, in one call.

    Before each, the state columns ``cols`` go to ``samples[b, k]`` (shape ``(B, n,
    len(cols))``). ``wob_series`` of shape ``(B, n)`` sets ``ctrls[b, 1]``, the WOB, to
    ``wob_series[b, k]`` before call ``k`` (a measured WOB replayed into a free run; the
    mode is re-checked at each call, so a stuck bit answers a WOB change at once); a
    constant WOB is a constant row. Each string takes exactly the calls a Python loop over
    :func:`advance_batch` would make, so the numbers are the same, without a launch per
    sample (that loop was most of a closed-loop calibration's time).
    """
    n_disks = int(params[0, P_N])
    for b in prange(states.shape[0]):
        _sample_string(np.int64(b), states, modes, params, ctrls, h, per, stats, cols, samples, wob_series, n_disks)


@njit(cache=True, parallel=True, error_model="numpy", fastmath=_FAST)
def advance_batch_sampled4(
    states: np.ndarray,
    modes: np.ndarray,
    params: np.ndarray,
    ctrls: np.ndarray,
    h: float,
    per: int,
    stats: np.ndarray,
    cols: np.ndarray,
    samples: np.ndarray,
    wob_series: np.ndarray,
) -> None:
    """:func:`advance_batch_sampled` for four-disk strings (the unrolled loop)."""
    for b in prange(states.shape[0]):
        _sample_string(np.int64(b), states, modes, params, ctrls, h, per, stats, cols, samples, wob_series, 4)


@njit(cache=True, error_model="numpy", fastmath=_FAST)
def advance_batch_serial(
    states: np.ndarray,
    modes: np.ndarray,
    params: np.ndarray,
    ctrls: np.ndarray,
    h: float,
    n_steps: int,
    stats: np.ndarray,
) -> None:
    """:func:`advance_batch` on one thread.

    For small batches (a single env): a parallel launch waits on the thread pool, which
    costs milliseconds on a loaded machine, more than the work itself.
    """
    n_disks = int(params[0, P_N])
    for b in range(states.shape[0]):
        advance_string(b, states, modes, params, ctrls, h, n_steps, stats, n_disks, 1)


@njit(cache=True, error_model="numpy", fastmath=_FAST)
def advance_batch_serial4(
    states: np.ndarray,
    modes: np.ndarray,
    params: np.ndarray,
    ctrls: np.ndarray,
    h: float,
    n_steps: int,
    stats: np.ndarray,
) -> None:
    """:func:`advance_batch_serial` for four-disk strings (the unrolled loop)."""
    for b in range(states.shape[0]):
        advance_string(b, states, modes, params, ctrls, h, n_steps, stats, 4, 1)
