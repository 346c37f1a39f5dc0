"""Measures compared between a record and the model, per window: the validation's vocabulary.

Every measure is taken on 10 Hz low-passed signals, the measured and the predicted alike,
so that sensor noise does not count as a model error. Stuck: the 10 Hz low-passed bit
speed below 0.5 rad/s. A stick is the bit alone stuck; a stall is the whole string
stopped, the top speed below the same threshold too, for :data:`STALL_MIN_S` or more (the
motor held at its torque ceiling).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from drill_env.calibration.signals import STICK_FILTER_HZ, STUCK_SPEED, lowpass, onset_times, stick_phases

__all__ = [
    "AGE_MIN_STICKS",
    "BREAKAWAY_FILTER_HZ",
    "CLOSED_LOOP_TARGETS",
    "LONG_STICK_S",
    "STALL_MIN_S",
    "SWING_TARGET",
    "TARGETS",
    "WINDOW_S",
    "breakaway",
    "breakaway_age",
    "compare_windows",
    "drive_line",
    "long_sticks",
    "measure_errors",
    "nrmse",
    "span_slice",
    "stick_rows",
    "stall_phases",
    "window_measures",
    "window_spans",
    "wob_answer",
]

WINDOW_S = 4.0
"""Length (s) of the validation windows, counted from the record's start."""

TARGETS: dict[str, tuple[str, float]] = {
    "period_s": ("relative", 0.05),
    "stick_fraction": ("absolute", 0.03),
    "bit_speed_p99": ("relative", 0.10),
    "tob_p5": ("relative", 0.10),
    "tob_p95": ("relative", 0.10),
}
"""Allowed error of each window measure: (kind, limit)."""
LONG_STICK_S = 0.5
"""A stick phase at least this long (s) is a long stick: on the lab rig a regular one lasts 0.03-0.06 s."""
NRMSE_TARGET = 0.2
"""Largest 10 Hz low-passed bit-speed NRMSE on a held-out window."""
SWING_TARGET = 0.2
"""Largest relative error of the closed-loop top-speed swing (5-95 % band)."""
CLOSED_LOOP_TARGETS: dict[str, tuple[str, float]] = {**TARGETS, "top_speed_swing": ("relative", SWING_TARGET)}
""":data:`TARGETS` and the top-speed swing: a free run's top speed is its own, so it is compared too."""
STALL_MIN_S = 0.5
"""A joint stop of top and bit at least this long (s) is a stall: the motor, not only the bit, stands still."""


def window_measures(
    bit_speed_lp: np.ndarray, torque_lp: np.ndarray, fs: float, top_speed_lp: np.ndarray | None = None
) -> dict[str, Any]:
    """Measures of one window of 10 Hz low-passed signals.

    ``stick_fraction`` (stuck samples), ``period_s`` (median time between stick onsets,
    ``None`` with fewer than two), ``bit_speed_p99`` (rad/s), ``tob_p5`` and ``tob_p95``
    (torque-on-bit band ends, N m), ``n_sticks`` and ``longest_stick_s`` (stick phases
    seen in the window, one cut by its edge included, as long as the window sees it),
    and with ``top_speed_lp`` the top speed's 5-95 % band and the window's stalls (see
    :func:`stall_phases`): ``n_stalls``, ``longest_stall_s`` and ``stall_fraction`` (the
    share of the window's samples inside a stall). A stall cut by the window's edge counts
    only if the part the window sees lasts :data:`STALL_MIN_S` or more.
    """
    stuck = bit_speed_lp < STUCK_SPEED
    onsets = onset_times(stuck, fs)
    phases = stick_phases(stuck, fs)
    durations = phases[:, 1] - phases[:, 0]
    out: dict[str, Any] = {
        "stick_fraction": float(stuck.mean()),
        "period_s": float(np.median(np.diff(onsets))) if len(onsets) >= 2 else None,
        "bit_speed_p99": float(np.percentile(bit_speed_lp, 99)),
        "tob_p5": float(np.percentile(torque_lp, 5)),
        "tob_p95": float(np.percentile(torque_lp, 95)),
        "n_stick_onsets": int(len(onsets)),
        "n_sticks": int(len(phases)),
        "longest_stick_s": float(durations.max()) if len(durations) else 0.0,
    }
    if top_speed_lp is not None:
        lo, hi = np.percentile(top_speed_lp, [5, 95])
        out.update(
            top_speed_p5=float(lo),
            top_speed_p95=float(hi),
            top_speed_swing=float(hi - lo),
            top_speed_mean=float(np.mean(top_speed_lp)),
        )
        stalls = stall_phases(top_speed_lp, bit_speed_lp, fs)
        lengths = [b - a for a, b in stalls]
        # counted in samples (the phases' ends are sample indices over fs): no float drift in the share
        inside = sum(int(round(b * fs)) - int(round(a * fs)) for a, b in stalls)
        out.update(
            n_stalls=len(stalls),
            longest_stall_s=float(max(lengths, default=0.0)),
            stall_fraction=float(inside / len(bit_speed_lp)) if len(bit_speed_lp) else 0.0,
        )
    return out


