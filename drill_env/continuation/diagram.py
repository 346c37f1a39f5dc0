"""The whole bifurcation diagram in one parameter: branches, special points, window.

:func:`compute_diagram` runs, in order,

1. the constant-rotation (slip) equilibria from the start value, locating the Hopf
   points ``H`` (with the first Lyapunov coefficient), folds ``F1`` and the boundary
   equilibrium ``BEB`` where the bit speed reaches 0;
2. the permanent-sticking equilibria and their own ``BEB`` (resting reaction torque
   equal to the break-away torque);
3. the cycles without sticking born at each ``H``, up to grazing ``GR-SL``;
4. the stick-slip cycles started at that grazing orbit (stick duration 0), through
   the fold of cycles ``F2``, until they shrink onto the boundary equilibrium.

It then reads off the **multistable window**, where rotation (S1), stick-slip (S2) and
permanent sticking (S3) are all stable. Branches that stop early say why.
"""

from __future__ import annotations

import json
import math
import os
import time
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from drill_env.continuation.cycles import (
    StickSlipBranch,
    grazing_orbit,
    min_bit_speed,
    nontrivial_multipliers,
    smooth_cycles_from_hopf,
    stick_slip_cycles,
    stick_slip_guess_from_simulation,
)
from drill_env.continuation.equilibria import (
    TEST_BEB,
    TEST_FOLD,
    TEST_HOPF,
    boundary_equilibrium_value,
    first_lyapunov_coefficient,
    slip_equilibria,
    stick_equilibria,
    stick_equilibrium,
)
from drill_env.continuation.palc import BranchPoint
from drill_env.continuation.system import ContinuationSystem
from drill_env.errors import ParameterError
from drill_env.io import atomic_write_text
from drill_env.params import ModelParams

__all__ = ["SpecialPoint", "DiagramBranch", "Diagram", "compute_diagram", "diagram_lines", "load_diagram"]

KINDS = ("equilibrium-slip", "equilibrium-stick", "periodic-smooth", "periodic-stick-slip")


def _complex_list(values: np.ndarray) -> list[list[float]]:
    return [[float(v.real), float(v.imag)] for v in values]


@dataclass
class SpecialPoint:
    """A located special point. ``stable_before/after`` refer to the branch order.

    ``state`` (where known) is a full kernel state (:class:`~drill_env.dynamics.model.StateIndex`).
    """

    label: str
    value: float
    mean_bit_speed: float
    period_s: float | None
    stable_before: bool | None
    stable_after: bool | None
    branch: str
    extra: dict[str, Any] = field(default_factory=dict)
    state: np.ndarray | None = None

    def to_json(self, parameter: str) -> dict[str, Any]:
        """JSON form; the parameter value is keyed by the parameter's name."""
        out = {
            "label": self.label,
            parameter: self.value,
            "mean_bit_speed": self.mean_bit_speed,
            "period_s": self.period_s,
            "stable_before": self.stable_before,
            "stable_after": self.stable_after,
            "branch": self.branch,
        }
        out.update(self.extra)
        if self.state is not None:
            out["state"] = [float(v) for v in self.state]
        return out


@dataclass
class DiagramBranch:
    """One branch: kind, points (dicts in JSON form but for the parameter key), stop reason."""

    kind: str
    points: list[dict[str, Any]]
    stop_reason: str

    def values(self) -> np.ndarray:
        """Parameter values of the points."""
        return np.array([p["value"] for p in self.points])

    def to_json(self, parameter: str) -> dict[str, Any]:
        """JSON form with the parameter keyed by name."""
        pts = []
        for p in self.points:
            q = {parameter: p["value"], **{k: v for k, v in p.items() if k != "value"}}
            pts.append(q)
        return {"kind": self.kind, "stop_reason": self.stop_reason, "n_points": len(pts), "points": pts}


