"""The whole control step of a batch of envs in one compiled call.

Actuator (action shaping, WOB lag and rate limit), the integrator's substeps, reward
terms, encoder counts, readings with noise, the delay ring and the clipped float32
observation, in the caller's preallocated arrays. The env config is packed once into
:data:`CFG` slots (like the model parameters); the noise comes in as blocks of standard
normals drawn beforehand from each env's own generator (``noise_draws (n, block, 2)``,
the next unused step of each row at ``noise_next``), in the order the Python step drew
them, so the random streams are unchanged.

No fast-math here: the arithmetic follows the NumPy step it replaced operation by
operation. Two library functions differ from NumPy's in the last bit for a few per cent
of arguments (NumPy's SIMD ``exp`` and ``power``; here the C library's), so a rollout
matches the former NumPy step to about one ulp per step, not bit for bit.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from drill_env.dynamics import kernels as K
from drill_env.dynamics.sensors import count_rate, edge_count
from drill_env.envs.reward import REWARD_KEYS, reward_terms

BUFFERS = (
    "actions",
    "noise_draws",
    "noise_next",
    "cfg",
    "states",
    "modes",
    "packed",
    "ctrls",
    "stats",
    "wob",
    "target_wob",
    "target_speed",
    "nominal",
    "prev_action",
    "steps",
    "clipped_count",
    "counts",
    "history",
    "obs_codes",
    "obs_low",
    "obs_high",
    "rewards",
    "info",
    "obs",
)
"""The batch arrays the kernels take, in order, as one tuple (``bufs``)."""
_PACKED = BUFFERS.index("packed")  # the packed model parameters (their chain length)

__all__ = [
    "pack_env_config",
    "env_step",
    "env_step4",
    "env_step_parallel",
    "env_step_parallel4",
    "INFO_KEYS",
    "OBS_CODES",
]

# packed config slots
(
    C_DT,
    C_DECAY,
    C_RATE,
    C_EXPONENT,
    C_DRIVE_SPAN,
    C_WOB_SPAN,
    C_WOB_MAX,
    C_STICK,
    C_WOB_TRACK,
    C_SPEED_TRACK,
    C_ROP,
    C_EFFORT,
    C_ON_TARGET,
    C_TOL_WOB,
    C_TOL_SPEED,
    C_COUNT_SCALE,
    C_SPEED_RES,
    C_CURRENT_NOISE,
    C_WOB_NOISE,
    C_H,
    C_SUBSTEPS,
    N_CFG,
) = range(22)

INFO_KEYS = (
    *REWARD_KEYS,
    "stick_fraction",
    "mean_bit_speed",
    "wob",
    "wob_target",
    "bit_speed_target",
    "rop_proxy",
    "drive_command",
    "action_clipped",
    "clipped_actions",
    "stuck",
)
"""The per-step info entries, in the order of the kernels' ``info`` columns."""
# the kernels write each entry at its name's column (numba reads these as constants)
I_REWARD_STICK = INFO_KEYS.index("reward_stick")
I_REWARD_WOB_TRACKING = INFO_KEYS.index("reward_wob_tracking")
I_REWARD_BIT_SPEED_TRACKING = INFO_KEYS.index("reward_bit_speed_tracking")
I_REWARD_ROP = INFO_KEYS.index("reward_rop")
I_REWARD_EFFORT = INFO_KEYS.index("reward_effort")
I_REWARD_ON_TARGET = INFO_KEYS.index("reward_on_target")
I_STICK_FRACTION = INFO_KEYS.index("stick_fraction")
I_MEAN_BIT_SPEED = INFO_KEYS.index("mean_bit_speed")
I_WOB = INFO_KEYS.index("wob")
I_WOB_TARGET = INFO_KEYS.index("wob_target")
I_BIT_SPEED_TARGET = INFO_KEYS.index("bit_speed_target")
I_ROP_PROXY = INFO_KEYS.index("rop_proxy")
I_DRIVE_COMMAND = INFO_KEYS.index("drive_command")
I_ACTION_CLIPPED = INFO_KEYS.index("action_clipped")
I_CLIPPED_ACTIONS = INFO_KEYS.index("clipped_actions")
I_STUCK = INFO_KEYS.index("stuck")
# observation entry -> source: 0-3 the delayed readings (top speed, bottom speed,
# current, WOB), 4 target WOB, 5 target speed, 6-7 the previous action, 8 the delayed
# reading of the twist between the encoders (history slot 4)
OBS_CODES = {
    "top_speed": 0,
    "bottom_speed": 1,
    "motor_current": 2,
    "wob_measured": 3,
    "wob_target": 4,
    "bit_speed_target": 5,
    "prev_drive": 6,
    "prev_wob": 7,
    "shaft_twist": 8,
    "bit_speed_estimate": 9,  # 9 and up: written outside the kernel (drill_env.envs.observer)
    "twist_estimate": 10,
    "speed_error_integral": 11,  # written outside the kernel too (DrillBatch._integrate_errors)
    "wob_error_integral": 12,
}


