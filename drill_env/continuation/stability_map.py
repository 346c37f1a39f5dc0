"""The stability map in two parameters: curves, regions, a brute-force check, uncertainty.

:func:`compute_stability_map` computes the one-parameter diagram on one line of the
second parameter (the preset's own value when it lies in the box), starts each located
point's defining system there (:mod:`drill_env.continuation.plane`) and follows it
across the box. The curves cut the box into faces; in each face the set of stable
attractors is constant, so it is read at one interior point:

* ``S1`` (constant rotation): a slip equilibrium with all eigenvalues in the left half
  plane (every root of the torque balance, eigenvalues of the simulator's Jacobian);
* ``S3`` (permanent sticking): the resting string with the bit stuck, reaction torque
  below break-away (stick-mode eigenvalues all stable);
* ``S2`` (stick-slip): reached by a long simulation from the stick-slip start
  (see :func:`start_states`).

Faces with the same set are merged into the map's regions. :func:`grid_check` labels
an ``N x N`` grid of cells by simulation from all three starts, which is how the
literature draws such maps, and scores the map against it.
"""

from __future__ import annotations

import json
import math
import os
import time
from dataclasses import dataclass, field
from typing import Any, Callable, Sequence

import numpy as np

from drill_env.continuation.diagram import compute_diagram
from drill_env.continuation.equilibria import stick_equilibrium
from drill_env.continuation.plane import (
    CURVE_LABELS,
    Curve,
    PlaneSystem,
    beb_problem,
    continue_curve,
    cycle_fold_problem,
    fold_problem,
    grazing_problem,
    hopf_problem,
)
from drill_env.dynamics.equilibria import constant_rotation_speeds, drive_torque_line
from drill_env.dynamics.model import StateIndex, equilibrium_state, simulate_batch
from drill_env.errors import ParameterError
from drill_env.io import atomic_write_text
from drill_env.params import ModelParams

__all__ = [
    "StabilityMap",
    "REGION_NAMES",
    "compute_stability_map",
    "attractors_at",
    "start_states",
    "grid_check",
    "posterior_map",
    "load_map",
    "map_lines",
]

# attractor sets -> region names (the plot's legend)
REGION_NAMES: dict[str, str] = {
    "S1": "constant rotation only",
    "S2": "stick-slip only",
    "S1+S2": "rotation and stick-slip",
    "S1+S2+S3": "multistable: rotation, stick-slip and sticking (S1 + S2 + S3)",
    "S3": "permanent sticking",
    "S2+S3": "permanent sticking or stick-slip",
    "S1+S3": "rotation or permanent sticking",
    "none": "no attractor found",
}


def region_key(attractors: Sequence[str]) -> str:
    """``"S1+S2"``-style key of a set of attractors (``"none"`` when empty)."""
    return "+".join(sorted(set(attractors))) or "none"


# -- attractors at one point -------------------------------------------------------------------


def attractors_at(plane: PlaneSystem, a: float, b: float) -> dict[str, Any]:
    """Stable equilibria at model values ``(a, b)``: ``{"S1": state | None, "S3": state | None}``."""
    q = plane.at(a, b)
    sys = plane.line(b)
    s1 = None
    for w in reversed(constant_rotation_speeds(q)):
        z = equilibrium_state(q, w)
        eig = np.linalg.eigvals(sys.jac(sys.reduce(z), a))
        if eig.real.max() < 0:
            s1 = z
            break
    x, eig = stick_equilibrium(sys, a)
    z3 = sys.full(x)
    s3 = z3 if sys.reaction_torque_gradient(a) @ x < sys.breakaway_torque(a) and eig.real.max() < 0 else None
    return {"S1": s1, "S3": s3}


def start_states(plane: PlaneSystem, a: float, b: float) -> dict[str, np.ndarray]:
    """The three starts of the brute-force check at model values ``(a, b)``.

    * ``S1``: the fastest constant rotation, bit slowed by 1 % (or, when the drive cannot
      hold any rotation, the string turning at the drive's no-load speed);
    * ``S2``: start-up: the string at rest and untwisted, the bit stuck; the drive winds
      it up to break-away, and the release is the first slip of a stick-slip cycle
      wherever one is stable (a wound string released from rest is how stick-slip is
      born on a rig);
    * ``S3``: the resting string with the bit stuck (untwisted if it cannot stay stuck).
    """
    q = plane.at(a, b)
    idx = StateIndex(q.n_disks)
    u0, c_drive = drive_torque_line(q)
    no_load = max(u0 / (q.c_rt + q.c_rb + c_drive), 0.0)
    speeds = constant_rotation_speeds(q)
    s1 = equilibrium_state(q, speeds[-1] if speeds else no_load)
    s1[idx.bit_speed] *= 0.99
    sys = plane.line(b)
    x3, _ = stick_equilibrium(sys, a)
    s3 = sys.full(x3)
    if sys.reaction_torque_gradient(a) @ x3 >= sys.breakaway_torque(a):
        s3 = np.zeros(idx.dim)
    s2 = np.zeros(idx.dim)
    return {"S1": s1, "S2": s2, "S3": s3}


