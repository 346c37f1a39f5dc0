"""The rig run free, as the environments run it: its own motor and chain at constant voltage, fed the WOB.

With the bit side fixed (the replay fit's, or moved by a free-running structure), a DC motor
at constant voltage drives the whole chain, and the table inertia and the drive's softness
(and any field a structure adds) are fitted to the measured windows' statistics: a
Latin-hypercube batch of simulations, optionally differential evolution, then Nelder-Mead.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np
from scipy.optimize import differential_evolution, minimize
from scipy.stats import qmc

from drill_env.calibration.fit_data import FitData, record_windows
from drill_env.calibration.laws import FreeParameter
from drill_env.calibration.metrics import (
    BREAKAWAY_FILTER_HZ,
    breakaway_age,
    stick_rows,
    window_measures,
)
from drill_env.calibration.rig_model import TOP_COUPLING_NAMES, stable_time_step, with_top_assembly
from drill_env.calibration.signals import STICK_FILTER_HZ, lowpass
from drill_env.calibration.wob import wob_setpoint
from drill_env.params import ModelParams

__all__ = [
    "CLOSED_LOOP_PARAMETERS",
    "DRIVE_LIMIT",
    "CLOSED_LOOP_SETTLE_S",
    "CLOSED_LOOP_WOB",
    "ClosedLoopFit",
    "ClosedLoopObjective",
    "check_closed_loop_wob",
    "closed_loop_initial_state",
    "closed_loop_run",
    "closed_loop_window_ok",
    "closed_loop_windows",
    "fit_closed_loop",
    "measured_windows",
    "whole_record_run",
    "whole_record_wob",
]

CLOSED_LOOP_SETTLE_S = 4.0
"""Seconds simulated from rest before the closed-loop run is compared with the record."""


def closed_loop_initial_state(params: ModelParams, top_speed: float, bit_speed: float, bit_torque: float) -> np.ndarray:
    """The chain in a record's first state.

    The top assembly turns at the top speed and the bit at its speed; every connection
    carries the measured torque, and the armature current delivers it.
    """
    from drill_env.dynamics import bit
    from drill_env.dynamics.model import StateIndex

    n = params.n_disks
    index = StateIndex(n)
    z = np.zeros(index.dim)
    w = max(bit_speed, 0.0) if bit_speed > 0.05 else 0.0
    if params.memory and w > 0:
        z[index.contact_age] = params.memory_slip / w  # the age steady sliding holds
    for disk in range(n - 1):  # every body above the shaft turns with the top
        z[index.speed(disk)] = top_speed
    z[index.bit_speed] = w
    load = bit_torque + params.c_rb * w
    for connection, k in enumerate(params.chain().stiffness[:-1], start=1):  # the top's own, carrying the load
        z[index.twist(connection)] = -load / k
    z[index.bit_twist] = bit.twist_for_reaction(params, bit_torque, top_speed, w)
    z[index.current] = (load + params.c_rt * top_speed) / (params.gear_ratio * params.torque_constant)
    return z


def record_start(data: FitData) -> tuple[float, float, float]:
    """The record's first (top speed, bit speed, torque on bit): the state a free run over it starts from."""
    return float(data.top_speed[0]), float(data.bit_speed[0]), float(data.bit_torque[0])


