"""The rig run free, as the environments run it: candidate structures, their fit and closed-loop cross-validation.

Replay imposes the record's top speed, so it cannot show whether a model stalls, nor whether
its own drive gives the record's period and top-speed swing. Here each candidate structure
is fitted **free-running** (the model's own motor and chain, fed only the WOB) on the
windows' statistics (:func:`~drill_env.calibration.closed_loop.fit_closed_loop` with
``statistics="window"``: stick fraction, period, top-speed band and mean, torque-on-bit
band ends, bit-speed p99 and the longest stick) and judged by **closed-loop block
cross-validation**: fitted on all blocks but one, it predicts the one it never saw. On the
shipped 36 s record the one stall lies in the 12-24 s block, so the fold that predicts it
is fitted on stall-free seconds: a structure whose stall follows from what it identifies
in regular stick-slip predicts it; one that stalls only once it has seen a stall does not.

A structure is the set of model fields the free-running fit moves (the rest stay at the
replay fit's values). AIC and BIC stand beside the cross-validation, from the fit's
window cost read as a Gaussian synthetic likelihood of the window statistics (each
squared miss in units of its tolerance), with one observation per statistic and window.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

from drill_env.calibration.closed_loop import (
    CLOSED_LOOP_PARAMETERS,
    DRIVE_LIMIT,
    ClosedLoopFit,
    closed_loop_run,
    fit_closed_loop,
    record_start,
    whole_record_wob,
)
from drill_env.calibration.fit_data import FitData, record_blocks, record_windows
from drill_env.calibration.laws import MEMORY_PARAMETERS, REPLAY_PARAMETERS, FreeParameter, memory_parameters
from drill_env.calibration.metrics import STALL_MIN_S, drive_line, stall_phases
from drill_env.calibration.rig_model import TOP_COUPLING_NAMES, TOP_COUPLING_PARAMETERS
from drill_env.calibration.signals import STICK_FILTER_HZ, lowpass
from drill_env.calibration.wob import wob_torque_gain
from drill_env.params import ModelParams

__all__ = [
    "FREE_RUN_STATISTICS",
    "STALL_SCALES",
    "record_stalls",
    "STATISTICS_PER_WINDOW",
    "STRUCTURES",
    "Structure",
    "closed_loop_cv",
    "stall_margin",
    "structure_parameters",
]

STATISTICS_PER_WINDOW = 9
"""Statistics the ``"window"`` cost compares per window (top band ends and mean, stick fraction,
period, torque band ends, bit-speed p99, longest stick): the sample size of AIC and BIC."""

PRIOR_WEIGHT = 0.01
"""Weight of the prior about the start (:func:`~drill_env.calibration.closed_loop.fit_closed_loop`): a tie-breaker in
directions the window statistics leave flat, small beside a window's cost (about 1 where it is missed)."""

DRIVE_LINE_SPREAD = {"J_top": 0.1, "motor_damping": 0.1}
"""The prior's relative spread of the drive's fields about the record's drive line: the line
identifies them (``r^2`` 0.86 on the shipped record), and a free run's statistics alone
would trade the drive's damping for the stick fraction (a stiff drive, the top's swing lost)."""

FREE_RUN_STATISTICS = ("window", "window+age")
"""What a free-running fit may compare (:data:`~drill_env.calibration.closed_loop.CLOSED_LOOP_STATISTICS`
but the drive's own): the window statistics, or those and the break-away's growth with age."""

BIT_SIDE_SPREAD = 2.5
"""A free-running fit moves each bit-side field within this factor of its replay value (the
replay identifies them well; the free run corrects them, it does not search the prior)."""


@dataclass(frozen=True)
class Structure:
    """A candidate structure of the free-running rig: the fields its fit moves, and what it means."""

    name: str
    fields: tuple[str, ...]
    doc: str


