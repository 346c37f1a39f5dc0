"""``calibrate`` and ``validate``: the whole workflow from a record to a model config and reports.

:func:`calibrate` cleans the record, fits every bit-rock law by replay, cross-validates
each by contiguous blocks of the record (fit on the rest, predict the block), selects the
law with the lowest held-out cost (BIC beside it, and alone without cross-validation),
samples its posterior with ``emcee``, fits the drive in closed loop and, optionally,
continues the calibrated model in WOB. :func:`validate` runs a model config on a record, by replay or in
closed loop, and compares per 4 s window.
"""

from __future__ import annotations

import io
import json
import math
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

import numpy as np

from drill_env.calibration.closed_loop import (
    check_closed_loop_wob,
    closed_loop_window_ok,
    fit_closed_loop,
)
from drill_env.calibration.fit_data import FitData, prepare, record_blocks
from drill_env.calibration.laws import DEFAULT_LAWS, LAWS, apply_values, check_hold
from drill_env.calibration.metrics import (
    CLOSED_LOOP_TARGETS,
    LONG_STICK_S,
    NRMSE_TARGET,
    STALL_MIN_S,
    SWING_TARGET,
    WINDOW_S,
    breakaway,
    compare_windows,
    drive_line,
    long_sticks,
    measure_errors,
    nrmse,
    span_slice,
    stall_phases,
    window_measures,
    wob_answer,
)
from drill_env.calibration.posterior import Posterior, sample_posterior
from drill_env.calibration.prediction import check_mode, predict_record
from drill_env.calibration.record import SHIPPED_RECORDS, Record
from drill_env.calibration.replay_fit import (
    WOB_SPREAD_MIN,
    ReplayFit,
    fit_replay,
    heldout_cost,
    replay_windows,
    select_law,
    wob_spread,
)
from drill_env.calibration.rig_model import with_top_assembly
from drill_env.calibration.signals import STICK_FILTER_HZ, lowpass
from drill_env.errors import ParameterError
from drill_env.io import atomic_write_text, jsonable
from drill_env.params import ModelParams, read_samples, save_yaml

__all__ = [
    "CITATION",
    "CalibrationResult",
    "FreeRunOutcome",
    "free_run",
    "calibrate",
    "calibration_lines",
    "validate",
    "write_sample_rows",
    "write_samples",
    "read_samples",
    "record_citation",
    "save_model",
]

CITATION = (
    "F. F. Real, D. M. Lobo, T. G. Ritto, F. A. N. C. Pinto, Experimental analysis of stick-slip in drilling "
    "dynamics in a laboratory test-rig, J. Pet. Sci. Eng. 170 (2018) 755-762, doi:10.1016/j.petrol.2018.07.008"
)
"""Source of the shipped lab-rig record."""

CLOSED_LOOP_MEASURES = (
    "top_speed_p5",
    "top_speed_p95",
    "top_speed_swing",
    "top_speed_mean",
    "stick_fraction",
    "period_s",
)
"""Measures of the closed-loop run the report compares with the record."""

SAMPLE_FIELDS = (
    "k_b", "c_b", "J_b", "mu_sb", "mu_cb", "lambda_b", "stribeck_exponent", "wob_exponent",
    "contact_ageing", "ageing_time", "memory_slip",
)  # fmt: skip
"""Model fields a posterior draw sets (the samples file's columns)."""


FOLD_NFEV = 30
"""Least-squares evaluations of a cross-validation fold, warm-started from the whole record's optimum."""

FIT_THREADS = 2
"""Replay fits (and cross-validation folds) run side by side: one per core."""

REPLAY_STALL_REASON = (
    "replay imposes the record's top speed: the model's top cannot stop or turn on its own, so only a "
    "closed-loop run (--mode closed-loop) can tell whether the model stalls"
)
"""Why a replay's report has no predicted stalls."""


def _summarise_windows(windows: list[dict[str, Any]], held_out_only: bool = False) -> dict[str, Any]:
    use = [w for w in windows if w.get("held_out", True)] if held_out_only else windows
    ok = {k: all(w["errors"][k]["ok"] for w in use) for k in (use[0]["errors"] if use else {})}
    worst = {
        k: max((w["errors"][k]["error"] for w in use if w["errors"][k]["error"] is not None), default=None) for k in ok
    }
    nrmse = [w["bit_speed_nrmse"] for w in use if w["bit_speed_nrmse"] is not None]
    return {
        "windows": len(use),
        "all_within_targets": ok,
        "worst_error": worst,
        "bit_speed_nrmse_max": max(nrmse) if nrmse else None,
        "bit_speed_nrmse_ok": bool(nrmse and max(nrmse) <= NRMSE_TARGET),
    }


