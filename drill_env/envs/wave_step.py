"""The wave env's control step around the solver, compiled.

Actions to drive commands before the solver; the ledger's differences, the reward, the
sensors' delay ring and the observation after it. A step of one well is about 0.15 ms of
solver and, written in NumPy, as much again of small array operations on one row; compiled,
the arithmetic around the solver costs a few microseconds. Each function does, operation by
operation, what :class:`drill_env.envs.drill_string_wave.WaveStringBatch` did in NumPy (no
fast-math), so the rollouts are unchanged bit for bit. The per-well random draws (sensor
noise), the drift schedule and the MWD's pulse queue stay in Python: they draw from each
well's own generator, in its order.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from drill_env.envs.reward import reward_batch

__all__ = ["wave_commands", "wave_outcome", "wave_readings", "wave_observe"]


@njit(cache=True, error_model="numpy")
def wave_commands(
    actions: np.ndarray,
    active: np.ndarray,
    clipped_count: np.ndarray,
    exponent: float,
    setpoint_mode: bool,
    target_speed: np.ndarray,
    ref_torque: np.ndarray,
    speed_span: float,
    torque_span: float,
    torque_max: float,
    drives: np.ndarray,
    command_column: int,
    on_bottom: bool,
    target_wob: np.ndarray,
    wob_span: float,
    wob_decay: float,
    wob_rate: float,
    wob: np.ndarray,
    bits: np.ndarray,
    wob_column: int,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The actions ``(n, dim)`` into drive commands and the lagged, rate-limited WOB, written in place.

    Actions beyond [-1, 1] are clipped and counted (``clipped_count`` of the active rows). The
    drive command is the setpoint ``w* (1 + speed_span u)`` or the torque ``T_ref (1 +
    torque_span u)`` clipped to ``[0, T_max]``, ``u = sign(a) |a|^exponent``, written into
    ``drives[:, command_column]`` for the active rows; on bottom the WOB follows its command
    through a first-order lag and a rate limit into ``wob`` and ``bits[:, wob_column]``.
    Returns the clipped actions, the commands and which rows were clipped.
    """
    n, dim = actions.shape
    a = np.empty((n, dim))
    clipped = np.zeros(n, dtype=np.bool_)
    command = np.empty(n)
    for i in range(n):
        for j in range(dim):
            x = actions[i, j]
            if abs(x) > 1.0:
                clipped[i] = True
            a[i, j] = min(max(x, -1.0), 1.0)
        if clipped[i] and active[i]:
            clipped_count[i] += 1.0
        u = np.sign(a[i, 0]) * np.abs(a[i, 0]) ** exponent
        if setpoint_mode:
            command[i] = target_speed[i] * (1.0 + speed_span * u)
        else:
            command[i] = min(max(ref_torque[i] * (1.0 + torque_span * u), 0.0), torque_max)
        if active[i]:
            drives[i, command_column] = command[i]
        if on_bottom:
            uw = np.sign(a[i, 1]) * np.abs(a[i, 1]) ** exponent
            wob_cmd = max(target_wob[i] + wob_span * uw, 0.0)
            lagged = wob_cmd + (wob[i] - wob_cmd) * wob_decay
            if active[i]:
                wob[i] = wob[i] + min(max(lagged - wob[i], -wob_rate), wob_rate)
            bits[i, wob_column] = wob[i]
    return a, command, clipped


@njit(cache=True, error_model="numpy")
def wave_outcome(
    tops: np.ndarray,
    ledger: np.ndarray,
    last: np.ndarray,
    active: np.ndarray,
    period: float,
    weights: np.ndarray,
    wob: np.ndarray,
    target_wob: np.ndarray,
    target_speed: np.ndarray,
    actions: np.ndarray,
    prev_action: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """What a control period did, from the top-drive ledger's running integrals.

    ``tops[:, ledger]`` (angles, the bit's stuck time, the torque's integral) less ``last``
    over ``period`` give the mean top and bit speeds, the stuck share and the mean surface
    torque; ``last`` takes the new values for the active rows. The reward and its terms are
    :func:`drill_env.envs.reward.reward_batch`'s, with the effort ``|a - a_prev|^2``.
    Returns ``(rewards, terms, top_speed, bit_speed, stick, torque)`` and the effort.
    """
    n = tops.shape[0]
    top_speed = np.empty(n)
    bit_speed = np.empty(n)
    stick = np.empty(n)
    torque = np.empty(n)
    effort = np.zeros(n)
    for i in range(n):
        span = np.empty(4)
        for k in range(4):
            now = tops[i, ledger[k]]
            span[k] = now - last[i, k]
            if active[i]:
                last[i, k] = now
        top_speed[i] = span[0] / period
        bit_speed[i] = span[1] / period
        stick[i] = min(max(span[2] / period, 0.0), 1.0)
        torque[i] = span[3] / period
        for j in range(actions.shape[1]):
            d = actions[i, j] - prev_action[i, j]
            effort[i] += d * d
    rewards, terms = reward_batch(weights, stick, wob, target_wob, bit_speed, target_speed, effort, active)
    return rewards, terms, top_speed, bit_speed, stick, torque, effort


@njit(cache=True, error_model="numpy")
def wave_readings(
    history: np.ndarray,
    active: np.ndarray,
    top_speed: np.ndarray,
    torque: np.ndarray,
    wob: np.ndarray,
    noise: np.ndarray,
) -> None:
    """The sensors' readings (with ``noise`` already drawn) pushed into the delay ring ``history (n, depth, 3)``."""
    n, depth, _ = history.shape
    for i in range(n):
        if not active[i]:
            continue
        for k in range(depth - 1):
            for c in range(3):
                history[i, k, c] = history[i, k + 1, c]
        history[i, depth - 1, 0] = top_speed[i] + noise[i, 0]
        history[i, depth - 1, 1] = torque[i] + noise[i, 1]
        history[i, depth - 1, 2] = wob[i] + noise[i, 2]


@njit(cache=True, error_model="numpy")
def wave_observe(
    history: np.ndarray,
    target_speed: np.ndarray,
    target_wob: np.ndarray,
    prev_action: np.ndarray,
    mwd: np.ndarray,
    table: np.ndarray,
    source: np.ndarray,
    low: np.ndarray,
    high: np.ndarray,
    obs_f64: np.ndarray,
    obs: np.ndarray,
) -> None:
    """Every observation from the oldest readings in the ring, the targets, the last action and the MWD's speed.

    ``table (n, 8)`` holds the sources in ``OBS_SOURCES`` order; observation ``k`` is column
    ``source[k]``, clipped to ``[low[k], high[k]]``, into ``obs_f64`` and its float32 copy ``obs``.
    """
    n = history.shape[0]
    for i in range(n):
        for c in range(3):
            table[i, c] = history[i, 0, c]
        table[i, 3] = target_speed[i]
        table[i, 4] = target_wob[i]
        for j in range(prev_action.shape[1]):
            table[i, 5 + j] = prev_action[i, j]
        table[i, 7] = mwd[i]
        for k in range(source.shape[0]):
            v = min(max(table[i, source[k]], np.float64(low[k])), np.float64(high[k]))
            obs_f64[i, k] = v
            obs[i, k] = np.float32(v)
