"""The environments' engine: a batch of strings stepped by the numba kernel.

:class:`DrillBatch` holds ``n`` strings, each with its own parameters, state, WOB
actuator, sensors and random generator. The single environment is the batch with
``n = 1`` and the vector environment is the batch with ``n = num_envs``, so the two
share every line of physics, sensing and reward and cannot drift apart.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from drill_env.dynamics import kernels as K
from drill_env.dynamics.equilibria import constant_rotation_speed, drive_command_for_rotation
from drill_env.dynamics.model import PARALLEL_FROM, StateIndex, batch_kernel, equilibrium_state, initial_state, pack
from drill_env.dynamics.sensors import edge_count
from drill_env.envs import step_kernel as SK
from drill_env.envs.config import EnvConfig, posterior_draws
from drill_env.envs.observer import OBSERVER_NAMES, BitObserver
from drill_env.envs.tiers import check_drift, draw_drift, draw_plant, friction_scale_at
from drill_env.params import ModelParams
from drill_env.starts import AttractorLibrary, MapStarts, shipped_library, shipped_map_starts

__all__ = ["DrillBatch", "ATTRACTORS", "LEVELS", "RESET_OPTIONS", "observation_names"]

# reset options: a start (wob, attractor, level, region), the model (params), the plant
# around it with the references unchanged (plant), and changes within the episode (drift)
RESET_OPTIONS = ("wob", "attractor", "level", "params", "region", "plant", "drift")

ATTRACTORS = ("S1", "S2", "S3")

# curriculum levels: equally likely components (attractor choices, window fraction
# range of the target WOB); easy = stick-slip just above the window's lower edge (a
# small WOB cut leaves it), hard = permanent sticking deep in the window. Level 3 is
# the evaluation's distribution; level 4 keeps it as half of its episodes, so an agent
# drilled on the hardest starts does not forget stick-slip high in the window.
Component = tuple[tuple[str, ...], tuple[float, float]]
LEVELS: dict[int, tuple[Component, ...]] = {
    0: ((("S2",), (0.05, 0.3)),),
    1: ((("S2",), (0.05, 0.6)),),
    2: ((("S2",), (0.05, 0.95)),),
    3: ((("S2", "S3"), (0.05, 0.95)),),
    4: ((("S3",), (0.5, 0.95)), (("S2", "S3"), (0.05, 0.95))),
}


def observation_names(
    surface_only: bool, twist: bool = False, observer: bool = False, integrals: bool = False
) -> list[str]:
    """Names of the observation entries, in order.

    ``twist``: the encoders' twist reading; ``observer``: the bit observer's two estimates
    (:data:`~drill_env.envs.observer.OBSERVER_NAMES`); ``integrals``: the episode's
    integrals of the relative speed and WOB errors (:data:`ERROR_INTEGRAL_NAMES`), last.
    """
    names = [
        "top_speed",
        "bottom_speed",
        "motor_current",
        "wob_measured",
        "wob_target",
        "bit_speed_target",
        "prev_drive",
        "prev_wob",
    ]
    if twist and not surface_only:
        names.append("shaft_twist")
    if observer:
        names.extend(OBSERVER_NAMES)
    if integrals:
        names.extend(ERROR_INTEGRAL_NAMES)
    return [n for n in names if not (surface_only and n == "bottom_speed")]


ERROR_INTEGRAL_NAMES = ("speed_error_integral", "wob_error_integral")
"""The error integrals' observation entries (``error_integrals=True``): the running integrals over the
episode of ``(w_top - w*) / w*`` and ``(W - W*) / W*`` (seconds), of the readings the observation
holds. A policy without memory cannot remove the offset a plant unlike its model leaves; with
these in its observation it can act on them as a PI controller's integral term does. The speed's
uses the top speed: every observation has it, and its mean equals the bit's wherever the
string's twist stays bounded (success is judged on the bit's)."""

ERROR_INTEGRAL_BOUND = 10.0
"""Each error integral is held within +-this (s: a 5 % error for 200 s): the observation's bound,
and an anti-windup clamp, as a PI controller's integrator has."""

