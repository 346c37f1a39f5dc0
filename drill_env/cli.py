"""``python -m drill_env <command>``: a thin command-line face over the layers.

Commands: ``simulate`` (one run, summary JSON, Fig.-3-style plot, CSV), ``continuation``
(bifurcation diagram JSON and plot), ``calibrate`` and ``validate`` (the rig model against a
measured record), ``rig-tests`` (the paper's rig tests on the model), ``bench`` (benchmark
tables), ``params`` (the parameter table with units and ranges).
"""

from __future__ import annotations

import argparse
import importlib
import io
import json
import shlex
import sys
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np

from drill_env.cli_support import DeprecatedFlag, error_text
from drill_env.cli_wave import add_wave_map_parser, add_well_arguments, simulate_well
from drill_env.io import atomic_write_text, interruptible
from drill_env.params import ModelParams, field_table, load_yaml, parse_overrides, preset, save_yaml

__all__ = ["main", "build_params", "add_model_arguments"]


def add_model_arguments(parser: argparse.ArgumentParser) -> None:
    """``--preset``, ``--config`` and ``--set`` (shared by every model command)."""
    parser.add_argument(
        "--preset",
        default="field",
        help="base preset: field, rig-shaft1, rig-shaft2, rig-calibrated, rig-calibrated-0.4, rig-calibrated-16s, "
        "rig-calibrated-memory, rig-calibrated-free (default field)",
    )
    parser.add_argument("--config", help="YAML parameter file (may name its own 'preset:'); applied over --preset")
    parser.add_argument(
        "--set", action="append", default=[], metavar="NAME=VALUE", help="override one parameter (repeatable)"
    )


def build_params(args: argparse.Namespace) -> ModelParams:
    """Parameters from ``--preset``, then ``--config``, then ``--set`` overrides."""
    if args.config:
        params = load_yaml(args.config)
        if params.name == "custom":
            params = params.replace(name=Path(args.config).stem)
    else:
        params = preset(args.preset)
    overrides = parse_overrides(args.set)
    return params.replace(**overrides) if overrides else params


def _initial_state(spec: str | None, params: ModelParams, wob: float, command: float | None) -> np.ndarray | None:
    from drill_env.dynamics.model import StateIndex, equilibrium_state

    if spec in (None, "rest"):
        return None
    if spec == "rotation":
        from drill_env.dynamics.equilibria import constant_rotation_speed

        return equilibrium_state(params, constant_rotation_speed(params, wob, command), wob)
    path = Path(spec)
    if not path.exists():
        raise ValueError(f"--initial must be 'rest', 'rotation' or a JSON file with a state list; {spec!r} not found")
    values = np.asarray(json.loads(path.read_text()), dtype=float)
    dim = StateIndex(params.n_disks).dim
    if values.shape != (dim,):
        raise ValueError(f"--initial {spec}: expected a list of {dim} numbers (StateIndex layout), got {values.shape}")
    return values


def _write_csv(traj: Any, path: str) -> None:
    from drill_env.dynamics.model import MODE_NAMES

    idx = traj.index
    names = list(traj.params.chain().bodies)
    cols = {"t_s": traj.t, "mode": traj.mode.astype(float)}
    for i, n in enumerate(names):
        cols[f"speed_{n}_rad_s"] = traj.states[:, idx.speed(i)]
    for i in range(1, traj.params.n_disks):
        cols[f"twist_{names[i]}_rad"] = traj.states[:, idx.twist(i)]
    cols["current_A"] = traj.current
    cols["table_angle_rad"] = traj.table_angle
    cols["bit_angle_rad"] = traj.bit_angle
    cols["bit_torque_Nm"] = traj.bit_torque
    buf = io.StringIO()
    buf.write(f"# modes: {', '.join(f'{k}={v}' for k, v in MODE_NAMES.items())}\n")
    np.savetxt(
        buf, np.column_stack(list(cols.values())), delimiter=",", header=",".join(cols), comments="", fmt="%.10g"
    )
    atomic_write_text(path, buf.getvalue())


