"""``render_mode="rgb_array"``: the string's disks turning and recent speed traces."""

from __future__ import annotations

import numpy as np

from drill_env.envs.core import DrillBatch
from drill_env.plotting import plt

__all__ = ["render_string"]


def render_string(batch: DrillBatch, i: int, trace: np.ndarray) -> np.ndarray:
    """RGB array (H, W, 3) of string ``i``: disks with angle marks, twist, speed traces."""
    idx = batch.index
    z = batch.states[i]
    n = batch.base.n_disks
    angles = z[idx.table_angle] + np.concatenate([[0.0], np.cumsum(z[idx.twists()])])
    fig, (ax_s, ax_t) = plt.subplots(1, 2, figsize=(6.4, 3.6), dpi=100, gridspec_kw={"width_ratios": [1, 2]})
    ys = np.linspace(0.9, 0.1, n)
    ax_s.plot([0.5, 0.5], [ys[0], ys[-1]], color="0.6", lw=3, zorder=0)
    names = batch.base.chain().bodies
    stuck = batch.modes[i] == 0
    for k, (y, a) in enumerate(zip(ys, angles, strict=True)):
        colour = "tab:red" if (k == n - 1 and stuck) else "tab:blue"
        ax_s.add_patch(plt.Circle((0.5, y), 0.07, color=colour, alpha=0.8))
        ax_s.plot([0.5, 0.5 + 0.07 * np.cos(a)], [y, y + 0.07 * np.sin(a)], color="k", lw=2)
        ax_s.text(0.62, y, names[k], va="center", fontsize=7)
    ax_s.set(xlim=(0.2, 0.95), ylim=(0, 1), aspect="equal", title="stuck" if stuck else "slipping")
    ax_s.axis("off")
    t = np.arange(len(trace)) * batch.cfg.control_period
    if len(trace):
        ax_t.plot(t, trace[:, 0], label="top", color="tab:blue")
        ax_t.plot(t, trace[:, 1], label="bit", color="tab:red")
    ax_t.set(xlabel="time in window (s)", ylabel="speed (rad/s)", title=f"WOB {batch.wob[i] / 1e3:.1f} kN")
    ax_t.legend(loc="upper right", fontsize=7)
    fig.tight_layout()
    fig.canvas.draw()
    image = np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()
    plt.close(fig)
    return image
