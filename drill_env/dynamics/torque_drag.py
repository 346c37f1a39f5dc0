"""Soft-string torque and drag: the well's path, the string's tension and its side force on the wall.

The soft-string model (Johancsik, Friesen & Dawson, SPE 11380, 1984) treats the string as
a cable lying on the low or high side of the hole: it carries tension but no bending, and
presses on the wall with the force that turns its tension around the well's curves and
holds up its buoyed weight. Per unit length, with ``t`` the unit tangent along measured
depth ``s``, ``dt/ds`` its curvature vector, ``T`` the effective tension and ``w`` the
buoyed weight per metre,

    F_n = | T dt/ds + w g_perp |,         dT/ds = -w (g . t),

where ``g`` is the downward unit vector and ``g_perp`` its part across the pipe. The string
rotates, so the wall's friction acts round it and the axial drag is taken as zero (the
rotating string's friction vector is almost wholly tangential). The tension starts at the
bit from ``-WOB`` (compression) on bottom, 0 off bottom. The side friction torque per metre
is then ``mu r_c F_n``.

The path between survey stations is the minimum-curvature arc (the industry's standard):
the tangent turns at a constant rate in the plane of the two stations' tangents.
Everything here is numpy on the well's own fine grid (1 m), independent of the wave
solver's cells, so that the closed forms the tests compare with do not share its grid.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from drill_env.well import GRAVITY, Well

__all__ = ["WellPath", "well_path", "tangent_at", "SideLoad", "side_load", "off_bottom_torque"]


class WellPath(NamedTuple):
    """Unit tangents and curvature vectors at measured depths (north, east, down)."""

    md: np.ndarray
    """Measured depth (m)."""
    tangent: np.ndarray
    """Unit tangent, shape ``(len(md), 3)``."""
    curvature: np.ndarray
    """``dt/ds`` (1/m), shape ``(len(md), 3)``."""


def _unit(inc_deg: float, azi_deg: float) -> np.ndarray:
    i, a = math.radians(inc_deg), math.radians(azi_deg)
    return np.array([math.sin(i) * math.cos(a), math.sin(i) * math.sin(a), math.cos(i)])


def tangent_at(well: Well, md: np.ndarray) -> WellPath:
    """The minimum-curvature path's tangent and curvature vector at measured depths ``md`` (m)."""
    md = np.asarray(md, dtype=float)
    stations = np.array(well.survey)
    tangent = np.empty((md.size, 3))
    curvature = np.zeros((md.size, 3))
    k = np.clip(np.searchsorted(stations[:, 0], md, side="right") - 1, 0, len(stations) - 2)
    for j in range(len(stations) - 1):
        sel = k == j
        if not sel.any():
            continue
        t1, t2 = _unit(*stations[j, 1:]), _unit(*stations[j + 1, 1:])
        ds = stations[j + 1, 0] - stations[j, 0]
        dogleg = math.acos(float(np.clip(t1 @ t2, -1.0, 1.0)))
        frac = np.clip((md[sel] - stations[j, 0]) / ds, 0.0, 1.0)
        if dogleg < 1e-12:
            tangent[sel] = t1
            continue
        # slerp: t(f) = sin((1-f) a)/sin a t1 + sin(f a)/sin a t2, turning at a/ds rad per metre
        s = math.sin(dogleg)
        c1 = np.sin((1 - frac) * dogleg) / s
        c2 = np.sin(frac * dogleg) / s
        tangent[sel] = c1[:, None] * t1 + c2[:, None] * t2
        d1 = -np.cos((1 - frac) * dogleg) * dogleg / (s * ds)
        d2 = np.cos(frac * dogleg) * dogleg / (s * ds)
        curvature[sel] = d1[:, None] * t1 + d2[:, None] * t2
    return WellPath(md, tangent, curvature)


def well_path(well: Well, spacing: float = 1.0) -> WellPath:
    """The path on a grid of about ``spacing`` metres from the surface to the bit, station depths included."""
    n = max(2, math.ceil(well.depth / spacing) + 1)
    md = np.union1d(np.linspace(0.0, well.depth, n), np.array([r[0] for r in well.survey]))
    return tangent_at(well, md)