def cmd_simulate(args: argparse.Namespace) -> int:
    """Run one simulation and write the requested outputs."""
    if args.well:
        return simulate_well(args)
    from drill_env.dynamics.analysis import summarize
    from drill_env.dynamics.model import simulate

    params = build_params(args)
    wob = params.wob if args.wob is None else args.wob
    if not (np.isfinite(wob) and wob >= 0):
        raise ValueError(f"--wob = {wob} N must be finite and >= 0")
    if args.t_end is None or not (np.isfinite(args.t_end) and args.t_end > 0):
        raise ValueError(f"--t-end = {args.t_end} s must be a finite time > 0")
    params = params.replace(wob=wob)
    h = params.time_step
    t_end = round(args.t_end / h) * h
    traj = simulate(
        params, t_end, initial=_initial_state(args.initial, params, wob, args.command), command=args.command
    )
    summary = {"preset": params.name, "wob": wob, **summarize(traj, args.transient), "drive": params.drive}
    summary["t_end"] = t_end
    summary["drive_command"] = float(traj.ctrl[0])
    summary["n_events"] = len(traj.events)
    if args.json:
        atomic_write_text(args.json, json.dumps(summary, indent=2) + "\n")
    if args.csv:
        _write_csv(traj, args.csv)
    if args.plot:
        from drill_env.plotting import plot_trajectory

        plot_trajectory(traj, args.plot)
    keys = ("stick_slip", "period_s", "stick_duration_s", "stick_fraction", "mean_bit_speed", "ssi", "n_stick_events")
    print(" ".join(f"{k}={summary[k]:.6g}" if isinstance(summary[k], float) else f"{k}={summary[k]}" for k in keys))
    return 0


BENCH_SUITES: dict[str, tuple[str, str]] = {
    "simulator": ("drill_env.bench:run_simulator_bench", "simulator"),
    "continuation": ("drill_env.continuation.bench:run_continuation_bench", "continuation"),
    "map": ("drill_env.continuation.bench:run_map_bench", "stability map"),
    "rigid-top": ("drill_env.bench:run_rigid_top_bench", "the calibrated rig's rigid top assembly"),
    "wave": ("drill_env.bench:run_wave_bench", "the distributed (wave) string"),
    "envs": ("drill_env.envs.bench:run_env_bench", "environments"),
    # the agents layer sits above drill_env and registers its suite as an entry point, so
    # drill_env never imports it
    "training": ("entry point drill_env.bench:training", "training"),
    "calibration": ("drill_env.calibration.bench:run_calibration_bench", "calibration"),
}
"""``bench --suite`` names, in the order they run: where each suite's function lives and its heading."""


def _bench_suite(name: str) -> Callable[..., dict[str, Any]]:
    """The function that runs suite ``name`` (its module imported only when chosen)."""
    target = BENCH_SUITES[name][0]
    if target.startswith("entry point "):
        from importlib.metadata import entry_points

        group, ep_name = target.removeprefix("entry point ").split(":")
        suites = {ep.name: ep for ep in entry_points(group=group)}
        if ep_name not in suites:
            raise ValueError(
                f"--suite {name}: no package registers it (the agents package does, under the "
                f"'{group}' entry points; reinstall the project)"
            )
        return suites[ep_name].load()
    module, function = target.split(":")
    return getattr(importlib.import_module(module), function)


def cmd_bench(args: argparse.Namespace) -> int:
    """Run the chosen benchmark suites (:data:`BENCH_SUITES`) and print their tables."""
    figures = {}
    chosen = set(args.suite)
    if "all" in chosen:
        chosen |= set(BENCH_SUITES) - {"map"}
    # the full continuation suite already includes the map; a quick one leaves it out
    if "continuation" in chosen and not args.quick:
        chosen.discard("map")
    for n, name in enumerate(s for s in BENCH_SUITES if s in chosen):
        print(("\n" if n else "") + f"## {BENCH_SUITES[name][1]}\n")
        figures[name] = _bench_suite(name)(quick=args.quick)
        if name in ("continuation", "map") and not args.quick and "rig_map" not in figures:
            from drill_env.continuation.bench import run_rig_map_bench

            figures["rig_map"] = run_rig_map_bench()
    if args.json:
        atomic_write_text(args.json, json.dumps(_with_provenance(figures, args), indent=2) + "\n")
    return 0


def cmd_continuation(args: argparse.Namespace) -> int:
    """Compute a bifurcation diagram and write its JSON and plot."""
    from drill_env.continuation import compute_diagram

    params = build_params(args)
    if args.from_ is None or args.to is None:
        raise ValueError("--from and --to are required (the continuation parameter's range)")
    diagram = compute_diagram(
        params, args.param, args.from_, args.to, progress=None if args.quiet else lambda m: print(f"  {m}", flush=True)
    )
    if args.json:
        diagram.save(args.json, provenance=_provenance_of(args))
    if args.plot:
        from drill_env.continuation.plotting import plot_diagram

        plot_diagram(diagram, args.plot)
    print("\n".join(diagram.summary_lines()))
    return 0


