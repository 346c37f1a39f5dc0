"""Continuation benchmark: the whole field diagram against a brute-force simulation sweep.

The sweep is what one would do without continuation: for each WOB on a grid, simulate
from a slightly perturbed constant rotation (does S1 survive?) and from rest (does the
string settle into stick-slip?), with the batched kernel on all cores, and call the
window the WOBs where both hold and the resting string is stuck (S3). Its resolution
is the grid spacing; the continuation locates the window's ends to Newton tolerance.
"""

from __future__ import annotations

import json
import time
from typing import Any

import numpy as np

from drill_env.continuation.diagram import compute_diagram
from drill_env.dynamics import bit
from drill_env.dynamics import kernels as K
from drill_env.dynamics.equilibria import constant_rotation_speed
from drill_env.dynamics.model import equilibrium_state, initial_state, simulate_batch
from drill_env.io import atomic_write_text
from drill_env.params import preset

__all__ = [
    "run_continuation_bench",
    "brute_force_window",
    "run_map_bench",
    "run_rig_map_bench",
    "continuation_report_lines",
    "map_report_lines",
    "rig_map_report_lines",
]


def brute_force_window(spacing: float, lo: float = 0.0, hi: float = 40000.0, t_settle: float = 300.0) -> dict[str, Any]:
    """The multistable window of the field preset by simulation on a WOB grid."""
    field = preset("field")
    wobs = np.arange(lo, hi + 0.5 * spacing, spacing)
    plist = [field.replace(wob=float(w)) for w in wobs]
    rotating = []
    for q in plist:
        try:
            z = equilibrium_state(q, constant_rotation_speed(q), q.wob)
        except ValueError:
            z = initial_state(q)
        z[0] += 0.01
        rotating.append(z)
    z0 = np.vstack([np.array(rotating), np.tile(initial_state(field), (len(wobs), 1))])
    both = plist + plist
    h = 0.02
    states, modes, _ = simulate_batch(both, z0, t_settle, time_step=h)
    states, modes, stats = simulate_batch(both, states, t_settle, modes=modes, time_step=h)
    n = len(wobs)
    s1 = (stats[:n, 1] == 0) & (modes[:n] != K.STICK)
    s2 = stats[n:, 1] > 0
    s3 = np.array([q.torque < bit.breakaway_torque(q) for q in plist])  # resting string stays stuck
    inside = s1 & s2 & s3
    if not inside.any():
        return {"window": None, "n_wob": n, "simulations": 2 * n}
    return {"window": [float(wobs[inside].min()), float(wobs[inside].max())], "n_wob": n, "simulations": 2 * n}


def run_continuation_bench(json_path: str | None = None, quick: bool = False) -> dict[str, Any]:
    """Time the diagram and the sweep, print the table, optionally write JSON."""
    field = preset("field")
    # the sweep runs first: OpenBLAS worker threads left spinning by the continuation's
    # many small linear solves would otherwise compete with the batched kernel's threads
    spacing = 400.0 if quick else 10.0
    simulate_batch(field, initial_state(field)[None, :], 0.04, time_step=0.02)
    t0 = time.perf_counter()
    brute = brute_force_window(spacing, 20000.0 if quick else 0.0, 32000.0 if quick else 40000.0)
    t_brute = time.perf_counter() - t0
    if not quick:
        compute_diagram(field, "wob", 0.0, 40000.0)  # warm caches, as the sweep's kernel was
    t0 = time.perf_counter()
    diagram = compute_diagram(field, "wob", 0.0, 40000.0)
    t_cont = time.perf_counter() - t0
    w = diagram.multistable_window
    figures = {
        "continuation_s": t_cont,
        "special_points": {s.label: s.value for s in diagram.special_points},
        "window": [w["min"], w["max"]] if w else None,
        "brute_force": {**brute, "spacing_N": spacing, "wall_s": t_brute},
        "speedup": t_brute / t_cont,
    }
    print("\n".join(continuation_report_lines(figures)))
    if not quick:  # the map has its own quick check in the test suite
        figures["stability_map"] = run_map_bench()
    if json_path:
        atomic_write_text(json_path, json.dumps(figures, indent=2) + "\n")
    return figures