STRUCTURES: dict[str, Structure] = {
    s.name: s
    for s in (
        Structure(
            "drive",
            (),
            "the replay fit's bit side as it is; the DC drive (top inertia, back-EMF damping) fitted free-running",
        ),
        Structure(
            "drive+bit",
            ("k_b", "c_b", "mu_sb", "mu_cb", "lambda_b"),
            "the drive and the bit side (shaft, friction law) fitted together, free-running",
        ),
        Structure(
            "drive+wob",
            ("wob_torque_gain",),
            "the replay fit's bit side, the drive, and a WOB that answers the torque on bit (W = W_set + gain T)",
        ),
        Structure(
            "drive+coupling",
            TOP_COUPLING_NAMES,
            "the replay fit's bit side, the drive, and a compliant motor-table coupling (a gearbox or belt that winds "
            "up; replay, imposing the top's speed, cannot see it)",
        ),
        Structure(
            "drive+bit+coupling",
            ("k_b", "c_b", "mu_sb", "mu_cb", "lambda_b", *TOP_COUPLING_NAMES),
            "as drive+bit, and a compliant motor-table coupling",
        ),
        Structure(
            "drive+limit",
            (DRIVE_LIMIT.name,),
            "the replay fit's bit side, and the DC drive with a current limit (its torque flat at a share of the "
            "line's stall torque near stall; identifiable only from a record whose top stops)",
        ),
        Structure(
            "drive+bit+limit",
            ("k_b", "c_b", "mu_sb", "mu_cb", "lambda_b", DRIVE_LIMIT.name),
            "as drive+bit, and the drive's current limit",
        ),
        Structure(
            "drive+bit+wob",
            ("k_b", "c_b", "mu_sb", "mu_cb", "lambda_b", "wob_torque_gain"),
            "as drive+bit, and a WOB that answers the torque on bit (W = W_set + gain T, the setpoint from the "
            "record by calibration.wob's rule)",
        ),
    )
}
"""The candidate structures ``calibrate --free-run-cv`` compares (memory and WOB-law fields join
``drive+bit`` when the replay's selected law has them)."""


def structure_parameters(
    structure: Structure, bit_side: ModelParams, memory_spread: float = BIT_SIDE_SPREAD
) -> tuple[FreeParameter, ...]:
    """The free parameters of ``structure`` on ``bit_side``: the drive's and the moved bit-side fields.

    Each bit-side field's bounds are :data:`BIT_SIDE_SPREAD` about its replay value (within
    its prior). A law with memory adds its three fields (four for a power-law memory), a WOB law its exponent.
    ``memory_spread``: the memory's fields' own factor instead (within their prior): a
    replay sees the memory only through sticks of 0.03-0.08 s, so a free run that fits how
    the break-away grows with the stick's age (``statistics="window+age"``) may need to
    move them further than the rest.
    """
    if not memory_spread >= 1.0:
        raise ValueError(f"memory_spread = {memory_spread:g}: allowed 1 or more (a factor about the replay value)")
    fields = list(structure.fields)
    if set(fields) - {"wob_torque_gain", DRIVE_LIMIT.name, *TOP_COUPLING_NAMES}:  # the bit side moves all its law
        if bit_side.contact_ageing > 0:
            fields += list(memory_parameters(bit_side.ageing_law))
        if bit_side.wob_exponent != 1.0:
            fields.append("wob_exponent")
        if bit_side.stribeck_exponent != 1.0:
            fields.append("stribeck_exponent")
    prior = {p.name: p for p in REPLAY_PARAMETERS}
    coupling = {p.name: p for p in TOP_COUPLING_PARAMETERS}
    out = list(CLOSED_LOOP_PARAMETERS)
    for name in fields:
        if name in coupling:  # not a model field: the top assembly's shape, over its own prior
            out.append(coupling[name])
            continue
        if name == DRIVE_LIMIT.name:  # not a model field: the limit over the line's stall current
            out.append(DRIVE_LIMIT)
            continue
        value = float(getattr(bit_side, name))
        base = prior.get(name)
        lo_p, hi_p = (base.lo, base.hi) if base is not None else (0.0, math.inf)
        if name == "mu_cb":  # not a replay coordinate (that is mu_ratio): bounded by mu_sb's range
            lo_p, hi_p = 1e-5, 2.0
        spread = memory_spread if name in MEMORY_PARAMETERS else BIT_SIDE_SPREAD
        lo, hi = max(value / spread, lo_p), min(value * spread, hi_p)
        if name == "wob_exponent":
            lo, hi = max(value - 0.5, 0.1), min(value + 0.5, 3.0)
            out.append(FreeParameter(name, lo, hi, "linear", "-", "exponent of the WOB in the bit torque"))
            continue
        if name == "ageing_exponent":
            # over its whole prior: a replay sees the growth only through sticks of 0.03-0.08 s,
            # and on the 36 s record its fit runs to the prior's end (p = 2)
            out.append(base)
            continue
        if name == "stribeck_exponent":
            lo, hi = max(value - 1.0, 1.0), min(value + 1.0, 4.0)
            out.append(FreeParameter(name, lo, hi, "linear", "-", "Stribeck exponent delta"))
            continue
        if name == "wob_torque_gain":
            out.append(FreeParameter(name, 5.0, 300.0, "log", "N/(N m)", "the WOB's response to the torque on bit"))
            continue
        doc = base.doc if base is not None else "Coulomb friction coefficient of the bit"
        unit = base.unit if base is not None else "-"
        out.append(FreeParameter(name, lo, hi, "log", unit, doc))
    return tuple(out)


