"""A well and its drill string for the distributed (wave) tier: validated fields and YAML I/O.

A :class:`Well` holds what a drilling engineer writes down about a well, in SI units: the
survey (measured depth, inclination, azimuth at stations), the string's sections from the
top drive down (drill pipe, heavy-weight pipe, the BHA, each with its diameters, length,
shear modulus and density), the hole (casing shoe, side-friction factors in cased and
open hole), the mud, the top drive and the bit. No physics lives here: the torsional waves
are in :mod:`drill_env.dynamics.wave`, the side forces in :mod:`drill_env.dynamics.torque_drag`.

Like :class:`drill_env.params.ModelParams`, every number is checked on construction and a
bad one fails with an error naming its field and allowed range. The shipped wells are
files in ``drill_env/data/wells/`` (:func:`well`, :data:`WELLS`).

YAML layout (degrees and metres as a driller writes them; see ``drill_env/data/wells/``)::

    name: well-a
    survey:                       # [measured depth m, inclination deg, azimuth deg]
      - [0, 0, 0]
      - [2500, 60, 0]
    sections:                     # from the top drive down; the last one ends at the bit
      - {name: drill pipe, length: 2200, outer_diameter: 0.127, inner_diameter: 0.1086}
      - {name: BHA, length: 300, outer_diameter: 0.1714, inner_diameter: 0.0714}
    casing_shoe: 1500
    friction: {cased_static: 0.40, cased_kinetic: 0.22, open_static: 0.45, open_kinetic: 0.25}
    ...                           # the scalar fields of Well
"""

from __future__ import annotations

import dataclasses
import math
import os
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from drill_env.cli_support import parse_assignments
from drill_env.params import _num, _range_text, _validate_field

__all__ = [
    "PipeSection",
    "Well",
    "WELLS",
    "well",
    "load_well",
    "well_from_dict",
    "well_names",
    "parse_well_overrides",
    "STEEL_SHEAR_MODULUS",
    "STEEL_DENSITY",
    "GRAVITY",
]

STEEL_SHEAR_MODULUS = 79.3e9
"""Shear modulus of drill-pipe steel (Pa)."""
STEEL_DENSITY = 7850.0
"""Density of drill-pipe steel (kg/m^3)."""
GRAVITY = 9.81
"""Standard gravity (m/s^2), as torque-and-drag codes take it."""

WELL_DIR = Path(__file__).resolve().parent / "data" / "wells"


@dataclass(frozen=True)
class PipeSection:
    """One section of the string: a uniform pipe between two measured depths."""

    name: str = field(default="pipe", metadata={"unit": "-", "doc": "label of the section", "type": str})
    length: float = _num(100.0, "m", "length along measured depth")
    outer_diameter: float = _num(0.127, "m", "pipe body outer diameter", hi=1.0)
    inner_diameter: float = _num(0.1086, "m", "pipe body inner diameter", lo_open=False, hi=1.0)
    contact_diameter: float = _num(
        0.0,
        "m",
        "diameter at which the wall's side force acts (tool joints; 0: the outer diameter)",
        lo_open=False,
        hi=1.0,
    )
    shear_modulus: float = _num(STEEL_SHEAR_MODULUS, "Pa", "shear modulus G of the pipe's material")
    density: float = _num(STEEL_DENSITY, "kg/m^3", "density of the pipe's material (tool joints smeared in)")

    def __post_init__(self) -> None:
        for f in fields(self):
            _validate_field(f, getattr(self, f.name))
        if self.inner_diameter >= self.outer_diameter:
            raise ValueError(
                f"sections[{self.name}].inner_diameter = {self.inner_diameter:g} m must be below its "
                f"outer_diameter = {self.outer_diameter:g} m"
            )

    @property
    def polar_moment(self) -> float:
        """Polar second moment of area ``pi (d_o^4 - d_i^4) / 32`` (m^4)."""
        return math.pi * (self.outer_diameter**4 - self.inner_diameter**4) / 32.0

    @property
    def area(self) -> float:
        """Steel cross-section (m^2)."""
        return math.pi * (self.outer_diameter**2 - self.inner_diameter**2) / 4.0

    @property
    def wave_speed(self) -> float:
        """Torsional wave speed ``c = sqrt(G / rho)`` (m/s)."""
        return math.sqrt(self.shear_modulus / self.density)

    @property
    def impedance(self) -> float:
        """Characteristic impedance ``zeta = J sqrt(G rho)`` (N m s/rad): torque per unit speed of a travelling wave."""
        return self.polar_moment * math.sqrt(self.shear_modulus * self.density)

    @property
    def contact_radius(self) -> float:
        """Radius at which the side friction acts (m)."""
        return 0.5 * (self.contact_diameter or self.outer_diameter)

    @property
    def travel_time(self) -> float:
        """Time a torsional wave takes through the section (s)."""
        return self.length / self.wave_speed