def _classify(stats: np.ndarray, window: float, bit_speed: np.ndarray) -> list[str]:
    out = []
    for (stuck, entries, _switches), w in zip(stats, bit_speed):
        if stuck >= window * (1 - 1e-9):
            out.append("S3")
        elif entries >= 1:
            out.append("S2")
        else:
            out.append("S1" if w > 0 else "S3")
    return out


def simulate_attractors(
    plane: PlaneSystem,
    points: np.ndarray,
    settle_s: float,
    window_s: float,
    starts: Sequence[str] = ("S1", "S2", "S3"),
) -> list[list[str]]:
    """Attractor reached from each start at each model point ``(a, b)`` of ``points (P, 2)``."""
    plist, states = [], []
    for a, b in points:
        st = start_states(plane, float(a), float(b))
        q = plane.at(float(a), float(b))
        for s in starts:
            plist.append(q)
            states.append(st[s])
    h = plist[0].time_step
    settle = max(1, round(settle_s / h)) * h
    window = max(1, round(window_s / h)) * h
    z, modes, _ = simulate_batch(plist, np.array(states), settle)
    z, modes, stats = simulate_batch(plist, z, window, modes=modes)
    labels = _classify(stats, window, z[:, StateIndex(plist[0].n_disks).bit_speed])
    k = len(starts)
    return [labels[i * k : (i + 1) * k] for i in range(len(points))]


# -- the map -----------------------------------------------------------------------------------


@dataclass
class StabilityMap:
    """Curves and regions of a two-parameter stability map (axis units throughout)."""

    plane: PlaneSystem
    curves: list[Curve]
    regions: list[dict[str, Any]]
    specials: list[dict[str, Any]]
    line_check: list[dict[str, Any]]
    timings_s: dict[str, float]
    warnings: list[str] = field(default_factory=list)
    grid: dict[str, Any] | None = None
    probability: dict[str, Any] | None = None

    def curve(self, label: str) -> list[Curve]:
        """Curves with ``label``."""
        return [c for c in self.curves if c.label == label]

    def region_at(self, x: float, y: float) -> str:
        """Region key (``"S1+S2"``) at axis point ``(x, y)``; ``"none"`` outside every region."""
        from shapely.geometry import Point

        pt = Point(x, y)
        for r in self.regions:
            if r["_geometry"].covers(pt):
                return r["attractors"]
        return "none"

    def summary_lines(self) -> list[str]:
        """The report ``python -m drill_env stability-map`` prints: curves, points, regions, checks, warnings."""
        return map_lines(self.to_json())

    def to_json(self) -> dict[str, Any]:
        """The ``map.json`` document."""
        p = self.plane
        return {
            "format": "drill_env.stability_map",
            "version": 1,
            "x": {"name": p.x, "unit": p.unit(p.x), "range": list(p.x_range), "model_parameter": p.x_model},
            "y": {"name": p.y, "unit": p.unit(p.y), "range": list(p.y_range), "model_parameter": p.y_model},
            "operating_point": list(p.operating_point()),
            "model": p.params.to_dict(),
            "curves": [c.to_json() for c in self.curves],
            "special_points": self.specials,
            "regions": [{k: v for k, v in r.items() if not k.startswith("_")} for r in self.regions],
            "line_check": self.line_check,
            "grid_check": self.grid,
            "probability": self.probability,
            "timings_s": self.timings_s,
            "warnings": self.warnings,
        }

    def save(self, path: str | os.PathLike[str], provenance: dict[str, Any] | None = None) -> None:
        """Write ``map.json`` atomically, with ``provenance`` (what made it) first when given."""
        doc = self.to_json() if provenance is None else {"provenance": provenance, **self.to_json()}
        atomic_write_text(path, json.dumps(doc, indent=1, default=_json_default) + "\n")

    def plot(self, path: str | os.PathLike[str], overlay_grid: bool = True) -> None:
        """Regions filled and labelled, curves, special points, operating point (and grid)."""
        from drill_env.continuation.plotting import plot_stability_map

        plot_stability_map(self.to_json(), path, overlay_grid=overlay_grid)


