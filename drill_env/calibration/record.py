"""Measured rig records: reading CSV and MATLAB files, units, and checks on the data.

A :class:`Record` holds five channels on one uniform time grid, in SI units: time (s),
top (motor-side) speed and bit speed (rad/s), torque on bit (N m) and weight on bit (N).
:func:`load_record` reads them from a CSV file (optionally gzipped) or a MATLAB ``.mat``
file, maps the file's column names onto the channels, converts units, and refuses data
that cannot be calibrated on, with one line naming the problem.
"""

from __future__ import annotations

import io
import math
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Mapping

import numpy as np

from drill_env.calibration.signals import STUCK_SPEED, onset_times, stuck_mask
from drill_env.errors import ParameterError

__all__ = [
    "CHANNELS",
    "DEFAULT_COLUMNS",
    "UNITS",
    "Record",
    "RecordError",
    "RecordInputError",
    "load_record",
    "parse_mapping",
    "shipped_record_path",
    "stick_onsets",
]

CHANNELS = ("t", "top_speed", "bit_speed", "bit_torque", "wob")
"""The five channels a record holds."""

DEFAULT_COLUMNS: dict[str, str] = {
    "t": "t_s",
    "top_speed": "top_speed_rad_s",
    "bit_speed": "bit_speed_rad_s",
    "bit_torque": "bit_torque_Nm",
    "wob": "wob_N",
}
"""Column names of the shipped record (and the defaults of ``--columns``)."""

_SPEED = {"rad/s": 1.0, "rad_s": 1.0, "rpm": 2.0 * math.pi / 60.0, "deg/s": math.pi / 180.0, "hz": 2.0 * math.pi}
UNITS: dict[str, dict[str, float]] = {
    "t": {"s": 1.0, "ms": 1.0e-3},
    "top_speed": _SPEED,
    "bit_speed": _SPEED,
    "bit_torque": {"nm": 1.0, "n m": 1.0, "knm": 1.0e3, "nmm": 1.0e-3},
    "wob": {"n": 1.0, "kn": 1.0e3, "kgf": 9.80665},
}
"""Accepted units per channel and their factor to SI (names compared case-insensitively)."""

# a drill bit (rig or field) does not turn faster than this: 100 rad/s is 955 rpm
MAX_PLAUSIBLE_BIT_SPEED = 100.0
# channels sampled within this relative spread of the median step count as regular
SAMPLE_RATE_TOLERANCE = 0.01


class RecordError(ValueError):
    """A record that cannot be used, with a message naming the channel and the problem."""


class RecordInputError(RecordError, ParameterError):
    """A bad input to reading a record (its path, ``columns``, ``units``), naming that parameter.

    A command line prints it with the flag that set the parameter (``--data``, ``--units``).
    """


@dataclass(frozen=True)
class Record:
    """Five channels on a uniform grid, SI units; ``source`` names where they came from."""

    t: np.ndarray
    top_speed: np.ndarray
    bit_speed: np.ndarray
    bit_torque: np.ndarray
    wob: np.ndarray
    source: str = "record"

    @property
    def dt(self) -> float:
        """Sample period (s)."""
        return float((self.t[-1] - self.t[0]) / (len(self.t) - 1))

    @property
    def duration(self) -> float:
        """Length of the record (s)."""
        return float(self.t[-1] - self.t[0])

    def __len__(self) -> int:
        return len(self.t)

    def window(self, t0: float, t1: float) -> Record:
        """The samples with ``t0 <= t - t[0] < t1`` (times counted from the record's start)."""
        rel = self.t - self.t[0]
        m = (rel >= t0 - 1e-9) & (rel < t1 - 1e-9)
        return replace(self, **{c: getattr(self, c)[m] for c in CHANNELS})

    def channels(self) -> dict[str, np.ndarray]:
        """The channels as a name -> array dict."""
        return {c: getattr(self, c) for c in CHANNELS}

    def to_csv(self, path: str | Path) -> None:
        """Write the record in the shipped CSV layout (atomically)."""
        from drill_env.io import atomic_write_text

        header = ",".join(DEFAULT_COLUMNS[c] for c in CHANNELS)
        rows = np.column_stack([getattr(self, c) for c in CHANNELS])
        buf = io.StringIO()
        np.savetxt(buf, rows, delimiter=",", header=header, comments="", fmt=["%.6f", "%.5f", "%.5f", "%.5f", "%.3f"])
        atomic_write_text(path, buf.getvalue())


