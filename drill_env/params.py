"""Validated model parameters, presets and YAML I/O.

One frozen dataclass, :class:`ModelParams`, holds every number the simulator needs, in
SI units. Every field carries its unit, allowed range and a one-line description in its
metadata; construction validates all of them, so a bad value fails early with an error
naming the field and the allowed range.

Presets (:func:`preset`):

``field``
    The paper's four-disk drill-string (Liu et al. 2017, Fig. 3), constant table torque
    ``u = 3200 N m`` by default, with a DC top drive described for ``drive="dc_motor"``.
``rig-shaft1`` / ``rig-shaft2``
    The paper's lab rig with flexible shaft 1 or 2 and a 12 V gear motor. Values the paper
    does not give are assumptions, documented in :data:`RIG_ASSUMPTIONS`.
``rig-calibrated``
    A lab rig identified from a measured stick-slip record (Real et al. 2018) by
    ``python -m drill_env calibrate``: ``drill_env/data/rig-calibrated.yaml``, with its
    posterior draws beside it. Fitted on the 36 s record across its regimes (mean WOB
    526-598 N per 4 s window), with a torque on bit that grows slower than the WOB, and
    a drive fitted on free runs of every 4 s window at the record's measured WOB.
``rig-calibrated-0.4``
    drill_env 0.4's ``rig-calibrated``: the same bit side, with the drive fitted at the
    record's median WOB held constant, and its posterior draws as 0.4 shipped them; kept
    for results that depend on it.
``rig-calibrated-16s``
    The earlier fit on the record's last 16 s alone (WOB-proportional torque on bit), kept
    for results that depend on it.
``rig-calibrated-memory``
    The 36 s record's fit with friction with memory (contact ageing) on top of the WOB
    law: the law ``calibrate`` now selects by held-out prediction
    (``drill_env/data/rig-calibrated-memory.yaml``, with its posterior draws).
``rig-calibrated-free``
    The 36 s record's rig fitted **free-running** (``python -m drill_env free-run``): the
    structure its closed-loop block cross-validation selects, the drive on the record's
    drive line and the bit side, with a saturating memory, fitted on the windows'
    statistics of free runs fed the record's median WOB
    (``drill_env/data/rig-calibrated-free.yaml``, with the draws of its free-running
    posterior). ``DrillRigCalibrated-v0`` runs it.
"""

from __future__ import annotations

import dataclasses
import math
import os
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
import yaml

from drill_env.io import atomic_write_text, check_csv_has_rows

__all__ = [
    "ModelParams",
    "Chain",
    "PRESETS",
    "RIG_ASSUMPTIONS",
    "preset",
    "load_yaml",
    "save_yaml",
    "read_samples",
    "parse_overrides",
    "field_table",
    "rig_torsion_stiffness",
    "atomic_write_text",
]

INF = math.inf


def _num(
    default: float,
    unit: str,
    doc: str,
    lo: float = 0.0,
    hi: float = INF,
    lo_open: bool = True,
) -> Any:
    """A float field with its unit, range ``(lo, hi]`` or ``[lo, hi]`` and description."""
    return field(
        default=default,
        metadata={"unit": unit, "doc": doc, "lo": lo, "hi": hi, "lo_open": lo_open, "type": float},
    )


def _int(default: int, doc: str, lo: int, hi: int) -> Any:
    return field(
        default=default,
        metadata={"unit": "-", "doc": doc, "lo": lo, "hi": hi, "lo_open": False, "type": int},
    )


def _choice(default: str, doc: str, choices: tuple[str, ...]) -> Any:
    return field(default=default, metadata={"unit": "-", "doc": doc, "choices": choices, "type": str})


