"""The free-run and calibration pages' figures, each formatted from the committed result file it comes from.

Issue 37: no measured figure on a page that no test traces to a result file (``results/*.json``). Each row
of :data:`ROWS` is one figure, or one clause's figures from one source: the page, the result files, a
function of those files that gives the values, and the text the page holds with those values filled in.
The text is looked for in the page with its line breaks and runs of spaces as one space (a sentence may
wrap anywhere), as tests/test_docs_results.py does. A word that stands for a figure ("a fifth", "three",
"more than doubles") is chosen from the file's value too, so a changed file fails the row.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable
from fractions import Fraction
from typing import Any

import pytest

from tests.docs_trace import ROOT
from tests.docs_trace import check as _check
from tests.docs_trace import docs_page as _flat
from tests.docs_trace import load_result as _load
from tests.docs_trace import window_label as _label

NUMBERS = ["none", "one", "two", "three", "four", "five", "six", "seven", "eight", "nine"]
ORDINALS = {
    2: "half",
    3: "third",
    4: "quarter",
    5: "fifth",
    6: "sixth",
    7: "seventh",
    8: "eighth",
    9: "ninth",
    10: "tenth",
    11: "eleventh",
    12: "twelfth",
    13: "thirteenth",
    14: "fourteenth",
    15: "fifteenth",
    16: "sixteenth",
}
SHARES = {0.1: "a tenth", 0.2: "a fifth", 0.25: "a quarter", 0.5: "half"}
SECONDS = {0.5: "half a second", 1.0: "a second"}

CL = "validate-rig-calibrated-closed-loop"  # the memoryless preset in closed loop, fed the record's WOB
REPLAY = "validate-rig-calibrated"  # the same preset's replay, with the record's WOB table
HELD, MEASURED = "validate-free-held", "validate-free-measured"  # rig-calibrated-free, its WOB held / as measured
F11 = "validate-free-friction-1.1"
DELAYED_HELD, DELAYED_MEASURED = "validate-free-delayed-held", "validate-free-delayed-measured"
FM = "validate-free-delayed-fitted-measured"  # the onset's fit on the record's WOB, validated ...-measured/-held/-limit
FREE_RUNS = tuple(sorted(p.stem for p in (ROOT / "results").glob("free-run-*.json")))


def _same(*xs: Any) -> Any:
    """The one value several files give (the page quotes it once for all)."""
    assert len(set(xs)) == 1, xs
    return xs[0]


def _share(x: float) -> str:
    """A share of friction in words ("a fifth"), the nearest that lies within 0.025 of ``x``."""
    key = min(SHARES, key=lambda k: abs(k - x))
    assert abs(key - x) <= 0.025, x
    return SHARES[key]


def _count(n: int) -> str:
    return "none" if n == 0 else str(n)


def _span(xs: list[float], f: str) -> str:
    return f"{min(xs):{f}}–{max(xs):{f}}"


def _met(result: dict) -> int:
    """Windows a ``validate --mode closed-loop`` file meets (stick fraction and period)."""
    return sum(w["closed_loop_ok"] for w in result["windows"])


def _regular(result: dict) -> list[dict]:
    """A validate file's windows but the first (its knife edge) and the stall's (16-20 s)."""
    return [w for w in result["windows"] if w["t0"] not in (0.0, 16.0)]


def _window(result: dict, t0: float) -> dict:
    (w,) = [w for w in result["windows"] if w["t0"] == t0]
    return w


def _structure(result: dict) -> dict:
    """A free-run file's one structure."""
    (s,) = result["structures"].values()
    return s


def _fold_windows(structure: dict) -> list[dict]:
    return [w for fold in structure["folds"] for w in fold["windows"]]


def _misses(structure: dict) -> tuple[str, ...]:
    return tuple(_label(w) for w in _fold_windows(structure) if not w["ok"])


def _ranges(windows: list[dict]) -> str:
    """Runs of adjacent windows as "4–8, 12–16 and 20–32 s"."""
    runs: list[list[float]] = []
    for w in windows:
        if runs and runs[-1][1] == w["t0"]:
            runs[-1][1] = w["t1"]
        else:
            runs.append([w["t0"], w["t1"]])
    parts = [f"{a:.0f}–{b:.0f}" for a, b in runs]
    return (", ".join(parts[:-1]) + " and " + parts[-1] if len(parts) > 1 else parts[0]) + " s"


def _stall(result: dict, side: str = "measured") -> tuple[float, float]:
    """The whole record's one stall, ``side`` (measured, predicted): its start and length."""
    (a, b), *_ = result["whole_record"]["stalls"][side]
    return a, b - a


def _margin(result: dict) -> dict | None:
    return result["stall_margin"]["first"]


def _whole_stick(result: dict) -> float:
    return result["whole_record"]["predicted"]["stick_fraction"]


def _law_cost(result: dict) -> float:
    return next(law["cost"] for law in result["laws"] if law["selected"])


def _breakaway(result: dict) -> dict:
    return result["whole_record"]["breakaway"]["measured"]


# --- free_run.md --------------------------------------------------------------------------------------------


def _drive_line_within(v: dict) -> tuple:
    line = v["drive_line"]
    stall = line["stall_torque_Nm"]
    off = max(abs(w["stall_torque_Nm"] / stall - 1) for w in line["windows"] if w["t0"] not in (0.0, 16.0))
    return 100 * off, stall


def _preset_drive(cont: dict, v: dict) -> tuple:
    """rig-calibrated's ``u0 = N K V / R`` and ``c_m = N^2 K^2 / R``, and the digits they share with the line."""
    m = cont["model"]
    nk = m["gear_ratio"] * m["torque_constant"]
    u0, cm = nk * m["voltage"] / m["armature_resistance"], nk**2 / m["armature_resistance"]
    line = v["drive_line"]
    pairs = ((u0, line["stall_torque_Nm"]), (cm, line["damping_Nms_per_rad"]))
    digits = max(n for n in range(1, 6) if all(f"{a:.{n}g}" == f"{b:.{n}g}" for a, b in pairs))
    return NUMBERS[digits], u0, cm


def _stick_to_stall(v: dict) -> float:
    """The time from the long stick's start to the stall's (the top stopping too)."""
    return v["whole_record"]["stalls"]["measured"][0][0] - v["whole_record"]["long_sticks"]["measured"][0][0]


def _power_replay(r: dict) -> tuple:
    """The power law's replay against the logarithmic memory's: each block's held-out cost ratio, lowest and highest."""
    power, log = (
        next(law for law in r["laws"] if law["law"] == n) for n in ("generalised-wob-power", "exponential-wob-ageing")
    )
    ratios = [b / a for a, b in zip(power["heldout_cost_per_fold"], log["heldout_cost_per_fold"])]
    _check(min(ratios) > 1.0, ratios)  # "each held-out block better"
    return min(ratios), max(ratios)