def long_sticks(bit_speed_lp: np.ndarray, fs: float, t0: float = 0.0) -> list[list[float]]:
    """Stick phases of at least :data:`LONG_STICK_S` as ``[start, end]`` (s, from ``t0``)."""
    phases = stick_phases(bit_speed_lp < STUCK_SPEED, fs)
    return [[t0 + float(a), t0 + float(b)] for a, b in phases if b - a >= LONG_STICK_S]


def stall_phases(
    top_speed_lp: np.ndarray, bit_speed_lp: np.ndarray, fs: float, t0: float = 0.0, min_s: float = STALL_MIN_S
) -> list[list[float]]:
    """Stalls: top and bit (10 Hz low-passed) both below the stuck speed for ``min_s`` or more, as ``[start, end]``.

    Times in s from ``t0``. The joint stop is cut into phases as sticks are
    (:func:`~drill_env.calibration.signals.stick_phases`: a release shorter than
    ``MIN_SLIP_S`` does not end one). A stall lies inside a stick: the part of it during
    which the top stood still too. One running at either end of the signal ends there.
    """
    top, bit = np.asarray(top_speed_lp), np.asarray(bit_speed_lp)
    if top.shape != bit.shape:
        raise ValueError(f"top speed ({top.shape}) and bit speed ({bit.shape}) must be sampled alike")
    phases = stick_phases((top < STUCK_SPEED) & (bit < STUCK_SPEED), fs)
    # the lengths in samples: seconds of float rounding must not drop a stall of exactly min_s
    keep = np.rint((phases[:, 1] - phases[:, 0]) * fs) >= np.rint(min_s * fs)
    return [[t0 + float(a), t0 + float(b)] for a, b in phases[keep]]


def span_slice(start_s: float, end_s: float, fs: float) -> slice:
    """The samples of a phase ``[start_s, end_s]`` (s from the signal's start), at least one."""
    i0 = int(round(start_s * fs))
    return slice(i0, max(int(round(end_s * fs)), i0 + 1))


def nrmse(predicted: np.ndarray, measured: np.ndarray) -> float:
    """RMS error over the measured signal's standard deviation (0: perfect, 1: no better than its mean)."""
    sd = float(np.std(measured))
    return float(np.sqrt(np.mean((predicted - measured) ** 2)) / sd) if sd > 0 else float("inf")


def measure_errors(
    measured: dict[str, Any], predicted: dict[str, Any], targets: dict[str, tuple[str, float]] | None = None
) -> dict[str, dict[str, Any]]:
    """Error of each target measure and whether it is inside ``targets`` (default :data:`TARGETS`).

    A closed-loop run passes :data:`CLOSED_LOOP_TARGETS`, which add the top-speed swing.
    """
    out: dict[str, dict[str, Any]] = {}
    for key, (kind, limit) in (TARGETS if targets is None else targets).items():
        m, p = measured.get(key), predicted.get(key)
        if m is None or p is None:
            out[key] = {"error": None, "kind": kind, "limit": limit, "ok": m is None and p is None}
            continue
        err = abs(p - m) if kind == "absolute" else abs(p - m) / abs(m) if m != 0 else float("inf")
        out[key] = {"error": float(err), "kind": kind, "limit": limit, "ok": bool(err <= limit)}
    return out