def map_lines(doc: dict[str, Any]) -> list[str]:
    """The report ``stability-map`` prints, from its JSON document (:meth:`StabilityMap.to_json`, or a ``--json`` file).

    Curves, special points, regions, the line check against the one-parameter diagrams, the grid
    check, the posterior map, warnings and the time: one formatter for the command and the docs.
    """
    x, y = doc["x"]["name"], doc["y"]["name"]
    lines = [f"{'curve':6s} {'points':>6s}  ends"]
    lines += [f"{c['label']:6s} {c['n_points']:6d}  {' / '.join(c['stop_reasons'])}" for c in doc["curves"]]
    for s in doc["special_points"]:
        who = s.get("curve") or "+".join(s.get("curves", []))
        lines.append(f"{s['label']:8s} on {who:9s} at {x} = {s['x']:.6g}, {y} = {s['y']:.6g}")
    lines += [
        f"region {r['attractors']:9s} {100 * r['area_fraction']:6.2f} % of the box  ({r['name']})"
        for r in doc["regions"]
    ]
    lines += [
        f"{lc['label']:6s} crosses {y} = {lc['y']:.6g} at {x} = {lc['curve_x']:.10g}"
        f" (one-parameter diagram {lc['diagram_x']:.10g}, difference {lc['difference']:.1e})"
        for lc in doc["line_check"]
    ]
    if doc["grid_check"]:
        g = doc["grid_check"]
        lines.append(
            f"grid check {g['n']}x{g['n']}: {100 * g['agreement']:.2f} % of cells agree; "
            f"{g['disagreements']} disagree, {g['disagreements_near_curve']} of them within one cell of a curve "
            f"({g['seconds']:.1f} s)"
        )
    if doc["probability"]:
        p = doc["probability"]
        lines.append(f"posterior map: {p['draws']} draws, {len(p['failures'])} failed")
    lines += [f"warning: {w}" for w in doc["warnings"]]
    lines.append(f"map computed in {doc['timings_s']['total']:.1f} s")
    return lines


def _json_default(o: Any) -> Any:
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


def load_map(path: str | os.PathLike[str]) -> dict[str, Any]:
    """Read a ``map.json`` document."""
    with open(path) as fh:
        return json.load(fh)


def _seed_lines(plane: PlaneSystem) -> list[float]:
    """Second-parameter values (axis units) to seed the curves on, the preset's own first."""
    (y0, y1) = plane.y_range
    own = plane.operating_point()[1]
    lines = [own] if y0 <= own <= y1 else [0.5 * (y0 + y1)]
    lines += [y0 + (y1 - y0) * k / 8 for k in (4, 1, 7, 2, 6, 3, 5)]
    out: list[float] = []
    for v in lines:
        if all(abs(v - w) > 1e-9 * max(abs(v), 1) for w in out):
            out.append(v)
    return out


def _seed_problem(plane: PlaneSystem, label: str, seed: dict[str, Any], b: float):  # noqa: ANN202
    a = seed["value"]
    if label == "BEB":
        sys = plane.line(b)
        x = seed["state"]
        free = [i for i in range(sys.dim) if i != sys.bit_speed]
        sx, sy = plane.scales
        return beb_problem(plane), np.concatenate([x[free], [a / sx, b / sy]]), None
    if label == "F1":
        return (*fold_problem(plane, seed["state"], a, b), None)
    if label == "H":
        return (*hopf_problem(plane, seed["state"], a, b), None)
    steps = int(seed["rk4_steps"])
    make = grazing_problem if label == "GR-SL" else cycle_fold_problem
    prob, u0 = make(plane, np.asarray(seed["cycle"]), a, b, steps)

    state = {"steps": steps}  # the current discretisation, raised by each remesh

    def remesh(u: np.ndarray) -> Any:
        sx, sy = plane.scales
        bb = u[-1] * sy
        m = plane.line(bb).dim - 1
        duration = float(u[m] + (u[m + 1] if label == "F2" else 0.0))
        need = plane.line(bb).stable_steps(duration)
        if need <= state["steps"]:
            return None
        state["steps"] = plane.line(bb).stable_steps(1.5 * duration)
        w = u[: m + (2 if label == "F2" else 1)]
        if label == "GR-SL":
            w = np.append(w, 0.0)
        return make(plane, w, u[-2] * sx, bb, state["steps"])[0]

    return prob, u0, remesh


