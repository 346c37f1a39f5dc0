"""The lab-rig environment: the paper's small-scale rig with shaft 1 or 2."""

from __future__ import annotations

from typing import Any

from drill_env.envs.drill_string import DrillStringEnv
from drill_env.starts import SHIPPED

__all__ = ["DrillRigEnv", "DrillRigCalibratedEnv", "rig_kwargs"]


def rig_kwargs(shaft: int, kwargs: dict[str, Any]) -> dict[str, Any]:
    """Constructor keywords for the rig with ``shaft`` (1 or 2)."""
    if shaft not in (1, 2):
        raise ValueError(f"shaft = {shaft!r} is out of range: allowed 1 or 2")
    out = dict(kwargs)
    out.setdefault("preset", f"rig-shaft{shaft}")
    name = f"rig-shaft{shaft}"
    out.setdefault("library", name if name in SHIPPED else None)
    return out


class DrillRigEnv(DrillStringEnv):
    """The paper's lab rig as an environment (same API as :class:`DrillStringEnv`).

    ## Description

    The small-scale rig of Liu et al. (2017): a 12 V DC gear motor, a flexible steel
    shaft (``shaft=1`` the softer, more damped one, ``shaft=2`` the stiffer), a BHA of
    steel cylinders and a tri-blade bit on rock; quadrature encoders top and bottom and
    a motor-current sensor. Actions, observations, rewards, episode end and arguments are
    as in :class:`DrillStringEnv`, with the rig's own ranges (see
    ``drill_env/envs/configs/drill_rig.yaml``).

    ## Starting State

    The rig has no multistable window and ships no attractor library, so episodes start
    as the paper's tests do: from rest with the bit stuck for ``S2`` and ``S3`` (the
    curriculum's draws), or on the constant rotation at the target WOB for ``S1``. The
    target WOB is one of the config's ``wob_levels`` (the three friction levels):
    curriculum level ``k`` draws among the first ``k + 1`` of them (from level 2 on, all
    three), or the ``wob`` reset option sets it. The nominal voltage of each episode is
    the one that holds the target speed (4 rad/s) at that WOB.

    ``model="rig-calibrated"`` (or a model file written by ``python -m drill_env
    calibrate``) runs the rig identified from a measured record; ``posterior=`` (a samples
    file, or ``"rig-calibrated"``) draws one posterior model per episode, and
    ``posterior_split="train"``/``"eval"`` keeps training and evaluation draws disjoint.

    ## Version History

    * v0: initial release.
    """

    family = "DrillRig"

    def __init__(self, shaft: int = 1, **kwargs: Any) -> None:
        super().__init__(**rig_kwargs(shaft, kwargs))


class DrillRigCalibratedEnv(DrillStringEnv):
    """The rig identified from a measured record, one posterior draw per episode.

    ## Description

    The lab rig as ``python -m drill_env calibrate`` identified it from the shipped
    stick-slip record (Real et al. 2018): model ``rig-calibrated``, with every episode
    run on one draw of its posterior (``posterior="rig-calibrated"``). Actions,
    observations, rewards and arguments are as in :class:`DrillStringEnv`, with the
    ranges of ``drill_env/envs/configs/drill_rig_calibrated.yaml``.

    The identified rig turns fast: its bit (about 1e-4 kg m^2) sits behind a soft shaft
    (about 1.6 N m/rad), a torsional mode near 20 Hz, and rotation at 4 rad/s is unstable
    at the record's WOBs. The env therefore runs at 100 Hz (``control_period=0.01``); at
    20 Hz not even a full-state controller on the exact model holds it.

    ## Starting State

    From rest with the bit stuck, at one of the ``wob_levels`` (530, 560 and 590 N,
    inside the record's range of 526-598 N): curriculum level ``k`` draws among the
    first ``k + 1`` of them. The nominal voltage holds 4 rad/s at the episode's WOB on
    the episode's posterior draw.

    ## Episode End

    Truncation after ``episode_seconds`` (20 s, 2000 steps); success is judged on the
    last ``success_tail_seconds`` (10 s).

    ## Arguments

    As :class:`DrillStringEnv`. ``posterior_split`` defaults to ``"eval"`` (the held-out
    draws); the shipped training configs set ``"train"``.

    ## Version History

    * v0: initial release.
    """

    family = "DrillRigCalibrated"
