"""Simulator benchmark: our kernel against SciPy at matched accuracy, batched throughput.

The batched rows include the floor: a plain scalar RK4 of the same string
(:mod:`drill_env.bench_floor`) on one string, at the same step and WOB.

Everything is measured in one run on this machine and printed side by side as ratios;
``--json`` writes the same figures. Times are the best of several repeats (the machines
are shared and noisy), after a warm-up call so JIT compilation is not counted.
"""

from __future__ import annotations

import json
import os
import platform
import time
from typing import Any

import numpy as np

from drill_env.bench_floor import plain_parameters, plain_rk4
from drill_env.dynamics import kernels as K
from drill_env.dynamics.model import controls, initial_state, pack, simulate, simulate_batch
from drill_env.dynamics.scipy_reference import settled_period, simulate_reference
from drill_env.io import atomic_write_text
from drill_env.params import preset
from drill_env.timing import best_time

__all__ = [
    "run_simulator_bench",
    "run_rigid_top_bench",
    "run_wave_bench",
    "simulator_report_lines",
    "rigid_top_report_lines",
    "wave_report_lines",
]

PERIOD_RTOL = 1e-4
WOB = 3.0e4
STICK_SLIP_WOB = 2.88e4  # the field string in stick-slip (the README's S2 start)


def _our_period(t_end: float, h: float) -> float:
    traj = simulate(preset("field"), t_end, wob=WOB, time_step=h)
    return settled_period(np.array([e.t for e in traj.events]), [e.kind for e in traj.events], t_end / 2)