def window_spans(t: np.ndarray, fs: float, window_s: float = WINDOW_S) -> list[tuple[float, float, np.ndarray]]:
    """The windows ``[k w, (k + 1) w)`` (s from the record's start) as ``(t0, t1, mask)``.

    A last partial window shorter than half a window is dropped.
    """
    rel = t - t[0]
    duration = rel[-1] + 1.0 / fs
    spans = []
    k = 0
    while k * window_s < duration - 0.5 * window_s:
        t0, t1 = k * window_s, min((k + 1) * window_s, duration)
        spans.append((float(t0), float(t1), (rel >= t0 - 1e-9) & (rel < t1 - 1e-9)))
        k += 1
    return spans


def compare_windows(
    t: np.ndarray,
    measured: dict[str, np.ndarray],
    predicted: dict[str, np.ndarray],
    fs: float,
    window_s: float = WINDOW_S,
    held_out: np.ndarray | None = None,
) -> list[dict[str, Any]]:
    """Per-window measures of measured and predicted signals (raw rates; filtered here).

    ``measured`` and ``predicted`` hold ``bit_speed`` and ``bit_torque`` and optionally
    ``top_speed``. Windows are ``[k w, (k + 1) w)`` from the record's start; a last
    partial window shorter than half a window is dropped. ``held_out`` marks samples the
    fit never saw; each window reports whether it lies wholly among them.
    """
    lp = {
        side: {k: lowpass(v, fs, STICK_FILTER_HZ) for k, v in sig.items()}
        for side, sig in (("measured", measured), ("predicted", predicted))
    }
    windows = []
    for t0, t1, m in window_spans(t, fs, window_s):
        entry: dict[str, Any] = {"t0": t0, "t1": t1}
        for side in ("measured", "predicted"):
            s = lp[side]
            entry[side] = window_measures(
                s["bit_speed"][m], s["bit_torque"][m], fs, s["top_speed"][m] if "top_speed" in s else None
            )
        entry["errors"] = measure_errors(entry["measured"], entry["predicted"])
        entry["bit_speed_nrmse"] = nrmse(lp["predicted"]["bit_speed"][m], lp["measured"]["bit_speed"][m])
        entry["bit_torque_nrmse"] = nrmse(lp["predicted"]["bit_torque"][m], lp["measured"]["bit_torque"][m])
        if held_out is not None:
            entry["held_out"] = bool(held_out[m].all())
        windows.append(entry)
    return windows


def _correlation(a: np.ndarray, b: np.ndarray) -> float | None:
    """Pearson's r, ``None`` where either signal is constant (no correlation to speak of)."""
    # constant within rounding: a filtered constant carries ulp-sized wiggles of its own
    if len(a) < 3 or any(np.std(x) <= 1e-9 * (1.0 + abs(float(np.mean(x)))) for x in (a, b)):
        return None
    return float(np.corrcoef(a, b)[0, 1])


def wob_answer(
    t: np.ndarray, wob: np.ndarray, bit_speed: np.ndarray, torque: np.ndarray, fs: float, window_s: float = WINDOW_S
) -> dict[str, Any]:
    """How a record's WOB moves with its bit: per window and over the whole record (raw rates; filtered here).

    Per window (cut as :func:`compare_windows` cuts them): the WOB's median and standard
    deviation (N), its correlation with the bit speed and with the torque on bit, and the
    mean torque on bit while the bit slips (``None`` if it never does: the friction's level,
    which a WOB-proportional law would scale with the WOB's median). Over
    the record, the same and the least-squares line ``W = a + b T`` of the WOB on the torque
    (SciPy's ``linregress``), with its ``r^2``: a WOB that is an input the rig holds is
    uncorrelated with the bit's motion; one that rises with the torque answers it, and a
    free run fed the measured WOB then sees its swings out of phase with its own sticks.
    """
    from scipy.stats import linregress

    w, b, q = (lowpass(x, fs, STICK_FILTER_HZ) for x in (wob, bit_speed, torque))

    def measures(m: np.ndarray | slice) -> dict[str, Any]:
        slipping = b[m] >= STUCK_SPEED
        return {
            "wob_median_N": float(np.median(w[m])),
            "wob_sd_N": float(np.std(w[m])),
            "r_bit_speed": _correlation(w[m], b[m]),
            "r_torque": _correlation(w[m], q[m]),
            # the friction's level, sticks and stalls left out (a held stall would raise it)
            "slip_torque_Nm": float(np.mean(q[m][slipping])) if slipping.any() else None,
        }

    windows = [{"t0": t0, "t1": t1, **measures(m)} for t0, t1, m in window_spans(t, fs, window_s)]
    whole = measures(slice(None))
    line = None
    if whole["r_torque"] is not None:
        fit = linregress(q, w)
        line = {"intercept_N": float(fit.intercept), "slope_N_per_Nm": float(fit.slope), "r2": float(fit.rvalue**2)}
    return {"windows": windows, "record": {**whole, "on_torque": line}}