def _stalls_of(top_speed: np.ndarray, bit_speed: np.ndarray, fs: float, min_s: float) -> list[list[float]]:
    """Stalls of raw speeds: top and bit both at rest (10 Hz low-passed) for ``min_s`` or more."""
    top = lowpass(top_speed, fs, STICK_FILTER_HZ)
    bit = lowpass(bit_speed, fs, STICK_FILTER_HZ)
    return stall_phases(top, bit, fs, min_s=min_s)


def record_stalls(data: FitData, min_s: float = STALL_MIN_S) -> list[list[float]]:
    """The record's stalls: top and bit both at rest (their 10 Hz low-passed speeds) for ``min_s`` or more."""
    return _stalls_of(data.record.top_speed, data.record.bit_speed, data.fs, min_s)


def _fold_windows(data: FitData, blocks: list[tuple[float, float]]) -> list[list[int]]:
    spans = record_windows(data)
    return [[j for j, (t0, _) in enumerate(spans) if a - 1e-9 <= t0 < b - 1e-9] for a, b in blocks]


def _information(fit: ClosedLoopFit, k: int) -> dict[str, float]:
    seen = [w for w in fit.windows if w["fitted"]]
    n = STATISTICS_PER_WINDOW * len(seen)
    chi2 = float(sum(min(w["cost"], 1e6) for w in seen))
    if fit.age is not None:  # the break-away's age exponent: one statistic more
        n += 1
        chi2 += min(fit.age["cost"], 1e6)
    return {"chi2": chi2, "k": k, "n": n, "aic": chi2 + 2 * k, "bic": chi2 + k * math.log(n)}


def _window_entry(w: dict[str, Any]) -> dict[str, Any]:
    keys = (
        "stick_fraction",
        "period_s",
        "top_speed_swing",
        "top_speed_mean",
        "tob_p5",
        "tob_p95",
        "bit_speed_p99",
        "longest_stick_s",
    )
    return {
        "t0": w["t0"],
        "t1": w["t1"],
        "measured": {k: w["measured"][k] for k in keys},
        "predicted": {k: w["predicted"][k] for k in keys},
        "ok": w["ok"],
        "cost": w["cost"],
    }