class Chain(NamedTuple):
    """The lumped chain as the simulator integrates it (:meth:`ModelParams.chain`), top to bit."""

    bodies: tuple[str, ...]
    """Name of each body: its disks joined by ``+`` (``"table+pipe1+collar"``)."""
    inertia: tuple[float, ...]
    """Inertia of each body (kg m^2)."""
    stiffness: tuple[float, ...]
    """Stiffness of each connection between neighbouring bodies (N m/rad)."""
    damping: tuple[float, ...]
    """Damping of each connection (N m s/rad)."""


@dataclass(frozen=True)
class ModelParams:
    """All parameters of the torsional drill-string model (SI units).

    The chain is rotary table ``t``, ``n_pipe`` drill-pipe disks, drill-collar ``r`` and
    bit ``b``. Each pipe segment (table to first pipe disk, and between pipe disks) has
    stiffness ``k_p`` and damping ``c_p``, as in the paper's general model; the last pipe
    disk joins the collar through ``k_r, c_r`` and the collar joins the bit through
    ``k_b, c_b``. With ``n_pipe = 1`` this is the paper's four-disk model.

    Build with keywords, from :func:`preset`, or from YAML with :func:`load_yaml`; derive
    variants with :meth:`replace`. Invalid values raise ``ValueError`` naming the field
    and its allowed range.
    """

    name: str = field(default="custom", metadata={"unit": "-", "doc": "label of this parameter set", "type": str})
    n_pipe: int = _int(1, "number of drill-pipe disks in the lumped chain", 1, 200)
    J_t: float = _num(910.0, "kg m^2", "rotary table (top drive) inertia")
    J_p: float = _num(2800.0, "kg m^2", "inertia of each drill-pipe disk")
    J_r: float = _num(750.0, "kg m^2", "drill-collar inertia")
    J_b: float = _num(450.0, "kg m^2", "drill-bit inertia")
    c_rt: float = _num(410.0, "N m s/rad", "viscous loss of the table to ground", lo_open=False)
    c_p: float = _num(150.0, "N m s/rad", "damping of each drill-pipe segment", lo_open=False)
    c_r: float = _num(190.0, "N m s/rad", "damping between last pipe disk and collar", lo_open=False)
    c_b: float = _num(180.0, "N m s/rad", "damping between collar and bit", lo_open=False)
    c_rb: float = _num(80.0, "N m s/rad", "viscous loss of the bit to ground", lo_open=False)
    k_p: float = _num(700.0, "N m/rad", "torsional stiffness of each drill-pipe segment")
    k_r: float = _num(1080.0, "N m/rad", "stiffness between last pipe disk and collar")
    k_b: float = _num(910.0, "N m/rad", "stiffness between collar and bit")
    rigid_joint_ratio: float = _num(
        0.0,
        "-",
        "connections at least this many times stiffer than the softest one are rigid: the disks they join "
        "turn as one body, so the integrator steps at the time scale of the springs that remain; 0 keeps "
        "every connection a spring",
        lo_open=False,
    )
    R_b: float = _num(0.15, "m", "bit radius")
    wob: float = _num(3.0e4, "N", "weight on bit W_b (nominal; simulations may override it)", lo_open=False)
    lambda_b: float = _num(0.85, "s/rad", "Stribeck decay rate gamma_b / v_f of bit friction", lo_open=False)
    stribeck_exponent: float = _num(
        1.0,
        "-",
        "Stribeck exponent delta: mu_b = mu_cb + (mu_sb - mu_cb) exp(-(lambda_b w)^delta); 1 is the paper's "
        "exponential law, 2 the Gaussian (Armstrong-Helouvry) law",
        lo=1.0,
        hi=4.0,
        lo_open=False,
    )
    wob_exponent: float = _num(
        1.0,
        "-",
        "exponent alpha of the WOB in the bit torque R_b mu_b(w) W_ref (W / W_ref)^alpha: 1 is the paper's "
        "torque, proportional to the WOB; below 1 the torque grows slower than the WOB",
        lo=0.1,
        hi=3.0,
        lo_open=False,
    )
    wob_reference: float = _num(
        0.0,
        "N",
        "reference WOB W_ref of that law, where mu_sb and mu_cb hold as they are; needed (> 0) when "
        "wob_exponent is not 1, unused otherwise",
        lo_open=False,
    )
    contact_ageing: float = _num(
        0.0,
        "-",
        "friction with memory: b in mu += b ln(1 + theta / ageing_time), where theta is the bit-rock contact's "
        "age, which grows by 1 s per s while the bit is stuck and is renewed over memory_slip of sliding "
        "(Dieterich's ageing law, theta' = 1 - theta |w| / memory_slip); 0 is a memoryless law",
        hi=2.0,
        lo_open=False,
    )
    ageing_time: float = _num(
        0.05,
        "s",
        "contact age theta_c at which the memory term reaches b ln 2 (saturating, delayed: b (1 - 1/e))",
        hi=1.0e4,
    )
    ageing_law: str = _choice(
        "logarithmic",
        "how the memory grows with the contact's age: 'logarithmic' (Dieterich's, b ln(1 + theta / theta_c), "
        "without bound), 'saturating' (b (1 - exp(-theta / theta_c)): the contact's strength levels off at "
        "mu_sb + b within a few theta_c), 'delayed' (b (1 - exp(-(theta / theta_c)^2)): hardly any gain in a "
        "contact younger than a fraction of theta_c, then levelling off at mu_sb + b) or 'power' "
        "(b (theta / (theta + theta_c))^p, p the ageing_exponent: a young contact's strength grows as the p-th "
        "power of its age, steeply for a short stick, and levels off at mu_sb + b once older than theta_c)",
        ("logarithmic", "saturating", "delayed", "power"),
    )
    ageing_exponent: float = _num(
        0.2,
        "-",
        "exponent p of the 'power' memory b (theta / (theta + theta_c))^p: how steeply a young contact's "
        "strength grows with its age (unused by the other ageing laws)",
        hi=5.0,
    )
    memory_slip: float = _num(
        0.05, "rad", "bit rotation D_c over which sliding renews the contact (the memory's slip distance)", hi=1.0e3
    )
    wob_torque_gain: float = _num(
        0.0,
        "N/(N m)",
        "a WOB that answers the bit: the bit bears W = max(W_set + gain x torque on bit, 0), where W_set is "
        "the WOB command (the operator's setpoint, the env's action) and the torque is the shaft's on the bit; "
        "0 is a WOB the drive holds as commanded",
        hi=1.0e4,
        lo_open=False,
    )
    mu_cb: float = _num(0.45, "-", "Coulomb (kinetic) friction coefficient of the bit", lo_open=False)
    mu_sb: float = _num(0.8, "-", "static friction coefficient of the bit", lo_open=False)
    bit_law: str = _choice(
        "paper",
        "bit-rock law: 'paper' (exact one-sided stick/slip, bit speed >= 0) or 'karnopp' "
        "(two-sided with sign and a velocity band)",
        ("paper", "karnopp"),
    )
    velocity_band: float = _num(1.0e-3, "rad/s", "Karnopp band D_v (used by bit_law='karnopp')", hi=1.0)
    drive: str = _choice(
        "torque",
        "drive model: 'torque' (constant table torque, the paper) or 'dc_motor' (armature circuit)",
        ("torque", "dc_motor"),
    )
    torque: float = _num(3200.0, "N m", "table torque u for drive='torque'", lo=-INF, lo_open=True)
    voltage: float = _num(0.0, "V", "nominal armature voltage for drive='dc_motor'", lo=-INF, lo_open=True)
    voltage_max: float = _num(1000.0, "V", "armature voltage saturation of the drive")
    armature_resistance: float = _num(1.0, "ohm", "armature resistance R")
    armature_inductance: float = _num(0.05, "H", "armature inductance L")
    current_limit: float = _num(
        0.0,
        "A",
        "the drive amplifier's current limit i_max for drive='dc_motor': its current loop lowers the armature "
        "voltage so that the current never exceeds i_max, which flattens the torque-speed line at N K_t i_max "
        "near stall; 0 is no limit",
        lo_open=False,
    )
    torque_constant: float = _num(5.0, "N m/A", "motor torque constant K_t (motor shaft)")
    emf_constant: float = _num(5.0, "V s/rad", "motor back-EMF constant K_e (motor shaft)")
    gear_ratio: float = _num(1.0, "-", "motor speed / table speed")
    encoder_cpr: int = _int(4096, "encoder counts per revolution (after quadrature decoding)", 1, 10**9)
    sample_period: float = _num(0.01, "s", "sensor sample period")
    current_noise_std: float = _num(0.0, "A", "standard deviation of current-sensor noise", lo_open=False)
    measurement_delay: float = _num(0.0, "s", "delay of all measurements", lo_open=False, hi=10.0)
    time_step: float = _num(0.01, "s", "integrator step (mode switches are located inside steps)", hi=10.0)

    def __post_init__(self) -> None:
        for f in fields(self):
            _validate_field(f, getattr(self, f.name))
        if self.wob_exponent != 1.0 and self.wob_reference <= 0.0:
            raise ValueError(
                f"wob_reference = {self.wob_reference:g} N: with wob_exponent = {self.wob_exponent:g} the WOB law "
                "needs a reference WOB, allowed range wob_reference > 0 N"
            )
        if self.mu_cb > self.mu_sb:
            raise ValueError(
                f"mu_cb = {self.mu_cb:g} must not exceed mu_sb = {self.mu_sb:g}: allowed range is "
                f"0 <= mu_cb <= mu_sb (kinetic friction cannot exceed static friction)"
            )
        if self.current_limit > 0.0 and self.drive != "dc_motor":
            raise ValueError(
                f"current_limit = {self.current_limit:g} A needs drive='dc_motor' (a torque drive has no current): "
                "allowed 0 with drive='torque'"
            )
        if self.drive == "dc_motor" and abs(self.voltage) > self.voltage_max:
            raise ValueError(
                f"voltage = {self.voltage:g} V is outside the drive's range "
                f"[-voltage_max, voltage_max] = [{-self.voltage_max:g}, {self.voltage_max:g}] V"
            )
        if 0.0 < self.rigid_joint_ratio < 2.0:
            raise ValueError(
                f"rigid_joint_ratio = {self.rigid_joint_ratio:g}: allowed 0 (no rigid connections) or at least 2 "
                "(a connection is rigid when it is that many times stiffer than the softest one)"
            )
        if self.measurement_delay > 0 and self.measurement_delay < self.sample_period * 0.999999:
            raise ValueError(
                f"measurement_delay = {self.measurement_delay} s must be 0 or at least one "
                f"sample_period ({self.sample_period} s)"
            )

    # -- derived quantities -------------------------------------------------------------
    @property
    def n_disks(self) -> int:
        """Number of bodies the simulator integrates.

        Table, ``n_pipe`` pipe disks, collar and bit, less one for every rigid connection
        (see :meth:`chain`).
        """
        return len(self.chain().inertia)

    def chain(self) -> Chain:
        """The lumped chain the simulator integrates, top to bit (see :meth:`_uncached_chain`).

        Cached on the instance: every field is frozen, and copies made with :meth:`replace`
        compute their own.
        """
        cached = self.__dict__.get("_chain")
        if cached is None:
            cached = self._uncached_chain()
            object.__setattr__(self, "_chain", cached)
        return cached

    def _uncached_chain(self) -> Chain:
        """The lumped chain the simulator integrates, top to bit.

        Disks joined by a rigid connection (``rigid_joint_ratio``) are one body: their
        inertias add and the connection, with its stiffness and damping, is gone. The top
        body holds the table (the drive and ``c_rt`` act on it), the last one holds the bit
        (the bit-rock friction and ``c_rb`` act on it).
        """
        names = ["table"] + [f"pipe{i}" for i in range(1, self.n_pipe + 1)] + ["collar", "bit"]
        inertia = [self.J_t] + [self.J_p] * self.n_pipe + [self.J_r, self.J_b]
        stiffness = [self.k_p] * self.n_pipe + [self.k_r, self.k_b]
        damping = [self.c_p] * self.n_pipe + [self.c_r, self.c_b]
        if self.rigid_joint_ratio == 0.0:
            return Chain(tuple(names), tuple(inertia), tuple(stiffness), tuple(damping))
        rigid = [k >= self.rigid_joint_ratio * min(stiffness) for k in stiffness]
        bodies, masses, ks, cs = [names[0]], [inertia[0]], [], []
        for i, is_rigid in enumerate(rigid):
            if is_rigid:
                bodies[-1] += "+" + names[i + 1]
                masses[-1] += inertia[i + 1]
            else:
                bodies.append(names[i + 1])
                masses.append(inertia[i + 1])
                ks.append(stiffness[i])
                cs.append(damping[i])
        return Chain(tuple(bodies), tuple(masses), tuple(ks), tuple(cs))

    @property
    def memory(self) -> bool:
        """True for friction with memory (``contact_ageing > 0``): the state's contact age acts."""
        return self.contact_ageing > 0.0

    @property
    def motor_damping(self) -> float:
        """Back-EMF damping ``c_m = K_t K_e N^2 / R`` seen at the table (N m s/rad)."""
        return self.torque_constant * self.emf_constant * self.gear_ratio**2 / self.armature_resistance

    @property
    def torque_limit(self) -> float:
        """The table torque the drive's current limit allows, ``N K_t i_max`` (N m); ``inf`` without a limit."""
        if self.current_limit > 0.0:
            return self.gear_ratio * self.torque_constant * self.current_limit
        return INF

    @property
    def drive_command(self) -> float:
        """Nominal drive command: the table torque (N m) or the armature voltage (V)."""
        return self.torque if self.drive == "torque" else self.voltage

    def replace(self, **changes: Any) -> ModelParams:
        """Return a copy with ``changes`` applied (validated again)."""
        unknown = set(changes) - {f.name for f in fields(self)}
        if unknown:
            raise ValueError(f"unknown parameter(s) {sorted(unknown)}; known: {sorted(_FIELD_NAMES)}")
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        """Plain dict of all fields (YAML/JSON friendly)."""
        return dataclasses.asdict(self)