@dataclass
class Diagram:
    """A one-parameter bifurcation diagram of a drill-string model."""

    parameter: str
    params: ModelParams
    start: float
    stop: float
    branches: list[DiagramBranch]
    special_points: list[SpecialPoint]
    multistable_window: dict[str, Any] | None
    timings_s: dict[str, float]
    warnings: list[str] = field(default_factory=list)
    # start data for two-parameter continuation (not serialised): label -> list of dicts
    seeds: dict[str, list[dict[str, Any]]] = field(default_factory=dict, repr=False)

    def special(self, label: str) -> list[SpecialPoint]:
        """Special points with ``label``."""
        return [s for s in self.special_points if s.label == label]

    def branch(self, kind: str) -> list[DiagramBranch]:
        """Branches of ``kind``."""
        return [b for b in self.branches if b.kind == kind]

    def summary_lines(self) -> list[str]:
        """The report ``python -m drill_env continuation`` prints: special points, window, branches, warnings."""
        return diagram_lines(self.to_json())

    def to_json(self) -> dict[str, Any]:
        """The JSON document written by ``--out``."""
        return {
            "format": "drill_env.diagram",
            "version": 1,
            "parameter": self.parameter,
            "range": [self.start, self.stop],
            "model": self.params.to_dict(),
            "special_points": [s.to_json(self.parameter) for s in self.special_points],
            "branches": [b.to_json(self.parameter) for b in self.branches],
            "multistable_window": self.multistable_window,
            "timings_s": self.timings_s,
            "warnings": self.warnings,
        }

    def save(self, path: str | os.PathLike[str], provenance: dict[str, Any] | None = None) -> None:
        """Write the JSON document atomically, with ``provenance`` (what made it) first when given."""
        doc = self.to_json() if provenance is None else {"provenance": provenance, **self.to_json()}
        atomic_write_text(path, json.dumps(doc, indent=1) + "\n")


def diagram_lines(doc: dict[str, Any]) -> list[str]:
    """The report ``continuation`` prints, from its JSON document (:meth:`Diagram.to_json`, or a ``--json`` file).

    Special points, the multistable window, each branch's length and why it stopped, the
    warnings and the time: one formatter for the command and for the docs' quotes of it.
    """
    par = doc["parameter"]
    lines = [f"{'label':6s} {par:>14s} {'mean bit speed':>15s} {'period (s)':>11s}  stable before/after"]
    for s in doc["special_points"]:
        period = f"{s['period_s']:11.4f}" if s["period_s"] is not None else f"{'-':>11s}"
        lines.append(
            f"{s['label']:6s} {s[par]:14.6g} {s['mean_bit_speed']:15.5f} {period}  "
            f"{s['stable_before']}/{s['stable_after']}"
        )
    w = doc["multistable_window"]
    lines.append(f"multistable window: {w['min']:.6g} .. {w['max']:.6g}" if w else "multistable window: none")
    lines += [f"branch {b['kind']}: {b['n_points']} points, stopped: {b['stop_reason']}" for b in doc["branches"]]
    lines += [f"warning: {warning}" for warning in doc["warnings"]]
    lines.append(f"computed in {doc['timings_s']['total']:.1f} s")
    return lines


def load_diagram(path: str | os.PathLike[str]) -> dict[str, Any]:
    """Read a diagram JSON document."""
    with open(path) as fh:
        return json.load(fh)


# -- the computation ----------------------------------------------------------------------


def _stable_eq(eig: np.ndarray) -> bool:
    return bool(eig.real.max() < 0)


def _stable_cycle(mults: np.ndarray, drop_zero: bool) -> tuple[bool, float]:
    rest, trivial_error = nontrivial_multipliers(mults)
    if drop_zero and len(rest):
        rest = np.delete(rest, int(np.argmin(np.abs(rest))))
    return bool(np.abs(rest).max() < 1.0) if len(rest) else True, trivial_error


def _neighbour_stability(points: list[dict[str, Any]], index: int) -> tuple[bool | None, bool | None]:
    before = points[index]["stable"] if 0 <= index < len(points) else None
    after = points[index + 1]["stable"] if 0 <= index + 1 < len(points) else None
    return before, after


def compute_diagram(
    params: ModelParams,
    parameter: str = "wob",
    start: float = 0.0,
    stop: float = 40000.0,
    progress: Callable[[str], None] | None = None,
) -> Diagram:
    """Compute the diagram of ``params`` in ``parameter`` over ``[start, stop]``."""
    if not (math.isfinite(start) and math.isfinite(stop)) or start == stop:
        raise ParameterError("start/stop", f"{{name}} must be two different finite values, got {start}, {stop}")
    say = progress or (lambda _msg: None)
    system = ContinuationSystem(params, parameter)
    lo, hi = sorted((start, stop))
    acc = _Accumulated()
    hopfs = _slip_stage(system, acc, say, start, stop)
    _sticking_stage(system, acc, say, lo, hi)
    grazing = _smooth_cycle_stage(system, acc, say, lo, hi, hopfs)
    _stick_slip_stage(system, acc, say, lo, hi, grazing)
    branches, specials, warnings, seeds, timings = acc.branches, acc.specials, acc.warnings, acc.seeds, acc.timings
    timings["total"] = float(sum(timings.values()))
    specials.sort(key=lambda s: s.value)
    window = multistable_window(branches, specials)
    return Diagram(parameter, params, start, stop, branches, specials, window, timings, warnings, seeds)


