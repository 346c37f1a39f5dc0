"""The distributed torsional string's Python face: a well on its CFL-1 grid, its states, its drives, its runs.

:func:`discretise` puts a :class:`~drill_env.well.Well` on the grid the characteristic
solver (:mod:`drill_env.dynamics.kernels.wave`) needs: one time step ``dt`` for the whole
string and, in each section, cells a wave crosses in exactly one step. A section's
travel time is rounded to a whole number of steps (its impedance kept); the grid reports
the largest such change (``travel_time_error``): 0 when the section lengths are multiples
of the cell, as in the shipped wells. Each node carries the side friction and the mud's
viscous torque of the half cells on either side, integrated from the soft-string side
force (:func:`drill_env.dynamics.torque_drag.side_load`) on a 1 m grid, so the grid's
friction adds up to the well's whatever the cell size.

:class:`TopDrive` is the drive law the kernel runs at every step (stiff PI, SoftTorque,
Z-Torque, a torque command, an ideal speed source); :func:`simulate_well` runs a well and
returns a :class:`WellRun` with its surface and bit histories, the speed profile along
depth and the energy ledger.
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from drill_env.dynamics.kernels import wave as WK
from drill_env.dynamics.kernels.laws import slip_friction
from drill_env.dynamics.model import pack
from drill_env.dynamics.torque_drag import section_index, side_load
from drill_env.params import ModelParams
from drill_env.well import Well

__all__ = [
    "WellGrid",
    "discretise",
    "WaveState",
    "rest_state",
    "rotating_state",
    "TopDrive",
    "WellRun",
    "simulate_well",
    "bit_params",
    "MAX_VERIFIED_CELL",
    "stored_energy",
    "weakening_code",
    "first_mode_frequency",
    "OscillationCharacter",
    "oscillation_character",
    "stiff_pi",
    "soft_torque",
    "z_torque",
    "TOP_DRIVES",
    "StickSlipSummary",
    "summarize_run",
    "WellBatch",
]

MAX_VERIFIED_CELL = 20.0
"""Largest cell (m) at which the tier's verification was run; larger cells get a warning."""


def bit_params(well: Well) -> ModelParams:
    """The bit-rock law as the lumped model states it: ``T = R_b W (mu_cb + (mu_sb - mu_cb) e^(-lambda_b w))``."""
    mu_c = min(well.bit_mu_kinetic, well.bit_mu_static)
    return ModelParams(
        name=f"{well.name}-bit",
        R_b=well.bit_radius,
        mu_sb=well.bit_mu_static,
        mu_cb=mu_c,
        lambda_b=max(well.bit_stribeck, 1e-9),
        wob=max(well.wob, 1.0),
    )


@dataclass(frozen=True)
class WellGrid:
    """A well on the characteristic grid: ``n`` links between ``n + 1`` nodes, top (0) to bit (``n``)."""

    well: Well
    dt: float
    """The time step (s): every link's travel time."""
    node_md: np.ndarray
    """Measured depth of each node (m)."""
    link_section: np.ndarray
    """Section index of each link."""
    zeta: np.ndarray
    """Impedance of each link (N m s/rad)."""
    static: np.ndarray
    """Static side-friction torque at each node (N m): its half cells'."""
    kinetic: np.ndarray
    """Kinetic side-friction torque at each node (N m)."""
    viscous: np.ndarray
    """Viscous rate at each node (N m s/rad)."""
    travel_time_error: float
    """Largest relative change of a section's travel time by rounding it to whole steps."""
    hook_load: float
    """Effective tension at the surface (N), from soft-string torque and drag."""

    @property
    def n(self) -> int:
        """Number of links (cells)."""
        return int(self.zeta.size)

    @property
    def za(self) -> np.ndarray:
        """Impedance above each node (the top's: its first link's)."""
        return np.concatenate([[self.zeta[0]], self.zeta])

    @property
    def zb(self) -> np.ndarray:
        """Impedance below each node (the bit's: its last link's)."""
        return np.concatenate([self.zeta, [self.zeta[-1]]])

    @property
    def travel_time(self) -> float:
        """Time a wave takes from the top to the bit (s): ``n dt``."""
        return self.n * self.dt

    @property
    def steps_per_second(self) -> float:
        """Solver steps per simulated second."""
        return 1.0 / self.dt

    @property
    def link_inertia(self) -> np.ndarray:
        """Inertia of each link's pipe (kg m^2): ``zeta dt``, as ``rho J dx`` with ``dx = c dt``."""
        return self.zeta * self.dt

    @property
    def link_compliance(self) -> np.ndarray:
        """Torsional compliance of each link (rad/(N m)): ``dt / zeta``, as ``dx / (G J)``."""
        return self.dt / self.zeta


