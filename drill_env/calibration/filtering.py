"""Zero-phase Butterworth low-pass of many rows at once, bit for bit SciPy's ``sosfiltfilt``.

The calibration low-passes every replay (bit speed and torque at 10 Hz) before it is
compared with the record: in the posterior that is 24 rows of 36 000 samples per step,
and SciPy's ``sosfiltfilt`` (one thread, with its padding and reversals as array copies)
took as long as the replays themselves. :func:`sosfiltfilt_rows` runs the same
arithmetic, row by row in parallel: SciPy's odd extension, its initial conditions
(``sosfilt_zi`` scaled by the first sample), the same second-order-section recursion
forwards and backwards, the same operations in the same order, so the result is
identical to SciPy's (``tests/calibration/test_record.py`` checks equality, not closeness).
The filter's design stays SciPy's (``butter``, ``sosfilt_zi``).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
from numba import njit, prange
from scipy.signal import butter, sosfilt_zi

__all__ = ["butter_lowpass", "sosfiltfilt_rows"]


@lru_cache(maxsize=32)
def butter_lowpass(order: int, cutoff: float, fs: float) -> tuple[np.ndarray, np.ndarray, int]:
    """``(sos, zi, edge)`` of SciPy's Butterworth low-pass: its sections, ``sosfilt_zi``, ``sosfiltfilt``'s pad."""
    sos = butter(order, cutoff, fs=fs, output="sos")
    zi = sosfilt_zi(sos)
    # sosfiltfilt's default pad: 3 (2 n_sections + 1) taps, less the sections of order 1
    ntaps = 2 * len(sos) + 1 - min(int(np.sum(sos[:, 2] == 0)), int(np.sum(sos[:, 5] == 0)))
    sos.setflags(write=False)
    zi.setflags(write=False)
    return sos, zi, 3 * ntaps


@njit(cache=True, error_model="numpy")
def _sections(sos: np.ndarray, x: np.ndarray, zi: np.ndarray) -> None:
    """SciPy's ``_sosfilt`` recursion on one row, in place (``zi`` is the state, updated)."""
    n_sections = sos.shape[0]
    for n in range(x.shape[0]):
        x_cur = x[n]
        for s in range(n_sections):
            x_new = sos[s, 0] * x_cur + zi[s, 0]
            zi[s, 0] = sos[s, 1] * x_cur - sos[s, 4] * x_new + zi[s, 1]
            zi[s, 1] = sos[s, 2] * x_cur - sos[s, 5] * x_new
            x_cur = x_new
        x[n] = x_cur


@njit(cache=True, parallel=True, error_model="numpy", nogil=True)
def _filtfilt_kernel(sos: np.ndarray, zi0: np.ndarray, edge: int, x: np.ndarray, out: np.ndarray) -> None:
    n_rows, n = x.shape
    n_sections = sos.shape[0]
    for r in prange(n_rows):
        row = x[r]
        ext = np.empty(n + 2 * edge)
        # odd extension: 2 x[0] - x[edge..1], the row, 2 x[-1] - x[-2..-(edge+1)]
        for i in range(edge):
            ext[i] = 2.0 * row[0] - row[edge - i]
            ext[n + edge + i] = 2.0 * row[n - 1] - row[n - 2 - i]
        for i in range(n):
            ext[edge + i] = row[i]
        zi = np.empty((n_sections, 2))
        x0 = ext[0]
        for s in range(n_sections):
            zi[s, 0] = zi0[s, 0] * x0
            zi[s, 1] = zi0[s, 1] * x0
        _sections(sos, ext, zi)
        # backwards: the reversed output, started from its (new) first sample
        m = ext.shape[0]
        rev = np.empty(m)
        for i in range(m):
            rev[i] = ext[m - 1 - i]
        y0 = rev[0]
        for s in range(n_sections):
            zi[s, 0] = zi0[s, 0] * y0
            zi[s, 1] = zi0[s, 1] * y0
        _sections(sos, rev, zi)
        for i in range(n):
            out[r, i] = rev[m - 1 - edge - i]


def sosfiltfilt_rows(x: np.ndarray, order: int, cutoff: float, fs: float) -> np.ndarray:
    """SciPy's ``sosfiltfilt(butter(order, cutoff, fs=fs, output="sos"), x)`` along the last axis, rows in parallel.

    ``x`` is 1-D or 2-D (rows filtered independently); each row must be longer than the
    pad, as SciPy requires.
    """
    sos, zi, edge = butter_lowpass(int(order), float(cutoff), float(fs))
    a = np.ascontiguousarray(x, dtype=np.float64)
    rows = a.reshape(1, -1) if a.ndim == 1 else a
    if rows.ndim != 2:
        raise ValueError(f"x has {a.ndim} dimensions: a low-pass takes a series or rows of series")
    if rows.shape[1] <= edge:
        raise ValueError(f"a series of {rows.shape[1]} samples is too short to low-pass: it needs more than {edge}")
    out = np.empty_like(rows)
    _filtfilt_kernel(sos, zi, edge, rows, out)
    return out.reshape(a.shape)