_FIELD_NAMES = frozenset(f.name for f in fields(ModelParams))


def _range_text(meta: dict[str, Any]) -> str:
    if "choices" in meta:
        return "one of " + ", ".join(repr(c) for c in meta["choices"])
    lo, hi = meta["lo"], meta["hi"]
    left = "(" if meta["lo_open"] else "["
    lo_s = "-inf" if lo == -INF else f"{lo:g}"
    hi_s = "inf" if hi == INF else f"{hi:g}"
    right = ")" if hi == INF else "]"
    return f"{left}{lo_s}, {hi_s}{right} {meta['unit']}".rstrip(" -")


def _validate_field(f: dataclasses.Field, value: Any) -> None:
    meta = f.metadata
    kind = meta["type"]
    if kind is str:
        if not isinstance(value, str):
            raise ValueError(f"{f.name} must be a string, got {value!r}")
        if "choices" in meta and value not in meta["choices"]:
            raise ValueError(f"{f.name} = {value!r} is not allowed: {_range_text(meta)}")
        return
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"{f.name} must be a number in {_range_text(meta)}, got {value!r}")
    if kind is int and int(value) != value:
        raise ValueError(f"{f.name} must be an integer in {_range_text(meta)}, got {value!r}")
    if not math.isfinite(value):
        raise ValueError(f"{f.name} = {value} is not finite: allowed range {_range_text(meta)}")
    lo, hi = meta["lo"], meta["hi"]
    if value < lo or (meta["lo_open"] and value == lo) or value > hi:
        raise ValueError(f"{f.name} = {value:g} is out of range: allowed {_range_text(meta)}")