def compute_stability_map(
    params: ModelParams,
    x: str,
    x_range: tuple[float, float],
    y: str,
    y_range: tuple[float, float],
    *,
    progress: Callable[[str], None] | None = None,
    face_settle_s: float | None = None,
) -> StabilityMap:
    """The map of ``params`` over ``x`` in ``x_range`` and ``y`` in ``y_range`` (axis units)."""
    say = progress or (lambda _m: None)
    plane = PlaneSystem(params, x, y, tuple(map(float, x_range)), tuple(map(float, y_range)))
    timings: dict[str, float] = {}
    warnings: list[str] = []
    curves: list[Curve] = []
    line_check: list[dict[str, Any]] = []
    found: set[str] = set()
    t0 = time.perf_counter()
    for k, y_line in enumerate(_seed_lines(plane)):
        if found >= set(CURVE_LABELS) or (k > 0 and time.perf_counter() - t0 > 60.0):
            break
        xm0, bm = plane.to_model(plane.x_range[0], y_line)
        xm1, _ = plane.to_model(plane.x_range[1], y_line)
        say(f"one-parameter diagram at {y} = {y_line:.6g}")
        t_d = time.perf_counter()
        line_params = plane.line(bm).params
        try:
            diagram = compute_diagram(line_params, plane.x_model, xm0, xm1)
        except (RuntimeError, ValueError) as exc:
            warnings.append(f"diagram at {y} = {y_line:.6g}: {exc}")
            continue
        timings[f"diagram at {y_line:.6g}"] = time.perf_counter() - t_d
        warnings += [f"diagram at {y} = {y_line:.6g}: {w}" for w in diagram.warnings]
        for label in CURVE_LABELS:
            for seed in diagram.seeds.get(label, []):
                ax = plane.to_axis(seed["value"], bm)[0]
                if any(_near_curve(c, ax, y_line, plane) for c in curves if c.label == label):
                    continue
                say(f"{label} curve from {x} = {ax:.6g}")
                try:
                    prob, u0, remesh = _seed_problem(plane, label, seed, bm)
                    curve = continue_curve(label, prob, u0, remesh=remesh)
                except (RuntimeError, np.linalg.LinAlgError) as exc:
                    warnings.append(f"{label} from {x} = {ax:.6g}, {y} = {y_line:.6g}: {exc}")
                    continue
                curve.rk4_steps = seed.get("rk4_steps")
                curves.append(curve)
                found.add(label)
                on_line = [p for p in curve.points if abs(p["y"] - y_line) <= 1e-9 * max(abs(y_line), 1.0)]
                if on_line:
                    line_check.append(
                        {
                            "label": label,
                            "y": y_line,
                            "diagram_x": ax,
                            "curve_x": on_line[0]["x"],
                            "difference": on_line[0]["x"] - ax,
                        }
                    )
    for label in CURVE_LABELS:
        if label not in found:
            warnings.append(f"no {label} point on any seed line: the {label} curve is not in the box")
    timings["curves"] = time.perf_counter() - t0

    t1 = time.perf_counter()
    say("crossings and cusps")
    specials = _specials(curves, plane)
    say("regions")
    regions = _regions(plane, curves, face_settle_s)
    timings["regions"] = time.perf_counter() - t1
    timings["total"] = time.perf_counter() - t0
    return StabilityMap(plane, curves, regions, specials, line_check, timings, warnings)


def _near_curve(curve: Curve, x: float, y: float, plane: PlaneSystem) -> bool:
    """Whether ``(x, y)`` lies on ``curve`` (within 1e-4 of the box, in box-scaled units)."""
    from shapely.geometry import LineString, Point

    xy = curve.xy()
    if len(xy) < 2:
        return False
    scale = np.array([plane.x_range[1] - plane.x_range[0], plane.y_range[1] - plane.y_range[0]])
    return bool(LineString(xy / scale).distance(Point(x / scale[0], y / scale[1])) < 1e-4)


