"""The wave tier's stick-slip map: stick fraction and SSI over (setpoint, friction or WOB), by batched simulation.

Continuation of the distributed model is not attempted (a PDE with a stick per cell);
instead every point of the grid is a well run from rest under a drive for ``t_end`` seconds
in one :class:`~drill_env.dynamics.wave.WellBatch` on every core, and measured over its
last ``window`` seconds (sampled every ``sample_dt``): the bit's stick fraction, its SSI
``(max - min) / (2 mean)`` and its speed range. A point is ``stick-slip`` when the bit
sticks in the window, ``torsional`` when it turns but swings by more than 10 % of its mean,
``rotation`` otherwise. The regions give the env its curriculum starts.
"""

from __future__ import annotations

import math
from typing import Any, Callable, NamedTuple

import numpy as np

from drill_env.dynamics import wave
from drill_env.dynamics.kernels import wave as WK
from drill_env.well import Well

__all__ = ["WaveMap", "wave_map", "MAP_AXES", "REGIONS"]

REGIONS = ("rotation", "torsional", "stick-slip")
"""The map's regions, in the order of their codes 0, 1, 2."""
TORSIONAL_SSI = 0.1
"""SSI above which a turning bit counts as in torsional oscillation."""


def _friction(w: Well, factor: float) -> Well:
    return w.replace(
        **{k: getattr(w, k) * factor for k in ("cased_static", "cased_kinetic", "open_static", "open_kinetic")}
    )


MAP_AXES: dict[str, tuple[str, Callable[[Well, float], Well]]] = {
    "friction": ("side-friction factors, times the well's", _friction),
    "wob": ("weight on bit (N)", lambda w, v: w.replace(wob=v)),
}
"""The map's second axis: its label and how a value changes the well."""


class WaveMap(NamedTuple):
    """Stick-slip measures on a grid of (setpoint in rpm, ``axis`` value)."""

    well: str
    controller: str
    axis: str
    rpm: np.ndarray
    values: np.ndarray
    stick_fraction: np.ndarray
    """``(len(values), len(rpm))``."""
    ssi: np.ndarray
    bit_speed_min: np.ndarray
    bit_speed_max: np.ndarray
    region: np.ndarray
    """Codes into :data:`REGIONS`."""

    def to_dict(self) -> dict[str, Any]:
        """Plain data for JSON."""
        out = {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in self._asdict().items()}
        out["regions"] = list(REGIONS)
        return out

    def starts(self, region: str) -> list[tuple[float, float]]:
        """The (rpm, axis value) points of ``region``: where an env's curriculum can start."""
        if region not in REGIONS:
            raise ValueError(f"region = {region!r} is unknown: one of {REGIONS}")
        code = REGIONS.index(region)
        return [(float(self.rpm[j]), float(self.values[i])) for i, j in zip(*np.nonzero(self.region == code))]


def wave_map(
    base: Well,
    rpm: np.ndarray,
    values: np.ndarray,
    axis: str = "friction",
    controller: str = "stiff",
    t_end: float = 200.0,
    window: float = 60.0,
    sample_dt: float = 0.05,
    cell_size: float | None = None,
    progress: bool = False,
) -> WaveMap:
    """Run every (rpm, value) point from rest under ``controller``; measure its last ``window`` seconds."""
    if axis not in MAP_AXES:
        raise ValueError(f"axis = {axis!r} is unknown: one of {sorted(MAP_AXES)}")
    drives = wave.TOP_DRIVES
    if controller not in drives:
        raise ValueError(f"controller = {controller!r} is unknown: one of {sorted(drives)}")
    if not (0 < window < t_end):
        raise ValueError(f"window = {window} s must be in (0, t_end = {t_end} s)")
    rpm = np.asarray(rpm, dtype=float)
    values = np.asarray(values, dtype=float)
    if rpm.size == 0 or values.size == 0 or np.any(rpm <= 0):
        raise ValueError("rpm must hold speeds > 0 and values at least one value")
    change = MAP_AXES[axis][1]
    wells = [change(base, v).replace(rpm=r) for v in values for r in rpm]
    grids = [wave.discretise(w, cell_size) for w in wells]
    batch = wave.WellBatch(grids, [drives[controller](w) for w in wells])
    # a ramp of the setpoint over 4 s, as drives start
    for row, w in zip(batch.drives(), wells):
        row[WK.WD_RAMP] = w.speed_setpoint / 4.0
    warm = t_end - window
    batch.advance(warm)
    n = int(round(window / sample_dt))
    samples = np.empty((n, len(wells)))
    it = range(n)
    if progress:
        from tqdm import tqdm

        it = tqdm(it, desc=f"{base.name} map", unit="sample", disable=None)
    for k in it:
        samples[k] = batch.advance(sample_dt)[:, WK.R_BIT_SPEED]
    shape = (values.size, rpm.size)
    stuck = (samples == 0.0).mean(axis=0).reshape(shape)
    lo, hi, mean = samples.min(axis=0), samples.max(axis=0), samples.mean(axis=0)
    ssi = np.where(mean > 0, (hi - lo) / (2 * np.maximum(mean, 1e-300)), math.nan).reshape(shape)
    region = np.where(stuck > 0, 2, np.where(ssi > TORSIONAL_SSI, 1, 0))
    return WaveMap(base.name, controller, axis, rpm, values, stuck, ssi, lo.reshape(shape), hi.reshape(shape), region)
