"""Figures of simulations (the paper's Fig. 3 layout), written atomically."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from drill_env.dynamics import bit  # noqa: E402
from drill_env.dynamics import kernels as K  # noqa: E402
from drill_env.dynamics.model import Trajectory  # noqa: E402

__all__ = ["plot_trajectory", "plot_well_run", "plot_wave_map", "save_figure"]


def save_figure(fig: plt.Figure, path: str | os.PathLike[str], dpi: int = 110) -> None:
    """Save ``fig`` through a temporary file and a rename, then close it."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.stem}.", suffix=path.suffix or ".png")
    os.close(fd)
    try:
        fig.savefig(tmp, dpi=dpi)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    finally:
        plt.close(fig)


def _disk_names(n_disks: int) -> list[str]:
    pipes = ["pipe"] if n_disks == 4 else [f"pipe {i}" for i in range(1, n_disks - 2)]
    return ["table"] + pipes + ["collar", "bit"]


def plot_trajectory(traj: Trajectory, path: str | os.PathLike[str], title: str | None = None) -> None:
    """Angular velocities of all disks, torque on bit, drive, and the bit phase portrait."""
    idx = traj.index
    t = traj.t
    fig, axes = plt.subplots(2, 2, figsize=(12, 7.5), constrained_layout=True)
    ax_w, ax_phase, ax_tb, ax_drive = axes[0, 0], axes[0, 1], axes[1, 0], axes[1, 1]
    stuck = traj.mode == K.STICK
    for i, name in enumerate(_disk_names(traj.params.n_disks)):
        ax_w.plot(t, traj.states[:, idx.speed(i)], lw=1.0 if name != "bit" else 1.6, label=name)
    ax_w.set(xlabel="time (s)", ylabel="angular velocity (rad/s)", title="disk speeds")
    ax_w.legend(loc="upper right", fontsize=8, ncol=2)
    tb = traj.bit_torque
    ax_tb.plot(t, tb, color="tab:red", lw=1.0)
    q = traj.params
    ax_tb.axhline(
        bit.breakaway_torque(q.replace(wob=float(traj.ctrl[1]))), color="k", ls=":", lw=0.8, label="break-away T0"
    )
    ax_tb.set(xlabel="time (s)", ylabel="torque on bit T_b (N m)", title="bit-rock torque")
    ax_tb.legend(loc="lower right", fontsize=8)
    for ax in (ax_w, ax_tb):
        ax.fill_between(t, 0, 1, where=stuck, transform=ax.get_xaxis_transform(), color="0.85", lw=0, label=None)
    x_b = traj.states[:, idx.bit_twist]
    y_b = traj.bit_speed
    settled = t >= 0.5 * t[-1]
    ax_phase.plot(x_b[~settled], y_b[~settled], color="0.7", lw=0.6, label="transient")
    ax_phase.plot(x_b[settled], y_b[settled], color="tab:blue", lw=1.2, label="settled")
    ax_phase.set(xlabel="bit twist x_b = phi_b - phi_r (rad)", ylabel="bit speed (rad/s)", title="phase portrait")
    ax_phase.legend(fontsize=8)
    if traj.params.drive == "dc_motor":
        ax_drive.plot(t, traj.current, color="tab:green", lw=1.0)
        ax_drive.set(ylabel="armature current (A)", title=f"DC drive at {traj.ctrl[0]:.4g} V")
    else:
        ax_drive.plot(t, np.full_like(t, traj.ctrl[0]), color="tab:green")
        ax_drive.set(ylabel="table torque u (N m)", title="constant-torque drive")
    ax_drive.set_xlabel("time (s)")
    fig.suptitle(title or f"{traj.params.name}: WOB {traj.ctrl[1]:.5g} N (stick phases shaded)")
    save_figure(fig, path)


def plot_well_run(run: Any, path: str | os.PathLike[str], title: str | None = None) -> None:
    """A distributed string's run: speed along depth over time, and the surface's speed and torque.

    ``run`` is a :class:`drill_env.dynamics.wave.WellRun` recorded with a speed profile
    (``profile_dt > 0``). The top panel shows each depth's speed over time (the wave running
    down and back); the lower ones the top drive's and the bit's speed and the torque at the
    surface.
    """
    fig, axes = plt.subplots(3, 1, figsize=(10, 9), sharex=True, gridspec_kw={"height_ratios": [2.2, 1, 1]})
    ax = axes[0]
    if run.profile.shape[0]:
        mesh = ax.pcolormesh(run.profile_t, run.grid.node_md, run.profile.T, shading="auto", cmap="viridis")
        fig.colorbar(mesh, ax=ax, label="speed (rad/s)", pad=0.01)
    ax.invert_yaxis()
    ax.set_ylabel("measured depth (m)")
    ax.set_title(title or f"{run.grid.well.name}: speed along the string")
    axes[1].plot(run.t, run.bit_speed, lw=0.8, label="bit")
    axes[1].plot(run.t, run.top_speed, lw=0.8, label="top drive")
    axes[1].set_ylabel("speed (rad/s)")
    axes[1].legend(loc="upper right", fontsize=8)
    axes[2].plot(run.t, run.top_torque / 1e3, lw=0.8, label="pipe at surface")
    axes[2].plot(run.t, run.drive_torque / 1e3, lw=0.6, alpha=0.7, label="drive")
    axes[2].set_ylabel("torque (kN m)")
    axes[2].set_xlabel("time (s)")
    axes[2].legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    save_figure(fig, path)


def plot_wave_map(m: Any, path: str | os.PathLike[str]) -> None:
    """A :class:`~drill_env.dynamics.wave_map.WaveMap`: stick fraction over the grid, the regions' borders drawn."""
    from drill_env.dynamics.wave_map import MAP_AXES

    fig, ax = plt.subplots(figsize=(7, 4.5))
    mesh = ax.pcolormesh(m.rpm, m.values, m.stick_fraction, shading="nearest", cmap="magma_r", vmin=0, vmax=1)
    fig.colorbar(mesh, ax=ax, label="bit stick fraction")
    if m.rpm.size > 1 and m.values.size > 1:
        ax.contour(m.rpm, m.values, m.region, levels=[0.5, 1.5], colors=["white", "cyan"], linewidths=1.2)
    ax.set_xlabel("setpoint (rpm)")
    ax.set_ylabel(MAP_AXES[m.axis][0])
    ax.set_title(f"{m.well}, {m.controller}: stick-slip map (contours: torsional, stick-slip)")
    fig.tight_layout()
    save_figure(fig, path)