@dataclass
class _Accumulated:
    """What the four stages of :func:`compute_diagram` add to, in order."""

    branches: list[DiagramBranch] = field(default_factory=list)
    specials: list[SpecialPoint] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)
    seeds: dict[str, list[dict[str, Any]]] = field(
        default_factory=lambda: {label: [] for label in ("H", "F1", "BEB", "GR-SL", "F2")}
    )
    timings: dict[str, float] = field(default_factory=dict)


def _slip_stage(
    system: ContinuationSystem, acc: _Accumulated, say: Callable[[str], None], start: float, stop: float
) -> list[tuple[np.ndarray, float, float]]:
    """Stage 1: the constant-rotation branch with its H and F1 points; returns the Hopf points."""
    branches, specials, seeds, timings = acc.branches, acc.specials, acc.seeds, acc.timings
    # 1. slip equilibria
    t0 = time.perf_counter()
    say("equilibria (constant rotation)")
    eq = slip_equilibria(system, start, stop)
    eq_points = []
    # the branch's last point overshoots the boundary (bit speed < 0): end it at the
    # located boundary-equilibrium point instead
    beb_located = [pt for k, pt in eq.branch.special if k == TEST_BEB]
    eq_accepted = [pt for pt in eq.branch.points if pt.u[system.bit_speed] >= 0] + beb_located[:1]
    eq.branch.points = eq_accepted
    for pt in eq_accepted:
        x, v = eq.state(pt), eq.value(pt)
        eig = eq.eigenvalues(pt)
        eq_points.append(
            {
                "value": v,
                "mean_bit_speed": float(x[system.bit_speed]),
                "stable": _stable_eq(eig),
                "period_s": None,
                "eigenvalues": _complex_list(eig),
            }
        )
    branches.append(DiagramBranch("equilibrium-slip", eq_points, eq.branch.stop_reason))
    hopfs: list[tuple[np.ndarray, float, float]] = []
    for k, pt in eq.branch.special:
        x, v = eq.state(pt), eq.value(pt)
        idx = _branch_index(eq.branch.points, pt)
        before, after = _neighbour_stability(eq_points, idx)
        if k == TEST_HOPF:
            l1, omega = first_lyapunov_coefficient(system, x, v)
            hopfs.append((x, v, omega))
            seeds["H"].append({"value": v, "state": x.copy()})
            extra = {"lyapunov_coefficient": l1, "subcritical": bool(l1 > 0), "frequency_rad_s": omega}
            specials.append(
                SpecialPoint(
                    "H",
                    v,
                    float(x[system.bit_speed]),
                    2 * np.pi / omega,
                    before,
                    after,
                    KINDS[0],
                    extra,
                    system.full(x),
                )
            )
        elif k == TEST_FOLD:
            seeds["F1"].append({"value": v, "state": x.copy()})
            specials.append(
                SpecialPoint("F1", v, float(x[system.bit_speed]), None, before, after, KINDS[0], {}, system.full(x))
            )
        elif k == TEST_BEB:
            pass  # reported once, from the sticking equilibria below (same point, exact)
    timings["equilibria"] = time.perf_counter() - t0

    return hopfs