def closed_loop_run(
    params_list: list[ModelParams],
    duration: float,
    wob: float | np.ndarray,
    sample_period: float,
    start: tuple[float, float, float] | None = None,
) -> dict[str, np.ndarray]:
    """Simulate strings at constant voltage; samples every ``sample_period``.

    ``wob``: one WOB (N) for every string, one per string, or a series per string, shape
    ``(B, n)`` with ``n = round(duration / sample_period)``: the WOB of each sample, held
    over its steps (a measured WOB fed into the free run), the settling run at its first
    value.

    Each string starts from rest, or with ``start = (top speed, bit speed, torque on bit)``
    from :func:`closed_loop_initial_state` (a rig already in stick-slip, as a record is),
    and settles for :data:`CLOSED_LOOP_SETTLE_S`. All strings advance together in the
    simulator's batch kernel. Returns ``top_speed``, ``bit_speed`` and ``bit_torque`` (the
    shaft's torque on the bit) of shape (B, n).
    """
    from drill_env.dynamics import bit
    from drill_env.dynamics.model import StateIndex, controls, sample_batch, simulate_batch

    q0 = params_list[0]
    h = min(q.time_step for q in params_list)  # one step for the batch: the smallest any string needs
    per = int(round(sample_period / h))
    if per < 1 or abs(per * h - sample_period) > 1e-9:
        raise ValueError(f"sample_period {sample_period} s must be a whole number of time steps ({h} s)")
    n_b = len(params_list)
    dim = StateIndex(q0.n_disks).dim
    states = np.zeros((n_b, dim))
    if start is not None:
        states = np.stack([closed_loop_initial_state(q, *start) for q in params_list])
    n = int(round(duration / sample_period))
    wob = np.asarray(wob, dtype=float)
    if wob.ndim == 2:
        if wob.shape != (n_b, n):
            raise ValueError(f"wob series of shape {wob.shape}: one row of {n} samples per string ({n_b}) needed")
        series = np.ascontiguousarray(wob)
        wobs = series[:, 0]
    else:
        wobs = np.broadcast_to(wob, (n_b,))
        series = np.repeat(wobs[:, None], n, axis=1)  # a constant row per string
    ctrls = np.stack([controls(q, wob=float(w)) for q, w in zip(params_list, wobs)])
    settle = int(round(CLOSED_LOOP_SETTLE_S / h))
    states, modes, _ = simulate_batch(params_list, states, settle * h, ctrls=ctrls, time_step=h)
    index = StateIndex(q0.n_disks)
    # table speed, collar speed, shaft twist and bit speed before each sample's steps; the
    # top's speed is the collar's body, the shaft's upper end (the table's too where the top
    # assembly is rigid; the far side of a compliant motor-table coupling where it is not)
    cols = (index.table_speed, index.collar_speed, index.bit_twist, index.bit_speed)
    samples = sample_batch(params_list, states, modes, ctrls, series, per, h, cols)
    top, bit_speed = samples[:, :, 1], samples[:, :, 3]
    # the shaft's torque on the bit, string by string
    tq = np.stack([bit.reaction_torque(q, s[:, 2], s[:, 1], s[:, 3]) for q, s in zip(params_list, samples)])
    return {"top_speed": top, "bit_speed": bit_speed, "bit_torque": tq}


CLOSED_LOOP_WOB = ("measured", "median", "setpoint", "held")
"""What a free run sees as WOB: the record's measured WOB, sample by sample; a window's median held constant;
the setpoint the record implies, its slow part (:func:`~drill_env.calibration.wob.wob_setpoint`), as an env
commands it; or the whole record's median held through every window (``"held"``: the test of whether the
rig's stick-slip follows the load cell's slow swings at all). A model whose WOB answers the bit is fed the
setpoint in every mode but the medians'."""
CLOSED_LOOP_LEAD_S = 2.0
"""Seconds of the record a window's free run goes through before the window, so that it forgets its start."""
WINDOW_MARGIN_S = 0.5
"""Seconds simulated on each side of a closed-loop window, so that its filtered signals have no edge."""


def check_closed_loop_wob(wob: str) -> None:
    """Refuse a WOB mode other than :data:`CLOSED_LOOP_WOB`."""
    if wob not in CLOSED_LOOP_WOB:
        raise ValueError(f"wob = {wob!r} is not allowed: one of {', '.join(map(repr, CLOSED_LOOP_WOB))}")