SHIPPED_RECORDS = {
    "short": "lab-rig-stick-slip.csv.gz",
    "long": "lab-rig-stick-slip-long.csv.gz",
}
"""The shipped lab-rig records (Real et al. 2018): 16 s, and the 36 s it is the last 16 s of."""


def shipped_record_path(which: str = "short") -> Path:
    """Path of a shipped lab-rig record (Real et al. 2018), a gzipped CSV.

    ``"short"``: 16 s (t = 20-36 s of the long one); ``"long"``: 36 s, with changing
    WOB (526-598 N per 4 s window) and one stick of about 1.4 s.
    """
    if which not in SHIPPED_RECORDS:
        raise ValueError(f"which = {which!r} is not a shipped record: one of {', '.join(SHIPPED_RECORDS)}")
    return Path(__file__).resolve().parent.parent / "data" / SHIPPED_RECORDS[which]


def parse_mapping(text: str | None, what: str) -> dict[str, str]:
    """Parse ``columns`` / ``units`` text ``name=value,name=value`` into a dict.

    Names must be channels (:data:`CHANNELS`), each at most once; ``what`` names the
    parameter (``columns`` or ``units``) in the errors.
    """
    out: dict[str, str] = {}
    if not text:
        return out
    for item in text.split(","):
        if "=" not in item:
            raise RecordInputError(what, f"{{name}} expects CHANNEL=VALUE[,CHANNEL=VALUE...], got {item!r}")
        name, value = (s.strip() for s in item.split("=", 1))
        if name not in CHANNELS:
            raise RecordInputError(what, f"{{name}}: unknown channel {name!r}; channels are {', '.join(CHANNELS)}")
        if name in out:
            raise RecordInputError(what, f"{{name}}: channel {name!r} given twice")
        out[name] = value
    return out


def _read_csv(path: Path) -> dict[str, np.ndarray]:
    from drill_env.io import check_csv_has_rows

    try:
        check_csv_has_rows(path)
    except ValueError as exc:
        raise RecordError(str(exc)) from None
    try:
        data = np.genfromtxt(path, delimiter=",", names=True, dtype=float, encoding="utf-8", deletechars="")
    except (OSError, ValueError, IndexError) as exc:
        raise RecordError(f"{path}: cannot read as CSV with a header row ({exc})") from None
    if data.dtype.names is None or data.ndim != 1:
        raise RecordError(f"{path}: expected a CSV file with a header row and at least two data rows")
    return {name: np.asarray(data[name], dtype=float) for name in data.dtype.names}


def _read_mat(path: Path) -> dict[str, np.ndarray]:
    from scipy.io import loadmat

    try:
        raw = loadmat(path, squeeze_me=True)
    except NotImplementedError:
        raise RecordError(f"{path}: MATLAB v7.3 (HDF5) files are not read; save with `save(..., '-v7')`") from None
    except (OSError, ValueError) as exc:
        raise RecordError(f"{path}: cannot read as a MATLAB .mat file ({exc})") from None
    out: dict[str, np.ndarray] = {}
    for name, value in raw.items():
        if name.startswith("__"):
            continue
        arr = np.asarray(value)
        if arr.dtype.kind in "fiu" and arr.ndim == 1:
            out[name] = arr.astype(float)
    return out


def _check_channel_values(name: str, values: np.ndarray, t: np.ndarray) -> None:
    bad = ~np.isfinite(values)
    if bad.any():
        first = int(np.argmax(bad))
        raise RecordError(
            f"{name}: {int(bad.sum())} missing (NaN) value(s), the first at t = {t[first]:.6g} s; "
            "fill or cut the gap before calibrating"
        )


def _check_time(t: np.ndarray) -> None:
    dt = np.diff(t)
    if (dt <= 0).any():
        k = int(np.argmax(dt <= 0))
        raise RecordError(f"t: time is not increasing at sample {k + 1} (t = {t[k]:.6g} s, then {t[k + 1]:.6g} s)")
    med = float(np.median(dt))
    spread = np.abs(dt - med) / med
    if spread.max() > SAMPLE_RATE_TOLERANCE:
        k = int(np.argmax(spread))
        raise RecordError(
            f"t: irregular sample rate: step {dt[k]:.6g} s at t = {t[k]:.6g} s against the median {med:.6g} s "
            f"(allowed within {SAMPLE_RATE_TOLERANCE:.0%}); resample the record onto a uniform grid"
        )