def pack_env_config(cfg, model) -> np.ndarray:  # noqa: ANN001 - EnvConfig, ModelParams
    """The env config's numbers in :data:`CFG` slots (evaluated as the NumPy step did)."""
    from drill_env.envs.config import SUCCESS_SPEED_TOL, SUCCESS_WOB_TOL

    dt = cfg.control_period
    w = cfg.reward
    c = np.zeros(N_CFG)
    c[C_DT] = dt
    c[C_DECAY] = math.exp(-dt / cfg.wob_lag)
    c[C_RATE] = cfg.wob_rate_limit * dt
    c[C_EXPONENT] = cfg.action_exponent
    c[C_DRIVE_SPAN] = cfg.drive_span
    c[C_WOB_SPAN] = cfg.wob_span
    c[C_WOB_MAX] = cfg.wob_max
    c[C_STICK] = -w.stick
    c[C_WOB_TRACK] = -w.wob_tracking
    c[C_SPEED_TRACK] = -w.bit_speed_tracking
    c[C_ROP] = w.rop
    c[C_EFFORT] = -w.effort
    c[C_ON_TARGET] = w.on_target
    c[C_TOL_WOB] = SUCCESS_WOB_TOL
    c[C_TOL_SPEED] = SUCCESS_SPEED_TOL
    c[C_COUNT_SCALE] = model.encoder_cpr / (2 * np.pi)
    c[C_SPEED_RES] = 2 * np.pi / (model.encoder_cpr * dt)
    c[C_CURRENT_NOISE] = model.current_noise_std
    c[C_WOB_NOISE] = cfg.wob_noise_std
    c[C_H] = cfg.time_step
    c[C_SUBSTEPS] = cfg.substeps
    return c


@njit(cache=True, error_model="numpy")
def bit_angle(z: np.ndarray, ta: int, n: int) -> float:
    """Table angle plus the twists, summed left to right as NumPy sums a short row."""
    s = z[1]
    for i in range(2, n):
        s += z[2 * i - 1]
    return z[ta] + s