def _sticking_stage(
    system: ContinuationSystem, acc: _Accumulated, say: Callable[[str], None], lo: float, hi: float
) -> None:
    """Stage 2: the permanent-sticking branch and the boundary equilibrium BEB."""
    branches, specials, seeds, timings = acc.branches, acc.specials, acc.seeds, acc.timings
    # 2. sticking equilibria and the boundary equilibrium
    t0 = time.perf_counter()
    say("equilibria (permanent sticking)")
    beb = boundary_equilibrium_value(system, lo, hi)
    grid = np.linspace(lo, hi, 161)
    sticks = stick_equilibria(system, grid if beb is None else np.unique(np.r_[grid, beb]))
    st_points = [
        {
            "value": s["value"],
            "mean_bit_speed": 0.0,
            "stable": s["stable"],
            "period_s": None,
            "eigenvalues": _complex_list(s["eigenvalues"]),
        }
        for s in sticks
    ]
    branches.append(
        DiagramBranch(
            "equilibrium-stick",
            st_points,
            "sticking holds wherever the resting reaction torque is below break-away"
            if st_points
            else "no sticking equilibrium in range",
        )
    )
    if beb is not None:
        x_beb = next((system.full(s["state"]) for s in sticks if s["value"] == beb), None)
        seeds["BEB"].append({"value": beb, "state": stick_equilibrium(system, beb)[0]})
        specials.append(
            SpecialPoint(
                "BEB",
                beb,
                0.0,
                None,
                None,
                bool(st_points[0]["stable"]) if st_points else None,
                KINDS[1],
                {"meets": "slip equilibria reach bit speed 0 where sticking equilibria begin"},
                x_beb,
            )
        )
    timings["sticking"] = time.perf_counter() - t0


def _smooth_cycle_stage(
    system: ContinuationSystem,
    acc: _Accumulated,
    say: Callable[[str], None],
    lo: float,
    hi: float,
    hopfs: list[tuple[np.ndarray, float, float]],
) -> list[tuple[np.ndarray, float, float]]:
    """Stage 3: cycles without sticking from each Hopf point; returns the grazing orbits."""
    branches, specials, warnings, timings = acc.branches, acc.specials, acc.warnings, acc.timings
    # 3. cycles without sticking from each Hopf point
    t0 = time.perf_counter()
    grazing: list[tuple[np.ndarray, float, float]] = []
    for x_h, v_h, omega in hopfs:
        say(f"cycles without sticking from H at {v_h:.6g}")
        try:
            sc = smooth_cycles_from_hopf(system, x_h, v_h, omega, (lo, hi))
        except RuntimeError as exc:
            warnings.append(f"cycles from H at {v_h:.6g}: {exc}")
            continue
        pts = []
        graze_located = [pt for k, pt in sc.branch.special if k == 1]
        kept = []
        for pt in sc.branch.points + graze_located[:1]:
            orbit = sc.orbit(pt)
            if min_bit_speed(orbit, system.bit_speed) < -1e-9:
                continue  # past grazing: the bit would stick, not a cycle of this kind
            kept.append(pt)
            mults = sc.multipliers(pt)
            stable, err = _stable_cycle(mults, drop_zero=False)
            pts.append(
                {
                    "value": sc.value(pt),
                    "mean_bit_speed": float(np.mean(orbit[:-1, system.bit_speed])),
                    "min_bit_speed": min_bit_speed(orbit, system.bit_speed),
                    "stable": stable,
                    "period_s": sc.period(pt),
                    "multipliers": _complex_list(mults),
                    "trivial_multiplier_error": err,
                    "start_state": [float(v) for v in system.full(pt.u[: system.dim])],
                }
            )
        sc.branch.points = kept
        branches.append(DiagramBranch("periodic-smooth", pts, sc.branch.stop_reason))
        for k, pt in sc.branch.special:
            if k == 1:  # grazing: the orbit touches bit speed 0
                orbit = sc.orbit(pt)
                j = int(np.argmin(orbit[:, system.bit_speed]))
                grazing.append((orbit[j], sc.value(pt), sc.period(pt)))
            elif k == 0:
                idx = _branch_index(sc.branch.points, pt)
                before, after = _neighbour_stability(pts, idx)
                orbit = sc.orbit(pt)
                specials.append(
                    SpecialPoint(
                        "F-smooth",
                        sc.value(pt),
                        float(np.mean(orbit[:-1, system.bit_speed])),
                        sc.period(pt),
                        before,
                        after,
                        KINDS[2],
                    )
                )
    timings["smooth_cycles"] = time.perf_counter() - t0

    return grazing


SETTLE_SCAN = 9
"""Values across the range tried for a settled stick-slip start when the model's own value does not stick-slip."""