def discretise(well: Well, cell_size: float | None = None) -> WellGrid:
    """The well on its CFL-1 grid with cells of about ``cell_size`` metres (default: the well's).

    Raises ``ValueError`` for a cell size outside (0, 200] m; warns above
    :data:`MAX_VERIFIED_CELL`, where the tier's grid-convergence check was not run.
    """
    dx = well.cell_size if cell_size is None else float(cell_size)
    if not (math.isfinite(dx) and 0.0 < dx <= 200.0):
        raise ValueError(f"cell_size = {dx} m is out of range: allowed (0, 200] m")
    if dx > MAX_VERIFIED_CELL:
        warnings.warn(
            f"cell_size = {dx:g} m exceeds {MAX_VERIFIED_CELL:g} m: the grid-convergence check (stick fraction within "
            "0.01 and period within 1 % of the 5 m grid) was run only up to 20 m",
            stacklevel=2,
        )
    secs = well.sections
    times = np.array([s.travel_time for s in secs])
    n_total = max(len(secs), round(well.depth / dx))
    dt = times.sum() / n_total
    # whole steps per section: at least one each, the rest by largest remainder of its travel time
    raw = times / dt
    counts = np.maximum(np.floor(raw).astype(int), 1)
    while counts.sum() < n_total:
        counts[np.argmax(raw - counts)] += 1
    while counts.sum() > n_total:
        counts[np.argmax(np.where(counts > 1, counts - raw, -np.inf))] -= 1
    error = float(np.max(np.abs(counts * dt - times) / times))
    bounds = well.section_bounds()
    node_md = np.concatenate(
        [np.linspace(bounds[i], bounds[i + 1], counts[i] + 1)[:-1] for i in range(len(secs))] + [[well.depth]]
    )
    link_section = np.repeat(np.arange(len(secs)), counts)
    zeta = np.array([s.impedance for s in secs])[link_section]
    load = side_load(well, spacing=min(1.0, dx / 4))
    # cumulative side-friction torque along depth; a node takes its half cells' share
    kin = _cumulative(load.md, load.kinetic * load.contact_radius * load.normal_force)
    sta = _cumulative(load.md, load.static * load.contact_radius * load.normal_force)
    edges = np.concatenate([[0.0], 0.5 * (node_md[1:] + node_md[:-1]), [well.depth]])
    kinetic = np.diff(np.interp(edges, load.md, kin))
    static = np.diff(np.interp(edges, load.md, sta))
    # the mud's drag k_t rho J per metre, each half cell by its section
    rho_j = np.array([s.density * s.polar_moment for s in secs])
    mids = np.concatenate([node_md[:1], 0.5 * (node_md[1:] + node_md[:-1]), node_md[-1:]])
    half_up = np.concatenate([[0.0], node_md[1:] - mids[1:-1]])
    half_dn = np.concatenate([mids[1:-1] - node_md[:-1], [0.0]])
    sec_up = np.concatenate([[0], link_section])
    sec_dn = np.concatenate([link_section, [link_section[-1]]])
    viscous = well.mud_damping * (rho_j[sec_up] * half_up + rho_j[sec_dn] * half_dn)
    return WellGrid(well, dt, node_md, link_section, zeta, static, kinetic, viscous, error, load.hook_load)


def weakening_code(well: Well) -> float:
    """The kernel's code for the well's side-friction weakening (``WEAKEN_STEP`` or ``WEAKEN_EXP``)."""
    return WK.WEAKEN_STEP if well.side_weakening == "step" else WK.WEAKEN_EXP


