"""The wave tier's environments: a field well on the distributed torsional model.

``drill_env/DrillStringWave-v0`` puts the agent on a well of :mod:`drill_env.well` solved by
:mod:`drill_env.dynamics.wave`: torsional waves along the pipe, side friction cell by cell
along the well's path, the bit off bottom (the shipped default) or on bottom. Two modes,
fixed per config:

* ``torque``: the agent is the top drive's controller, as SoftTorque and Z-Torque are: its
  action sets the drive torque, held over the control period;
* ``setpoint``: the agent sets the rpm setpoint of the rig's stiff PI (the industrial
  benchmark's gains, inside every solver step), as an advisory system would.

On bottom each mode adds the WOB. The observation is what a rig logs at the surface by
default: the top drive's speed and the pipe's torque at the surface, averaged over the
control period, with noise and a delay; ``downhole=True`` adds the bit speed as an MWD tool
sends it (sampled every ``downhole_period``, ``downhole_delay`` late). The reward and the
success rule are the lumped tier's (:mod:`drill_env.envs.reward`); off bottom the WOB and
ROP terms drop out.

One engine, :class:`WaveStringBatch`, over a :class:`~drill_env.dynamics.wave.WellBatch`;
the single env is its one-well case and the native vector env its ``num_envs`` case.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode
from gymnasium.vector.utils import batch_space

from drill_env.dynamics import wave
from drill_env.dynamics.kernels import wave as WK
from drill_env.envs.config import SUCCESS_SPEED_TOL, SUCCESS_WOB_TOL, RewardWeights
from drill_env.envs.reward import TERM_KEYS
from drill_env.envs.vector import DrillStringVectorEnv
from drill_env.envs.wave_step import wave_commands, wave_observe, wave_outcome, wave_readings
from drill_env.well import Well, well

__all__ = [
    "WaveEnvConfig",
    "WaveStringBatch",
    "DrillStringWaveEnv",
    "DrillStringWaveVectorEnv",
    "WAVE_SPREADS",
    "WAVE_DRIVES",
    "plant_changes",
    "draw_drift",
]

WAVE_MODES = ("torque", "setpoint")
WAVE_STARTS = ("stick-slip", "rotation", "random")
WAVE_DRIVES = wave.TOP_DRIVES
"""The industrial top-drive controllers a setpoint-mode env can run, by name."""
WAVE_SPREADS = {
    "mismatch": {"friction": 0.2, "stiffness": 0.1, "mud_damping": 0.5},
}
"""Relative half-widths of the plant drawn per episode: the side-friction factors, the pipe's
shear modulus (its stiffness, and so its wave speed), the mud's drag."""