def _settled_stick_slip(system: ContinuationSystem, lo: float, hi: float) -> tuple[np.ndarray, float]:
    """A settled stick-slip cycle to continue from, and its parameter value.

    At the model's own value first; where the model rotates (or sticks) there, at the
    nearest of :data:`SETTLE_SCAN` values evenly inside ``[lo, hi]`` that settles into
    stick-slip from rest.
    """
    v0 = float(np.clip(system.value, lo, hi))
    scan = np.linspace(lo, hi, SETTLE_SCAN + 2)[1:-1]
    tried = []
    for v in [v0, *sorted((float(x) for x in scan), key=lambda x: abs(x - v0))]:
        try:
            return stick_slip_guess_from_simulation(system, v), v
        except RuntimeError:
            tried.append(v)
    raise RuntimeError(
        f"no settled stick-slip to start from at {system.parameter} = " + ", ".join(f"{v:.6g}" for v in tried)
    )


def _stick_slip_stage(
    system: ContinuationSystem,
    acc: _Accumulated,
    say: Callable[[str], None],
    lo: float,
    hi: float,
    grazing: list[tuple[np.ndarray, float, float]],
) -> None:
    """Stage 4: stick-slip cycles from the grazing orbit (or a settled simulation), with GR-SL and F2."""
    branches, specials, warnings, seeds, timings = acc.branches, acc.specials, acc.warnings, acc.seeds, acc.timings
    # 4. stick-slip cycles, from the grazing orbit (or a simulation if there is none)
    t0 = time.perf_counter()
    say("stick-slip cycles")
    ss = None
    try:
        if grazing:
            touch, v_gr, period = grazing[0]
            free = [i for i in range(system.dim) if i != system.bit_speed]
            guess = np.concatenate([touch[free], [period, 1e-6]])
            try:
                ss = stick_slip_cycles(system, guess, v_gr, +1.0, (lo, hi), start_direction_stick=True)
            except RuntimeError as exc:
                warnings.append(f"stick-slip cycles from the grazing orbit: {exc}; started from a simulation")
                grazing = []
        if not grazing:
            # no grazing orbit to start from: a settled simulation, continued both ways
            guess, v0 = _settled_stick_slip(system, lo, hi)
            if v0 != float(np.clip(system.value, lo, hi)):
                warnings.append(
                    f"stick-slip cycles: the model rotates at {system.parameter} = {system.value:.6g}; "
                    f"started from a settled simulation at {v0:.6g}"
                )
            down = stick_slip_cycles(system, guess, v0, -1.0, (lo, hi))
            ss = stick_slip_cycles(system, guess, v0, +1.0, (lo, hi))
            up = ss.branch.points
            # both legs start at the settled cycle: keep it once, from whichever leg has it
            ss.branch.points = down.branch.points[::-1] + (up[1:] if down.branch.points else up)
            ss.branch.special = down.branch.special + ss.branch.special
            ss.branch.stop_reason = f"{down.branch.stop_reason} / {ss.branch.stop_reason}"
            if not ss.branch.points:
                raise RuntimeError(
                    f"no stick-slip cycle converged from the settled simulation at {system.parameter} = {v0:.6g}"
                )
    except RuntimeError as exc:
        warnings.append(f"stick-slip cycles: {exc}")
    pts = _stick_slip_points(ss) if ss is not None else []
    if ss is not None and not pts:
        # no point converged, or every one overshot past grazing-sliding or the boundary equilibrium
        warnings.append(f"stick-slip cycles: no stick-slip cycle on the branch ({ss.branch.stop_reason})")
        ss = None
    if ss is not None:
        branches.append(DiagramBranch("periodic-stick-slip", pts, ss.branch.stop_reason))
        first = ss.branch.points[0]
        if grazing:
            # the grazing orbit exactly: the cycle problem with no stick segment
            m = system.dim - 1
            w_gr, v_gr = grazing_orbit(system, ss.steps, first.u[: m + 1], ss.value(first), ss.scale)
            t_sl = float(w_gr[m])
            seeds["GR-SL"].append({"value": v_gr, "cycle": w_gr, "rk4_steps": ss.steps})
            specials.append(
                SpecialPoint(
                    "GR-SL",
                    v_gr,
                    pts[0]["mean_bit_speed"],
                    t_sl,
                    False,
                    pts[1]["stable"] if len(pts) > 1 else None,
                    KINDS[3],
                    {"meets": "cycles without sticking graze bit speed 0 where stick-slip cycles begin"},
                )
            )
        for k, pt in ss.branch.special:
            idx = _branch_index(ss.branch.points, pt)
            before, after = _neighbour_stability(pts, idx)
            t_sl, t_st = ss.durations(pt)
            if k == 0 and t_st > 1e-6:
                seeds["F2"].append({"value": ss.value(pt), "cycle": pt.u[:-1].copy(), "rk4_steps": ss.steps})
                specials.append(
                    SpecialPoint(
                        "F2",
                        ss.value(pt),
                        ss.mean_bit_speed(pt),
                        t_sl + t_st,
                        before,
                        after,
                        KINDS[3],
                        {"stick_duration_s": t_st},
                    )
                )
            elif k == 1 and not grazing:
                specials.append(
                    SpecialPoint("GR-SL", ss.value(pt), ss.mean_bit_speed(pt), t_sl, before, after, KINDS[3])
                )
    timings["stick_slip_cycles"] = time.perf_counter() - t0