def field_table() -> list[tuple[str, str, str, str]]:
    """(name, unit, allowed range, description) for every parameter, for docs and ``--help``."""
    return [
        (f.name, f.metadata["unit"], _range_text(f.metadata) if f.name != "name" else "any", f.metadata["doc"])
        for f in fields(ModelParams)
    ]


# -- presets ----------------------------------------------------------------------------

FIELD_TOP_DRIVE = dict(
    armature_resistance=1.0,
    armature_inductance=0.05,
    torque_constant=0.5,
    emf_constant=0.5,
    gear_ratio=10.0,
    voltage_max=1000.0,
)
"""The field preset's DC top drive (used with ``drive="dc_motor"``).

A soft drive: back-EMF damping ``c_m = K_t K_e N^2 / R = 25 N m s/rad`` at the table. It
stands for a top drive under an inner current (torque) loop, which is how the paper's
constant-torque drive is realised; with ``c_m`` of a few hundred N m s/rad the
multistable window closes (MODEL.md, drive note). Its nominal voltage is chosen by
:func:`field_top_drive_voltage` so that the constant-rotation equilibrium at 30 kN is the
paper's one (table torque 3200 N m at the equilibrium speed).
"""


def rig_torsion_stiffness(kappa_per_degree: float) -> float:
    """Torsional stiffness in N m/rad from the paper's torsion constant (N m per degree).

    The paper's friction torques equal ``kappa * twist`` with the twist in degrees
    (1.28e-2 x 180 = 2.30 N m), so ``kappa`` is read as N m/degree: ``k = kappa * 180/pi``.
    """
    return kappa_per_degree * 180.0 / math.pi


