"""The calibrated rig's fixed structure: its template, its top assembly and the time step it needs.

* the **top assembly** (motor rotor and gearbox, couplings, encoder gear) is the chain's
  table, pipe disk and collar, joined by connections a thousand times stiffer than the shaft
  (rigid), or with a compliant motor-table coupling;
* the **flexible shaft** is the collar-to-bit connection ``k_b, c_b``;
* the **BHA and the bit**, rigidly joined, are the bit disk ``J_b``; the torque on bit the
  rig measures is what the shaft applies to them (:func:`~drill_env.dynamics.kernels.reaction_torque`);
* the **bit-rock law** ``R_b W mu_b(w)`` scales with the WOB; only ``R_b mu`` enters, so
  ``R_b`` stays at its assumed value and the coefficients absorb it.
"""

from __future__ import annotations

import math

import numpy as np

from drill_env.calibration.laws import FreeParameter
from drill_env.calibration.replay import bit_side_rate
from drill_env.params import ModelParams, preset

__all__ = [
    "COUPLING_RATIOS",
    "RIGID_TOP_RATIO",
    "TIME_STEPS",
    "TOP_COUPLING_NAMES",
    "TOP_COUPLING_PARAMETERS",
    "TOP_STIFFNESS_RATIO",
    "rig_template",
    "shared_time_step",
    "stable_time_step",
    "with_top_assembly",
]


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


BIT_STEP_RESOLVES = 0.25
"""``h |lambda|`` of the bit side :func:`stable_time_step` keeps one model within."""

BIT_STEP_MEASURED = 0.37
"""``h |lambda|`` of the bit side at which a closed-loop run was measured to give the stick
fraction and period of a tenth of the step to four digits (the calibrated rig at 1 ms)."""

TOP_STEP_STABLE = 1.5
"""``h |lambda|`` of the stiff top assembly's modes RK4 stays stable within (its limit is about 2.8)."""


def _step_rates(params: ModelParams) -> tuple[float, float]:
    """The bit side's rate and the slipping chain's fastest (1/s), as the step rules read them."""
    rate_all = _fastest_rate(params)
    rate_bit = bit_side_rate(params)
    if params.n_disks in (2, 3):
        # a rigid top assembly (or one with a compliant coupling, the collar's joint rigid):
        # every mode left is the shaft's, the bit's and the coupling's, and their own fastest
        # rate replaces the bound (which adds damping rate and frequency). At h |lambda| = 0.37
        # (1 ms on the calibrated rig) a closed-loop run gives the stick fraction and period of
        # a tenth of the step to four digits.
        rate_bit = min(rate_bit, 0.5 * rate_all)
    return rate_bit, rate_all


def _longest_step(rates: list[tuple[float, float]], bit_bound: float, longest: float = TIME_STEPS[0]) -> float:
    for h in TIME_STEPS:
        if h <= longest and all(h * rb <= bit_bound and h * ra <= TOP_STEP_STABLE for rb, ra in rates):
            return h
    return TIME_STEPS[-1]


def stable_time_step(params: ModelParams) -> float:
    """The longest step of :data:`TIME_STEPS` that resolves the bit and keeps the top assembly stable.

    Two rates of the slipping chain: the bit side's (shaft, BHA and bit, the stick-slip
    itself) needs ``h |lambda| <= 0.25`` (:data:`BIT_STEP_RESOLVES`), because a stick-slip
    cycle is sensitive: at ``h |lambda| = 1`` a closed-loop run still sticks and slips where
    at a tenth of the step it settles (seen on the calibrated rig). The top assembly's stiff,
    well damped modes only need RK4 to be stable, ``h |lambda| <= 1.5``
    (:data:`TOP_STEP_STABLE`).
    """
    return _longest_step([_step_rates(params)], BIT_STEP_RESOLVES)


def shared_time_step(models: list[ModelParams], longest: float) -> float:
    """One step for many models (an env's posterior draws), at most ``longest``.

    The longest of :data:`TIME_STEPS` at which every model's top assembly is stable and its
    bit side within :data:`BIT_STEP_MEASURED`, the bound measured accurate: one model's own
    step keeps a margin below it (:func:`stable_time_step`), and a few draws in a
    posterior's tail would otherwise slow every episode down.
    """
    return _longest_step([_step_rates(q) for q in models], BIT_STEP_MEASURED, longest)
