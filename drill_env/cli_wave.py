"""The wave tier's commands: ``simulate --well`` (a well on the distributed model) and ``wave-map``.

:mod:`drill_env.cli` registers them; like it, they parse, call the library and print.
"""

from __future__ import annotations

import argparse
import io
import json

import numpy as np

from drill_env.io import atomic_write_text

__all__ = ["WELL_CONTROLLERS", "add_well_arguments", "add_wave_map_parser", "simulate_well", "cmd_wave_map"]

WELL_CONTROLLERS = ("stiff", "soft-torque", "z-torque")  # drill_env.dynamics.wave.TOP_DRIVES, without importing it


def simulate_well(args: argparse.Namespace) -> int:
    """``simulate --well``: one well on the distributed (wave) model under an industrial top-drive controller."""
    from drill_env.dynamics import wave
    from drill_env.well import parse_well_overrides, well

    if args.preset != "field" or args.config:
        raise ValueError("--well runs the distributed model: --preset and --config name a lumped model; leave them out")
    w = well(args.well)
    changes = parse_well_overrides(args.set)
    if args.wob is not None:
        changes["wob"] = args.wob
    w = w.replace(**changes) if changes else w
    if args.t_end is None or not (np.isfinite(args.t_end) and args.t_end > 0):
        raise ValueError(f"--t-end = {args.t_end} s must be a finite time > 0")
    grid = wave.discretise(w, args.cell_size)
    make = wave.TOP_DRIVES[args.controller]
    drive = make(w)._replace(ramp=args.ramp)
    if args.initial in (None, "rest"):
        state = None
    elif args.initial == "rotation":
        state = wave.rotating_state(grid, w.speed_setpoint, drive)
    else:
        raise ValueError(f"--initial = {args.initial!r} with --well must be 'rest' or 'rotation'")
    run = wave.simulate_well(
        grid, args.t_end, drive, state=state, record_dt=0.01, profile_dt=0.05 if args.plot else 0.0
    )
    transient = 0.5 * args.t_end if args.transient is None else args.transient
    summary = wave.summarize_run(run, transient)
    character = wave.oscillation_character(w)
    out = {
        "well": w.name,
        "controller": drive.name,
        "rpm": w.rpm,
        "wob": w.wob,
        "cells": grid.n,
        "time_step": grid.dt,
        "t_end": float(run.t[-1]),
        "transient": transient,
        **{k: float(v) for k, v in summary._asdict().items()},
        "first_mode_hz": wave.first_mode_frequency(w),
        "breakoff_torque": character.breakoff_torque,
        "breakoff_twist": character.breakoff_twist,
        "build_up_time": character.build_up_time,
        "free_period": character.free_period,
        "character": character.kind,
        "energy_residual": run.energy_residual(),
    }
    if args.json:
        from drill_env.io import provenance

        # where the file comes from first, as every command's result file says it
        origin = provenance(getattr(args, "command_line", "python -m drill_env simulate"))
        atomic_write_text(args.json, json.dumps({"provenance": origin, **out}, indent=2) + "\n")
    if args.csv:
        cols = {
            "t_s": run.t,
            "top_speed_rad_s": run.top_speed,
            "surface_torque_Nm": run.top_torque,
            "drive_torque_Nm": run.drive_torque,
            "bit_speed_rad_s": run.bit_speed,
            "bit_torque_Nm": run.bit_torque,
            "stuck_share": run.stuck_share,
        }
        buf = io.StringIO()
        buf.write(",".join(cols) + "\n")
        np.savetxt(buf, np.column_stack(list(cols.values())), delimiter=",", fmt="%.9g")
        atomic_write_text(args.csv, buf.getvalue())
    if args.plot:
        from drill_env.plotting import plot_well_run

        plot_well_run(
            run,
            args.plot,
            title=f"{w.name}, {drive.name}, {w.rpm:g} rpm" + (f", WOB {w.wob / 1e3:g} kN" if w.wob else ", off bottom"),
        )
    print(
        f"well={w.name} controller={drive.name.replace(' ', '-')} cells={grid.n} "
        f"stick_fraction={summary.stick_fraction:.4g} period_s={summary.period:.4g} ssi={summary.ssi:.4g} "
        f"bit_speed={summary.bit_speed_min:.3g}..{summary.bit_speed_max:.3g} "
        f"surface_torque_swing={summary.surface_torque_swing:.4g} character={character.kind}"
    )
    return 0


