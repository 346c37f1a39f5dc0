"""Evaluation tiers: the benchmark's window, a mismatched model, and drift within episodes.

* ``window``: the fixed starts of :func:`agents.rollout.episode_starts`.
* ``mismatch``: the same starts, each on a plant drawn around the nominal model
  (:data:`drill_env.envs.tiers.MISMATCH_SPREAD`); the references stay the model's.
* ``drift``: the same starts on the nominal plant; during the episode the rock's friction
  steps or ramps by up to +-5 % and the WOB setpoint moves once across the window.

Each episode's draw comes from its own generator, ``SeedSequence([TIER_STREAM, tier,
seed])``: a stream of its own, disjoint from every training env (which seed their
generators from a single integer) and from the episode's start draws, so a tier's
episodes are the window's episodes with one change each.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from drill_env.envs.tiers import MISMATCH_SPREAD, draw_drift, draw_plant
from drill_env.errors import ParameterError

__all__ = ["TIERS", "TIER_STREAM", "tier_generator", "tier_options"]

TIERS = ("window", "mismatch", "drift")
TIER_STREAM = 0x7E5A  # first entropy word of every tier draw


def tier_generator(tier: str, seed: int) -> np.random.Generator:
    """The generator of the ``tier`` draw for the episode seeded ``seed``."""
    return np.random.default_rng(np.random.SeedSequence([TIER_STREAM, TIERS.index(tier), int(seed)]))


def tier_options(env: gym.Env, tier: str, starts: list[dict[str, Any]], seed: int) -> list[dict[str, Any]]:
    """Reset options of each episode of ``tier``: ``starts[k]`` (episode seed ``seed + k``) with the tier's draw."""
    if tier not in TIERS:
        raise ParameterError("tier", f"{{name}} {tier!r} is unknown: allowed {', '.join(TIERS)}")
    if tier == "window":
        return [dict(s) for s in starts]
    base = env.unwrapped
    if hasattr(base.batch, "tier_options"):  # an engine that draws its own tiers (the wave tier)
        return [base.batch.tier_options(tier, start, tier_generator(tier, seed + k)) for k, start in enumerate(starts)]
    model = base.cfg.model
    out = []
    for k, start in enumerate(starts):
        rng = tier_generator(tier, seed + k)
        if tier == "mismatch":
            out.append({**start, "plant": draw_plant(model, MISMATCH_SPREAD, rng)})
        else:
            out.append(
                {**start, "drift": draw_drift(rng, base.batch.drift_window(), base.cfg.episode_seconds, start["wob"])}
            )
    return out
