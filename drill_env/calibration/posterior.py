"""The replay parameters' posterior, sampled with ``emcee`` about the least-squares optimum."""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from drill_env.calibration.laws import FreeParameter
from drill_env.calibration.replay_fit import ReplayFit

__all__ = ["Posterior", "sample_posterior"]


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