@njit(cache=True, error_model="numpy", inline="always")
def _step_row(i: int, bufs: tuple, n_disks: int) -> None:
    """Advance row ``i`` by one control period (see the module docstring)."""
    (
        actions,
        noise_draws,
        noise_next,
        cfg,
        states,
        modes,
        packed,
        ctrls,
        stats,
        wob,
        target_wob,
        target_speed,
        nominal,
        prev_action,
        steps,
        clipped_count,
        counts,
        history,
        obs_codes,
        obs_low,
        obs_high,
        rewards,
        info,
        obs,
    ) = bufs
    dt = cfg[C_DT]
    p_exp = cfg[C_EXPONENT]
    ta = 2 * n_disks  # table angle slot of the kernel state
    ic = 2 * n_disks - 1  # armature current slot
    depth = history.shape[1]
    h = cfg[C_H]
    n_sub = int(cfg[C_SUBSTEPS])
    # actuator
    a0 = actions[i, 0]
    a1 = actions[i, 1]
    clipped = a0 < -1.0 or a0 > 1.0 or a1 < -1.0 or a1 > 1.0
    if clipped:
        clipped_count[i] += 1
    a0 = min(max(a0, -1.0), 1.0)
    a1 = min(max(a1, -1.0), 1.0)
    u0 = np.sign(a0) * abs(a0) ** p_exp
    u1 = np.sign(a1) * abs(a1) ** p_exp
    command = nominal[i] * (1.0 + cfg[C_DRIVE_SPAN] * u0)
    wob_cmd = min(max(target_wob[i] + cfg[C_WOB_SPAN] * u1, 0.0), cfg[C_WOB_MAX])
    lagged = wob_cmd + (wob[i] - wob_cmd) * cfg[C_DECAY]
    step = min(max(lagged - wob[i], -cfg[C_RATE]), cfg[C_RATE])
    w_now = wob[i] + step
    wob[i] = w_now
    ctrls[i, 0] = command
    ctrls[i, 1] = w_now
    # the integrator's substeps (four-disk strings: the unrolled loop)
    before = bit_angle(states[i], ta, n_disks)
    # 0: no register runs of steps (see kernels.advance): a first env step compiles less
    K.advance_string(i, states, modes, packed, ctrls, h, n_sub, stats, n_disks, 0)
    after = bit_angle(states[i], ta, n_disks)
    # reward terms
    mean_bit_speed = (after - before) / dt
    stick_fraction = stats[i, 0] / dt
    tw = target_wob[i]
    ts = target_speed[i]
    d0 = a0 - prev_action[i, 0]
    d1 = a1 - prev_action[i, 1]
    r_stick, r_wob, r_speed, r_rop, r_effort, r_on, rop = reward_terms(
        cfg[C_STICK],
        cfg[C_WOB_TRACK],
        cfg[C_SPEED_TRACK],
        cfg[C_ROP],
        cfg[C_EFFORT],
        cfg[C_ON_TARGET],
        cfg[C_TOL_WOB],
        cfg[C_TOL_SPEED],
        stick_fraction,
        w_now,
        tw,
        mean_bit_speed,
        ts,
        d0 * d0 + d1 * d1,
    )
    rewards[i] = r_stick + r_wob + r_speed + r_rop + r_effort + r_on
    # encoders and sensors: counts over the control period, noise from the row's draws
    z = states[i]
    top = z[ta]
    bottom = bit_angle(z, ta, n_disks)
    c_top = edge_count(top, cfg[C_COUNT_SCALE])
    c_bot = edge_count(bottom, cfg[C_COUNT_SCALE])
    r_top = count_rate(c_top, counts[i, 0], cfg[C_SPEED_RES])
    r_bot = count_rate(c_bot, counts[i, 1], cfg[C_SPEED_RES])
    counts[i, 0] = c_top
    counts[i, 1] = c_bot
    k_noise = noise_next[i]
    noise_next[i] = k_noise + 1
    r_cur = z[ic] + cfg[C_CURRENT_NOISE] * noise_draws[i, k_noise, 0]
    # the load cell reads the WOB the bit bears: the setpoint, or as it answers the torque on bit
    r_wob_m = K.bit_wob(z, packed[i], w_now) + cfg[C_WOB_NOISE] * noise_draws[i, k_noise, 1]
    for j in range(depth - 1):
        for q in range(5):
            history[i, j, q] = history[i, j + 1, q]
    history[i, depth - 1, 0] = r_top
    history[i, depth - 1, 1] = r_bot
    history[i, depth - 1, 2] = r_cur
    history[i, depth - 1, 3] = r_wob_m
    # the two encoders' angles differ by the string's twist: what a rig with both reads for free
    history[i, depth - 1, 4] = (c_top - c_bot) / cfg[C_COUNT_SCALE]
    prev_action[i, 0] = a0
    prev_action[i, 1] = a1
    steps[i] += 1
    # info row, in INFO_KEYS order
    info[i, I_REWARD_STICK] = r_stick
    info[i, I_REWARD_WOB_TRACKING] = r_wob
    info[i, I_REWARD_BIT_SPEED_TRACKING] = r_speed
    info[i, I_REWARD_ROP] = r_rop
    info[i, I_REWARD_EFFORT] = r_effort
    info[i, I_REWARD_ON_TARGET] = r_on
    info[i, I_STICK_FRACTION] = stick_fraction
    info[i, I_MEAN_BIT_SPEED] = mean_bit_speed
    info[i, I_WOB] = w_now
    info[i, I_WOB_TARGET] = tw
    info[i, I_BIT_SPEED_TARGET] = ts
    info[i, I_ROP_PROXY] = rop
    info[i, I_DRIVE_COMMAND] = command
    info[i, I_ACTION_CLIPPED] = 1.0 if clipped else 0.0
    info[i, I_CLIPPED_ACTIONS] = clipped_count[i]
    info[i, I_STUCK] = 1.0 if modes[i] == K.STICK else 0.0
    observe(i, history, target_wob, target_speed, prev_action, obs_codes, obs_low, obs_high, obs)


