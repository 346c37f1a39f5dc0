"""Episode metrics for stick-slip control, computed from per-step traces.

All functions take plain arrays sampled at the control period ``dt`` so they can be
checked on synthetic signals with known answers.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from drill_env.envs.config import SUCCESS_SPEED_TOL, SUCCESS_WOB_TOL

__all__ = ["EpisodeTrace", "TailJudge", "ssi_windows", "tail_success", "episode_metrics"]


@dataclass
class EpisodeTrace:
    """Per-step records of one episode (control period ``dt`` seconds)."""

    dt: float
    stick_fraction: np.ndarray  # fraction of each step stuck
    bit_speed: np.ndarray  # mean bit speed over each step (rad/s)
    top_speed: np.ndarray  # table speed at the end of each step (rad/s)
    wob: np.ndarray  # WOB at the bit (N)
    wob_target: float  # N
    bit_speed_target: float  # rotation speed at the target WOB (rad/s)
    rop_proxy: np.ndarray  # per step
    power: np.ndarray  # drive electrical power (W)
    reward: np.ndarray


def ssi_windows(bit_speed: np.ndarray, dt: float, window_s: float = 20.0) -> np.ndarray:
    """Stick-slip index ``(max - min) / (2 mean)`` over consecutive windows of ``window_s``.

    A window whose mean speed is not positive (the bit stuck throughout) has no index, and
    gets NaN: the ratio is undefined there, and counting it as infinitely severe would make
    one stuck window decide every mean.
    """
    n = int(round(window_s / dt))
    if n < 1:
        raise ValueError(f"window_s = {window_s} s is shorter than one step ({dt} s)")
    out = []
    for k in range(len(bit_speed) // n):
        w = bit_speed[k * n : (k + 1) * n]
        mean = w.mean()
        out.append((w.max() - w.min()) / (2 * mean) if mean > 0 else np.nan)
    return np.array(out)


def tail_success(stick: np.ndarray, wob: np.ndarray, wob_target: float, speed: np.ndarray, speed_target: float) -> bool:
    """The success rule on an episode's last steps: no stick, mean WOB within 2 % and mean speed within 5 %."""
    return bool(
        stick.max() == 0.0
        and abs(wob.mean() - wob_target) <= SUCCESS_WOB_TOL * wob_target
        and abs(speed.mean() - speed_target) <= SUCCESS_SPEED_TOL * speed_target
    )


class TailJudge:
    """:func:`tail_success` of each episode a vector env ends, from its per-step ``info``.

    Keeps each env's last ``tail_steps`` steps (stick fraction, WOB and its target, mean bit
    speed and its target, as the lumped and rig envs report them); :meth:`step` takes one
    vector step's infos and dones and returns ``(env index, success)`` for every episode that
    ended in it, judged on its own last steps as the evaluation judges it.
    """

    KEYS = ("stick_fraction", "wob", "wob_target", "mean_bit_speed", "bit_speed_target")
    """The info entries the rule reads."""

    def __init__(self, n_envs: int, tail_steps: int) -> None:
        from collections import deque

        if tail_steps < 1:
            raise ValueError(f"tail_steps = {tail_steps} must be >= 1")
        self._tails = [deque(maxlen=tail_steps) for _ in range(n_envs)]

    def step(self, infos: list[dict], dones: np.ndarray) -> list[tuple[int, bool]]:
        """Record one vector step; the ended episodes' ``(env index, success)``."""
        ended = []
        for i, info in enumerate(infos):
            self._tails[i].append(tuple(info[k] for k in self.KEYS))
            if dones[i]:
                tail = np.array(self._tails[i])
                ended.append((i, tail_success(tail[:, 0], tail[:, 1], tail[0, 2], tail[:, 3], tail[0, 4])))
                self._tails[i].clear()
        return ended


def episode_metrics(trace: EpisodeTrace, tail_s: float = 30.0) -> dict[str, float | bool]:
    """Stick time, SSI, success, WOB tracking, ROP proxy and energy of one episode.

    Success (in the last ``tail_s``): no sticking, mean WOB within 2 % of the target and
    mean bit speed within 5 % of the constant-rotation speed at the target WOB.
    """
    dt = trace.dt
    n_tail = int(round(tail_s / dt))
    tail = slice(len(trace.stick_fraction) - n_tail, None)
    ssi = ssi_windows(trace.bit_speed, dt)
    wob_tail = float(trace.wob[tail].mean())
    speed_tail = float(trace.bit_speed[tail].mean())
    success = tail_success(
        trace.stick_fraction[tail], trace.wob[tail], trace.wob_target, trace.bit_speed[tail], trace.bit_speed_target
    )
    turning = ssi[np.isfinite(ssi)]
    return {
        "success": success,
        "stick_time_fraction": float(trace.stick_fraction.mean()),
        # over the windows in which the bit turned; None when it never did (JSON null, "stuck" in tables)
        "ssi_mean": float(turning.mean()) if len(turning) else None,
        "ssi_last": float(ssi[-1]) if len(ssi) and np.isfinite(ssi[-1]) else None,
        "ssi_stuck_windows": float(np.mean(~np.isfinite(ssi))) if len(ssi) else 0.0,
        # off bottom (no WOB target) there is no WOB to track
        "wob_tracking_error": float(np.mean(np.abs(trace.wob - trace.wob_target)) / trace.wob_target)
        if trace.wob_target > 0
        else 0.0,
        "rop_proxy": float(trace.rop_proxy.mean()),
        "energy_MJ": float(np.sum(trace.power) * dt / 1e6),
        "return": float(trace.reward.sum()),
        "tail_wob": wob_tail,
        "tail_bit_speed": speed_tail,
        # the success rule's two means against their targets, signed: which one an episode missed, and which way
        "tail_wob_error": wob_tail / trace.wob_target - 1.0 if trace.wob_target > 0 else 0.0,
        "tail_speed_error": speed_tail / trace.bit_speed_target - 1.0,
    }