def run_simulator_bench(json_path: str | None = None, quick: bool = False) -> dict[str, Any]:
    """Measure, print the table and optionally write JSON; returns the figures."""
    t_end = 200.0 if quick else 1000.0
    repeats = 1 if quick else 3
    field = preset("field")
    ref = simulate_reference(field, t_end, wob=WOB, rtol=1e-11, atol=1e-11)
    period_ref = settled_period(ref.event_t, ref.event_kind, t_end / 2)

    # SciPy: the loosest tolerance whose settled period is within PERIOD_RTOL of the reference
    scipy_choice = None
    for rtol in (1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10):
        try:
            run = simulate_reference(field, t_end, wob=WOB, rtol=rtol, atol=rtol * 1e-2, method="RK45")
            err = abs(settled_period(run.event_t, run.event_kind, t_end / 2) / period_ref - 1)
        except (ValueError, OverflowError):  # too loose: steps overshoot the switch wildly
            continue
        if err <= PERIOD_RTOL:
            scipy_choice = (rtol, err, run.n_rhs)
            break
    if scipy_choice is None:
        raise RuntimeError("no SciPy tolerance reached the period accuracy")
    rtol = scipy_choice[0]
    scipy_time = best_time(
        lambda: simulate_reference(field, t_end, wob=WOB, rtol=rtol, atol=rtol * 1e-2, method="RK45"), repeats
    )

    # ours: the largest step with the same accuracy
    our_choice = None
    for h in (0.25, 0.2, 0.125, 0.1, 0.08, 0.05, 0.04, 0.025, 0.02, 0.01):
        try:
            err = abs(_our_period(t_end, h) / period_ref - 1)
        except ValueError:
            continue
        if err <= PERIOD_RTOL:
            our_choice = (h, err)
            break
    if our_choice is None:
        raise RuntimeError("no step reached the period accuracy")
    h = our_choice[0]
    our_time = best_time(lambda: simulate(field, t_end, wob=WOB, time_step=h), repeats * 3)

    # batched throughput on a spread of WOBs (a mix of rotation, stick-slip and sticking)
    rng = np.random.default_rng(0)
    throughput = {}
    dt = 0.01
    for n_b in (1, 64, 1024):
        plist = [field.replace(wob=float(w)) for w in rng.uniform(1.0e4, 5.0e4, n_b)]
        z0 = np.tile(initial_state(field), (n_b, 1))
        steps = max(200, int((2e5 if quick else 2e7) / n_b))
        simulate_batch(plist, z0, dt * 2, time_step=dt)
        secs = best_time(
            lambda plist=plist, z0=z0, steps=steps: simulate_batch(plist, z0, steps * dt, time_step=dt), repeats
        )
        throughput[n_b] = n_b * steps / secs
        if n_b == 1:
            floor_rate = _floor_rate(plist[0], dt, steps, repeats)
        if n_b == 1024:  # the same batch on the scalar batch kernel: one string at a time per thread
            simulate_batch(plist, z0, dt * 2, time_step=dt, lanes=False)
            scalar_secs = best_time(
                lambda plist=plist, z0=z0, steps=steps: simulate_batch(
                    plist, z0, steps * dt, time_step=dt, lanes=False
                ),
                repeats,
            )
            scalar_rate = n_b * steps / scalar_secs

    # the one string above is a draw of the WOB that sticks for good (as most strings of
    # the spread do); one in stick-slip spends its steps sliding, where the friction law's
    # exp is on the critical path: measured too, beside the floor on the same string
    slipping = field.replace(wob=STICK_SLIP_WOB)
    z1 = initial_state(field)[None, :].copy()
    steps = int(2e5 if quick else 2e7)
    simulate_batch([slipping], z1, dt * 2, time_step=dt)
    secs = best_time(lambda: simulate_batch([slipping], z1, steps * dt, time_step=dt), repeats)
    stick_slip_rate = steps / secs
    stick_slip_floor = _floor_rate(slipping, dt, steps, repeats)

    # overhead of one compiled call (no work): raw kernel and the Python wrapper
    p = np.ascontiguousarray(pack(field)[None, :])
    ctrl = np.ascontiguousarray(controls(field)[None, :])
    z = initial_state(field)[None, :].copy()
    modes = np.zeros(1, dtype=np.int64)
    stats = np.zeros((1, 3))
    n_calls = 2000 if quick else 20000
    K.advance_batch4(z, modes, p, ctrl, dt, 0, stats)  # compile for these array types first
    t0 = time.perf_counter()
    for _ in range(n_calls):
        K.advance_batch4(z, modes, p, ctrl, dt, 0, stats)
    raw_overhead = (time.perf_counter() - t0) / n_calls
    t0 = time.perf_counter()
    for _ in range(n_calls // 10):
        simulate_batch(field, z, dt, time_step=dt)
    wrapper_overhead = (time.perf_counter() - t0) / (n_calls // 10)

    jit = _first_call_times(cold=not quick)

    figures = {
        "first_call_s": jit,
        "machine": {"cpus": os.cpu_count(), "python": platform.python_version(), "numba_threads": _numba_threads()},
        "t_end_s": t_end,
        "period_reference_s": period_ref,
        "reference": {"method": "DOP853", "rtol": 1e-11, "n_rhs": ref.n_rhs},
        "scipy": {"method": "RK45", "rtol": rtol, "period_rel_error": scipy_choice[1], "wall_s": scipy_time},
        "ours": {
            "method": "RK4 + located switches",
            "time_step_s": h,
            "period_rel_error": our_choice[1],
            "wall_s": our_time,
        },
        "speedup_vs_scipy": scipy_time / our_time,
        "throughput_substeps_per_s": {str(k): v for k, v in throughput.items()},
        "plain_rk4_substeps_per_s": floor_rate,
        "scalar_batch_1024_substeps_per_s": scalar_rate,
        "one_string_stick_slip": {"wob_N": STICK_SLIP_WOB, "ours": stick_slip_rate, "floor": stick_slip_floor},
        "call_overhead_us": {"kernel": raw_overhead * 1e6, "simulate_batch": wrapper_overhead * 1e6},
    }
    print("\n".join(simulator_report_lines(figures)))
    if json_path:
        atomic_write_text(json_path, json.dumps(figures, indent=2) + "\n")
    return figures


def _floor_rate(params: Any, dt: float, steps: int, repeats: int) -> float:
    """Substeps/s of the plain scalar RK4 (bench_floor) on the string ``params``, at step ``dt``."""
    floor_p = plain_parameters(params, params.wob)
    z0 = initial_state(params)[:7].copy()
    plain_rk4(z0.copy(), floor_p, dt, 10)  # compile first
    return steps / best_time(lambda: plain_rk4(z0.copy(), floor_p, dt, steps), repeats)


def _first_call_times(cold: bool = True) -> dict[str, float | None]:
    """Import plus a first simulation, and a first env step, in new processes.

    Each runs with an empty JIT cache, then again on the cache just written. Without
    ``cold`` only the cached figures are measured, against the project's own cache.
    """
    import subprocess
    import sys
    import tempfile

    codes = {
        "": "from drill_env import preset, simulate; simulate(preset('field'), 10.0)",
        "env_": (
            "import gymnasium as gym, drill_env; e = gym.make('drill_env/DrillString-v0'); "
            "e.reset(seed=0); e.step(e.action_space.sample())"
        ),
    }
    out: dict[str, float | None] = {"cold_cache": None, "env_cold_cache": None}
    for prefix, body in codes.items():
        code = f"import time; t0 = time.perf_counter(); {body}; print(time.perf_counter() - t0)"
        with tempfile.TemporaryDirectory() as cache:
            env = {**os.environ, "NUMBA_CACHE_DIR": cache} if cold else dict(os.environ)
            for label in ("cold_cache", "warm_cache") if cold else ("warm_cache",):
                res = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
                out[prefix + label] = float(res.stdout.strip().splitlines()[-1])
    return out


def _numba_threads() -> int:
    import numba

    return int(numba.config.NUMBA_NUM_THREADS)


def simulator_report_lines(f: dict[str, Any]) -> list[str]:
    """The simulator table as markdown, from :func:`run_simulator_bench`'s figures (``bench --json``'s ``simulator``).

    What ``bench --suite simulator`` prints, and what the docs' generated simulator table is
    (``docs/gen_tables.py``): the measures padded to one width a column, then the machine.
    """
    t_end = f["t_end_s"]
    rows = [
        ("settled period, field 30 kN (s)", f"{f['period_reference_s']:.6f} (DOP853 rtol 1e-11)", "", ""),
        (
            f"SciPy solve_ivp RK45, rtol {f['scipy']['rtol']:.0e}: {t_end:.0f} s",
            f"{f['scipy']['wall_s'] * 1e3:.1f} ms",
            f"period err {f['scipy']['period_rel_error']:.1e}",
            "1x",
        ),
        (
            f"drill_env RK4, step {f['ours']['time_step_s']:g} s: {t_end:.0f} s",
            f"{f['ours']['wall_s'] * 1e3:.2f} ms",
            f"period err {f['ours']['period_rel_error']:.1e}",
            f"{f['speedup_vs_scipy']:.0f}x (target >= 300x)",
        ),
    ]
    for n_b, v in f["throughput_substeps_per_s"].items():
        target = {"1": " (target >= 25 M/s)", "1024": " (target >= 60 M/s)"}.get(n_b, "")
        rows.append(
            (
                f"batched, {n_b} strings",
                f"{v / 1e6:.2f} M substeps/s",
                "",
                f"{v / f['throughput_substeps_per_s']['1']:.1f}x one string{target}",
            )
        )
    scalar = f.get("scalar_batch_1024_substeps_per_s")
    if scalar:
        lanes = f["throughput_substeps_per_s"]["1024"]
        rows.append(
            (
                "batched, 1024 strings, scalar kernel (no SIMD lanes)",
                f"{scalar / 1e6:.2f} M substeps/s",
                "",
                f"lanes {lanes / scalar:.2f}x it",
            )
        )
    floor = f["plain_rk4_substeps_per_s"]
    one = f["throughput_substeps_per_s"]["1"]
    rows.append(
        (
            "floor: plain scalar RK4 (bench_floor), 1 string",
            f"{floor / 1e6:.2f} M substeps/s",
            f"{1e9 / floor:.0f} ns a substep",
            f"ours {one / floor:.1f}x it on one string (target >= 6x)",
        )
    )
    sl = f.get("one_string_stick_slip")
    if sl:
        rows.append(
            (
                f"1 string in stick-slip ({sl['wob_N'] / 1e3:g} kN)",
                f"{sl['ours'] / 1e6:.2f} M substeps/s",
                f"floor {sl['floor'] / 1e6:.2f} M",
                f"ours {sl['ours'] / sl['floor']:.1f}x the floor",
            )
        )
    rows.append(("one compiled call, no work", f"{f['call_overhead_us']['kernel']:.1f} us", "", ""))
    jit = f["first_call_s"]
    for prefix, what in (("", "first simulate"), ("env_", "first gym.make(DrillString-v0).step()")):
        cold = jit.get(prefix + "cold_cache")
        if cold is not None:
            rows.append((f"{what}, empty JIT cache", f"{cold:.1f} s", "", "target <= 10 s"))
        warm = jit[prefix + "warm_cache"]
        ratio = f"{cold / warm:.0f}x faster" if cold is not None else ""
        rows.append((f"{what}, cache written", f"{warm:.2f} s", "", ratio))
    rows.append(("simulate_batch wrapper, 1 step", f"{f['call_overhead_us']['simulate_batch']:.1f} us", "", ""))
    widths = [max(len(r[i]) for r in rows) for i in range(4)]
    header = ("measure", "value", "accuracy", "ratio")
    widths = [max(w, len(h)) for w, h in zip(widths, header)]
    lines = [
        "| " + " | ".join(h.ljust(w) for h, w in zip(header, widths)) + " |",
        "|" + "|".join("-" * (w + 2) for w in widths) + "|",
    ]
    lines += ["| " + " | ".join(c.ljust(w) for c, w in zip(r, widths)) + " |" for r in rows]
    m = f["machine"]
    return [*lines, "", f"{m['cpus']} CPUs, numba threads {m['numba_threads']}, Python {m['python']}"]


CLOSED_LOOP_S = 200.0
"""Simulated seconds of the rigid-top bench's closed-loop run (long enough that the kernel, not the call, is timed)."""
RIGID_TOP_WOB = 700.0
"""WOB (N) of the rigid-top bench's closed-loop run: inside the calibrated rig's stick-slip range (F2 621 N).

At the preset's own WOB (the record's median, 585 N) the model rotates at a constant
WOB, and both chains would agree trivially."""


def run_rigid_top_bench(quick: bool = False) -> dict[str, Any]:
    """The calibrated rig with its top assembly rigid (the preset) against the stiff springs it replaces.

    One run, side by side: the WOB diagram's continuation (wall time and special points),
    a free-running closed-loop record (wall time, stick fraction, period) and the
    calibrated env's control steps per second. ``quick`` leaves out the stiff chain's
    continuation (minutes).
    """
    import gymnasium as gym

    from drill_env.calibration.closed_loop import _closed_loop_measures, closed_loop_run
    from drill_env.continuation.diagram import compute_diagram

    rigid = preset("rig-calibrated")
    stiff = rigid.replace(rigid_joint_ratio=0.0, time_step=1.0e-4)
    chains = {"rigid top (preset)": rigid, "stiff springs": stiff}
    rows: dict[str, dict[str, Any]] = {}
    for name, q in chains.items():
        row: dict[str, Any] = {"bodies": q.n_disks, "time_step_s": q.time_step}
        closed_loop_run([q], 0.1, RIGID_TOP_WOB, 1e-3)  # compile outside the timing
        t0 = time.perf_counter()
        run = closed_loop_run([q], CLOSED_LOOP_S, RIGID_TOP_WOB, 1e-3)
        row["closed_loop_s"] = time.perf_counter() - t0
        m = _closed_loop_measures(run, 1000.0)[0]
        row["stick_fraction"], row["period_s"] = m["stick_fraction"], m["period_s"]
        z0 = initial_state(q)[None, :]
        simulate_batch(q, z0, 0.1)  # compile outside the timing
        row["simulate_s"] = best_time(lambda q=q, z0=z0: simulate_batch(q, z0, CLOSED_LOOP_S), 3)
        # the calibrated task's own env, at its model's time step (time_step: null)
        env = gym.make(
            "drill_env/DrillRigCalibrated-v0",
            model="rig-calibrated",
            posterior="rig-calibrated",
            target_speed=4.0,
            overrides=_changes(q, rigid),
        )
        row["env_time_step_s"] = env.unwrapped.cfg.time_step
        env.reset(seed=0)
        action = env.action_space.sample() * 0.0
        n_steps = 1000 if quick else 5000
        t0 = time.perf_counter()
        for _ in range(n_steps):
            _, _, term, trunc, _ = env.step(action)
            if term or trunc:
                env.reset()
        row["env_steps_per_s"] = n_steps / (time.perf_counter() - t0)
        env.close()
        if not (quick and q is stiff):
            compute_diagram(q, "wob", 0.0, 1000.0)  # warm caches, as for the field diagram
            t0 = time.perf_counter()
            diagram = compute_diagram(q, "wob", 0.0, 1000.0)
            row["continuation_s"] = time.perf_counter() - t0
            row["special_points"] = {s.label: s.value for s in diagram.special_points}
        rows[name] = row
    a, b = rows["rigid top (preset)"], rows["stiff springs"]
    ratio = {
        "simulate": b["simulate_s"] / a["simulate_s"],
        "closed_loop": b["closed_loop_s"] / a["closed_loop_s"],
        "env_steps": a["env_steps_per_s"] / b["env_steps_per_s"],
    }
    if "continuation_s" in b:
        ratio["continuation"] = b["continuation_s"] / a["continuation_s"]
    figures = {
        "rows": rows,
        "speedup": ratio,
        "closed_loop_simulated_s": CLOSED_LOOP_S,
        "closed_loop_wob_N": RIGID_TOP_WOB,
    }
    print("\n".join(rigid_top_report_lines(figures)))
    return figures


def rigid_top_report_lines(figures: dict[str, Any]) -> list[str]:
    """The rigid-top table, ratios, from :func:`run_rigid_top_bench`'s figures (``bench --json``'s ``rigid-top``).

    What ``bench --suite rigid-top`` prints, and what the docs' generated table is (``docs/gen_tables.py``).
    """
    sim_s, wob = figures["closed_loop_simulated_s"], figures["closed_loop_wob_N"]
    lines = [
        "| rig-calibrated | bodies, step | continuation 0-1000 N | F2 / GR-SL / H / BEB (N) "
        f"| simulate {sim_s:g} s | closed loop {sim_s:g} s at {wob:g} N, sampled at 1 kHz "
        "| stick fraction, period "
        "| DrillRigCalibrated-v0 steps/s |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for name, r in figures["rows"].items():
        sp = r.get("special_points", {})
        points = " / ".join(f"{sp[k]:.1f}" if k in sp else "-" for k in ("F2", "GR-SL", "H", "BEB"))
        cont = f"{r['continuation_s']:.1f} s" if "continuation_s" in r else "(not run: --quick)"
        period = f"{r['period_s']:.3f} s" if r["period_s"] else "-"
        lines.append(
            f"| {name} | {r['bodies']}, {r['time_step_s'] * 1e3:g} ms | {cont} | {points} | {r['simulate_s']:.3f} s "
            f"| {r['closed_loop_s']:.3f} s "
            f"| {r['stick_fraction']:.3f}, {period} | {r['env_steps_per_s']:.0f} |"
        )
    return [
        *lines,
        "",
        "rigid over stiff: "
        + ", ".join(f"{k.replace('_', ' ')} {v:.1f}x faster" for k, v in figures["speedup"].items())
        + " (target: continuation <= 20 s)",
    ]


def _changes(q: Any, base: Any) -> dict[str, float]:
    """The fields of ``q`` that differ from ``base`` (the env's model overrides)."""
    return {k: v for k, v in q.to_dict().items() if v != getattr(base, k)}


PUBLISHED_WAVE_SOLVER = {
    "name": "published numba wave solver (DrillPyze README: 3,337 m at 10 m cells, torsional only)",
    "real_time_factor": 200.0,
    "cells": 334,
    "time_step_s": 1.85e-3,
}
"""What a published solver reports for itself (not measured here): its rate per cell is what the target names."""


WAVE_SINGLE_ROW = "Well A, 10 m cells, stick-slip (one core)"
"""The wave bench's row every other row is compared with."""


def run_wave_bench(quick: bool = False) -> dict[str, Any]:
    """The distributed string against the lumped one, in one run: real-time factors, cost per cell update, batches.

    Rows: the paper's four-disk field string (the lumped tier) on one core; Well A on the
    wave solver at 10 m cells on one core, off bottom in stick-slip under the stiff PI; 64
    wells batched on every core. The published solver's own figures stand beside them as it
    reports them (its rate per cell update), not re-measured.
    """
    import numba

    from drill_env.dynamics import wave
    from drill_env.well import well

    t_sim = 20.0 if quick else 120.0
    lumped = preset("field")
    simulate(lumped, 1.0, wob=STICK_SLIP_WOB)  # compile outside the timing
    lumped_s = best_time(lambda: simulate(lumped, t_sim, wob=STICK_SLIP_WOB), 3)
    w = well("well-a").replace(rpm=40)
    grid = wave.discretise(w, 10.0)
    drive = wave.stiff_pi(w)
    wave.simulate_well(grid, 1.0, drive)  # compile outside the timing
    single_s = best_time(lambda: wave.simulate_well(grid, t_sim, drive, record_dt=0.01), 3)
    cell_updates = grid.n * round(t_sim / grid.dt)
    n_batch = 64
    lanes = [wave.discretise(w.replace(rpm=30 + 0.5 * i), 10.0) for i in range(n_batch)]
    drives = [wave.stiff_pi(g.well) for g in lanes]
    wave.WellBatch(lanes[:2], drives[:2]).advance(0.5)  # compile the parallel kernel

    def batch_run() -> None:
        wave.WellBatch(lanes, drives).advance(t_sim)

    batch_s = best_time(batch_run, 2)
    import gymnasium as gym

    env = gym.make("drill_env/DrillStringWave-v0")
    env.reset(seed=0, options={"start": "stick-slip"})
    hold = np.zeros(env.action_space.shape, dtype=np.float32)
    n_env = 500 if quick else 3000
    for _ in range(20):
        env.step(hold)
    stepping, resets = 0.0, []
    for _ in range(n_env):
        t0 = time.perf_counter()
        _, _, _, truncated, _ = env.step(hold)
        stepping += time.perf_counter() - t0
        if truncated:  # a reset draws a new target: its first stick-slip start runs the warm-up
            t0 = time.perf_counter()
            env.reset()
            resets.append(time.perf_counter() - t0)
    env_rate = n_env / stepping
    pub = PUBLISHED_WAVE_SOLVER
    pub_ns = 1e9 / (pub["real_time_factor"] * pub["cells"] / pub["time_step_s"])
    rows = {
        "lumped four-disk field string (one core)": {"real_time_factor": t_sim / lumped_s},
        WAVE_SINGLE_ROW: {
            "real_time_factor": t_sim / single_s,
            "ns_per_cell_update": 1e9 * single_s / cell_updates,
            "cells": grid.n,
            "time_step_s": grid.dt,
        },
        f"{n_batch} wells batched ({numba.config.NUMBA_NUM_THREADS} threads), aggregate": {
            "real_time_factor": n_batch * t_sim / batch_s,
            "ns_per_cell_update": 1e9 * batch_s / (n_batch * cell_updates),
        },
        pub["name"]: {"real_time_factor": pub["real_time_factor"], "ns_per_cell_update": pub_ns, "cells": pub["cells"]},
    }
    reset_ms = 1e3 * float(np.mean(resets)) if resets else 0.0
    rows["DrillStringWave-v0"] = {"steps_per_s": env_rate, "reset_ms": reset_ms, "resets": len(resets)}
    figures = {"rows": rows, "simulated_s": t_sim}
    print("\n".join(wave_report_lines(figures)))
    return figures


def wave_report_lines(figures: dict[str, Any]) -> list[str]:
    """The wave table, env rate and targets, from :func:`run_wave_bench`'s figures (``bench --json``'s ``wave``).

    What ``bench --suite wave`` prints, and what the docs' generated table is (``docs/gen_tables.py``).
    """
    rows = {k: r for k, r in figures["rows"].items() if k != "DrillStringWave-v0"}
    single = rows[WAVE_SINGLE_ROW]
    batch = next(r for k, r in rows.items() if " wells batched (" in k)
    pub_ns = rows[PUBLISHED_WAVE_SOLVER["name"]]["ns_per_cell_update"]
    env = figures["rows"]["DrillStringWave-v0"]
    lines = [
        f"| {figures['simulated_s']:g} s simulated | real time x | ns per cell update | against Well A on one core |",
        "|---|---|---|---|",
    ]
    for name, r in rows.items():
        ns = f"{r['ns_per_cell_update']:.2f}" if "ns_per_cell_update" in r else ""
        lines.append(
            f"| {name} | {r['real_time_factor']:,.0f} | {ns} "
            f"| {r['real_time_factor'] / single['real_time_factor']:.2f} |"
        )
    return [
        *lines,
        "",
        f"DrillStringWave-v0 (Well A, setpoint mode, 0.1 s control period): {env['steps_per_s']:,.0f} steps/s "
        f"(target 3,000); {env['resets']} resets, {env['reset_ms']:.0f} ms each (a new target's stick-slip start "
        "simulates its warm-up once)",
        f"targets: Well A at 10 m >= 1000x real time on one core ({single['real_time_factor']:,.0f}x); 64 wells "
        f">= 4x that in aggregate ({batch['real_time_factor'] / single['real_time_factor']:.1f}x); "
        "cost per cell update "
        f"{pub_ns / single['ns_per_cell_update']:.1f}x below the published solver's own figure",
    ]