def drive_line(
    t: np.ndarray,
    top_speed: np.ndarray,
    torque: np.ndarray,
    fs: float,
    bit_speed: np.ndarray | None = None,
    mask: np.ndarray | None = None,
    window_s: float | None = None,
) -> dict[str, Any] | None:
    """The drive's torque-speed line read off a record by equation error (raw rates; filtered here).

    While the top turns (10 Hz low-passed top speed at or above the stuck speed), the
    shaft's torque on the bit is, to its small inertia and damping, the torque the top
    assembly passes on, so a DC drive at constant voltage obeys
    ``T = u0 - c_m w - J_top dw/dt``: least squares give the stall torque ``u0`` (N m), the
    back-EMF damping ``c_m`` (N m s/rad) and the top inertia ``J_top`` (kg m^2), with the
    fit's ``r^2``. With ``bit_speed``, the record's stalls (:func:`stall_phases`) add the
    torque each holds: a drive whose torque is limited below its line cannot hold more
    than ``u0`` at a standstill, so a stall that holds more says the line itself, not a
    limit under it, sets the ceiling. ``mask``: the samples the line may use (a fit's
    blocks; the signals are filtered whole). ``window_s`` adds each window's stall torque
    with the record's damping and inertia held (``windows``; a window where the top never
    turns gets ``None``): a drive whose voltage drifts would move it. ``None`` when the top
    never turns.
    """
    w = lowpass(top_speed, fs, STICK_FILTER_HZ)
    q = lowpass(torque, fs, STICK_FILTER_HZ)
    dw = np.gradient(w, 1.0 / fs)
    edge = int(round(0.5 * fs))  # the filters' edges
    turning = w >= STUCK_SPEED
    turning[:edge] = False
    turning[len(w) - edge :] = False
    if mask is not None:
        turning &= mask
    if turning.sum() < 10:
        return None
    a = np.column_stack([np.ones(int(turning.sum())), -w[turning], -dw[turning]])
    coef, *_ = np.linalg.lstsq(a, q[turning], rcond=None)
    resid = q[turning] - a @ coef
    out: dict[str, Any] = {
        "stall_torque_Nm": float(coef[0]),
        "damping_Nms_per_rad": float(coef[1]),
        "top_inertia_kgm2": float(coef[2]),
        "r2": float(1.0 - np.var(resid) / np.var(q[turning])),
        "stalls": [],
    }
    if window_s is not None:
        at_rest = q + coef[1] * w + coef[2] * dw  # each sample's u0 on the record's line
        out["windows"] = []
        for t0, t1, m in window_spans(t, fs, window_s):
            sel = turning.copy()
            sel[~m] = False
            out["windows"].append(
                {"t0": t0, "t1": t1, "stall_torque_Nm": float(np.mean(at_rest[sel])) if sel.any() else None}
            )
    if bit_speed is not None:
        b = lowpass(bit_speed, fs, STICK_FILTER_HZ)
        for a0, a1 in stall_phases(w, b, fs):
            held = float(np.mean(q[span_slice(a0, a1, fs)]))
            out["stalls"].append({"start_s": a0, "end_s": a1, "torque_Nm": held, "over_line": held - float(coef[0])})
    return out


BREAKAWAY_FILTER_HZ = 50.0
"""Low-pass (Hz) of the torque and WOB that :func:`breakaway` reads: a regular stick lasts about
40 ms, and the validation's 10 Hz filter would take 0.1-0.3 N m off its peak (a held stall keeps its level)."""