@dataclass(frozen=True)
class WaveEnvConfig:
    """Everything a wave-tier env needs besides its random state."""

    well: str = "well-a"
    """A shipped well (``well-a``, ``well-c``) or a well YAML."""
    well_changes: dict[str, Any] = field(default_factory=dict)
    """Well fields changed from the file (``{"wob": 100e3}`` puts the bit on bottom)."""
    rpm: float | None = 40.0
    rpm_range: tuple[float, float] | None = (25.0, 45.0)
    """Each episode's target speed drawn uniformly in this band (rpm; ``None``: always ``rpm``), in training and in
    the benchmark's starts: Well A's stiff PI sticks and slips across it at every friction factor of its map."""
    """The target speed (rpm; ``None``: the well file's); at 40 rpm the stiff PI keeps both wells in stick-slip."""
    mode: str = "setpoint"
    drive: str = "stiff"
    """Setpoint mode: the controller inside the top drive whose setpoint the agent sets: ``stiff`` (the rig's stiff PI),
    ``soft-torque`` or ``z-torque``, each tuned by its published rule (:mod:`drill_env.dynamics.wave`)."""
    control_period: float = 0.1
    episode_seconds: float = 60.0
    cell_size: float | None = None
    torque_span: float = 1.0
    """Torque mode: the torque is ``T_ref (1 + torque_span u)``, ``T_ref`` steady rotation's at the target."""
    speed_span: float = 0.6
    """Setpoint mode: the setpoint is ``w* (1 + speed_span u)``."""
    wob_span: float = 20e3
    wob_lag: float = 1.0
    wob_rate_limit: float = 5000.0
    action_exponent: float = 1.0
    measurement_delay: float = 0.1
    """Delay of the surface readings (s; whole control periods)."""
    speed_noise_std: float = 0.02
    torque_noise_std: float = 50.0
    wob_noise_std: float = 200.0
    downhole: bool = False
    downhole_period: float = 5.0
    downhole_delay: float = 10.0
    start: str = "random"
    """``stick-slip`` (the stiff PI's own motion, a random phase), ``rotation`` (steady), ``random`` (half each)."""
    warmup_seconds: float = 60.0
    """How long the stiff PI runs a plant from rest to reach its stick-slip start."""
    plant_spread: str | dict[str, float] | None = None
    drift_probability: float = 0.0
    speed_bound: float = 40.0
    success_tail_seconds: float = 20.0
    reward: RewardWeights = field(default_factory=RewardWeights)

    def __post_init__(self) -> None:
        if self.mode not in WAVE_MODES:
            raise ValueError(f"mode = {self.mode!r} is not allowed: one of {WAVE_MODES}")
        if self.drive not in WAVE_DRIVES:
            raise ValueError(f"drive = {self.drive!r} is not allowed: one of {tuple(WAVE_DRIVES)}")
        if self.start not in WAVE_STARTS:
            raise ValueError(f"start = {self.start!r} is not allowed: one of {WAVE_STARTS}")
        for name, hi in (
            ("control_period", 10.0),
            ("episode_seconds", 86400.0),
            ("torque_span", 10.0),
            ("speed_span", 1.0),
            ("wob_span", 1e7),
            ("wob_lag", 3600.0),
            ("wob_rate_limit", 1e7),
            ("speed_bound", 1e3),
            ("success_tail_seconds", 86400.0),
            ("downhole_period", 3600.0),
            ("warmup_seconds", 3600.0),
        ):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and 0 < v <= hi):
                raise ValueError(f"{name} = {v!r} is out of range: allowed (0, {hi:g}]")
        for name in ("measurement_delay", "downhole_delay", "speed_noise_std", "torque_noise_std", "wob_noise_std"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise ValueError(f"{name} = {v!r} must be finite and >= 0")
        if self.rpm_range is not None:
            lo, hi = (float(v) for v in self.rpm_range)
            if not (0 < lo <= hi <= 400):
                raise ValueError(f"rpm_range = {self.rpm_range!r} must be (lo, hi) with 0 < lo <= hi <= 400 rpm")
            object.__setattr__(self, "rpm_range", (lo, hi))
        if not (1.0 <= self.action_exponent <= 5.0):
            raise ValueError(f"action_exponent = {self.action_exponent!r} is out of range: allowed [1, 5]")
        if not 0.0 <= self.drift_probability <= 1.0:
            raise ValueError(f"drift_probability = {self.drift_probability!r} is out of range: allowed [0, 1]")
        if isinstance(self.plant_spread, str):
            if self.plant_spread not in WAVE_SPREADS:
                raise ValueError(
                    f"plant_spread = {self.plant_spread!r} is unknown: one of {sorted(WAVE_SPREADS)} or a dict"
                )
            object.__setattr__(self, "plant_spread", dict(WAVE_SPREADS[self.plant_spread]))
        if isinstance(self.plant_spread, dict):
            for k, v in self.plant_spread.items():
                if k not in WAVE_SPREADS["mismatch"] or not (0 <= v < 1):
                    raise ValueError(
                        f"plant_spread[{k!r}] = {v!r}: allowed keys {sorted(WAVE_SPREADS['mismatch'])}, "
                        "widths in [0, 1)"
                    )
        self.nominal_well()  # the well file and its changes are checked here

    def nominal_well(self) -> Well:
        """The well as the config names it (read once)."""
        cached = self.__dict__.get("_well")
        if cached is None:
            w = well(self.well)
            changes = {**self.well_changes, **({"rpm": self.rpm} if self.rpm is not None else {})}
            cached = w.replace(**changes) if changes else w
            object.__setattr__(self, "_well", cached)
        return cached

    @property
    def on_bottom(self) -> bool:
        """Whether the bit is on bottom (the action and observation then carry the WOB)."""
        return self.nominal_well().on_bottom

    @property
    def action_dim(self) -> int:
        """1 off bottom (the drive), 2 on bottom (the drive and the WOB)."""
        return 2 if self.on_bottom else 1

    @property
    def max_episode_steps(self) -> int:
        """Control steps per episode."""
        return int(round(self.episode_seconds / self.control_period))

    @property
    def delay_steps(self) -> int:
        """Measurement delay in whole control periods."""
        return int(round(self.measurement_delay / self.control_period))

    def replace(self, **changes: Any) -> WaveEnvConfig:
        """Copy with changes (validated)."""
        return dataclasses.replace(self, **changes)

    @staticmethod
    def evaluation_settings() -> dict[str, Any]:
        """The settings a training run's evaluation env takes: the benchmark's starts, in stick-slip."""
        return {"start": "stick-slip"}


OBS_NAMES = ("top_speed", "surface_torque", "bit_speed_target", "prev_drive")
OBS_SOURCES = {
    "top_speed": 0,
    "surface_torque": 1,
    "wob_measured": 2,
    "bit_speed_target": 3,
    "wob_target": 4,
    "prev_drive": 5,
    "prev_wob": 6,
    "bit_speed_mwd": 7,
}
"""Each observation's column in the engine's table: the oldest readings, targets, last action, the MWD's speed."""


def observation_names(cfg: WaveEnvConfig) -> list[str]:
    """The observation's entries, in order."""
    names = list(OBS_NAMES)
    if cfg.on_bottom:
        names += ["wob_measured", "wob_target", "prev_wob"]
    if cfg.downhole:
        names += ["bit_speed_mwd"]
    return names


def draw_drift(rng: np.random.Generator, episode_seconds: float) -> dict[str, float]:
    """A new formation mid-episode: the side friction scaled by 0.8-1.25 from 30-60 % of the episode on."""
    return {
        "friction_time": float(rng.uniform(0.3, 0.6) * episode_seconds),
        "friction_scale": float(rng.uniform(0.8, 1.25)),
    }


def plant_changes(base: Well, spread: dict[str, float], rng: np.random.Generator) -> dict[str, Any]:
    """Well fields of a plant about ``base`` (a reset option ``plant``): each factor uniform in ``1 +- width``."""
    changes: dict[str, Any] = {}
    if spread.get("friction"):
        f = 1.0 + rng.uniform(-1, 1) * spread["friction"]
        changes.update(
            {k: getattr(base, k) * f for k in ("cased_static", "cased_kinetic", "open_static", "open_kinetic")}
        )
    if spread.get("stiffness"):
        g = 1.0 + rng.uniform(-1, 1) * spread["stiffness"]
        changes["sections"] = tuple(dataclasses.replace(s, shear_modulus=s.shear_modulus * g) for s in base.sections)
    if spread.get("mud_damping"):
        changes["mud_damping"] = base.mud_damping * (1.0 + rng.uniform(-1, 1) * spread["mud_damping"])
    return changes


_LEDGER = [WK.WT_ANGLE, WK.WT_BIT_ANGLE, WK.WT_BIT_STUCK, WK.WT_TORQUE_INT]
"""The top-drive state's running integrals a control step differences: angles, the bit's stuck time, torque."""


def _hand_over(state: wave.WaveState, after: wave.TopDrive) -> wave.WaveState:
    """``state`` with the drive's own state set so that ``after`` starts with the torque the state's drive last gave.

    The stick-slip starts come from the stiff PI; another controller takes over bumplessly
    (its integral set to carry the same torque), with its torque low-pass at the pipe's torque.
    """
    st = state.copy()
    top = st.top
    torque = top[WK.WT_TORQUE]
    top[WK.WT_LP] = st.torque()[0]
    error = after.setpoint - st.speed[0]
    top[WK.WT_INT] = (torque - after.feed_forward - after.kp * error) / after.ki if after.ki > 0 else 0.0
    return st


class WaveStringBatch:
    """The wave tier's engine: ``n`` wells, their drives and sensors, stepped a control period at a time."""

    def __init__(self, cfg: WaveEnvConfig, n: int) -> None:
        self.cfg = cfg
        self.n = int(n)
        self.well = cfg.nominal_well()
        self.grid = wave.discretise(self.well, cfg.cell_size)
        self.target_speed = np.full(self.n, self.well.speed_setpoint)
        self.target_wob = np.full(self.n, self.well.wob)
        self.steady_torque = float(wave.rotating_state(self.grid, self.well.speed_setpoint).torque()[0])
        self.ref_torque = np.full(self.n, self.steady_torque)  # torque mode's T_ref: steady rotation at the target
        self.batch = wave.WellBatch(
            [self.grid] * self.n, [self._drive(self.well, self.well.speed_setpoint, self.steady_torque)] * self.n
        )
        self.rngs = [np.random.default_rng(0) for _ in range(self.n)]
        self.steps = np.zeros(self.n, dtype=np.int64)
        self.names = observation_names(cfg)
        self.prev_action = np.zeros((self.n, cfg.action_dim))
        self.wob = np.full(self.n, self.well.wob)
        self.clipped = np.zeros(self.n)
        depth = cfg.delay_steps + 1
        self.history = np.zeros((self.n, depth, 3))  # top speed, surface torque, WOB readings
        self.mwd = np.zeros(self.n)
        self.mwd_queue: list[list[tuple[float, float]]] = [[] for _ in range(self.n)]
        self.drift: list[dict[str, float] | None] = [None] * self.n
        self.start_attractor = np.array(["S2"] * self.n, dtype=object)
        self.modes = np.ones(self.n, dtype=np.int64)
        self._obs = np.zeros((self.n, len(self.names)), dtype=np.float32)
        self._obs_f64 = np.zeros((self.n, len(self.names)))
        self._noise_std = np.array([cfg.speed_noise_std, cfg.torque_noise_std, cfg.wob_noise_std])
        self._table = np.zeros((self.n, len(OBS_SOURCES)))
        t_max = self.well.top_drive_torque_max
        low = {
            "top_speed": -cfg.speed_bound,
            "surface_torque": -t_max,
            "bit_speed_target": 0.0,
            "prev_drive": -1.0,
            "wob_measured": 0.0,
            "wob_target": 0.0,
            "prev_wob": -1.0,
            "bit_speed_mwd": -cfg.speed_bound,
        }
        high = {
            "top_speed": cfg.speed_bound,
            "surface_torque": t_max,
            "bit_speed_target": cfg.speed_bound,
            "prev_drive": 1.0,
            "wob_measured": 2 * (self.well.wob + cfg.wob_span),
            "wob_target": 2 * (self.well.wob + cfg.wob_span),
            "prev_wob": 1.0,
            "bit_speed_mwd": cfg.speed_bound,
        }
        self.obs_low = np.array([low[k] for k in self.names], dtype=np.float32)
        self.obs_high = np.array([high[k] for k in self.names], dtype=np.float32)
        self._cycles: dict[float, list[wave.WaveState]] = {}
        self._last = np.zeros((self.n, 4))  # angles, stuck time and torque integral at the last step
        w = cfg.reward
        self._weights = np.array(
            [
                -w.stick,
                -w.wob_tracking,
                -w.bit_speed_tracking,
                w.rop,
                -w.effort,
                w.on_target,
                SUCCESS_WOB_TOL,
                SUCCESS_SPEED_TOL,
            ]
        )
        self._obs_source = np.array([OBS_SOURCES[k] for k in self.names])
        # views and constants the compiled step reads (the batch's arrays are written in place)
        self._drives, self._bits, self._tops = self.batch.drives(), self.batch.bits(), self.batch.tops()
        self._lane_dt = self.batch.lane_values(self.batch.dt)
        self._ledger = np.array(_LEDGER, dtype=np.int64)
        self._all_active = np.ones(self.n, dtype=bool)
        self._noise = np.zeros((self.n, 3))
        self._wob_decay = math.exp(-cfg.control_period / cfg.wob_lag)
        self._drifting = False  # whether any well has a drift scheduled (reset_index sets it)

    # -- drives and starts ----------------------------------------------------------------
    def _drive(self, w: Well, speed: float, torque: float) -> wave.TopDrive:
        """The drive law the kernel runs: the config's controller (setpoint mode) or a torque command (torque mode)."""
        if self.cfg.mode == "setpoint":
            return WAVE_DRIVES[self.cfg.drive](w, speed)
        return wave.TopDrive("agent torque", speed, feed_forward=torque)

    def _stick_slip_state(self, grid: wave.WellGrid, speed: float, rng: np.random.Generator) -> wave.WaveState:
        """The stiff PI's own motion at ``speed`` after the warm-up, at a random phase.

        The nominal plant's come from a cached run per target (to 0.1 rad/s): 40 phases over 10 s.
        """
        cfg = self.cfg
        extra = rng.uniform(0.0, 10.0)
        if grid is not self.grid:
            stiff = wave.stiff_pi(grid.well, speed)
            return wave.simulate_well(grid, cfg.warmup_seconds + extra, stiff).state
        key = round(speed, 1)
        if key not in self._cycles:
            stiff = wave.stiff_pi(grid.well, key)
            states, st = [], wave.simulate_well(grid, cfg.warmup_seconds, stiff).state
            for _ in range(40):
                st = wave.simulate_well(grid, 0.25, stiff, state=st).state
                states.append(st)
            self._cycles[key] = states
        cycle = self._cycles[key]
        return cycle[min(int(extra / 0.25), len(cycle) - 1)].copy()

    def reset_index(self, i: int, rng: np.random.Generator, options: dict[str, Any] | None) -> None:
        """Start well ``i`` afresh, all randomness from ``rng``; options: ``start``, ``plant``, ``drift``."""
        options = dict(options or {})
        unknown = set(options) - {"start", "plant", "drift", "rpm"}
        if unknown:
            raise ValueError(f"reset options {sorted(unknown)} are unknown: allowed start, plant, drift, rpm")
        start = options.get("start", self.cfg.start)
        if start not in WAVE_STARTS:
            raise ValueError(f"options['start'] = {start!r} is not allowed: one of {WAVE_STARTS}")
        self.rngs[i] = rng
        rpm = options.get("rpm")
        if rpm is None:
            rpm = rng.uniform(*self.cfg.rpm_range) if self.cfg.rpm_range is not None else self.well.rpm
        if not (isinstance(rpm, (int, float)) and 0 < rpm <= 400):
            raise ValueError(f"options['rpm'] = {rpm!r} is out of range: allowed (0, 400] rpm")
        speed = float(rpm) * 2.0 * math.pi / 60.0
        if start == "random":
            start = "stick-slip" if rng.uniform() < 0.5 else "rotation"
        plant = self.well
        if options.get("plant"):
            plant = self.well.replace(**options["plant"])
        elif self.cfg.plant_spread:
            plant = self.well.replace(**plant_changes(self.well, self.cfg.plant_spread, rng))
        grid = self.grid if plant is self.well else wave.discretise(plant, self.cfg.cell_size)
        drift = options.get("drift")
        if drift is None and self.cfg.drift_probability > 0 and rng.uniform() < self.cfg.drift_probability:
            drift = draw_drift(rng, self.cfg.episode_seconds)
        self.drift[i] = dict(drift) if drift else None
        self._drifting = any(d is not None for d in self.drift)
        # the references are the model's (the nominal well at this target), whatever the plant
        self.target_speed[i] = speed
        self.ref_torque[i] = float(wave.rotating_state(self.grid, speed).torque()[0])
        drive = self._drive(plant, speed, self.ref_torque[i])
        if start == "rotation":
            state = wave.rotating_state(grid, speed, drive)
        else:
            state = _hand_over(self._stick_slip_state(grid, speed, rng), drive)
        self.batch.set_well(i, grid, drive, state)
        self.start_attractor[i] = "S1" if start == "rotation" else "S2"
        self.modes[i] = 1 if state.speed[-1] != 0 else 0
        self.steps[i] = 0
        self.prev_action[i] = 0.0
        self.wob[i] = plant.wob
        self.clipped[i] = 0.0
        top = state.top
        reading = (state.speed[0], state.torque()[0], plant.wob)
        self.history[i] = reading
        self.mwd[i] = state.speed[-1]
        self.mwd_queue[i] = []
        self._last[i] = top[_LEDGER]
        self._observe()

    # -- step -------------------------------------------------------------------------------
    def _apply_drift(self, i: int, t: float) -> None:
        """A new formation: from ``friction_time`` on, the side friction is ``friction_scale`` times the plant's."""
        d = self.drift[i]
        if d is None or d.get("applied") or t < d["friction_time"]:
            return
        self.batch.scale_side_friction(i, d["friction_scale"])
        d["applied"] = 1.0

    def step(self, actions: np.ndarray, active: np.ndarray | None = None) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """Advance every well (or the ``active`` ones) by one control period: rewards and per-well info arrays.

        The arithmetic around the solver is compiled (:mod:`drill_env.envs.wave_step`); the
        drift schedule, the sensors' noise and the MWD's queue are drawn here, per well.
        """
        cfg = self.cfg
        a_in = np.asarray(actions, dtype=np.float64).reshape(self.n, cfg.action_dim)
        if not np.isfinite(a_in).all():
            raise ValueError("actions must be finite")
        act = self._all_active if active is None else np.asarray(active, dtype=bool)
        if self._drifting:
            for i in np.flatnonzero(act):
                if self.drift[i] is not None:
                    self._apply_drift(i, self.steps[i] * cfg.control_period)
        a, command, clipped = wave_commands(
            a_in, act, self.clipped, cfg.action_exponent, cfg.mode == "setpoint", self.target_speed,
            self.ref_torque, cfg.speed_span, cfg.torque_span, self.well.top_drive_torque_max, self._drives,
            WK.WD_WSP if cfg.mode == "setpoint" else WK.WD_TFF, cfg.on_bottom, self.target_wob, cfg.wob_span,
            self._wob_decay, cfg.wob_rate_limit * cfg.control_period, self.wob, self._bits, WK.WB_WOB,
        )  # fmt: skip
        self._advance(np.where(act, cfg.control_period, 0.0))
        rewards, terms, top_speed, bit_speed, stick, torque, _ = wave_outcome(
            self._tops, self._ledger, self._last, act, cfg.control_period, self._weights, self.wob,
            self.target_wob, self.target_speed, a, self.prev_action,
        )  # fmt: skip
        info = dict(zip(TERM_KEYS, terms.T.copy()))
        info["friction_scale"] = np.array(
            [dr["friction_scale"] if dr is not None and dr.get("applied") else 1.0 for dr in self.drift]
        )
        self._read(act, top_speed, torque, bit_speed)
        self.prev_action[act] = a[act]
        self.steps[act] += 1
        self._observe()
        info["stick_fraction"] = stick
        info["mean_bit_speed"] = bit_speed
        info["wob"] = self.wob.copy()
        info["wob_target"] = self.target_wob.copy()
        info["bit_speed_target"] = self.target_speed.copy()
        info["drive_command"] = command
        info["action_clipped"] = clipped.astype(float)
        info["clipped_actions"] = self.clipped.copy()
        info["stuck"] = (self._bit_speeds() == 0.0).astype(float)
        info["top_speed"] = top_speed
        info["surface_torque"] = torque
        return rewards, info

    def _bit_speeds(self) -> np.ndarray:
        return self.batch.speed[:, -1, :].reshape(-1)[: self.n]

    def _advance(self, durations: np.ndarray) -> None:
        """Each well by its own duration (0 keeps it still)."""
        self.batch.run(np.round(durations / self._lane_dt).astype(np.int64))

    def _read(self, act: np.ndarray, top_speed: np.ndarray, torque: np.ndarray, bit_speed: np.ndarray) -> None:
        """Sensor readings with noise (each well's own generator) into the delay ring, and the MWD's sample queue."""
        cfg = self.cfg
        noise = self._noise
        for i in np.flatnonzero(act):
            noise[i] = self.rngs[i].standard_normal(3) * self._noise_std
        wave_readings(self.history, act, top_speed, torque, self.wob, noise)
        if cfg.downhole:
            for i in np.flatnonzero(act):
                t = self.steps[i] * cfg.control_period
                if t % cfg.downhole_period < cfg.control_period - 1e-9:  # the tool samples the bit
                    self.mwd_queue[i].append((t + cfg.downhole_delay, bit_speed[i]))
                while self.mwd_queue[i] and self.mwd_queue[i][0][0] <= t + 1e-9:  # and the pulse arrives
                    self.mwd[i] = self.mwd_queue[i].pop(0)[1]

    def _observe(self) -> None:
        """Every observation from the oldest readings in the ring, the targets and the last action."""
        wave_observe(
            self.history, self.target_speed, self.target_wob, self.prev_action, self.mwd, self._table,
            self._obs_source, self.obs_low, self.obs_high, self._obs_f64, self._obs,
        )  # fmt: skip

    # -- what an evaluation asks of the engine (agents.rollout, agents.tiers) -------------
    def evaluation_starts(self, episodes: int, seed: int) -> list[dict[str, Any]]:
        """The benchmark's starts: every episode in the stiff PI's stick-slip, its target across ``rpm_range``.

        The targets are drawn from ``seed`` (the phase from each episode's own generator).
        """
        if self.cfg.rpm_range is None:
            return [{"start": "stick-slip", "rpm": float(self.well.rpm)} for _ in range(episodes)]
        lo, hi = self.cfg.rpm_range
        rng = np.random.default_rng(seed)
        return [{"start": "stick-slip", "rpm": float(lo + (hi - lo) * rng.uniform())} for _ in range(episodes)]

    def tier_options(self, tier: str, start: dict[str, Any], rng: np.random.Generator) -> dict[str, Any]:
        """One episode's reset options of ``tier`` (``window``, ``mismatch``, ``drift``), its draw from ``rng``."""
        if tier == "mismatch":
            return {**start, "plant": plant_changes(self.well, WAVE_SPREADS["mismatch"], rng)}
        if tier == "drift":
            return {**start, "drift": draw_drift(rng, self.cfg.episode_seconds)}
        return dict(start)

    def trace_channels(self, info: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        """The state-derived rows of an evaluation's trace: top speed, drive power, bit angle (no motor current)."""
        tops = self.batch.tops()
        top = info["top_speed"]
        return {
            "top": top,
            "current": np.zeros(self.n),
            "power": tops[:, WK.WT_TORQUE] * top,
            "bit_angle": tops[:, WK.WT_BIT_ANGLE].copy(),
        }

    def observations(self) -> np.ndarray:
        """All observations, ``(n, obs_dim)``."""
        return self._obs.copy()

    def observation(self, i: int) -> np.ndarray:
        """Observation of well ``i``."""
        return self._obs[i].copy()


def _make_config(config_obj: WaveEnvConfig | None, changes: dict[str, Any]) -> WaveEnvConfig:
    if config_obj is not None:
        return config_obj.replace(**changes) if changes else config_obj
    reward = changes.pop("reward", None)
    if isinstance(reward, dict):
        changes["reward"] = RewardWeights(**reward)
    elif reward is not None:
        changes["reward"] = reward
    known = {f.name for f in dataclasses.fields(WaveEnvConfig)}
    unknown = set(changes) - known
    if unknown:
        raise ValueError(f"unknown wave env setting(s) {sorted(unknown)}; known: {', '.join(sorted(known))}")
    return WaveEnvConfig(**changes)


class DrillStringWaveEnv(gym.Env):
    """
    ## Description

    A field well on the distributed torsional model (:mod:`drill_env.dynamics.wave`):
    torsional waves along the pipe, side friction cell by cell along the well's path from
    soft-string torque and drag, the bit off bottom by default (``well-a``: Aarsnes &
    Shor's Well A, 2500 m with a 60 deg section). Episodes start in the stiff PI's own
    stick-slip (random phase) or in steady rotation; the agent brings the bit to steady
    rotation at the target speed without sticking.

    ## Action Space

    ``Box(-1, 1, (1,))`` off bottom, ``(2,)`` on bottom (the WOB second, ``W* + wob_span u``
    through a lag and a rate limit). With ``u = sign(a) |a|^action_exponent``:
    ``mode="setpoint"`` (default) sets the speed setpoint ``w* (1 + speed_span u)`` of the
    controller inside the drive (``drive``: ``stiff``, the rig's stiff PI, or ``soft-torque``
    or ``z-torque``; holding ``a = 0`` is that controller alone);
    ``mode="torque"`` sets the drive torque ``T_ref (1 + torque_span u)`` (clipped to
    ``[0, T_max]``), ``T_ref`` the torque of steady rotation at the target. Each episode's
    target speed is drawn in ``rpm_range`` (25-45 rpm; ``reset(options={"rpm": 40})`` sets it).

    ## Observation Space

    ``top_speed`` (rad/s) and ``surface_torque`` (N m), means over the control period with
    noise, ``measurement_delay`` late; ``bit_speed_target``; ``prev_drive``; on bottom
    ``wob_measured``, ``wob_target``, ``prev_wob``; with ``downhole=True`` ``bit_speed_mwd``,
    the bit speed sampled every ``downhole_period`` and ``downhole_delay`` late.

    ## Rewards

    The lumped tier's (:mod:`drill_env.envs.reward`), off bottom without its WOB and ROP
    terms. Success, as there: no stick in the episode's last ``success_tail_seconds``,
    mean bit speed within 5 % of the target (and, on bottom, mean WOB within 2 %).

    ## Starting State and tiers

    ``start``: ``stick-slip``, ``rotation`` or ``random`` (default; also a reset option).
    ``plant_spread="mismatch"`` draws the side-friction factors (+-20 %), the pipe's shear
    modulus (+-10 %) and the mud's drag (+-50 %) per episode; ``drift_probability`` scales
    the side friction by 0.8-1.25 at a random time in the episode (``reset(options={"drift":
    {"friction_time": s, "friction_scale": f}})``; ``info["friction_scale"]``).

    ## Episode End

    No termination; the env truncates itself after ``episode_seconds`` (60 s of 0.1 s steps).

    ## Arguments

    ``gym.make("drill_env/DrillStringWave-v0", well="well-c", mode="torque", ...)``: any
    :class:`WaveEnvConfig` field; ``well_changes={"rpm": 40, "wob": 100e3}`` changes the
    well's fields.

    ## Version History

    * v0: initial release.
    """

    metadata = {"render_modes": [], "render_fps": 10}

    def __init__(self, render_mode: str | None = None, config_obj: WaveEnvConfig | None = None, **changes: Any) -> None:
        if render_mode is not None:
            raise ValueError(f"render_mode = {render_mode!r} is not supported: the wave env does not render")
        self.cfg = _make_config(config_obj, changes)
        self.batch = WaveStringBatch(self.cfg, 1)
        self.max_episode_steps = self.cfg.max_episode_steps
        self.action_space = spaces.Box(-1.0, 1.0, (self.cfg.action_dim,), np.float32)
        self.observation_space = spaces.Box(self.batch.obs_low, self.batch.obs_high, dtype=np.float32)
        self.metadata = {**self.metadata, "render_fps": int(round(1.0 / self.cfg.control_period))}

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict]:
        """Start an episode (see Starting State)."""
        super().reset(seed=seed)
        self.batch.reset_index(0, self.np_random, options)
        return self.batch.observation(0), {
            "bit_speed_target": float(self.batch.target_speed[0]),
            "wob_target": float(self.batch.target_wob[0]),
            "attractor": str(self.batch.start_attractor[0]),
            "friction_scale": 1.0,
        }

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict]:
        """Advance one control period."""
        action = np.asarray(action, dtype=np.float64).reshape(-1)
        if action.size != self.cfg.action_dim:
            raise ValueError(f"action must have {self.cfg.action_dim} entries, got {action.size}")
        rewards, info = self.batch.step(action[None, :])
        truncated = bool(self.batch.steps[0] >= self.max_episode_steps)
        return self.batch.observation(0), float(rewards[0]), False, truncated, {k: float(v[0]) for k, v in info.items()}


