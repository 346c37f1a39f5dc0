"""Calibration of the rig model from a measured record: replay fit, law selection, posterior, closed loop.

The calibrated rig is a :class:`~drill_env.params.ModelParams` like any preset:

* the **top assembly** (motor rotor and gearbox, couplings, encoder gear) is the chain's
  table, pipe disk and collar, joined by connections a thousand times stiffer than the shaft;
* the **flexible shaft** is the collar-to-bit connection ``k_b, c_b``;
* the **BHA and the bit**, rigidly joined, are the bit disk ``J_b``; the torque on bit the
  rig measures is what the shaft applies to them (:func:`~drill_env.dynamics.kernels.reaction_torque`);
* the **bit-rock law** ``R_b W mu_b(w)`` scales with the WOB; only ``R_b mu`` enters, so
  ``R_b`` stays at its assumed value and the coefficients absorb it.

Two fits, one after the other:

1. **Replay** (input-output identification): the collar follows the measured top speed,
   the law sees the measured WOB, and ``k_b, c_b, J_b`` with the law's coefficients are
   fitted to the measured bit speed and torque on bit (10 Hz low-passed), plus a soft
   stuck indicator so that the stick phases count as much as their share of the cycle.
   An equation-error regression gives the start, SciPy's ``least_squares`` the optimum,
   and ``emcee`` the posterior.
2. **Closed loop**: with the bit side fixed at the posterior median, a DC motor at constant
   voltage drives the whole chain from rest, and the table inertia, voltage and motor
   constant are fitted (Latin-hypercube batch of simulations, then Nelder-Mead) to the
   measured top-speed band, mean speed, stick fraction and period.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np
from scipy.optimize import curve_fit, differential_evolution, least_squares, minimize
from scipy.stats import qmc

from drill_env.calibration.cleaning import STICK_FILTER_HZ, clean_record, lowpass, onset_times
from drill_env.calibration.metrics import WINDOW_S, compare_windows, window_measures, window_spans
from drill_env.calibration.record import STUCK_SPEED, Record
from drill_env.calibration.replay import bit_side_rate, replay_batch
from drill_env.calibration.wob import wob_setpoint
from drill_env.params import ModelParams, preset

__all__ = [
    "LAWS",
    "FreeParameter",
    "REPLAY_PARAMETERS",
    "FitData",
    "ReplayFit",
    "Posterior",
    "ClosedLoopFit",
    "rig_template",
    "prepare",
    "fit_replay",
    "check_hold",
    "select_law",
    "sample_posterior",
    "fit_closed_loop",
    "closed_loop_run",
    "closed_loop_windows",
    "record_windows",
    "whole_record_run",
    "with_top_assembly",
    "predict_replay",
    "stable_time_step",
    "record_blocks",
    "heldout_cost",
    "law_template",
    "wob_spread",
]

INPUT_FILTER_HZ = 30.0
"""Low-pass (Hz) of the measured top speed and WOB before they drive the replay."""
FIT_DECIMATION = 5
"""Every n-th sample enters the cost (the signals are 10 Hz low-passed)."""
SETTLE_S = 0.5
"""Seconds after the start of a replay left out of the cost (the initial state is approximate)."""
STUCK_WEIGHT = 2.0
"""Weight of the soft stuck indicator in the cost, relative to the normalised signals."""
STUCK_SOFTNESS = 0.25
"""Width (rad/s) of the soft stuck indicator around the 0.5 rad/s threshold."""


@dataclass(frozen=True)
class FreeParameter:
    """A fitted parameter: its model field, bounds, and the transform it is sampled in."""

    name: str
    lo: float
    hi: float
    transform: str  # "log", "logit" (a fraction in (0, 1)) or "linear"
    unit: str
    doc: str

    def to_u(self, x: float) -> float:
        """Model value -> sampling coordinate."""
        if self.transform == "log":
            return math.log(x)
        if self.transform == "logit":
            return math.log(x / (1.0 - x))
        return float(x)

    def from_u(self, u: float) -> float:
        """Sampling coordinate -> model value."""
        if self.transform == "log":
            return math.exp(u)
        if self.transform == "logit":
            return 1.0 / (1.0 + math.exp(-u))
        return float(u)

    @property
    def u_bounds(self) -> tuple[float, float]:
        """Bounds in the sampling coordinate (the uniform prior's support)."""
        return self.to_u(self.lo), self.to_u(self.hi)


REPLAY_PARAMETERS: tuple[FreeParameter, ...] = (
    FreeParameter("k_b", 0.05, 50.0, "log", "N m/rad", "shaft stiffness"),
    FreeParameter("c_b", 1e-4, 2.0, "log", "N m s/rad", "shaft damping"),
    FreeParameter("J_b", 1e-5, 0.1, "log", "kg m^2", "BHA and bit inertia"),
    FreeParameter("mu_sb", 0.01, 2.0, "log", "-", "static friction coefficient (break-away)"),
    FreeParameter("mu_ratio", 0.001, 0.999, "logit", "-", "mu_cb / mu_sb: Coulomb over static friction"),
    FreeParameter("lambda_b", 1e-3, 5.0, "log", "s/rad", "Stribeck decay rate"),
    FreeParameter("stribeck_exponent", 1.0, 4.0, "linear", "-", "Stribeck exponent delta"),
    FreeParameter("wob_exponent", 0.2, 2.0, "linear", "-", "exponent alpha of the WOB in the bit torque"),
    FreeParameter("contact_ageing", 1e-4, 0.5, "log", "-", "friction gained per e-fold of contact age (memory b)"),
    FreeParameter("ageing_time", 1e-3, 10.0, "log", "s", "contact age theta_c of the memory term's onset"),
    FreeParameter("memory_slip", 1e-3, 10.0, "log", "rad", "slip distance D_c that renews the contact"),
)
"""Parameters the replay fits (the Stribeck exponent for the generalised law, the WOB's for a WOB law,
the memory's three for a law with memory)."""

MEMORY_PARAMETERS = ("contact_ageing", "ageing_time", "memory_slip")
"""The fields of friction with memory (:data:`REPLAY_PARAMETERS` that a memoryless law leaves out)."""

LAWS: dict[str, dict[str, Any]] = {
    "exponential": {
        "delta": 1.0,
        "wob": False,
        "memory": False,
        "doc": "exponential Stribeck law mu_c + (mu_s - mu_c) exp(-lambda w) (the paper's, Liu et al. 2017)",
    },
    "gaussian": {
        "delta": 2.0,
        "wob": False,
        "memory": False,
        "doc": "Gaussian Stribeck law mu_c + (mu_s - mu_c) exp(-(lambda w)^2) (Armstrong-Helouvry 1991)",
    },
    "generalised": {
        "delta": None,
        "wob": False,
        "memory": False,
        "doc": "generalised exponent mu_c + (mu_s - mu_c) exp(-(lambda w)^delta), delta fitted (Bo and Pavelescu 1982)",
    },
    "exponential-wob": {
        "delta": 1.0,
        "wob": True,
        "memory": False,
        "doc": "exponential Stribeck law on the load W_ref (W / W_ref)^alpha, alpha fitted: a torque on bit "
        "not proportional to the WOB",
    },
    "generalised-wob": {
        "delta": None,
        "wob": True,
        "memory": False,
        "doc": "generalised exponent and the WOB law together: mu_c + (mu_s - mu_c) exp(-(lambda w)^delta) on "
        "the load W_ref (W / W_ref)^alpha, delta and alpha fitted (a flat-topped Stribeck curve, as the rig's "
        "friction over the WOB reads at 0-6 rad/s)",
    },
    "exponential-ageing": {
        "delta": 1.0,
        "wob": False,
        "memory": True,
        "doc": "exponential Stribeck law with memory: + b ln(1 + theta / theta_c), the contact age theta growing "
        "while stuck and renewed over a slip D_c (Dieterich's ageing law)",
    },
    "exponential-wob-ageing": {
        "delta": 1.0,
        "wob": True,
        "memory": True,
        "doc": "the WOB law and friction with memory together",
    },
    "generalised-wob-ageing": {
        "delta": None,
        "wob": True,
        "memory": True,
        "doc": "the generalised exponent, the WOB law and friction with memory together",
    },
    "exponential-wob-saturating": {
        "delta": 1.0,
        "wob": True,
        "memory": True,
        "ageing": "saturating",
        "doc": "the WOB law and a memory that saturates: + b (1 - exp(-theta / theta_c)), the contact's strength "
        "levelling off at mu_s + b (a long stick holds more than a short one, and no more than that)",
    },
    "generalised-wob-saturating": {
        "delta": None,
        "wob": True,
        "memory": True,
        "ageing": "saturating",
        "doc": "the generalised exponent, the WOB law and a memory that saturates together",
    },
}
"""The bit-rock laws compared; each is the kernels' law with its Stribeck exponent fixed or fitted, the
torque on bit proportional to the WOB or a fitted power of it (``W_ref``: the record's median WOB), and
memoryless or with contact ageing (``contact_ageing``, ``ageing_time``, ``memory_slip``)."""

DEFAULT_LAWS = ("exponential", "gaussian", "generalised", "exponential-wob", "exponential-wob-ageing")
"""The laws ``calibrate`` compares unless asked for others (``--laws``): every memoryless law, and memory on
top of the WOB law."""


def rig_template() -> ModelParams:
    """The calibrated rig's fixed structure, before any fit (values the data cannot give).

    The rig preset's motor, encoders and bit radius; a 0.5 ms integrator step; a stiff top
    assembly (set from the fitted table inertia by :func:`with_top_assembly`).
    """
    return preset("rig-shaft1").replace(
        name="rig-calibrated",
        time_step=5.0e-4,
        c_rt=1.0e-4,
        c_rb=1.0e-4,
    )


def with_top_assembly(
    params: ModelParams,
    J_top: float,
    *,
    coupling_ratio: float | None = None,
    motor_share: float = 0.5,
    coupling_damping: float = 0.5,
) -> ModelParams:
    """Set the top assembly: ``J_top`` shared by table (half), pipe disk and collar (a quarter each).

    Their connections are :data:`TOP_STIFFNESS_RATIO` times stiffer than the shaft and damped
    at half the critical rate, and ``rigid_joint_ratio`` makes them rigid: the collar, where
    replay applies the measured top speed, is one body with the table, where the rig's top
    encoder reads it, and the simulator integrates two bodies at the shaft's time scale.
    Setting ``rigid_joint_ratio = 0`` keeps them as springs (the stiff chain, which agrees
    with the rigid one to within 0.01 in stick fraction and 1 % in period; a test checks
    it). The integrator step follows from the fastest rate (:func:`stable_time_step`).

    ``coupling_ratio``: a **compliant motor-table coupling** instead (a gearbox or belt that
    winds up). The chain's table disk is then the motor's side, ``motor_share`` of
    ``J_top``, where the drive acts; its connection to the pipe disk is the coupling,
    ``coupling_ratio`` times the shaft's stiffness, damped at ``coupling_damping`` of its
    critical rate; pipe disk and collar stay one rigid body, the rig's top (its encoder and
    the shaft's upper end), and the simulator integrates three bodies. Replay is blind to
    the coupling (it imposes the top's speed); only a free run sees it.
    """
    j_side = 0.25 * J_top
    k_top = TOP_STIFFNESS_RATIO * params.k_b
    c_top = 0.5 * 2.0 * math.sqrt(k_top * j_side)
    changes: dict[str, float] = {
        "J_t": 0.5 * J_top,
        "J_p": j_side,
        "J_r": j_side,
        "k_p": k_top,
        "k_r": k_top,
        "c_p": c_top,
        "c_r": c_top,
    }
    if coupling_ratio is not None:
        if not (COUPLING_RATIOS[0] <= coupling_ratio <= COUPLING_RATIOS[1]) or not 0.0 < motor_share < 1.0:
            raise ValueError(
                f"coupling_ratio = {coupling_ratio:g}, motor_share = {motor_share:g}: allowed "
                f"{COUPLING_RATIOS[0]:g} to {COUPLING_RATIOS[1]:g} times the shaft, and a share between 0 and 1"
            )
        j_motor, j_top_side = motor_share * J_top, 0.5 * (1.0 - motor_share) * J_top
        k_c = coupling_ratio * params.k_b
        j_eff = j_motor * 2.0 * j_top_side / J_top  # the coupling's own mode: the two sides against each other
        changes.update(
            J_t=j_motor,
            J_p=j_top_side,
            J_r=j_top_side,
            k_p=k_c,
            c_p=coupling_damping * 2.0 * math.sqrt(k_c * j_eff),
            c_r=0.5 * 2.0 * math.sqrt(k_top * j_top_side),
        )
    q = params.replace(**changes, rigid_joint_ratio=RIGID_TOP_RATIO)
    return q.replace(time_step=stable_time_step(q))


COUPLING_RATIOS = (0.3, 30.0)
"""Allowed stiffness of a compliant motor-table coupling over the shaft's: within it neither the
coupling nor the shaft counts as rigid (``RIGID_TOP_RATIO``), and the collar's joint always does."""

TOP_COUPLING_PARAMETERS: tuple[FreeParameter, ...] = (
    FreeParameter("coupling_ratio", COUPLING_RATIOS[0], COUPLING_RATIOS[1], "log", "-", "coupling stiffness / k_b"),
    FreeParameter("motor_share", 0.1, 0.9, "logit", "-", "share of the top inertia on the motor's side"),
    FreeParameter("coupling_damping", 0.02, 2.0, "log", "-", "coupling damping over its critical rate"),
)
"""The compliant coupling's fields (:func:`with_top_assembly`): a closed-loop fit given them
builds the top assembly with the coupling."""

TOP_COUPLING_NAMES = tuple(p.name for p in TOP_COUPLING_PARAMETERS)


TOP_STIFFNESS_RATIO = 1000.0
"""Stiffness of the top assembly's connections over the shaft's."""

RIGID_TOP_RATIO = 100.0
"""``rigid_joint_ratio`` of a calibrated rig: the top assembly's connections (1000 times the
shaft) are rigid, and so are they for every posterior draw whose shaft is up to 10 times stiffer."""


TIME_STEPS = (1.0e-3, 5.0e-4, 2.5e-4, 1.0e-4, 5.0e-5, 2.5e-5, 1.0e-5)
"""Integrator steps a calibrated model may use (each divides the 1 ms sample period)."""


def _fastest_rate(params: ModelParams) -> float:
    from drill_env.dynamics import kernels as K
    from drill_env.dynamics.model import StateIndex, pack

    dim = StateIndex(params.n_disks).dim
    jac = np.zeros((dim, dim))
    K.jacobian(np.zeros(dim), K.SLIP, pack(params), np.array([params.drive_command, params.wob]), jac)
    return float(np.max(np.abs(np.linalg.eigvals(jac))))


def stable_time_step(params: ModelParams) -> float:
    """The longest step of :data:`TIME_STEPS` that resolves the bit and keeps the top assembly stable.

    Two rates of the slipping chain: the bit side's (shaft, BHA and bit, the stick-slip
    itself) needs ``h |lambda| <= 0.25``, because a stick-slip cycle is sensitive: at
    ``h |lambda| = 1`` a closed-loop run still sticks and slips where at a tenth of the step
    it settles (seen on the calibrated rig). The top assembly's stiff, well damped modes
    only need RK4 to be stable, ``h |lambda| <= 1.5`` (its limit is about 2.8).
    """
    rate_all = _fastest_rate(params)
    rate_bit = bit_side_rate(params)
    if params.n_disks == 2:
        # a rigid top assembly: every mode left is the shaft's and the bit's, and their own
        # fastest rate replaces the bound (which adds damping rate and frequency). At
        # h |lambda| = 0.37 (1 ms on the calibrated rig) a closed-loop run gives the stick
        # fraction and period of a tenth of the step to four digits.
        rate_bit = min(rate_bit, 0.5 * rate_all)
    for h in TIME_STEPS:
        if h * rate_bit <= 0.25 and h * rate_all <= 1.5:
            return h
    return TIME_STEPS[-1]


def _free(law: str) -> tuple[FreeParameter, ...]:
    skip = set()
    if LAWS[law]["delta"] is not None:
        skip.add("stribeck_exponent")
    if not LAWS[law]["wob"]:
        skip.add("wob_exponent")
    if not LAWS[law]["memory"]:
        skip.update(MEMORY_PARAMETERS)
    return tuple(p for p in REPLAY_PARAMETERS if p.name not in skip)


def check_hold(law: str, hold: dict[str, float] | None) -> dict[str, float]:
    """``hold`` checked against ``law``'s free parameters: each name one of them, each value inside its prior.

    A held field keeps its value through the fit, the cross-validation's folds and the
    posterior (a value known from elsewhere, such as a measured inertia, or a field the
    replay cannot identify and trades for another: it then counts as no parameter).
    """
    free = {p.name: p for p in _free(law)}
    out: dict[str, float] = {}
    for name, value in (hold or {}).items():
        if name not in free:
            raise ValueError(f"hold: {name!r} is not a field the {law} law fits; one of {', '.join(free)}")
        p = free[name]
        value = float(value)
        if not (math.isfinite(value) and p.lo <= value <= p.hi):
            raise ValueError(f"hold: {name} = {value:g} is outside its allowed range {p.lo:g} to {p.hi:g} {p.unit}")
        out[name] = value
    if len(out) == len(free):
        raise ValueError(f"hold: every field of the {law} law is held; leave at least one to fit")
    return out


def law_template(template: ModelParams, law: str, wob: np.ndarray) -> ModelParams:
    """``template`` ready for ``law``: a WOB law's reference is the record's median WOB (to 1 N)."""
    ageing = LAWS[law].get("ageing", "logarithmic")
    if LAWS[law]["wob"]:
        return template.replace(wob_reference=float(np.round(np.median(wob))), ageing_law=ageing)
    return template.replace(wob_exponent=1.0, ageing_law=ageing)


def apply_values(template: ModelParams, law: str, values: dict[str, float]) -> ModelParams:
    """Model parameters from fitted values (names of :data:`REPLAY_PARAMETERS`).

    A WOB law needs ``template.wob_reference`` set (:func:`law_template`).
    """
    delta = LAWS[law]["delta"]
    changes = {k: v for k, v in values.items() if k != "mu_ratio"}
    changes["mu_cb"] = values["mu_ratio"] * values["mu_sb"]
    if delta is not None:
        changes["stribeck_exponent"] = delta
    if not LAWS[law]["wob"]:
        changes["wob_exponent"] = 1.0
    if not LAWS[law]["memory"]:
        changes["contact_ageing"] = 0.0
    changes["ageing_law"] = LAWS[law].get("ageing", "logarithmic")
    return template.replace(**changes)


@dataclass(frozen=True)
class FitData:
    """A cleaned record ready for fitting: driving inputs, 10 Hz targets, and the cost's samples."""

    record: Record
    raw: Record
    rejected: np.ndarray
    cleaning: dict[str, int]
    fs: float
    top_speed: np.ndarray  # input, low-passed at INPUT_FILTER_HZ
    wob: np.ndarray  # input, low-passed at INPUT_FILTER_HZ
    bit_speed: np.ndarray  # target, 10 Hz low-passed
    bit_torque: np.ndarray  # target, 10 Hz low-passed

    @property
    def dt(self) -> float:
        """Sample period (s)."""
        return 1.0 / self.fs

    @property
    def t(self) -> np.ndarray:
        """Sample times (s from the record's start)."""
        return self.record.t

    def mask(self, t0: float = 0.0, t1: float = math.inf) -> np.ndarray:
        """Samples with ``t0 <= t < t1`` that no cleaning step replaced."""
        return (self.t >= t0 - 1e-9) & (self.t < t1 - 1e-9) & ~self.rejected


def prepare(record: Record) -> FitData:
    """Clean the record (glitches, bursts) and filter inputs and targets."""
    cleaned = clean_record(record)
    rec = cleaned.record
    fs = 1.0 / rec.dt
    return FitData(
        record=rec,
        raw=record,
        rejected=cleaned.rejected,
        cleaning=cleaned.summary(),
        fs=fs,
        top_speed=lowpass(rec.top_speed, fs, INPUT_FILTER_HZ),
        wob=lowpass(rec.wob, fs, INPUT_FILTER_HZ),
        bit_speed=lowpass(rec.bit_speed, fs, STICK_FILTER_HZ),
        bit_torque=lowpass(rec.bit_torque, fs, STICK_FILTER_HZ),
    )


def _soft_stuck(bit_speed: np.ndarray) -> np.ndarray:
    return 0.5 * (1.0 - np.tanh((bit_speed - STUCK_SPEED) / (2.0 * STUCK_SOFTNESS)))


class _Objective:
    """Residuals of the replay for many parameter sets at once (one parallel kernel call)."""

    def __init__(
        self, data: FitData, template: ModelParams, law: str, mask: np.ndarray, hold: dict[str, float] | None = None
    ) -> None:
        self.data = data
        self.template = template
        self.law = law
        self.hold = check_hold(law, hold)
        self.free = tuple(p for p in _free(law) if p.name not in self.hold)
        idx = np.flatnonzero(mask)
        if len(idx) < 10:
            raise ValueError("the fit window holds too few usable samples")
        # replay from the first fitted sample to the end of the record; cost from SETTLE_S on
        self.start = int(idx[0])
        idx = idx[idx >= self.start + int(SETTLE_S * data.fs)]
        self.cost_idx = idx[::FIT_DECIMATION] - self.start
        sl = slice(self.start, None)
        self.top, self.wob = data.top_speed[sl], data.wob[sl]
        self.first = (float(data.bit_speed[self.start]), float(data.bit_torque[self.start]))
        b, tq = data.bit_speed[sl], data.bit_torque[sl]
        self.target = np.concatenate([b[self.cost_idx], tq[self.cost_idx], _soft_stuck(b)[self.cost_idx]])
        self.scale = np.concatenate(
            [
                np.full(len(self.cost_idx), np.std(b[self.cost_idx])),
                np.full(len(self.cost_idx), np.std(tq[self.cost_idx])),
                np.full(len(self.cost_idx), 1.0 / STUCK_WEIGHT),
            ]
        )
        self.n = len(self.cost_idx)

    def values(self, u: np.ndarray) -> dict[str, float]:
        """Model values of the fitted coordinates ``u``, the held fields with them."""
        return {**self.hold, **{p.name: p.from_u(float(x)) for p, x in zip(self.free, u)}}

    def params(self, u: np.ndarray) -> ModelParams:
        return apply_values(self.template, self.law, self.values(u))

    def predictions(self, U: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Replayed 10 Hz bit speed and torque for each row of ``U`` (shape (B, n))."""
        plist = [self.params(u) for u in U]
        res = replay_batch(plist, self.top, self.wob, self.data.dt, self.first)
        fs = self.data.fs
        return lowpass(res.bit_speed, fs, STICK_FILTER_HZ), lowpass(res.bit_torque, fs, STICK_FILTER_HZ)

    def residuals(self, U: np.ndarray) -> np.ndarray:
        """Normalised residuals, shape (B, 3 n): bit speed, torque, soft stuck indicator."""
        b, tq = self.predictions(U)
        i = self.cost_idx
        pred = np.concatenate([b[:, i], tq[:, i], _soft_stuck(b[:, i])], axis=1)
        out = (pred - self.target) / self.scale
        return np.where(np.isfinite(out), out, 1e3)


def _equation_error_start(data: FitData, mask: np.ndarray, law: str, template: ModelParams) -> dict[str, float]:
    """Start values by regression on the measured signals (no simulation).

    While the bit slips, the torque on bit is the shaft's ``k_b x + c_b (w_top - w_bit)``
    with the twist ``x`` integrated from the two speeds (an offset and a drift absorb the
    encoders' mismatch), and it also equals ``J_b w_bit' + R_b W mu_b(w_bit)``.
    """
    dt = data.dt
    twist = np.cumsum(data.top_speed - data.bit_speed) * dt
    acc = np.gradient(data.bit_speed, dt)
    slip = mask & (data.bit_speed > 2.0 * STUCK_SPEED)
    a = np.column_stack([twist, data.top_speed - data.bit_speed, np.ones_like(twist), data.t])
    coef, *_ = np.linalg.lstsq(a[mask], data.bit_torque[mask], rcond=None)
    k_b = float(np.clip(coef[0], 0.1, 40.0))
    c_b = float(np.clip(coef[1], 2e-4, 1.5))
    delta0 = LAWS[law]["delta"]
    r_b = template.R_b

    def model(x: tuple[np.ndarray, ...], j: float, mus: float, ratio: float, lam: float, *delta: float) -> np.ndarray:
        acc_, w, wob = x
        d = delta[0] if delta else delta0
        mu = mus * ratio + (mus - mus * ratio) * np.exp(-(np.abs(lam * w) ** d))
        return j * acc_ + r_b * wob * mu

    mus0 = float(np.percentile(data.bit_torque[mask], 95) / (r_b * np.median(data.wob[mask])))
    p0 = [1e-3, mus0, 0.3, 0.1] + ([1.5] if delta0 is None else [])
    lo = [1e-5, 0.01, 0.001, 1e-3] + ([1.0] if delta0 is None else [])
    hi = [0.1, 2.0, 0.999, 5.0] + ([4.0] if delta0 is None else [])
    try:
        popt, _ = curve_fit(
            model,
            (acc[slip], data.bit_speed[slip], data.wob[slip]),
            data.bit_torque[slip],
            p0=p0,
            bounds=(lo, hi),
            maxfev=5000,
        )
    except (RuntimeError, ValueError):
        popt = np.asarray(p0)
    out = {
        "k_b": k_b,
        "c_b": c_b,
        "J_b": float(popt[0]),
        "mu_sb": float(popt[1]),
        "mu_ratio": float(popt[2]),
        "lambda_b": float(popt[3]),
    }
    if delta0 is None:
        out["stribeck_exponent"] = float(popt[4])
    if LAWS[law]["wob"]:
        out["wob_exponent"] = 1.0  # from the proportional law, which it holds at W_ref
    if LAWS[law]["memory"]:
        # a weak memory to start from: 1 % per e-fold of age, from a tenth of a second on,
        # renewed over a tenth of a radian (the fit moves them; the screen tries others)
        out.update(contact_ageing=0.01, ageing_time=0.1, memory_slip=0.1)
    return out


WOB_SPREAD_MIN = 0.02
"""Least 5-95 % spread of the WOB, relative to its median, from which a WOB law can be identified."""


def wob_spread(data: FitData, mask: np.ndarray | None = None) -> float:
    """5-95 % spread of the (30 Hz low-passed) WOB over its median: how much the record varies the WOB."""
    w = data.wob if mask is None else data.wob[mask]
    lo, hi = np.percentile(w, [5, 95])
    med = float(np.median(w))
    return float(hi - lo) / abs(med) if med != 0 else 0.0


STARTS: tuple[tuple[float, float], ...] = ((0.05, 1.0), (0.3, 2.0), (0.6, 0.5), (0.05, 3.0))
"""Extra least-squares starts: (mu_cb / mu_sb, factor on the regression's lambda_b)."""


@dataclass
class ReplayFit:
    """A least-squares replay fit of one law."""

    law: str
    values: dict[str, float]
    params: ModelParams
    cost: float  # mean squared normalised residual
    n: int  # residuals per channel
    n_eff: float  # effective independent samples per channel (residual correlation)
    k: int  # fitted parameters
    u: np.ndarray = field(repr=False)
    u_cov: np.ndarray = field(repr=False)
    residual_ms: np.ndarray = field(repr=False)  # mean square per channel
    tau: np.ndarray = field(repr=False)  # correlation length per channel (cost samples), at least a cycle
    objective: _Objective = field(repr=False)
    evaluations: int = 0

    @property
    def log_likelihood(self) -> float:
        """Gaussian log-likelihood at the optimum with the effective sample size."""
        return float(-0.5 * self.n_eff * np.sum(np.log(2.0 * math.pi * self.residual_ms) + 1.0))

    @property
    def aic(self) -> float:
        """Akaike information criterion (effective sample size)."""
        return 2.0 * self.k - 2.0 * self.log_likelihood

    @property
    def bic(self) -> float:
        """Bayesian information criterion (effective sample size)."""
        return self.k * math.log(3.0 * self.n_eff) - 2.0 * self.log_likelihood


def _correlation_time(r: np.ndarray) -> float:
    from emcee.autocorr import integrated_time

    try:
        return float(max(1.0, integrated_time(r, c=5, tol=0, quiet=True)[0]))
    except Exception:  # noqa: BLE001 - a flat residual has no correlation time
        return 1.0


def fit_replay(
    data: FitData,
    law: str = "generalised",
    *,
    mask: np.ndarray | None = None,
    template: ModelParams | None = None,
    start: dict[str, float] | None = None,
    screen: bool = True,
    max_nfev: int = 100,
    hold: dict[str, float] | None = None,
) -> ReplayFit:
    """Least-squares replay fit of ``law`` on the samples in ``mask`` (default: all usable).

    ``screen``: try a few starts briefly first (the law's shape has local optima); a fit
    warm-started from a neighbouring optimum (a cross-validation fold) can skip it.
    ``hold``: fields kept at the given values (:func:`check_hold`); they count as no parameter.
    """
    if law not in LAWS:
        raise ValueError(f"law = {law!r} is not known: one of {', '.join(LAWS)}")
    template = law_template(rig_template() if template is None else template, law, data.wob)
    mask = data.mask() if mask is None else mask
    obj = _Objective(data, template, law, mask, hold)
    free = obj.free
    if start is None:
        start = _equation_error_start(data, mask, law, template)
    lo = np.array([p.u_bounds[0] for p in free])
    hi = np.array([p.u_bounds[1] for p in free])
    span = hi - lo

    def to_u(values: dict[str, float]) -> np.ndarray:
        u = [p.to_u(float(np.clip(values[p.name], p.lo, p.hi))) for p in free]
        return np.clip(u, lo + 1e-3 * span, hi - 1e-3 * span)

    evaluations = 0

    def fun(u: np.ndarray) -> np.ndarray:
        nonlocal evaluations
        evaluations += 1
        return obj.residuals(u[None, :])[0]

    def jac(u: np.ndarray) -> np.ndarray:
        # forward differences, all perturbed sets in one parallel replay
        nonlocal evaluations
        h = 1e-4 * np.maximum(1.0, np.abs(u))
        U = np.vstack([u] + [u + np.eye(len(u))[i] * h[i] for i in range(len(u))])
        R = obj.residuals(U)
        evaluations += len(U)
        return ((R[1:] - R[0]) / h[:, None]).T

    # the law's shape has local optima: screen a few starts briefly, then polish the best
    starts = [to_u(start)]
    if screen:
        for ratio, lam_factor in STARTS:
            starts.append(to_u({**start, "mu_ratio": ratio, "lambda_b": start["lambda_b"] * lam_factor}))
    x_scale = np.maximum(0.1, 0.05 * span)
    if len(starts) > 1:
        screened = [least_squares(fun, u0, jac=jac, bounds=(lo, hi), x_scale=x_scale, max_nfev=8) for u0 in starts]
        u0 = min(screened, key=lambda s: s.cost).x
    else:
        u0 = starts[0]
    sol = least_squares(fun, u0, jac=jac, bounds=(lo, hi), x_scale=x_scale, max_nfev=max_nfev)
    r = sol.fun.reshape(3, -1)
    ms = np.mean(r**2, axis=1)
    # errors of a replay recur cycle after cycle (a shape the model misses, noise on the
    # driving input): count at most one independent observation per stick-slip cycle
    onsets = onset_times(data.bit_speed[mask] < STUCK_SPEED, data.fs)
    period = float(np.median(np.diff(onsets))) if len(onsets) >= 2 else 0.0
    per_cycle = period * data.fs / FIT_DECIMATION
    tau = np.array([max(_correlation_time(ch), per_cycle) for ch in r])
    n_eff = float(obj.n / np.max(tau))
    jt = sol.jac
    try:
        cov = np.linalg.pinv(jt.T @ jt) * float(np.mean(ms)) * float(np.max(tau))
    except np.linalg.LinAlgError:
        cov = np.diag((0.05 * span) ** 2)
    values = obj.values(sol.x)
    return ReplayFit(
        law=law,
        values=values,
        params=obj.params(sol.x),
        cost=float(np.mean(sol.fun**2)),
        n=obj.n,
        n_eff=n_eff,
        k=len(free),
        u=sol.x,
        u_cov=cov,
        residual_ms=ms,
        tau=tau,
        objective=obj,
        evaluations=evaluations,
    )


HELDOUT_TIE = 0.01
"""Relative margin of held-out cost within which the law with fewer parameters is selected."""


def select_law(
    fits: dict[str, ReplayFit], heldout: dict[str, list[float]] | None = None
) -> tuple[str, list[dict[str, Any]]]:
    """The law the data support and a comparison table of all fitted laws.

    With ``heldout`` (each law's held-out cost per cross-validation fold) the law with the
    lowest mean held-out cost: prediction on data the fit never saw is the evidence that
    counts for a model meant to run outside its fit window. A law with fewer parameters
    within :data:`HELDOUT_TIE` of it wins the tie (an extra parameter the data do not need
    predicts as well, not better). Without ``heldout``, the lowest BIC.
    """
    if heldout:
        mean = {k: float(np.mean(heldout[k])) for k in fits}
        best = min(fits, key=lambda k: mean[k])
        ties = [k for k in fits if fits[k].k < fits[best].k and mean[k] <= mean[best] * (1.0 + HELDOUT_TIE)]
        if ties:
            best = min(ties, key=lambda k: (fits[k].k, mean[k]))
    else:
        best = min(fits, key=lambda k: fits[k].bic)
    table = []
    for name, f in fits.items():
        table.append(
            {
                "law": name,
                "description": LAWS[name]["doc"],
                "parameters": f.k,
                "cost": f.cost,
                "log_likelihood": f.log_likelihood,
                "aic": f.aic,
                "bic": f.bic,
                "delta_bic": f.bic - fits[best].bic,
                "heldout_cost": float(np.mean(heldout[name])) if heldout else None,
                "heldout_cost_per_fold": [float(c) for c in heldout[name]] if heldout else None,
                "values": f.values,
                "selected": name == best,
            }
        )
    return best, table


@dataclass
class Posterior:
    """Posterior draws of the replay parameters (model values), with diagnostics."""

    law: str
    names: list[str]
    draws: np.ndarray  # (n_draws, n_params), model values
    u_draws: np.ndarray = field(repr=False)
    acceptance: float = 0.0
    autocorr_steps: list[float] | None = None
    steps: int = 0
    walkers: int = 0
    burn_fraction: float = 0.0

    def summary(self, free: tuple[FreeParameter, ...]) -> dict[str, Any]:
        """Medians, 90 % intervals, correlations (of the sampling coordinates) and poorly identified directions."""
        med = np.median(self.draws, axis=0)
        q05, q95 = np.percentile(self.draws, [5, 95], axis=0)
        corr = np.corrcoef(self.u_draws.T)
        cov = np.cov(self.u_draws.T)
        prior_sd = np.array([(p.u_bounds[1] - p.u_bounds[0]) / math.sqrt(12.0) for p in free])
        # directions in prior-scaled coordinates: a ratio near 1 means the data hardly narrowed it
        scaled = cov / np.outer(prior_sd, prior_sd)
        evals, evecs = np.linalg.eigh(scaled)
        directions = []
        for val, vec in zip(evals[::-1], evecs.T[::-1]):
            ratio = float(math.sqrt(max(val, 0.0)))
            if ratio < 0.25:
                continue
            order = np.argsort(-np.abs(vec))
            directions.append(
                {
                    "posterior_over_prior_sd": ratio,
                    "combination": {self.names[i]: float(vec[i]) for i in order if abs(vec[i]) > 0.2},
                }
            )
        at_bound = [
            p.name
            for p, a, b in zip(free, q05, q95)
            if a <= p.lo * (1.0 + 0.1) + 1e-12 or b >= p.hi * (1.0 - 0.1) - 1e-12
        ]
        return {
            "law": self.law,
            "n_draws": int(len(self.draws)),
            "at_bound": at_bound,
            "walkers": self.walkers,
            "steps": self.steps,
            "acceptance_fraction": self.acceptance,
            "autocorrelation_steps": self.autocorr_steps,
            "effective_draws": (
                float(self.walkers * self.steps / max(self.autocorr_steps) * (1.0 - self.burn_fraction))
                if self.autocorr_steps
                else None
            ),
            "parameters": {
                n: {"median": float(m), "q05": float(a), "q95": float(b), "unit": p.unit, "doc": p.doc}
                for n, m, a, b, p in zip(self.names, med, q05, q95, free)
            },
            "correlation": {"names": self.names, "matrix": np.round(corr, 4).tolist()},
            "poorly_identified": directions,
        }


def sample_posterior(
    fit: ReplayFit,
    *,
    walkers: int = 24,
    steps: int = 400,
    burn: int = 150,
    thin: int = 2,
    rng: np.random.Generator | None = None,
    progress: bool = True,
) -> Posterior:
    """Posterior of the replay parameters with ``emcee`` (affine-invariant ensemble sampler).

    Uniform priors over the bounds of :data:`REPLAY_PARAMETERS` in their sampling
    coordinates; a Gaussian likelihood per signal with its noise level set by the optimum's
    residuals, and the sample count divided by the residuals' correlation length, at least
    one stick-slip cycle: the 1 kHz samples are far from independent, and what a replay
    misses recurs cycle after cycle, so a cycle is the unit of independent evidence (as in a
    bootstrap over cycles). Walkers start around the least-squares optimum.
    """
    import emcee

    rng = np.random.default_rng(0) if rng is None else rng
    obj = fit.objective
    free = obj.free
    lo = np.array([p.u_bounds[0] for p in free])
    hi = np.array([p.u_bounds[1] for p in free])
    n_ch = obj.n
    weight = 1.0 / (np.repeat(fit.residual_ms, n_ch) * np.max(fit.tau))

    def log_prob(U: np.ndarray) -> np.ndarray:
        out = np.full(len(U), -np.inf)
        inside = np.all((U > lo) & (U < hi), axis=1)
        if inside.any():
            R = obj.residuals(U[inside])
            out[inside] = -0.5 * np.sum(R**2 * weight, axis=1)
        return out

    sd = np.sqrt(np.clip(np.diag(fit.u_cov), 1e-8, (0.05 * (hi - lo)) ** 2))
    p0 = fit.u + rng.standard_normal((walkers, len(free))) * sd
    p0 = np.clip(p0, lo + 1e-6, hi - 1e-6)
    sampler = emcee.EnsembleSampler(walkers, len(free), log_prob, vectorize=True)
    # emcee draws its moves from its own RandomState: seed it from our generator
    sampler.random_state = np.random.RandomState(int(rng.integers(2**31))).get_state()
    sampler.run_mcmc(p0, steps, progress=progress, progress_kwargs={"desc": f"posterior ({fit.law})"})
    chain = sampler.get_chain(discard=burn, thin=thin, flat=True)
    # emcee warns when the chain is shorter than 50 autocorrelation times; the times and the
    # effective number of draws go into the report instead
    log = logging.getLogger("emcee")
    level = log.level
    log.setLevel(logging.ERROR)
    try:
        tau = [float(x) for x in sampler.get_autocorr_time(discard=burn, quiet=True)]
    except Exception:  # noqa: BLE001 - too short a chain for an estimate
        tau = None
    finally:
        log.setLevel(level)
    names = [p.name for p in free]
    draws = np.array([[p.from_u(x) for p, x in zip(free, row)] for row in chain])
    return Posterior(
        law=fit.law,
        names=names,
        draws=draws,
        u_draws=chain,
        acceptance=float(np.mean(sampler.acceptance_fraction)),
        autocorr_steps=tau,
        steps=steps,
        walkers=walkers,
        burn_fraction=burn / steps,
    )


def predict_replay(params: ModelParams, data: FitData, t_start: float = 0.0) -> dict[str, np.ndarray]:
    """Replay ``params`` over the record from ``t_start``; raw-rate bit speed and torque (NaN before)."""
    k0 = int(round(t_start * data.fs))
    res = replay_batch(
        [params],
        data.top_speed[k0:],
        data.wob[k0:],
        data.dt,
        (float(data.bit_speed[k0]), float(data.bit_torque[k0])),
    )
    n = len(data.t)
    bit = np.full(n, np.nan)
    tq = np.full(n, np.nan)
    bit[k0:] = res.bit_speed[0]
    tq[k0:] = res.bit_torque[0]
    return {"bit_speed": bit, "bit_torque": tq}


def record_blocks(data: FitData, folds: int, window_s: float = WINDOW_S) -> list[tuple[float, float]]:
    """``folds`` contiguous blocks ``(t0, t1)`` of whole validation windows, the last up to the end.

    Each block is one fold's held-out part: the fit sees the rest of the record.
    """
    duration = len(data.t) * data.dt
    n_windows = int(math.floor(duration / window_s + 1e-9))
    if folds < 2 or folds > n_windows:
        raise ValueError(
            f"folds = {folds}: a {duration:.3g} s record holds {n_windows} window(s) of {window_s:g} s; "
            f"allowed range 2 <= folds <= {n_windows}"
        )
    parts = np.array_split(np.arange(n_windows), folds)
    blocks = [(float(p[0] * window_s), float((p[-1] + 1) * window_s)) for p in parts]
    blocks[-1] = (blocks[-1][0], duration)
    return blocks


def heldout_cost(params: ModelParams, data: FitData, held: np.ndarray) -> float:
    """The fit's own cost on samples it never saw: replay from the record's start, score ``held``.

    Mean squared residual of the 10 Hz bit speed and torque (each over its spread in the
    record's usable samples) and of the soft stuck indicator, on every
    :data:`FIT_DECIMATION`-th usable sample of ``held``: comparable across laws and folds.
    """
    pred = predict_replay(params, data)
    b = lowpass(pred["bit_speed"], data.fs, STICK_FILTER_HZ)
    tq = lowpass(pred["bit_torque"], data.fs, STICK_FILTER_HZ)
    usable = data.mask(SETTLE_S)
    idx = np.flatnonzero(held & usable)[::FIT_DECIMATION]
    if len(idx) < 10:
        raise ValueError("the held-out block holds too few usable samples")
    sb, st = float(np.std(data.bit_speed[usable])), float(np.std(data.bit_torque[usable]))
    r = np.concatenate(
        [
            (b[idx] - data.bit_speed[idx]) / sb,
            (tq[idx] - data.bit_torque[idx]) / st,
            STUCK_WEIGHT * (_soft_stuck(b[idx]) - _soft_stuck(data.bit_speed[idx])),
        ]
    )
    r = np.where(np.isfinite(r), r, 1e3)
    return float(np.mean(r**2))


# -- closed loop -------------------------------------------------------------------------

CLOSED_LOOP_SETTLE_S = 4.0
"""Seconds simulated from rest before the closed-loop run is compared with the record."""


def closed_loop_initial_state(params: ModelParams, top_speed: float, bit_speed: float, bit_torque: float) -> np.ndarray:
    """The chain in a record's first state.

    The top assembly turns at the top speed and the bit at its speed; every connection
    carries the measured torque, and the armature current delivers it.
    """
    from drill_env.dynamics.model import StateIndex

    n = params.n_disks
    index = StateIndex(n)
    z = np.zeros(index.dim)
    w = max(bit_speed, 0.0) if bit_speed > 0.05 else 0.0
    if params.memory and w > 0:
        z[index.contact_age] = params.memory_slip / w  # the age steady sliding holds
    for i in range(n - 1):
        z[2 * i] = top_speed
    z[2 * n - 2] = w
    load = bit_torque + params.c_rb * w
    stiffness = [params.k_p] * params.n_pipe + [params.k_r]
    for i, k in enumerate(stiffness, start=1):
        z[2 * i - 1] = -load / k
    z[2 * n - 3] = (params.c_b * (top_speed - w) - params.c_rb * w - bit_torque) / params.k_b
    z[2 * n - 1] = (load + params.c_rt * top_speed) / (params.gear_ratio * params.torque_constant)
    return z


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
    from drill_env.dynamics import kernels as K
    from drill_env.dynamics.model import StateIndex, batch_kernel, controls, pack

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
    modes = np.full(n_b, -1, dtype=np.int64)
    packed = np.stack([pack(q) for q in params_list])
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
    stats = np.zeros((n_b, 3))
    kernel = batch_kernel(n_b, q0.n_disks)
    settle = int(round(CLOSED_LOOP_SETTLE_S / h))
    kernel(states, modes, packed, ctrls, h, settle, stats)
    ib = 2 * q0.n_disks - 2
    # table speed, collar speed, shaft twist and bit speed before each sample's steps; the
    # top's speed is the collar's body, the shaft's upper end (the table's too where the top
    # assembly is rigid; the far side of a compliant motor-table coupling where it is not)
    cols = np.array([0, ib - 2, ib - 1, ib], dtype=np.int64)
    samples = np.empty((n_b, n, 4))
    sampled = K.advance_batch_sampled4 if q0.n_disks == 4 else K.advance_batch_sampled
    sampled(states, modes, packed, ctrls, h, per, stats, cols, samples, series)
    # the shaft's torque on the bit (kernels.reaction_torque), for all strings at once
    k_b = np.array([q.k_b for q in params_list])[:, None]
    c_b = np.array([q.c_b for q in params_list])[:, None]
    c_rb = np.array([q.c_rb for q in params_list])[:, None]
    top = samples[:, :, 1]
    bit = samples[:, :, 3]
    tq = -k_b * samples[:, :, 2] + c_b * (samples[:, :, 1] - samples[:, :, 3]) - c_rb * samples[:, :, 3]
    return {"top_speed": top, "bit_speed": bit, "bit_torque": tq}


CLOSED_LOOP_WOB = ("measured", "median", "setpoint")
"""What a free run sees as WOB: the record's measured WOB, sample by sample; a window's median held constant;
or the setpoint the record implies, its slow part (:func:`~drill_env.calibration.wob.wob_setpoint`), as an env
commands it. A model whose WOB answers the bit is fed the setpoint in every mode but the median's."""
CLOSED_LOOP_LEAD_S = 2.0
"""Seconds of the record a window's free run goes through before the window, so that it forgets its start."""
WINDOW_MARGIN_S = 0.5
"""Seconds simulated on each side of a closed-loop window, so that its filtered signals have no edge."""


def record_windows(data: FitData, window_s: float = WINDOW_S) -> list[tuple[float, float]]:
    """The validation's windows ``[k w, (k + 1) w)`` (s from the start), as :func:`compare_windows` cuts them."""
    return [(t0, t1) for t0, t1, _ in window_spans(data.t, data.fs, window_s)]


def check_closed_loop_wob(wob: str) -> None:
    """Refuse a WOB mode other than :data:`CLOSED_LOOP_WOB`."""
    if wob not in CLOSED_LOOP_WOB:
        raise ValueError(f"wob = {wob!r} is not allowed: one of {', '.join(map(repr, CLOSED_LOOP_WOB))}")


def closed_loop_windows(
    params_list: list[ModelParams],
    data: FitData,
    spans: list[tuple[float, float]],
    wob: str = "measured",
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
    ``bit_torque`` and ``top_speed`` of the window itself. All runs go in one batch.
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
                rows = [np.full(length, float(np.median(raw[i0:i1]))) for i0, i1 in cuts]
            blocks[gain] = np.stack(rows)
        return blocks[gain]

    series = np.vstack([wob_rows(q.wob_torque_gain) for q in params_list])
    runs = [q for q in params_list for _ in spans]
    start = (float(data.top_speed[0]), float(data.bit_speed[0]), float(data.bit_torque[0]))
    run = closed_loop_run(runs, length * data.dt, series, data.dt, start)
    lp = {k: lowpass(v, fs, STICK_FILTER_HZ) for k, v in run.items()}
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


def _closed_loop_measures(run: dict[str, np.ndarray], fs: float) -> list[dict[str, Any]]:
    out = []
    for b in range(run["top_speed"].shape[0]):
        lp = {k: lowpass(run[k][b], fs, STICK_FILTER_HZ) for k in ("top_speed", "bit_speed", "bit_torque")}
        out.append(_window_measures_of(lp, fs))
    return out


CLOSED_LOOP_STATISTICS = ("drive", "window")
"""What a closed-loop fit's cost compares per window: ``"drive"``, the top-speed band and mean,
stick fraction and period (the drive's fit on a fixed bit side); ``"window"``, those and the
torque-on-bit band ends, the bit speed's 99th percentile and the longest stick (the free
run's window statistics, for a fit of the bit side and the drive together)."""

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
    if statistics == "window":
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
    n = len(data.t)
    # a median's row is constant: the same run as that WOB held
    fed = whole_record_wob(params, data, wob)[None, :]
    start = (float(data.top_speed[0]), float(data.bit_speed[0]), float(data.bit_torque[0]))
    run = closed_loop_run([params], n * data.dt, fed, data.dt, start)
    return {k: v[0][:n] for k, v in run.items()}


def whole_record_wob(params: ModelParams, data: FitData, wob: str = "measured") -> np.ndarray:
    """The WOB command :func:`whole_record_run` feeds the model, per sample (N).

    The record's WOB (less the response to its torque when the model's WOB answers the
    bit), its slow part (``"setpoint"``), or its median held (``"median"``). The WOB the
    model's bit bears is this plus its own response, ``max(W + gain T, 0)``.
    """
    check_closed_loop_wob(wob)
    gain = params.wob_torque_gain
    if wob in ("measured", "setpoint"):
        return wob_setpoint(data.wob, data.bit_torque, gain, data.fs, slow_input=wob == "setpoint")
    return np.full(len(data.t), float(np.median(wob_setpoint(data.record.wob, data.bit_torque, gain, data.fs))))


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
    check_closed_loop_wob(wob)
    if statistics not in CLOSED_LOOP_STATISTICS:
        raise ValueError(f"statistics = {statistics!r} is not allowed: one of {', '.join(CLOSED_LOOP_STATISTICS)}")
    rng = np.random.default_rng(0) if rng is None else rng
    fs = data.fs
    all_spans = record_windows(data)
    chosen = list(range(len(all_spans))) if fit_windows is None else sorted(set(fit_windows))
    if not chosen or chosen[0] < 0 or chosen[-1] >= len(all_spans):
        raise ValueError(f"fit_windows = {fit_windows}: indices in 0..{len(all_spans) - 1}, at least one")
    all_targets = measured_windows(data, all_spans)
    spans = [all_spans[j] for j in chosen]
    targets = [all_targets[j] for j in chosen]
    free = parameters
    lo = np.array([p.u_bounds[0] for p in free])
    hi = np.array([p.u_bounds[1] for p in free])
    # the drive line passes through the fitted windows' mean torque and top speed (a held-out
    # block's own means would leak into its prediction)
    seen = np.zeros(len(data.t), dtype=bool)
    for t0, t1 in spans:
        seen |= (data.t >= t0 - 1e-9) & (data.t < t1 - 1e-9)
    mean_torque = float(np.mean(data.record.bit_torque[seen]))
    mean_top = float(np.mean(data.record.top_speed[seen]))
    median_wob = float(np.median(data.record.wob[seen]))
    wob_seen, torque_seen = data.record.wob[seen], data.bit_torque[seen]

    def build(u: np.ndarray) -> ModelParams | None:
        v = {p.name: p.from_u(float(x)) for p, x in zip(free, u)}
        cm = v["motor_damping"]
        u0 = mean_torque + (cm + bit_side.c_rt) * mean_top
        gear = bit_side.gear_ratio
        k_motor = CLOSED_LOOP_VOLTAGE * cm / (gear * u0)
        coupling = {k: v[k] for k in TOP_COUPLING_NAMES if k in v}
        others = {k: x for k, x in v.items() if k not in ("J_top", "motor_damping", *TOP_COUPLING_NAMES)}
        gain = others.get("wob_torque_gain", bit_side.wob_torque_gain)
        # the nominal WOB: the record's, or the setpoint it implies for a WOB that answers the bit
        nominal = median_wob if gain == 0.0 else float(np.median(wob_seen - gain * torque_seen))
        try:
            q = with_top_assembly(bit_side, v["J_top"], **coupling).replace(
                voltage=CLOSED_LOOP_VOLTAGE,
                torque_constant=k_motor,
                emf_constant=k_motor,
                armature_resistance=(gear * k_motor) ** 2 / cm,
                wob=max(nominal, 0.0),
                **others,
            )
            # the step from the final drive: with_top_assembly saw the template's
            q = q.replace(time_step=stable_time_step(q))
        except ValueError:
            return None
        return q

    def window_costs(runs: list[dict[str, np.ndarray]]) -> list[tuple[dict[str, Any], float]]:
        out = []
        for r, target in zip(runs, targets):
            m = _window_measures_of(r, fs)
            out.append((m, _closed_loop_cost(m, target, statistics)))
        return out

    def evaluate(U: np.ndarray) -> np.ndarray:
        built = [build(u) for u in U]
        ok = [i for i, q in enumerate(built) if q is not None]
        costs = np.full(len(U), 1e6)
        if ok:
            runs = closed_loop_windows([built[i] for i in ok], data, spans, wob)
            for i, row in zip(ok, runs):
                # log1p: a window no drive matches (an intermittent one) must not outweigh the rest
                costs[i] = float(np.mean([np.log1p(c) for _, c in window_costs(row)]))
        if prior_weight > 0 and anchored.any():
            costs = costs + prior_weight * np.sum(((U - u_start) / scales)[:, anchored] ** 2, axis=1)
        return costs

    anchored = np.array([bool(start) and p.name in start for p in free])
    u_start = np.array([p.to_u(start[p.name]) if start and p.name in start else 0.0 for p in free])
    scales = np.array([math.log1p((prior_scale or {}).get(p.name, 1.0)) for p in free])  # log(2) by default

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
    runs = closed_loop_windows([q], data, all_spans, wob)[0]
    for j, ((t0, t1), target, r) in enumerate(zip(all_spans, all_targets, runs)):
        m = _window_measures_of(r, fs)
        c = _closed_loop_cost(m, target, statistics)
        ok = closed_loop_window_ok(target, m)
        per_window.append(
            {"t0": t0, "t1": t1, "measured": target, "predicted": m, "cost": c, "ok": ok, "fitted": j in chosen}
        )
    whole = {k: lowpass(v, fs, STICK_FILTER_HZ) for k, v in whole_record_run(q, data, wob).items()}
    predicted = _window_measures_of(whole, fs)
    top = lowpass(data.record.top_speed, fs, STICK_FILTER_HZ)
    measured = _window_measures_of({"bit_speed": data.bit_speed, "bit_torque": data.bit_torque, "top_speed": top}, fs)
    measured["top_speed_mean"] = float(np.mean(data.record.top_speed))
    values = {p.name: p.from_u(float(x)) for p, x in zip(free, best_u)}
    return ClosedLoopFit(q, values, measured, predicted, best_cost, sims, wob, per_window)


def replay_windows(params: ModelParams, data: FitData, held_out: np.ndarray | None = None) -> list[dict[str, Any]]:
    """Per-window measures of the replay of ``params`` over the whole record."""
    pred = predict_replay(params, data)
    measured = {"bit_speed": data.record.bit_speed, "bit_torque": data.record.bit_torque}
    return compare_windows(data.t, measured, pred, data.fs, held_out=held_out)
