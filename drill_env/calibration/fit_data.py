"""A measured record made ready for fitting: cleaned, filtered, and cut into windows and blocks."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from drill_env.calibration.cleaning import clean_record
from drill_env.calibration.metrics import WINDOW_S, window_spans
from drill_env.calibration.record import Record
from drill_env.calibration.signals import STICK_FILTER_HZ, lowpass

__all__ = ["INPUT_FILTER_HZ", "FitData", "prepare", "record_blocks", "record_windows"]

INPUT_FILTER_HZ = 30.0
"""Low-pass (Hz) of the measured top speed and WOB before they drive the replay."""


@dataclass(frozen=True)
class FitData:
    """A cleaned record ready for fitting: driving inputs, 10 Hz targets, and the cost's samples."""

    record: Record
    raw: Record
    rejected: np.ndarray
    cleaning: dict[str, int]
    fs: float
    top_speed: np.ndarray  # input, low-passed at INPUT_FILTER_HZ
    wob: np.ndarray  # input, low-passed at INPUT_FILTER_HZ
    bit_speed: np.ndarray  # target, 10 Hz low-passed
    bit_torque: np.ndarray  # target, 10 Hz low-passed

    @property
    def dt(self) -> float:
        """Sample period (s)."""
        return 1.0 / self.fs

    @property
    def t(self) -> np.ndarray:
        """Sample times (s from the record's start)."""
        return self.record.t

    def mask(self, t0: float = 0.0, t1: float = math.inf) -> np.ndarray:
        """Samples with ``t0 <= t < t1`` that no cleaning step replaced."""
        return (self.t >= t0 - 1e-9) & (self.t < t1 - 1e-9) & ~self.rejected


def prepare(record: Record) -> FitData:
    """Clean the record (glitches, bursts) and filter inputs and targets."""
    cleaned = clean_record(record)
    rec = cleaned.record
    fs = 1.0 / rec.dt
    return FitData(
        record=rec,
        raw=record,
        rejected=cleaned.rejected,
        cleaning=cleaned.summary(),
        fs=fs,
        top_speed=lowpass(rec.top_speed, fs, INPUT_FILTER_HZ),
        wob=lowpass(rec.wob, fs, INPUT_FILTER_HZ),
        bit_speed=lowpass(rec.bit_speed, fs, STICK_FILTER_HZ),
        bit_torque=lowpass(rec.bit_torque, fs, STICK_FILTER_HZ),
    )


def record_blocks(data: FitData, folds: int, window_s: float = WINDOW_S) -> list[tuple[float, float]]:
    """``folds`` contiguous blocks ``(t0, t1)`` of whole validation windows, the last up to the end.

    Each block is one fold's held-out part: the fit sees the rest of the record.
    """
    duration = len(data.t) * data.dt
    n_windows = int(math.floor(duration / window_s + 1e-9))
    if folds < 2 or folds > n_windows:
        raise ValueError(
            f"folds = {folds}: a {duration:.3g} s record holds {n_windows} window(s) of {window_s:g} s; "
            f"allowed range 2 <= folds <= {n_windows}"
        )
    parts = np.array_split(np.arange(n_windows), folds)
    blocks = [(float(p[0] * window_s), float((p[-1] + 1) * window_s)) for p in parts]
    blocks[-1] = (blocks[-1][0], duration)
    return blocks


def record_windows(data: FitData, window_s: float = WINDOW_S) -> list[tuple[float, float]]:
    """The validation's windows ``[k w, (k + 1) w)`` (s from the start), as :func:`compare_windows` cuts them."""
    return [(t0, t1) for t0, t1, _ in window_spans(data.t, data.fs, window_s)]
