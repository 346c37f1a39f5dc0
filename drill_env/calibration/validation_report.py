"""``validate``'s report as text, a line each (the CLI prints them).

The per-window table, sticks and stalls, the stall margin, the break-away table, the
record's WOB and its drive line.
"""

from __future__ import annotations

from typing import Any

from drill_env.calibration.metrics import APPROACH_S, SWING_TARGET

__all__ = ["validation_lines"]


def validation_lines(report: dict[str, Any]) -> list[str]:
    """The text of a :func:`~drill_env.calibration.calibrate.validate` report, a line each."""
    lines: list[str] = []
    closed = report["mode"] == "closed-loop"
    keys = ("stick_fraction", "period_s", "bit_speed_p99", "tob_p5", "tob_p95")
    # a free run's top speed is its own: its swing is compared too (a replay's is the record's),
    # and its mean beside it (no target: the drive's operating point at the record's voltage)
    keys += ("top_speed_swing", "top_speed_mean") if closed else ()
    heads = {"top_speed_swing": "top swing", "top_speed_mean": "top mean"}
    sticks = ("n_sticks", "longest_stick_s")
    lines.append(
        f"{'window':9s} "
        + " ".join(f"{heads.get(k, k):>22s}" for k in keys)
        + f" {'NRMSE':>6s} "
        + " ".join(f"{k:>16s}" for k in sticks)
        + ("  closed-loop targets" if closed else "")
    )

    def row(label: str, w: dict) -> str:
        cells = []
        for k in keys:
            m, p = w["measured"][k], w["predicted"][k]
            mark = "" if w["errors"].get(k, {"ok": True})["ok"] else "*"
            cells.append(f"{_fmt(m):>9s}/{_fmt(p):<9s}{mark:>2s}")
        nr = w.get("bit_speed_nrmse")
        extra = [f"{_fmt(w['measured'][k]):>7s}/{_fmt(w['predicted'][k]):<8s}" for k in sticks]
        return (
            f"{label:9s} "
            + " ".join(f"{c:>22s}" for c in cells)
            + f" {'-' if nr is None else f'{nr:.3f}':>6s} "
            + " ".join(f"{c:>16s}" for c in extra)
        ).rstrip()

    for w in report["windows"]:
        verdict = ("  met" if w["closed_loop_ok"] else "  missed") if closed else ""
        lines.append(row(f"{w['t0']:4.0f}-{w['t1']:<4.0f}s", w) + verdict)
    whole = report["whole_record"]
    lines.append(row("record", whole))
    lines.append(
        "(measured/predicted; * outside the target"
        + (
            f"; top swing within {SWING_TARGET * 100:g} %; closed-loop targets: stick fraction within 0.05 and period "
            "within 10 %)"
            if closed
            else ")"
        )
    )
    longs, loads = whole["long_sticks"], whole["long_stick_loads"]
    for side in ("measured", "predicted"):
        lines.append(f"sticks of {longs['at_least_s']:g} s or longer, {side}: {_held_spans(longs[side], loads[side])}")
    # a replay's top speed is the record's, so it has no stalls of its own to report (None)
    stalls, stall_loads = whole["stalls"], whole["stall_loads"]
    for side in ("measured", "predicted"):
        if stalls[side] is None:
            text = "cannot tell (replay imposes the record's top speed; --mode closed-loop runs the model's own)"
        else:
            text = _held_spans(stalls[side], stall_loads[side])
        lines.append(f"stalls of {stalls['at_least_s']:g} s or longer, {side}: {text}")
    if report["stall_margin"] is not None:
        _add_stall_margin(lines, report["stall_margin"])
    for side in ("measured", "predicted"):
        _add_breakaway(lines, side, whole["breakaway"][side])
    _add_wob_answer(lines, report["wob_answer"])
    _add_drive_line(lines, report["drive_line"])
    if "top_speed_swing_error" in whole:
        met = sum(w["closed_loop_ok"] for w in report["windows"])
        lines.append(
            f"closed loop ({report['wob']} WOB): stick fraction within 0.05 and period within 10 % in "
            f"{met} of {len(report['windows'])} windows; top-speed swing error {whole['top_speed_swing_error']:.1%}"
        )
    return lines


def _held_spans(spans: list[list[float]], loads: list[dict]) -> str:
    """Stick or stall phases with the torque and WOB held through each, for ``validate``'s text report."""
    return (
        ", ".join(
            f"{a:.2f}-{b:.2f} s ({b - a:.2f} s; torque {ld['torque_Nm']:.2f} N m at a WOB of {ld['wob_N']:.0f} N)"
            for (a, b), ld in zip(spans, loads)
        )
        or "none"
    )


def _add_stall_margin(lines: list[str], margin: dict) -> None:
    """The smallest factor on the bit's friction at which the free run stalls, and its stalls."""
    runs = margin["runs"]
    lo, hi = runs[0]["scale"], runs[-1]["scale"]
    first = margin["first"]
    head = f"stall margin ({margin['wob']} WOB; the bit's friction x{lo:g} to x{hi:g})"
    if first is None:
        lines.append(f"{head}: no stall of {margin['at_least_s']:g} s or more at any factor")
        return
    spans = ", ".join(
        f"{a:.2f} s for {b - a:.2f} s" + ("" if released else ", to the record's end")
        for (a, b), released in zip(first["stalls"], first["released"])
    )
    lines.append(f"{head}: stalls from x{first['scale']:g} on: {spans}")