RIG_ASSUMPTIONS: dict[str, str] = {
    "kappa unit": "the paper's torsion constant is read as N m per degree of twist (see rig_torsion_stiffness)",
    "shaft as two springs": "the flexible shaft is the pipe disk between two half-shafts: k_p = k_r = 2 k_shaft, "
    "c_p = c_r = 2 zeta, so table-to-collar stiffness and damping are the measured ones",
    "J_t": "5.0e-3 kg m^2: motor rotor and gearbox reflected to the output shaft, couplings",
    "J_p": "2.0e-4 kg m^2: shaft coils, couplings and the 1:1 encoder gear",
    "J_r": "8.0e-2 kg m^2: BHA steel cylinders (about 16 kg at 10 cm radius)",
    "J_b": "1.0e-3 kg m^2: tri-blade bit and holder",
    "k_b, c_b": "2000 N m/rad, 1 N m s/rad: BHA-to-bit coupling, effectively rigid and well damped",
    "c_rt, c_rb": "1e-3 N m s/rad: bearing losses at the top and viscous loss at the bit",
    "R_b": "12.5 mm tri-blade bit radius; WOB for a friction level is T_0 / (mu_sb R_b)",
    "friction": "mu_sb = 0.8, mu_cb = 0.336, lambda_b = 0.15 s/rad (gentle Stribeck decay of dry rock contact), "
    "chosen to reproduce the experimental trends (see drill_env.dynamics.rig)",
    "motor": "12 V gear motor, gear ratio 30, K_t = K_e = 0.0318 (motor shaft), R = 1 ohm, L = 1 mH: "
    "120 rpm at 12 V unloaded, 11.4 N m stall torque at the output",
    "encoders": "2048 counts/rev after quadrature decoding, sampled at 1 kHz; current sensor noise 20 mA",
}
"""Assumed rig values the paper does not give (all configurable)."""

