"""The bifurcation diagram figure (the paper's Fig. 4a style)."""

from __future__ import annotations

import os
from typing import TYPE_CHECKING

import numpy as np

from drill_env.plotting import plt, save_figure

if TYPE_CHECKING:
    from drill_env.continuation.diagram import Diagram

__all__ = ["plot_diagram"]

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