TWIST_BOUND = 200.0
"""Bound of the twist reading in the observation (rad): tens of turns, beyond any string here."""

NOISE_BLOCK = 64
"""Steps of sensor noise drawn per call of a string's generator (see ``DrillBatch._refill_noise``)."""


class DrillBatch:
    """``n`` independent strings under one :class:`EnvConfig`."""

    def __init__(self, cfg: EnvConfig, n: int) -> None:
        if n < 1:
            raise ValueError(f"num_envs = {n} must be >= 1")
        self.cfg = cfg
        self.n = n
        self.index = StateIndex(cfg.model.n_disks)
        self.base = cfg.model.replace(time_step=cfg.time_step)
        self.library: AttractorLibrary | None = shipped_library(cfg.library) if cfg.library else None
        self.map_starts: MapStarts | None = shipped_map_starts(cfg.map_starts) if cfg.map_starts else None
        if self.map_starts is not None and cfg.curriculum_region is not None:
            if cfg.curriculum_region not in self.map_starts.regions:
                raise ValueError(
                    f"curriculum_region = {cfg.curriculum_region!r} is not in the map starts: "
                    f"allowed {', '.join(self.map_starts.names())}"
                )
        self.obs_names = observation_names(cfg.surface_only, cfg.twist_observation, cfg.observer, cfg.error_integrals)
        self.obs_dim = len(self.obs_names)
        self._bounds()
        base_row = pack(self.base)
        self.params: list[ModelParams] = [self.base] * n  # the simulated strings (the plants)
        self.reference: list[ModelParams] = [self.base] * n  # the models the references come from
        self.packed = np.tile(base_row, (n, 1))
        self.states = np.tile(initial_state(self.base), (n, 1))
        self.modes = np.full(n, K.STICK, dtype=np.int64)
        self.ctrls = np.zeros((n, 2))
        self.stats = np.zeros((n, 3))
        self.wob = np.zeros(n)
        self.target_wob = np.zeros(n)
        self.target_speed = np.ones(n)
        self.nominal = np.full(n, cfg.nominal_command)
        self.prev_action = np.zeros((n, 2))
        self.counts = np.zeros((n, 2))
        self.steps = np.zeros(n, dtype=np.int64)
        self.delay = cfg.delay_steps
        self.history = np.zeros((n, self.delay + 1, 5))
        self.rngs: list[np.random.Generator] = [np.random.default_rng(0) for _ in range(n)]
        self.start_attractor = np.full(n, "S3", dtype="<U2")  # the attractor each episode began on
        self.clipped = np.zeros(n, dtype=np.int64)
        self._kernel = batch_kernel(n, cfg.model.n_disks)
        # the compiled control step and its buffers (config packed once, like the model)
        if n >= PARALLEL_FROM:
            self._step_kernel = SK.env_step_parallel4 if cfg.model.n_disks == 4 else SK.env_step_parallel
        else:
            self._step_kernel = SK.env_step4 if cfg.model.n_disks == 4 else SK.env_step
        self._cfg_packed = SK.pack_env_config(cfg, self.base)
        self._obs_codes = np.array([SK.OBS_CODES[k] for k in self.obs_names], dtype=np.int64)
        self._all_rows = np.arange(n, dtype=np.int64)
        # Sensor noise is drawn noise_block steps at a time from each string's generator: one
        # call per block instead of one per step (that loop was two thirds of a 256-env step).
        # The step kernel takes each step's draws from the block. The values are the ones
        # per-step draws give; release_rng() rewinds an unfinished block before the generator
        # is used for anything else, so every seeded stream is unchanged.
        self.noise_block = NOISE_BLOCK  # at most NOISE_BLOCK (the buffer's length)
        self._noise_draws = np.zeros((n, NOISE_BLOCK, 2))
        self._noise_next = np.full(n, NOISE_BLOCK, dtype=np.int64)  # == NOISE_BLOCK: none buffered
        self._noise_from: list[dict[str, Any] | None] = [None] * n  # generator state before the block
        self._noise_due = 0  # steps every block still has (a plain int: the step's only check)
        self._rewards = np.zeros(n)
        self._info = np.zeros((n, len(SK.INFO_KEYS)))
        self._obs = np.zeros((n, self.obs_dim), dtype=np.float32)
        self._actions = np.zeros((n, 2))
        # the kernel's arrays as one tuple, in SK.BUFFERS order (all are updated in place),
        # each named once here: a name the kernels lack, or one they take and this lacks, fails
        arrays = {
            "actions": self._actions, "noise_draws": self._noise_draws, "noise_next": self._noise_next,
            "cfg": self._cfg_packed, "states": self.states, "modes": self.modes, "packed": self.packed,
            "ctrls": self.ctrls, "stats": self.stats, "wob": self.wob, "target_wob": self.target_wob,
            "target_speed": self.target_speed, "nominal": self.nominal, "prev_action": self.prev_action,
            "steps": self.steps, "clipped_count": self.clipped, "counts": self.counts, "history": self.history,
            "obs_codes": self._obs_codes, "obs_low": self.obs_low, "obs_high": self.obs_high,
            "rewards": self._rewards, "info": self._info, "obs": self._obs,
        }  # fmt: skip
        if set(arrays) != set(SK.BUFFERS):
            raise RuntimeError(f"the env's arrays {sorted(arrays)} are not the step kernel's {sorted(SK.BUFFERS)}")
        self._bufs = tuple(arrays[name] for name in SK.BUFFERS)
        # drift within an episode (reset option 'drift'): per-string schedule and state
        self.friction_scale = np.ones(n)
        self.drift: list[dict[str, float] | None] = [None] * n
        self._drifting = np.zeros(n, dtype=bool)
        self._friction0 = np.zeros((n, 2))
        # domain randomisation over a calibration's posterior: one draw per episode
        self.posterior = posterior_draws(cfg.posterior, cfg.posterior_split) if cfg.posterior else []
        self.observer = BitObserver(self) if cfg.observer else None
        # the error integrals' state and the observation columns they read and write
        self.error_integrals = np.zeros((n, 2))
        if cfg.error_integrals:
            names = self.obs_names
            self._integral_cols = (  # (the readings: top speed, WOB), (their integrals)
                [names.index("top_speed"), names.index("wob_measured")],
                [names.index(n) for n in ERROR_INTEGRAL_NAMES],
            )

    # -- spaces ------------------------------------------------------------------------
    def _bounds(self) -> None:
        c = self.cfg
        s, i, w = c.speed_bound, c.current_bound, c.wob_max
        table = {
            "top_speed": (-s, s),
            "bottom_speed": (-s, s),
            "motor_current": (-i, i) if self.base.drive == "dc_motor" else (-1.0, 1.0),
            "wob_measured": (0.0, w),
            "wob_target": (0.0, w),
            "bit_speed_target": (0.0, s),
            "prev_drive": (-1.0, 1.0),
            "prev_wob": (-1.0, 1.0),
            "shaft_twist": (-TWIST_BOUND, TWIST_BOUND),
            "bit_speed_estimate": (-s, s),
            "twist_estimate": (-TWIST_BOUND, TWIST_BOUND),
            "speed_error_integral": (-ERROR_INTEGRAL_BOUND, ERROR_INTEGRAL_BOUND),
            "wob_error_integral": (-ERROR_INTEGRAL_BOUND, ERROR_INTEGRAL_BOUND),
        }
        self.obs_low = np.array([table[k][0] for k in self.obs_names], dtype=np.float32)
        self.obs_high = np.array([table[k][1] for k in self.obs_names], dtype=np.float32)

    # -- reset -------------------------------------------------------------------------
    def reset_index(self, i: int, rng: np.random.Generator, options: dict[str, Any] | None) -> None:
        """Start string ``i`` afresh; all randomness from ``rng`` (kept for its steps).

        In four parts, in the order they draw from ``rng``: the options checked (before
        anything of string ``i`` changes), the start (level, attractor, WOB), the plant
        (posterior draw, randomisation, mismatch, drift) and the state placed on its start.
        """
        self.release_rng(i)
        options, drift, draw_a_drift, plant, region = self._checked_options(options)
        self.rngs[i] = rng
        attractor, wob, region_start = self._draw_start(rng, options, region)
        self._draw_plant(i, rng, options, wob, plant, region_start, drift, draw_a_drift)
        lib = self.library
        if region_start is not None:
            z, mode = region_start[2], region_start[3]
        elif lib is not None:
            z, mode = lib.sample(rng, lib.nearest(wob), attractor)
        else:
            z, mode = self._fallback_state(attractor, self.params[i], wob)
        self.states[i] = z
        self.modes[i] = mode
        self.start_attractor[i] = attractor
        self.wob[i] = wob
        self.prev_action[i] = 0.0
        self.steps[i] = 0
        self.clipped[i] = 0
        self._reset_sensors(i)

    def _checked_options(
        self, options: dict[str, Any] | None
    ) -> tuple[dict[str, Any], dict[str, Any] | None, bool, dict[str, Any] | None, str | None]:
        """The reset options checked: (options, the drift asked for, whether to draw one, the plant, the region)."""
        options = dict(options or {})
        unknown = set(options) - set(RESET_OPTIONS)
        if unknown:
            raise ValueError(f"unknown reset option(s) {sorted(unknown)}; allowed: {', '.join(RESET_OPTIONS)}")
        drift = check_drift(options["drift"], self.cfg.wob_max) if options.get("drift") is not None else None
        draw_a_drift = drift is None and "drift" not in options and self.cfg.drift_probability > 0.0
        plant = options.get("plant")
        if plant is not None and (not isinstance(plant, dict) or {"n_pipe", "drive", "wob"} & set(plant)):
            # checked before anything of string i changes, like the other options
            raise ValueError("plant must be a mapping of model fields other than n_pipe, drive and wob")
        region = options.get("region", self.cfg.curriculum_region if "wob" not in options else None)
        if region is not None:
            if "wob" in options:
                raise ValueError("reset options 'region' and 'wob' exclude each other (the region draws the WOB)")
            if self.map_starts is None:
                raise ValueError(f"region = {region!r} needs map_starts in the env config (e.g. 'field-dc-motor')")
            if region not in self.map_starts.regions:
                raise ValueError(
                    f"region = {region!r} is not in the map starts: allowed {', '.join(self.map_starts.names())}"
                )
        return options, drift, draw_a_drift, plant, region

    def _draw_start(
        self, rng: np.random.Generator, options: dict[str, Any], region: str | None
    ) -> tuple[str, float, Any]:
        """The episode's start: (attractor, target WOB, the map point drawn in ``region`` or None)."""
        level = options.get("level", self.cfg.curriculum_level)
        if level not in LEVELS:
            raise ValueError(f"level = {level!r} is out of range: allowed 0..{max(LEVELS)}")
        components = LEVELS[int(level)]
        # draw a component only where there is a choice, so single-component levels keep their random stream
        choices, (f_lo, f_hi) = components[int(rng.integers(len(components)))] if len(components) > 1 else components[0]
        attractor = options.get("attractor")
        if attractor is None:
            attractor = choices[int(rng.integers(len(choices)))]
        elif attractor == "random":
            attractor = ATTRACTORS[int(rng.integers(3))]
        elif attractor not in ATTRACTORS:
            raise ValueError(f"attractor = {attractor!r} is not allowed: one of 'S1', 'S2', 'S3', 'random'")
        lib = self.library
        region_start = None
        if region is not None:
            assert self.map_starts is not None
            region_start = self.map_starts.draw(rng, region, attractor)
            wob = region_start[0]
        elif "wob" in options:
            wob = float(options["wob"])
            if not (math.isfinite(wob) and 0 < wob <= self.cfg.wob_max):
                raise ValueError(f"wob = {wob} N is out of range: allowed (0, {self.cfg.wob_max:g}] N")
        elif lib is not None:
            lo, hi = lib.window
            wob = lo + (hi - lo) * rng.uniform(f_lo, f_hi)
        elif self.cfg.wob_levels:
            # No window (the rig): curriculum level k draws among the first k + 1 WOB levels,
            # so from level 2 on (the evaluation's level 3 included) every friction level
            # comes up. One WOB per curriculum level made a policy forget the level before.
            levels = self.cfg.wob_levels
            reachable = min(int(level) + 1, len(levels))
            wob = levels[int(rng.integers(reachable))] if reachable > 1 else levels[0]
        else:
            wob = self.base.wob
        return attractor, wob, region_start

    def _draw_plant(
        self,
        i: int,
        rng: np.random.Generator,
        options: dict[str, Any],
        wob: float,
        plant: dict[str, Any] | None,
        region_start: Any,
        drift: dict[str, Any] | None,
        draw_a_drift: bool,
    ) -> None:
        """String ``i``'s reference model and plant at ``wob``, its references and its drift."""
        params = self._randomised(options.get("params"), rng).replace(wob=wob)
        if region_start is not None:
            # the drive setting is part of the drawn map point
            field_name = "voltage" if params.drive == "dc_motor" else "torque"
            params = params.replace(**{field_name: region_start[1]})
        self.reference[i] = params
        # the plant: the model itself, or a mismatched string around it (references unchanged)
        if plant is None and self.cfg.plant_spread:
            plant = draw_plant(params, self.cfg.plant_spread, rng)
        if plant:
            self.params[i] = params.replace(**plant)
        else:
            self.params[i] = params
        if self.params[i].n_disks != self.base.n_disks:
            # a stiffness drawn past rigid_joint_ratio would merge or split bodies: another state layout
            raise ValueError(
                f"the drawn plant has {self.params[i].n_disks} bodies, the env's model {self.base.n_disks} "
                f"(rigid_joint_ratio = {self.base.rigid_joint_ratio:g}): keep the randomised stiffnesses on one "
                "side of that ratio"
            )
        self.packed[i] = pack(self.params[i])
        self.target_wob[i] = wob
        self._set_references(i, wob, None if region_start is None else region_start[1])
        if draw_a_drift and rng.uniform() < self.cfg.drift_probability:
            # training on changes within episodes: the evaluation tier's distribution, from this env's stream
            drift = draw_drift(rng, self.drift_window(), self.cfg.episode_seconds, wob)
        self._start_drift(i, drift)

    def _set_references(self, i: int, wob: float, command: float | None = None) -> None:
        """Target bit speed and nominal drive of string ``i`` at target ``wob``, from its reference model.

        ``command`` is a map start's drive setting: the target is the rotation it holds.
        """
        ref = self.reference[i]
        if command is not None:
            self.nominal[i] = command
            self.target_speed[i] = constant_rotation_speed(ref, wob, command)
        elif self.cfg.target_speed is not None:
            # the episode's nominal drive is the one that holds the target speed at this WOB
            self.target_speed[i] = self.cfg.target_speed
            self.nominal[i] = drive_command_for_rotation(ref, wob, self.cfg.target_speed)
        else:
            self.nominal[i] = self.cfg.nominal_command
            self.target_speed[i] = constant_rotation_speed(ref, wob, self.cfg.nominal_command)

    def drift_window(self) -> tuple[float, float]:
        """The WOB band drift setpoints are drawn in: the library's window, else the config's WOB levels."""
        if self.library is not None:
            return self.library.window
        levels = self.cfg.wob_levels or (self.base.wob,)
        return min(levels), max(levels)

    def _start_drift(self, i: int, drift: dict[str, float] | None) -> None:
        self.drift[i] = None if drift is None else {**drift, "wob_moved": False}
        self._drifting[i] = drift is not None
        self.friction_scale[i] = 1.0
        self._friction0[i] = self.packed[i, K.P_MUC], self.packed[i, K.P_MUS]

    def _apply_drift(self, rows: np.ndarray) -> None:
        """Before a step: the rock's friction factor now, and the setpoint move when it is due."""
        for i in rows.tolist():
            d = self.drift[i]
            if d is None:
                continue
            t = self.steps[i] * self.cfg.control_period
            f = friction_scale_at(t, d["friction_time"], d["friction_ramp"], d["friction_scale"])
            self.friction_scale[i] = f
            self.packed[i, K.P_MUC] = self._friction0[i, 0] * f
            self.packed[i, K.P_MUS] = self._friction0[i, 1] * f
            if not d["wob_moved"] and t >= d["wob_time"]:
                d["wob_moved"] = True
                self.target_wob[i] = d["wob"]
                self._set_references(i, d["wob"])

    def _fallback_state(self, attractor: str, params: ModelParams, wob: float) -> tuple[np.ndarray, int]:
        """Without a library: rest with the bit stuck for S2/S3, rotation for S1.

        Rest is how the rig's tests start.
        """
        if attractor == "S1":
            return equilibrium_state(params, constant_rotation_speed(params, wob), wob), K.SLIP
        return initial_state(params), K.STICK

    def _randomised(self, spec: dict[str, Any] | None, rng: np.random.Generator) -> ModelParams:
        """Domain randomisation: a posterior draw (``posterior``), then ``params`` values or ``[lo, hi]`` ranges."""
        base = self.base
        if self.posterior:
            base = base.replace(**self.posterior[int(rng.integers(len(self.posterior)))])
        if not spec:
            return base
        changes = {}
        for name, value in spec.items():
            if isinstance(value, (list, tuple)):
                if len(value) != 2 or not value[0] <= value[1]:
                    raise ValueError(f"params.{name} range {value!r} must be [lo, hi] with lo <= hi")
                changes[name] = float(rng.uniform(value[0], value[1]))
            else:
                changes[name] = value
        if "n_pipe" in changes or "drive" in changes:
            raise ValueError("params may not change n_pipe or drive (the state layout and actions depend on them)")
        return base.replace(**changes)

    # -- sensing -----------------------------------------------------------------------
    def _reset_sensors(self, i: int) -> None:
        """Encoder counts, a first reading and the observation of string ``i`` after a reset.

        The counts and the observation use the step kernel's own encoder and observation
        code; the first speeds are the true ones quantised to the encoder resolution (no
        previous count to difference), and the noise comes from the string's own rng.
        """
        z = self.states[i]
        n = self.base.n_disks
        cfg = self._cfg_packed
        top = z[self.index.table_angle]
        self.counts[i, 0] = edge_count(top, cfg[SK.C_COUNT_SCALE])
        self.counts[i, 1] = edge_count(SK.bit_angle(z, self.index.table_angle, n), cfg[SK.C_COUNT_SCALE])
        res = cfg[SK.C_SPEED_RES]
        noise = self.rngs[i].normal(0.0, 1.0, 2)
        self.history[i, :] = (
            np.round(z[0] / res) * res,
            np.round(z[self.index.bit_speed] / res) * res,
            z[self.index.current] + self.base.current_noise_std * noise[0],
            self.wob[i] + self.cfg.wob_noise_std * noise[1],
            (self.counts[i, 0] - self.counts[i, 1]) / cfg[SK.C_COUNT_SCALE],
        )
        SK.observe(
            i, self.history, self.target_wob, self.target_speed, self.prev_action,
            self._obs_codes, self.obs_low, self.obs_high, self._obs,
        )  # fmt: skip
        if self.observer is not None:
            self.observer.reset(i)
        if self.cfg.error_integrals:
            self.error_integrals[i] = 0.0
            self._obs[i, self._integral_cols[1]] = 0.0

    def _integrate_errors(self, rows: np.ndarray) -> None:
        """After a step of ``rows``: add the period's relative speed and WOB errors to the integrals, and write them.

        Rectangle rule on the readings the new observation holds (their delay included),
        clamped to :data:`ERROR_INTEGRAL_BOUND`.
        """
        readings, written = self._integral_cols
        targets = np.column_stack((self.target_speed[rows], np.maximum(self.target_wob[rows], 1.0)))
        errors = self._obs[np.ix_(rows, readings)] / targets - 1.0
        bound = ERROR_INTEGRAL_BOUND
        acc = np.clip(self.error_integrals[rows] + self.cfg.control_period * errors, -bound, bound)
        self.error_integrals[rows] = acc
        self._obs[np.ix_(rows, written)] = acc

    def observations(self) -> np.ndarray:
        """All observations, shape ``(n, obs_dim)``: delayed readings, target, previous action."""
        return self._obs.copy()

    def observation(self, i: int) -> np.ndarray:
        """Observation of string ``i``."""
        return self._obs[i].copy()

    # -- step --------------------------------------------------------------------------
    def step(self, actions: np.ndarray, active: np.ndarray | None = None) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """Advance the strings (all, or ``active``) by one control period.

        Returns rewards and an info dict of per-string arrays. Non-finite actions raise
        ``ValueError``; finite ones outside ``[-1, 1]`` are clipped and counted.
        """
        self._step(actions, active)
        info = {k: self._info[:, j].copy() for j, k in enumerate(SK.INFO_KEYS)}
        info["action_clipped"] = info["action_clipped"] > 0
        info["clipped_actions"] = self.clipped.copy()
        info["stuck"] = self.modes == K.STICK
        info["friction_scale"] = self.friction_scale.copy()
        return self._rewards.copy(), info

    def step_one(self, action: np.ndarray) -> tuple[np.ndarray, float, dict[str, Any]]:
        """:meth:`step` for a batch of one: observation, reward and an info dict of scalars.

        The single env's path: the same kernel, without the batch's row selection.
        """
        if len(action) != 2:
            raise ValueError(f"action must have 2 entries (drive, wob), got {len(action)}")
        a = self._actions
        a[0, 0], a[0, 1] = action[0], action[1]
        self._refill_noise()
        if self._drifting[0]:
            self._apply_drift(self._all_rows)
        self._run_kernel(self._all_rows)
        if self.observer is not None:
            self.observer.update(self._all_rows)
        if self.cfg.error_integrals:
            self._integrate_errors(self._all_rows)
        info = dict(zip(SK.INFO_KEYS, self._info[0].tolist()))
        info["action_clipped"] = info["action_clipped"] > 0
        info["clipped_actions"] = int(self.clipped[0])
        info["stuck"] = info["stuck"] > 0
        info["friction_scale"] = float(self.friction_scale[0])
        return self._obs[0].copy(), float(self._rewards[0]), info

    def _step(self, actions: np.ndarray, active: np.ndarray | None) -> None:
        self._actions[:] = np.asarray(actions, dtype=np.float64).reshape(self.n, 2)
        rows = self._all_rows if active is None else np.nonzero(active)[0]
        self._refill_noise()
        if active is not None:
            self._rewards[~active] = 0.0
        if self._drifting.any():
            self._apply_drift(rows)
        self._run_kernel(rows)
        if self.observer is not None:
            self.observer.update(rows)
        if self.cfg.error_integrals:
            self._integrate_errors(rows)

    def _refill_noise(self) -> None:
        """Before a step: a fresh block for every string whose block is used up, from its own generator.

        A block drawn early (a string not stepped this time) is harmless: :meth:`release_rng`
        rewinds it before the generator is used for anything else.
        """
        self._noise_due -= 1
        if self._noise_due >= 0:
            return  # every string has this step's draws
        for i in np.flatnonzero(self._noise_next >= self.noise_block).tolist():
            rng = self.rngs[i]
            self._noise_from[i] = rng.bit_generator.state
            # (block, 2) in C order is the sequence of `block` calls of normal(0, 1, 2)
            self._noise_draws[i, : self.noise_block] = rng.normal(0.0, 1.0, (self.noise_block, 2))
            self._noise_next[i] = 0
        self._noise_due = int(self.noise_block - self._noise_next.max()) - 1  # this step takes one

    def release_rng(self, i: int) -> None:
        """Leave string ``i``'s generator where per-step noise draws would have left it.

        Rewinds to the state before the buffered block and redraws only the values the steps
        used. Call it before using ``rngs[i]`` for anything but sensor noise.
        """
        used = int(self._noise_next[i])
        if used < self.noise_block and self._noise_from[i] is not None:
            rng = self.rngs[i]
            rng.bit_generator.state = self._noise_from[i]
            rng.normal(0.0, 1.0, (used, 2))
        self._noise_next[i] = self.noise_block
        self._noise_from[i] = None
        self._noise_due = 0

    def _run_kernel(self, rows: np.ndarray) -> None:
        ok = self._step_kernel(rows, self._bufs)
        if not ok:
            raise ValueError("action must be finite: allowed range [-1, 1] for both entries (drive, wob)")