@dataclass
class CalibrationResult:
    """What :func:`calibrate` produced: the model, the posterior and the report."""

    params: ModelParams
    posterior: Posterior | None
    report: dict[str, Any]
    data: FitData
    fits: dict[str, ReplayFit]

    def samples_as_params(self) -> list[dict[str, float]]:
        """Posterior draws as model-field dicts (see :data:`SAMPLE_FIELDS`)."""
        if self.posterior is None:
            return []
        law, names = self.posterior.law, self.posterior.names
        rows = []
        for draw in self.posterior.draws:
            q = apply_values(self.params, law, dict(zip(names, draw)))
            rows.append({k: float(getattr(q, k)) for k in SAMPLE_FIELDS})
        return rows


def _common_information(fits: dict[str, ReplayFit]) -> None:
    """Give every law the same effective sample size, so that AIC and BIC compare like with like."""
    tau = max(float(np.max(f.tau)) for f in fits.values())
    for f in fits.values():
        f.n_eff = f.n / tau


def record_citation(record: Record) -> str | None:
    """The publication a shipped record must be cited with; ``None`` for any other record."""
    return CITATION if Path(record.source).name in SHIPPED_RECORDS.values() else None


def calibrate(
    record: Record,
    *,
    laws: tuple[str, ...] = DEFAULT_LAWS,
    walkers: int = 24,
    steps: int = 300,
    burn: int = 100,
    cross_validate: bool = True,
    folds: int | None = None,
    closed_loop: bool = True,
    closed_loop_wob: str = "measured",
    continuation: bool = False,
    seed: int = 0,
    progress: Callable[[str], None] | None = None,
    progress_bars: bool = True,
    hold: dict[str, float] | None = None,
) -> CalibrationResult:
    """Calibrate the rig model on ``record`` (see the module docstring for the steps).

    ``hold``: replay fields kept at the given values in every law's fit, fold and posterior
    (:func:`~drill_env.calibration.laws.check_hold`; a field a law does not fit is refused).
    """
    say = progress or (lambda _m: None)
    check_closed_loop_wob(closed_loop_wob)
    hold = dict(hold or {})
    for law in laws:
        check_hold(law, hold)
    rng = np.random.default_rng(seed)
    timings: dict[str, float] = {}
    t_all = time.perf_counter()
    data = prepare(record)
    say(f"cleaned: replaced samples per channel {data.cleaning}")
    # the blocks first: a fold count the record cannot hold is refused before any fit
    if folds is None:  # three blocks where the record holds them, else one per 4 s window
        folds = max(2, min(3, int(math.floor(len(data.t) * data.dt / WINDOW_S + 1e-9))))
    blocks = record_blocks(data, folds) if cross_validate else []

    notes: list[str] = []
    spread = wob_spread(data)
    wob_laws = [law for law in laws if LAWS[law]["wob"]]
    if wob_laws and spread < WOB_SPREAD_MIN:
        laws = tuple(law for law in laws if law not in wob_laws)
        notes.append(
            f"the WOB hardly varies (5-95 % spread {spread:.2%} of its median, below {WOB_SPREAD_MIN:.0%}): "
            f"a WOB law cannot be identified, so {', '.join(wob_laws)} {'was' if len(wob_laws) == 1 else 'were'} "
            "left out and the rest fitted"
        )
        say(notes[-1])
        if not laws:
            raise ParameterError("laws", "{name}: every law asked for is a WOB law, and this record's WOB is constant")

    t0 = time.perf_counter()
    # the fits are independent: two at a time, on two threads (the replay kernels release
    # the GIL, and each fit's numbers are its own, whatever runs beside it)
    cv: list[dict[str, Any]] = []
    heldout: dict[str, list[float]] = {}
    fold_fits: dict[str, list[ReplayFit]] = {}
    pool = ThreadPoolExecutor(max_workers=FIT_THREADS)
    try:
        fits = {}
        for law, fit in zip(laws, pool.map(lambda law: fit_replay(data, law, hold=hold), laws)):
            fits[law] = fit
            say(f"replay fit, {law} law: cost {fit.cost:.4f} ({fit.evaluations} replays)")
        _common_information(fits)
        timings["replay_fits_s"] = time.perf_counter() - t0

        # cross-validation by contiguous blocks: each law fitted on the rest, scored on the block
        if cross_validate:
            t0 = time.perf_counter()

            def fold_fit(job: tuple[str, float, float]) -> tuple[ReplayFit, float]:
                law, t_a, t_b = job
                held = (data.t >= t_a - 1e-9) & (data.t < t_b - 1e-9)
                fold = fit_replay(
                    data,
                    law,
                    mask=data.mask() & ~held,
                    start=fits[law].values,
                    screen=False,
                    max_nfev=FOLD_NFEV,
                    hold=hold,
                )
                return fold, heldout_cost(fold.params, data, held)

            jobs = [(law, t_a, t_b) for law in laws for t_a, t_b in blocks]
            results = iter(pool.map(fold_fit, jobs))
            for law in laws:
                heldout[law], fold_fits[law] = [], []
                for _ in blocks:
                    fold, cost = next(results)
                    fold_fits[law].append(fold)
                    heldout[law].append(cost)
                say(
                    f"cross-validation, {law} law: held-out cost "
                    + " / ".join(f"{c:.4f}" for c in heldout[law])
                    + f" on blocks {', '.join(f'{a:g}-{b:g} s' for a, b in blocks)}"
                )
            timings["cross_validation_s"] = time.perf_counter() - t0
    finally:
        pool.shutdown(wait=False, cancel_futures=True)  # an interrupt need not wait for the fits
    best, law_table = select_law(fits, heldout or None)
    say(f"selected law: {best} ({'lowest held-out cost' if heldout else 'lowest BIC'})")

    posterior = None
    params = fits[best].params
    if steps > 0:
        t0 = time.perf_counter()
        posterior = sample_posterior(
            fits[best], walkers=walkers, steps=steps, burn=burn, rng=rng, progress=progress_bars
        )
        timings["posterior_s"] = time.perf_counter() - t0
        med = {n: float(np.median(posterior.draws[:, i])) for i, n in enumerate(posterior.names)}
        params = apply_values(fits[best].params, best, {**hold, **med})
    in_sample = replay_windows(params, data)

    for (t_a, t_b), fold in zip(blocks, fold_fits.get(best, [])):
        held = (data.t >= t_a - 1e-9) & (data.t < t_b - 1e-9)
        windows = replay_windows(fold.params, data, held_out=held)
        cv.append(
            {
                "fit_s": "the rest of the record",
                "predict_s": [t_a, t_b],
                "values": fold.values,
                "heldout_cost": heldout[best][len(cv)],
                "windows": [w for w in windows if w["held_out"]],
                "summary": _summarise_windows(windows, held_out_only=True),
            }
        )

    closed: dict[str, Any] | None = None
    if closed_loop:
        t0 = time.perf_counter()
        cl = fit_closed_loop(params, data, wob=closed_loop_wob, rng=rng, progress=say)
        params = cl.params
        swing_err = (
            abs(cl.predicted["top_speed_swing"] - cl.measured["top_speed_swing"]) / cl.measured["top_speed_swing"]
        )
        closed = {
            "values": cl.values,
            "wob": cl.wob,
            "wob_N": params.wob,
            "windows": [
                {
                    "t0": w["t0"],
                    "t1": w["t1"],
                    "measured": {k: w["measured"][k] for k in CLOSED_LOOP_MEASURES},
                    "predicted": {k: w["predicted"][k] for k in CLOSED_LOOP_MEASURES},
                    "ok": w["ok"],
                }
                for w in cl.windows
            ],
            "windows_ok": sum(w["ok"] for w in cl.windows),
            "measured": {k: cl.measured[k] for k in CLOSED_LOOP_MEASURES},
            "predicted": {k: cl.predicted[k] for k in CLOSED_LOOP_MEASURES},
            "top_speed_swing_error": swing_err,
            "top_speed_swing_ok": bool(swing_err <= SWING_TARGET),
            "simulations": cl.simulations,
        }
        timings["closed_loop_s"] = time.perf_counter() - t0
        say(
            f"closed loop: stick fraction and period met in {closed['windows_ok']} of {len(cl.windows)} windows "
            f"({cl.wob} WOB); top-speed swing error {swing_err:.1%}"
        )
    else:
        top = params.J_t + params.J_p + params.J_r
        params = with_top_assembly(params, top).replace(wob=float(np.median(data.record.wob)))

    cont = None
    if continuation:
        t0 = time.perf_counter()
        cont = continuation_summary(params, progress=say)
        timings["continuation_s"] = time.perf_counter() - t0
    timings["total_s"] = time.perf_counter() - t_all

    free = fits[best].objective.free
    report: dict[str, Any] = {
        "data": {
            "source": record.source,
            "citation": record_citation(record),
            "duration_s": record.duration,
            "sample_rate_hz": 1.0 / record.dt,
            "replaced_samples": data.cleaning,
            "stuck_definition": "10 Hz low-passed bit speed below 0.5 rad/s",
        },
        "model": {
            "structure": "top assembly (table, pipe disk, collar; one rigid body) -> shaft (k_b, c_b) "
            "-> BHA and bit (J_b)",
            "held": dict(hold),
            "assumed": {
                "R_b": params.R_b,
                "c_rt": params.c_rt,
                "c_rb": params.c_rb,
                "armature_resistance": params.armature_resistance,
                "armature_inductance": params.armature_inductance,
                "gear_ratio": params.gear_ratio,
                "top_assembly": "J_t = J_top / 2, J_p = J_r = J_top / 4, k_p = k_r = 1000 k_b, "
                "damped at half the critical rate, rigid (rigid_joint_ratio 100)",
                "note": "only R_b mu enters the law, so R_b stays assumed and mu_sb, mu_cb absorb it",
            },
            "parameters": {k: v for k, v in params.to_dict().items()},
        },
        "laws": law_table,
        "selected_law": best,
        "law_verdict": _verdict(law_table),
        "posterior": posterior.summary(free) if posterior is not None else None,
        "replay_in_sample": {"windows": in_sample, "summary": _summarise_windows(in_sample)},
        "cross_validation": cv,
        "cross_validation_blocks_s": [list(b) for b in blocks],
        "wob_spread": spread,
        "notes": notes,
        "closed_loop": closed,
        "continuation": cont,
        "timings_s": timings,
    }
    return CalibrationResult(params, posterior, jsonable(report), data, fits)