def _best_before(feed: str, *runs: dict) -> int:
    """The most held-out windows a cross-validation fed the WOB ``feed`` way met before the power-law memory."""
    fed = [
        r for r in runs if f"--wob {feed}" in r["provenance"]["command"] and "power" not in r["provenance"]["command"]
    ]
    return max(s["heldout_met"] for r in fed for s in r["structures"].values())


def _power_folds(*runs: dict) -> tuple:
    """The power-law fits' 0-12 s fold: its stick fractions and the rig's; each fold's growth with age, the rig's."""
    folds = [f for r in runs for f in r["structures"]["drive+bit"]["folds"]]
    first = [w for f in folds if f["predict_s"][0] == 0.0 for w in f["windows"]]
    grown = [f["age"]["predicted"]["age_exponent"] for f in folds]
    rig = [f["age"]["measured"]["age_exponent"] for f in folds]
    return (
        _span([w["predicted"]["stick_fraction"] for w in first], ".2f"),
        _span([w["measured"]["stick_fraction"] for w in first], ".2f"),
        min(grown),
        max(grown),
        min(rig),
        max(rig),
    )


def _power_validate(m: dict, h: dict) -> tuple:
    """The power-law fit run free: windows met fed the WOB, its stall margin and the rig's stall, windows met held."""
    first = _margin(m)
    (a, b), *_ = first["stalls"]
    return (_met(m), 100 * (first["scale"] - 1), a, b - a, *_stall(m), NUMBERS[_met(h)])


def _age_wide_held(r: dict) -> tuple:
    """The wide-memory held fit: folds whose fits stick too seldom to regress, the others' growth, windows met."""
    entry = r["structures"]["drive+bit"]
    grown = [f["age"]["predicted"] for f in entry["folds"]]
    assert entry["in_sample"]["age"]["predicted"] is None, "the whole record's fit now sticks enough to regress"
    ins = entry["in_sample"]["met"]
    return (
        NUMBERS[sum(g is None for g in grown)].capitalize(),
        *(g["age_exponent"] for g in grown if g is not None),
        entry["heldout_met"],
        NUMBERS[ins] if ins == 0 else ins,
    )


def _long(v: dict) -> dict:
    (long,) = _breakaway(v)["long"]
    return long


def _saturating_replay(c: dict) -> tuple:
    assert "--no-cv" in c["provenance"]["command"] and c["selected_law"] == "generalised-wob-saturating"
    w = _window(c["replay_in_sample"], 16.0)
    return w["predicted"]["longest_stick_s"], w["measured"]["longest_stick_s"]


def _saturating_memory(c: dict) -> tuple:
    p = c["model"]["parameters"]
    coulomb = _check(p["mu_cb"] < 0.01 * p["mu_sb"], "near 0")
    saturated = p["mu_sb"] + p["contact_ageing"]
    return p["mu_sb"], saturated, p["contact_ageing"], p["ageing_time"], p["memory_slip"], coulomb


def _memoryless_margin(v: dict) -> tuple:
    first = _margin(v)
    (a, b), (ra, length) = first["stalls"][0], _stall(v)
    _check(abs(a - ra) < 0.5, (a, ra))  # "stalls where the rig did"
    return _share(first["scale"] - 1), "shorter" if b - a < length else "longer"


def _median_folds(held: dict, median: dict, v: dict) -> tuple:
    """``--wob median``'s folds against held's: the 0-12 s fold's misses, the 28-32 s period, the lowest window."""
    med, hold = _structure(median), _structure(held)
    first = med["folds"][0]
    assert first["predict_s"] == [0.0, 12.0]
    short = {name: [w for w in _fold_windows(s) if w["t0"] == 28.0][0] for name, s in (("held", hold), ("median", med))}
    for w in short.values():  # "the short period is met, as held"
        _check(abs(w["predicted"]["period_s"] / w["measured"]["period_s"] - 1) <= 0.10, w)
    lowest = min(v["windows"], key=lambda w: w["wob_N"])
    (stall_window,) = [w for w in _fold_windows(med) if w["t0"] == lowest["t0"]]
    longest = _check(stall_window["predicted"]["longest_stick_s"] < 1.0, stall_window["predicted"]["longest_stick_s"])
    return (
        _count(first["met"]),
        _span([w["predicted"]["stick_fraction"] for w in first["windows"]], ".2f"),
        _span([w["measured"]["stick_fraction"] for w in first["windows"]], ".2f"),
        _label(lowest),
        lowest["wob_N"],
        longest,
    )


def _best_heldout(*runs: dict) -> tuple:
    met: dict[str, int] = {}
    for r in runs:  # a structure's best file (several files cross-validate one structure, fed other WOBs)
        for name, s in r["structures"].items():
            met[name] = max(met.get(name, 0), s["heldout_met"])
    best = max(met.values())
    return best, ", ".join(f"`{name}`" for name in sorted(met) if met[name] == best)


def _a_fifth_away(v: dict) -> str:
    first = _margin(v)
    _check(abs(first["stalls"][0][0] - _stall(v)[0]) < 0.5, first)  # "at the rig's moment"
    return _share(first["scale"] - 1)


def _top_friction(v: dict) -> tuple:
    torque, line = _long(v)["torque_Nm"], v["drive_line"]
    over, damping = torque - line["stall_torque_Nm"], line["damping_Nms_per_rad"]
    return torque, over, over / damping, over, damping


def _approach(v: dict) -> tuple:
    regular, long = _breakaway(v)["regular"], _long(v)
    return long["approach_wob_N"], regular["count"], regular["approach_wob_max_N"], regular["wob_p95_N"]


def _beyond(v: dict) -> tuple:
    regular, long = _breakaway(v)["regular"], _long(v)
    ratio, e = long["approach_wob_N"] / regular["approach_wob_max_N"], regular["wob_exponent"]
    return 100 * (ratio - 1), long["approach_wob_N"], regular["approach_wob_max_N"], e, 100 * (ratio**e - 1)


def _cycles_without_sticking(v: dict) -> tuple:
    """The share of the 0-4 s window's cycles (at the next window's period) in which the bit does not stick."""
    first = v["windows"][0]
    cycles = (first["t1"] - first["t0"]) / v["windows"][1]["measured"]["period_s"]
    share = Fraction(1 - first["measured"]["n_sticks"] / cycles).limit_denominator(3)
    return NUMBERS[share.numerator], NUMBERS[share.denominator]


def _knife_edge(*runs: dict) -> str:
    """The 0-4 s window's held-out stick fraction, over every cross-validation with folds."""
    sticks = [
        w["predicted"]["stick_fraction"]
        for r in runs
        for s in r["structures"].values()
        for w in _fold_windows(s)
        if w["t0"] == 0.0
    ]
    assert len(sticks) >= 5
    return _span(sticks, ".2f")


def _per_kn(v: dict) -> tuple:
    per = {w["t0"]: 1000 * w["slip_torque_Nm"] / w["wob_median_N"] for w in v["wob_answer"]["windows"]}
    stick = {w["t0"]: w["measured"]["stick_fraction"] for w in v["windows"]}
    period = {w["t0"]: w["measured"]["period_s"] for w in v["windows"]}
    return (
        _span(list(per.values()), ".2f"),
        per[0.0],
        per[8.0],
        stick[0.0],
        stick[8.0],
        per[28.0],
        per[4.0],
        per[12.0],
        period[4.0],
        period[12.0],
    )


