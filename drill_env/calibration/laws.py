"""The bit-rock friction laws a calibration compares, and the fields each one fits.

A law is a row of :data:`LAWS`: its Stribeck exponent (fixed or fitted), whether the torque
on bit follows a power of the WOB, and whether the friction has memory (and which ageing
law). Its free parameters are the rows of :data:`REPLAY_PARAMETERS` it keeps
(:func:`law_parameters`), each with a uniform prior over its bounds in a sampling
coordinate; :func:`apply_values` turns fitted values into a :class:`~drill_env.params.ModelParams`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from drill_env.params import ModelParams

__all__ = [
    "DEFAULT_LAWS",
    "FreeParameter",
    "LAWS",
    "MEMORY_PARAMETERS",
    "memory_parameters",
    "REPLAY_PARAMETERS",
    "apply_values",
    "check_hold",
    "law_parameters",
    "law_template",
]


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
    FreeParameter("ageing_exponent", 0.1, 2.0, "linear", "-", "exponent p of a power-law memory's growth"),
)
"""Parameters the replay fits (the Stribeck exponent for the generalised law, the WOB's for a WOB law,
the memory's three for a law with memory, and a power-law memory's exponent)."""

MEMORY_PARAMETERS = ("contact_ageing", "ageing_time", "memory_slip", "ageing_exponent")
"""The fields of friction with memory (:data:`REPLAY_PARAMETERS` that a memoryless law leaves out; the
exponent only a power-law memory has, :func:`memory_parameters`)."""


def memory_parameters(ageing_law: str) -> tuple[str, ...]:
    """The memory's fields a law with ``ageing_law`` fits: ``b``, ``theta_c``, ``D_c``, and ``p`` for ``'power'``."""
    return tuple(n for n in MEMORY_PARAMETERS if n != "ageing_exponent" or ageing_law == "power")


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
    "generalised-wob-power": {
        "delta": None,
        "wob": True,
        "memory": True,
        "ageing": "power",
        "doc": "the generalised exponent, the WOB law and a power-law memory: + b (theta / (theta + theta_c))^p, "
        "a young contact strengthening as the p-th power of its age and an old one holding up to mu_s + b",
    },
    "generalised-wob-delayed": {
        "delta": None,
        "wob": True,
        "memory": True,
        "ageing": "delayed",
        "doc": "the generalised exponent, the WOB law and a memory with an onset: + b (1 - exp(-(theta / "
        "theta_c)^2)), a contact that hardly strengthens in a short stick and holds up to mu_s + b in a long one",
    },
}
"""The bit-rock laws compared; each is the kernels' law with its Stribeck exponent fixed or fitted, the
torque on bit proportional to the WOB or a fitted power of it (``W_ref``: the record's median WOB), and
memoryless or with contact ageing (``contact_ageing``, ``ageing_time``, ``memory_slip``)."""

DEFAULT_LAWS = ("exponential", "gaussian", "generalised", "exponential-wob", "exponential-wob-ageing")
"""The laws ``calibrate`` compares unless asked for others (``--laws``): every memoryless law, and memory on
top of the WOB law."""


def law_parameters(law: str) -> tuple[FreeParameter, ...]:
    """The free parameters of ``law``: :data:`REPLAY_PARAMETERS` less those its row of :data:`LAWS` fixes."""
    skip = set()
    if LAWS[law]["delta"] is not None:
        skip.add("stribeck_exponent")
    if not LAWS[law]["wob"]:
        skip.add("wob_exponent")
    kept = memory_parameters(LAWS[law].get("ageing", "logarithmic")) if LAWS[law]["memory"] else ()
    skip.update(set(MEMORY_PARAMETERS) - set(kept))
    return tuple(p for p in REPLAY_PARAMETERS if p.name not in skip)


def check_hold(law: str, hold: dict[str, float] | None) -> dict[str, float]:
    """``hold`` checked against ``law``'s free parameters: each name one of them, each value inside its prior.

    A held field keeps its value through the fit, the cross-validation's folds and the
    posterior (a value known from elsewhere, such as a measured inertia, or a field the
    replay cannot identify and trades for another: it then counts as no parameter).
    """
    free = {p.name: p for p in law_parameters(law)}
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