def closed_loop_cv(
    bit_side: ModelParams,
    data: FitData,
    structures: tuple[str, ...] = tuple(STRUCTURES),
    *,
    folds: int = 3,
    wob: str = "setpoint",
    candidates: int = 128,
    refine: int = 3,
    generations: int = 30,
    seed: int = 0,
    statistics: str = "window",
    memory_spread: float = BIT_SIDE_SPREAD,
    progress: Callable[[str], None] | None = None,
) -> dict[str, Any]:
    """Fit each structure free-running on all blocks but one and predict that one, for every block.

    Each fit starts from the replay fit's bit side and the drive line the record gives by
    equation error (:func:`~drill_env.calibration.metrics.drive_line`). Every structure is
    fed the WOB setpoint the record implies (``wob="setpoint"``, the default): its slow
    part, as an env commands it, for a structure whose WOB is an input; the record's WOB
    less the response for one whose WOB answers the bit. The record's own WOB swings at
    the cycle's pace would otherwise entrain any model to the record's phase.
    ``wob="median"`` holds each window's own median through it: the record's slow load
    changes between windows, which a model whose stick-slip follows its load too closely
    cannot meet, without the cycle's swings.

    Returns, per structure: per fold the held-out block, the fitted values and each held-out
    window's measured and predicted statistics (with whether the closed-loop targets hold);
    the whole-record fit's AIC and BIC; the held-out windows met in all; and the structure
    that meets the most held-out windows (ties: the lower mean held-out cost, then fewer
    parameters). ``folds=0``: no cross-validation, each structure's whole-record fit only,
    the one of lowest BIC selected (the fit a preset or a posterior is made from, without
    the folds' hour).

    ``statistics``: what each fit compares, ``"window"`` (the window statistics) or
    ``"window+age"`` (and how the fitted windows' regular sticks break away later the longer
    they last, :func:`~drill_env.calibration.metrics.breakaway_age`: the record's evidence
    of the contact's ageing, from which a stall longer than every regular stick follows or not).
    ``memory_spread``: the factor about the replay's values the memory's fields move within
    (:func:`structure_parameters`).
    """
    if statistics not in FREE_RUN_STATISTICS:
        raise ValueError(f"statistics = {statistics!r}: allowed {' or '.join(map(repr, FREE_RUN_STATISTICS))}")
    unknown = [s for s in structures if s not in STRUCTURES]
    if unknown:
        raise ValueError(f"structures {unknown} are not known: choose from {', '.join(STRUCTURES)}")
    if folds < 0 or folds == 1:
        raise ValueError(f"folds = {folds}: allowed 0 (no cross-validation: the whole-record fit only) or 2 and more")
    blocks = record_blocks(data, folds) if folds else []
    spans = record_windows(data)

    def drive_start(windows: list[int], limit: bool) -> dict[str, float]:
        # the drive's line read off the fitted windows by equation error: the window
        # statistics hardly see the top inertia, the line's inertia term does
        seen = np.zeros(len(data.t), dtype=bool)
        for j in windows:
            seen |= (data.t >= spans[j][0] - 1e-9) & (data.t < spans[j][1] - 1e-9)
        # the record's stalls (what a limit's start reads) only for a structure with a limit
        rec = data.record
        line = drive_line(
            data.t, rec.top_speed, rec.bit_torque, data.fs, bit_speed=rec.bit_speed if limit else None, mask=seen
        )
        if line is None or line["damping_Nms_per_rad"] <= 0 or line["top_inertia_kgm2"] <= 0:
            return {}
        out = {"J_top": line["top_inertia_kgm2"], "motor_damping": line["damping_Nms_per_rad"]}
        # a limited drive holds its limit's torque in a stall: the fitted windows' stalls, read
        # against the line's stall torque, give the limit's share (1, no limit, when one holds more)
        held = [
            st["torque_Nm"] for st in line["stalls"] if seen[min(int(round(st["start_s"] * data.fs)), len(seen) - 1)]
        ]
        if held and line["stall_torque_Nm"] > 0:
            out[DRIVE_LIMIT.name] = float(np.clip(max(held) / line["stall_torque_Nm"], DRIVE_LIMIT.lo, 1.0))
        return out

    held = _fold_windows(data, blocks)
    response = wob_torque_gain(data.record.wob, data.record.bit_torque, data.fs)
    all_windows = list(range(len(spans)))
    out: dict[str, Any] = {
        "blocks_s": [list(b) for b in blocks],
        "wob": wob,
        "statistics": statistics,
        "memory_spread": memory_spread,
        "structures": {},
        "notes": [],
    }
    # a drive's current limit shows only where the drive is pushed to stall: without a stall
    # in the record nothing identifies it, so those structures fit the rest on the line
    limit_identifiable = bool(record_stalls(data))
    limited = [n for n in structures if DRIVE_LIMIT.name in STRUCTURES[n].fields]
    if limited and not limit_identifiable:
        note = (
            f"the record has no stall (its top never stops with the bit for {STALL_MIN_S:g} s): the drive's "
            f"current limit cannot be identified; {', '.join(limited)} fitted without it, on the drive's line to stall"
        )
        out["notes"].append(note)
        if progress:
            progress(note)
    for name in structures:
        params = structure_parameters(STRUCTURES[name], bit_side, memory_spread)
        if not limit_identifiable:
            params = tuple(p for p in params if p.name != DRIVE_LIMIT.name)
        start = {
            p.name: float(getattr(bit_side, p.name))
            for p in params
            if hasattr(bit_side, p.name) and (p.transform != "log" or getattr(bit_side, p.name) > 0)
        }
        fits_limit = any(p.name == DRIVE_LIMIT.name for p in params)
        if fits_limit:
            start[DRIVE_LIMIT.name] = 1.0  # the start is the line to stall: no limit
        if "wob_torque_gain" in start and response is not None and response["gain_N_per_Nm"] > 0:
            start["wob_torque_gain"] = response["gain_N_per_Nm"]  # the record's own, by regression
        entry: dict[str, Any] = {"doc": STRUCTURES[name].doc, "parameters": [p.name for p in params], "folds": []}

        def fit_on(
            windows: list[int],
            rng_seed: int,
            params: tuple[FreeParameter, ...] = params,
            start: dict[str, float] = start,
            fits_limit: bool = fits_limit,
        ) -> ClosedLoopFit:
            return fit_closed_loop(
                bit_side,
                data,
                wob=wob,
                parameters=params,
                candidates=candidates,
                refine=refine,
                fit_windows=windows,
                statistics=statistics,
                start={**start, **drive_start(windows, fits_limit)},
                generations=generations if len(params) > 2 else 0,
                prior_weight=PRIOR_WEIGHT,
                prior_scale=DRIVE_LINE_SPREAD,
                rng=np.random.default_rng(rng_seed),
            )

        for fold, block_windows in enumerate(held):
            cl = fit_on([j for j in all_windows if j not in block_windows], seed + fold)
            windows = [_window_entry(cl.windows[j]) for j in block_windows]
            entry["folds"].append(
                {
                    "predict_s": list(blocks[fold]),
                    "values": cl.values,
                    "windows": windows,
                    "met": sum(w["ok"] for w in windows),
                    "age": cl.age,
                }
            )
            if progress:
                progress(
                    f"free run, {name}: fold {fold + 1}/{len(blocks)} "
                    f"(predicts {blocks[fold][0]:g}-{blocks[fold][1]:g} s): "
                    f"{entry['folds'][-1]['met']} of {len(windows)} held-out windows met"
                )
        whole = fit_on(all_windows, seed)
        entry["in_sample"] = {
            "values": whole.values,
            "met": sum(w["ok"] for w in whole.windows),
            "windows": [_window_entry(w) for w in whole.windows],
            "age": whole.age,
            **_information(whole, len(params)),
        }
        entry["heldout_met"] = sum(f["met"] for f in entry["folds"])
        entry["heldout_windows"] = sum(len(f["windows"]) for f in entry["folds"])
        costs = [w["cost"] for f in entry["folds"] for w in f["windows"]]
        entry["heldout_cost"] = float(np.mean([math.log1p(min(c, 1e6)) for c in costs])) if costs else None
        entry["params"] = whole.params
        entry["fit"] = whole  # for the posterior; like params, not JSON
        out["structures"][name] = entry
    if folds:
        ranked = sorted(
            out["structures"].items(),
            key=lambda kv: (-kv[1]["heldout_met"], kv[1]["heldout_cost"], len(kv[1]["parameters"])),
        )
    else:  # no held-out evidence: the in-sample BIC
        ranked = sorted(out["structures"].items(), key=lambda kv: kv[1]["in_sample"]["bic"])
    out["selected"] = ranked[0][0]
    out["selected_by"] = (
        "closed-loop block cross-validation (held-out windows met)" if folds else "BIC (no cross-validation)"
    )
    return out