def _verdict(table: list[dict[str, Any]]) -> str:
    if len(table) == 1:
        return f"only the {table[0]['law']} law was fitted"
    by_bic = sorted(table, key=lambda r: r["bic"])
    gap = by_bic[1]["bic"] - by_bic[0]["bic"]
    strength = "very strong" if gap > 10 else "strong" if gap > 6 else "positive" if gap > 2 else "weak"
    bic_says = (
        f"BIC prefers the {by_bic[0]['law']} law by {gap:.1f} over the {by_bic[1]['law']} law "
        f"({strength} evidence on Kass and Raftery's scale)"
    )
    if table[0]["heldout_cost"] is None:
        return "selected by " + bic_says
    by_cv = sorted(table, key=lambda r: r["heldout_cost"])
    ratio = by_cv[1]["heldout_cost"] / by_cv[0]["heldout_cost"]
    return (
        f"selected by held-out prediction: the {by_cv[0]['law']} law, its held-out cost {ratio:.2f} times lower "
        f"than the next ({by_cv[1]['law']}); {bic_says}"
        + ("" if by_bic[0]["law"] == by_cv[0]["law"] else " (the two disagree: held-out prediction decides)")
    )


def continuation_summary(params: ModelParams, progress: Callable[[str], None] | None = None) -> dict[str, Any]:
    """Continue the calibrated model in WOB at its voltage; where H, BEB, GR-SL lie, and the window."""
    from drill_env.continuation import compute_diagram

    wmax = 3.0 * params.wob
    try:
        diagram = compute_diagram(params, "wob", 0.0, wmax)
    except Exception as exc:  # noqa: BLE001 - reported, not fatal: the fit stands without it
        return {"error": f"{type(exc).__name__}: {exc}"}
    points = {s.label: s.value for s in diagram.special_points}
    out = {
        "parameter": "wob",
        "range_N": [0.0, wmax],
        "voltage_V": params.voltage,
        "special_points": [{"label": s.label, "wob_N": s.value} for s in diagram.special_points],
        "H_N": points.get("H"),
        "BEB_N": points.get("BEB"),
        "GR-SL_N": points.get("GR-SL"),
        "multistable_window": diagram.multistable_window,
        "measured_wob_N": params.wob,
        "warnings": list(diagram.warnings),
    }
    if progress:
        w = diagram.multistable_window
        progress(
            "continuation: "
            + ", ".join(f"{s.label} {s.value:.4g} N" for s in diagram.special_points)
            + (f"; window {w['min']:.4g}-{w['max']:.4g} N" if w else "; no multistable window")
        )
    return out