def cmd_attractors(args: argparse.Namespace) -> int:
    """Build attractor libraries: the shipped ones (``--all``/``--name``) or one of a model."""
    from drill_env.continuation.library import SHIPPED, build_library, save_library, shipped_path

    say = None if args.quiet else (lambda m: print(f"  {m}", flush=True))
    if args.all or args.name:
        names = sorted(SHIPPED) if args.all else [args.name]
        for name in names:
            if name not in SHIPPED:
                raise ValueError(f"--name {name!r} is unknown: allowed {', '.join(sorted(SHIPPED))}")
            out = args.out if (args.out and not args.all) else shipped_path(name)
            save_library(build_library(SHIPPED[name](), n_wob=args.n_wob, progress=say), out)
            print(f"wrote {out}")
        return 0
    if not args.out:
        raise ValueError("--out is required unless --all or --name is given")
    save_library(build_library(build_params(args), n_wob=args.n_wob, progress=say), args.out)
    print(f"wrote {args.out}")
    return 0


def cmd_stability_map(args: argparse.Namespace) -> int:
    """Two-parameter stability map: curves, regions, optional grid check and posterior map."""
    from drill_env.continuation.stability_map import compute_stability_map, grid_check, posterior_map

    params = build_params(args)
    _check_outputs(args.json, args.plot, args.starts)
    if args.check is not None and args.check < 2:
        raise ValueError(f"--check must be at least 2 (cells per side), got {args.check}")
    if args.draws < 1:
        raise ValueError(f"--draws must be at least 1, got {args.draws}")
    say = None if args.quiet else (lambda m: print(f"  {m}", flush=True))
    draws = None
    if args.samples:
        from drill_env.params import read_samples

        rows = read_samples(args.samples)
        if not rows:
            raise ValueError(f"--samples {args.samples} holds no draws")
        pick = np.random.default_rng(args.seed).choice(len(rows), size=min(args.draws, len(rows)), replace=False)
        draws = [params.replace(**rows[int(i)]) for i in sorted(pick)]
    smap = compute_stability_map(params, args.x, (args.from_, args.to), args.y, (args.from2, args.to2), progress=say)
    if args.check:
        smap.grid = grid_check(smap, args.check, settle_s=args.settle, progress=say)
    if draws:
        smap.probability = posterior_map(
            draws,
            args.x,
            (args.from_, args.to),
            args.y,
            (args.from2, args.to2),
            n=args.cells,
            progress=say,
            known={params: smap},
        )
    if args.json:
        smap.save(args.json, provenance=_provenance_of(args))
    if args.plot:
        smap.plot(args.plot)
    if args.starts:
        from drill_env.continuation.map_starts import build_map_starts, save_map_starts

        save_map_starts(build_map_starts(smap, seed=args.seed, progress=say), args.starts)
        print(f"wrote {args.starts}")
    print("\n".join(smap.summary_lines()))
    return 0


def _read_record(args: argparse.Namespace) -> Any:
    from drill_env.calibration.record import load_record, parse_mapping

    return load_record(args.data, parse_mapping(args.columns, "columns"), parse_mapping(args.units, "units"))


def _check_outputs(*paths: str | None) -> None:
    """Refuse outputs whose folder cannot be written, before any long work."""
    for p in paths:
        if p and Path(p).exists() and Path(p).is_dir():
            raise ValueError(f"{p} is a directory; give a file name")


def _parse_hold(texts: list[str] | str | None) -> dict[str, float]:
    """Every ``--hold NAME=VALUE[,NAME=VALUE]`` given, as one dict of floats (names and ranges: the fit checks them).

    The flag may be repeated (``--hold J_b=1e-4 --hold ageing_time=0.2``); a field held twice
    is refused, so no value given is silently dropped.
    """
    from drill_env.cli_support import split_assignment

    out: dict[str, float] = {}
    for text in [texts] if isinstance(texts, str) else texts or []:
        for item in text.split(","):
            if not item.strip():
                continue
            name, value = split_assignment(item.strip(), "--hold", example="J_b=3.1e-4")
            try:
                number = float(value)
            except ValueError:
                raise ValueError(f"--hold {name}={value!r}: the value must be a number (J_b=3.1e-4)") from None
            if name in out:
                raise ValueError(f"--hold {name} is given twice ({out[name]:g} and {number:g}); hold each field once")
            out[name] = number
    return out


