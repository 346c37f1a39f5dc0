"""Python face of the kernels: packing parameters, initial states, simulation results.

``simulate`` runs one string and returns a :class:`Trajectory` with its switching
events; ``simulate_batch`` advances many strings (each with its own parameters) in one
parallel compiled call.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from drill_env.dynamics import bit
from drill_env.dynamics import kernels as K
from drill_env.dynamics.lanes import advance_batch4_lanes
from drill_env.dynamics.state import StateIndex
from drill_env.params import ModelParams

__all__ = [
    "pack",
    "controls",
    "StateIndex",
    "initial_state",
    "equilibrium_state",
    "SwitchEvent",
    "Trajectory",
    "simulate",
    "simulate_batch",
    "batch_kernel",
    "MODE_NAMES",
]

MODE_NAMES = {K.STICK: "stick", K.SLIP_POS: "slip", K.SLIP_NEG: "slip-", K.BAND_FWD: "band+", K.BAND_BWD: "band-"}


def pack(params: ModelParams) -> np.ndarray:
    """Packed float64 parameter vector for the kernels (layout ``kernels.P_*``)."""
    chain = params.chain()
    head = np.zeros(K.P_CHAIN)
    head[K.P_N] = len(chain.inertia)
    head[K.P_CRT] = params.c_rt
    head[K.P_CRB] = params.c_rb
    head[K.P_RB] = params.R_b
    head[K.P_LAMBDA] = params.lambda_b
    head[K.P_MUC] = params.mu_cb
    head[K.P_MUS] = params.mu_sb
    head[K.P_LAW] = K.LAW_PAPER if params.bit_law == "paper" else K.LAW_KARNOPP
    head[K.P_DV] = params.velocity_band
    head[K.P_DRIVE] = K.DRIVE_TORQUE if params.drive == "torque" else K.DRIVE_DC_MOTOR
    head[K.P_VMAX] = params.voltage_max
    head[K.P_RA] = params.armature_resistance
    head[K.P_LA] = 1.0 / params.armature_inductance
    head[K.P_KT] = params.torque_constant
    head[K.P_KE] = params.emf_constant
    head[K.P_GEAR] = params.gear_ratio
    head[K.P_DELTA] = params.stribeck_exponent
    head[K.P_WEXP] = params.wob_exponent
    head[K.P_WREF] = params.wob_reference
    head[K.P_AGEING] = params.contact_ageing
    head[K.P_AGE_RATE] = 1.0 / params.ageing_time
    head[K.P_SLIP_RATE] = 1.0 / params.memory_slip
    head[K.P_WGAIN] = params.wob_torque_gain
    head[K.P_AGE_FORM] = bit.ageing_form(params)
    head[K.P_ILIM] = params.armature_resistance * params.current_limit
    head[K.P_AGE_EXP] = params.ageing_exponent
    return np.concatenate([head, 1.0 / np.asarray(chain.inertia), chain.stiffness, chain.damping]).astype(np.float64)


def controls(params: ModelParams, wob: float | None = None, command: float | None = None) -> np.ndarray:
    """Control vector ``[drive command, wob]`` (defaults: the parameters' nominal values)."""
    return np.array(
        [params.drive_command if command is None else command, params.wob if wob is None else wob],
        dtype=np.float64,
    )


def initial_state(params: ModelParams) -> np.ndarray:
    """The state at rest: all speeds, twists, current, angles and the contact's age zero (bit stuck)."""
    return np.zeros(StateIndex(params.n_disks).dim)


def equilibrium_state(params: ModelParams, speed: float, wob: float | None = None) -> np.ndarray:
    """Constant rotation of the whole string at ``speed`` (rad/s) under sliding friction.

    Each connection carries the torque of everything below it, so the twist of connection
    ``i`` is ``(c_rb + T_SL(speed) + ...)/k_i`` with the viscous losses of the disks below.
    Only the table torque/voltage that sustains it is implied; it is not a check that the
    drive delivers it.
    """
    wob = params.wob if wob is None else wob
    idx = StateIndex(params.n_disks)
    z = np.zeros(idx.dim)
    p = pack(params)
    n = params.n_disks
    if params.wob_torque_gain == 0.0:
        t_sl = K.slip_friction(speed, p, wob) if speed >= 0 else -K.slip_friction(-speed, p, wob)
        if params.contact_ageing > 0.0 and speed != 0.0:
            t_sl += np.copysign(K.steady_memory_torque(speed, p, wob), speed)
    else:  # the WOB answers the torque: the torque that bears its own WOB
        t_sl = float(np.copysign(bit.bit_torque_at(params, bit.friction_coefficient(params, abs(speed)), wob), speed))
    if params.contact_ageing > 0.0 and speed != 0.0:
        # steady sliding holds the contact age at D_c / |w|, and the friction with it
        z[idx.contact_age] = params.memory_slip / abs(speed)
    z[idx.speeds()] = speed
    torque_below = params.c_rb * speed + t_sl
    stiff = p[K.P_CHAIN + n : K.P_CHAIN + 2 * n - 1]
    # connection N-1 (to the bit) carries the bit load, the rest carry it as well: only
    # the bit and table have viscous ground losses
    for i in range(n - 1, 0, -1):
        z[2 * i - 1] = -torque_below / stiff[i - 1]
    if params.drive == "dc_motor":
        z[idx.current] = (torque_below + params.c_rt * speed) / (params.gear_ratio * params.torque_constant)
    return z


@dataclass(frozen=True)
class SwitchEvent:
    """A located mode switch: time (s), modes before/after, and the state at the switch."""

    t: float
    from_mode: str
    to_mode: str
    state: np.ndarray = field(repr=False)

    @property
    def kind(self) -> str:
        """``"slip->stick"`` style label."""
        return f"{self.from_mode}->{self.to_mode}"


@dataclass(frozen=True)
class Trajectory:
    """A recorded simulation: uniform samples plus every located switch.

    ``states[k]`` is the state at ``t[k]`` (layout: :class:`StateIndex`), ``mode[k]`` the
    mode there, ``stuck_time[k]`` the time spent stuck during ``(t[k-1], t[k]]``.
    """

    params: ModelParams
    ctrl: np.ndarray
    t: np.ndarray
    states: np.ndarray
    mode: np.ndarray
    stuck_time: np.ndarray
    events: list[SwitchEvent]

    @property
    def index(self) -> StateIndex:
        """State layout of this trajectory."""
        return StateIndex(self.params.n_disks)

    @property
    def bit_speed(self) -> np.ndarray:
        """Bit angular speed (rad/s)."""
        return self.states[:, self.index.bit_speed]

    @property
    def table_speed(self) -> np.ndarray:
        """Table (top) angular speed (rad/s)."""
        return self.states[:, 0]

    @property
    def bit_angle(self) -> np.ndarray:
        """Bit angle ``phi_b = phi_t + sum of twists`` (rad)."""
        idx = self.index
        return self.states[:, idx.table_angle] + self.states[:, idx.twists()].sum(axis=1)

    @property
    def table_angle(self) -> np.ndarray:
        """Table angle (rad)."""
        return self.states[:, self.index.table_angle]

    @property
    def current(self) -> np.ndarray:
        """Armature current (A); zero for the torque drive."""
        return self.states[:, self.index.current]

    @property
    def bit_torque(self) -> np.ndarray:
        """Bit-rock torque T_b (N m): reaction torque while stuck, sliding friction otherwise."""
        p = pack(self.params)
        wob = self.wob
        # the memory's share of the torque at each sample's contact age (0 without memory)
        load = self.params.R_b * np.array([bit.bit_load(self.params, float(w)) for w in wob])
        age = self.states[:, self.index.contact_age]
        growth = [K.ageing_factor(a, p[K.P_AGE_RATE], p[K.P_AGE_FORM], p[K.P_AGE_EXP]) for a in age]
        memory = load * p[K.P_AGEING] * np.array(growth)
        static = self.params.mu_sb * load + memory
        out = np.empty(len(self.t))
        for k, z in enumerate(self.states):
            mode, w = self.mode[k], z[self.index.bit_speed]
            if mode == K.STICK:
                out[k] = K.reaction_torque(z, p)
            elif mode == K.SLIP_POS:
                out[k] = K.slip_friction(w, p, wob[k]) + memory[k]
            elif mode == K.SLIP_NEG:
                out[k] = -(K.slip_friction(-w, p, wob[k]) + memory[k])
            else:
                out[k] = static[k] if mode == K.BAND_FWD else -static[k]
        return out

    @property
    def wob(self) -> np.ndarray:
        """The WOB the bit bears (N), as a load cell reads it: the command, or as it answers the torque on bit."""
        p = pack(self.params)
        return np.array([K.bit_wob(z, p, float(self.ctrl[1])) for z in self.states])

    def events_of(self, kind: str) -> list[SwitchEvent]:
        """Events of one kind, e.g. ``"slip->stick"``."""
        return [e for e in self.events if e.kind == kind]


def simulate(
    params: ModelParams,
    t_end: float,
    *,
    wob: float | None = None,
    command: float | None = None,
    initial: np.ndarray | None = None,
    time_step: float | None = None,
    record_every: int = 1,
    max_events: int = 200_000,
) -> Trajectory:
    """Simulate one string for ``t_end`` seconds under constant controls.

    ``wob`` (N) and ``command`` (table torque in N m, or armature voltage in V) default to
    the parameters' nominal values; ``initial`` defaults to rest with the bit stuck.
    """
    h = params.time_step if time_step is None else float(time_step)
    if not (np.isfinite(t_end) and t_end > 0):
        raise ValueError(f"t_end = {t_end} must be a finite time > 0 s")
    if not (np.isfinite(h) and h > 0):
        raise ValueError(f"time_step = {h} must be a finite step > 0 s")
    if record_every < 1:
        raise ValueError(f"record_every = {record_every} must be >= 1")
    n_steps = int(round(t_end / h))
    if abs(n_steps * h - t_end) > 1e-9 * max(t_end, 1.0):
        raise ValueError(f"t_end = {t_end} s must be a whole number of time steps ({h} s)")
    ctrl = controls(params, wob, command)
    if ctrl[1] < 0 or not np.isfinite(ctrl).all():
        raise ValueError(f"wob = {ctrl[1]} N must be finite and >= 0; command = {ctrl[0]} must be finite")
    idx = StateIndex(params.n_disks)
    z0 = initial_state(params) if initial is None else idx.complete(initial).copy()
    if z0.shape != (idx.dim,) or not np.isfinite(z0).all():
        raise ValueError(f"initial state must be {idx.dim} finite numbers, got shape {z0.shape}")
    if params.bit_law == "paper" and z0[idx.bit_speed] < 0:
        raise ValueError(f"initial bit speed {z0[idx.bit_speed]} rad/s must be >= 0 for bit_law='paper'")
    p = pack(params)
    kernel = K.simulate_recorded4 if params.n_disks == 4 else K.simulate_recorded
    ts, states, modes, stuck, ev_t, ev_from, ev_to, n_ev, ev_state = kernel(
        z0, -1, p, ctrl, h, n_steps, record_every, max_events
    )
    if n_ev > max_events:
        raise RuntimeError(f"{n_ev} mode switches exceed max_events = {max_events}: raise it or shorten the run")
    events = [
        SwitchEvent(float(ev_t[i]), MODE_NAMES[int(ev_from[i])], MODE_NAMES[int(ev_to[i])], ev_state[i].copy())
        for i in range(n_ev)
    ]
    return Trajectory(params, ctrl, ts, states, modes, stuck, events)


PARALLEL_FROM = 16
"""Batches at least this large use the parallel kernel; smaller ones run on one thread."""


def batch_kernel(n_strings: int, n_disks: int = 4, lanes: bool = True):  # noqa: ANN201 - a numba dispatcher
    """The batch kernel for ``n_strings`` strings of ``n_disks`` disks.

    A parallel launch waits on the thread pool, which costs more than the work for a
    handful of strings (a single env). Four-disk strings get the unrolled step loop, and
    in a parallel batch the SIMD lanes (:mod:`drill_env.dynamics.lanes`: groups of eight
    strings per instruction stream, the same results within rounding); ``lanes=False``
    keeps the scalar kernel, one string at a time per thread.
    """
    if n_strings >= PARALLEL_FROM:
        if n_disks != 4:
            return K.advance_batch
        return advance_batch4_lanes if lanes else K.advance_batch4
    return K.advance_batch_serial4 if n_disks == 4 else K.advance_batch_serial


def sampled_batch_kernel(n_disks: int = 4):  # noqa: ANN201 - a numba dispatcher
    """The batch kernel that samples chosen state entries while it advances (one column per sample period).

    ``kernel(states, modes, packed, ctrls, h, steps_per_sample, stats, cols, samples, wob_series)``:
    each string's ``cols`` entries before each sample period's steps into ``samples[b, k]``,
    its WOB command set to ``wob_series[b, k]`` for that period. Four-disk strings get the
    unrolled step loop.
    """
    return K.advance_batch_sampled4 if n_disks == 4 else K.advance_batch_sampled


def simulate_batch(
    params: Sequence[ModelParams] | ModelParams,
    states: np.ndarray,
    t_span: float,
    *,
    modes: np.ndarray | None = None,
    ctrls: np.ndarray | None = None,
    time_step: float | None = None,
    lanes: bool = True,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Advance a batch of strings by ``t_span`` seconds in one parallel compiled call.

    ``params`` is one parameter set for all strings or one per string (all with the same
    ``n_pipe``); ``states (B, dim)``; ``ctrls (B, 2)`` defaults to each string's nominal
    ``[command, wob]``. Returns new ``(states, modes, stats)`` where ``stats[:, 0]`` is
    the time stuck (s), ``stats[:, 1]`` the stick entries and ``stats[:, 2]`` the switches.
    ``lanes=False`` runs a parallel batch on the scalar kernel instead of the SIMD lanes
    (see :func:`batch_kernel`): the single runs' numbers bit for bit, about a fifth as fast.
    """
    states = np.array(states, dtype=np.float64, copy=True)
    n_b = states.shape[0]
    plist = [params] * n_b if isinstance(params, ModelParams) else list(params)
    if len(plist) != n_b:
        raise ValueError(f"got {len(plist)} parameter sets for {n_b} states")
    if len({q.n_pipe for q in plist}) != 1:
        raise ValueError("all strings of a batch must have the same n_pipe")
    packed = np.stack([pack(q) for q in plist])
    h = plist[0].time_step if time_step is None else float(time_step)
    n_steps = int(round(t_span / h))
    if n_steps < 1 or abs(n_steps * h - t_span) > 1e-9 * max(t_span, 1.0):
        raise ValueError(f"t_span = {t_span} s must be a positive whole number of time steps ({h} s)")
    if ctrls is None:
        ctrls = np.stack([controls(q) for q in plist])
    ctrls = np.ascontiguousarray(ctrls, dtype=np.float64)
    modes = np.full(n_b, -1, dtype=np.int64) if modes is None else np.array(modes, dtype=np.int64, copy=True)
    stats = np.zeros((n_b, 3))
    batch_kernel(n_b, plist[0].n_disks, lanes)(states, modes, packed, ctrls, h, n_steps, stats)
    return states, modes, stats


def sample_batch(
    params: Sequence[ModelParams],
    states: np.ndarray,
    modes: np.ndarray,
    ctrls: np.ndarray,
    wob_series: np.ndarray,
    steps_per_sample: int,
    time_step: float,
    columns: Sequence[int],
) -> np.ndarray:
    """Advance a batch sample by sample, with a WOB series, and return chosen state entries before each sample.

    ``wob_series (B, n)`` sets each string's WOB for each sample's ``steps_per_sample``
    steps of ``time_step`` (a measured WOB replayed into a free run; a constant WOB is a
    constant row); ``states``, ``modes`` and ``ctrls`` advance in place. Returns the
    ``columns`` (:class:`StateIndex` entries) of each string before each sample's steps,
    shape ``(B, n, len(columns))``: the numbers a loop of :func:`simulate_batch` calls of one
    sample each would give, in one compiled call.
    """
    plist = list(params)
    packed = np.stack([pack(q) for q in plist])
    cols = np.asarray(columns, dtype=np.int64)
    series = np.ascontiguousarray(wob_series, dtype=np.float64)
    samples = np.empty((len(plist), series.shape[1], len(cols)))
    stats = np.zeros((len(plist), 3))
    sampled_batch_kernel(plist[0].n_disks)(states, modes, packed, ctrls, time_step, steps_per_sample, stats, cols,
                                           samples, series)  # fmt: skip
    return samples