def write_samples(result: CalibrationResult, path: str | Path) -> None:
    """Write the posterior draws as CSV (one model field per column), atomically."""
    rows = result.samples_as_params()
    if not rows:
        raise ParameterError("steps", "no posterior draws to write: the calibration ran with {name} 0")
    write_sample_rows(rows, SAMPLE_FIELDS, path)


def write_sample_rows(rows: list[dict[str, float]], fields: tuple[str, ...] | list[str], path: str | Path) -> None:
    """Write posterior draws (model-field dicts) as CSV, one field per column, atomically."""
    buf = io.StringIO()
    buf.write(",".join(fields) + "\n")
    for r in rows:
        buf.write(",".join(f"{r[k]:.9g}" for k in fields) + "\n")
    atomic_write_text(path, buf.getvalue())


def validate(
    params: ModelParams, record: Record, *, mode: str = "replay", wob: str = "measured", window_s: float = WINDOW_S
) -> tuple[dict[str, Any], FitData, dict[str, np.ndarray]]:
    """Run ``params`` against ``record`` and compare per window (see :func:`compare_windows`).

    Returns the report (JSON-ready), the cleaned data and the predicted signals.

    ``mode="replay"``: the bit side driven by the measured top speed and WOB.
    ``mode="closed-loop"``: the whole model on its own at its voltage (its top speed is
    its own, and compared too), from the record's first state and settled for
    :data:`~drill_env.calibration.closed_loop.CLOSED_LOOP_SETTLE_S` first: each window by a run of
    its own (:func:`~drill_env.calibration.closed_loop.closed_loop_windows`), the whole-record
    figures by one run over the record. ``wob="measured"`` feeds the record's WOB in,
    sample by sample; ``"median"`` holds each window's median (the whole record's, for
    the whole-record run); ``"setpoint"`` feeds the setpoint the record implies
    (:func:`~drill_env.calibration.wob.wob_setpoint`, its slow part), as ``free-run`` fits.
    Phases drift apart, so only the window measures compare.

    Beside the stick phases of :data:`~drill_env.calibration.metrics.LONG_STICK_S` or
    more, the whole record's stalls (:func:`~drill_env.calibration.metrics.stall_phases`:
    top and bit stopped together) with the torque and WOB held through each. A replay
    imposes the record's top speed, so its predicted stalls are ``None`` and
    ``stalls["reason"]`` says why; a closed-loop run reports its own, and its windows and
    record line carry the top-speed swing's error against
    :data:`~drill_env.calibration.metrics.SWING_TARGET`.
    """
    check_mode(mode)  # before the record is prepared: bad input costs nothing
    check_closed_loop_wob(wob)
    data = prepare(record)
    # every run of the model, in one call; what follows compares, from the prediction alone
    prediction = predict_record(params, data, mode=mode, wob=wob, window_s=window_s)
    predicted = prediction.signals
    measured = {"bit_speed": data.record.bit_speed, "bit_torque": data.record.bit_torque}
    if mode == "closed-loop":
        measured["top_speed"] = data.record.top_speed
    windows = compare_windows(data.t, measured, predicted, data.fs, window_s=window_s)
    if prediction.window_runs is not None:
        windows = _free_run_window_report(data, windows, prediction.window_runs)
    lp = {k: lowpass(v, data.fs, STICK_FILTER_HZ) for k, v in measured.items()}
    rec = data.record
    lp_wob = lowpass(rec.wob, data.fs, STICK_FILTER_HZ)
    lpp = {k: lowpass(v, data.fs, STICK_FILTER_HZ) for k, v in predicted.items() if k in measured}
    # the WOB the model's bit bore: the record's in a replay; in closed loop the command it
    # was fed (the record's, its slow part or its median) plus the model's own response
    wob_model = prediction.wob_seen
    wob_seen = lowpass(wob_model, data.fs, STICK_FILTER_HZ)
    whole_m = window_measures(lp["bit_speed"], lp["bit_torque"], data.fs, lp.get("top_speed"))
    whole_p = window_measures(lpp["bit_speed"], lpp["bit_torque"], data.fs, lpp.get("top_speed"))
    # the measured top speed tells a stall in either mode; a replay's own top speed is the record's
    top_m = lp["top_speed"] if "top_speed" in lp else lowpass(rec.top_speed, data.fs, STICK_FILTER_HZ)
    stalls_m = stall_phases(top_m, lp["bit_speed"], data.fs)
    stalls_p = stall_phases(lpp["top_speed"], lpp["bit_speed"], data.fs) if mode == "closed-loop" else None
    whole: dict[str, Any] = {
        "measured": whole_m,
        "predicted": whole_p,
        "errors": measure_errors(whole_m, whole_p, CLOSED_LOOP_TARGETS if mode == "closed-loop" else None),
        "long_sticks": {
            "measured": long_sticks(lp["bit_speed"], data.fs),
            "predicted": long_sticks(lpp["bit_speed"], data.fs),
            "at_least_s": LONG_STICK_S,
        },
        "long_stick_loads": {
            side: [_held_load(sig["bit_torque"], load, data.fs, sp) for sp in long_sticks(sig["bit_speed"], data.fs)]
            for side, sig, load in (("measured", lp, lp_wob), ("predicted", lpp, wob_seen))
        },
        "stalls": {
            "measured": stalls_m,
            "predicted": stalls_p,
            "at_least_s": STALL_MIN_S,
            "reason": REPLAY_STALL_REASON if stalls_p is None else None,
        },
        # the torque each stick broke away at against its WOB: regular sticks and long ones
        "breakaway": {
            "measured": breakaway(lp["bit_speed"], rec.bit_torque, rec.wob, data.fs),
            "predicted": breakaway(lpp["bit_speed"], predicted["bit_torque"], wob_model, data.fs),
        },
        "stall_loads": {
            "measured": [_held_load(lp["bit_torque"], lp_wob, data.fs, sp) for sp in stalls_m],
            "predicted": None
            if stalls_p is None
            else [_held_load(lpp["bit_torque"], wob_seen, data.fs, sp) for sp in stalls_p],
        },
    }
    if mode == "replay":
        whole["bit_speed_nrmse"] = nrmse(lpp["bit_speed"], lp["bit_speed"])
        whole["bit_torque_nrmse"] = nrmse(lpp["bit_torque"], lp["bit_torque"])
    else:
        err = abs(whole_p["top_speed_swing"] - whole_m["top_speed_swing"]) / whole_m["top_speed_swing"]
        whole["top_speed_swing_error"] = err
        whole["top_speed_swing_ok"] = bool(err <= SWING_TARGET)
    report = {
        "model": params.name,
        "data": record.source,
        "mode": mode,
        "wob": wob if mode == "closed-loop" else "measured",
        "window_s": window_s,
        "windows": windows,
        "whole_record": whole,
        "summary": _summarise_windows(windows),
        "replaced_samples": data.cleaning,
        # the record's WOB against its own bit: whether it is an input or answers the bit
        "wob_answer": wob_answer(data.t, rec.wob, rec.bit_speed, rec.bit_torque, data.fs, window_s),
        # the record's drive: its torque-speed line and what its stalls hold against it
        "drive_line": drive_line(data.t, rec.top_speed, rec.bit_torque, data.fs, rec.bit_speed, window_s=window_s),
        # how far the free-running model is from a stall: the bit's friction it takes
        "stall_margin": prediction.stall_margin,
    }
    return jsonable(report), data, predicted


