"""The attractor library: coexisting stable states across the multistable WOB window.

For a grid of WOB values strictly inside the window of a model, the library holds

* ``S1``: the constant-rotation equilibrium,
* ``S2``: the stable stick-slip cycle, as states sampled evenly in time along one period
  (each with its mode), plus period, slip and stick durations,
* ``S3``: the permanent-sticking equilibrium,

all as full kernel states (layout :class:`drill_env.dynamics.model.StateIndex`, table
angle 0). The file is versioned JSON; ``envs`` only reads it, and the libraries of the
shipped environment configurations are packaged in ``drill_env/data``.
"""

from __future__ import annotations

import json
import os
from typing import Any, Callable

import numpy as np

from drill_env.continuation.cycles import stick_slip_cycles
from drill_env.continuation.diagram import Diagram, compute_diagram
from drill_env.continuation.equilibria import stick_equilibrium
from drill_env.continuation.palc import Settings
from drill_env.continuation.system import ContinuationSystem
from drill_env.dynamics import kernels as K
from drill_env.dynamics.equilibria import constant_rotation_speed
from drill_env.dynamics.model import equilibrium_state, pack, simulate
from drill_env.io import atomic_write_text
from drill_env.params import ModelParams
from drill_env.starts import (  # noqa: F401 - the readers, re-exported where they used to live
    FORMAT,
    SHIPPED,
    VERSION,
    AttractorLibrary,
    load_library,
    shipped_library,
    shipped_path,
)

__all__ = [
    "FORMAT",
    "VERSION",
    "SHIPPED",
    "AttractorLibrary",
    "build_library",
    "load_library",
    "shipped_library",
    "shipped_path",
]


def _cycle_at(system: ContinuationSystem, diagram: Diagram, wob: float) -> np.ndarray:
    """Unknowns of the stable stick-slip cycle at ``wob``, corrected from the nearest branch point."""
    (branch,) = diagram.branch("periodic-stick-slip")
    stable = [p for p in branch.points if p["stable"]]
    if not stable:
        raise RuntimeError("no stable stick-slip cycles on the branch")
    p = min(stable, key=lambda p: abs(p["value"] - wob))
    free = [i for i in range(system.dim) if i != system.bit_speed]
    guess = np.concatenate(
        [system.reduce(np.array(p["start_state"]))[free], [p["slip_duration_s"], p["stick_duration_s"]]]
    )
    # max_points=1: only the fixed-WOB Newton correction that starts every branch
    one = stick_slip_cycles(system, guess, wob, 1.0, (wob - 1.0, wob + 1.0), Settings(max_points=1))
    return one.branch.points[0].u


def build_library(
    params: ModelParams,
    n_wob: int = 9,
    n_samples: int = 64,
    diagram: Diagram | None = None,
    progress: Callable[[str], None] | None = None,
) -> dict[str, Any]:
    """Compute the library document of ``params`` (continuation in WOB over 0..40 kN)."""
    say = progress or (lambda _m: None)
    if diagram is None:
        say("continuation in wob")
        diagram = compute_diagram(params, "wob", 0.0, 40000.0)
    window = diagram.multistable_window
    if window is None:
        raise ValueError(f"model {params.name!r} has no multistable window in 0..40000 N: no library to build")
    system = ContinuationSystem(params, "wob")
    grid = np.linspace(window["min"], window["max"], n_wob + 2)[1:-1]
    entries = []
    for wob in grid:
        say(f"attractors at wob = {wob:.1f} N")
        q = params.replace(wob=float(wob))
        s1 = equilibrium_state(q, constant_rotation_speed(q), float(wob))
        x3, _ = stick_equilibrium(system, float(wob))
        s3 = system.full(x3)
        u = _cycle_at(system, diagram, float(wob))
        n = system.dim
        free = [i for i in range(n) if i != system.bit_speed]
        xs = np.zeros(n)
        xs[free] = u[: n - 1]
        t_sl, t_st = float(u[n - 1]), float(u[n])
        period = t_sl + t_st
        # sample one period with the event-located integrator: each sample has its mode
        steps_per_sample = 8
        h = period / (n_samples * steps_per_sample)
        traj = simulate(
            q.replace(time_step=h),
            h * n_samples * steps_per_sample,
            initial=system.full(xs),
            record_every=steps_per_sample,
        )
        states = traj.states[:-1].copy()
        states[:, system.index.table_angle] = 0.0
        modes = traj.mode[:-1].copy()
        modes[0] = K.SLIP  # the cycle starts at break-away: on the surface, the bit is leaving stick
        closure = float(np.abs(system.reduce(traj.states[-1]) - xs).max())
        entries.append(
            {
                "wob": float(wob),
                "S1": [float(v) for v in s1],
                "S3": [float(v) for v in s3],
                "S2": {
                    "period_s": period,
                    "slip_duration_s": t_sl,
                    "stick_duration_s": t_st,
                    "closure_error": closure,
                    "modes": [int(m) for m in modes],
                    "states": [[float(v) for v in z] for z in states],
                },
            }
        )
    return {
        "format": FORMAT,
        "version": VERSION,
        "model": params.to_dict(),
        "packed_model": [float(v) for v in pack(params)],
        "window": [window["min"], window["max"]],
        "special_points": [s.to_json("wob") | {"state": None} for s in diagram.special_points],
        "entries": entries,
    }


def save_library(doc: dict[str, Any], path: str | os.PathLike[str]) -> None:
    """Write a library document atomically."""
    atomic_write_text(path, json.dumps(doc, indent=None, separators=(",", ":")) + "\n")