def _memory_form(preset_cv: dict, delayed_cv: dict, preset: dict, delayed: dict) -> tuple:
    _check(preset_cv["wob"] == delayed_cv["wob"] == "held", "held")
    met = _same(_structure(preset_cv)["heldout_met"], _structure(delayed_cv)["heldout_met"])
    return met, _same(*(_share(_margin(r)["scale"] - 1) for r in (preset, delayed)))


def _onset_top(v: dict) -> int:
    (top,) = {w["predicted"]["top_speed_mean"] for w in v["windows"]}
    return math.ceil(100 * max(abs(top / w["measured"]["top_speed_mean"] - 1) for w in _regular(v)))


def _onset_response(d0: dict, d11: dict, p0: dict, p11: dict, d05: dict) -> tuple:
    sticks = [_whole_stick(r) for r in (d0, d11, p0, p11)]
    word = "softens" if sticks[1] / sticks[0] < sticks[3] / sticks[2] else "sharpens"
    whole = d05["whole_record"]
    off = abs(whole["predicted"]["period_s"] / whole["measured"]["period_s"] - 1)
    return word, *sticks, "not enough" if off > 0.1 else "enough"


def _limit_share(v: dict, cont: dict) -> float:
    limit = float(re.search(r"--set current_limit=([\d.]+)", v["provenance"]["command"])[1])
    return limit / (cont["model"]["voltage"] / cont["model"]["armature_resistance"])


def _limit_stalls(preset: dict, onset: dict) -> tuple:
    first, later = _margin(preset), _margin(onset)
    _check(first["scale"] == 1.0, first)  # "at its own friction"
    (a, b), (c, d) = first["stalls"][0], later["stalls"][0]
    return a, b - a, *_stall(preset), 100 * (later["scale"] - 1), c, d - c


def _limit_cv(limited: dict, preset: dict) -> tuple:
    lim, pre = limited["structures"]["drive+bit+limit"], preset["structures"]["drive+bit"]
    more = [_label(w) for w, p in zip(_fold_windows(lim), _fold_windows(pre)) if w["ok"] and not p["ok"]]
    shares = [f["values"]["limit_share"] for f in lim["folds"]]
    return (
        lim["heldout_met"],
        NUMBERS[_check(len(more) == lim["heldout_met"] - pre["heldout_met"], len(more))],
        ", ".join(more),
        f"{min(shares):.3g}",
        f"{max(shares):.3g}",
        lim["in_sample"]["values"]["limit_share"],
    )


# --- free_run_results.md ------------------------------------------------------------------------------------


def _jb_flat(replay: dict, *held: dict) -> tuple:
    best = _law_cost(replay)
    ratios = {re.search(r"--hold J_b=(\S+)", r["provenance"]["command"])[1]: _law_cost(r) / best for r in held}
    within = max((jb for jb, ratio in ratios.items() if ratio < 1.01), key=float)
    return within, 100 * (ratios[within] - 1)


def _preset_margin(v: dict) -> tuple:
    first, (ra, length) = _margin(v), _stall(v)
    (a, b) = first["stalls"][0]
    share = _share(first["scale"] - 1)
    return share, a, b - a, ra, length, share


def _top_fast(v: dict) -> tuple:
    (top,) = {w["predicted"]["top_speed_mean"] for w in v["windows"]}
    fast = [100 * (top / w["measured"]["top_speed_mean"] - 1) for w in v["windows"] if w["t0"] != 16.0]
    return min(fast), max(fast), 100 * v["whole_record"]["top_speed_swing_error"]


def _stays(held: dict, f11: dict) -> tuple:
    (preset,), (more,) = ({w["predicted"]["stick_fraction"] for w in r["windows"]} for r in (held, f11))
    verb = {2: "more than doubles", 3: "more than triples"}[int(more / preset)]
    return _span([w["measured"]["stick_fraction"] for w in _regular(held)], ".2f"), verb


def _onset_cv(delayed: dict, preset: dict) -> tuple:
    d, p = _structure(delayed), _structure(preset)
    misses = _same(_misses(d), _misses(p))
    as_many = _check(d["heldout_met"] == p["heldout_met"], "as many")
    lower = _same(*(f"{p['in_sample'][k] - d['in_sample'][k]:.1f}" for k in ("aic", "bic")))
    higher = "higher" if d["heldout_cost"] > p["heldout_cost"] else "lower"
    return as_many, NUMBERS[len(misses)], *misses, higher, lower


def _softer(delayed: dict, preset: dict) -> tuple:
    d, p = (_structure(r)["in_sample"]["values"] for r in (delayed, preset))
    return (
        "softer" if d["k_b"] < p["k_b"] else "stiffer",
        d["k_b"],
        p["k_b"],
        d["stribeck_exponent"],
        "more" if d["wob_exponent"] > p["wob_exponent"] else "less",
        d["wob_exponent"],
    )


def _ageing_time(run: dict) -> tuple:
    post = run["posterior"]
    a = post["parameters"]["ageing_time"]
    return a["q05"], a["q95"], "on its bound" if "ageing_time" in post["at_bound"] else "off its bounds"


# --- free_run_stall.md --------------------------------------------------------------------------------------


def _first_seven(fit: dict, *before: dict) -> tuple:
    met, most = _met(fit), max(_met(r) for r in before)
    _check(met > most, (met, most))  # "the first"
    missed = [_label(w) for w in fit["windows"] if not w["closed_loop_ok"]]
    _check(len(missed) == 2 and missed[1] == "16–20 s", missed)  # "all but ... and the stall"
    return met, most, missed[0], _label(_check(_window(fit, 28.0)["closed_loop_ok"], _window(fit, 28.0)))


def _cannot_stall(v: dict) -> tuple:
    margin = v["stall_margin"]
    _check(margin["first"] is None, margin["first"])
    return _share(max(r["scale"] for r in margin["runs"]) - 1), SECONDS[margin["at_least_s"]]


def _limit_stall(v: dict) -> tuple:
    (a, length), (ra, rlength) = _stall(v, "predicted"), _stall(v)
    _check(ra - a < 0.5, ra - a)  # "its onset within the moonshot's 0.5 s"
    return ra - a, length - rlength, _check(length >= 1.0, "a second")


def _limit_held(limited: dict, plain: dict) -> tuple:
    first = _margin(limited)
    _check(not first["released"][0], first)  # "stalls it for good"
    return 100 * (first["scale"] - 1), _share(_margin(plain)["scale"] - 1)


def _keeps(limited: dict, plain: dict) -> tuple:
    return _same(_met(limited), _met(plain)), 100 * (_margin(limited)["scale"] - 1)