def check_units(rec: Record) -> None:
    """Refuse speeds that cannot be in rad/s: a bit speed in rpm makes the stick threshold meaningless.

    Two facts of any drill-string record: over a record the bit turns on average as fast
    as the top (the twist stays bounded), and a bit turns slower than 100 rad/s.
    """
    top_mean = float(np.mean(rec.top_speed))
    bit_mean = float(np.mean(rec.bit_speed))
    rpm = 60.0 / (2.0 * math.pi)
    if top_mean > 0 and bit_mean > 0:
        ratio = bit_mean / top_mean
        for name, r in (("bit_speed", ratio), ("top_speed", 1.0 / ratio)):
            if abs(r / rpm - 1.0) < 0.3:
                raise RecordInputError(
                    "units",
                    f"{name}: mean {max(bit_mean, top_mean):.4g} is {r:.3g} times the other speed's: it looks "
                    f"like rpm read as rad/s (ratio 9.55); pass {{name}} {name}=rpm",
                )
    for name in ("bit_speed", "top_speed"):
        p99 = float(np.percentile(np.abs(getattr(rec, name)), 99))
        if p99 > MAX_PLAUSIBLE_BIT_SPEED:
            raise RecordInputError(
                "units",
                f"{name}: 99th percentile {p99:.4g} rad/s is above {MAX_PLAUSIBLE_BIT_SPEED:g} rad/s (955 rpm), "
                f"implausible for a drill string: is the column in rpm? pass {{name}} {name}=rpm",
            )


def load_record(
    path: str | Path,
    columns: Mapping[str, str] | None = None,
    units: Mapping[str, str] | None = None,
    *,
    min_cycles: int = 1,
) -> Record:
    """Read, convert and check a rig record.

    ``columns`` maps channels (:data:`CHANNELS`) to the file's column (CSV) or variable
    (``.mat``) names, over :data:`DEFAULT_COLUMNS`; ``units`` maps channels to a unit of
    :data:`UNITS` (default SI). Time is shifted to start at 0. Raises
    :class:`RecordError` for missing columns, NaN gaps, time that is not increasing or
    not uniform, speeds whose units cannot be right, and records holding fewer than
    ``min_cycles`` stick-slip cycles.
    """
    path = Path(path)
    if not path.exists():
        raise RecordInputError("path", f"{{name}} {path}: no such file")
    cols = {**DEFAULT_COLUMNS, **dict(columns or {})}
    unit_of = dict(units or {})
    for name, unit in unit_of.items():
        if name not in CHANNELS:
            raise RecordError(f"units: unknown channel {name!r}; channels are {', '.join(CHANNELS)}")
        if unit.lower() not in UNITS[name]:
            raise RecordError(f"units: {name}={unit!r} is not allowed: one of {', '.join(UNITS[name])}")
    raw = _read_mat(path) if path.suffix.lower() == ".mat" else _read_csv(path)
    missing = [f"{c} (column {cols[c]!r})" for c in CHANNELS if cols[c] not in raw]
    if missing:
        raise RecordError(
            f"{path.name}: missing column(s) {', '.join(missing)}; the file has {', '.join(sorted(raw)) or 'none'} "
            "(map them with --columns t=...,top_speed=...,bit_speed=...,bit_torque=...,wob=...)"
        )
    values = {c: raw[cols[c]] * UNITS[c][unit_of.get(c, next(iter(UNITS[c]))).lower()] for c in CHANNELS}
    n = len(values["t"])
    if n < 100:
        raise RecordError(f"{path.name}: {n} samples is too short: a calibration needs at least one stick-slip cycle")
    _check_channel_values("t", values["t"], np.arange(n, dtype=float))
    for c in CHANNELS[1:]:
        _check_channel_values(c, values[c], values["t"])
    _check_time(values["t"])
    values["t"] = values["t"] - values["t"][0]
    rec = Record(**values, source=path.name)
    check_units(rec)
    if min_cycles > 0:
        onsets = stick_onsets(rec)
        if len(onsets) < min_cycles + 1:
            raise RecordError(
                f"{path.name}: the {rec.duration:.3g} s record holds {max(len(onsets) - 1, 0)} complete stick-slip "
                f"cycle(s) ({len(onsets)} stick onsets, stuck meaning the 10 Hz low-passed bit speed below "
                f"{STUCK_SPEED} rad/s); at least {min_cycles} needed"
            )
    return rec


def stick_onsets(rec: Record) -> np.ndarray:
    """Times (s, from the record's start) at which the bit becomes stuck (see :func:`onset_times`)."""
    fs = 1.0 / rec.dt
    return onset_times(stuck_mask(rec.bit_speed, fs), fs)