def _axis_values(text: str, flag: str) -> np.ndarray:
    """``LO:HI:N`` (N evenly spaced values) or a comma-separated list."""
    try:
        if ":" in text:
            lo, hi, n = text.split(":")
            if int(n) < 1:
                raise ValueError
            return np.linspace(float(lo), float(hi), int(n))
        return np.array([float(v) for v in text.split(",")])
    except ValueError:
        raise ValueError(f"{flag} = {text!r}: expected LO:HI:N (N >= 1 values) or a comma-separated list") from None


def cmd_wave_map(args: argparse.Namespace) -> int:
    """``wave-map``: the wave tier's stick-slip map by batched simulation."""
    from drill_env.dynamics.wave_map import REGIONS, wave_map
    from drill_env.well import parse_well_overrides, well

    w = well(args.well)
    changes = parse_well_overrides(args.set)
    w = w.replace(**changes) if changes else w
    m = wave_map(
        w,
        _axis_values(args.rpm, "--rpm"),
        _axis_values(args.values, "--values"),
        axis=args.axis,
        controller=args.controller,
        t_end=args.t_end,
        window=args.window,
        cell_size=args.cell_size,
        progress=True,
    )
    if args.json:
        atomic_write_text(args.json, json.dumps(m.to_dict(), indent=2) + "\n")
    if args.plot:
        from drill_env.plotting import plot_wave_map

        plot_wave_map(m, args.plot)
    head = f"{args.axis} \\ rpm"
    print(f"stick fraction ({w.name}, {m.controller}; region: r rotation, t torsional, s stick-slip)")
    print(f"{head:>14} " + " ".join(f"{r:>7.4g}" for r in m.rpm))
    for i, v in enumerate(m.values):
        cells = " ".join(f"{m.stick_fraction[i, j]:>6.2f}{REGIONS[m.region[i, j]][0]}" for j in range(m.rpm.size))
        print(f"{v:>14.4g} {cells}")
    return 0


def add_well_arguments(sim: argparse.ArgumentParser) -> None:
    """``simulate``'s options for a well: ``--well``, ``--controller``, ``--cell-size``, ``--ramp``."""
    sim.add_argument(
        "--well",
        help="simulate a well on the distributed (wave) model instead: a shipped well (well-a, well-c) or a well YAML",
    )
    sim.add_argument(
        "--controller",
        choices=WELL_CONTROLLERS,
        default="stiff",
        help="with --well: the top drive's controller (default stiff)",
    )
    sim.add_argument("--cell-size", type=float, help="with --well: the wave solver's cell (m); default the well's")
    sim.add_argument(
        "--ramp", type=float, default=0.0, help="with --well: the drive's setpoint ramp (rad/s^2; default 0, a step)"
    )


def add_wave_map_parser(sub: argparse._SubParsersAction) -> None:
    """The ``wave-map`` command and its options."""
    wmap = sub.add_parser("wave-map", help="the wave tier's stick-slip map over setpoint and friction (or WOB)")
    wmap.add_argument(
        "--well", default="well-a", help="a shipped well (well-a, well-c) or a well YAML (default well-a)"
    )
    wmap.add_argument("--set", action="append", default=[], metavar="NAME=VALUE", help="change a well field")
    wmap.add_argument("--rpm", default="20:80:7", help="setpoints: LO:HI:N or a list (default 20:80:7)")
    wmap.add_argument("--axis", choices=("friction", "wob"), default="friction", help="the second axis")
    wmap.add_argument("--values", default="0.6:1.4:5", help="its values: LO:HI:N or a list (default 0.6:1.4:5)")
    wmap.add_argument("--controller", choices=WELL_CONTROLLERS, default="stiff", help="the top drive's controller")
    wmap.add_argument("--t-end", type=float, default=200.0, help="each point's run from rest (s; default 200)")
    wmap.add_argument("--window", type=float, default=60.0, help="measured over its last seconds (default 60)")
    wmap.add_argument("--cell-size", type=float, help="the wave solver's cell (m); default the well's")
    wmap.add_argument("--json", help="write the map as JSON")
    wmap.add_argument("--plot", help="write the map as PNG")
    wmap.set_defaults(func=cmd_wave_map)
