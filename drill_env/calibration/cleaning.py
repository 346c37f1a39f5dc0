"""Cleaning a raw rig record: glitch and burst rejection.

Encoders of a lab rig glitch (a sample or a few far off the signal) and now and then read
a noisy burst lasting a second or more. :func:`reject_glitches` finds the glitches with a
Hampel test (distance from a running median in units of the running median absolute
deviation) and :func:`reject_bursts` finds the bursts by their local roughness; both
replace only the flagged samples and return the mask, so everything else stays as
recorded. Filters are SciPy's Butterworth designs run forwards and backwards
(no phase lag, so measured and simulated signals filtered alike stay aligned).

The low-pass and the stuck test are :mod:`~drill_env.calibration.signals`'.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view
from scipy.ndimage import binary_dilation, label, median_filter, uniform_filter1d

from drill_env.calibration.record import CHANNELS, Record

__all__ = [
    "CleanRecord",
    "average_dither",
    "clean_record",
    "reject_bursts",
    "reject_glitches",
]

DITHER_WINDOW_S = 0.2
"""Window (s) over which the share of glitch-flagged samples is counted."""
DITHER_RUNS = 3
"""A speed stretch with this many separate glitches within :data:`DITHER_WINDOW_S` is dither."""
SPEED_CHANNELS = ("top_speed", "bit_speed")
"""Channels read by encoders: what they measure is an angle, so a fill must keep it."""


def _odd(n: float) -> int:
    k = max(3, int(round(n)))
    return k if k % 2 else k + 1


def reject_glitches(
    x: np.ndarray, fs: float, window_s: float = 0.2, threshold: float = 5.0, pad: int = 2
) -> tuple[np.ndarray, np.ndarray]:
    """Hampel test: flag samples far from the running median; replace them by interpolation.

    A sample is a glitch when it lies more than ``threshold`` running MADs (scaled to a
    standard deviation) from the running median over ``window_s``. The glitch's shoulders
    go with it: the contiguous samples around it beyond half the threshold (hysteresis,
    as in edge detection), then ``pad`` samples more on each side. Returns
    ``(cleaned, mask)``: cleaned equals ``x`` wherever ``mask`` is False.
    """
    x = np.asarray(x, dtype=float)
    k = _odd(window_s * fs)
    # each window's own median and MAD (Hampel's test): on a smooth trend the MAD is the
    # trend's spread, so peaks and kinks of the signal are not taken for glitches
    windows = sliding_window_view(np.pad(x, k // 2, mode="edge"), k)
    med = np.median(windows, axis=1)
    scale = 1.4826 * np.median(np.abs(windows - med[:, None]), axis=1)
    dev = np.abs(x - med)
    # floor: a perfectly flat stretch has MAD ~ 0, which would flag rounding noise
    floor = 1.4826 * float(np.median(dev)) + 1e-12
    score = dev / np.maximum(scale, floor)
    core = score > threshold
    mask = np.zeros_like(core)
    if core.any():
        runs, _ = label(score > 0.5 * threshold)
        mask = np.isin(runs, np.unique(runs[core]))
    if pad > 0 and mask.any():
        mask = binary_dilation(mask, iterations=pad)
    return _fill(x, mask), mask


def reject_bursts(
    x: np.ndarray, fs: float, window_s: float = 0.1, factor: float = 6.0, min_s: float = 0.1
) -> tuple[np.ndarray, np.ndarray]:
    """Flag noisy bursts: stretches whose local roughness is ``factor`` times the record's.

    Roughness is the RMS, over ``window_s``, of the signal minus its 50 ms running median.
    A burst must last ``min_s`` at least. Flagged samples are replaced by the running
    median over 50 ms (robust to the burst's noise); returns ``(cleaned, mask)``.
    """
    x = np.asarray(x, dtype=float)
    med = median_filter(x, size=_odd(0.05 * fs), mode="nearest")
    power = uniform_filter1d((x - med) ** 2, size=_odd(window_s * fs), mode="nearest")
    rough = np.sqrt(np.maximum(power, 0.0))
    typical = float(np.median(rough)) + 1e-12
    mask = rough > factor * typical
    # keep only stretches of at least min_s, then widen by half a window (the RMS smears the edges)
    mask = _long_runs(mask, int(round(min_s * fs)))
    if mask.any():
        mask = binary_dilation(mask, iterations=_odd(window_s * fs) // 2)
    out = x.copy()
    out[mask] = med[mask]
    return out, mask


def average_dither(
    raw: np.ndarray, mask: np.ndarray, fs: float, window_s: float = DITHER_WINDOW_S, runs: int = DITHER_RUNS
) -> tuple[np.ndarray, np.ndarray]:
    """Stretches where "glitches" are dense: an encoder's speed dithering about a standstill.

    An encoder measures an angle. An isolated spike of its speed is a glitch, and filling
    it changes the angle by one sample's worth. When the shaft stands still, the speed
    estimate can alternate between small positive readings and large negative ones, many
    times a second: the Hampel test flags the negative ones, and filling them turns a
    standstill into steady turning (on the 36 s lab record, 3.6 rad/s for 1.3 s, 4.7 rad of
    angle the shaft never turned). Where ``runs`` separate flagged stretches (glitches)
    fall within ``window_s``, the raw signal is averaged over that window instead, which
    keeps the angle; a lone glitch, however long, is left to the fill. Returns
    ``(values, stretch)``: the averages, and where they apply.
    """
    k = _odd(window_s * fs)
    onsets = np.diff(np.concatenate([[0], np.asarray(mask, dtype=np.int8)])) == 1
    count = uniform_filter1d(onsets.astype(float), size=k, mode="constant") * k
    stretch = count > runs - 0.5
    if not stretch.any():
        return raw, stretch
    stretch = binary_dilation(stretch, iterations=k // 2)
    raw = np.asarray(raw, dtype=float)
    mean = uniform_filter1d(raw, size=k, mode="nearest")
    # the box average keeps the angle over the whole record, not over each stretch (its
    # window straddles the stretch's edges): shift each stretch to keep its own angle
    runs, n = label(stretch)
    for i in range(1, n + 1):
        part = runs == i
        mean[part] += np.mean(raw[part] - mean[part])
    return mean, stretch


def _long_runs(mask: np.ndarray, min_len: int) -> np.ndarray:
    out = np.zeros_like(mask)
    edges = np.flatnonzero(np.diff(np.concatenate([[0], mask.astype(np.int8), [0]])))
    for a, b in zip(edges[::2], edges[1::2]):
        if b - a >= min_len:
            out[a:b] = True
    return out


def _fill(x: np.ndarray, mask: np.ndarray) -> np.ndarray:
    out = x.copy()
    if mask.any() and not mask.all():
        idx = np.arange(len(x))
        out[mask] = np.interp(idx[mask], idx[~mask], x[~mask])
    return out


@dataclass(frozen=True)
class CleanRecord:
    """A record after glitch and burst rejection, with the masks of what was replaced."""

    record: Record
    raw: Record
    masks: dict[str, np.ndarray]
    averaged: dict[str, np.ndarray] = field(default_factory=dict)  # dither stretches (see average_dither)

    @property
    def rejected(self) -> np.ndarray:
        """Samples replaced in any channel (dither averages keep the angle, so they stay usable)."""
        out = np.zeros(len(self.record), dtype=bool)
        for m in self.masks.values():
            out |= m
        return out

    def summary(self) -> dict[str, int]:
        """Replaced samples per channel, and samples averaged over dither (``<channel>_dither``)."""
        out = {name: int(m.sum()) for name, m in self.masks.items()}
        out.update({f"{name}_dither": int(m.sum()) for name, m in self.averaged.items() if m.any()})
        return out


def clean_record(rec: Record) -> CleanRecord:
    """Reject glitches (Hampel) and noisy bursts in every channel; average encoder dither; time is left alone."""
    fs = 1.0 / rec.dt
    channels = {}
    masks = {}
    averaged = {}
    for name in CHANNELS[1:]:
        raw = getattr(rec, name)
        x, m_g = reject_glitches(raw, fs)
        if name in SPEED_CHANNELS:
            mean, dither = average_dither(raw, m_g, fs)
            if dither.any():
                x = np.where(dither, mean, x)
                m_g = m_g & ~dither
                averaged[name] = dither
        x, m_b = reject_bursts(x, fs)
        channels[name] = x
        masks[name] = m_g | m_b
    return CleanRecord(replace(rec, **channels), rec, masks, averaged)