STALL_SCALES = tuple(float(x) for x in np.round(np.geomspace(0.8, 1.25, 41), 4))
"""Factors on the bit's friction (its static and Coulomb coefficients and its memory) that
:func:`stall_margin` runs: 0.8 to 1.25 in steps of 1.1 %."""


def stall_margin(
    params: ModelParams,
    data: FitData,
    wob: str = "setpoint",
    scales: tuple[float, ...] = STALL_SCALES,
    min_s: float = STALL_MIN_S,
) -> dict[str, Any]:
    """How far the free-running model is from a stall: its bit's friction scaled until it stalls.

    One batch of whole-record free runs (:func:`~drill_env.calibration.closed_loop.whole_record_run`'s
    start and WOB ``wob``), each with the bit's static and Coulomb friction coefficients and
    its memory multiplied by one of ``scales``; a stall is the top and bit stopped together
    for ``min_s`` or more (:func:`~drill_env.calibration.metrics.stall_phases`). Returns every
    scale's stalls, the smallest scale that stalls (``None`` if none does) with its stalls,
    and whether each of its stalls ends before the record does (the rig let go again). A
    model that meets a record's regular stick-slip and stalls a few per cent of friction
    away sits, as a rig that stalls now and then does, at the edge of the stall's basin.
    """
    n = len(data.t)
    fed = whole_record_wob(params, data, wob)
    qs = [
        params.replace(mu_sb=params.mu_sb * k, mu_cb=params.mu_cb * k, contact_ageing=params.contact_ageing * k)
        for k in scales
    ]
    start = record_start(data)
    run = closed_loop_run(qs, n * data.dt, np.repeat(fed[None, :], len(qs), axis=0), data.dt, start)
    duration = n * data.dt
    rows = []
    for i, k in enumerate(scales):
        stalls = _stalls_of(run["top_speed"][i][:n], run["bit_speed"][i][:n], data.fs, min_s)
        rows.append(
            {
                "scale": k,
                "stalls": stalls,
                "released": [b < duration - 1.0 / data.fs for _, b in stalls],
            }
        )
    first = next((r for r in rows if r["stalls"]), None)
    return {"wob": wob, "at_least_s": min_s, "runs": rows, "first": first}