def _held_load(torque_lp: np.ndarray, wob_lp: np.ndarray, fs: float, span: list[float]) -> dict[str, float]:
    """Mean torque on bit and WOB (10 Hz low-passed) over a stick or stall ``[start, end]`` (s from the start)."""
    held = span_slice(span[0], span[1], fs)
    return {"torque_Nm": float(np.mean(torque_lp[held])), "wob_N": float(np.mean(wob_lp[held]))}


def _free_run_window_report(
    data: FitData, windows: list[dict[str, Any]], runs: list[dict[str, np.ndarray]]
) -> list[dict[str, Any]]:
    """Each window against the free run of its own in ``runs`` (:attr:`Prediction.window_runs`).

    The measured side is the one ``windows`` already holds; ``errors`` add the top-speed
    swing (:data:`~drill_env.calibration.metrics.CLOSED_LOOP_TARGETS`); ``closed_loop_ok``
    says whether the run meets the closed-loop targets there (stick fraction within 0.05,
    period within 10 %).
    """
    rel = data.t - data.t[0]
    out = []
    for w, run in zip(windows, runs):
        m = (rel >= w["t0"] - 1e-9) & (rel < w["t1"] - 1e-9)
        entry = {"t0": w["t0"], "t1": w["t1"], "wob_N": float(np.median(data.record.wob[m]))}
        entry["measured"] = w["measured"]
        entry["predicted"] = window_measures(run["bit_speed"], run["bit_torque"], data.fs, run["top_speed"])
        entry["errors"] = measure_errors(entry["measured"], entry["predicted"], CLOSED_LOOP_TARGETS)
        entry["closed_loop_ok"] = closed_loop_window_ok(entry["measured"], entry["predicted"])
        entry["bit_speed_nrmse"] = None  # phases of a free run drift: no sample-by-sample error
        entry["bit_torque_nrmse"] = None
        out.append(entry)
    return out


