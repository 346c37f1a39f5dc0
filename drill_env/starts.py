"""Readers of the start-state files the environments sample from.

* The **attractor library** (``attractors-*.json``): for WOB values inside a model's
  multistable window, states on S1 (constant rotation), S2 (the stable stick-slip cycle,
  sampled along one period) and S3 (permanent sticking).
* The **map starts** (``map-starts-*.json``): points drawn across a region of the
  two-parameter stability map, each with its WOB, drive command and attractor states.

Only numpy is needed to read them; the builders live in :mod:`drill_env.continuation`
(``library`` and ``map_starts``), so an env never imports the continuation engine.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any, Callable

import numpy as np

from drill_env.dynamics import kernels as K
from drill_env.dynamics.model import StateIndex
from drill_env.params import ModelParams, preset

__all__ = [
    "FORMAT",
    "VERSION",
    "SHIPPED",
    "SHIPPED_MAPS",
    "AttractorLibrary",
    "MapStarts",
    "load_library",
    "shipped_library",
    "shipped_path",
    "load_map_starts",
    "shipped_map_starts",
]

FORMAT = "drill_env.attractors"
VERSION = 1

SHIPPED: dict[str, Callable[[], ModelParams]] = {
    "field-dc-motor": lambda: preset("field").replace(drive="dc_motor"),
    "field-torque": lambda: preset("field"),
}
"""Model configurations whose libraries ship with the package (name -> parameters)."""


@dataclass(frozen=True)
class AttractorLibrary:
    """A loaded library: the model, its window and one entry per WOB grid value."""

    model: ModelParams
    window: tuple[float, float]
    wob: np.ndarray
    rotation: np.ndarray  # (n_wob, dim) S1
    sticking: np.ndarray  # (n_wob, dim) S3
    cycle_states: np.ndarray  # (n_wob, n_samples, dim) S2
    cycle_modes: np.ndarray  # (n_wob, n_samples)
    cycle_period: np.ndarray  # (n_wob,)

    def nearest(self, wob: float) -> int:
        """Index of the grid WOB closest to ``wob``."""
        return int(np.argmin(np.abs(self.wob - wob)))

    def sample(self, rng: np.random.Generator, index: int, attractor: str) -> tuple[np.ndarray, int]:
        """A state on ``attractor`` (``S1``, ``S2``, ``S3``) at grid entry ``index``, and its mode.

        For ``S2`` the phase along the cycle is drawn from ``rng``.
        """
        if attractor == "S1":
            return self.rotation[index].copy(), K.SLIP
        if attractor == "S3":
            return self.sticking[index].copy(), K.STICK
        if attractor == "S2":
            k = int(rng.integers(self.cycle_states.shape[1]))
            return self.cycle_states[index, k].copy(), int(self.cycle_modes[index, k])
        raise ValueError(f"attractor = {attractor!r} is unknown: allowed 'S1', 'S2', 'S3'")


def _from_doc(doc: dict[str, Any]) -> AttractorLibrary:
    if doc.get("format") != FORMAT:
        raise ValueError(f"not an attractor library (format {doc.get('format')!r}, expected {FORMAT!r})")
    if doc.get("version") != VERSION:
        raise ValueError(f"attractor library version {doc.get('version')} is not supported (expected {VERSION})")
    entries = doc["entries"]
    model = ModelParams(**doc["model"])
    # libraries written before the state held the contact age: a memoryless model's age is 0
    complete = StateIndex(model.n_disks).complete
    return AttractorLibrary(
        model=model,
        window=(float(doc["window"][0]), float(doc["window"][1])),
        wob=np.array([e["wob"] for e in entries]),
        rotation=complete(np.array([e["S1"] for e in entries])),
        sticking=complete(np.array([e["S3"] for e in entries])),
        cycle_states=complete(np.array([e["S2"]["states"] for e in entries])),
        cycle_modes=np.array([e["S2"]["modes"] for e in entries]),
        cycle_period=np.array([e["S2"]["period_s"] for e in entries]),
    )


def load_library(path: str | os.PathLike[str]) -> AttractorLibrary:
    """Read a library file."""
    with open(path) as fh:
        return _from_doc(json.load(fh))


def shipped_path(name: str) -> str:
    """Path of a packaged library (``field-dc-motor``, ``field-torque``)."""
    if name not in SHIPPED:
        raise ValueError(f"library = {name!r} is unknown: allowed {sorted(SHIPPED)}")
    return str(resources.files("drill_env") / "data" / f"attractors-{name}.json")


def shipped_library(name: str) -> AttractorLibrary:
    """Load a packaged library."""
    return load_library(shipped_path(name))


# -- map starts ------------------------------------------------------------------------------

DATA = Path(str(resources.files("drill_env"))) / "data"
SHIPPED_MAPS = {"field-dc-motor": DATA / "map-starts-field-dc-motor.json"}


@dataclass
class MapStarts:
    """Points of map regions with their drive command and attractor states."""

    model: ModelParams
    x: str
    y: str
    regions: dict[str, dict[str, np.ndarray]]  # name -> wob, command, S1, S3, S2, S2_modes

    def names(self) -> list[str]:
        """Regions held."""
        return sorted(self.regions)

    def draw(self, rng: np.random.Generator, region: str, attractor: str) -> tuple[float, float, np.ndarray, int]:
        """``(wob, drive command, state, mode)`` at a random point of ``region`` on ``attractor``."""
        if region not in self.regions:
            raise ValueError(f"region = {region!r} is not in the map starts: allowed {', '.join(self.names())}")
        r = self.regions[region]
        j = int(rng.integers(len(r["wob"])))
        if attractor == "S1":
            z, mode = r["S1"][j].copy(), K.SLIP
        elif attractor == "S3":
            z, mode = r["S3"][j].copy(), K.STICK
        elif attractor == "S2":
            k = int(rng.integers(r["S2"].shape[1]))
            z, mode = r["S2"][j, k].copy(), int(r["S2_modes"][j, k])
        else:
            raise ValueError(f"attractor = {attractor!r} is unknown: allowed 'S1', 'S2', 'S3'")
        return float(r["wob"][j]), float(r["command"][j]), z, mode


def load_map_starts(path: str | os.PathLike[str]) -> MapStarts:
    """Read a map-starts file."""
    with open(path) as fh:
        doc = json.load(fh)
    if doc.get("format") != "drill_env.map_starts":
        raise ValueError(f"{path} is not a drill_env map-starts file")
    regions = {
        name: {k: np.asarray(v, dtype=np.int64 if k == "S2_modes" else np.float64) for k, v in r.items()}
        for name, r in doc["regions"].items()
    }
    model = ModelParams(**doc["model"])
    complete = StateIndex(model.n_disks).complete  # files written before the contact age: age 0
    for r in regions.values():
        for key in ("S1", "S3", "S2"):
            if key in r:
                r[key] = complete(r[key])
    return MapStarts(model, doc["x"], doc["y"], regions)


def shipped_map_starts(name_or_path: str) -> MapStarts:
    """A shipped map-starts file by name (``field-dc-motor``) or any file by path."""
    if name_or_path in SHIPPED_MAPS:
        return load_map_starts(SHIPPED_MAPS[name_or_path])
    if Path(name_or_path).exists():
        return load_map_starts(name_or_path)
    raise ValueError(f"map_starts = {name_or_path!r}: no such file or shipped name ({', '.join(SHIPPED_MAPS)})")
