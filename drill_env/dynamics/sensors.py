"""Rig sensors: quadrature encoders, current sensor with noise, measurement delay.

Encoders count ``encoder_cpr`` edges per revolution (after quadrature decoding) and give
speed by differencing counts over one sample period, so their speed resolution is
``2 pi / (cpr * sample_period)``. The current sensor adds Gaussian noise drawn from a
caller's seeded ``numpy.random.Generator``. A delay of ``d`` samples returns the reading
taken ``d`` periods earlier (the first reading is held until the delay has passed).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from drill_env.dynamics.model import Trajectory
from drill_env.params import ModelParams

__all__ = [
    "edge_count",
    "count_rate",
    "encoder_counts",
    "encoder_speed",
    "delay_samples",
    "delayed",
    "Measurements",
    "measure",
]

TWO_PI = 2.0 * np.pi


@njit(cache=True, inline="always")
def edge_count(angle: float, counts_per_rad: float) -> float:
    """Edges an incremental encoder has counted at ``angle`` (rad): floor quantisation.

    The one encoder model of the project: the arrays below and the environments' compiled
    step both count with it. ``counts_per_rad = cpr / (2 pi)``.
    """
    return math.floor(angle * counts_per_rad)


@njit(cache=True, inline="always")
def count_rate(count: float, previous: float, rad_per_count_per_period: float) -> float:
    """Speed (rad/s) from two successive counts; ``2 pi / (cpr * period)`` per count."""
    return (count - previous) * rad_per_count_per_period


@njit(cache=True)
def encoder_counts(angle: np.ndarray, cpr: float) -> np.ndarray:
    """Integer edge count of an incremental encoder for angles in rad (floor quantisation)."""
    out = np.empty(angle.shape[0], dtype=np.int64)
    scale = cpr / TWO_PI
    for i in range(angle.shape[0]):
        out[i] = np.int64(edge_count(angle[i], scale))
    return out


@njit(cache=True)
def encoder_speed(counts: np.ndarray, cpr: float, sample_period: float) -> np.ndarray:
    """Speed (rad/s) from successive counts; the first sample reads 0 (no previous count)."""
    out = np.zeros(counts.shape[0])
    scale = TWO_PI / (cpr * sample_period)
    for i in range(1, counts.shape[0]):
        out[i] = count_rate(float(counts[i]), float(counts[i - 1]), scale)
    return out


def delay_samples(params: ModelParams) -> int:
    """Measurement delay in whole sample periods."""
    return int(round(params.measurement_delay / params.sample_period))


def delayed(signal: np.ndarray, n: int) -> np.ndarray:
    """``signal`` delayed by ``n`` samples, holding the first value."""
    if n <= 0:
        return signal.copy()
    return np.concatenate([np.full(n, signal[0]), signal[:-n]]) if len(signal) > n else np.full_like(signal, signal[0])


@dataclass(frozen=True)
class Measurements:
    """What the rig's data acquisition records, sampled every ``sample_period``."""

    t: np.ndarray
    top_speed: np.ndarray
    bottom_speed: np.ndarray
    current: np.ndarray
    top_count: np.ndarray
    bottom_count: np.ndarray


def measure(traj: Trajectory, rng: np.random.Generator) -> Measurements:
    """Sample ``traj`` through the encoders and current sensor of ``traj.params``.

    Angles are linearly interpolated to the sample instants (the trajectory is recorded
    far finer than the sensors sample); noise comes from ``rng``.
    """
    p = traj.params
    ts = np.arange(0.0, traj.t[-1] + 1e-12, p.sample_period)
    top = np.interp(ts, traj.t, traj.table_angle)
    bottom = np.interp(ts, traj.t, traj.bit_angle)
    top_c = encoder_counts(top, float(p.encoder_cpr))
    bottom_c = encoder_counts(bottom, float(p.encoder_cpr))
    current = np.interp(ts, traj.t, traj.current) + rng.normal(0.0, p.current_noise_std, ts.shape)
    n = delay_samples(p)
    return Measurements(
        t=ts,
        top_speed=delayed(encoder_speed(top_c, float(p.encoder_cpr), p.sample_period), n),
        bottom_speed=delayed(encoder_speed(bottom_c, float(p.encoder_cpr), p.sample_period), n),
        current=delayed(current, n),
        top_count=delayed(top_c, n),
        bottom_count=delayed(bottom_c, n),
    )