def _survey_array(raw: Any) -> tuple[tuple[float, float, float], ...]:
    try:
        rows = tuple(tuple(float(v) for v in row) for row in raw)
    except (TypeError, ValueError):
        raise ValueError("survey must be a list of [measured depth m, inclination deg, azimuth deg] rows") from None
    if len(rows) < 2 or any(len(r) != 3 for r in rows):
        raise ValueError("survey must hold at least two [measured depth m, inclination deg, azimuth deg] rows")
    return rows


@dataclass(frozen=True)
class Well:
    """A well, its drill string, its mud, its top drive and its bit (SI units; the survey in degrees)."""

    name: str = field(default="custom", metadata={"unit": "-", "doc": "label of the well", "type": str})
    source: str = field(default="", metadata={"unit": "-", "doc": "where the numbers come from", "type": str})
    survey: tuple[tuple[float, float, float], ...] = ((0.0, 0.0, 0.0), (1000.0, 0.0, 0.0))
    sections: tuple[PipeSection, ...] = (PipeSection(length=1000.0),)
    casing_shoe: float = _num(0.0, "m", "measured depth of the casing shoe (cased hole above)", lo_open=False)
    cased_static: float = _num(0.40, "-", "static side-friction factor in cased hole", lo_open=False, hi=2.0)
    cased_kinetic: float = _num(0.22, "-", "kinetic side-friction factor in cased hole", lo_open=False, hi=2.0)
    open_static: float = _num(0.45, "-", "static side-friction factor in open hole", lo_open=False, hi=2.0)
    open_kinetic: float = _num(0.25, "-", "kinetic side-friction factor in open hole", lo_open=False, hi=2.0)
    side_weakening: str = field(
        default="step",
        metadata={
            "unit": "-",
            "doc": "how side friction falls from static to kinetic with a cell's speed: 'step' (static below "
            "weakening_speed, Aarsnes & Shor's threshold) or 'exponential' "
            "(kinetic + (static - kinetic) e^(-|w|/weakening_speed))",
            "choices": ("step", "exponential"),
            "type": str,
        },
    )
    weakening_speed: float = _num(1.0, "rad/s", "speed scale of side friction's fall from static to kinetic", hi=100.0)
    mud_density: float = _num(1200.0, "kg/m^3", "mud density (buoys the string)", lo_open=False, hi=3000.0)
    mud_damping: float = _num(
        0.0, "1/s", "mud's viscous drag k_t: a torque k_t rho J w per metre of pipe", lo_open=False, hi=100.0
    )
    top_drive_inertia: float = _num(2000.0, "kg m^2", "top drive inertia, gearbox and motor referred to the string")
    top_drive_damping: float = _num(0.0, "N m s/rad", "top drive's own viscous loss", lo_open=False)
    top_drive_torque_max: float = _num(60e3, "N m", "top drive's torque limit")
    bit_inertia: float = _num(0.0, "kg m^2", "lumped inertia at the bit, beyond the BHA's own (0: none)", lo_open=False)
    bit_radius: float = _num(0.108, "m", "bit radius R_b")
    rpm: float = _num(60.0, "rpm", "top drive speed setpoint", hi=400.0)
    wob: float = _num(0.0, "N", "weight on bit (0: the bit off bottom)", lo_open=False)
    bit_mu_static: float = _num(
        0.06, "-", "bit-rock static friction coefficient mu_sb (torque = R_b W mu)", lo_open=False
    )
    bit_mu_kinetic: float = _num(0.04, "-", "bit-rock sliding coefficient at high speed mu_cb", lo_open=False)
    bit_stribeck: float = _num(
        0.9, "s/rad", "bit law's Stribeck rate lambda_b (mu = mu_cb + (mu_sb - mu_cb) e^(-lambda_b w))", lo_open=False
    )
    cell_size: float = _num(10.0, "m", "target cell length of the wave solver", hi=200.0)

    def __post_init__(self) -> None:
        for f in fields(self):
            if f.name in ("survey", "sections"):
                continue
            _validate_field(f, getattr(self, f.name))
        object.__setattr__(self, "survey", _survey_array(self.survey))
        sections = tuple(self.sections)
        if not sections or not all(isinstance(s, PipeSection) for s in sections):
            raise ValueError("sections must be a non-empty list of pipe sections")
        object.__setattr__(self, "sections", sections)
        md = [r[0] for r in self.survey]
        if md[0] != 0.0:
            raise ValueError(f"survey[0] measured depth = {md[0]:g} m must be 0 (the survey starts at the surface)")
        for i, (a, b) in enumerate(zip(self.survey, self.survey[1:]), start=1):
            if not b[0] > a[0]:
                raise ValueError(
                    f"survey[{i}] measured depth = {b[0]:g} m must exceed survey[{i - 1}]'s {a[0]:g} m "
                    "(depths increase)"
                )
        for i, (_, inc, azi) in enumerate(self.survey):
            if not (0.0 <= inc <= 180.0):
                raise ValueError(f"survey[{i}] inclination = {inc:g} deg is out of range: allowed [0, 180] deg")
            if not math.isfinite(azi):
                raise ValueError(f"survey[{i}] azimuth = {azi} deg must be finite")
        depth = self.depth
        for s in sections:
            if s.length > depth * (1 + 1e-12):
                raise ValueError(
                    f"sections[{s.name}].length = {s.length:g} m is longer than the well "
                    f"(bit at {depth:g} m measured depth)"
                )
        total = sum(s.length for s in sections)
        if abs(total - depth) > 1e-6 * depth:
            kind = "leave a gap" if total < depth else "overlap"
            raise ValueError(
                f"sections: their lengths sum to {total:g} m but the survey ends at {depth:g} m: they {kind} of "
                f"{abs(total - depth):g} m (the sections run from the surface to the bit)"
            )
        if self.casing_shoe > depth:
            raise ValueError(
                f"casing_shoe = {self.casing_shoe:g} m is below the bit at {depth:g} m: allowed [0, {depth:g}] m"
            )
        for where in ("cased", "open"):
            st, ki = getattr(self, f"{where}_static"), getattr(self, f"{where}_kinetic")
            if ki > st:
                raise ValueError(f"{where}_kinetic = {ki:g} must not exceed {where}_static = {st:g}")
        if self.bit_mu_kinetic > self.bit_mu_static:
            raise ValueError(
                f"bit_mu_kinetic = {self.bit_mu_kinetic:g} must not exceed bit_mu_static = {self.bit_mu_static:g}"
            )

    @property
    def depth(self) -> float:
        """Measured depth of the bit (m): the survey's last station."""
        return self.survey[-1][0]

    @property
    def on_bottom(self) -> bool:
        """Whether the bit drills (``wob > 0``); off bottom the bit carries no torque."""
        return self.wob > 0.0

    @property
    def speed_setpoint(self) -> float:
        """The top drive's speed setpoint (rad/s)."""
        return self.rpm * 2.0 * math.pi / 60.0

    def section_bounds(self) -> np.ndarray:
        """Measured depth of each section's top, then the bit's (m), ``len(sections) + 1`` values."""
        return np.concatenate([[0.0], np.cumsum([s.length for s in self.sections])])

    def replace(self, **changes: Any) -> Well:
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        """The well as plain data, in the YAML file's layout."""
        out: dict[str, Any] = {}
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name == "survey":
                out["survey"] = [list(r) for r in value]
            elif f.name == "sections":
                out["sections"] = [dataclasses.asdict(s) for s in value]
            else:
                out[f.name] = value
        return out