def _fold_shares(limited: dict, preset: dict) -> tuple:
    lim, pre = limited["structures"]["drive+bit+limit"], preset["structures"]["drive+bit"]
    shares = [f"{s:.3g}" for s in sorted(f["values"]["limit_share"] for f in lim["folds"])]
    more = [_label(w) for w, p in zip(_fold_windows(lim), _fold_windows(pre)) if w["ok"] and not p["ok"]]
    return (
        ", ".join(shares[:-1]) + " and " + shares[-1],
        NUMBERS[len(more)],
        ", ".join(more),
        lim["in_sample"]["aic"] - pre["in_sample"]["aic"],
        lim["in_sample"]["bic"] - pre["in_sample"]["bic"],
    )


def _delayed_limit(v: dict, limited: dict, plain: dict) -> tuple:
    s, without = _structure(limited)["in_sample"], _structure(plain)["in_sample"]
    return _met(v), s["values"]["limit_share"], 100 * (_margin(v)["scale"] - 1), s["aic"] - without["aic"]


def _nearest(v: dict) -> tuple:
    first = _margin(v)
    (a, b) = first["stalls"][0]
    return _met(v), 100 * (first["scale"] - 1), a, b - a, *_stall(v)


def _doubles(*runs: dict) -> str:
    """Each (run, the same with a tenth more friction) pair: how many times its stick fraction, at the least."""
    pairs = list(zip(runs[::2], runs[1::2]))
    times = min(_whole_stick(more) / _whole_stick(run) for run, more in pairs)
    return {2: "double", 3: "triple"}[int(times)]


def _points(cont: dict) -> dict[str, dict]:
    return {p["label"]: p for p in cont["special_points"]}


def _hopf(cont: dict) -> tuple:
    l1 = _points(cont)["H"]["lyapunov_coefficient"]
    return ("subcritical", "positive") if l1 > 0 else ("supercritical", "negative")


def _fold_back(cont: dict) -> str:
    p = _points(cont)
    return _check(abs(p["F-smooth"]["wob"] - p["GR-SL"]["wob"]) < 1.0, "almost the same")


def _just_above(cont: dict) -> str:
    return _check(0 < cont["model"]["wob"] / _points(cont)["GR-SL"]["wob"] - 1 < 0.05, "just above")


def _less_friction(v: dict, cont: dict) -> tuple:
    sets = dict(re.findall(r"--set (\w+)=(\S+)", v["provenance"]["command"]))
    factor = _same(*(round(float(sets[k]) / cont["model"][k], 4) for k in ("mu_sb", "mu_cb", "contact_ageing")))
    # "it turns at a constant speed and does not stick at all"
    still = all(
        w["predicted"]["stick_fraction"] == 0 and w["predicted"]["top_speed_swing"] < 1e-6 for w in v["windows"]
    )
    _check(still, v["windows"])
    return 100 * (1 - factor), factor


# --- calibration_results.md and calibration_memory.md -------------------------------------------------------


def _heldout(result: dict) -> list[dict]:
    return [w for fold in result["cross_validation"] for w in fold["windows"]]


def _err(w: dict, key: str) -> float:
    return w["errors"][key]["error"]


def _loses(run: dict) -> str:
    laws = {law["law"]: law for law in run["laws"]}
    wob, exp = (laws[n]["heldout_cost_per_fold"] for n in ("exponential-wob", "exponential"))
    (i,) = [i for i, (x, y) in enumerate(zip(wob, exp)) if x > y]
    a, b = run["cross_validation_blocks_s"][i]
    _check(a <= 16.0 < b, (a, b))  # "the long stick's"
    return f"{a:.0f}–{b:.0f} s"


def _period_misses(run: dict) -> tuple:
    misses = [w for w in _heldout(run) if _err(w, "period_s") > 0.05]
    irregular = [_label(w) for w in misses if w["t0"] != 16.0]
    _check(len(misses) == len(irregular) + 1, misses)  # "... and the long stick's"
    return NUMBERS[len(irregular)], *irregular


def _worst(run: dict) -> tuple:
    worst = sorted(_heldout(run), key=lambda w: _err(w, "stick_fraction"))[-2:]
    return tuple(_label(w) for w in sorted(worst, key=lambda w: w["t0"]))


def _within(memory: dict, plain: dict) -> tuple:
    def counts(run: dict) -> tuple[int, int]:
        ws = _heldout(run)
        return sum(_err(w, "stick_fraction") <= 0.03 for w in ws), sum(_err(w, "tob_p5") <= 0.1 for w in ws)

    return _same(counts(memory), counts(plain))  # "as before"


def _memory_met(memory: dict, plain: dict) -> tuple:
    met = [w for w in memory["windows"] if w["closed_loop_ok"]]
    return len(met), NUMBERS[_met(plain) - len(met)], _ranges(met)


def _no_sticking(cont: dict) -> tuple:
    (stick,) = [b for b in cont["branches"] if b["kind"] == "equilibrium-stick"]
    _check(stick["n_points"] == 0 and "BEB" not in _points(cont), stick)
    return cont["range"][1], cont["model"]["wob_exponent"]


def _settled_at(cont: dict) -> str:
    (at,) = [m[1] for w in cont["warnings"] if (m := re.search(r"settled simulation at ([\d.]+)", w))]
    return at


Row = tuple[str, tuple[str, ...], Callable[..., Any], str]

