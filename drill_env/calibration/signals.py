"""Signals of a record or a run: the zero-phase low-pass, the stuck test, stick phases and their onsets.

Stuck, everywhere in this package: the bit speed, low-passed at :data:`STICK_FILTER_HZ`,
below :data:`STUCK_SPEED`. The records' reader counts a record's cycles with these, the
cleaning, metrics and fits measure with them.
"""

from __future__ import annotations

import numpy as np

from drill_env.calibration.filtering import sosfiltfilt_rows

__all__ = [
    "MIN_SLIP_S",
    "STICK_FILTER_HZ",
    "STUCK_SPEED",
    "lowpass",
    "onset_times",
    "stick_phases",
    "stuck_mask",
]

STUCK_SPEED = 0.5
"""Bit speed (rad/s) below which the 10 Hz low-passed bit counts as stuck."""
STICK_FILTER_HZ = 10.0
"""Cut-off (Hz) of the low-pass applied to the bit speed before the stuck test."""
MIN_SLIP_S = 0.02
"""A slip phase shorter than this (s) between two stuck phases is not a new stick onset."""


def lowpass(x: np.ndarray, fs: float, cutoff: float, order: int = 4) -> np.ndarray:
    """Zero-phase Butterworth low-pass of ``x`` sampled at ``fs`` Hz (``cutoff`` in Hz)."""
    if not 0 < cutoff < 0.5 * fs:
        raise ValueError(f"cutoff = {cutoff} Hz must be in (0, {0.5 * fs:g}) Hz (below Nyquist)")
    # SciPy's sosfiltfilt, bit for bit, with the rows of a batch in parallel
    return sosfiltfilt_rows(np.asarray(x, dtype=float), order, cutoff, fs)


def stuck_mask(bit_speed: np.ndarray, fs: float) -> np.ndarray:
    """Stuck samples: the 10 Hz low-passed bit speed below 0.5 rad/s."""
    return lowpass(bit_speed, fs, STICK_FILTER_HZ) < STUCK_SPEED


def stick_phases(stuck: np.ndarray, fs: float) -> np.ndarray:
    """Stick phases of ``stuck`` as rows ``(start, end)`` in s from the first sample.

    A slip phase shorter than :data:`MIN_SLIP_S` does not end a stick phase (filter ripple
    at the threshold): the two stuck stretches around it are one phase. A phase still
    running at the last sample ends there, and one running at the first sample starts
    there, so a window's phases are the ones it sees.
    """
    stuck = np.asarray(stuck, dtype=bool)
    if stuck.size == 0:
        return np.empty((0, 2))
    edges = np.diff(np.concatenate([[0], stuck.astype(np.int8), [0]]))
    starts = np.flatnonzero(edges == 1)
    ends = np.flatnonzero(edges == -1)  # first slipping sample after each stuck stretch
    phases: list[list[int]] = []
    for s, e in zip(starts, ends):
        if phases and (s - phases[-1][1]) < MIN_SLIP_S * fs:
            phases[-1][1] = int(e)
        else:
            phases.append([int(s), int(e)])
    return np.asarray(phases, dtype=float).reshape(-1, 2) / fs


def onset_times(stuck: np.ndarray, fs: float) -> np.ndarray:
    """Times (s, from the first sample) at which ``stuck`` turns on.

    A slip phase shorter than :data:`MIN_SLIP_S` does not start a new stick phase
    (filter ripple at the threshold). A stick already running at the first sample has no
    onset.
    """
    phases = stick_phases(stuck, fs)
    if len(phases) and np.asarray(stuck)[0]:
        phases = phases[1:]
    return phases[:, 0].copy()
