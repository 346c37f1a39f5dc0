"""The bifurcation diagram figure (the paper's Fig. 4a style)."""

from __future__ import annotations

import os
from typing import TYPE_CHECKING

import numpy as np

from drill_env.plotting import plt, save_figure

if TYPE_CHECKING:
    from drill_env.continuation.diagram import Diagram

__all__ = ["plot_diagram", "plot_stability_map"]

COLOURS = {
    "equilibrium-slip": "tab:blue",
    "equilibrium-stick": "tab:red",
    "periodic-smooth": "tab:green",
    "periodic-stick-slip": "tab:purple",
}
LABELS = {
    "equilibrium-slip": "constant rotation",
    "equilibrium-stick": "permanent sticking",
    "periodic-smooth": "cycles without sticking",
    "periodic-stick-slip": "stick-slip cycles",
}


def _runs(values: np.ndarray, speeds: np.ndarray, stable: np.ndarray):  # noqa: ANN202
    """Consecutive stretches of equal stability (shared end points, so lines join)."""
    start = 0
    for i in range(1, len(values) + 1):
        if i == len(values) or stable[i] != stable[start]:
            yield values[start : i + 1], speeds[start : i + 1], bool(stable[start])
            start = i


def plot_diagram(diagram: Diagram, path: str | os.PathLike[str]) -> None:
    """Mean bit speed against the parameter: stable solid, unstable dashed, points labelled."""
    fig, ax = plt.subplots(figsize=(10, 6), constrained_layout=True)
    seen: set[str] = set()
    for b in diagram.branches:
        if not b.points:
            continue
        v = np.array([p["value"] for p in b.points])
        m = np.array([p["mean_bit_speed"] for p in b.points])
        st = np.array([p["stable"] for p in b.points])
        for rv, rm, stable in _runs(v, m, st):
            label = LABELS[b.kind] if b.kind not in seen else None
            seen.add(b.kind)
            ax.plot(rv, rm, ls="-" if stable else "--", lw=2.0 if stable else 1.3, color=COLOURS[b.kind], label=label)
    for s in diagram.special_points:
        ax.plot(s.value, s.mean_bit_speed, "ko", ms=5)
        ax.annotate(s.label, (s.value, s.mean_bit_speed), textcoords="offset points", xytext=(6, 6), fontsize=10)
    w = diagram.multistable_window
    if w:
        ax.axvspan(w["min"], w["max"], color="gold", alpha=0.25, label="S1 + S2 + S3 stable")
    unit = "N" if diagram.parameter == "wob" else ""
    ax.set(
        xlabel=f"{diagram.parameter} ({unit})" if unit else diagram.parameter,
        ylabel="mean bit speed M (rad/s)",
        title=f"{diagram.params.name}: continuation in {diagram.parameter} (solid stable, dashed unstable)",
    )
    ax.plot([], [], "k-", label="stable")
    ax.plot([], [], "k--", label="unstable")
    ax.legend(loc="upper right", fontsize=9)
    ax.grid(alpha=0.3)
    save_figure(fig, path)


REGION_COLOURS = {
    "S1": "#cfe8cf",
    "S2": "#f4c7c3",
    "S1+S2": "#f9e0a8",
    "S1+S2+S3": "#c9b3e6",
    "S3": "#b7c9e2",
    "S2+S3": "#93acd6",
    "S1+S3": "#bfe3e0",
    "none": "#eeeeee",
}
CURVE_STYLES = {
    "H": ("tab:green", "-"),
    "F1": ("tab:gray", "--"),
    "BEB": ("tab:red", "-"),
    "GR-SL": ("tab:purple", "-"),
    "F2": ("tab:orange", "-"),
}