APPROACH_S = 0.25
"""How long before a stick :func:`breakaway` averages the WOB over: the slip that led into it (s)."""


def stick_rows(bit_speed_lp: np.ndarray, torque_lp: np.ndarray, wob_lp: np.ndarray, fs: float) -> np.ndarray:
    """One row per stick phase: ``(start s, duration s, break-away torque N m, WOB at it N, approach WOB N, peak s)``.

    The sticks are the 10 Hz low-passed bit speed's; ``torque_lp`` and ``wob_lp`` are read
    as given (:func:`breakaway` filters them at :data:`BREAKAWAY_FILTER_HZ`). A stick's
    break-away torque is its highest torque on bit, the WOB is the one at that instant, the
    approach WOB the mean over the :data:`APPROACH_S` before the stick began, the peak the time from
    the stick's start to its highest torque (its duration for a regular stick). Shape ``(n, 6)``.
    """
    phases = stick_phases(np.asarray(bit_speed_lp) < STUCK_SPEED, fs)
    rows = []
    for a, b in phases:
        span = span_slice(a, b, fs)
        j = span.start + int(np.argmax(torque_lp[span]))
        before = wob_lp[max(span.start - int(round(APPROACH_S * fs)), 0) : span.start]
        approach = float(np.mean(before)) if len(before) else float(wob_lp[span.start])
        rows.append((float(a), float(b - a), float(torque_lp[j]), float(wob_lp[j]), approach, (j - span.start) / fs))
    return np.array(rows, dtype=float).reshape(-1, 6)


AGE_MIN_STICKS = 8
"""Regular sticks :func:`breakaway_age` needs for its regression (three coefficients and their spread)."""


def breakaway_age(rows: np.ndarray | Sequence[np.ndarray]) -> dict[str, Any] | None:
    """How the regular sticks' break-away grows with their age: ``ln T_b = c + e_W ln W + e_age ln d``.

    ``rows``: :func:`stick_rows`, one array or several pooled (one per span); only the
    regular sticks (shorter than :data:`LONG_STICK_S`) count. ``T_b`` is a stick's break-away torque, ``W`` the WOB
    at it and ``d`` the stick's duration, by least squares on logarithms. A bit whose
    static friction depends on the WOB alone breaks away at the same torque at a WOB
    however long its stick lasted (a longer stick only began lower), so ``e_age`` is about 0;
    friction with memory that keeps growing through a stick makes it positive. It is the
    regular stick-slip's own evidence of how the contact's strength grows with its age, the
    one a stall far longer than every regular stick is extrapolated from. Where the WOB is
    one value (a free run fed a held WOB) the WOB term is left out. Returns ``age_exponent``,
    its standard error, ``wob_exponent`` (``None`` without the term), ``coefficient``
    (``exp(c)``, so that ``T_b = coefficient W^e_W d^e_age``), ``count``; ``None``
    with fewer than :data:`AGE_MIN_STICKS` sticks or no spread in their durations.
    """
    rows = np.vstack(
        [np.zeros((0, 6)), *(np.reshape(r, (-1, 6)) for r in ([rows] if isinstance(rows, np.ndarray) else rows))]
    )
    rows = rows[(rows[:, 1] > 0.0) & (rows[:, 1] < LONG_STICK_S) & (rows[:, 2] > 0.0) & (rows[:, 3] > 0.0)]
    if len(rows) < AGE_MIN_STICKS:
        return None
    ld, lw, lt = np.log(rows[:, 1]), np.log(rows[:, 3]), np.log(rows[:, 2])
    if np.ptp(ld) < 1e-6:
        return None
    with_wob = np.ptp(lw) > 1e-3
    X = np.column_stack([np.ones(len(rows)), ld] + ([lw] if with_wob else []))
    coef, *_ = np.linalg.lstsq(X, lt, rcond=None)
    resid = lt - X @ coef
    dof = max(len(rows) - X.shape[1], 1)
    cov = float(resid @ resid) / dof * np.linalg.pinv(X.T @ X)
    return {
        "age_exponent": float(coef[1]),
        "age_exponent_se": float(np.sqrt(max(cov[1, 1], 0.0))),
        "wob_exponent": float(coef[2]) if with_wob else None,
        "coefficient": float(np.exp(coef[0])),
        "count": int(len(rows)),
    }


