"""Stick-slip measures of a trajectory: period, stick duration, stick fraction, SSI.

All measures are taken on the settled part of a run (after ``transient`` seconds) and,
when the motion is periodic, over whole stick-slip cycles between break-away events,
using the located event times and states rather than the sampled grid.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from drill_env.dynamics import kernels as K
from drill_env.dynamics.model import Trajectory

__all__ = ["summarize", "stick_slip_index", "stick_fraction_of_trace"]


def stick_slip_index(bit_speed: np.ndarray) -> float | None:
    """SSI = (max - min) / (2 mean) of bit speed; ``None`` when the mean speed is not positive."""
    bit_speed = np.asarray(bit_speed, dtype=float)
    mean = float(bit_speed.mean())
    if not mean > 0:
        return None
    return float((bit_speed.max() - bit_speed.min()) / (2.0 * mean))


def stick_fraction_of_trace(bit_speed: np.ndarray, threshold: float = 1e-9) -> float:
    """Fraction of samples with bit speed at or below ``threshold`` (for sampled traces)."""
    bit_speed = np.asarray(bit_speed, dtype=float)
    return float(np.mean(np.abs(bit_speed) <= threshold))


def _bit_angle(traj: Trajectory, state: np.ndarray) -> float:
    idx = traj.index
    return float(state[idx.table_angle] + state[idx.twists()].sum())


def summarize(traj: Trajectory, transient: float | None = None) -> dict[str, Any]:
    """Settled stick-slip measures of ``traj`` as a JSON-friendly dict.

    Keys: ``t_end``, ``transient_s``, ``stick_slip``, ``periodic``, ``period_s``,
    ``stick_duration_s``, ``stick_fraction``, ``mean_bit_speed``, ``ssi``,
    ``n_stick_events``, ``n_cycles``, ``max_bit_speed``, ``min_bit_speed``,
    ``mean_table_speed``. ``transient`` defaults to half of the run. Period, stick
    duration and SSI are ``None`` where they do not apply (no stick-slip, or no motion).
    """
    t_end = float(traj.t[-1])
    transient = 0.5 * t_end if transient is None else float(transient)
    if not 0 <= transient < t_end:
        raise ValueError(f"transient = {transient} s must be in [0, t_end) = [0, {t_end})")
    window = traj.t >= transient
    bit_speed = traj.bit_speed[window]
    # break-away: leaving stick (to slip, or into the Karnopp band's driven modes)
    breakaways = [e for e in traj.events if e.from_mode == "stick" and e.t >= transient]
    entries = [e for e in traj.events if e.to_mode == "stick" and e.t >= transient]
    out: dict[str, Any] = {
        "t_end": t_end,
        "transient_s": transient,
        "n_stick_events": len(entries),
        "max_bit_speed": float(bit_speed.max()),
        "min_bit_speed": float(bit_speed.min()),
        "mean_table_speed": float(traj.table_speed[window].mean()),
    }
    if len(breakaways) >= 2:
        t0, t1 = breakaways[0].t, breakaways[-1].t
        span = t1 - t0
        periods = np.diff([e.t for e in breakaways])
        # stick time inside whole cycles, from the located switch times
        stuck = 0.0
        durations = []
        entry_t = None
        for e in traj.events:
            if e.t < t0 or e.t > t1:
                continue
            if e.to_mode == "stick":
                entry_t = e.t
            elif e.from_mode == "stick" and entry_t is not None:
                durations.append(e.t - entry_t)
                stuck += e.t - entry_t
                entry_t = None
        in_cycles = (traj.t >= t0) & (traj.t <= t1)
        mean_speed = (_bit_angle(traj, breakaways[-1].state) - _bit_angle(traj, breakaways[0].state)) / span
        out.update(
            stick_slip=True,
            periodic=bool(periods.std() <= 1e-3 * periods.mean()),
            period_s=float(periods.mean()),
            stick_duration_s=float(np.mean(durations)) if durations else None,
            stick_fraction=stuck / span,
            mean_bit_speed=float(mean_speed),
            ssi=stick_slip_index(traj.bit_speed[in_cycles]) if in_cycles.sum() > 1 else None,
            n_cycles=len(periods),
        )
        return out
    # no whole cycle in the window: rotation, permanent sticking, or too short a run
    i0 = int(np.argmax(window))
    span = t_end - float(traj.t[i0])
    stuck = float(traj.stuck_time[i0 + 1 :].sum())
    mean_speed = (_bit_angle(traj, traj.states[-1]) - _bit_angle(traj, traj.states[i0])) / span if span > 0 else 0.0
    stuck_all = bool(np.all(traj.mode[window] == K.STICK))
    out.update(
        stick_slip=False if (stuck_all or not entries) else None,
        periodic=False,
        period_s=None,
        stick_duration_s=None,
        stick_fraction=1.0 if stuck_all else (stuck / span if span > 0 else 0.0),
        mean_bit_speed=0.0 if stuck_all else float(mean_speed),
        ssi=None if stuck_all else stick_slip_index(bit_speed),
        n_cycles=0,
    )
    if out["stick_slip"] is None:
        out["stick_slip"] = True
        out["note"] = "sticking seen but fewer than two break-aways after the transient: lengthen t_end"
    return out