def closed_loop_windows(
    params_list: list[ModelParams],
    data: FitData,
    spans: list[tuple[float, float]],
    wob: str = "measured",
    breakaway: bool = False,
) -> list[list[dict[str, np.ndarray]]]:
    """Free runs of every parameter set over every window: ``out[i][j]`` for set ``i``, window ``j``.

    Each run is the model on its own at its voltage, from the record's first state settled
    for :data:`CLOSED_LOOP_SETTLE_S`, through :data:`CLOSED_LOOP_LEAD_S` of the record
    before the window and :data:`WINDOW_MARGIN_S` on either side. Its WOB is the
    record's, sample by sample (``wob="measured"``: the rig's WOB is an input the record
    holds, and it swings by 40-100 N within a window), or the window's median held
    constant (``"median"``). Before the record's first sample and after its last, the WOB
    is held at the end value. A model whose WOB answers the bit (``wob_torque_gain``) is
    fed the setpoint the record implies instead (:func:`~drill_env.calibration.wob.wob_setpoint`),
    and its own WOB answers its own torque. Returns the 10 Hz low-passed ``bit_speed``,
    ``bit_torque`` and ``top_speed`` of the window itself; with ``breakaway``, also
    ``bit_torque_breakaway`` (the torque at
    :data:`~drill_env.calibration.metrics.BREAKAWAY_FILTER_HZ`, where a stick's break-away is
    read) and ``wob`` (the WOB the run was fed, at that rate). All runs go in one batch.
    """
    check_closed_loop_wob(wob)
    fs = data.fs
    n_rec = len(data.t)
    pre = int(round((CLOSED_LOOP_LEAD_S + WINDOW_MARGIN_S) * fs))
    post = int(round(WINDOW_MARGIN_S * fs))
    cuts = [(int(round(t0 * fs)), int(round(t1 * fs))) for t0, t1 in spans]
    length = max(i1 - i0 for i0, i1 in cuts) + pre + post
    blocks: dict[float, np.ndarray] = {}

    def wob_rows(gain: float) -> np.ndarray:
        # the WOB command of each window's run: the record's, or for a model whose WOB
        # answers the bit the setpoint the record implies (one rule: calibration.wob)
        if gain not in blocks:
            w = wob_setpoint(data.wob, data.bit_torque, gain, fs, slow_input=wob == "setpoint")
            if wob in ("measured", "setpoint"):
                rows = [w[np.clip(np.arange(i0 - pre, i0 - pre + length), 0, n_rec - 1)] for i0, _ in cuts]
            else:
                raw = wob_setpoint(data.record.wob, data.bit_torque, gain, fs)
                held = float(np.median(raw))
                rows = [np.full(length, held if wob == "held" else float(np.median(raw[i0:i1]))) for i0, i1 in cuts]
            blocks[gain] = np.stack(rows)
        return blocks[gain]

    series = np.vstack([wob_rows(q.wob_torque_gain) for q in params_list])
    runs = [q for q in params_list for _ in spans]
    start = record_start(data)
    run = closed_loop_run(runs, length * data.dt, series, data.dt, start)
    lp = {k: lowpass(v, fs, STICK_FILTER_HZ) for k, v in run.items()}
    if breakaway:  # only for the age statistic: two more filters on every run of the fit's batches
        # the sticks' break-away torques are read faster than the sticks (a regular one lasts 44 ms)
        lp["bit_torque_breakaway"] = lowpass(run["bit_torque"], fs, BREAKAWAY_FILTER_HZ)
        lp["wob"] = lowpass(series, fs, BREAKAWAY_FILTER_HZ)
    out = []
    for i in range(len(params_list)):
        row = []
        for j, (i0, i1) in enumerate(cuts):
            b = i * len(spans) + j
            row.append({k: v[b, pre : pre + i1 - i0] for k, v in lp.items()})
        out.append(row)
    return out


def measured_windows(data: FitData, spans: list[tuple[float, float]]) -> list[dict[str, Any]]:
    """The record's measures per window, with its mean top speed (the closed-loop fit's targets)."""
    fs = data.fs
    top = lowpass(data.record.top_speed, fs, STICK_FILTER_HZ)
    out = []
    for t0, t1 in spans:
        i0, i1 = int(round(t0 * fs)), int(round(t1 * fs))
        m = window_measures(data.bit_speed[i0:i1], data.bit_torque[i0:i1], fs, top[i0:i1])
        m["top_speed_mean"] = float(np.mean(data.record.top_speed[i0:i1]))
        out.append(m)
    return out


def _window_measures_of(run: dict[str, np.ndarray], fs: float) -> dict[str, Any]:
    m = window_measures(run["bit_speed"], run["bit_torque"], fs, run["top_speed"])
    m["top_speed_mean"] = float(np.mean(run["top_speed"]))
    return m


CLOSED_LOOP_PARAMETERS: tuple[FreeParameter, ...] = (
    FreeParameter("J_top", 1e-3, 0.05, "log", "kg m^2", "top inertia (motor, gearbox, couplings) at the output shaft"),
    FreeParameter("motor_damping", 5e-3, 2.0, "log", "N m s/rad", "back-EMF damping N^2 K_t K_e / R"),
)
"""Parameters the closed-loop fit sets: the table inertia and the drive's softness. The bit
side keeps the replay's values, so one parameter set serves both ways of running the model."""

DRIVE_LIMIT = FreeParameter(
    "limit_share",
    0.5,
    1.05,
    "linear",
    "-",
    "the drive's current limit over its stall current V / R (at 1 or more: no limit, the line to stall)",
)
"""The drive-limit structure's field: the current limit as a share of the line's stall current, so the
limit's torque is that share of the line's stall torque ``u0`` (a share of 1 or more builds no limit)."""