class SideLoad(NamedTuple):
    """The soft-string solution along measured depth."""

    md: np.ndarray
    """Measured depth (m)."""
    tension: np.ndarray
    """Effective tension (N; negative in compression)."""
    normal_force: np.ndarray
    """Side force on the wall per metre (N/m)."""
    weight: np.ndarray
    """Buoyed weight per metre (N/m)."""
    contact_radius: np.ndarray
    """Radius the side friction acts at (m)."""
    kinetic: np.ndarray
    """Kinetic side-friction factor (cased or open hole)."""
    static: np.ndarray
    """Static side-friction factor."""

    @property
    def hook_load(self) -> float:
        """The effective tension at the surface (N): the hook load less the block's weight."""
        return float(self.tension[0])


def section_index(well: Well, md: np.ndarray) -> np.ndarray:
    """Index of the section each measured depth lies in (a depth on a boundary belongs to the section below)."""
    bounds = well.section_bounds()
    return np.clip(np.searchsorted(bounds, np.asarray(md, dtype=float), side="right") - 1, 0, len(well.sections) - 1)


def side_load(well: Well, md: np.ndarray | None = None, spacing: float = 1.0) -> SideLoad:
    """Tension and side force by soft-string torque and drag, integrated up from the bit on a fine grid.

    ``md`` (optional) gives the depths to report at, interpolated from the fine solution.
    """
    path = well_path(well, spacing)
    sec = section_index(well, path.md)
    buoyancy = 1.0 - well.mud_density / np.array([s.density for s in well.sections])
    weight = (np.array([s.area * s.density for s in well.sections]) * GRAVITY * buoyancy)[sec]
    down = path.tangent[:, 2]  # g . t with g pointing down
    # dT/ds = -w cos(inc): integrate from the bit (T = -WOB) up, trapezoid on the fine grid
    rate = weight * down
    seg = 0.5 * (rate[1:] + rate[:-1]) * np.diff(path.md)
    tension = -well.wob + np.concatenate([np.cumsum(seg[::-1])[::-1], [0.0]])
    g = np.array([0.0, 0.0, 1.0])
    g_perp = g[None, :] - down[:, None] * path.tangent
    normal = np.linalg.norm(tension[:, None] * path.curvature + weight[:, None] * g_perp, axis=1)
    radius = np.array([s.contact_radius for s in well.sections])[sec]
    cased = path.md < well.casing_shoe
    kinetic = np.where(cased, well.cased_kinetic, well.open_kinetic)
    static = np.where(cased, well.cased_static, well.open_static)
    out = SideLoad(path.md, tension, normal, weight, radius, kinetic, static)
    if md is None:
        return out
    md = np.asarray(md, dtype=float)
    at = section_index(well, md)
    cased_at = md < well.casing_shoe
    return SideLoad(
        md,
        np.interp(md, out.md, out.tension),
        np.interp(md, out.md, out.normal_force),
        (np.array([s.area * s.density for s in well.sections]) * GRAVITY * buoyancy)[at],
        np.array([s.contact_radius for s in well.sections])[at],
        np.where(cased_at, well.cased_kinetic, well.open_kinetic),
        np.where(cased_at, well.cased_static, well.open_static),
    )


def off_bottom_torque(well: Well, speed: float | None = None, spacing: float = 0.5) -> float:
    """Surface torque of steady rotation off bottom (N m): ``int mu_k r_c F_n ds`` plus the mud's viscous torque.

    The soft-string closed form the wave solver's steady state is tested against; ``speed``
    (rad/s, default the well's setpoint) sets the viscous share.
    """
    load = side_load(well.replace(wob=0.0), spacing=spacing)
    w = well.speed_setpoint if speed is None else speed
    density = load.kinetic * load.contact_radius * load.normal_force + well.viscous_damping * w
    return float(np.trapezoid(density, load.md))