_RIG_SHAFTS = {
    1: dict(kappa=1.28e-2, zeta=1.91e-2),
    2: dict(kappa=2.46e-2, zeta=1.32e-2),
}

RIG_FRICTION_LEVELS: dict[int, float] = {1: 2.305, 2: 5.885, 3: 9.225}
"""Break-away torque T_0 (N m) of the three friction levels (mean of the paper's two shafts)."""

RIG_TESTS: tuple[tuple[int, int, float], ...] = tuple(
    (shaft, level, speed)
    for shaft in (1, 2)
    for level in (1, 2, 3)
    for speed in ((2.7, 5.3) if level < 3 else (2.7, 4.6))
)
"""The paper's twelve rig tests: (shaft, friction level, motor speed in rad/s)."""


def _rig(shaft: int) -> ModelParams:
    s = _RIG_SHAFTS[shaft]
    k_shaft = rig_torsion_stiffness(s["kappa"])
    mu_sb, r_b = 0.8, 0.0125
    return ModelParams(
        name=f"rig-shaft{shaft}",
        n_pipe=1,
        J_t=5.0e-3,
        J_p=2.0e-4,
        J_r=8.0e-2,
        J_b=1.0e-3,
        c_rt=1.0e-3,
        c_p=2.0 * s["zeta"],
        c_r=2.0 * s["zeta"],
        c_b=1.0,
        c_rb=1.0e-3,
        k_p=2.0 * k_shaft,
        k_r=2.0 * k_shaft,
        k_b=2000.0,
        R_b=r_b,
        wob=RIG_FRICTION_LEVELS[1] / (mu_sb * r_b),
        lambda_b=0.15,
        mu_cb=0.336,
        mu_sb=mu_sb,
        drive="dc_motor",
        torque=0.0,
        voltage=6.0,
        voltage_max=12.0,
        armature_resistance=1.0,
        armature_inductance=1.0e-3,
        torque_constant=0.0318,
        emf_constant=0.0318,
        gear_ratio=30.0,
        encoder_cpr=2048,
        sample_period=1.0e-3,
        current_noise_std=0.02,
        time_step=1.0e-4,
    )


