"""The replay fit: each law fitted to the measured bit speed and torque with the record's top speed imposed.

Input-output identification: the collar follows the measured top speed, the law sees the
measured WOB, and ``k_b, c_b, J_b`` with the law's coefficients are fitted to the measured
bit speed and torque on bit (10 Hz low-passed), plus a soft stuck indicator so that the
stick phases count as much as their share of the cycle. An equation-error regression gives
the start, SciPy's ``least_squares`` the optimum; :func:`select_law` compares the laws by
held-out cost (block cross-validation) or BIC.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.optimize import curve_fit, least_squares

from drill_env.calibration.fit_data import FitData
from drill_env.calibration.laws import LAWS, apply_values, check_hold, law_parameters, law_template
from drill_env.calibration.metrics import compare_windows
from drill_env.calibration.replay import replay_batch
from drill_env.calibration.rig_model import rig_template
from drill_env.calibration.signals import STICK_FILTER_HZ, STUCK_SPEED, lowpass, onset_times
from drill_env.params import ModelParams

__all__ = [
    "HELDOUT_TIE",
    "ReplayFit",
    "WOB_SPREAD_MIN",
    "fit_replay",
    "heldout_cost",
    "predict_replay",
    "replay_windows",
    "select_law",
    "wob_spread",
]

FIT_DECIMATION = 5
"""Every n-th sample enters the cost (the signals are 10 Hz low-passed)."""
SETTLE_S = 0.5
"""Seconds after the start of a replay left out of the cost (the initial state is approximate)."""
STUCK_WEIGHT = 2.0
"""Weight of the soft stuck indicator in the cost, relative to the normalised signals."""
STUCK_SOFTNESS = 0.25
"""Width (rad/s) of the soft stuck indicator around the 0.5 rad/s threshold."""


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
        self.free = tuple(p for p in law_parameters(law) if p.name not in self.hold)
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
        if LAWS[law].get("ageing") == "power":
            # a power-law memory's b is its cap: a few % of the load, reached past 0.3 s of
            # contact, growing as the age's square root while younger
            out.update(contact_ageing=0.05, ageing_time=0.3, ageing_exponent=0.5)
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


def replay_windows(params: ModelParams, data: FitData, held_out: np.ndarray | None = None) -> list[dict[str, Any]]:
    """Per-window measures of the replay of ``params`` over the whole record."""
    pred = predict_replay(params, data)
    measured = {"bit_speed": data.record.bit_speed, "bit_torque": data.record.bit_torque}
    return compare_windows(data.t, measured, pred, data.fs, held_out=held_out)