def breakaway(bit_speed_lp: np.ndarray, torque: np.ndarray, wob: np.ndarray, fs: float) -> dict[str, Any] | None:
    """What the bit holds before it breaks away: regular sticks against the long ones.

    The sticks are the 10 Hz low-passed bit speed's; the torque on bit and the WOB (raw
    rates) are read at :data:`BREAKAWAY_FILTER_HZ`. Each stick phase's highest torque on
    bit is the torque it broke away at (or, for a stick still held at the signal's end, the
    most it held), with the WOB at that instant. The
    regular sticks (shorter than :data:`LONG_STICK_S`) give a break-away line
    ``T_b = a W^e`` by least squares on logarithms, with its correlation; each long stick is
    set against it: the torque it held over the one the line gives at its WOB, and the most
    any regular stick at that WOB or more held. A long stick that holds far more than
    regular sticks at the same WOB broke away at was held by something the WOB does not
    explain: the contact's age, or a drive that stopped pushing. Each stick's **approach**
    WOB, the mean over the :data:`APPROACH_S` before it began (the slip that led into it),
    sets a long stick against the regular sticks' WOBs before it began, not while it was held:
    a long stick that began at a WOB no regular stick began at is one a model fitted on the
    regular sticks has to extrapolate to. ``None`` without sticks.
    """
    torque_lp = lowpass(np.asarray(torque, dtype=float), fs, BREAKAWAY_FILTER_HZ)
    wob_lp = lowpass(np.asarray(wob, dtype=float), fs, BREAKAWAY_FILTER_HZ)
    arr = stick_rows(bit_speed_lp, torque_lp, wob_lp, fs)
    if not len(arr):
        return None
    regular = arr[arr[:, 1] < LONG_STICK_S]
    out: dict[str, Any] = {"regular": None, "long": []}
    line = None
    if len(regular) >= 3 and np.all(regular[:, 2:5] > 0.0):
        lw, lt = np.log(regular[:, 3]), np.log(regular[:, 2])
        # a WOB held constant (a free run fed one WOB) has no line through it to fit
        if np.ptp(lw) > 1e-6:
            e, c = np.polyfit(lw, lt, 1)
            line = (float(np.exp(c)), float(e))
        out["regular"] = {
            "count": len(regular),
            "torque_p5_Nm": float(np.percentile(regular[:, 2], 5)),
            "torque_p95_Nm": float(np.percentile(regular[:, 2], 95)),
            "wob_p5_N": float(np.percentile(regular[:, 3], 5)),
            "wob_p95_N": float(np.percentile(regular[:, 3], 95)),
            "duration_median_s": float(np.median(regular[:, 1])),
            "approach_wob_max_N": float(np.max(regular[:, 4])),
            "wob_exponent": None if line is None else line[1],
            "r": _correlation(lw, lt),
            "age": breakaway_age(regular),
        }
    age = out["regular"]["age"] if out["regular"] else None
    for a, dur, torque, wob, approach, peak in arr[arr[:, 1] >= LONG_STICK_S]:
        at_wob = regular[regular[:, 3] >= wob] if len(regular) else regular
        # the regular sticks' growth with age, extrapolated to this stick's WOB and the age of its peak
        grown = None
        if age is not None and peak > 0:
            grown = (
                age["coefficient"]
                * peak ** age["age_exponent"]
                * (wob ** age["wob_exponent"] if age["wob_exponent"] is not None else 1.0)
            )
        out["long"].append(
            {
                "start_s": a,
                "duration_s": dur,
                "torque_Nm": torque,
                "wob_N": wob,
                "line_torque_Nm": None if line is None else line[0] * wob ** line[1],
                "regular_at_wob": len(at_wob),
                "regular_at_wob_max_Nm": float(np.max(at_wob[:, 2])) if len(at_wob) else None,
                "approach_wob_N": approach,
                "peak_s": peak,
                "age_line_torque_Nm": grown,
                "regular_approached_at_or_above": int(np.sum(regular[:, 4] >= approach)) if len(regular) else 0,
            }
        )
    return out
