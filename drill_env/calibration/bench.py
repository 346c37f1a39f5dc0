"""Calibration benchmark: one replay against SciPy, batched replays, and a whole calibration.

Printed as a table, measured in one run, side by side with what it compares against.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from drill_env.calibration.fit_data import prepare
from drill_env.calibration.laws import DEFAULT_LAWS, LAWS
from drill_env.calibration.record import load_record, shipped_record_path
from drill_env.calibration.replay import replay, replay_batch
from drill_env.calibration.scipy_replay import scipy_replay
from drill_env.params import preset
from drill_env.timing import best_time

__all__ = ["run_calibration_bench", "calibration_report_lines"]

CALIBRATION_TARGET_S = 120.0
"""A whole calibration with its posterior, on the 2 cores."""

PRESET_LAWS = tuple(law for law in DEFAULT_LAWS if not LAWS[law]["memory"])
"""The laws the shipped ``rig-calibrated`` is calibrated with (the defaults less the law with memory)."""


def run_calibration_bench(quick: bool = False) -> dict[str, Any]:
    """Measure and print the calibration table; ``quick`` skips the whole calibration."""
    from drill_env.calibration.calibrate import calibrate, continuation_summary

    rec = load_record(shipped_record_path())
    data = prepare(rec)
    q = preset("rig-calibrated")
    seconds = 4.0 if quick else 16.0
    n = int(round(seconds * data.fs))
    top, wob = data.top_speed[:n], data.wob[:n]
    start = (float(data.bit_speed[0]), float(data.bit_torque[0]))
    replay(q, top, wob, data.dt, start)  # compile
    ours = best_time(lambda: replay(q, top, wob, data.dt, start), 5)
    t = np.arange(n) * data.dt
    t0 = time.perf_counter()
    ref = scipy_replay(q, t, top, wob, start, rtol=1e-6, atol=1e-8)
    scipy_s = time.perf_counter() - t0
    err = float(np.max(np.abs(replay(q, top, wob, data.dt, start).bit_speed - ref)))
    batch = [q] * 24
    replay_batch(batch, top, wob, data.dt, start)
    batched = best_time(lambda: replay_batch(batch, top, wob, data.dt, start), 3)
    figures: dict[str, Any] = {
        "replay_ms": ours * 1e3,
        "scipy_replay_ms": scipy_s * 1e3,
        "batch24_ms": batched * 1e3,
        "replay_record_s": seconds,
        "replay_max_bit_speed_gap_rad_s": err,
    }
    if not quick:
        # both shipped records in one run: the 16 s one, and the 36 s one it is cut from, with
        # the default laws; then the 36 s record with the laws the shipped preset is made with
        totals = {}
        runs = (("short", DEFAULT_LAWS), ("long", DEFAULT_LAWS), ("preset", PRESET_LAWS))
        for which, laws in runs:
            record = load_record(shipped_record_path("short" if which == "short" else "long"))
            t0 = time.perf_counter()
            result = calibrate(record, laws=laws, continuation=False, progress_bars=False)
            total = time.perf_counter() - t0
            totals[which] = total
            tim = result.report["timings_s"]
            figures.setdefault("runs", {})[which] = {
                "record_s": record.duration,
                "laws": len(result.fits),
                "blocks": len(result.report["cross_validation_blocks_s"]),
                "preset_laws": which == "preset",
                "total_s": total,
                "timings_s": tim,
            }
            figures[f"calibration_{which}_s"] = total
            figures[f"steps_{which}"] = tim
        t0 = time.perf_counter()
        continuation_summary(result.params)
        cont = time.perf_counter() - t0
        figures.update(calibration_s=totals["long"], continuation_s=cont)
    print("\n".join(calibration_report_lines(figures)))
    return figures


def calibration_report_lines(figures: dict[str, Any]) -> list[str]:
    """The calibration table, from :func:`run_calibration_bench`'s figures (``bench --json``'s ``calibration``).

    What ``bench --suite calibration`` prints, and what the docs' generated table is
    (``docs/gen_tables.py``): the replays, then each whole calibration step by step, then
    the optional continuation; the measures padded to one width a column.
    """
    scipy_ms, ours_ms, batched_ms = figures["scipy_replay_ms"], figures["replay_ms"], figures["batch24_ms"]
    gap = figures["replay_max_bit_speed_gap_rad_s"]
    rows = [
        ("one replay, SciPy solve_ivp LSODA with events, rtol 1e-6", f"{scipy_ms:.0f} ms", "1x"),
        (
            f"one replay, drill_env kernel ({figures['replay_record_s']:g} s of record)",
            f"{ours_ms:.1f} ms",
            f"{scipy_ms / ours_ms:.0f}x faster (max bit-speed gap {gap:.3f} rad/s)",
        ),
        (
            "24 replays in one batched call (an emcee step)",
            f"{batched_ms:.1f} ms",
            f"{24 * ours_ms / batched_ms:.1f}x 24 single replays",
        ),
    ]
    runs = figures.get("runs", {})
    for which, run in runs.items():
        tim, total, n_laws, n_folds = run["timings_s"], run["total_s"], run["laws"], run["blocks"]
        label = f"{run['record_s']:.0f} s record" + (", preset's laws" if run["preset_laws"] else "")
        rows += [
            (f"calibrate, {label}: replay fits of {n_laws} laws", f"{tim['replay_fits_s']:.1f} s", ""),
            (
                f"calibrate, {label}: cross-validation ({n_laws} laws x {n_folds} blocks)",
                f"{tim['cross_validation_s']:.1f} s",
                "",
            ),
            (f"calibrate, {label}: posterior (emcee, 24 walkers x 300 steps)", f"{tim['posterior_s']:.1f} s", ""),
            (f"calibrate, {label}: closed-loop drive fit", f"{tim['closed_loop_s']:.1f} s", ""),
            (
                f"whole calibration with posterior, {label}",
                f"{total:.1f} s",
                f"{total / CALIBRATION_TARGET_S:.2f}x the {CALIBRATION_TARGET_S:.0f} s target"
                + (f"; {total / runs['short']['total_s']:.2f}x the 16 s record" if which != "short" else ""),
            ),
        ]
    if "continuation_s" in figures:
        rows.append(
            (
                "continuation of the calibrated rig in WOB",
                f"{figures['continuation_s']:.1f} s",
                "(optional step of calibrate)",
            )
        )
    widths = [max(len(r[i]) for r in rows) for i in range(3)]
    head = ("measure", "time", "ratio")
    widths = [max(w, len(h)) for w, h in zip(widths, head)]
    return [
        "| " + " | ".join(h.ljust(w) for h, w in zip(head, widths)) + " |",
        "|" + "|".join("-" * (w + 2) for w in widths) + "|",
        *("| " + " | ".join(c.ljust(w) for c, w in zip(r, widths)) + " |" for r in rows),
    ]