def report_lines(report: dict[str, Any]) -> list[str]:
    """The cross-validation as text: per structure, every fold's held-out windows, then the in-sample fit."""

    def f(v: float | None, fmt: str = ".3g") -> str:
        return "-" if v is None else format(v, fmt)

    lines = [
        f"closed-loop block cross-validation ({report['wob']} WOB): fit free-running on all blocks but one, "
        "predict that one",
        f"{'structure':12s} {'window':9s} {'stick fraction':>16s} {'period s':>14s} {'top swing':>13s} "
        f"{'torque p5':>12s} {'torque p95':>12s} {'bit p99':>12s} {'longest stick':>14s}  targets",
    ]
    keys = ("stick_fraction", "period_s", "top_speed_swing", "tob_p5", "tob_p95", "bit_speed_p99", "longest_stick_s")
    widths = (16, 14, 13, 12, 12, 12, 14)
    for name, entry in report["structures"].items():
        for fold in entry["folds"]:
            for w in fold["windows"]:
                cells = " ".join(
                    f"{f(w['measured'][k]) + '/' + f(w['predicted'][k]):>{width}s}" for k, width in zip(keys, widths)
                )
                verdict = "met" if w["ok"] else "missed"
                lines.append(f"{name:12s} {w['t0']:4.0f}-{w['t1']:<4.0f} {cells}  {verdict}")
        ins = entry["in_sample"]
        heldout = (
            f"held-out windows met {entry['heldout_met']} of {entry['heldout_windows']} "
            f"(mean log(1 + cost) {entry['heldout_cost']:.3f}); "
            if entry["folds"]
            else "no held-out windows; "
        )
        lines.append(
            f"{name:12s} {heldout}in sample {ins['met']} of {len(ins['windows'])}; "
            f"k {ins['k']}, AIC {ins['aic']:.1f}, BIC {ins['bic']:.1f}"
        )
        for label, fit_age in [(f"fold {i + 1}", fo.get("age")) for i, fo in enumerate(entry["folds"])] + [
            ("in sample", ins.get("age"))
        ]:
            if fit_age is not None:  # the break-away's growth with the stick's age, on the fitted windows
                got = fit_age["predicted"]
                lines.append(
                    f"{name:12s} {label}: break-away ~ d^e with the stick's age d, e measured "
                    f"{fit_age['measured']['age_exponent']:.3f} / predicted "
                    + ("- (too few sticks)" if got is None else f"{got['age_exponent']:.3f}")
                )
    lines += [f"note: {n}" for n in report.get("notes", [])]
    lines.append(f"selected by {report.get('selected_by', 'held-out windows met')}: {report['selected']}")
    lines.append("(measured/predicted; targets: stick fraction within 0.05 and period within 10 %)")
    return lines