class DrillStringWaveVectorEnv(DrillStringVectorEnv):
    """``num_envs`` wells in one batch (see :class:`DrillStringWaveEnv`).

    The lumped tier's vector env on the wave engine: next-step autoreset, ``reset(seed=s)``
    seeds env ``i`` with ``s + i``, ``options`` may hold a list per key (one per env) and
    a ``reset_mask``.
    """

    metadata = {"render_modes": [], "autoreset_mode": AutoresetMode.NEXT_STEP, "render_fps": 10}

    def __init__(
        self, num_envs: int = 1, render_mode: str | None = None, config_obj: WaveEnvConfig | None = None, **changes: Any
    ) -> None:
        if render_mode is not None:
            raise ValueError("the vector env does not render")
        self.cfg = _make_config(config_obj, changes)
        self.num_envs = int(num_envs)
        self.batch = WaveStringBatch(self.cfg, self.num_envs)
        self.max_episode_steps = self.cfg.max_episode_steps
        self.single_action_space = spaces.Box(-1.0, 1.0, (self.cfg.action_dim,), np.float32)
        self.single_observation_space = spaces.Box(self.batch.obs_low, self.batch.obs_high, dtype=np.float32)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.metadata = {**self.metadata, "render_fps": int(round(1.0 / self.cfg.control_period))}
        self._autoreset = np.zeros(self.num_envs, dtype=bool)
        self._seeded = False
