"""Posteriors sampled with ``emcee``: the replay fit's and the free-running fit's, each about its optimum."""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from drill_env.calibration.closed_loop import ClosedLoopFit
from drill_env.calibration.free_run import STATISTICS_PER_WINDOW
from drill_env.calibration.laws import FreeParameter
from drill_env.calibration.replay_fit import ReplayFit

__all__ = ["FREE_RUN_SAMPLE_SKIP", "Posterior", "free_run_sample_rows", "sample_free_run_posterior", "sample_posterior"]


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


def _run_emcee(
    log_prob: Any, p0: np.ndarray, steps: int, burn: int, thin: int, rng: np.random.Generator, desc: str, progress: bool
) -> tuple[np.ndarray, float, list[float] | None]:
    """Run the ensemble from ``p0``: the thinned chain after ``burn``, the acceptance, the autocorrelation times."""
    import emcee

    walkers, ndim = p0.shape
    sampler = emcee.EnsembleSampler(walkers, ndim, log_prob, vectorize=True)
    # emcee draws its moves from its own RandomState: seed it from our generator
    sampler.random_state = np.random.RandomState(int(rng.integers(2**31))).get_state()
    # disable=None: tqdm draws the bar on a terminal only, not carriage-return frames into a log
    sampler.run_mcmc(p0, steps, progress=progress, progress_kwargs={"desc": desc, "disable": None})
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
    return chain, float(np.mean(sampler.acceptance_fraction)), tau


def _posterior(
    law: str,
    free: tuple[FreeParameter, ...],
    chain: np.ndarray,
    acceptance: float,
    tau: list[float] | None,
    steps: int,
    walkers: int,
    burn: int,
) -> Posterior:
    draws = np.array([[p.from_u(x) for p, x in zip(free, row)] for row in chain])
    return Posterior(
        law=law,
        names=[p.name for p in free],
        draws=draws,
        u_draws=chain,
        acceptance=acceptance,
        autocorr_steps=tau,
        steps=steps,
        walkers=walkers,
        burn_fraction=burn / steps,
    )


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
    chain, acceptance, tau = _run_emcee(log_prob, p0, steps, burn, thin, rng, f"posterior ({fit.law})", progress)
    return _posterior(fit.law, free, chain, acceptance, tau, steps, walkers, burn)


FREE_RUN_SAMPLE_SKIP = ("name", "wob", "time_step")
"""Model fields a free-running draw never carries: the name, the nominal WOB (the env sets its
own) and the step (one for every draw: :func:`free_run_sample_rows`)."""


def sample_free_run_posterior(
    fit: ClosedLoopFit,
    *,
    walkers: int = 24,
    steps: int = 300,
    burn: int = 100,
    thin: int = 2,
    start_spread: float = 0.02,
    rng: np.random.Generator | None = None,
    progress: bool = True,
) -> Posterior:
    """Posterior of a free-running fit's parameters, sampled with ``emcee`` about its optimum.

    The fit's own robust cost read as a likelihood: each window's statistics, standardised
    by the closed-loop tolerances (``c`` the sum of their squares), are a multivariate
    Student t of one degree of freedom, ``-log p = (1 + d) / 2 log(1 + c)`` with ``d``
    :data:`~drill_env.calibration.free_run.STATISTICS_PER_WINDOW`, independent across
    the fitted windows; the fit's weak prior about its start, and a uniform one over the
    bounds. So ``log p = -(1 + d) / 2 * windows * J`` with ``J`` the fitted cost, whose
    minimum the fit found: the posterior's mode is the fit, and its spread is what the
    windows allow within their tolerances. A heavy-tailed likelihood because a window no
    parameters meet (a stall, a knife-edge stick) must not pull the whole posterior to it.
    Walkers start within ``start_spread`` of the box's width about the optimum.
    """
    if fit.objective is None or fit.u is None:
        raise ValueError("fit: a free-running fit from fit_closed_loop (it carries its objective)")
    rng = np.random.default_rng(0) if rng is None else rng
    obj = fit.objective
    free = obj.free
    lo, hi = obj.lo, obj.hi
    kappa = 0.5 * (1.0 + STATISTICS_PER_WINDOW)
    n_windows = len(obj.spans)

    def log_prob(U: np.ndarray) -> np.ndarray:
        out = np.full(len(U), -np.inf)
        inside = np.all((U > lo) & (U < hi), axis=1)
        if inside.any():
            c = obj.window_costs(U[inside])
            lp = -kappa * (np.sum(np.log1p(c), axis=1) + n_windows * obj.prior(U[inside]))
            out[inside] = np.where(np.isnan(lp), -np.inf, lp)
        return out

    width = hi - lo
    p0 = fit.u + rng.standard_normal((walkers, len(free))) * start_spread * width
    p0 = np.clip(p0, lo + 1e-6 * width, hi - 1e-6 * width)
    chain, acceptance, tau = _run_emcee(log_prob, p0, steps, burn, thin, rng, "free-run posterior", progress)
    return _posterior("free run", free, chain, acceptance, tau, steps, walkers, burn)


def free_run_sample_rows(fit: ClosedLoopFit, posterior: Posterior) -> tuple[list[dict[str, float]], float]:
    """The draws as model fields (the env's posterior rows: every field some draw moves), and their step.

    Each draw is built as the fit builds its models (the drive line, the top assembly), so
    a row carries the motor's constants and the top's inertias, not the fit's coordinates.
    The step is one for every draw (an env runs all its draws at one), at most the fit's:
    :func:`~drill_env.calibration.rig_model.shared_time_step`; a model file that carries the
    draws takes it.
    """
    if fit.objective is None:
        raise ValueError("fit: a free-running fit from fit_closed_loop (it carries its objective)")
    from drill_env.calibration.rig_model import shared_time_step

    models = [fit.objective.build(u) for u in posterior.u_draws]
    if any(q is None for q in models):
        raise ValueError("a posterior draw builds no valid model")
    base = fit.params.to_dict()
    dicts = [q.to_dict() for q in models]  # type: ignore[union-attr]
    moved = [
        k
        for k, v in base.items()
        if k not in FREE_RUN_SAMPLE_SKIP and isinstance(v, float) and any(d[k] != v for d in dicts)
    ]
    step = shared_time_step(models, fit.params.time_step)  # type: ignore[arg-type]
    return [{k: float(d[k]) for k in moved} for d in dicts], step