def cmd_calibrate(args: argparse.Namespace) -> int:
    """Calibrate the rig model on a measured record; write the model, report, plot and draws."""
    from drill_env.calibration.calibrate import calibrate, calibration_lines, dumps, save_model, write_samples

    _check_outputs(args.save_model, args.json, args.plot, args.samples)
    if not args.name.strip() or any(c in args.name for c in "/\\:\n"):
        raise ValueError(f"--name {args.name!r}: allowed a non-empty name without '/', '\\', ':' or line breaks")
    if args.steps < 0:
        raise ValueError(f"--steps {args.steps}: allowed 0 (no posterior) or more")
    if args.walkers < 2:
        raise ValueError(f"--walkers {args.walkers}: allowed 2 or more")
    if args.steps > 0 and not 0 <= args.burn < args.steps:
        raise ValueError(f"--burn {args.burn}: allowed 0 to {args.steps - 1} (fewer than --steps {args.steps})")
    if args.steps == 0:
        args.burn = 0  # no posterior, so no burn-in: the default --burn need not be lowered by hand
    record = _read_record(args)
    laws = tuple(x.strip() for x in args.laws.split(",")) if args.laws else None
    from drill_env.calibration.laws import DEFAULT_LAWS, LAWS

    for law in laws or ():
        if law not in LAWS:
            raise ValueError(f"--laws: {law!r} is not a known law; one of {', '.join(LAWS)}")
    say = None if args.quiet else (lambda m: print(f"  {m}", flush=True))
    hold = _parse_hold(args.hold)
    result = calibrate(
        record,
        hold=hold,
        laws=laws or DEFAULT_LAWS,
        walkers=args.walkers,
        steps=args.steps,
        burn=args.burn,
        cross_validate=not args.no_cv,
        folds=args.folds,
        closed_loop=not args.no_closed_loop,
        closed_loop_wob=args.closed_loop_wob,
        continuation=args.continuation,
        seed=args.seed,
        progress=say,
        progress_bars=not args.quiet,
    )
    if args.name != result.params.name:  # the name the model file (and the envs' model=) carries
        import dataclasses

        result = dataclasses.replace(result, params=result.params.replace(name=args.name))
    if args.samples:
        write_samples(result, args.samples)
    if args.json:
        atomic_write_text(args.json, dumps(_with_provenance(result.report, args)))
    if args.plot:
        from drill_env.calibration.plotting import plot_fit

        plot_fit(result, args.plot)
    if args.save_model:
        save_model(result, args.save_model)
    print("\n".join(calibration_lines(result.report)))
    return 0


def cmd_free_run(args: argparse.Namespace) -> int:
    """Closed-loop block cross-validation of the free-running rig's candidate structures."""
    from drill_env.calibration.calibrate import dumps, free_run, record_citation, write_sample_rows
    from drill_env.calibration.fit_data import prepare
    from drill_env.calibration.free_run import STRUCTURES

    _check_outputs(args.json, args.save_model, args.samples)
    for flag, value, least in (("--posterior-steps", args.posterior_steps, 2), ("--walkers", args.walkers, 4)):
        if value < least:
            raise ValueError(f"{flag} {value}: allowed {least} or more")
    if not Path(args.model).exists():
        raise ValueError(f"--model {args.model}: no such file")
    names = tuple(x.strip() for x in args.structures.split(","))
    for name in names:
        if name not in STRUCTURES:
            raise ValueError(f"--structures: {name!r} is not a known structure; one of {', '.join(STRUCTURES)}")
    if args.generations < 0:
        raise ValueError(f"--generations {args.generations}: allowed 0 or more")
    if not args.memory_spread >= 1.0:
        raise ValueError(f"--memory-spread {args.memory_spread:g}: allowed 1 or more (a factor about the replay value)")
    record = _read_record(args)
    say = None if args.quiet else (lambda m: print(f"  {m}", flush=True))
    outcome = free_run(
        load_yaml(args.model),
        prepare(record),
        names,
        folds=args.folds,
        wob=args.wob,
        generations=args.generations,
        seed=args.seed,
        statistics=args.statistics,
        memory_spread=args.memory_spread,
        progress=say,
        posterior_steps=args.posterior_steps if args.samples else 0,
        walkers=args.walkers,
        posterior_progress=not args.quiet,
        samples_name=Path(args.samples).name if args.samples else "",
    )
    out = outcome.report
    if args.samples:
        write_sample_rows(outcome.sample_rows, list(outcome.sample_rows[0]), args.samples)
    if args.json:
        atomic_write_text(args.json, dumps(_with_provenance(out, args)))
    if args.save_model:
        save_yaml(
            outcome.model.replace(name=args.name),
            args.save_model,
            header=(
                f"Rig model fitted free-running by `python -m drill_env free-run` (structure {out['selected']},\n"
                f"selected by {out['selected_by']}) on {Path(record.source).name}.\n"
                + (f"Data: {citation}.\n" if (citation := record_citation(record)) else "")
                + f"The bit side's start: the replay fit {Path(args.model).name}. {outcome.samples_note}"
            ),
        )
    print("\n".join(outcome.lines()))
    if args.samples:
        print(f"posterior draws written to {args.samples}")
    return 0