_SCALAR_FIELDS = {f.name: f for f in fields(Well) if f.name not in ("survey", "sections")}
_SECTION_FIELDS = {f.name for f in fields(PipeSection)}


def _scalar(name: str, value: Any) -> Any:
    meta = _SCALAR_FIELDS[name].metadata
    if meta["type"] is str:
        return str(value)
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        try:
            return float(value)
        except (TypeError, ValueError):
            raise ValueError(f"{name} must be a number in {_range_text(meta)}, got {value!r}") from None
    return float(value)


def well_from_dict(data: dict[str, Any], where: str = "well") -> Well:
    """A :class:`Well` from plain data in the YAML file's layout; ``where`` prefixes each error."""
    if not isinstance(data, dict):
        raise ValueError(f"{where}: expected a mapping of well fields")
    data = dict(data)
    friction = data.pop("friction", None) or {}
    if not isinstance(friction, dict):
        raise ValueError(
            f"{where}: friction must map cased_static, cased_kinetic, open_static, open_kinetic to factors"
        )
    data.update(friction)
    raw_sections = data.pop("sections", None)
    if not isinstance(raw_sections, list) or not raw_sections:
        raise ValueError(f"{where}: sections must be a non-empty list of pipe sections (name, length, diameters)")
    try:
        sections = []
        for i, s in enumerate(raw_sections):
            if not isinstance(s, dict):
                raise ValueError(f"sections[{i}] must be a mapping of section fields")
            unknown = set(s) - _SECTION_FIELDS
            if unknown:
                raise ValueError(
                    f"sections[{i}]: unknown key(s) {sorted(unknown)}; known: {', '.join(sorted(_SECTION_FIELDS))}"
                )
            sections.append(PipeSection(**{k: (str(v) if k == "name" else float(v)) for k, v in s.items()}))
        survey = data.pop("survey", None)
        unknown = set(data) - set(_SCALAR_FIELDS)
        if unknown:
            known = ", ".join(sorted([*_SCALAR_FIELDS, "survey", "sections", "friction"]))
            raise ValueError(f"unknown key(s) {sorted(unknown)}; known: {known}")
        return Well(
            survey=_survey_array(survey), sections=tuple(sections), **{k: _scalar(k, v) for k, v in data.items()}
        )
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{where}: {exc}") from None


