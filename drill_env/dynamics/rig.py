"""The paper's twelve lab-rig tests (its Table 3) run on the rig model.

Each test sets a shaft, a friction level (break-away torque ``T_0``, hence the WOB) and
a motor speed. The paper sets the speed with the motor voltage; here the armature
voltage is found by a bracketed secant search so that the settled mean top speed hits
the test's speed. Measures come from :func:`drill_env.dynamics.analysis.summarize` plus
the rig-specific ones the paper discusses: the burst of bit speed after each stick
phase and the motor current while stuck against while slipping.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from drill_env.dynamics import bit
from drill_env.dynamics import kernels as K
from drill_env.dynamics.analysis import summarize
from drill_env.dynamics.model import Trajectory, simulate
from drill_env.params import RIG_FRICTION_LEVELS, RIG_TESTS, ModelParams, preset

__all__ = ["RigTest", "rig_test_figures", "rig_test_lines", "rig_wob", "run_rig_test", "run_rig_tests"]

T_END = 60.0
T_SETTLE = 20.0


@dataclass(frozen=True)
class RigTest:
    """One rig test: its setting, the voltage found, and the settled measures."""

    shaft: int
    level: int
    target_speed: float
    voltage: float
    summary: dict[str, Any]
    peak_bit_speed_after_stick: float | None
    current_stuck: float | None
    current_slipping: float | None

    @property
    def sticks(self) -> bool:
        """Whether the bit sticks in the settled part of the run."""
        return bool(self.summary["stick_fraction"] > 0)


def rig_wob(params: ModelParams, level: int) -> float:
    """WOB (N) that gives friction level ``level``'s break-away torque."""
    return bit.wob_for_load(params, RIG_FRICTION_LEVELS[level] / (params.mu_sb * params.R_b))


def _run(params: ModelParams, wob: float, volts: float) -> Trajectory:
    return simulate(params, T_END, wob=wob, command=min(volts, params.voltage_max), record_every=10)


def _voltage_guess(params: ModelParams, wob: float, speed: float) -> float:
    kinetic = params.R_b * bit.bit_load(params, wob) * bit.friction_coefficient(params, speed)
    load = kinetic + (params.c_rt + params.c_rb) * speed
    return params.gear_ratio * params.emf_constant * speed + params.armature_resistance * load / (
        params.gear_ratio * params.torque_constant
    )


def _burst_and_current(traj: Trajectory) -> tuple[float | None, float | None, float | None]:
    settled = traj.t >= T_SETTLE
    breaks = [e.t for e in traj.events if e.kind == "stick->slip" and e.t >= T_SETTLE]
    entries = [e.t for e in traj.events if e.kind == "slip->stick" and e.t >= T_SETTLE]
    peaks = []
    for b in breaks:
        nxt = [e for e in entries if e > b]
        if nxt:
            window = (traj.t > b) & (traj.t < nxt[0])
            if window.any():
                peaks.append(traj.bit_speed[window].max())
    stuck = settled & (traj.mode == K.STICK)
    slipping = settled & (traj.mode != K.STICK)
    return (
        float(np.mean(peaks)) if peaks else None,
        float(traj.current[stuck].mean()) if stuck.any() else None,
        float(traj.current[slipping].mean()) if slipping.any() else None,
    )


def run_rig_test(shaft: int, level: int, speed: float, params: ModelParams | None = None) -> RigTest:
    """Run one test: find the voltage for ``speed`` (rad/s) and measure the settled run."""
    params = preset(f"rig-shaft{shaft}") if params is None else params
    wob = rig_wob(params, level)
    volts = min(_voltage_guess(params, wob, speed), params.voltage_max)
    history: list[tuple[float, float]] = []
    lo: float | None = None
    hi: float | None = None
    for _ in range(10):
        traj = _run(params, wob, volts)
        measured = summarize(traj, T_SETTLE)["mean_table_speed"]
        history.append((volts, measured))
        if abs(measured - speed) < 0.02:
            break
        if measured < speed:
            lo = volts
        else:
            hi = volts
        if len(history) == 1:
            new = volts + (speed - measured) * params.gear_ratio * params.emf_constant
        else:
            (va, wa), (vb, wb) = history[-2], history[-1]
            slope = (wb - wa) / (vb - va) if vb != va else 0.0
            new = (
                vb + (speed - wb) / slope
                if slope > 1e-9
                else vb + (speed - wb) * params.gear_ratio * params.emf_constant
            )
        if lo is not None and hi is not None and not min(lo, hi) < new < max(lo, hi):
            new = 0.5 * (lo + hi)
        volts = min(new, params.voltage_max)
    summary = summarize(traj, T_SETTLE)
    peak, i_stuck, i_slip = _burst_and_current(traj)
    return RigTest(shaft, level, speed, float(volts), summary, peak, i_stuck, i_slip)


def run_rig_tests() -> list[RigTest]:
    """All twelve tests of the paper, in its order."""
    return [run_rig_test(shaft, level, speed) for shaft, level, speed in RIG_TESTS]


def rig_test_figures(tests: list[RigTest]) -> list[dict[str, Any]]:
    """The tests' settings and measures as JSON-friendly dicts, in their order (what ``rig-tests --json`` writes)."""
    return [
        {
            "shaft": r.shaft,
            "level": r.level,
            "breakaway_torque": RIG_FRICTION_LEVELS[r.level],
            "target_speed": r.target_speed,
            "voltage": r.voltage,
            "sticks": r.sticks,
            "stick_fraction": r.summary["stick_fraction"],
            "stick_duration_s": r.summary.get("stick_duration_s"),
            "period_s": r.summary.get("period_s"),
            "mean_table_speed": r.summary["mean_table_speed"],
            "peak_bit_speed_after_stick": r.peak_bit_speed_after_stick,
            "current_stuck": r.current_stuck,
            "current_slipping": r.current_slipping,
        }
        for r in tests
    ]


def rig_test_lines(figures: list[dict[str, Any]]) -> list[str]:
    """The tests as a markdown table, one row each (``rig-tests`` prints it; docs/rig.md holds it)."""

    def num(x: float | None, fmt: str) -> str:
        # a measure that does not apply (no stick phase, hence no period or burst) is a dash
        return "-" if x is None else format(x, fmt)

    lines = [
        "| shaft | level | T0 (N m) | motor speed (rad/s) | voltage (V) | sticks | stick fraction | stick phase (s) "
        "| period (s) | burst after stick (rad/s) | current stuck / slipping (A) |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for f in figures:
        lines.append(
            f"| {f['shaft']} | {f['level']} | {f['breakaway_torque']:.2f} | {f['target_speed']:.1f} "
            f"| {f['voltage']:.2f} | {'yes' if f['sticks'] else 'no'} | {f['stick_fraction']:.3f} "
            f"| {num(f['stick_duration_s'], '.3f')} | {num(f['period_s'], '.3f')} "
            f"| {num(f['peak_bit_speed_after_stick'], '.2f')} "
            f"| {num(f['current_stuck'], '.2f')} / {num(f['current_slipping'], '.2f')} |"
        )
    return lines