def save_model(result: CalibrationResult, path: str | Path) -> None:
    """Write the calibrated model config (a full parameter file ``load_yaml`` reads) with a provenance header."""
    header = (
        "Rig model calibrated by `python -m drill_env calibrate` on "
        f"{result.report['data']['source']}.\n"
        + (f"Data: {result.report['data']['citation']}.\n" if result.report["data"].get("citation") else "")
        + "One parameter set for both ways of running it: replay against a record (validate) and on its own\n"
        "(simulate, continuation, envs). The top assembly (table, pipe disk, collar) is one rigid body\n"
        "(rigid_joint_ratio), so the simulator steps at the shaft's time scale; rigid_joint_ratio: 0 restores\n"
        "the stiff springs of the fit (same results within the posterior spread).\n"
        "Posterior draws: calibrate --samples."
        + (
            "\nHeld at given values, not fitted: "
            + ", ".join(f"{k} = {v:g}" for k, v in result.report["model"]["held"].items())
            + "."
            if result.report["model"].get("held")
            else ""
        )
    )
    save_yaml(result.params, path, header=header)


def dumps(report: dict[str, Any]) -> str:
    """The report as indented JSON text."""
    return json.dumps(report, indent=2) + "\n"


def calibration_lines(rep: dict[str, Any]) -> list[str]:
    """``calibrate``'s report as the lines the command prints: the laws, the posterior, replay, CV, closed loop."""
    lines: list[str] = []
    for note in rep["notes"]:
        lines.append(f"note: {note}")
    lines.append(f"{'law':22s} {'params':>6s} {'cost':>8s} {'BIC':>9s} {'held-out':>9s}  per fold")
    for row in rep["laws"]:
        per = row["heldout_cost_per_fold"]
        cells = " / ".join(f"{c:.4f}" for c in per) if per else "-"
        held = f"{row['heldout_cost']:.4f}" if row["heldout_cost"] is not None else "-"
        mark = "  (selected)" if row["selected"] else ""
        lines.append(
            f"{row['law']:22s} {row['parameters']:6d} {row['cost']:8.4f} {row['bic']:9.1f} {held:>9s}  {cells}{mark}"
        )
    lines.append(rep["law_verdict"])
    post = rep["posterior"]
    if post:
        lines.append(f"{'parameter':20s} {'median':>12s} {'90% interval':>27s}")
        for name, v in post["parameters"].items():
            lines.append(f"{name:20s} {v['median']:12.5g} [{v['q05']:12.5g}, {v['q95']:12.5g}] {v['unit']}")
        for d in post["poorly_identified"]:
            lines.append(
                f"poorly identified: {d['combination']} (posterior/prior spread {d['posterior_over_prior_sd']:.2f})"
            )
    s = rep["replay_in_sample"]["summary"]
    worst = s["bit_speed_nrmse_max"]
    lines.append(f"replay, in sample: targets met {s['all_within_targets']}, worst bit-speed NRMSE {worst:.3f}")
    for fold in rep["cross_validation"]:
        s = fold["summary"]
        a, b = fold["predict_s"]
        lines.append(
            f"cross-validation, predict {a:g}-{b:g} s (fit on the rest): held-out targets met "
            f"{s['all_within_targets']}, worst NRMSE {s['bit_speed_nrmse_max']:.3f}"
        )
    if rep["closed_loop"]:
        c = rep["closed_loop"]
        swing = f"{c['predicted']['top_speed_swing']:.3f} rad/s against {c['measured']['top_speed_swing']:.3f}"
        lines.append(
            f"closed loop ({c['wob']} WOB): stick fraction within 0.05 and period within 10 % in "
            f"{c['windows_ok']} of {len(c['windows'])} windows; top-speed swing {swing} measured "
            f"({c['top_speed_swing_error']:.1%})"
        )
    if rep["continuation"] and "error" not in rep["continuation"]:
        c = rep["continuation"]
        pts = ", ".join(f"{p['label']} {p['wob_N']:.4g} N" for p in c["special_points"])
        w = c["multistable_window"]
        lines.append(
            f"continuation in WOB: {pts}; " + (f"window {w['min']:.4g}-{w['max']:.4g} N" if w else "no window")
        )
    lines.append(f"calibrated in {rep['timings_s']['total_s']:.1f} s")
    return lines