CLOSED_LOOP_VOLTAGE = 6.0
"""Armature voltage (V) assigned to the record's run.

A record of speeds, torque and WOB holds neither voltage nor current, so only the drive's
stall torque ``u0 = N K V / R`` and back-EMF damping ``c_m = N^2 K^2 / R`` are identifiable
(``K = K_t = K_e``). ``u0`` follows from the record's means (over a cycle the table delivers
the mean load: ``u0 = mean(T) + (c_m + c_rt) mean(w_top)``), ``c_m`` is fitted, the gear
stays assumed and the voltage is set here; ``K`` and ``R`` follow.
"""


@dataclass
class ClosedLoopFit:
    """Drive parameters fitted in closed loop and the measures they reach.

    ``measured`` and ``predicted``: the whole record's measures (one free run over it);
    ``windows``: each window's measured and predicted measures and cost.
    """

    params: ModelParams
    values: dict[str, float]
    measured: dict[str, Any]
    predicted: dict[str, Any]
    cost: float
    simulations: int
    wob: str = "measured"
    windows: list[dict[str, Any]] = field(default_factory=list)
    age: dict[str, Any] | None = None
    objective: ClosedLoopObjective | None = field(default=None, repr=False)
    u: np.ndarray | None = field(default=None, repr=False)


def _closed_loop_measures(run: dict[str, np.ndarray], fs: float) -> list[dict[str, Any]]:
    out = []
    for b in range(run["top_speed"].shape[0]):
        lp = {k: lowpass(run[k][b], fs, STICK_FILTER_HZ) for k in ("top_speed", "bit_speed", "bit_torque")}
        out.append(_window_measures_of(lp, fs))
    return out


CLOSED_LOOP_STATISTICS = ("drive", "window", "window+age")
"""What a closed-loop fit's cost compares per window: ``"drive"``, the top-speed band and mean,
stick fraction and period (the drive's fit on a fixed bit side); ``"window"``, those and the
torque-on-bit band ends, the bit speed's 99th percentile and the longest stick (the free
run's window statistics, for a fit of the bit side and the drive together); ``"window+age"``, those and,
over all the fitted windows' regular sticks together, how their break-away grows with their age
(:func:`~drill_env.calibration.metrics.breakaway_age`), one more term beside the windows'."""

AGE_TOLERANCE = 0.05
"""The ``"window+age"`` cost's unit for the break-away's age exponent (the shipped record's is 0.17
+- 0.02 over its 74 regular sticks; its memoryless fits give 0.00, its fits with memory 0.04)."""

WINDOW_TOLERANCES = {"tob_p5": 0.15, "tob_p95": 0.15, "bit_speed_p99": 0.10, "top_speed_swing": 0.20}
"""Relative tolerance of each extra window statistic in the ``"window"`` cost (the issue's targets)."""

LONGEST_STICK_FLOOR_S = 0.02
"""Added to both longest sticks before their log ratio: a regular stick (0.03-0.06 s) and no stick
differ by about one unit, a 1.4 s stall and a regular stick by about five."""


def _closed_loop_cost(m: dict[str, Any], target: dict[str, Any], statistics: str = "drive") -> float:
    """Squared misses of the window's measures, each against its tolerance.

    ``"drive"``: the top speed's band ends in units of the measured swing, its mean relative
    to itself, the stick fraction in units of 0.05 and the period in units of 10 % (the
    closed-loop targets). A run with no period where the record has one counts as ten
    times the period. ``"window"`` adds the torque-on-bit band ends, the bit speed's 99th
    percentile and the top-speed swing relative to :data:`WINDOW_TOLERANCES`, and the longest stick as the
    base-2 logarithm of its ratio (so that a stall predicted as a regular stick costs as
    much as a period 50 % off).
    """
    top = np.array([m["top_speed_p5"], m["top_speed_p95"], m["top_speed_mean"]])
    if not np.all(np.isfinite(top)) or np.max(np.abs(top)) > 1e4:  # a run that blew up
        return 1e6
    cost = ((m["top_speed_p5"] - target["top_speed_p5"]) / target["top_speed_swing"]) ** 2
    cost += ((m["top_speed_p95"] - target["top_speed_p95"]) / target["top_speed_swing"]) ** 2
    cost += ((m["top_speed_mean"] - target["top_speed_mean"]) / target["top_speed_mean"]) ** 2
    cost += ((m["stick_fraction"] - target["stick_fraction"]) / CLOSED_LOOP_STICK_TOL) ** 2
    if target["period_s"] is not None:
        per = m["period_s"] if m["period_s"] is not None else 10 * target["period_s"]
        cost += ((per - target["period_s"]) / (CLOSED_LOOP_PERIOD_TOL * target["period_s"])) ** 2
    if statistics in ("window", "window+age"):
        for key, tol in WINDOW_TOLERANCES.items():
            cost += ((m[key] - target[key]) / (tol * abs(target[key]))) ** 2
        floor = LONGEST_STICK_FLOOR_S
        cost += math.log2((m["longest_stick_s"] + floor) / (target["longest_stick_s"] + floor)) ** 2
    return float(cost)