def plot_stability_map(doc: dict, path: str | os.PathLike[str], overlay_grid: bool = True) -> None:
    """The map of a ``map.json`` document: filled regions, curves, points, grid, probabilities."""
    from matplotlib.patches import Patch, PathPatch
    from matplotlib.path import Path as MplPath

    prob = doc.get("probability")
    ncols = 3 if prob else 1
    fig, axes = plt.subplots(1, ncols, figsize=(7.5 * ncols, 6.0), squeeze=False)
    ax = axes[0, 0]
    handles = []
    for region in doc["regions"]:
        colour = REGION_COLOURS.get(region["attractors"], "#dddddd")
        for poly in region["polygons"]:
            rings = [poly["exterior"], *poly["holes"]]
            verts, codes = [], []
            for ring in rings:
                verts += ring
                codes += [MplPath.MOVETO] + [MplPath.LINETO] * (len(ring) - 2) + [MplPath.CLOSEPOLY]
            ax.add_patch(PathPatch(MplPath(verts, codes), facecolor=colour, edgecolor="none", zorder=0))
        handles.append(Patch(facecolor=colour, label=f"{region['attractors']}: {region['name']}"))
    seen = set()
    for curve in doc["curves"]:
        if not curve["points"]:
            continue
        c, ls = CURVE_STYLES.get(curve["label"], ("k", "-"))
        xy = np.array([[p["x"], p["y"]] for p in curve["points"]])
        lab = curve["label"] if curve["label"] not in seen else None
        seen.add(curve["label"])
        if curve["label"] == "H":
            sub = np.array([p.get("subcritical", True) for p in curve["points"]])
            ax.plot(xy[:, 0], xy[:, 1], color=c, ls=ls, lw=2, label="H (subcritical)" if lab else None, zorder=3)
            if (~sub).any():
                masked = np.where(sub[:, None], np.nan, xy)
                ax.plot(masked[:, 0], masked[:, 1], color=c, ls=":", lw=3, label="H (supercritical)", zorder=3)
        else:
            ax.plot(xy[:, 0], xy[:, 1], color=c, ls=ls, lw=2, label=lab, zorder=3)
    marks = {"GH": ("D", "k"), "cusp": ("^", "k"), "BT": ("s", "k"), "crossing": ("o", "none")}
    shown = set()
    for s in doc["special_points"]:
        m, fc = marks.get(s["label"], ("x", "k"))
        ax.plot(
            s["x"], s["y"], m, ms=7, mfc=fc, mec="k", zorder=5, label=s["label"] if s["label"] not in shown else None
        )
        shown.add(s["label"])
    ox, oy = doc["operating_point"]
    ax.plot(ox, oy, "*", ms=16, color="gold", mec="k", zorder=6, label="preset operating point")
    grid = doc.get("grid_check")
    if overlay_grid and grid:
        cells = grid["cells"]
        good = np.array([[c["x"], c["y"]] for c in cells if c["grid"] == c["map"]])
        bad = np.array([[c["x"], c["y"]] for c in cells if c["grid"] != c["map"]])
        if len(good):
            ax.plot(good[:, 0], good[:, 1], ".", ms=2.5, color="k", alpha=0.5, zorder=4, label="grid cell agrees")
        if len(bad):
            ax.plot(bad[:, 0], bad[:, 1], "x", ms=7, color="crimson", mew=2, zorder=6, label="grid cell disagrees")
        ax.set_title(
            f"{grid['n']}x{grid['n']} grid from S1, S2, S3 starts agrees on {100 * grid['agreement']:.1f} % of cells",
            fontsize=10,
        )
    (x0, x1), (y0, y1) = doc["x"]["range"], doc["y"]["range"]
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    xlabel = f"{doc['x']['name']} ({doc['x'].get('unit', '-')})"
    ylabel = f"{doc['y']['name']} ({doc['y'].get('unit', '-')})"
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    leg1 = ax.legend(handles=handles, loc="upper left", fontsize=7, title="regions (stable attractors)")
    ax.add_artist(leg1)
    ax.legend(loc="lower right", fontsize=7)
    if prob:
        for k, (key, title) in enumerate((("stick_slip", "P(stick-slip stable)"), ("multistable", "P(S1 + S2 + S3)"))):
            a = axes[0, k + 1]
            im = a.pcolormesh(
                prob["x"], prob["y"], np.array(prob[key]), vmin=0, vmax=1, cmap="magma", shading="nearest"
            )
            a.set_title(f"{title}, {prob['draws']} posterior draws", fontsize=10)
            a.set_xlabel(xlabel)
            a.set_ylabel(ylabel)
            a.plot(ox, oy, "*", ms=14, color="gold", mec="k")
            fig.colorbar(im, ax=a)
    fig.tight_layout()
    save_figure(fig, path)