@njit(cache=True, error_model="numpy")
def _finite(rows: np.ndarray, actions: np.ndarray) -> bool:
    for k in range(rows.shape[0]):
        i = rows[k]
        if not (np.isfinite(actions[i, 0]) and np.isfinite(actions[i, 1])):
            return False
    return True


@njit(cache=True, error_model="numpy", inline="always")
def _step_rows(rows: np.ndarray, bufs: tuple, n_disks: int) -> bool:
    """Advance ``rows`` of the batch by one control period, one after the other.

    Each row takes its step's two standard normals (current, WOB sensor) from
    ``noise_draws[i, noise_next[i]]`` and moves ``noise_next[i]`` on; the caller keeps an
    unused step in every row's block. ``rewards``, ``info (n, len(INFO_KEYS))`` and ``obs (n, obs_dim)`` are written for
    ``rows`` only. Returns ``False`` (and changes nothing) when an action is not finite.
    """
    if not _finite(rows, bufs[0]):
        return False  # checked before anything moves: the caller raises
    for k in range(rows.shape[0]):
        _step_row(rows[k], bufs, n_disks)
    return True


@njit(cache=True, parallel=True, error_model="numpy")
def _step_rows_parallel(rows: np.ndarray, bufs: tuple, n_disks: int) -> bool:
    """:func:`_step_rows` with the rows spread over the cores (large batches).

    Each row writes only its own slots, and its noise was drawn before the call, so the
    result does not depend on the thread count.
    """
    if not _finite(rows, bufs[0]):
        return False
    for k in prange(rows.shape[0]):
        i = np.int64(rows[k])
        _step_row(i, bufs, n_disks)
    return True


@njit(cache=True, error_model="numpy")
def observe(
    i: int,
    history: np.ndarray,
    target_wob: np.ndarray,
    target_speed: np.ndarray,
    prev_action: np.ndarray,
    obs_codes: np.ndarray,
    obs_low: np.ndarray,
    obs_high: np.ndarray,
    obs: np.ndarray,
) -> None:
    """Observation row ``i``: the oldest reading in the delay ring, targets, previous action."""
    for j in range(obs_codes.shape[0]):
        code = obs_codes[j]
        if code < 4:
            v = history[i, 0, code]
        elif code == 8:
            v = history[i, 0, 4]
        elif code == 4:
            v = target_wob[i]
        elif code == 5:
            v = target_speed[i]
        elif code < 8:
            v = prev_action[i, code - 6]
        else:
            continue  # the observer's estimates and the error integrals: written after the step
        x = np.float32(v)
        obs[i, j] = min(max(x, obs_low[j]), obs_high[j])


@njit(cache=True, error_model="numpy")
def env_step(rows: np.ndarray, bufs: tuple) -> bool:
    """:func:`_step_rows` for any chain length (read from the packed parameters)."""
    return _step_rows(rows, bufs, int(bufs[_PACKED][0, K.P_N]))


@njit(cache=True, error_model="numpy")
def env_step4(rows: np.ndarray, bufs: tuple) -> bool:
    """:func:`env_step` for four-disk strings (the simulator's unrolled step loop)."""
    return _step_rows(rows, bufs, 4)


@njit(cache=True, error_model="numpy")
def env_step_parallel(rows: np.ndarray, bufs: tuple) -> bool:
    """:func:`env_step` with the rows on all cores (batches of 16 or more)."""
    return _step_rows_parallel(rows, bufs, int(bufs[_PACKED][0, K.P_N]))


@njit(cache=True, error_model="numpy")
def env_step_parallel4(rows: np.ndarray, bufs: tuple) -> bool:
    """:func:`env_step_parallel` for four-disk strings."""
    return _step_rows_parallel(rows, bufs, 4)