def continuation_report_lines(figures: dict[str, Any]) -> list[str]:
    """The continuation table and its special points, from :func:`run_continuation_bench`'s figures.

    What ``bench --suite continuation`` prints before the map (``bench --json``'s
    ``continuation``), and what the docs' generated table is (``docs/gen_tables.py``).
    """
    t_cont, w, brute = figures["continuation_s"], figures["window"], figures["brute_force"]
    lines = [
        "| method | wall time | window (N) | resolution |",
        "|---|---|---|---|",
        f"| continuation, whole diagram (5 special points) | {t_cont:.1f} s (target < 60 s) | "
        f"{w[0]:.2f} .. {w[1]:.2f} | Newton tolerance |"
        if w
        else f"| continuation | {t_cont:.1f} s | none | - |",
    ]
    bw = brute["window"]
    window_text = f"{bw[0]:.0f} .. {bw[1]:.0f}" if bw else "none"
    lines.append(
        f"| brute-force sweep, {brute['simulations']} batched 600 s simulations | {brute['wall_s']:.1f} s "
        f"({figures['speedup']:.1f}x the continuation) | {window_text} | {brute['spacing_N']:g} N |"
    )
    points = ", ".join(f"{k} {v:.2f} N" for k, v in figures["special_points"].items())
    return [*lines, "", "special points: " + points]


def run_map_bench(quick: bool = False) -> dict[str, Any]:
    """The field stability map (all five curves) beside its brute-force grid check."""
    from drill_env.continuation.stability_map import compute_stability_map, grid_check

    field = preset("field")
    x_range, y_range = ((26000.0, 31000.0), (3150.0, 3250.0)) if quick else ((0.0, 45000.0), (2000.0, 4500.0))
    n = 4 if quick else 30
    t0 = time.perf_counter()
    smap = compute_stability_map(field, "wob", x_range, "torque", y_range)
    t_map = time.perf_counter() - t0
    g = grid_check(smap, n)
    figures = {
        "map_s": t_map,
        "curves": {c.label: len(c.points) for c in smap.curves},
        "n_curves": len(smap.curves),
        "grid_n": n,
        "grid_settle_s": g["settle_s"],
        "grid_s": g["seconds"],
        "grid_agreement": g["agreement"],
        "grid_disagreements_near_curves": g["all_disagreements_near_curves"],
        "line_check_max_difference_N": max((abs(c["difference"]) for c in smap.line_check), default=None),
    }
    box = f"WOB {x_range[0] / 1e3:g}-{x_range[1] / 1e3:g} kN x torque {y_range[0] / 1e3:g}-{y_range[1] / 1e3:g} kN m"
    print(f"\n### stability map, field preset, {box}\n")
    figures.update(x_range=list(x_range), y_range=list(y_range))
    print("\n".join(map_report_lines(figures)))
    return figures


def map_report_lines(figures: dict[str, Any]) -> list[str]:
    """The stability map's table (the map against its grid check), from :func:`run_map_bench`'s figures.

    What ``bench --suite map`` prints under its heading (``bench --json``'s ``map``, or the
    ``continuation`` suite's ``stability_map``), and what the docs' generated table is
    (``docs/gen_tables.py``).
    """
    t_map, n, grid_s, settle = figures["map_s"], figures["grid_n"], figures["grid_s"], figures["grid_settle_s"]
    return [
        "| method | wall time | result |",
        "|---|---|---|",
        f"| two-parameter continuation, {figures['n_curves']} curves ({', '.join(figures['curves'])}) and regions "
        f"| {t_map:.1f} s (target <= 120 s) | curves to Newton tolerance; at 3200 N m within "
        f"{figures['line_check_max_difference_N']:.1e} N of the one-parameter points |",
        f"| brute-force grid, {n} x {n} cells x 3 starts ({3 * n * n} batched runs of {settle:.0f} s) "
        f"| {grid_s:.1f} s ({grid_s / t_map:.2f}x the map) | agrees on {100 * figures['grid_agreement']:.2f} % "
        f"of cells; every disagreement within one cell of a curve: {figures['grid_disagreements_near_curves']} |",
    ]


