"""The model being wrong: plant draws around the nominal model, and drift within an episode.

Two kinds of departure from the model a controller was designed or trained on:

* **mismatch**: the simulated string (the *plant*) is drawn around the nominal model
  once per episode, with relative uniform spreads (:data:`MISMATCH_SPREAD`), while the
  env's references (the target bit speed and the nominal drive) stay those of the
  nominal model: they are what the driller and the controller believe.
* **drift**: during the episode the rock changes (both bit friction coefficients are
  scaled by one factor, as a step or a ramp, from a random time) and the driller moves
  the WOB setpoint once to another point of the window.

The draws are plain functions of a ``numpy.random.Generator``; the envs apply them
through the reset options ``plant`` and ``drift`` (or, for training, the config's
``plant_spread``), and the evaluation tiers in :mod:`agents.tiers` draw them from their
own seeds.
"""

from __future__ import annotations

import math
from dataclasses import fields
from typing import Any

import numpy as np

from drill_env.params import ModelParams

__all__ = [
    "MISMATCH_SPREAD",
    "DRIFT_FRICTION_MAX",
    "DRIFT_KEYS",
    "resolve_spread",
    "draw_plant",
    "draw_drift",
    "check_drift",
    "friction_scale_at",
]

# relative half-widths of the uniform plant draws: stiffnesses and inertias +-10 %,
# dampings +-20 %, friction coefficients +-3 %, Stribeck decay +-10 %
MISMATCH_SPREAD: dict[str, float] = {
    **dict.fromkeys(("k_p", "k_r", "k_b"), 0.10),
    **dict.fromkeys(("J_t", "J_p", "J_r", "J_b"), 0.10),
    **dict.fromkeys(("c_rt", "c_p", "c_r", "c_b", "c_rb"), 0.20),
    **dict.fromkeys(("mu_cb", "mu_sb"), 0.03),
    "lambda_b": 0.10,
}
DRIFT_FRICTION_MAX = 0.05  # the rock's friction changes by up to +-5 %
DRIFT_KEYS = ("friction_time", "friction_ramp", "friction_scale", "wob_time", "wob")
_FLOAT_FIELDS = {f.name for f in fields(ModelParams) if f.type in ("float", float)}


def resolve_spread(spec: str | dict[str, float] | None) -> dict[str, float] | None:
    """``"mismatch"`` or a mapping ``{field: relative half-width}``, checked; None stays None."""
    if spec is None:
        return None
    if spec == "mismatch":
        return dict(MISMATCH_SPREAD)
    if not isinstance(spec, dict) or not spec:
        raise ValueError(f"plant_spread = {spec!r} must be 'mismatch' or a mapping of model fields to spreads")
    out = {}
    for name, value in spec.items():
        if name not in _FLOAT_FIELDS:
            raise ValueError(f"plant_spread.{name}: not a float model parameter")
        if not (isinstance(value, (int, float)) and math.isfinite(value) and 0 <= value < 1):
            raise ValueError(f"plant_spread.{name} = {value!r} is out of range: allowed [0, 1)")
        out[name] = float(value)
    return out


def draw_plant(base: ModelParams, spread: dict[str, float], rng: np.random.Generator) -> dict[str, float]:
    """Absolute plant values: each field ``base * (1 + U(-s, s))``, in the order of ``spread``."""
    return {name: getattr(base, name) * (1.0 + rng.uniform(-s, s)) for name, s in spread.items()}


def draw_drift(
    rng: np.random.Generator, window: tuple[float, float], episode_seconds: float, wob: float
) -> dict[str, float]:
    """A drift schedule for an episode that starts at target ``wob`` in the WOB ``window``.

    The friction change starts between 20 % and 60 % of the episode, as a step or (equally
    likely) a ramp of 10-20 % of the episode, to a factor ``f`` in ``1 +- 5 %`` (at least
    1 % away from 1). The setpoint moves once, between 20 % and 60 % of the episode, to a
    WOB at least a fifth of the band away from ``wob``, drawn across 5-95 % of the band
    where the window of the model and the window of the changed rock overlap. Bit friction
    enters the model only as ``W mu(w)``, so scaling ``mu`` by ``f`` moves the whole window
    to ``[lo / f, hi / f]`` exactly. The new setpoint is then multistable for the rock the
    episode ends on, and the model the references come from still has its rotation there.
    At least the last 40 % of the episode is left for the controller to settle.
    """
    friction_time = episode_seconds * rng.uniform(0.2, 0.6)
    friction_ramp = 0.0 if rng.uniform() < 0.5 else episode_seconds * rng.uniform(0.1, 0.2)
    friction_ramp = min(friction_ramp, 0.6 * episode_seconds - friction_time)
    size = rng.uniform(0.01, DRIFT_FRICTION_MAX)
    friction_scale = 1.0 + (size if rng.uniform() < 0.5 else -size)
    wob_time = episode_seconds * rng.uniform(0.2, 0.6)
    lo = max(window[0], window[0] / friction_scale)
    hi = min(window[1], window[1] / friction_scale)
    # rejection: another point of the band, well away from the first (else the farther end)
    for _ in range(100):
        new = lo + (hi - lo) * rng.uniform(0.05, 0.95)
        if abs(new - wob) >= 0.2 * (hi - lo):
            break
    else:
        ends = (lo + 0.05 * (hi - lo), lo + 0.95 * (hi - lo))
        new = max(ends, key=lambda w: abs(w - wob))
    return {
        "friction_time": float(friction_time),
        "friction_ramp": float(max(friction_ramp, 0.0)),
        "friction_scale": float(friction_scale),
        "wob_time": float(wob_time),
        "wob": float(new),
    }


def check_drift(spec: Any, wob_max: float) -> dict[str, float]:
    """The reset option ``drift`` checked: every key of :data:`DRIFT_KEYS`, in range."""
    if not isinstance(spec, dict) or set(spec) != set(DRIFT_KEYS):
        raise ValueError(f"drift must be a mapping with exactly the keys {', '.join(DRIFT_KEYS)}")
    out = {k: float(spec[k]) for k in DRIFT_KEYS}
    for k in ("friction_time", "friction_ramp", "wob_time"):
        if not (math.isfinite(out[k]) and out[k] >= 0):
            raise ValueError(f"drift.{k} = {out[k]} s must be finite and >= 0")
    if not (math.isfinite(out["friction_scale"]) and 0.5 <= out["friction_scale"] <= 1.5):
        raise ValueError(f"drift.friction_scale = {out['friction_scale']} is out of range: allowed [0.5, 1.5]")
    if not (math.isfinite(out["wob"]) and 0 < out["wob"] <= wob_max):
        raise ValueError(f"drift.wob = {out['wob']} N is out of range: allowed (0, {wob_max:g}] N")
    return out


def friction_scale_at(t: float, friction_time: float, friction_ramp: float, friction_scale: float) -> float:
    """The friction factor at time ``t``: 1 before the change, then a step or a linear ramp."""
    if t < friction_time:
        return 1.0
    if friction_ramp <= 0.0:
        return friction_scale
    return 1.0 + (friction_scale - 1.0) * min(1.0, (t - friction_time) / friction_ramp)