CLOSED_LOOP_STICK_TOL = 0.05
"""Closed-loop target: stick fraction within this (absolute) per window."""
CLOSED_LOOP_PERIOD_TOL = 0.10
"""Closed-loop target: period within this (relative) per window."""


def closed_loop_window_ok(measured: dict[str, Any], predicted: dict[str, Any]) -> bool:
    """Whether a free run meets the closed-loop targets in a window: stick fraction and period."""
    if abs(predicted["stick_fraction"] - measured["stick_fraction"]) > CLOSED_LOOP_STICK_TOL:
        return False
    pm, pp = measured["period_s"], predicted["period_s"]
    if pm is None or pp is None:
        return pm is None and pp is None
    return abs(pp - pm) <= CLOSED_LOOP_PERIOD_TOL * pm


def whole_record_run(params: ModelParams, data: FitData, wob: str = "measured") -> dict[str, np.ndarray]:
    """One free run over the whole record (raw rates, shape ``(n,)``), at its measured WOB or its median."""
    return _run_fed(params, data, whole_record_wob(params, data, wob))


def free_run_with_wob(
    params: ModelParams, data: FitData, wob: str = "measured"
) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """:func:`whole_record_run` and the WOB the model's bit bore in it: the command fed plus its response.

    ``max(W + gain T, 0)`` per sample, with ``W`` from :func:`whole_record_wob` and ``T`` the
    run's torque on bit (the command itself for a WOB that does not answer the bit).
    """
    fed = whole_record_wob(params, data, wob)
    run = _run_fed(params, data, fed)
    return run, np.maximum(fed + params.wob_torque_gain * run["bit_torque"], 0)


def _run_fed(params: ModelParams, data: FitData, fed: np.ndarray) -> dict[str, np.ndarray]:
    n = len(data.t)
    # a median's row is constant: the same run as that WOB held
    start = record_start(data)
    run = closed_loop_run([params], n * data.dt, fed[None, :], data.dt, start)
    return {k: v[0][:n] for k, v in run.items()}


def whole_record_wob(params: ModelParams, data: FitData, wob: str = "measured") -> np.ndarray:
    """The WOB command :func:`whole_record_run` feeds the model, per sample (N).

    The record's WOB (less the response to its torque when the model's WOB answers the
    bit), its slow part (``"setpoint"``), or its median held (``"median"`` and ``"held"``,
    the same over the whole record). The WOB the model's bit bears is this plus its own
    response, ``max(W + gain T, 0)``.
    """
    check_closed_loop_wob(wob)
    gain = params.wob_torque_gain
    if wob in ("measured", "setpoint"):
        return wob_setpoint(data.wob, data.bit_torque, gain, data.fs, slow_input=wob == "setpoint")
    return np.full(len(data.t), float(np.median(wob_setpoint(data.record.wob, data.bit_torque, gain, data.fs))))