def cmd_validate(args: argparse.Namespace) -> int:
    """Run a model config against a record and compare per window."""
    from drill_env.calibration.calibrate import dumps, validate
    from drill_env.calibration.validation_report import validation_lines

    _check_outputs(args.json, args.plot)
    if not Path(args.model).exists():
        raise ValueError(f"--model {args.model}: no such file")
    params = load_yaml(args.model)
    overrides = parse_overrides(args.set)
    if overrides:  # a changed model: its name says so in the report
        label = overrides.pop("name", f"{params.name} with {', '.join(args.set)}")
        params = params.replace(**overrides, name=label)
    record = _read_record(args)
    report, data, predicted = validate(params, record, mode=args.mode, wob=args.wob)
    if args.json:
        atomic_write_text(args.json, dumps(_with_provenance(report, args)))
    if args.plot:
        from drill_env.calibration.plotting import plot_validation

        plot_validation(report, data, predicted, args.plot)
    print("\n".join(validation_lines(report)))
    return 0


def cmd_rig_tests(args: argparse.Namespace) -> int:
    """Run the paper's twelve rig tests on the rig model and print them as a table (``--json``: the figures)."""
    from drill_env.dynamics.rig import rig_test_figures, rig_test_lines, run_rig_tests

    figures = rig_test_figures(run_rig_tests())
    if args.json:
        atomic_write_text(args.json, json.dumps(_with_provenance({"tests": figures}, args), indent=2) + "\n")
    print("\n".join(rig_test_lines(figures)))
    return 0


def cmd_compile(args: argparse.Namespace) -> int:
    """Compile and cache every numba kernel (``make setup`` runs this once)."""
    from drill_env.warmup import compile_kernels

    compile_kernels(jobs=args.jobs, quiet=args.quiet)
    return 0


def cmd_params(args: argparse.Namespace) -> int:
    """Print the parameters of a preset with units, ranges and descriptions."""
    params = build_params(args)
    values = params.to_dict()
    for name, unit, rng, doc in field_table():
        print(f"{name:22s} {values[name]!s:>22s}  {unit:10s} {rng:26s} {doc}")
    return 0


def _provenance_of(args: argparse.Namespace) -> dict[str, Any]:
    """Where a result file of this command comes from: the command line, the version, the commit."""
    from drill_env.io import provenance

    return provenance(getattr(args, "command_line", f"python -m drill_env {args.command_name}"))


def _with_provenance(report: dict[str, Any], args: argparse.Namespace) -> dict[str, Any]:
    """``report`` with where it comes from first (:func:`_provenance_of`)."""
    return {"provenance": _provenance_of(args), **report}


