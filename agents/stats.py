"""Seed statistics with rliable: interquartile means and stratified-bootstrap intervals.

Scores are matrices ``(runs, tasks)``: one row per training seed, one column per task
(an evaluation tier, say), each entry the seed's figure on that task (its success rate
over the tier's episodes, or its stick-time fraction). The interval is rliable's
stratified bootstrap over runs within each task, so it says how much the figure would
move with other training seeds on the same evaluation episodes.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

__all__ = ["Estimate", "iqm_estimates"]


@dataclass(frozen=True)
class Estimate:
    """An aggregate over seeds: point value and interval, with the number of runs."""

    iqm: float
    lo: float
    hi: float
    runs: int

    def format(self, fmt: str = "{:.2f}") -> str:
        """``0.95 [0.90, 1.00]``, or the bare value for a single run (no interval)."""
        if self.runs < 2:
            return fmt.format(self.iqm)
        return f"{fmt.format(self.iqm)} [{fmt.format(self.lo)}, {fmt.format(self.hi)}]"


def iqm_estimates(
    scores: dict[str, np.ndarray], rng: np.random.Generator, reps: int = 5000, size: float = 0.95
) -> dict[str, Estimate]:
    """IQM and a ``size`` stratified-bootstrap percentile interval of each method's ``(runs, tasks)`` scores."""
    from rliable import library, metrics

    if not 0 < size < 1:
        raise ValueError(f"interval size = {size} is out of range: allowed (0, 1)")
    if reps < 100:
        raise ValueError(f"bootstrap reps = {reps} is too few: allowed >= 100")
    out: dict[str, Estimate] = {}
    for name, s in scores.items():
        s = np.asarray(s, dtype=np.float64)
        if s.ndim != 2 or s.size == 0 or not np.all(np.isfinite(s)):
            raise ValueError(f"scores[{name!r}] must be a finite (runs, tasks) matrix, got shape {s.shape}")
        point = float(metrics.aggregate_iqm(s))
        if s.shape[0] < 2:
            out[name] = Estimate(point, point, point, s.shape[0])
            continue
        # rliable's bootstrap takes a legacy RandomState; seed it from our generator
        state = np.random.RandomState(int(rng.integers(2**31 - 1)))
        with warnings.catch_warnings():
            # arch deprecates the keyword rliable passes the state through; the result is the same
            warnings.simplefilter("ignore", FutureWarning)
            _, ci = library.get_interval_estimates(
                {name: s},
                lambda x: np.array([metrics.aggregate_iqm(x)]),
                reps=reps,
                confidence_interval_size=size,
                random_state=state,
            )
        lo, hi = (float(v) for v in np.asarray(ci[name]).ravel()[:2])
        out[name] = Estimate(point, lo, hi, s.shape[0])
    return out