@dataclass
class FreeRunOutcome:
    """What ``free-run`` found: the report, the selected model and, when sampled, its posterior draws."""

    report: dict[str, Any]
    """The cross-validation report (:func:`~drill_env.calibration.free_run.closed_loop_cv`), with ``posterior``."""
    model: ModelParams
    """The selected structure's whole-record fit, at the step its draws need if that is smaller."""
    sample_rows: list[dict[str, float]] | None
    """The posterior draws as model-field rows, or ``None``."""
    samples_note: str
    """What a model file's header says of the draws."""

    def lines(self) -> list[str]:
        """The printed summary: the report's lines, then the posterior's."""
        from drill_env.calibration.free_run import report_lines

        out = report_lines(self.report)
        ps = self.report.get("posterior")
        if ps is not None:
            out.append(
                f"posterior: {ps['n_draws']} draws ({ps['walkers']} walkers x {ps['steps']} steps, acceptance "
                f"{ps['acceptance_fraction']:.2f}), stepped at {ps['time_step_s']:g} s; 90 % intervals: "
                + ", ".join(f"{k} {v['q05']:.3g}-{v['q95']:.3g}" for k, v in ps["parameters"].items())
            )
        return out


def free_run(
    model: ModelParams,
    data: Any,
    structures: tuple[str, ...],
    *,
    folds: int = 3,
    wob: str = "setpoint",
    generations: int = 20,
    seed: int = 0,
    statistics: str = "window",
    memory_spread: float = 2.5,
    progress: Any = None,
    posterior_steps: int = 0,
    walkers: int = 24,
    posterior_progress: bool = True,
    samples_name: str = "the samples file",
) -> FreeRunOutcome:
    """The ``free-run`` workflow: the structures' closed-loop cross-validation, then their posterior.

    With ``posterior_steps > 0`` the selected structure's free-running posterior about its
    whole-record fit is sampled (``emcee``) and returned as model-field rows.
    """
    from drill_env.calibration.free_run import closed_loop_cv

    out = closed_loop_cv(
        model,
        data,
        structures,
        folds=folds,
        wob=wob,
        generations=generations,
        seed=seed,
        statistics=statistics,
        memory_spread=memory_spread,
        progress=progress,
    )
    chosen = out["structures"][out["selected"]]["params"]
    whole = out["structures"][out["selected"]]["fit"]
    for entry in out["structures"].values():
        entry.pop("params")
        entry.pop("fit")
    if posterior_steps <= 0:
        return FreeRunOutcome(out, chosen, None, "No posterior draws.")
    from drill_env.calibration.posterior import free_run_sample_rows, sample_free_run_posterior

    post = sample_free_run_posterior(
        whole,
        walkers=walkers,
        steps=posterior_steps,
        burn=posterior_steps // 3,
        rng=np.random.default_rng(seed),
        progress=posterior_progress,
    )
    rows, step = free_run_sample_rows(whole, post)
    out["posterior"] = {**post.summary(whole.objective.free), "time_step_s": step}
    note = f"Posterior draws ({len(rows)}, the free run's cost read as a likelihood): {samples_name}."
    if step < chosen.time_step:
        # an env runs every draw at the model's step: the one the fastest draw needs
        note += f"\nThe step is the draws' ({step:g} s; the fit's own {chosen.time_step:g} s)."
        chosen = chosen.replace(time_step=step)
    return FreeRunOutcome(out, chosen, rows, note)