def load_well(path: str | os.PathLike[str]) -> Well:
    """Read a well file (YAML, the layout of ``drill_env/data/wells/``); errors name the file and the field."""
    try:
        data = yaml.safe_load(Path(path).read_text())
    except (OSError, UnicodeDecodeError) as exc:
        raise ValueError(f"{path}: cannot read ({exc})") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        line = f" at line {mark.line + 1}" if mark is not None else ""
        raise ValueError(f"{path}: not valid YAML{line}") from None
    return well_from_dict(data, where=str(path))


def well_names() -> list[str]:
    """Names of the shipped wells (the files in ``drill_env/data/wells/``)."""
    return sorted(p.stem for p in WELL_DIR.glob("*.yaml"))


WELLS = tuple(well_names())
"""The shipped wells by name."""


def well(name_or_path: str | os.PathLike[str]) -> Well:
    """A shipped well by name (``well-a``) or a well file by path."""
    text = str(name_or_path)
    if text in WELLS:
        return load_well(WELL_DIR / f"{text}.yaml")
    if Path(text).suffix in (".yaml", ".yml") or Path(text).exists():
        return load_well(text)
    raise ValueError(f"well = {text!r} is neither a shipped well ({', '.join(WELLS) or 'none'}) nor a well file")


def parse_well_overrides(items: list[str] | None) -> dict[str, Any]:
    """``NAME=VALUE`` strings (``--set`` with ``--well``) as typed values of a well's scalar fields."""
    return parse_assignments(items, set(_SCALAR_FIELDS), _scalar, example="rpm=40", what="well field")