def _cumulative(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    return np.concatenate([[0.0], np.cumsum(0.5 * (y[1:] + y[:-1]) * np.diff(x))])


class WaveState(NamedTuple):
    """A well's state on its grid (see :func:`drill_env.dynamics.kernels.wave.wave_lane`)."""

    d_inv: np.ndarray
    """Down-going invariant leaving each node (N m)."""
    u_inv: np.ndarray
    """Up-going invariant leaving each node (N m)."""
    speed: np.ndarray
    """Each node's angular speed (rad/s)."""
    direction: np.ndarray
    """Each node's sliding direction (int8; 0 stuck): its speed's sign, which the solver reads off the speed."""
    top: np.ndarray
    """The top drive's state (``WT_*``)."""

    def torque(self) -> np.ndarray:
        """Each link's torque (N m): the mean of the invariants that meet in it."""
        return 0.5 * (self.d_inv[:-1] + self.u_inv[1:])

    def copy(self) -> WaveState:
        """A deep copy."""
        return WaveState(*(a.copy() for a in self))


def rest_state(grid: WellGrid) -> WaveState:
    """The string at rest, untwisted, every node stuck."""
    m = grid.n + 1
    return WaveState(np.zeros(m), np.zeros(m), np.zeros(m), np.zeros(m, dtype=np.int8), np.zeros(WK.N_TOP))


def rotating_state(grid: WellGrid, speed: float, drive: TopDrive | None = None) -> WaveState:
    """Steady rotation at ``speed`` (rad/s): every node sliding, each link carrying the friction below it.

    With ``drive``, its integral and low-pass start where they hold that rotation.
    """
    well = grid.well
    bit_torque = 0.0
    if well.on_bottom:
        bit_torque = float(slip_friction(speed, pack(bit_params(well)), well.wob))
    if well.side_weakening == "step" and abs(speed) < well.weakening_speed:
        node_load = grid.static * np.sign(speed) + grid.viscous * speed
    else:
        level = grid.kinetic + (grid.static - grid.kinetic) * (
            np.exp(-abs(speed) / well.weakening_speed) if well.side_weakening == "exponential" else 0.0
        )
        node_load = level * np.sign(speed) + grid.viscous * speed
    # torque in link j: everything below node j
    below = np.cumsum((node_load[1:])[::-1])[::-1] + bit_torque
    m = grid.n + 1
    d_inv = np.zeros(m)
    u_inv = np.zeros(m)
    d_inv[:-1] = below + grid.zeta * speed
    u_inv[1:] = below - grid.zeta * speed
    top = np.zeros(WK.N_TOP)
    tau0 = below[0]
    top[WK.WT_LP] = tau0
    top[WK.WT_REF] = speed
    if drive is not None:
        need = tau0 + well.top_drive_damping * speed - drive.feed_forward
        top[WK.WT_INT] = need / drive.ki if drive.ki > 0 else 0.0
        top[WK.WT_TORQUE] = tau0 + well.top_drive_damping * speed
    direction = np.full(m, 1 if speed > 0 else (-1 if speed < 0 else 0), dtype=np.int8)
    return WaveState(d_inv, u_inv, np.full(m, float(speed)), direction, top)


def stored_energy(grid: WellGrid, state: WaveState) -> float:
    """Energy the string holds (J): its waves, ``(D^2 + U^2) dt / (4 zeta)`` a link, and the top's and bit's motion."""
    d = state.d_inv[:-1]
    u = state.u_inv[1:]
    pipe = float(np.sum((d * d + u * u) * grid.dt / (4.0 * grid.zeta)))
    top = 0.5 * grid.well.top_drive_inertia * state.speed[0] ** 2
    bit = 0.5 * grid.well.bit_inertia * state.speed[-1] ** 2
    return pipe + top + bit


class TopDrive(NamedTuple):
    """The top drive's control law, run inside every solver step (see :mod:`drill_env.dynamics.kernels.wave`)."""

    name: str
    """What to call it in tables."""
    setpoint: float
    """Speed setpoint (rad/s)."""
    kp: float = 0.0
    """Proportional gain (N m s/rad)."""
    ki: float = 0.0
    """Integral gain (N m/rad)."""
    kz: float = 0.0
    """Torque feedback into the speed reference (rad/s per N m); ``1 / zeta`` is Z-Torque's."""
    lowpass_time: float = 0.0
    """Time constant of the torque's low-pass the feedback is taken against (s; 0: none)."""
    feed_forward: float = 0.0
    """Torque added to the controller's (N m); with no gains, the whole torque."""
    speed_source: bool = False
    """Impose the setpoint as the top's speed (an ideal drive), ignoring the rest."""
    ramp: float = 0.0
    """Largest rate the drive moves its speed reference towards the setpoint (rad/s^2; 0: a step)."""

    def packed(self, well: Well) -> np.ndarray:
        """The kernel's drive row (``WD_*``)."""
        row = np.zeros(WK.N_DRIVE)
        row[WK.WD_MODE] = WK.DRIVE_SPEED if self.speed_source else WK.DRIVE_CONTROLLED
        row[WK.WD_J] = well.top_drive_inertia
        row[WK.WD_C] = well.top_drive_damping
        row[WK.WD_TMAX] = well.top_drive_torque_max
        row[WK.WD_KP] = self.kp
        row[WK.WD_KI] = self.ki
        row[WK.WD_KZ] = self.kz
        row[WK.WD_LP_RATE] = 1.0 / self.lowpass_time if self.lowpass_time > 0 else 0.0
        row[WK.WD_TFF] = self.feed_forward
        row[WK.WD_WSP] = self.setpoint
        row[WK.WD_RAMP] = self.ramp
        return row


def _direction(speed: np.ndarray) -> np.ndarray:
    """The nodes' sliding directions from their speeds (int8; 0 stuck)."""
    return np.sign(speed).astype(np.int8)


class WellRun(NamedTuple):
    """A well's run: surface and bit histories, the speed along depth, and the energy ledger."""

    grid: WellGrid
    t: np.ndarray
    """Recorded times (s)."""
    top_speed: np.ndarray
    """Top drive speed (rad/s)."""
    top_torque: np.ndarray
    """Torque the pipe carries at the surface (N m)."""
    drive_torque: np.ndarray
    """The drive's torque (N m)."""
    bit_speed: np.ndarray
    """Bit speed (rad/s)."""
    bit_torque: np.ndarray
    """Torque the pipe applies at the bit (N m)."""
    stuck_share: np.ndarray
    """Share of the string's nodes at rest."""
    profile_t: np.ndarray
    """Times of the speed profiles (s)."""
    profile: np.ndarray
    """Node speeds along depth at those times, shape ``(len(profile_t), n + 1)`` (rad/s)."""
    energy: np.ndarray
    """The ledger (J): drive work, side and viscous loss, bit loss, top drive loss (``E_*``)."""
    stored_start: float
    """Energy held at the start (J)."""
    stored_end: float
    """Energy held at the end (J)."""
    state: WaveState
    """The final state."""

    def energy_residual(self) -> float:
        """Drive work less losses and the change in stored energy, over the drive work."""
        e = self.energy
        out = e[WK.E_SIDE] + e[WK.E_BIT] + e[WK.E_TOP] + self.stored_end - self.stored_start
        return float((e[WK.E_DRIVE] - out) / max(abs(e[WK.E_DRIVE]), 1e-300))


def simulate_well(
    grid: WellGrid,
    t_end: float,
    drive: TopDrive,
    state: WaveState | None = None,
    record_dt: float = 0.01,
    profile_dt: float = 0.0,
) -> WellRun:
    """Run the well for ``t_end`` seconds under ``drive`` from ``state`` (default: at rest).

    Records every ``record_dt`` (rounded to whole steps) and, with ``profile_dt > 0``, the
    speed along depth every ``profile_dt``.
    """
    if not (math.isfinite(t_end) and t_end > 0):
        raise ValueError(f"t_end = {t_end} s must be a finite time > 0")
    well = grid.well
    st = rest_state(grid) if state is None else state.copy()
    n_steps = max(1, round(t_end / grid.dt))
    every = max(1, round(record_dt / grid.dt))
    n_rec = n_steps // every
    rec = np.zeros((n_rec, WK.N_RECORD))
    if profile_dt > 0:
        prof_every = max(1, round(profile_dt / grid.dt))
        if prof_every % every:
            prof_every = every * max(1, round(prof_every / every))
        n_prof = n_rec
    else:
        prof_every, n_prof = every, 0
    profile = np.zeros((n_prof, grid.n + 1))
    bit = np.zeros(WK.N_BIT)
    bit[WK.WB_J] = well.bit_inertia
    bit[WK.WB_WOB] = well.wob
    p = pack(bit_params(well))
    energy = np.zeros((1, WK.N_ENERGY))
    stored0 = stored_energy(grid, st)
    col = lambda a: np.ascontiguousarray(a[:, None])  # noqa: E731 (one lane: a column)
    d_inv, u_inv, speed = col(st.d_inv), col(st.u_inv), col(st.speed)
    top = st.top[None, :].copy()
    WK.wave_lanes(
        d_inv,
        u_inv,
        speed,
        col(grid.za),
        col(grid.zb),
        col(grid.static),
        col(grid.kinetic),
        col(grid.viscous),
        np.array([well.weakening_speed]),
        np.array([weakening_code(well)]),
        drive.packed(well)[None, :],
        bit[None, :],
        p[None, :],
        top,
        energy,
        np.array([grid.dt]),
        np.array([n_steps], dtype=np.int64),
        rec[None],
        every,
        profile[None],
    )
    st = WaveState(d_inv[:, 0].copy(), u_inv[:, 0].copy(), speed[:, 0].copy(), _direction(speed[:, 0]), top[0])
    energy = energy[0]
    t0 = float(0.0 if state is None else state.top[WK.WT_TIME])
    keep = slice(None, None, prof_every // every) if n_prof else slice(0, 0)
    return WellRun(
        grid,
        rec[:, WK.R_TIME] - t0,
        rec[:, WK.R_TOP_SPEED],
        rec[:, WK.R_TOP_TORQUE],
        rec[:, WK.R_DRIVE_TORQUE],
        rec[:, WK.R_BIT_SPEED],
        rec[:, WK.R_BIT_TORQUE],
        rec[:, WK.R_STUCK_NODES],
        rec[keep, WK.R_TIME] - t0,
        profile[keep],
        energy,
        stored0,
        stored_energy(grid, st),
        st,
    )


def first_mode_frequency(well: Well, top: str = "fixed") -> float:
    """The string's first torsional natural frequency (Hz), from its sections' transfer matrices.

    ``top="fixed"`` holds the top still (a stiff drive: the frequency the industrial
    controllers are tuned to); ``"free"`` lets the top drive's inertia swing (the first
    nonzero mode of the free string). The bit end is free, with the well's lumped bit
    inertia. Each section maps ``(angle, torque)`` at frequency ``W`` over its travel time
    ``T`` and impedance ``zeta`` by ``[[cos WT, -sin WT / (zeta W)], [zeta W sin WT, cos WT]]``.
    """
    from scipy.optimize import brentq

    if top not in ("fixed", "free"):
        raise ValueError(f"top = {top!r} is not allowed: one of 'fixed', 'free'")

    def residual(om: float) -> float:
        if top == "fixed":
            th, tq = 0.0, 1.0
        else:  # the top drive's inertia: torque into the pipe -J_td W^2 ... sign: J_td th'' = -tau_0
            th, tq = 1.0, well.top_drive_inertia * om * om
        for s in well.sections:
            ph, z = om * s.travel_time, s.impedance
            th, tq = math.cos(ph) * th - math.sin(ph) / (z * om) * tq, z * om * math.sin(ph) * th + math.cos(ph) * tq
        return tq - well.bit_inertia * om * om * th

    total = sum(s.travel_time for s in well.sections)
    grid = np.linspace(1e-3, 4.0 * math.pi / total, 4001)
    values = np.array([residual(o) for o in grid])
    crossing = np.flatnonzero(np.sign(values[1:]) != np.sign(values[:-1]))
    if crossing.size == 0:
        raise ValueError(f"{well.name}: no torsional mode below {grid[-1] / (2 * math.pi):.3g} Hz")
    i = int(crossing[0])
    return brentq(residual, grid[i], grid[i + 1], xtol=1e-14) / (2.0 * math.pi)


class OscillationCharacter(NamedTuple):
    """Aarsnes & Shor's split of off-bottom stick-slip into inertia- and stick-dominated."""

    breakoff_torque: float
    """Surface torque that frees the whole string from rest (N m): the static side friction's integral."""
    breakoff_twist: float
    """Twist the string holds at break-off (rad)."""
    build_up_time: float
    """Time the top drive takes to wind that twist at the setpoint (s)."""
    free_period: float
    """Period of the string's first mode, top fixed (s)."""

    @property
    def kind(self) -> str:
        """``"inertia-dominated"`` when the build-up is shorter than the free period, else ``"stick-dominated"``."""
        return "inertia-dominated" if self.build_up_time < self.free_period else "stick-dominated"


def oscillation_character(well: Well) -> OscillationCharacter:
    """Break-off torque and twist, build-up time and free period of the well off bottom at its setpoint."""
    load = side_load(well.replace(wob=0.0))
    density = load.static * load.contact_radius * load.normal_force
    held = _cumulative(load.md, density)
    torque = held[-1] - held  # what lies below each depth
    gj = np.array([s.shear_modulus * s.polar_moment for s in well.sections])[section_index(well, load.md)]
    twist = float(_cumulative(load.md, torque / gj)[-1])
    return OscillationCharacter(float(held[-1]), twist, twist / well.speed_setpoint, 1.0 / first_mode_frequency(well))


def stiff_pi(well: Well, setpoint: float | None = None) -> TopDrive:
    """The stiff speed controller of the industrial benchmark: ``k_p = 100 zeta``, ``k_i = 5 J_td``.

    ``zeta`` is the top section's impedance (Aarsnes, di Meglio & Shor, IFAC 2018, eq. 8).
    """
    z = well.sections[0].impedance
    sp = well.speed_setpoint if setpoint is None else setpoint
    return TopDrive("stiff PI", sp, kp=100.0 * z, ki=5.0 * well.top_drive_inertia)


def soft_torque(well: Well, setpoint: float | None = None, frequency: float | None = None) -> TopDrive:
    """SoftTorque/SoftSpeed (Kyllingstad & Nessjoen, SPE 2009): ``k_p = 4 zeta``, ``k_i = (2 pi f_c)^2 J_td``.

    The integral gain cancels the top drive's inertia at ``f_c`` (default: the string's first
    mode, top fixed), where the drive then absorbs a wave coming up like a damper of
    ``4 zeta``; as the IFAC 2018 benchmark tunes it (eqs. 11-12).
    """
    z = well.sections[0].impedance
    fc = first_mode_frequency(well) if frequency is None else frequency
    sp = well.speed_setpoint if setpoint is None else setpoint
    return TopDrive("SoftTorque", sp, kp=4.0 * z, ki=(2.0 * math.pi * fc) ** 2 * well.top_drive_inertia)


def z_torque(well: Well, setpoint: float | None = None, highpass_time: float = 10.0) -> TopDrive:
    """Z-Torque (Dwars, SPE 2015): the stiff controller, its speed reference lowered by the pipe torque over ``zeta``.

    The torque is taken against its own low-pass over ``highpass_time`` (the slow loop that
    keeps the mean speed at the setpoint), so that the top absorbs the wave that arrives,
    impedance-matched to the pipe (IFAC 2018, eqs. 14-15).
    """
    base = stiff_pi(well, setpoint)
    return base._replace(name="Z-Torque", kz=1.0 / well.sections[0].impedance, lowpass_time=highpass_time)


TOP_DRIVES = {"stiff": stiff_pi, "soft-torque": soft_torque, "z-torque": z_torque}
"""The industrial top-drive controllers by name, each tuned for a well by its published rule."""


class StickSlipSummary(NamedTuple):
    """Stick-slip measures of a run's settled part."""

    stick_fraction: float
    """Share of the time the bit is at rest."""
    period: float
    """The bit speed's period (s), from its autocorrelation; NaN without an oscillation."""
    ssi: float
    """``(max - min) / (2 mean)`` of the bit speed."""
    bit_speed_min: float
    bit_speed_max: float
    top_speed_swing: float
    """``max - min`` of the top drive's speed (rad/s)."""
    surface_torque_swing: float
    """``max - min`` of the torque at the surface (N m)."""


def summarize_run(run: WellRun, transient: float = 0.0) -> StickSlipSummary:
    """Stick-slip measures of ``run`` after ``transient`` seconds."""
    sel = run.t >= transient
    if sel.sum() < 4:
        raise ValueError(f"transient = {transient} s leaves fewer than 4 samples of a {run.t[-1]:.3g} s run")
    b = run.bit_speed[sel]
    stuck = float(np.mean(b == 0.0))
    mean = float(b.mean())
    ssi = float((b.max() - b.min()) / (2 * mean)) if mean > 0 else float("nan")
    return StickSlipSummary(
        stuck,
        _period(run.t[sel], b),
        ssi,
        float(b.min()),
        float(b.max()),
        float(np.ptp(run.top_speed[sel])),
        float(np.ptp(run.top_torque[sel])),
    )


def _period(t: np.ndarray, x: np.ndarray) -> float:
    """Mean time between the starts of sticks that follow a full slip (the bit above its mean speed).

    A release that sticks again before the bit reaches its mean speed belongs to the same
    stick. Without sticks, the period of the bit speed's strongest spectral line,
    parabola-refined; NaN for a record too short or swinging less than 1 % of its mean.
    """
    stuck = x == 0.0
    mean = float(x.mean())
    starts = np.flatnonzero(stuck[1:] & ~stuck[:-1]) + 1
    if starts.size >= 3:
        kept = [starts[0]]
        for k in starts[1:]:
            if np.max(x[kept[-1] : k]) > mean:
                kept.append(k)
        if len(kept) >= 3:
            return float((t[kept[-1]] - t[kept[0]]) / (len(kept) - 1))
    y = x - mean
    if y.size < 16 or np.ptp(x) < 0.01 * max(abs(mean), 1e-9):  # no oscillation to speak of
        return float("nan")
    spec = np.abs(np.fft.rfft(y * np.hanning(y.size), 8 * y.size))
    low = 16  # two cycles in the record at least: a drift is not a period
    k = int(np.argmax(spec[low:-1])) + low
    a, b, c = np.log(spec[k - 1 : k + 2] + 1e-300)
    shift = 0.5 * (a - c) / (a - 2 * b + c) if (a - 2 * b + c) != 0 else 0.0
    freq = (k + shift) / (8 * y.size * (t[1] - t[0]))
    return float(1.0 / freq) if freq > 0 else float("nan")


class WellBatch:
    """Many wells on grids of one size, advanced together on every core (``kernels.wave.wave_batch``).

    The wells are packed in groups of :data:`~drill_env.dynamics.kernels.wave.LANES`, each
    group's nodes interleaved so that its lanes step in SIMD registers, the groups spread
    over the cores; a last group is filled with idle copies. Each lane keeps its own grid,
    drive and state; ``advance`` runs every lane for the same simulated time at its own step.
    All wells share one side-friction weakening.
    """

    def __init__(self, grids: list[WellGrid], drives: list[TopDrive], states: list[WaveState] | None = None) -> None:
        if not grids or len(grids) != len(drives):
            raise ValueError(f"grids ({len(grids)}) and drives ({len(drives)}) must be equally many, at least one")
        n = grids[0].n
        if any(g.n != n for g in grids):
            raise ValueError(f"every grid must have the same number of cells; got {sorted({g.n for g in grids})}")
        if len({g.well.side_weakening for g in grids}) > 1:
            raise ValueError("every well of a batch must have the same side_weakening")
        states = [rest_state(g) for g in grids] if states is None else [s.copy() for s in states]
        self.grids = grids
        self.size = len(grids)
        # a batch of a few wells is one group of that many lanes: no idle lanes, no threads
        lanes = self.lanes = min(WK.LANES, self.size)
        self.groups = -(-self.size // lanes)
        fill = list(range(self.size)) + [self.size - 1] * (self.groups * lanes - self.size)

        def nodes(values: list[np.ndarray], dtype: type = np.float64) -> np.ndarray:
            # (groups, n + 1, lanes): node j of lane l of group g at [g, j, l]
            a = np.stack([values[i] for i in fill]).astype(dtype)
            return np.ascontiguousarray(a.reshape(self.groups, lanes, -1).transpose(0, 2, 1))

        def rows(values: list[np.ndarray]) -> np.ndarray:
            a = np.stack([np.atleast_1d(values[i]) for i in fill]).astype(np.float64)
            return np.ascontiguousarray(a.reshape(self.groups, lanes, *a.shape[1:]))

        self.d_inv = nodes([s.d_inv for s in states])
        self.u_inv = nodes([s.u_inv for s in states])
        self.speed = nodes([s.speed for s in states])
        self.za = nodes([g.za for g in grids])
        self.zb = nodes([g.zb for g in grids])
        self.static = nodes([g.static for g in grids])
        self.kinetic = nodes([g.kinetic for g in grids])
        self.viscous = nodes([g.viscous for g in grids])
        self.top = rows([s.top for s in states])
        self.weakening_speed = rows([np.float64(g.well.weakening_speed) for g in grids])[..., 0]
        self.weakening = rows([np.float64(weakening_code(g.well)) for g in grids])[..., 0]
        self.drive = rows([d.packed(g.well) for g, d in zip(grids, drives)])
        bits = []
        for g in grids:
            b = np.zeros(WK.N_BIT)
            b[WK.WB_J], b[WK.WB_WOB] = g.well.bit_inertia, g.well.wob
            bits.append(b)
        self.bit = rows(bits)
        self.bit_law = rows([pack(bit_params(g.well)) for g in grids])
        self.energy = np.zeros((self.groups, lanes, WK.N_ENERGY))
        self.dt = rows([np.float64(g.dt) for g in grids])[..., 0]

    def __len__(self) -> int:
        return self.size

    def _at(self, i: int) -> tuple[int, int]:
        if not 0 <= i < self.size:
            raise IndexError(f"well {i} is not in a batch of {self.size}")
        return divmod(i, self.lanes)

    def set_well(self, i: int, grid: WellGrid, drive: TopDrive, state: WaveState) -> None:
        """Put well ``i`` on a new grid (same number of cells), drive and state: an env's reset."""
        if grid.n != self.grids[0].n or grid.well.side_weakening != self.grids[0].well.side_weakening:
            raise ValueError(f"well {i}: a batch's wells share the number of cells ({self.grids[0].n}) and weakening")
        g, lane = self._at(i)
        self.grids[i] = grid
        for name, value in (
            ("d_inv", state.d_inv),
            ("u_inv", state.u_inv),
            ("speed", state.speed),
            ("za", grid.za),
            ("zb", grid.zb),
            ("static", grid.static),
            ("kinetic", grid.kinetic),
            ("viscous", grid.viscous),
        ):
            getattr(self, name)[g, :, lane] = value
        self.top[g, lane] = state.top
        self.weakening_speed[g, lane] = grid.well.weakening_speed
        self.drive[g, lane] = drive.packed(grid.well)
        self.bit[g, lane] = 0.0
        self.bit[g, lane, WK.WB_J] = grid.well.bit_inertia
        self.bit[g, lane, WK.WB_WOB] = grid.well.wob
        self.bit_law[g, lane] = pack(bit_params(grid.well))
        self.energy[g, lane] = 0.0
        self.dt[g, lane] = grid.dt

    def scale_side_friction(self, i: int, factor: float) -> None:
        """Scale well ``i``'s side friction (static and kinetic) by ``factor``: a new formation."""
        g, lane = self._at(i)
        grid = self.grids[i]
        self.grids[i] = dataclasses.replace(grid, static=grid.static * factor, kinetic=grid.kinetic * factor)
        self.static[g, :, lane] = self.grids[i].static
        self.kinetic[g, :, lane] = self.grids[i].kinetic

    def state(self, i: int) -> WaveState:
        """Well ``i``'s state (a copy)."""
        g, lane = self._at(i)
        return WaveState(
            self.d_inv[g, :, lane].copy(),
            self.u_inv[g, :, lane].copy(),
            self.speed[g, :, lane].copy(),
            _direction(self.speed[g, :, lane]),
            self.top[g, lane].copy(),
        )

    def drives(self) -> np.ndarray:
        """The drive rows (``WD_*``) as ``(wells, N_DRIVE)``: a view, to write commands into."""
        return self.lane_values(self.drive)

    def tops(self) -> np.ndarray:
        """The top-drive states (``WT_*``) as ``(wells, N_TOP)``: a view."""
        return self.lane_values(self.top)

    def bits(self) -> np.ndarray:
        """The bit rows (``WB_*``) as ``(wells, N_BIT)``: a view, to write the WOB into."""
        return self.lane_values(self.bit)

    def lane_values(self, a: np.ndarray) -> np.ndarray:
        """A per-lane array ``(groups, lanes, ...)`` as ``(wells, ...)``."""
        return a.reshape(self.groups * self.lanes, *a.shape[2:])[: self.size]

    def _node(self, a: np.ndarray, j: int) -> np.ndarray:
        return a[:, j, :].reshape(-1)[: self.size]

    def run(self, steps: np.ndarray) -> None:
        """Advance well ``i`` by ``steps[i]`` of its own steps (0 holds it), in one kernel call."""
        if self.__dict__.get("_kernel_args") is None:
            # the arrays are written in place from here on: their views and the step counts are made once
            self._n_steps = np.zeros((self.groups, self.lanes), dtype=np.int64)
            args = (
                self.d_inv, self.u_inv, self.speed, self.za, self.zb, self.static, self.kinetic,
                self.viscous, self.weakening_speed, self.weakening, self.drive, self.bit, self.bit_law, self.top,
                self.energy, self.dt, self._n_steps,
            )  # fmt: skip
            if self.groups == 1:  # one group: the serial kernel (no thread pool to wake)
                no_profile = np.zeros((self.lanes, 0, self.d_inv.shape[1]))
                self._kernel_args = (*(a[0] for a in args), np.zeros((self.lanes, 0, WK.N_RECORD)), 0, no_profile)
            else:
                self._kernel_args = (*args, np.zeros((self.groups, self.lanes, 0, WK.N_RECORD)), 0)
        flat = self._n_steps.reshape(-1)
        flat[: self.size] = steps
        flat[self.size :] = 0
        (WK.wave_lanes if self.groups == 1 else WK.wave_batch)(*self._kernel_args)

    def advance(self, duration: float) -> np.ndarray:
        """Advance every well by ``duration`` seconds (whole steps of its own); the state of each as ``R_*`` columns."""
        self.run(np.maximum(np.round(duration / self.lane_values(self.dt)), 1).astype(np.int64))
        top = self.lane_values(self.top)
        out = np.empty((self.size, WK.N_RECORD))
        out[:, WK.R_TIME] = top[:, WK.WT_TIME]
        out[:, WK.R_TOP_SPEED] = self._node(self.speed, 0)
        # a link's torque is the mean of the two invariants in it: the first link's and the last's
        out[:, WK.R_TOP_TORQUE] = 0.5 * (self._node(self.d_inv, 0) + self._node(self.u_inv, 1))
        out[:, WK.R_DRIVE_TORQUE] = top[:, WK.WT_TORQUE]
        out[:, WK.R_BIT_SPEED] = self._node(self.speed, -1)
        out[:, WK.R_BIT_TORQUE] = 0.5 * (self._node(self.d_inv, -2) + self._node(self.u_inv, -1))
        stuck = (self.speed[:, 1:, :] == 0).mean(axis=1).reshape(-1)[: self.size]
        out[:, WK.R_STUCK_NODES] = stuck
        return out
