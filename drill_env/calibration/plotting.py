"""Figures of a calibration and a validation: time series, hysteresis loops, laws, posterior."""

from __future__ import annotations

import os
from typing import TYPE_CHECKING, Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from drill_env.calibration.signals import STICK_FILTER_HZ, lowpass  # noqa: E402
from drill_env.dynamics import bit
from drill_env.plotting import save_figure  # noqa: E402

if TYPE_CHECKING:
    from drill_env.calibration.calibrate import CalibrationResult
    from drill_env.calibration.fit_data import FitData

__all__ = ["plot_fit", "plot_validation"]

SHOW_S = 2.0
"""Seconds of the record shown in the time-series panels."""


def _span(data: FitData, t0: float, seconds: float = SHOW_S) -> np.ndarray:
    return (data.t >= t0) & (data.t < t0 + seconds)


def _torque_panel(ax: plt.Axes, t: np.ndarray, measured: np.ndarray, model: np.ndarray, name: str) -> None:
    ax.plot(t, measured, color="k", lw=1.4, label="measured (10 Hz)")
    ax.plot(t, model, color="C3", lw=1.2, ls="--", label=name)
    ax.set_ylabel("torque on bit (N m)")
    ax.set_xlabel("time (s)")
    ax.legend(fontsize=8)


def plot_fit(result: CalibrationResult, path: str | os.PathLike[str]) -> None:
    """Calibration figure: replay against the record, torque-speed loops, fitted laws, posterior."""
    from drill_env.calibration.replay_fit import predict_replay

    data = result.data
    fs = data.fs
    pred = predict_replay(result.params, data)
    pb = lowpass(pred["bit_speed"], fs, STICK_FILTER_HZ)
    pt = lowpass(pred["bit_torque"], fs, STICK_FILTER_HZ)
    fig = plt.figure(figsize=(14, 10))
    gs = fig.add_gridspec(3, 3)
    m = _span(data, 2.0)
    t = data.t[m]
    ax = fig.add_subplot(gs[0, :2])
    ax.plot(data.t[m], data.raw.top_speed[m], color="0.75", lw=0.6, label="top speed, raw")
    ax.plot(t, data.top_speed[m], color="C2", lw=1.0, label="top speed, cleaned (replay input)")
    ax.plot(t, data.bit_speed[m], color="k", lw=1.4, label="bit speed, measured (10 Hz)")
    ax.plot(t, pb[m], color="C3", lw=1.2, ls="--", label="bit speed, replay")
    ax.axhline(0.5, color="0.5", lw=0.6, ls=":")
    ax.set_ylabel("speed (rad/s)")
    ax.legend(fontsize=8, ncol=2, loc="upper right")
    ax.set_title(f"replay of the calibrated rig ({result.report['selected_law']} law)")
    _torque_panel(fig.add_subplot(gs[1, :2], sharex=ax), t, data.bit_torque[m], pt[m], "replay")
    # hysteresis loops over the whole record
    ax = fig.add_subplot(gs[0, 2])
    ax.plot(data.bit_speed, data.bit_torque, color="k", lw=0.3, alpha=0.6, label="measured")
    ax.plot(pb, pt, color="C3", lw=0.3, alpha=0.6, label="replay")
    ax.set_xlabel("bit speed (rad/s)")
    ax.set_ylabel("torque on bit (N m)")
    ax.set_title("torque-speed loops")
    ax.legend(fontsize=8)
    # laws: measured torque / (R_b W) while slipping, against each fitted law
    ax = fig.add_subplot(gs[1, 2])
    slip = data.bit_speed > 1.0
    r_b = result.params.R_b
    q = result.params
    load = data.wob if q.wob_exponent == 1.0 else np.array([bit.bit_load(q, float(w)) for w in data.wob])
    ax.plot(
        data.bit_speed[slip][::7],
        (data.bit_torque / (r_b * load))[slip][::7],
        ",",
        color="0.6",
        label="T / (R_b W), measured" if q.wob_exponent == 1.0 else "T / (R_b W_ref (W/W_ref)^alpha), measured",
    )
    w = np.linspace(0.0, max(1.0, float(data.bit_speed.max())), 200)
    for i, (name, f) in enumerate(result.fits.items()):
        q = f.params
        mu = [bit.friction_coefficient(q, x) for x in w]
        ax.plot(
            w,
            mu,
            color=f"C{i}",
            lw=1.5,
            label=f"{name}{' (selected)' if name == result.report['selected_law'] else ''}",
        )
    ax.set_xlabel("bit speed (rad/s)")
    ax.set_ylabel("friction coefficient")
    ax.legend(fontsize=7)
    ax.set_title("bit-rock laws")
    # posterior marginals
    post = result.posterior
    if post is not None:
        k = len(post.names)
        sub = gs[2, :].subgridspec(1, k)
        for i, name in enumerate(post.names):
            ax = fig.add_subplot(sub[0, i])
            ax.hist(post.draws[:, i], bins=30, color="C0", alpha=0.8)
            q05, q50, q95 = np.percentile(post.draws[:, i], [5, 50, 95])
            for q in (q05, q95):
                ax.axvline(q, color="k", lw=0.8, ls=":")
            ax.axvline(q50, color="k", lw=1.0)
            ax.set_title(name, fontsize=9)
            ax.tick_params(labelsize=7)
            ax.set_yticks([])
    fig.suptitle(f"calibration on {result.report['data']['source']}", fontsize=11)
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)