def _branch_index(points: list[BranchPoint], located: BranchPoint) -> int:
    """Index of the accepted point just before ``located`` along the branch."""
    best = 0
    for i in range(len(points) - 1):
        a, b = points[i].u, points[i + 1].u
        seg = b - a
        s = float(np.dot(located.u - a, seg) / max(np.dot(seg, seg), 1e-300))
        if -1e-9 <= s <= 1 + 1e-9:
            return i
        if np.linalg.norm(located.u - a) < np.linalg.norm(located.u - points[best].u):
            best = i
    return best


def _stick_slip_points(ss: StickSlipBranch) -> list[dict[str, Any]]:
    pts = []
    kept = []
    for pt in ss.branch.points:
        t_sl, t_st = ss.durations(pt)
        if t_st < 0 or ss.mean_bit_speed(pt) < 0:
            continue  # overshoot past grazing-sliding or the boundary equilibrium
        kept.append(pt)
        mults = ss.multipliers(pt)
        stable, err = _stable_cycle(mults, drop_zero=True)
        t_sl, t_st = ss.durations(pt)
        pts.append(
            {
                "value": ss.value(pt),
                "mean_bit_speed": ss.mean_bit_speed(pt),
                "stable": stable,
                "period_s": t_sl + t_st,
                "slip_duration_s": t_sl,
                "stick_duration_s": t_st,
                "multipliers": _complex_list(mults),
                "trivial_multiplier_error": err,
                "start_state": [float(v) for v in ss.system.full(ss.start_state(pt.u))],
            }
        )
    ss.branch.points = kept
    return pts


def _stable_interval(branches: list[DiagramBranch], kind: str) -> tuple[float, float] | None:
    values = [p["value"] for b in branches if b.kind == kind for p in b.points if p["stable"]]
    return (min(values), max(values)) if values else None


def multistable_window(branches: list[DiagramBranch], specials: list[SpecialPoint]) -> dict[str, Any] | None:
    """Where S1 (rotation), S2 (stick-slip) and S3 (sticking) are all stable.

    Each attractor's stable interval comes from the sampled branches; its ends are
    moved onto the located special point that bounds it (H for S1, GR-SL/F2 for S2,
    BEB for S3) when one lies within the sampling gap.
    """
    s1 = _stable_interval(branches, "equilibrium-slip")
    s2 = _stable_interval(branches, "periodic-stick-slip")
    s3 = _stable_interval(branches, "equilibrium-stick")
    if not (s1 and s2 and s3):
        return None

    def snap(v: float, labels: tuple[str, ...]) -> float:
        cands = [s.value for s in specials if s.label in labels]
        if not cands:
            return v
        c = min(cands, key=lambda c: abs(c - v))
        return c if abs(c - v) < 0.02 * max(abs(v), 1.0) else v

    s1 = (s1[0], snap(s1[1], ("H",)))
    s2 = (snap(s2[0], ("GR-SL", "F2")), snap(s2[1], ("F2", "GR-SL")))
    s3 = (snap(s3[0], ("BEB",)), s3[1])
    lo_w = max(s1[0], s2[0], s3[0])
    hi_w = min(s1[1], s2[1], s3[1])
    if lo_w >= hi_w:
        return None
    return {
        "min": lo_w,
        "max": hi_w,
        "attractors": ["S1", "S2", "S3"],
        "stable_intervals": {"S1": list(s1), "S2": list(s2), "S3": list(s3)},
    }