def _add_breakaway(lines: list[str], side: str, ba: dict | None) -> None:
    """The torques the sticks broke away at, regular against long (``validate``'s text report)."""
    if ba is None:
        lines.append(f"break-away, {side}: no stick")
        return
    reg = ba["regular"]
    if reg is None:
        lines.append(f"break-away, {side}: too few regular sticks for a line")
    else:
        lines.append(
            f"break-away, {side}: {reg['count']} regular sticks (median {reg['duration_median_s']:.3f} s) at "
            f"{reg['torque_p5_Nm']:.2f}-{reg['torque_p95_Nm']:.2f} N m and "
            f"{reg['wob_p5_N']:.0f}-{reg['wob_p95_N']:.0f} N (p5-p95); "
            + (
                "one WOB, no line"
                if reg["wob_exponent"] is None
                else f"T_b ~ W^{reg['wob_exponent']:.2f}" + ("" if reg["r"] is None else f" (r {reg['r']:.2f})")
            )
        )
        age = reg.get("age")
        if age is not None:  # how the break-away grows with the stick's age, at a WOB
            lines.append(
                f"  with the stick's age d: T_b ~ d^{age['age_exponent']:.3f} +- {age['age_exponent_se']:.3f}"
                + ("" if age["wob_exponent"] is None else f" W^{age['wob_exponent']:.2f}")
                + f" ({age['count']} sticks; a bit without memory gives about d^0)"
            )
    for st in ba["long"]:
        line = "" if st["line_torque_Nm"] is None else f", {st['torque_Nm'] / st['line_torque_Nm']:.2f} x the line's"
        most = (
            f"; {st['regular_at_wob']} regular sticks at that WOB or more broke away at "
            f"{st['regular_at_wob_max_Nm']:.2f} N m at most"
            if st["regular_at_wob"]
            else ""
        )
        lines.append(
            f"  long stick {st['start_s']:.2f} s ({st['duration_s']:.2f} s) held {st['torque_Nm']:.2f} N m at "
            f"{st['wob_N']:.0f} N{line}{most}"
        )
        if st.get("age_line_torque_Nm") is not None:  # what the regular sticks' growth with age gives
            lines.append(
                f"    its highest torque came {st['peak_s']:.2f} s after it stuck, where the regular sticks' growth "
                f"with age gives {st['age_line_torque_Nm']:.2f} N m at its WOB"
            )
        if reg is not None:  # the WOB of the slip that led into it, against the regular sticks'
            above = st["regular_approached_at_or_above"]
            lines.append(
                f"    it began at a WOB of {st['approach_wob_N']:.0f} N (mean of the {APPROACH_S:g} s before); "
                + (
                    f"no regular stick began that high (at most {reg['approach_wob_max_N']:.0f} N)"
                    if above == 0
                    else f"{above} regular sticks began at that WOB or more"
                )
            )


def _add_wob_answer(lines: list[str], wob: dict) -> None:
    """The record's WOB against its bit speed and torque, per window and whole (``validate``'s last table)."""

    def r(v: float | None) -> str:
        return "-" if v is None else f"{v:+.2f}"

    def per_wob(w: dict) -> str:
        slip = w.get("slip_torque_Nm")
        if slip is None or w["wob_median_N"] <= 0:
            return "-"
        return f"{1000.0 * slip / w['wob_median_N']:.2f}"

    lines.append(
        "the record's WOB (10 Hz low-passed): median, spread, correlation with the bit speed and with the torque; "
        "the torque on bit while the bit slips, and per kN of the WOB's median"
    )
    lines.append(
        f"{'window':9s} {'median N':>9s} {'sd N':>6s} {'r(bit speed)':>13s} {'r(torque)':>10s} "
        f"{'slip T N m':>11s} {'per kN':>7s}"
    )
    rows = [(f"{w['t0']:4.0f}-{w['t1']:<4.0f}s", w) for w in wob["windows"]] + [("record", wob["record"])]
    for label, w in rows:
        slip = w.get("slip_torque_Nm")
        cells = (
            f"{w['wob_median_N']:9.1f} {w['wob_sd_N']:6.1f} {r(w['r_bit_speed']):>13s} {r(w['r_torque']):>10s} "
            f"{'-' if slip is None else f'{slip:.3f}':>11s} {per_wob(w):>7s}"
        )
        lines.append(f"{label:9s} {cells}")
    line = wob["record"]["on_torque"]
    if line:
        lines.append(
            f"WOB on torque: W = {line['intercept_N']:.1f} N + {line['slope_N_per_Nm']:.1f} N/(N m) x torque "
            f"(r^2 {line['r2']:.2f})"
        )


def _add_drive_line(lines: list[str], line: dict | None) -> None:
    """The record's drive line by equation error, and each stall's held torque against it."""
    if line is None:
        lines.append("the record's drive line: the top never turns, so the drive cannot be identified")
        return
    lines.append(
        f"the record's drive line (top turning): T = {line['stall_torque_Nm']:.3f} N m - "
        f"{line['damping_Nms_per_rad']:.4f} N m s/rad x w_top - {line['top_inertia_kgm2']:.3g} kg m^2 x dw_top/dt "
        f"(r^2 {line['r2']:.2f})"
    )
    if line.get("windows"):
        at_rest = " ".join(
            "-" if w["stall_torque_Nm"] is None else f"{w['stall_torque_Nm']:.3f}" for w in line["windows"]
        )
        lines.append(f"  its stall torque per window, the damping and inertia held: {at_rest} N m")
    for st in line["stalls"]:
        side = "above" if st["over_line"] > 0 else "below"
        lines.append(
            f"  stall {st['start_s']:.2f}-{st['end_s']:.2f} s holds {st['torque_Nm']:.3f} N m, "
            f"{abs(st['over_line']):.3f} N m {side} the line's stall torque"
        )
    if not line["stalls"]:
        lines.append("  no stall in the record: a limit of the drive's torque cannot be identified from it")


def _fmt(v: float | None) -> str:
    return "-" if v is None else f"{v:.4g}"