def plot_validation(
    report: dict[str, Any], data: FitData, predicted: dict[str, np.ndarray], path: str | os.PathLike[str]
) -> None:
    """Validation figure: measured and predicted series, and hysteresis loops side by side.

    The whole-record panel shades long sticks and hatches stalls (top and bit stopped),
    the measured in its upper half and the predicted in its lower; a replay has no
    predicted stalls (its top speed is the record's) and says so.
    """
    fs = data.fs
    pb = lowpass(predicted["bit_speed"], fs, STICK_FILTER_HZ)
    pt = lowpass(predicted["bit_torque"], fs, STICK_FILTER_HZ)
    closed = report["mode"] == "closed-loop"
    fig = plt.figure(figsize=(14, 12))
    gs = fig.add_gridspec(4, 3, height_ratios=(0.8, 1.0, 1.0, 1.0))
    # the whole record first, long sticks shaded: they are what a 2 s excerpt would hide
    ax_all = fig.add_subplot(gs[0, :])
    ax_all.plot(data.t, data.bit_speed, color="k", lw=0.6, label="bit, measured")
    ax_all.plot(data.t, pb, color="C3", lw=0.6, alpha=0.8, label="bit, predicted")
    longs = report["whole_record"]["long_sticks"]
    stalls = report["whole_record"]["stalls"]
    for side, color, y in (("measured", "0.3", (0.5, 1.0)), ("predicted", "C3", (0.0, 0.5))):
        for i, (a, b) in enumerate(longs[side]):
            label = f"stick >= {longs['at_least_s']:g} s, {side}" if i == 0 else None
            ax_all.axvspan(a, b, ymin=y[0], ymax=y[1], color=color, alpha=0.25, label=label)
        # a stall (top stopped too) hatched over its stick's shading: a stall is always inside a stick
        for i, (a, b) in enumerate(stalls[side] or []):
            label = f"stall >= {stalls['at_least_s']:g} s (top stopped too), {side}" if i == 0 else None
            ax_all.axvspan(
                a, b, ymin=y[0], ymax=y[1], facecolor="none", edgecolor=color, hatch="///", lw=0.8, label=label
            )
    if stalls["predicted"] is None:
        ax_all.text(
            0.005,
            0.04,
            "replay imposes the record's top speed: no predicted stalls",
            transform=ax_all.transAxes,
            fontsize=7,
            color="C3",
            bbox={"facecolor": "white", "alpha": 0.8, "lw": 0},
        )
    ax_all.set_xlim(float(data.t[0]), float(data.t[-1]))
    ax_all.set_ylabel("bit speed (rad/s)")
    ax_all.set_xlabel("t (s)")
    # below the panel: over it, the legend would hide the long stick it explains
    ax_all.legend(fontsize=8, ncol=6, loc="upper center", bbox_to_anchor=(0.5, -0.22), frameon=False)
    ax_all.set_title(
        f"{report['mode']}: {report['model']} on {report['data']}, the whole record (10 Hz low-passed)"
        + (" (closed loop runs on its own: phases drift)" if closed else "")
    )
    m = _span(data, max(0.0, float(data.t[-1]) - SHOW_S - 1.0))
    t = data.t[m]
    ax0 = fig.add_subplot(gs[1, :2])
    ax0.plot(t, data.bit_speed[m], color="k", lw=1.4, label="bit, measured")
    ax0.plot(t, pb[m], color="C3", lw=1.2, ls="--", label="bit, predicted")
    if closed:
        ax0.plot(t, lowpass(data.record.top_speed, fs, STICK_FILTER_HZ)[m], color="C2", lw=1.0, label="top, measured")
        ax0.plot(
            t,
            lowpass(predicted["top_speed"], fs, STICK_FILTER_HZ)[m],
            color="C1",
            lw=1.0,
            ls="--",
            label="top, predicted",
        )
    else:
        ax0.plot(t, data.top_speed[m], color="C2", lw=0.8, alpha=0.7, label="top, measured (input)")
    ax0.axhline(0.5, color="0.5", lw=0.6, ls=":")
    ax0.set_ylabel("speed (rad/s)")
    ax0.legend(fontsize=8, ncol=2)
    ax0.set_title(f"the last {SHOW_S:g} s but one")
    _torque_panel(fig.add_subplot(gs[2, :2], sharex=ax0), t, data.bit_torque[m], pt[m], "predicted")
    lim_w = (min(-0.5, float(np.nanmin(pb))), max(float(data.bit_speed.max()), float(np.nanmax(pb))) * 1.05)
    lim_t = (0.0, max(float(data.bit_torque.max()), float(np.nanmax(pt))) * 1.1)
    for j, (name, w, tq, color) in enumerate(
        (("measured", data.bit_speed, data.bit_torque, "k"), ("predicted", pb, pt, "C3"))
    ):
        ax = fig.add_subplot(gs[j + 1, 2])
        ax.plot(w, tq, color=color, lw=0.3, alpha=0.7)
        ax.set_xlim(*lim_w)
        ax.set_ylim(*lim_t)
        ax.set_title(f"hysteresis loops, {name}", fontsize=9)
        ax.set_xlabel("bit speed (rad/s)")
        ax.set_ylabel("torque on bit (N m)")
    # per-window measures
    ax = fig.add_subplot(gs[3, :2])
    keys = ("stick_fraction", "period_s", "bit_speed_p99", "tob_p5", "tob_p95", "longest_stick_s")
    windows = report["windows"]
    x = np.arange(len(windows))
    width = 0.8 / len(keys)
    for i, k in enumerate(keys):
        ratio = [
            (w["predicted"][k] / w["measured"][k]) if w["measured"][k] and w["predicted"][k] is not None else np.nan
            for w in windows
        ]
        ax.bar(x + i * width - 0.4 + width / 2, ratio, width, label=k)
    ax.axhline(1.0, color="k", lw=0.8)
    ax.set_xticks(x, [f"{w['t0']:.0f}-{w['t1']:.0f} s" for w in windows])
    ax.set_ylabel("predicted / measured")
    ax.legend(fontsize=7, ncol=5)
    ax.set_title("window measures")
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)