FIELD_TOP_DRIVE_VOLTAGE = 647.4955180258097
"""Armature voltage (V) at which the field string's DC drive delivers the paper's 3200 N m at 30 kN.

Solved by :func:`drill_env.dynamics.equilibria.field_top_drive_voltage` (the constant-rotation
balance); kept as a number so that the parameters need no physics, and a test solves it again.
"""


def _field() -> ModelParams:
    return ModelParams(name="field", **FIELD_TOP_DRIVE).replace(voltage=FIELD_TOP_DRIVE_VOLTAGE)


def _rig_calibrated(name: str = "rig-calibrated") -> ModelParams:
    # written by `python -m drill_env calibrate` on a shipped lab-rig record (see its header)
    return load_yaml(Path(__file__).resolve().parent / "data" / f"{name}.yaml")


PRESETS: dict[str, Any] = {
    "field": _field,
    "rig-shaft1": lambda: _rig(1),
    "rig-shaft2": lambda: _rig(2),
    "rig-calibrated": _rig_calibrated,
    "rig-calibrated-0.4": lambda: _rig_calibrated("rig-calibrated-0.4"),
    "rig-calibrated-16s": lambda: _rig_calibrated("rig-calibrated-16s"),
    "rig-calibrated-memory": lambda: _rig_calibrated("rig-calibrated-memory"),
    "rig-calibrated-free": lambda: _rig_calibrated("rig-calibrated-free"),
}


def preset(name: str) -> ModelParams:
    """The named preset: one of :data:`PRESETS` (``field``, ``rig-shaft1``, ``rig-calibrated``, ...)."""
    try:
        return PRESETS[name]()
    except KeyError:
        raise ValueError(f"preset = {name!r} is unknown: allowed {sorted(PRESETS)}") from None


def _coerce(name: str, text: Any) -> Any:
    f = next(f for f in fields(ModelParams) if f.name == name)
    kind = f.metadata["type"]
    if kind is str:
        return str(text)
    if isinstance(text, (int, float)) and not isinstance(text, bool):
        return kind(text) if kind is int and float(text).is_integer() else text
    try:
        value = float(text)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number in {_range_text(f.metadata)}, got {text!r}") from None
    return int(value) if kind is int and value.is_integer() else value