def _specials(curves: list[Curve], plane: PlaneSystem) -> list[dict[str, Any]]:
    """Located points on the curves, cusps of their projections, and crossings of curves."""
    from shapely.geometry import LineString, MultiPoint, Point

    out: list[dict[str, Any]] = []
    for c in curves:
        for s in c.specials:
            out.append({**s, "curve": c.label})
        xy = c.xy()
        if len(xy) >= 3:
            # a cusp of the projection: the curve's direction in the plane reverses
            sx = plane.x_range[1] - plane.x_range[0]
            sy = plane.y_range[1] - plane.y_range[0]
            d = np.diff(xy, axis=0) / [sx, sy]
            d /= np.maximum(np.linalg.norm(d, axis=1, keepdims=True), 1e-300)
            for i in np.nonzero(np.sum(d[:-1] * d[1:], axis=1) < -0.5)[0]:
                if not any(s["label"] == "cusp" and abs(s["x"] - xy[i + 1, 0]) < 1e-3 * sx for s in c.specials):
                    out.append({"label": "cusp", "curve": c.label, "x": float(xy[i + 1, 0]), "y": float(xy[i + 1, 1])})
    for i, ci in enumerate(curves):
        for cj in curves[i + 1 :]:
            if len(ci.points) < 2 or len(cj.points) < 2:
                continue
            hit = LineString(ci.xy()).intersection(LineString(cj.xy()))
            if hit.is_empty:
                continue
            pts = [hit] if isinstance(hit, Point) else list(getattr(hit, "geoms", []))
            if isinstance(hit, MultiPoint):
                pts = list(hit.geoms)
            for p in pts:
                if isinstance(p, Point):
                    out.append({"label": "crossing", "curves": [ci.label, cj.label], "x": p.x, "y": p.y})
    return out


def _regions(plane: PlaneSystem, curves: list[Curve], face_settle_s: float | None) -> list[dict[str, Any]]:
    """Faces of the box cut by the curves, labelled, merged by attractor set."""
    from shapely.geometry import LineString, box
    from shapely.ops import polygonize, polylabel, unary_union

    (x0, x1), (y0, y1) = plane.x_range, plane.y_range
    frame = box(x0, y0, x1, y1)
    lines = [frame.boundary] + [LineString(c.xy()).intersection(frame) for c in curves if len(c.points) >= 2]
    faces = [f for f in polygonize(unary_union(lines)) if f.area > 1e-9 * frame.area]
    faces = [f.intersection(frame) for f in faces]
    probes = []
    for f in faces:
        try:
            probes.append(polylabel(f, tolerance=1e-4 * math.sqrt(f.area)))
        except Exception:  # noqa: BLE001 - polylabel rejects some degenerate rings
            probes.append(f.representative_point())
    model = np.array([plane.to_model(p.x, p.y) for p in probes])
    q0 = plane.params
    settle = face_settle_s if face_settle_s is not None else _settle_time(q0)
    reached = simulate_attractors(plane, model, settle, settle / 3, starts=("S2",)) if len(model) else []
    keyed: dict[str, list] = {}
    for f, (a, b), r in zip(faces, model, reached):
        eq = attractors_at(plane, float(a), float(b))
        s = {k for k in ("S1", "S3") if eq[k] is not None}
        if r[0] == "S2":
            s.add("S2")
        elif r[0] == "S3" and q0.memory:
            # a stall: with memory a stuck bit is no equilibrium (its contact keeps ageing,
            # so the test above, at a fresh contact, cannot see it), but the stick-slip start
            # that stays stuck through the window has found permanent sticking all the same
            s.add("S3")
        keyed.setdefault(region_key(s), []).append(f)
    regions = []
    for key, fs in sorted(keyed.items()):
        geom = unary_union(fs)
        polys = list(getattr(geom, "geoms", [geom]))
        regions.append(
            {
                "attractors": key,
                "name": REGION_NAMES.get(key, key),
                "area_fraction": float(geom.area / frame.area),
                "polygons": [
                    {
                        "exterior": [list(map(float, xy)) for xy in p.exterior.coords],
                        "holes": [[list(map(float, xy)) for xy in h.coords] for h in p.interiors],
                    }
                    for p in polys
                    if p.geom_type == "Polygon"
                ],
                "_geometry": geom,
            }
        )
    return regions


def _settle_time(q: ModelParams) -> float:
    """Simulated seconds that settle a run: a hundred slowest torsional periods."""
    from drill_env.continuation.system import ContinuationSystem

    sys = ContinuationSystem(q, "wob")
    eig = np.linalg.eigvals(sys.jac(np.zeros(sys.dim), sys.value))
    slowest = min(abs(e.imag) for e in eig if abs(e.imag) > 1e-9) if np.any(np.abs(eig.imag) > 1e-9) else 1.0
    return float(np.clip(100 * 2 * math.pi / slowest, 10 * q.time_step, 3000 * 2 * math.pi / slowest))


