"""Start states across a region of the stability map, for the environments' curriculum.

A *map-starts* file holds points drawn uniformly over a region of a two-parameter map
(the multistable band by default), each with its weight on bit, its drive command, and
states on the attractors there: S1 (the stable constant rotation), S2 (states along the
settled stick-slip cycle, at spread phases) and S3 (the stuck, resting string).
Reading one needs only numpy; building one (:func:`build_map_starts`) runs the map.
"""

from __future__ import annotations

import json
import os
from typing import Any, Callable

import numpy as np

from drill_env.errors import ParameterError
from drill_env.io import atomic_write_text
from drill_env.starts import SHIPPED_MAPS, MapStarts, load_map_starts, shipped_map_starts  # noqa: F401

__all__ = ["MapStarts", "load_map_starts", "shipped_map_starts", "build_map_starts", "SHIPPED_MAPS"]


def build_map_starts(
    smap: Any,
    n_points: int = 48,
    n_phases: int = 16,
    seed: int = 0,
    regions: tuple[str, ...] = ("S1+S2+S3",),
    progress: Callable[[str], None] | None = None,
) -> dict[str, Any]:
    """Draw ``n_points`` uniformly over each region of ``smap`` and settle the attractors there.

    S2 states come from a settled run started up from rest (the map's S2 start), kept
    only if it sticks and slips over the window; ``n_phases`` states spread over 1.5
    periods of the slowest torsional mode are stored per point.
    """
    from shapely.geometry import Point

    from drill_env.continuation.stability_map import _settle_time, attractors_at, start_states
    from drill_env.dynamics.model import simulate_batch

    plane = smap.plane
    if plane.x_model != "wob" or plane.y_model not in ("torque", "voltage"):
        raise ParameterError("x/y", "map starts need a (wob, drive) map: {name} wob and torque, voltage or table_rpm")
    rng = np.random.default_rng(seed)
    out: dict[str, Any] = {}
    for key in regions:
        region = next((r for r in smap.regions if r["attractors"] == key), None)
        if region is None:
            raise ValueError(f"the map has no {key} region")
        geom = region["_geometry"]
        x0, y0, x1, y1 = geom.bounds
        pts: list[tuple[float, float]] = []
        while len(pts) < 3 * n_points:
            x, y = rng.uniform(x0, x1), rng.uniform(y0, y1)
            if geom.contains(Point(x, y)):
                pts.append(plane.to_model(x, y))
        if progress:
            progress(f"{key}: settling {len(pts)} candidate points")
        plist = [plane.at(a, b) for a, b in pts]
        z0 = np.array([start_states(plane, a, b)["S2"] for a, b in pts])
        settle = _settle_time(plane.params)
        h = plist[0].time_step
        z, modes, _ = simulate_batch(plist, z0, round(settle / h) * h)
        period = settle / 100.0
        chunk = max(1, round(1.5 * period / n_phases / h)) * h
        states, mode_rows, entries = [], [], np.zeros(len(pts))
        for _ in range(n_phases):
            z, modes, stats = simulate_batch(plist, z, chunk, modes=modes)
            entries += stats[:, 1]
            states.append(z.copy())
            mode_rows.append(modes.copy())
        states_arr = np.stack(states, axis=1)
        modes_arr = np.stack(mode_rows, axis=1)
        keep = []
        for j, (a, b) in enumerate(pts):
            eq = attractors_at(plane, a, b)
            if entries[j] >= 1 and eq["S1"] is not None and eq["S3"] is not None:
                keep.append((j, eq))
            if len(keep) == n_points:
                break
        if len(keep) < n_points:
            raise RuntimeError(f"only {len(keep)} of {n_points} points of {key} had all three attractors")
        out[key] = {
            "wob": [pts[j][0] for j, _ in keep],
            "command": [pts[j][1] for j, _ in keep],
            "S1": [eq["S1"].tolist() for _, eq in keep],
            "S3": [eq["S3"].tolist() for _, eq in keep],
            "S2": [states_arr[j].tolist() for j, _ in keep],
            "S2_modes": [modes_arr[j].tolist() for j, _ in keep],
        }
    names = {"S1+S2+S3": "multistable"}
    return {
        "format": "drill_env.map_starts",
        "version": 1,
        "x": plane.x,
        "y": plane.y,
        "model": plane.params.to_dict(),
        "regions": {names.get(k, k): v for k, v in out.items()},
    }


def save_map_starts(doc: dict[str, Any], path: str | os.PathLike[str]) -> None:
    """Write a map-starts document atomically."""
    atomic_write_text(path, json.dumps(doc) + "\n")
