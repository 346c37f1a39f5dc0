"""A WOB that answers the bit, read off a record: the response's gain and the operator's setpoint.

The rig's load cell reads a WOB that rises with the torque on bit, cycle by cycle (see
:func:`~drill_env.calibration.metrics.wob_answer`). A model with ``wob_torque_gain``
bears ``W = W_set + gain T``, where ``W_set`` is the operator's setpoint and ``T`` the
shaft's torque on the bit. A record holds no setpoint, so ``calibrate``, ``validate`` and
``free-run`` all estimate it by one rule, :func:`wob_setpoint`: the record's WOB less the
response to its own torque, low-passed at :data:`SETPOINT_FILTER_HZ` (an operator turns
the handle over seconds; the response follows each 0.35 s cycle).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from drill_env.calibration.signals import STICK_FILTER_HZ, lowpass

__all__ = ["SETPOINT_FILTER_HZ", "slow_part", "wob_setpoint", "wob_torque_gain"]

SETPOINT_FILTER_HZ = 0.25
"""Low-pass (Hz) that separates the setpoint (slower) from the response (the stick-slip cycle, ~3 Hz)."""


SETPOINT_PAD_S = 4.0
"""Seconds of odd reflection at each end before the slow filter (its transient lasts about one period, 4 s)."""

STILL_WOB = 0.005
"""A WOB whose part at the cycle's pace has a spread below this share of its median does not answer the bit."""


def wob_setpoint(
    wob: np.ndarray, torque: np.ndarray, gain: float, fs: float, *, slow_input: bool = False
) -> np.ndarray:
    """The operator's WOB setpoint in a record, for a model whose WOB answers the torque with ``gain``.

    ``W_set = lowpass(W - gain T, SETPOINT_FILTER_HZ)``, never below 0. With ``gain = 0``
    the WOB is an input: the record's as it is, or with ``slow_input`` its slow part only
    (as an env or an operator sets it: the cycle's swings of the record's WOB are then left
    out, for a model that does not make them itself).
    """
    if gain == 0.0 and not slow_input:
        return np.asarray(wob, dtype=float)
    return np.maximum(slow_part(np.asarray(wob) - gain * np.asarray(torque), fs), 0.0)


def slow_part(x: np.ndarray, fs: float) -> np.ndarray:
    """``x`` low-passed at :data:`SETPOINT_FILTER_HZ`, its ends extended by odd reflection first.

    The slow filter rings for seconds: reflected about each end value for
    :data:`SETPOINT_PAD_S` (or the whole signal, if shorter), the record's first and last
    seconds keep their level instead of the filter's start-up transient.
    """
    x = np.asarray(x, dtype=float)
    pad = min(int(round(SETPOINT_PAD_S * fs)), len(x) - 1)
    if pad < 1:
        return x.copy()
    ext = np.concatenate([2.0 * x[0] - x[pad:0:-1], x, 2.0 * x[-1] - x[-2 : -pad - 2 : -1]])
    return lowpass(ext, fs, SETPOINT_FILTER_HZ)[pad : pad + len(x)]


def wob_torque_gain(wob: np.ndarray, torque: np.ndarray, fs: float) -> dict[str, Any] | None:
    """The gain of the WOB's fast part on the torque's (raw rates; 10 Hz low-passed here).

    Least squares of ``W - lowpass(W)`` on ``T - lowpass(T)`` (both at
    :data:`SETPOINT_FILTER_HZ`): the part of the WOB that follows the cycle, against the
    part of the torque that makes it. Returns the gain (N per N m) and the fit's ``r^2``;
    ``None`` when the torque does not move or the WOB does not follow the cycle (its fast
    part's spread below :data:`STILL_WOB` of its median).
    """
    w = lowpass(np.asarray(wob, dtype=float), fs, STICK_FILTER_HZ)
    t = lowpass(np.asarray(torque, dtype=float), fs, STICK_FILTER_HZ)
    wf = w - slow_part(w, fs)
    tf = t - slow_part(t, fs)
    denom = float(np.dot(tf, tf))
    if denom <= 1e-12 * len(tf) or np.std(wf) < STILL_WOB * abs(float(np.median(w))):
        return None
    gain = float(np.dot(tf, wf) / denom)
    resid = wf - gain * tf
    return {"gain_N_per_Nm": gain, "r2": float(1.0 - np.var(resid) / np.var(wf)) if np.var(wf) > 0 else 0.0}