def parse_overrides(items: list[str] | None) -> dict[str, Any]:
    """Parse ``NAME=VALUE`` strings (``--set``) into typed field values."""
    from drill_env.cli_support import parse_assignments

    return parse_assignments(items, _FIELD_NAMES, _coerce, example="wob=600")


def load_yaml(path: str | os.PathLike[str]) -> ModelParams:
    """Load parameters from YAML: an optional ``preset:`` base plus field overrides.

    Unknown keys raise ``ValueError`` naming the key and the known ones.
    """
    try:
        data = yaml.safe_load(Path(path).read_text())
    except (OSError, UnicodeDecodeError) as exc:
        raise ValueError(f"{path}: cannot read ({exc})") from None
    except yaml.YAMLError as exc:
        where = getattr(exc, "problem_mark", None)
        line = f" at line {where.line + 1}" if where is not None else ""
        raise ValueError(f"{path}: not valid YAML{line}: expected a mapping of parameter names to values") from None
    if data is None:
        raise ValueError(f"{path}: the file is empty: expected a mapping of parameter names to values")
    if not isinstance(data, dict):
        raise ValueError(f"{path}: expected a mapping of parameter names to values")
    base = preset(str(data.pop("preset"))) if "preset" in data else ModelParams()
    unknown = set(data) - _FIELD_NAMES
    if unknown:
        raise ValueError(f"{path}: unknown key(s) {sorted(unknown)}; known: {', '.join(sorted(_FIELD_NAMES))}")
    return base.replace(**{k: _coerce(k, v) for k, v in data.items()})


def read_samples(path: str | os.PathLike[str]) -> list[dict[str, float]]:
    """Posterior draws: a CSV with one model field per column and one draw per row.

    ``calibrate --samples`` writes them (:func:`drill_env.calibration.calibrate.write_samples`);
    the envs read them for posterior randomisation. Every bad file gets one line naming it.
    """
    check_csv_has_rows(path, rows="draws (one per row, a model field per column)")
    try:
        arr = np.genfromtxt(path, delimiter=",", names=True, dtype=float)
    except ValueError:
        raise ValueError(f"{path}: missing or non-numeric values; every draw needs a number per column") from None
    names = arr.dtype.names or ()
    known = _FIELD_NAMES
    unknown = [n for n in names if n not in known]
    if unknown:
        raise ValueError(f"{path}: column(s) {unknown} are not model parameters")
    arr = np.atleast_1d(arr)
    try:
        bad = [n for n in names if not np.isfinite(np.asarray(arr[n], dtype=float)).all()]
        rows = [{n: float(row[n]) for n in names} for row in arr]
    except (TypeError, ValueError):
        bad = list(names)
    if bad:
        raise ValueError(f"{path}: column(s) {bad} hold missing or non-numeric values; every draw needs a number")
    return rows


def save_yaml(params: ModelParams, path: str | os.PathLike[str], header: str | None = None) -> None:
    """Write all fields of ``params`` to a YAML file, atomically; ``header`` lines go first as comments."""
    text = yaml.safe_dump(params.to_dict(), sort_keys=False)
    if header:
        text = "".join(f"# {line}\n" if line else "#\n" for line in header.splitlines()) + text
    atomic_write_text(path, text)


_MOVED_TO_DYNAMICS = ("constant_rotation_speed", "drive_command_for_rotation", "field_top_drive_voltage")


def __getattr__(name: str) -> Any:
    # the equilibrium solvers moved to drill_env.dynamics.equilibria a release ago; the
    # parameters sit below the physics, so the old names now say where to import from
    if name in _MOVED_TO_DYNAMICS:
        raise AttributeError(f"drill_env.params.{name} moved: import it from drill_env.dynamics.equilibria")
    raise AttributeError(f"module 'drill_env.params' has no attribute {name!r}")