# -- brute force -------------------------------------------------------------------------------


def grid_check(
    smap: StabilityMap,
    n: int,
    *,
    settle_s: float | None = None,
    progress: Callable[[str], None] | None = None,
) -> dict[str, Any]:
    """Label an ``n x n`` grid of cell centres by simulation and score the map against it.

    Each cell is run from the S1, S2 and S3 starts and labelled by the set of attractors
    reached. A disagreement *near a curve* lies within one cell (in either direction) of
    a point of some curve.
    """
    if n < 2:
        raise ParameterError("n", f"{{name}} must be at least 2 cells per side, got {n}")
    plane = smap.plane
    (x0, x1), (y0, y1) = plane.x_range, plane.y_range
    dx, dy = (x1 - x0) / n, (y1 - y0) / n
    xs = x0 + dx * (np.arange(n) + 0.5)
    ys = y0 + dy * (np.arange(n) + 0.5)
    centres = np.array([(xx, yy) for yy in ys for xx in xs])
    model = np.array([plane.to_model(*c) for c in centres])
    settle = settle_s if settle_s is not None else _settle_time(plane.params)
    t0 = time.perf_counter()
    if progress:
        progress(f"grid check: {n} x {n} cells x 3 starts, {settle:.0f} s simulated each")
    reached = simulate_attractors(plane, model, settle, settle / 3)
    seconds = time.perf_counter() - t0
    pts = np.vstack([c.xy() for c in smap.curves if len(c.points)]) if smap.curves else np.zeros((0, 2))
    cells = []
    agree = near = 0
    for (cx, cy), r in zip(centres, reached):
        grid_key = region_key(r)
        map_key = smap.region_at(cx, cy)
        ok = grid_key == map_key
        close = bool(len(pts)) and bool(
            np.any((np.abs(pts[:, 0] - cx) <= 1.5 * dx) & (np.abs(pts[:, 1] - cy) <= 1.5 * dy))
        )
        agree += ok
        near += (not ok) and close
        cells.append({"x": float(cx), "y": float(cy), "grid": grid_key, "map": map_key, "near_curve": close})
    total = len(cells)
    return {
        "n": n,
        "settle_s": settle,
        "seconds": seconds,
        "agreement": agree / total,
        "disagreements": total - agree,
        "disagreements_near_curve": near,
        "all_disagreements_near_curves": near == total - agree,
        "cells": cells,
    }


# -- uncertainty -------------------------------------------------------------------------------


def posterior_map(
    draws: list[ModelParams],
    x: str,
    x_range: tuple[float, float],
    y: str,
    y_range: tuple[float, float],
    n: int = 40,
    progress: Callable[[str], None] | None = None,
    known: dict[ModelParams, StabilityMap] | None = None,
) -> dict[str, Any]:
    """Probability per cell of stick-slip and of the multistable band, one map per draw.

    Draws that repeat (MCMC chains hold many repeated states) or that equal a model in
    ``known`` (the base map, say) reuse that map instead of continuing again.
    """
    if not draws:
        raise ParameterError("draws", "{name} holds no draws")
    (x0, x1), (y0, y1) = x_range, y_range
    xs = x0 + (x1 - x0) * (np.arange(n) + 0.5) / n
    ys = y0 + (y1 - y0) * (np.arange(n) + 0.5) / n
    p_ss = np.zeros((n, n))
    p_ms = np.zeros((n, n))
    used = 0
    failures = []
    maps: dict[ModelParams, StabilityMap] = dict(known or {})
    for k, q in enumerate(draws):
        if progress:
            progress(f"draw {k + 1}/{len(draws)}")
        try:
            smap = maps[q] if q in maps else compute_stability_map(q, x, x_range, y, y_range)
        except (RuntimeError, ValueError) as exc:
            failures.append(f"draw {k}: {exc}")
            continue
        maps[q] = smap
        used += 1
        for i, yy in enumerate(ys):
            for j, xx in enumerate(xs):
                key = smap.region_at(float(xx), float(yy))
                p_ss[i, j] += "S2" in key
                p_ms[i, j] += key == "S1+S2+S3"
    if not used:
        raise RuntimeError("no draw gave a map: " + "; ".join(failures))
    return {
        "draws": used,
        "failures": failures,
        "x": xs.tolist(),
        "y": ys.tolist(),
        "stick_slip": (p_ss / used).tolist(),
        "multistable": (p_ms / used).tolist(),
    }