RIG_MAP_BOX = ((450.0, 850.0), (3.0, 12.0))
"""WOB (N) x voltage (V) of the calibrated rig's map in docs/rig.md, which each posterior draw repeats."""


def run_rig_map_bench() -> dict[str, Any]:
    """One map of the calibrated rig (what each posterior draw costs), with and without the stall rule.

    Side by side in one run: the same map with :data:`~drill_env.continuation.palc.STALL_POINTS`
    at its default and raised out of reach (the branches then creep on to their point caps
    or a failed corrector, as before the rule). Prints wall times, points per curve, why
    each branch ended, and whether the regions agree.
    """
    from drill_env.continuation import palc
    from drill_env.continuation.stability_map import compute_stability_map

    rig = preset("rig-calibrated")
    (x_range, y_range), rows = RIG_MAP_BOX, {}
    default = palc.STALL_POINTS
    for name, stall in (("without the stall rule", 10**9), ("stall rule (default)", default)):
        palc.STALL_POINTS = stall
        try:
            t0 = time.perf_counter()
            smap = compute_stability_map(rig, "wob", x_range, "voltage", y_range)
            seconds = time.perf_counter() - t0
        finally:
            palc.STALL_POINTS = default
        rows[name] = {
            "map_s": seconds,
            "diagram_s": sum(v for k, v in smap.timings_s.items() if k.startswith("diagram")),
            "curves": {c.label: len(c.points) for c in smap.curves},
            "curve_s": {c.label: c.seconds for c in smap.curves},
            "stops": {c.label: c.stop_reasons for c in smap.curves},
            "regions": {r["attractors"]: r["area_fraction"] for r in smap.to_json()["regions"]},
        }
    old, new = rows["without the stall rule"], rows["stall rule (default)"]
    keys = set(old["regions"]) | set(new["regions"])
    worst = max(abs(old["regions"].get(k, 0.0) - new["regions"].get(k, 0.0)) for k in keys)
    print(f"\n### one map of rig-calibrated, WOB {x_range[0]:g}-{x_range[1]:g} N x {y_range[0]:g}-{y_range[1]:g} V\n")
    figures = {
        "rows": rows,
        "speedup": old["map_s"] / new["map_s"],
        "region_difference": worst,
        "wob_range_N": list(x_range),
        "voltage_range_V": list(y_range),
    }
    print("\n".join(rig_map_report_lines(figures)))
    return figures


def rig_map_report_lines(figures: dict[str, Any]) -> list[str]:
    """The rig map's table with and without the stall rule, from :func:`run_rig_map_bench`'s figures.

    What ``bench --suite continuation`` (or ``map``) prints under its heading for the
    calibrated rig (``bench --json``'s ``rig_map``): the table, the ratio and why each branch
    of the default run ended; and what the docs' generated table is (``docs/gen_tables.py``).
    """
    lines = [
        "| branches | map | of which the one-parameter diagram | points per curve (seconds) |",
        "|---|---|---|---|",
    ]
    for name, r in figures["rows"].items():
        curves = ", ".join(f"{k} {n} ({r['curve_s'][k]:.1f} s)" for k, n in r["curves"].items())
        lines.append(f"| {name} | {r['map_s']:.1f} s | {r['diagram_s']:.1f} s | {curves} |")
    lines += [
        "",
        f"stall rule: {figures['speedup']:.2f}x faster (target: one posterior draw <= 30 s); regions' area fractions "
        f"agree within {figures['region_difference']:.1e} of the box",
    ]
    stops = figures["rows"]["stall rule (default)"]["stops"]
    return lines + [f"  {label}: {'; '.join(reasons)}" for label, reasons in stops.items()]