ROWS: dict[str, Row] = {
    # free_run.md
    "free-stall-after-stick": (
        "free_run.md",
        (CL,),
        lambda v: (_stick_to_stall(v),),
        "The record's one long stick is a stall: {:.2f} s after the bit sticks the top stops too",
    ),
    "free-drive-line-per-window": (
        "free_run.md",
        (CL,),
        _drive_line_within,
        "reads the line's stall torque window by window: within {:.1f} % of {:.2f} N m in every regular window",
    ),
    "free-preset-drive": (
        "free_run.md",
        ("continuation-rig-calibrated", CL),
        _preset_drive,
        "is this line to {} digits (`u0` {:.3f} N m, `c_m` {:.4f} N m s/rad)",
    ),
    "free-stall-over-line": (
        "free_run.md",
        (CL,),
        lambda v: (v["drive_line"]["stalls"][0]["over_line"],),
        "and the stall holds {:.3f} N m more",
    ),
    "free-regular-stick-median": (
        "free_run.md",
        (CL,),
        lambda v: (1000 * _breakaway(v)["regular"]["duration_median_s"],),
        "(read at 50 Hz: a regular stick lasts {:.0f} ms at the median",
    ),
    "free-age-growth": (
        "free_run.md",
        (CL,),
        lambda v: (
            _breakaway(v)["regular"]["age"]["age_exponent"],
            _breakaway(v)["regular"]["age"]["age_exponent_se"],
            round(100 * (2 ** _breakaway(v)["regular"]["age"]["age_exponent"] - 1)),
            _breakaway(v)["regular"]["age"]["age_exponent"],
        ),
        "The rig's regular sticks give `d^{:.3f} +- {:.3f}`: those that last longer break away "
        "higher, a stick twice as long by {} % (`2^{:.3f}`).",
    ),
    "free-age-memoryless": (
        "free_run.md",
        (CL,),
        lambda v: (v["whole_record"]["breakaway"]["predicted"]["regular"]["age"]["age_exponent"],),
        "`rig-calibrated`, run free, gives `d^{:.3f}`",
    ),
    "free-age-at-the-stall": (
        "free_run.md",
        (CL,),
        lambda v: (_long(v)["peak_s"], _long(v)["age_line_torque_Nm"], _long(v)["torque_Nm"]),
        "{:.2f} s after it stuck, where its torque peaked, {:.2f} N m at its WOB, against the {:.2f} N m the drive "
        "put on it:",
    ),
    "free-age-memory-fits": (
        "free_run.md",
        ("validate-rig-calibrated-memory-closed-loop", "validate-free-measured"),
        lambda m, f: (
            m["whole_record"]["breakaway"]["predicted"]["regular"]["age"]["age_exponent"],
            f["whole_record"]["breakaway"]["predicted"]["regular"]["age"]["age_exponent"],
        ),
        "grow by `d^{:.3f}` (`rig-calibrated-memory`, "
        "`results/validate-rig-calibrated-memory-closed-loop.json`) and `d^{:.3f}`",
    ),
    "stall-age-folds": (
        "free_run_stall.md",
        ("free-run-age-measured",),
        lambda r: (
            tuple(f["age"]["measured"]["age_exponent"] for f in r["structures"]["drive+bit"]["folds"])
            + tuple(f["age"]["predicted"]["age_exponent"] for f in r["structures"]["drive+bit"]["folds"])
            + (
                r["structures"]["drive+bit"]["in_sample"]["age"]["predicted"]["age_exponent"],
                r["structures"]["drive+bit"]["heldout_met"],
                r["structures"]["drive+bit"]["in_sample"]["met"],
            )
        ),
        "break away as `d^{:.3f}`, `d^{:.3f}` and `d^{:.3f}`. The growth is a property of the rig, not of one "
        "block, and the block that holds the stall is not needed to see it. The fits do not reach it: their free "
        "runs grow the break-away by `d^{:.3f}`, `d^{:.3f}` and `d^{:.3f}` (the whole record's fit `d^{:.3f}`), "
        "and fed the record's WOB they meet {} of the 9 held-out windows ({} of 9 in sample).",
    ),
    "stall-age-wide-held": (
        "free_run_stall.md",
        ("free-run-age10-held",),
        _age_wide_held,
        "{} of the three folds' fits and the whole record's stick too seldom to regress; the other two grow by "
        "`d^{:.3f}` and `d^{:.3f}`. They meet {} of the 9 held-out windows and {} in sample",
    ),
    "power-twice-as-long": (
        "free_run_power.md",
        (CL,),
        lambda v: (
            100 * (2 ** _breakaway(v)["regular"]["age"]["age_exponent"] - 1),
            _breakaway(v)["regular"]["age"]["age_exponent"],
        ),
        "a stick twice as long breaks away about {:.0f} % higher (`T_b ~ d^{:.3f}`,",
    ),
    "power-replay": (
        "free_run_power.md",
        ("calibrate-power-replay",),
        _power_replay,
        "its held-out cost {:.2f} to {:.2f} times lower per block",
    ),
    "power-replay-bounds": (
        "free_run_power.md",
        ("calibrate-power-replay",),
        lambda r: tuple(
            next(law for law in r["laws"] if law["law"] == "generalised-wob-power")["values"][k]
            for k in ("ageing_exponent", "J_b")
        ),
        "Its exponent runs to the prior's end (`p` {:.2f}) and the bit's inertia to its own (`J_b` {:.1e})",
    ),
    "power-cv": (
        "free_run_power.md",
        ("free-run-power-measured",),
        lambda r: (
            r["structures"]["drive+bit"]["heldout_met"],
            *(f["met"] for f in r["structures"]["drive+bit"]["folds"]),
        ),
        "The replay's start meets {} of the 9 held-out windows fed the record's WOB ({} / {} / {} per fold)",
    ),
    "power-cv-before": (
        "free_run_power.md",
        FREE_RUNS,
        lambda *runs: _best_before("measured", *runs),
        "more than any cross-validation before it fed that way ({} of 9 at best,",
    ),
    "power-folds": (
        "free_run_power.md",
        ("free-run-power-measured", "free-run-power-onset-measured"),
        _power_folds,
        "The 0–12 s fold, fitted on the later seconds, sticks {} of the time where the rig sticks {}. No fold stalls, "
        "and none ages as the rig does: the folds' free runs grow their break-away by `d^{:.3f}` to `d^{:.3f}`, the "
        "rig by `d^{:.3f}` to `d^{:.3f}`.",
    ),
    "power-held": (
        "free_run_power.md",
        ("free-run-power-held", *FREE_RUNS),
        lambda h, *runs: (
            h["structures"]["drive+bit"]["heldout_met"],
            _best_before("held", *runs),
            # a fold's -0.0002 is the page's 0.000 (round, then + 0.0 drops the sign of a -0.0)
            round(min(f["age"]["predicted"]["age_exponent"] for f in h["structures"]["drive+bit"]["folds"]), 3) + 0.0,
            max(f["age"]["predicted"]["age_exponent"] for f in h["structures"]["drive+bit"]["folds"]),
        ),
        "Held, the power law meets {} of 9 too, fewer than the {} of 9 the current-limited drive met held "
        "([free_run_stall.md](free_run_stall.md)), and its fits give the memory up: their free runs grow the "
        "break-away by `d^{:.3f}` to `d^{:.3f}`.",
    ),
    "power-validate": (
        "free_run_power.md",
        ("validate-free-power-replay-measured", "validate-free-power-replay-held"),
        _power_validate,
        "Fed the record's WOB it meets {} of 9 windows and stalls with {:.0f} % more friction, at {:.2f} s for "
        "{:.2f} s (the rig: {:.2f} s, {:.2f} s). With the WOB held it meets {}:",
    ),
    "free-sticks-at-its-wob": (
        "free_run.md",
        (CL,),
        lambda v: (NUMBERS[_long(v)["regular_at_wob"]], _long(v)["regular_at_wob_max_Nm"], _long(v)["torque_Nm"]),
        "at its WOB or more, {} regular sticks broke away at {:.2f} N m at most, and the stall held {:.2f} N m",
    ),
    "free-age": (
        "free_run.md",
        (CL,),
        lambda v: (1000 * _breakaway(v)["regular"]["duration_median_s"], _stick_to_stall(v), _long(v)["torque_Nm"]),
        "regular sticks last {:.0f} ms; {:.2f} s after the stall's bit stuck, it held {:.2f} N m",
    ),
    "free-through-the-stall": (
        "free_run.md",
        (CL,),
        lambda v: (_long(v)["torque_Nm"], _long(v)["wob_N"], _stall(v)[1]),
        "through the stall the bit holds up to {:.2f} N m (at {:.0f} N) for {:.1f} s;",
    ),
    "free-breaks-free": (
        "free_run.md",
        (CL,),
        lambda v: (_long(v)["duration_s"],),
        "it breaks free at a lower torque, as the WOB falls, {:.1f} s after it stuck.",
    ),
    "free-growing-memory": (
        "free_run.md",
        (CL,),
        lambda v: (_long(v)["torque_Nm"], _stick_to_stall(v), _long(v)["duration_s"]),
        "cannot hold {:.2f} N m at {:.2f} s and let go at less after {:.1f} s",
    ),
    "free-levelling-memory": (
        "free_run.md",
        (CL,),
        lambda v: (_breakaway(v)["regular"]["wob_exponent"], _stick_to_stall(v)),
        "sticks' line (`T_b ~ W^{:.2f}`) says. A memory that **levels off** within about {:.2f} s can",
    ),
    "free-saturating-replay": (
        "free_run.md",
        ("calibrate-saturating-replay",),
        _saturating_replay,
        "its replay holds the record's long stick for {:.2f} s (the rig: {:.2f} s)",
    ),
    "free-saturating-memory": (
        "free_run.md",
        ("calibrate-saturating-replay",),
        _saturating_memory,
        "a fresh contact's `mu_sb` {:.3f} rises to {:.2f} at saturation (`b` {:.3f}, `theta_c` {:.3f} s, "
        "`D_c` {:.2f} rad), and the Coulomb coefficient is {}",
    ),
    "free-onset-regular-stick": (
        "free_run.md",
        (CL,),
        lambda v: (1000 * _breakaway(v)["regular"]["duration_median_s"],),
        "a regular stick ({:.0f} ms at the median, above) breaks away",
    ),
    "free-memoryless-margin": (
        "free_run.md",
        (CL,),
        _memoryless_margin,
        "The memoryless rig needs {} more friction everywhere to stall, and then stalls where the rig did, "
        "for a {} time",
    ),
    "free-wob-on-torque": (
        "free_run.md",
        (REPLAY,),
        lambda v: (min(r := [w["r_torque"] for w in v["wob_answer"]["windows"]]), max(r)),
        "(`validate`'s WOB table: r = {:+.2f} to {:+.2f} with the torque per window)",
    ),
    "free-cycle": (
        "free_run.md",
        (REPLAY,),
        lambda v: (v["whole_record"]["measured"]["period_s"],),
        "the response follows each {:.2f} s cycle",
    ),
    "free-at-best": (
        "free_run.md",
        FREE_RUNS,
        _best_heldout,
        "{} of 9 held-out windows at best ({}), no stall as fitted",
    ),
    "free-a-fifth-away": (
        "free_run.md",
        (MEASURED,),
        lambda v: (_a_fifth_away(v),),
        "**The stall is {} of friction away**, at the rig's moment",
    ),
    "free-sticks-fitted-on": (
        "free_run.md",
        (HELD,),
        lambda v: (_span([w["measured"]["longest_stick_s"] for w in v["windows"] if w["t0"] != 16.0], ".2f"),),
        "is fitted on sticks of {} s, which see only its start",
    ),
    "free-top-friction": (
        "free_run.md",
        (CL,),
        _top_friction,
        "at its start the stall holds {:.2f} N m, {:.2f} N m above the drive line's stall torque, while the top "
        "stands still; a DC drive alone, pushed back that hard, would turn back at about {:.0f} rad/s "
        "({:.2f} / {:.4f})",
    ),
    "free-approach": (
        "free_run.md",
        (CL,),
        _approach,
        "The slip that led into it bore {:.0f} N (the mean of the 0.25 s before the bit stuck, the last line of "
        "`validate`'s break-away report above); none of the {} regular sticks began above {:.0f} N. The WOB at "
        "which regular sticks broke away reaches {:.0f} N only because",
    ),
    "free-beyond": (
        "free_run.md",
        (CL,),
        _beyond,
        "So the stall lies {:.0f} % beyond every WOB a regular stick began at. A fold fitted on the other blocks "
        "has to extrapolate the break-away to it, and the regular sticks' own line gives only "
        "`({:.0f}/{:.0f})^{:.2f}`, {:.0f} % more.",
    ),
    "free-knife-edge-cycles": (
        "free_run.md",
        (HELD,),
        _cycles_without_sticking,
        "in {} of every {} cycles the rig's bit slows to just above the stuck threshold without sticking",
    ),
    "free-knife-edge-fits": (
        "free_run.md",
        FREE_RUNS,
        lambda *runs: (_knife_edge(*(r for r in runs if any(s["folds"] for s in r["structures"].values()))),),
        "where every fit's held-out prediction sticks {} of the time",
    ),
    "free-28-32-period": (
        "free_run.md",
        (REPLAY,),
        lambda v: (
            _window(v, 28.0)["measured"]["period_s"],
            _span([_window(v, t)["measured"]["period_s"] for t in (24.0, 32.0)], ".2f"),
        ),
        "**The 28–32 s window's period**, {:.3f} s against {} s around it",
    ),
    "free-drive-line-regular": (
        "free_run.md",
        (CL,),
        lambda v: (
            _span([w["stall_torque_Nm"] for w in v["drive_line"]["windows"] if w["t0"] not in (0.0, 16.0)], ".2f"),
        ),
        "(above: {} N m in the regular windows)",
    ),
    "free-friction-per-kn": (
        "free_run.md",
        (REPLAY,),
        _per_kn,
        "(its WOB table, last column: {} N m/kN). Neither lines up with the two windows every fold misses: "
        "0–4 s ({:.2f}) and 8–12 s ({:.2f}) slip at the same friction level per WOB, and stick {:.2f} and {:.2f} "
        "of the time; 28–32 s ({:.2f}, the short period) lies between 4–8 s and 12–16 s ({:.2f}, {:.2f}), whose "
        "periods are {:.3f} and {:.3f} s.",
    ),
    "free-fed-the-wob": (
        "free_run.md",
        (MEASURED, DELAYED_MEASURED),
        lambda preset, onset: (_met(preset), _count(_met(onset))),
        "(the preset meets {} of 9, the memory with an onset {})",
    ),
    "free-memory-form": (
        "free_run.md",
        ("free-run-saturating-held", "free-run-delayed", MEASURED, DELAYED_MEASURED),
        _memory_form,
        "A fast saturating memory (the preset) and one with an onset (`generalised-wob-delayed`) both meet {} of "
        "the 9 held-out windows held, and both stall only from {} more friction",
    ),
    "free-onset-top": (
        "free_run.md",
        (DELAYED_HELD,),
        lambda v: (_onset_top(v),),
        "The onset brings the top's mean speed to within {} % of the rig's in every regular window",
    ),
    "free-onset-response": (
        "free_run.md",
        (DELAYED_HELD, f"{DELAYED_HELD}-friction-1.1", HELD, F11, f"{DELAYED_HELD}-friction-1.05"),
        _onset_response,
        "and {} the stick fraction's response to the friction (a tenth more takes it from {:.3f} to {:.3f} over "
        "the record, the preset's from {:.3f} to {:.3f}), {} to keep the period within 10 % at 5 % more",
    ),
    "free-onset-fed-the-wob": (
        "free_run.md",
        ("free-run-delayed-measured",),
        lambda r: (_structure(r)["in_sample"]["met"], _structure(r)["heldout_met"]),
        "the memory with an onset meets {} of 9 windows in sample that way (the first fit to), by hardly "
        "answering the WOB, and {} of 9 held out",
    ),
    "free-limit-share": (
        "free_run.md",
        ("validate-free-limit-measured", "continuation-rig-calibrated-free"),
        lambda v, cont: (_limit_share(v, cont),),
        "({:.2f} of it on the preset, by hand on the fit fed the record's WOB)",
    ),
    "free-limit-stalls": (
        "free_run.md",
        ("validate-free-limit-measured", f"{FM}-limit"),
        _limit_stalls,
        "the preset at its own friction ({:.2f} s for {:.2f} s; the rig {:.2f} s for {:.2f} s), the memory with "
        "an onset from {:.1f} % more ({:.2f} s for {:.2f} s)",
    ),
    "free-limit-torque": (
        "free_run.md",
        ("validate-free-limit-measured",),
        lambda v: tuple(v["whole_record"]["stall_loads"][s][0]["torque_Nm"] for s in ("predicted", "measured")),
        "It holds the limit's torque in the stall ({:.2f} N m against the rig's {:.2f})",
    ),
    "free-limit-cv": (
        "free_run.md",
        ("free-run-limit", "free-run-saturating-held"),
        _limit_cv,
        "`drive+bit+limit` meets {} of 9 held-out windows ({} more than the preset, the {} period), but its folds "
        "fit shares of {}–{} of the stall current, no limit, and the whole-record fit's {:.2f} acts only",
    ),
    # free_run_results.md
    "results-jb-flat": (
        "free_run_results.md",
        ("calibrate-saturating-replay", *(f"calibrate-hold-jb-{jb}" for jb in ("3e-5", "1e-4", "3.1e-4", "1e-3"))),
        _jb_flat,
        "The cost is flat to {} ({:.1f} %), so `J_b` is held there, the largest value within 1 % of the optimum.",
    ),
    "results-preset-margin": (
        "free_run_results.md",
        (MEASURED,),
        _preset_margin,
        "But fed the record's own WOB with {} more friction, it stalls at {:.2f} s for {:.2f} s and lets go: the "
        "rig stalls at {:.2f} s for {:.2f} s. A stall at the rig's moment and of about its length is {} of "
        "friction away.",
    ),
    "results-top-fast": (
        "free_run_results.md",
        (HELD,),
        _top_fast,
        "): {:.0f}–{:.0f} % fast at the same voltage, with the swing within {:.0f} %",
    ),
    "results-stays": (
        "free_run_results.md",
        (HELD, F11),
        _stays,
        "and its stick fraction stays at {} in every regular window. A model whose stick fraction {} for a tenth "
        "more friction",
    ),
    "results-stall-needs": (
        "free_run_results.md",
        (MEASURED, F11),
        lambda m, f11: (_share(_margin(m)["scale"] - 1), "every window" if _met(f11) == 0 else f"{_met(f11)}"),
        "and its stall (the stall margin above) needs {} more friction, where a tenth more already loses {} held",
    ),
    "results-ageing-time": (
        "free_run_results.md",
        ("free-run-posterior",),
        _ageing_time,
        "(`ageing_time` {:.3f}–{:.3f} s, {})",
    ),
    "results-onset-cv": (
        "free_run_results.md",
        ("free-run-delayed", "free-run-saturating-held"),
        _onset_cv,
        "It meets {} held-out windows as the preset and misses the same {} ({}, the stall's {}, {}), at a {} "
        "held-out cost; AIC and BIC are {} lower.",
    ),
    "results-onset-fed-the-wob": (
        "free_run_results.md",
        (DELAYED_MEASURED,),
        lambda v: (_count(_met(v)), _share(_margin(v)["scale"] - 1)),
        "Fed the record's WOB it meets {} of the 9 windows, and a stall is {} of friction away",
    ),
    "results-onset-fit": (
        "free_run_results.md",
        ("free-run-delayed", "free-run-saturating-held"),
        _softer,
        "Its whole-record fit turns the shaft {} (`k_b` {:.2f} against the preset's {:.2f} N m/rad), the friction "
        "flatter at low speed (`stribeck_exponent` {:.2f}) and the load {} sensitive to the WOB (`wob_exponent` "
        "{:.2f}, where",
    ),
    # free_run_stall.md
    "stall-first-seven": (
        "free_run_stall.md",
        (f"{FM}-measured", MEASURED, "validate-free-limit-measured", DELAYED_MEASURED),
        _first_seven,
        "Its whole-record fit is the first that meets {} of the 9 windows fed the record's own WOB (no fit before "
        "with a result file met more than {} that way): all but the {} knife edge and the stall, the {} period "
        "among them.",
    ),
    "stall-wob-exponent": (
        "free_run_stall.md",
        ("free-run-delayed-measured",),
        lambda r: (_structure(r)["in_sample"]["values"]["wob_exponent"],),
        "(`wob_exponent` {:.2f}, the preset's",
    ),
    "stall-held-too": (
        "free_run_stall.md",
        (f"{FM}-held",),
        lambda v: (_met(v),),
        "and held it meets {} of 9 too",
    ),
    "stall-median-folds": (
        "free_run_stall.md",
        ("free-run-limit", "free-run-limit-median", HELD),
        _median_folds,
        "Fed the medians, the fold that predicts 0–12 s meets {} of its windows: fitted on 12–36 s, it sticks "
        "{} of the time in 0–12 s against the rig's {}. The 28–32 s window's short period is met, as held. The "
        "{} window's median WOB is the record's lowest ({:.1f} N), and its fold's longest stick there is {:.3f} s, "
        "no stall.",
    ),
    "stall-held-out": (
        "free_run_stall.md",
        ("free-run-delayed-measured",),
        lambda r: (_structure(r)["heldout_met"],),
        "meet {} of the 9 held-out windows (the table at the end of this page)",
    ),
    "stall-cannot-stall": (
        "free_run_stall.md",
        (f"{FM}-measured",),
        _cannot_stall,
        "And it cannot stall: no friction up to {} more stops it for {}.",
    ),
    "stall-limit-stall": (
        "free_run_stall.md",
        ("validate-free-limit-measured",),
        _limit_stall,
        "{:.2f} s before the rig and {:.1f} s longer, a stall of {} or more predicted as one, its onset within the "
        "moonshot's 0.5 s",
    ),
    "stall-limit-held": (
        "free_run_stall.md",
        ("validate-free-limit-held", HELD),
        _limit_held,
        "(held, {:.1f} % more friction stalls it for good; without the limit {})",
    ),
    "stall-keeps-seven": (
        "free_run_stall.md",
        (f"{FM}-limit", f"{FM}-measured"),
        _keeps,
        "keeps its {} of 9 windows and brings a stall to within {:.1f} % of its friction",
    ),
    "stall-fold-shares": (
        "free_run_stall.md",
        ("free-run-limit", "free-run-saturating-held"),
        _fold_shares,
        "the folds fit shares of {} of the stall current (no limit), held no window stalls, and the {} held-out "
        "window it meets more than the preset ({}) comes from its bit side; AIC and BIC are {:.1f} and {:.1f} "
        "higher than the preset's",
    ),
    "stall-delayed-limit": (
        "free_run_stall.md",
        ("validate-free-delayed-limit-measured", "free-run-delayed-limit-measured", "free-run-delayed-measured"),
        _delayed_limit,
        "the fit meets {} of 9 windows with a limit at {:.2f} of the stall current and stalls only from {:.0f} % "
        "more friction, at an AIC {:.0f} higher than the fit without the limit",
    ),
    "stall-nearest": (
        "free_run_stall.md",
        (f"{FM}-limit",),
        _nearest,
        "This is the nearest the free run has come to the headline in sample: {} of 9 windows fed the WOB as the "
        "record has it, and the stall {:.0f} % of friction away, at {:.2f} s for {:.2f} s against the rig's "
        "{:.2f} s for {:.2f} s.",
    ),
    "stall-doubles": (
        "free_run_stall.md",
        (HELD, F11, DELAYED_HELD, f"{DELAYED_HELD}-friction-1.1"),
        lambda *runs: (_doubles(*runs),),
        "where the free-running fits with a friction run (the preset, the memory with an onset) {} their stick "
        "fraction or more for a tenth more friction",
    ),
    "stall-hopf": (
        "free_run_stall.md",
        ("continuation-rig-calibrated-free",),
        _hopf,
        "Constant rotation loses stability at a {} Hopf point (its first Lyapunov coefficient is {})",
    ),
    "stall-fold-back": (
        "free_run_stall.md",
        ("continuation-rig-calibrated-free",),
        lambda cont: (_fold_back(cont),),
        "where the cycles without sticking fold back at {} WOB",
    ),
    "stall-just-above": (
        "free_run_stall.md",
        ("continuation-rig-calibrated-free",),
        lambda cont: (_just_above(cont),),
        "The preset runs at its held WOB, {} that point",
    ),
    "stall-less-friction": (
        "free_run_stall.md",
        ("validate-free-friction-0.95", "continuation-rig-calibrated-free"),
        _less_friction,
        "With the bit's friction {:.0f} % lower (the `validate` run above, the preset's `mu_sb`, `mu_cb` and "
        "`contact_ageing` times {:.2f}) it turns at a constant speed and does not stick at all",
    ),
    "stall-two-cycles-in-three": (
        "free_run_stall.md",
        (HELD,),
        _cycles_without_sticking,
        "in its 0–4 s window, {} cycles in {} slow to just above the stuck threshold without sticking",
    ),
    # calibration_results.md
    "calibration-block-it-loses": (
        "calibration_results.md",
        ("calibrate-rig-calibrated",),
        lambda run: (_loses(run),),
        "The block where it loses is {}, the long stick's.",
    ),
    "calibration-period-misses": (
        "calibration_results.md",
        ("calibrate-rig-calibrated",),
        _period_misses,
        "The misses are the {} windows with irregular sticking (one stick a second at {}, measured period",
    ),
    "calibration-period-misses-last": (
        "calibration_results.md",
        ("calibrate-rig-calibrated",),
        lambda run: (_period_misses(run)[-1],),
        "; and {}) and the long stick's",
    ),
    "calibration-stick-worst": (
        "calibration_results.md",
        ("calibrate-rig-calibrated",),
        _worst,
        "worst at {} and {}, the irregular ones)",
    ),
    "calibration-closed-loop-missed": (
        "calibration_results.md",
        (CL,),
        lambda v: (NUMBERS[len(v["windows"]) - _met(v)],),
        "**Closed loop, {} windows of nine.**",
    ),
    "calibration-closed-loop-met": (
        "calibration_results.md",
        (CL,),
        lambda v: (NUMBERS[_met(v)],),
        "The drive that meets stick fraction and period in {} windows swings the top speed",
    ),
    # calibration_memory.md
    "memory-a-turn": (
        "calibration_memory.md",
        ("calibrate-rig-calibrated-memory",),
        lambda run: (ORDINALS[round(2 * math.pi / run["posterior"]["parameters"]["memory_slip"]["median"])],),
        "about a {} of a turn",
    ),
    "memory-as-before": (
        "calibration_memory.md",
        ("calibrate-rig-calibrated-memory", "calibrate-rig-calibrated"),
        _within,
        "Stick fraction within 0.03 in {} windows of 9 and torque p5 within 10 % in {} of 9, as before.",
    ),
    "memory-closed-loop-met": (
        "calibration_memory.md",
        ("validate-rig-calibrated-memory-closed-loop", CL),
        _memory_met,
        "meets the closed-loop targets in {} windows of 9, {} fewer than the memoryless fit ({})",
    ),
    "memory-f2-below-gr-sl": (
        "calibration_memory.md",
        ("continuation-rig-calibrated-memory",),
        lambda cont: (
            _check(0 < _points(cont)["GR-SL"]["wob"] - _points(cont)["F2"]["wob"] < 1, "a fraction of a newton"),
        ),
        "Between GR-SL (with F2 {} below it) and H",
    ),
    "memory-no-permanent-sticking": (
        "calibration_memory.md",
        ("continuation-rig-calibrated",),
        _no_sticking,
        "There is no permanent sticking up to {:.0f} N: at `alpha = {:.2f}` the break-away torque grows slowly",
    ),
    "memory-settled-at": (
        "calibration_memory.md",
        ("continuation-rig-calibrated",),
        lambda cont: (_settled_at(cont),),
        "the continuation then starts its stick–slip cycles from a run that settles into them (here at {} N)",
    ),
}


@pytest.mark.parametrize(("page", "files", "values", "template"), ROWS.values(), ids=ROWS.keys())
def test_the_page_quotes_the_figure_its_result_file_gives(page, files, values, template):
    """The row's text, with the values its result files give, is on its page."""
    got = values(*(_load(name) for name in files))
    text = template.format(*(got if isinstance(got, tuple) else (got,)))
    assert text in _flat(page), f"{page} should say: {text}"


def test_every_row_reads_committed_result_files():
    """Each row's files are in results/, and every page the rows check is one of the free-run or calibration pages."""
    pages = {"free_run.md", "free_run_results.md", "free_run_stall.md", "calibration_results.md"}
    pages |= {"calibration_memory.md", "free_run_power.md"}
    assert len(FREE_RUNS) >= 5
    for page, files, _, _ in ROWS.values():
        assert page in pages
        assert files and all((ROOT / "results" / f"{name}.json").is_file() for name in files), files