class ClosedLoopObjective:
    """The free-running fit's cost: fitted values to a model, a batch of models to each window's cost.

    ``parameters`` are the fitted fields (:data:`CLOSED_LOOP_PARAMETERS` and any model field;
    a value replaces the bit side's), in their sampling coordinates ``u``. The drive line
    passes through the fitted windows' mean torque and top speed: the stall torque follows
    from the damping (:data:`CLOSED_LOOP_VOLTAGE`). :meth:`cost` is what
    :func:`fit_closed_loop` minimises, :meth:`window_costs` what the free-running posterior
    reads (:func:`~drill_env.calibration.posterior.sample_free_run_posterior`).
    """

    def __init__(
        self,
        bit_side: ModelParams,
        data: FitData,
        *,
        wob: str = "measured",
        parameters: tuple[FreeParameter, ...] = (),
        fit_windows: list[int] | None = None,
        statistics: str = "drive",
        start: dict[str, float] | None = None,
        prior_weight: float = 0.0,
        prior_scale: dict[str, float] | None = None,
    ) -> None:
        check_closed_loop_wob(wob)
        if statistics not in CLOSED_LOOP_STATISTICS:
            raise ValueError(f"statistics = {statistics!r} is not allowed: one of {', '.join(CLOSED_LOOP_STATISTICS)}")
        self.bit_side, self.data, self.wob, self.statistics = bit_side, data, wob, statistics
        self.free = parameters or CLOSED_LOOP_PARAMETERS
        self.all_spans = record_windows(data)
        self.chosen = list(range(len(self.all_spans))) if fit_windows is None else sorted(set(fit_windows))
        if not self.chosen or self.chosen[0] < 0 or self.chosen[-1] >= len(self.all_spans):
            raise ValueError(f"fit_windows = {fit_windows}: indices in 0..{len(self.all_spans) - 1}, at least one")
        self.all_targets = measured_windows(data, self.all_spans)
        self.spans = [self.all_spans[j] for j in self.chosen]
        self.targets = [self.all_targets[j] for j in self.chosen]
        self.lo = np.array([p.u_bounds[0] for p in self.free])
        self.hi = np.array([p.u_bounds[1] for p in self.free])
        # the drive line passes through the fitted windows' mean torque and top speed (a held-out
        # block's own means would leak into its prediction)
        seen = np.zeros(len(data.t), dtype=bool)
        for t0, t1 in self.spans:
            seen |= (data.t >= t0 - 1e-9) & (data.t < t1 - 1e-9)
        self._mean_torque = float(np.mean(data.record.bit_torque[seen]))
        self._mean_top = float(np.mean(data.record.top_speed[seen]))
        self._median_wob = float(np.median(data.record.wob[seen]))
        self._wob_seen, self._torque_seen = data.record.wob[seen], data.bit_torque[seen]
        self.age_target: dict[str, Any] | None = None
        if statistics == "window+age":
            # the record's own growth of the break-away with the stick's age, over the fitted windows
            fs = data.fs
            torque = lowpass(data.record.bit_torque, fs, BREAKAWAY_FILTER_HZ)
            wob_rec = lowpass(data.record.wob, fs, BREAKAWAY_FILTER_HZ)
            spans_i = [(int(round(t0 * fs)), int(round(t1 * fs))) for t0, t1 in self.spans]
            rows = [stick_rows(data.bit_speed[i0:i1], torque[i0:i1], wob_rec[i0:i1], fs) for i0, i1 in spans_i]
            self.age_target = breakaway_age(rows)
            if self.age_target is None:
                raise ValueError(
                    f"statistics = 'window+age': the fitted windows hold {sum(map(len, rows))} sticks, fewer than the "
                    "regression of the break-away on the stick's age needs; use statistics = 'window'"
                )
        self.prior_weight = prior_weight
        self._anchored = np.array([bool(start) and p.name in start for p in self.free])
        self._u_start = np.array([p.to_u(start[p.name]) if start and p.name in start else 0.0 for p in self.free])
        # log(2) by default: the prior's unit is a factor of two
        self._scales = np.array([math.log1p((prior_scale or {}).get(p.name, 1.0)) for p in self.free])

    def build(self, u: np.ndarray) -> ModelParams | None:
        """The model of the sampling coordinates ``u`` (``None`` where no valid model has them)."""
        bit_side = self.bit_side
        v = {p.name: p.from_u(float(x)) for p, x in zip(self.free, u)}
        cm = v["motor_damping"]
        u0 = self._mean_torque + (cm + bit_side.c_rt) * self._mean_top
        gear = bit_side.gear_ratio
        k_motor = CLOSED_LOOP_VOLTAGE * cm / (gear * u0)
        coupling = {k: v[k] for k in TOP_COUPLING_NAMES if k in v}
        share = v.get(DRIVE_LIMIT.name, 1.0)
        others = {
            k: x for k, x in v.items() if k not in ("J_top", "motor_damping", DRIVE_LIMIT.name, *TOP_COUPLING_NAMES)
        }
        gain = others.get("wob_torque_gain", bit_side.wob_torque_gain)
        # the nominal WOB: the record's, or the setpoint it implies for a WOB that answers the bit
        nominal = self._median_wob if gain == 0.0 else float(np.median(self._wob_seen - gain * self._torque_seen))
        try:
            q = with_top_assembly(bit_side, v["J_top"], **coupling).replace(
                voltage=CLOSED_LOOP_VOLTAGE,
                torque_constant=k_motor,
                emf_constant=k_motor,
                armature_resistance=(gear * k_motor) ** 2 / cm,
                # the limit as a share of the stall current V / R, whose torque is u0
                current_limit=share * CLOSED_LOOP_VOLTAGE * cm / (gear * k_motor) ** 2 if share < 1.0 else 0.0,
                wob=max(nominal, 0.0),
                **others,
            )
            # the step from the final drive: with_top_assembly saw the template's
            q = q.replace(time_step=stable_time_step(q))
        except ValueError:
            return None
        return q

    def window_costs(self, U: np.ndarray) -> np.ndarray:
        """Each fitted window's cost (:func:`_closed_loop_cost`) for each row of ``U``: ``(len(U), windows)``.

        Rows without a valid model are NaN.
        """
        built = [self.build(u) for u in U]
        ok = [i for i, q in enumerate(built) if q is not None]
        age = self.age_target is not None
        costs = np.full((len(U), len(self.spans) + int(age)), np.nan)
        if ok:
            runs = closed_loop_windows([built[i] for i in ok], self.data, self.spans, self.wob, age)
            for i, row in zip(ok, runs):
                for j, (r, target) in enumerate(zip(row, self.targets)):
                    costs[i, j] = _closed_loop_cost(_window_measures_of(r, self.data.fs), target, self.statistics)
                if age:
                    costs[i, -1] = self.age_cost(row)["cost"]
        return costs

    def age_cost(self, runs: list[dict[str, np.ndarray]]) -> dict[str, Any]:
        """The ``"window+age"`` term of one model's window runs: its break-away's age exponent against the record's.

        The squared miss in units of :data:`AGE_TOLERANCE`; a model with too few regular
        sticks to regress counts as an exponent of 0 (a memoryless bit's).
        """
        assert self.age_target is not None
        got = breakaway_age(
            [stick_rows(r["bit_speed"], r["bit_torque_breakaway"], r["wob"], self.data.fs) for r in runs]
        )
        e = 0.0 if got is None else got["age_exponent"]
        cost = ((e - self.age_target["age_exponent"]) / AGE_TOLERANCE) ** 2
        return {"measured": self.age_target, "predicted": got, "cost": float(cost)}

    def prior(self, U: np.ndarray) -> np.ndarray:
        """The weak Gaussian prior about the start, per row of ``U`` (0 without a start or a weight)."""
        if self.prior_weight > 0 and self._anchored.any():
            return self.prior_weight * np.sum(((U - self._u_start) / self._scales)[:, self._anchored] ** 2, axis=1)
        return np.zeros(len(U))

    def cost(self, U: np.ndarray) -> np.ndarray:
        """The fit's cost per row of ``U``: the windows' mean ``log(1 + c)`` and the prior."""
        # log1p: a window no drive matches (an intermittent one) must not outweigh the rest
        costs = np.array(
            [1e6 if np.isnan(row[0]) else float(np.mean([np.log1p(c) for c in row])) for row in self.window_costs(U)]
        )
        return costs + self.prior(U)