def make_parser() -> argparse.ArgumentParser:
    """The argument parser of ``python -m drill_env``."""
    # wide enough that every command's help fits on its one line
    parser = argparse.ArgumentParser(
        prog="drill-env",
        description=__doc__.splitlines()[0],
        formatter_class=lambda prog: argparse.HelpFormatter(prog, max_help_position=22, width=120),
    )
    sub = parser.add_subparsers(dest="command_name", required=True)
    sim = sub.add_parser("simulate", help="simulate one string from rest (or --initial) under constant drive and WOB")
    add_model_arguments(sim)
    sim.add_argument("--wob", type=float, help="weight on bit (N); default the preset's")
    sim.add_argument("--t-end", type=float, default=300.0, help="simulated time (s), default 300")
    sim.add_argument("--command", type=float, help="drive command: table torque (N m) or voltage (V); default nominal")
    sim.add_argument("--initial", help="'rest' (default), 'rotation' (constant-rotation equilibrium) or a JSON state")
    sim.add_argument("--transient", type=float, help="seconds dropped before measuring (default half the run)")
    sim.add_argument("--json", help="write settled stick-slip measures as JSON")
    sim.add_argument("--summary", dest="json", action=DeprecatedFlag, new="--json")
    sim.add_argument("--plot", help="write a Fig.-3-style PNG")
    sim.add_argument("--csv", help="write the trajectory as CSV")
    add_well_arguments(sim)
    sim.set_defaults(func=cmd_simulate)
    add_wave_map_parser(sub)
    bench = sub.add_parser("bench", help="simulator benchmark: our kernel against SciPy, batched throughput")
    bench.add_argument(
        "--suite",
        choices=(*BENCH_SUITES, "all"),
        nargs="+",
        default=["all"],
        help="which tables, one or more (continuation includes the stability map; map runs it alone)",
    )
    bench.add_argument("--json", help="also write the figures as JSON")
    bench.add_argument("--quick", action="store_true", help="short runs (for smoke tests)")
    bench.set_defaults(func=cmd_bench)
    cont = sub.add_parser("continuation", help="bifurcation diagram: equilibria, Hopf, folds, cycles, window")
    add_model_arguments(cont)
    cont.add_argument("--param", default="wob", help="continuation parameter: any float model parameter (default wob)")
    cont.add_argument("--from", dest="from_", type=float, default=0.0, help="start value (default 0)")
    cont.add_argument("--to", type=float, default=40000.0, help="end value (default 40000)")
    cont.add_argument("--json", help="write the diagram as JSON")
    cont.add_argument("--out", dest="json", action=DeprecatedFlag, new="--json")
    cont.add_argument("--plot", help="write the diagram as PNG")
    cont.add_argument("--quiet", action="store_true", help="no progress lines")
    cont.set_defaults(func=cmd_continuation, flags={"start": "--from", "stop": "--to"})
    smap = sub.add_parser(
        "stability-map", help="two-parameter stability map: H, F1, BEB, GR-SL, F2 curves, regions, grid check"
    )
    add_model_arguments(smap)
    smap.add_argument("--x", default="wob", help="horizontal parameter: a float model parameter (default wob)")
    smap.add_argument("--from", dest="from_", type=float, default=0.0, help="horizontal range start (default 0)")
    smap.add_argument("--to", type=float, default=45000.0, help="horizontal range end (default 45000)")
    smap.add_argument(
        "--y",
        default="torque",
        help="vertical parameter: a float model parameter, or table_rpm (DC drive no-load speed; default torque)",
    )
    smap.add_argument("--from2", type=float, default=2000.0, help="vertical range start (default 2000)")
    smap.add_argument("--to2", type=float, default=4500.0, help="vertical range end (default 4500)")
    smap.add_argument("--json", help="write the map (curves, points, regions as polygons) as JSON")
    smap.add_argument("--plot", help="write the map as PNG")
    smap.add_argument("--check", type=int, metavar="N", help="also simulate an N x N grid from S1, S2, S3 starts")
    smap.add_argument("--settle", type=float, help="simulated seconds per grid run (default 100 slowest periods)")
    smap.add_argument("--samples", help="posterior draws (CSV from calibrate --samples): map of probabilities")
    smap.add_argument("--draws", type=int, default=8, help="posterior draws to map, one continuation each (default 8)")
    smap.add_argument("--cells", type=int, default=40, help="cells per side of the probability map (default 40)")
    smap.add_argument(
        "--starts", help="write env start states drawn across the multistable region (JSON, for map_starts)"
    )
    smap.add_argument("--seed", type=int, default=0, help="seed of the draws and start points (default 0)")
    smap.add_argument("--quiet", action="store_true", help="no progress lines")
    smap.set_defaults(
        func=cmd_stability_map,
        flags={"x_range": "--from/--to", "y_range": "--from2/--to2", "n": "--check", "draws": "--samples"},
    )
    att = sub.add_parser("attractors", help="attractor library (S1, S2, S3 across the multistable window)")
    add_model_arguments(att)
    att.add_argument("--all", action="store_true", help="regenerate every library shipped in drill_env/data")
    att.add_argument("--name", help="regenerate one shipped library (field-dc-motor, field-torque)")
    att.add_argument("--n-wob", type=int, default=9, help="WOB grid points inside the window (default 9)")
    att.add_argument("--out", help="output file (default: the packaged file for --name/--all)")
    att.add_argument("--quiet", action="store_true", help="no progress lines")
    att.set_defaults(func=cmd_attractors)
    data_help = "rig record: CSV (optionally .gz) or MATLAB .mat"
    cols_help = "map channels to the file's columns: t=...,top_speed=...,bit_speed=...,bit_torque=...,wob=..."
    units_help = "units per channel, e.g. top_speed=rpm,bit_speed=rpm,wob=kN,t=ms (default SI)"
    cal = sub.add_parser(
        "calibrate", help="calibrate the rig model on a measured record (replay, posterior, closed loop)"
    )
    cal.add_argument("--data", required=True, help=data_help)
    cal.add_argument("--columns", help=cols_help)
    cal.add_argument("--units", help=units_help)
    cal.add_argument(
        "--save-model", metavar="FILE", help="write the calibrated model config (YAML; validate reads it with --model)"
    )
    cal.add_argument("--out", dest="save_model", action=DeprecatedFlag, new="--save-model")
    cal.add_argument("--json", help="write the fit report (JSON)")
    cal.add_argument("--report", dest="json", action=DeprecatedFlag, new="--json")
    cal.add_argument("--plot", help="write the fit figure (PNG)")
    cal.add_argument("--samples", help="write the posterior draws (CSV, one model field per column)")
    cal.add_argument(
        "--laws",
        help="bit-rock laws to compare (default exponential,gaussian,generalised,exponential-wob,"
        "exponential-wob-ageing; also exponential-ageing)",
    )
    cal.add_argument(
        "--name", default="rig-calibrated", help="name the calibrated model carries (default rig-calibrated)"
    )
    cal.add_argument("--walkers", type=int, default=24, help="emcee walkers (default 24)")
    cal.add_argument(
        "--steps", type=int, default=300, help="emcee steps per walker; 0 skips the posterior (default 300)"
    )
    cal.add_argument("--burn", type=int, default=100, help="steps discarded as burn-in (default 100)")
    cal.add_argument("--seed", type=int, default=0, help="seed of every random draw (default 0)")
    cal.add_argument(
        "--folds",
        type=int,
        default=None,
        help="cross-validation folds: contiguous blocks of whole 4 s windows, each predicted by a fit on the rest; "
        "the law with the lowest held-out cost is selected (default 3, or 2 on a record of two windows)",
    )
    cal.add_argument("--no-cv", action="store_true", help="skip the cross-validation (then BIC selects the law)")
    cal.add_argument(
        "--hold",
        action="append",
        help="replay fields kept at given values, not fitted, e.g. J_b=3.1e-4 (comma-separated NAME=VALUE, or the "
        "flag repeated; a value known from elsewhere, or a field the replay trades for another)",
    )
    cal.add_argument("--no-closed-loop", action="store_true", help="skip the closed-loop drive fit")
    cal.add_argument(
        "--closed-loop-wob",
        choices=("measured", "median"),
        default="measured",
        help="WOB of the closed-loop fit's free runs: the record's sample by sample (default), or each window's median",
    )
    cal.add_argument(
        "--continuation", action="store_true", help="also continue the calibrated model in WOB (H, BEB, GR-SL; ~2 min)"
    )
    cal.add_argument("--quiet", action="store_true", help="no progress lines")
    cal.set_defaults(func=cmd_calibrate, flags={"path": "--data"})
    val = sub.add_parser("validate", help="run a model config against a measured record, per 4 s window")
    val.add_argument("--model", required=True, help="model config (YAML), e.g. written by calibrate")
    val.add_argument("--data", required=True, help=data_help)
    val.add_argument("--columns", help=cols_help)
    val.add_argument("--units", help=units_help)
    val.add_argument("--mode", choices=("replay", "closed-loop"), default="replay", help="how the model is driven")
    val.add_argument(
        "--wob",
        choices=("measured", "median", "setpoint", "held"),
        default="measured",
        help="closed loop: feed the record's WOB in sample by sample (default), hold each window's median, "
        "feed the setpoint it implies (its slow part, as an env commands it; the rule free-run fits with), or hold "
        "the whole record's median in every window",
    )
    val.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="override one field of the model (repeatable), e.g. to see how far a changed friction moves it",
    )
    val.add_argument("--json", help="write the validation report (JSON)")
    val.add_argument("--report", dest="json", action=DeprecatedFlag, new="--json")
    val.add_argument("--plot", help="write measured and predicted series and hysteresis loops (PNG)")
    val.set_defaults(func=cmd_validate, flags={"path": "--data"})
    fr = sub.add_parser(
        "free-run", help="cross-validate the free-running rig's structures: fit on all blocks but one, predict it"
    )
    fr.add_argument("--model", required=True, help="the replay fit's model (YAML, from calibrate): the bit side")
    fr.add_argument("--data", required=True, help=data_help)
    fr.add_argument("--columns", help=cols_help)
    fr.add_argument("--units", help=units_help)
    fr.add_argument("--structures", default="drive,drive+bit", help="structures to compare (default drive,drive+bit)")
    fr.add_argument(
        "--folds",
        type=int,
        default=3,
        help="contiguous blocks of whole 4 s windows (default 3); 0: no cross-validation, the whole-record fits "
        "only (selected by BIC)",
    )
    fr.add_argument(
        "--wob",
        choices=("setpoint", "held", "median", "measured"),
        default="setpoint",
        help="the WOB the free runs are fed: the setpoint the record implies (default), the whole record's "
        "median in every window, each window's own median held through it, or the record's WOB sample by sample "
        "(its swings at the cycle's pace too)",
    )
    fr.add_argument(
        "--generations", type=int, default=30, help="differential-evolution generations of a many-field fit (30)"
    )
    fr.add_argument(
        "--statistics",
        choices=("window", "window+age"),
        default="window",
        help="the window statistics (default), or also the break-away's growth with the stick's age",
    )
    fr.add_argument(
        "--memory-spread",
        type=float,
        default=2.5,
        help="the memory fields' factor about the replay's values (default 2.5)",
    )
    fr.add_argument("--seed", type=int, default=0, help="seed of every random draw (default 0)")
    fr.add_argument("--json", help="write the cross-validation report (JSON)")
    fr.add_argument("--save-model", help="write the selected structure's whole-record fit (YAML)")
    fr.add_argument("--name", default="rig-calibrated", help="name the saved model carries")
    fr.add_argument(
        "--samples",
        help="sample the selected structure's posterior about its whole-record fit and write the draws (CSV, the "
        "envs' posterior= file)",
    )
    fr.add_argument("--posterior-steps", type=int, default=300, help="steps of each walker (default 300; a third burn)")
    fr.add_argument("--walkers", type=int, default=24, help="emcee walkers (default 24)")
    fr.add_argument("--quiet", action="store_true", help="no progress lines")
    fr.set_defaults(func=cmd_free_run, flags={"path": "--data"})
    rig = sub.add_parser("rig-tests", help="the paper's twelve lab-rig tests run on the rig model (docs/rig.md)")
    rig.add_argument("--json", help="write each test's voltage and measures as JSON")
    rig.set_defaults(func=cmd_rig_tests)
    comp = sub.add_parser("compile", help="compile and cache the numba kernels ahead of use (make setup runs it)")
    comp.add_argument("--jobs", type=int, default=2, help="worker processes, at most 2 (default 2)")
    comp.add_argument("--quiet", action="store_true", help="print nothing")
    comp.set_defaults(func=cmd_compile)
    par = sub.add_parser("params", help="print the parameters with units and allowed ranges")
    add_model_arguments(par)
    par.set_defaults(func=cmd_params)
    return parser


@interruptible("drill-env")
def main(argv: Sequence[str] | None = None) -> int:
    """Entry point; bad input prints one clear line and exits with status 2, Ctrl-C one line and 130."""
    parser = make_parser()
    args = parser.parse_args(argv)
    # what a result file records as the command that made it
    args.command_line = "python -m drill_env " + shlex.join(sys.argv[1:] if argv is None else list(argv))
    try:
        return int(args.func(args))
    except ValueError as exc:
        print(f"drill-env {args.command_name}: error: {error_text(exc, getattr(args, 'flags', None))}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