def fit_closed_loop(
    bit_side: ModelParams,
    data: FitData,
    *,
    wob: str = "measured",
    parameters: tuple[FreeParameter, ...] = CLOSED_LOOP_PARAMETERS,
    candidates: int = 128,
    refine: int = 3,
    fit_windows: list[int] | None = None,
    statistics: str = "drive",
    start: dict[str, float] | None = None,
    generations: int = 0,
    prior_weight: float = 0.0,
    prior_scale: dict[str, float] | None = None,
    rng: np.random.Generator | None = None,
    progress: Callable[[str], None] | None = None,
) -> ClosedLoopFit:
    """Fit the top inertia and the drive's softness so that free runs reproduce every window.

    Each 4 s window of the record is run on its own (:func:`closed_loop_windows`) at the
    record's WOB (``wob="measured"``, the default) or the window's median, and the cost is
    the mean over the windows of ``log(1 + c)``, ``c`` :func:`_closed_loop_cost` against
    that window's measures: one drive for every regime of the record, not one tuned to its
    average, and robust to a window that no drive matches. A scrambled
    Latin hypercube of ``candidates`` drives runs in one batch; Nelder-Mead polishes the
    ``refine`` best. ``parameters`` are the fitted fields: :data:`CLOSED_LOOP_PARAMETERS`,
    to which any other model field may be added (its value replaces the bit side's).

    ``fit_windows``: indices of the windows the cost sees (default all), so that a block of
    the record can be held out; every window is still predicted and reported.
    ``statistics``: what the cost compares (:data:`CLOSED_LOOP_STATISTICS`). ``start``:
    values (model units) that join the Latin hypercube as its first candidate, for
    example the replay fit's bit side, so that the search is never worse than it.
    ``generations``: with more than 0, SciPy's differential evolution searches on from the
    hypercube (as its initial population, every generation one batched simulation) for
    that many generations before the polish: the search for a fit of many fields, where
    a hypercube of a hundred points is sparse. ``prior_weight``: adds that much per
    squared factor of two of each started field's distance from its start,
    a weak Gaussian prior about the start: where the window statistics leave a direction
    flat (the top inertia, whose effect on the windows another parameter can take over),
    the fit stays at the start's value instead of wandering along the valley.
    ``prior_scale``: a field's own scale instead (a relative spread: 0.1 for a value
    identified to 10 %, such as the drive line's).
    """
    rng = np.random.default_rng(0) if rng is None else rng
    objective = ClosedLoopObjective(
        bit_side,
        data,
        wob=wob,
        parameters=parameters,
        fit_windows=fit_windows,
        statistics=statistics,
        start=start,
        prior_weight=prior_weight,
        prior_scale=prior_scale,
    )
    free, spans, fs = objective.free, objective.spans, data.fs
    all_spans, all_targets, chosen = objective.all_spans, objective.all_targets, objective.chosen
    lo, hi = objective.lo, objective.hi
    build, evaluate = objective.build, objective.cost

    sampler = qmc.LatinHypercube(d=len(free), seed=rng)
    U = qmc.scale(sampler.random(candidates), lo, hi)
    if start:
        # the start joins as the first candidate: every field not in it at the box's centre
        u0 = np.array([p.to_u(start[p.name]) if p.name in start else 0.5 * (a + b) for p, a, b in zip(free, lo, hi)])
        U[0] = np.clip(u0, lo + 1e-9 * (hi - lo), hi - 1e-9 * (hi - lo))
    costs = evaluate(U)
    sims = len(U) * len(spans)
    if progress:
        progress(f"closed loop: {candidates} candidate drives x {len(spans)} windows, best cost {costs.min():.4g}")

    def scalar(u: np.ndarray) -> float:
        nonlocal sims
        if np.any(u <= lo) or np.any(u >= hi):
            return 1e6
        sims += len(spans)
        return float(evaluate(u[None, :])[0])

    if generations > 0:
        # differential evolution from the hypercube; each generation is one batch of runs
        def batch(X: np.ndarray) -> np.ndarray:
            nonlocal sims
            sims += X.shape[1] * len(spans)
            return evaluate(np.atleast_2d(X.T))

        de = differential_evolution(
            batch,
            list(zip(lo, hi)),
            init=U,
            maxiter=generations,
            vectorized=True,
            updating="deferred",
            polish=False,
            seed=rng,
            tol=0.0,
        )
        U = np.vstack([U, de.x[None, :]])
        costs = np.append(costs, de.fun)
        if progress:
            progress(f"closed loop: differential evolution, {generations} generations, best cost {de.fun:.4g}")
    # the cost is rough (runs switch attractor): polish the few best candidates, keep the best
    best_u, best_cost = U[int(np.argmin(costs))], float(costs.min())
    for i in np.argsort(costs)[:refine]:
        res = minimize(scalar, U[i], method="Nelder-Mead", options={"maxfev": 60, "xatol": 1e-3, "fatol": 1e-4})
        if res.fun < best_cost:
            best_u, best_cost = res.x, float(res.fun)
    q = build(best_u)
    assert q is not None
    per_window = []
    runs = closed_loop_windows([q], data, all_spans, wob, objective.age_target is not None)[0]
    for j, ((t0, t1), target, r) in enumerate(zip(all_spans, all_targets, runs)):
        m = _window_measures_of(r, fs)
        c = _closed_loop_cost(m, target, statistics)
        ok = closed_loop_window_ok(target, m)
        per_window.append(
            {"t0": t0, "t1": t1, "measured": target, "predicted": m, "cost": c, "ok": ok, "fitted": j in chosen}
        )
    age = objective.age_cost([r for j, r in enumerate(runs) if j in chosen]) if objective.age_target else None
    whole = {k: lowpass(v, fs, STICK_FILTER_HZ) for k, v in whole_record_run(q, data, wob).items()}
    predicted = _window_measures_of(whole, fs)
    top = lowpass(data.record.top_speed, fs, STICK_FILTER_HZ)
    measured = _window_measures_of({"bit_speed": data.bit_speed, "bit_torque": data.bit_torque, "top_speed": top}, fs)
    measured["top_speed_mean"] = float(np.mean(data.record.top_speed))
    values = {p.name: p.from_u(float(x)) for p, x in zip(free, best_u)}
    return ClosedLoopFit(q, values, measured, predicted, best_cost, sims, wob, per_window, age, objective, best_u)
