"""Classical stick-slip controllers on the environment API (``predict`` like an SB3 model).

Each controller reads the env's observation vector (names from the env config) and
returns a normalised action ``[drive, wob]`` in ``[-1, 1]``. Gains are expressed in
physical units and converted with the env's action scaling (spans and the action
exponent, :meth:`EnvConfig.action_for`), so the same controller works on the field
string and the rig. The references follow the env's: rotation at the target WOB and
nominal drive, or, where the env fixes a target speed (the rig), that speed with the
drive that holds it at the target WOB.

* ``constant``: the nominal action (drive at nominal voltage, WOB at the target).
* ``stiff-pi``: top-drive speed PI with a stiff, fast loop (what a rig's speed
  controller does by default); it holds the table speed and so reflects torsional waves.
* ``soft-torque``: SoftTorque-style PI: the proportional gain matches the pipe's
  characteristic impedance ``sqrt(k_p J_p)`` so the top drive absorbs the returning
  torsional wave; the integral corner sits an octave below the stick-slip frequency.
* ``d-oskil``: D-OSKIL-style WOB feedback: WOB is cut in proportion to the bit-speed
  deficit below the rotation speed, with the drive held at nominal.
* ``steer``: the multistability heuristic: when sticking or stick-slip is seen, move
  WOB below the multistable window (where only rotation is stable), wait for the
  string to rotate smoothly, then return to the target at the actuator's rate.
* ``z-torque``: Z-Torque-style impedance matching (Dwars 2015): the speed command is
  lowered by the top torque (from the motor current) divided by the string's
  impedance, a stiff speed loop follows it, and a slow loop restores the mean speed.
* ``bit-speed-pi``: PI from the bit encoder's speed to the drive (needs the bottom
  encoder): the proportional torque gain is the string's impedance plus twice the
  friction law's negative damping at the target, the integral corner a quarter of the
  first mode.
* ``lqr-observer`` and ``oracle``: LQR on the linearised rig, on a model-based observer
  of the surface signals or on the true state (:mod:`agents.model_based`).

Impedance: where the pipe disks carry most of the string's inertia (the field string)
the pipe's own ``sqrt(k_p J_p)``, the lumped form of the wave impedance; where they do
not (a rig: a light shaft above a heavy BHA or bit), the first mode's
``sqrt(k_total J_below)``, with ``k_total`` the table-to-bit series stiffness and
``J_below`` every inertia below the table.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from agents.model_based import kalman_gain, linearise_rig, lqr_gain
from drill_env.dynamics import kernels as K
from drill_env.dynamics.equilibria import constant_rotation_speed, drive_command_for_rotation
from drill_env.dynamics.model import batch_kernel, initial_state, pack
from drill_env.envs.config import EnvConfig
from drill_env.envs.observer import OBSERVER_SPEED_SPREAD  # the env's observer and the lqr-observer share it
from drill_env.params import ModelParams

__all__ = ["Controller", "CONTROLLERS", "is_rig_task", "make_controller", "series_stiffness"]


def is_rig_task(cfg: EnvConfig) -> bool:
    """A rig task: episodes at fixed WOB levels with a fixed target speed, no attractor library."""
    return cfg.library is None and cfg.wob_levels is not None and cfg.target_speed is not None


def series_stiffness(m: ModelParams) -> float:
    """Table-to-bit torsional stiffness of the chain's springs in series (N m/rad)."""
    return 1.0 / (m.n_pipe / m.k_p + 1.0 / m.k_r + 1.0 / m.k_b)


@dataclass
class Controller:
    """Base: holds the env config and observation layout; subclasses implement ``act``."""

    cfg: EnvConfig
    obs_names: list[str]
    window: tuple[float, float] | None = None
    batch: Any = None  # the env's DrillBatch: only the oracle reads it (the true state)
    row: int = 0  # this controller's string in the batch
    _memory: dict[str, Any] = field(default_factory=dict)

    name = "constant"
    bit_encoder = False  # True: needs the bottom encoder (no surface-only variant)
    rig_only = False  # True: designed for the rigs' tasks (a fixed target speed from rest)
    dc_motor = False  # True: reads or commands the DC motor (its current, its voltage)

    def __post_init__(self) -> None:
        """Tune gains from the model (subclasses)."""

    def reset(self) -> None:
        """Forget the controller's internal state (call at each episode start)."""
        self._memory = {}

    def value(self, obs: np.ndarray, name: str) -> float:
        """Observation entry by name."""
        return float(obs[self.obs_names.index(name)])

    def _cached(self, name: str, wob_target: float, compute: Any) -> float:
        key = (name, round(wob_target, 3))
        if key not in self._memory:
            self._memory[key] = compute()
        return self._memory[key]

    def nominal(self, wob_target: float) -> float:
        """The env's nominal drive command at this target WOB (V or N m)."""
        cfg = self.cfg
        if cfg.target_speed is None:
            return cfg.nominal_command
        return self._cached(
            "nominal", wob_target, lambda: drive_command_for_rotation(cfg.model, wob_target, cfg.target_speed)
        )

    def rotation_speed(self, wob_target: float) -> float:
        """The env's bit-speed target at this target WOB (rad/s)."""
        cfg = self.cfg
        if cfg.target_speed is not None:
            return cfg.target_speed
        return self._cached(
            "w_ref", wob_target, lambda: constant_rotation_speed(cfg.model, wob_target, cfg.nominal_command)
        )

    def impedance(self) -> float:
        """Characteristic impedance of the string (N m s/rad); see the module docstring."""
        m = self.cfg.model
        if m.J_p * m.n_pipe >= m.J_r + m.J_b:
            return math.sqrt(m.k_p * m.J_p)
        return math.sqrt(series_stiffness(m) * (m.J_p * m.n_pipe + m.J_r + m.J_b))

    def bit_friction(self, speed: float, wob: float) -> float:
        """Sliding bit torque of the model's friction law at ``speed`` and ``wob`` (N m)."""
        return float(K.slip_friction(speed, pack(self.cfg.model), wob))

    def first_mode(self) -> float:
        """Angular frequency of the string's first mode with the bit stuck (rad/s)."""
        m = self.cfg.model
        return math.sqrt(series_stiffness(m) / (m.J_t + m.J_p * m.n_pipe + m.J_r))

    def drive_per_torque(self, wob_target: float) -> float:
        """Drive span fraction per N m of table torque (before the action exponent)."""
        m = self.cfg.model
        volts_per_unit = self.nominal(wob_target) * self.cfg.drive_span
        if m.drive == "dc_motor":
            return 1.0 / (volts_per_unit * m.gear_ratio * m.torque_constant / m.armature_resistance)
        return 1.0 / volts_per_unit

    def action(self, drive_fraction: float, wob_fraction: float) -> np.ndarray:
        """Env action commanding these span fractions (clipped to [-1, 1])."""
        return self.cfg.action_for(np.array([drive_fraction, wob_fraction]))

    def act(self, obs: np.ndarray) -> np.ndarray:
        """Action for one observation."""
        return self.action(0.0, 0.0)

    def predict(
        self, obs: np.ndarray, state: Any = None, episode_start: Any = None, deterministic: bool = True
    ) -> tuple[np.ndarray, Any]:
        """SB3-compatible: ``(action, state)`` for one observation or a batch of one."""
        obs = np.asarray(obs)
        if episode_start is not None and np.any(episode_start):
            self.reset()
        if obs.ndim == 2:
            return np.stack([self.act(o) for o in obs]).astype(np.float32), state
        return self.act(obs).astype(np.float32), state


class ConstantController(Controller):
    """Nominal drive and WOB at the target: open loop."""

    name = "constant"


class _SpeedPI(Controller):
    """PI on the top speed towards the rotation speed at the target WOB."""

    kp: float = 0.0  # N m per rad/s
    ki: float = 0.0  # N m per rad
    speed_name = "top_speed"  # the reading the loop closes on

    def act(self, obs: np.ndarray) -> np.ndarray:
        target = self.value(obs, "wob_target")
        w_ref = self.rotation_speed(target)
        err = w_ref - self.value(obs, self.speed_name)
        integral = self._memory.get("integral", 0.0) + err * self.cfg.control_period
        torque = self.kp * err + self.ki * integral
        u0 = torque * self.drive_per_torque(target)
        if abs(u0) < 1.0:  # anti-windup: integrate only while not saturated
            self._memory["integral"] = integral
        return self.action(u0, 0.0)


class StiffPIController(_SpeedPI):
    """Stiff top-drive speed control: gains ten times the pipe impedance."""

    name = "stiff-pi"

    def __post_init__(self) -> None:
        self.kp = 10.0 * self.impedance()
        self.ki = 2.0 * self.kp


class SoftTorqueController(_SpeedPI):
    """SoftTorque-style: P gain = pipe impedance, integral corner below the stick-slip frequency."""

    name = "soft-torque"

    def __post_init__(self) -> None:
        # the lowest torsional mode with the bit stuck sets the stick-slip frequency scale
        self.kp = self.impedance()
        self.ki = self.kp * self.first_mode() / 2.0


class DOskilController(Controller):
    """D-OSKIL-style WOB feedback on bit speed (needs the bottom encoder)."""

    name = "d-oskil"
    bit_encoder = True
    gain: float = 0.0  # normalised WOB action per unit relative speed deficit

    def __post_init__(self) -> None:
        if "bottom_speed" not in self.obs_names:
            raise ValueError("controller 'd-oskil' needs the bottom speed: not available with surface_only=True")
        self.gain = 1.5

    def act(self, obs: np.ndarray) -> np.ndarray:
        w_ref = self.rotation_speed(self.value(obs, "wob_target"))
        deficit = max(0.0, (w_ref - self.value(obs, "bottom_speed")) / w_ref)
        # low-pass the command so WOB does not chase each slip burst
        smooth = self._memory.get("deficit", deficit)
        smooth += 0.2 * (deficit - smooth)
        self._memory["deficit"] = smooth
        return self.action(0.0, max(-self.gain * smooth, -1.0))


class SteeringController(Controller):
    """Leave the multistable window downwards when sticking is seen, then come back."""

    name = "steer"
    hold_s: float = 40.0  # time spent below the window
    calm_s: float = 10.0  # smooth rotation needed before returning

    def act(self, obs: np.ndarray) -> np.ndarray:
        mem = self._memory
        dt = self.cfg.control_period
        target = self.value(obs, "wob_target")
        below = (self.window[0] if self.window else target) - 1500.0
        u_below = (below - target) / self.cfg.wob_span
        speed = self.value(obs, "bottom_speed") if "bottom_speed" in self.obs_names else self.value(obs, "top_speed")
        history = mem.setdefault("speeds", [])
        history.append(speed)
        del history[: -int(20.0 / dt)]
        w_ref = self.rotation_speed(target)
        irregular = min(history) < 0.3 * w_ref or (len(history) > 8 and np.std(history) > 0.15 * w_ref)
        phase = mem.get("phase", "watch")
        mem["t"] = mem.get("t", 0.0) + dt
        if phase == "watch" and irregular:
            phase, mem["t"] = "below", 0.0
        elif phase == "below":
            calm = len(history) > int(self.calm_s / dt) and np.std(history[-int(self.calm_s / dt) :]) < 0.02 * w_ref
            if mem["t"] >= self.hold_s and calm:
                phase, mem["t"] = "return", 0.0
        elif phase == "return" and mem["t"] > 30.0:
            phase = "watch"
        mem["phase"] = phase
        return self.action(0.0, u_below if phase == "below" else 0.0)


class ZTorqueController(Controller):
    """Z-Torque-style impedance matching with a stiff speed loop and a slow mean-speed loop.

    The top torque is the motor torque (gear ratio x torque constant x measured current)
    less the table's inertial torque; dividing it by the impedance turns the arriving
    torsional wave into the speed change that absorbs it. The slow loop's time constant
    is ten first-mode periods, so it restores the mean speed without fighting the wave.
    """

    name = "z-torque"
    dc_motor = True

    def __post_init__(self) -> None:
        self.z = self.impedance()
        self.kp = 10.0 * self.z  # stiff speed loop (N m per rad/s), as stiff-pi
        self.ki = 2.0 * self.kp
        self.slow = self.first_mode() / (10.0 * 2.0 * math.pi)  # 1/s

    def act(self, obs: np.ndarray) -> np.ndarray:
        m, mem, dt = self.cfg.model, self._memory, self.cfg.control_period
        target = self.value(obs, "wob_target")
        w_ref = self.rotation_speed(target)
        top = self.value(obs, "top_speed")
        accel = (top - mem.get("top", top)) / dt
        mem["top"] = top
        torque = m.gear_ratio * m.torque_constant * self.value(obs, "motor_current") - m.J_t * accel
        hold = m.c_rt * w_ref + self._load(target, w_ref)  # the top torque of steady rotation
        offset = mem.get("offset", 0.0) + self.slow * (w_ref - top) * dt
        mem["offset"] = offset
        command = w_ref + offset - (torque - hold) / self.z
        err = command - top
        integral = mem.get("integral", 0.0) + err * dt
        u0 = (self.kp * err + self.ki * integral) * self.drive_per_torque(target)
        if abs(u0) < 1.0:
            mem["integral"] = integral
        return self.action(u0, 0.0)

    def _load(self, wob_target: float, speed: float) -> float:
        m = self.cfg.model
        return self._cached("load", wob_target, lambda: m.c_rb * speed + self.bit_friction(speed, wob_target))


class BitSpeedPIController(_SpeedPI):
    """PI from the bit encoder's speed to the drive (non-collocated: it needs the bottom encoder).

    The proportional torque gain is the impedance plus twice the friction law's negative
    damping at the target and the highest WOB (so the loop more than cancels it); the
    integral corner sits at a quarter of the first mode.
    """

    name = "bit-speed-pi"
    bit_encoder = True
    rig_only = True  # its rule reads the rig's target speed and WOB levels
    speed_name = "bottom_speed"

    def __post_init__(self) -> None:
        if "bottom_speed" not in self.obs_names:
            raise ValueError("controller 'bit-speed-pi' needs the bottom speed: not available with surface_only=True")
        w, wob = self.cfg.target_speed, max(self.cfg.wob_levels)
        # slope of the Stribeck law at the target: the negative damping the bit sees
        h = 1e-4 * max(w, 1.0)
        slope = (self.bit_friction(w + h, wob) - self.bit_friction(w - h, wob)) / (2 * h)
        self.kp = self.impedance() + 2.0 * max(-slope, 0.0)
        self.ki = self.kp * self.first_mode() / 4.0


class _LQRController(Controller):
    """LQR about the episode's target rotation (voltage only; WOB held at the target).

    Rig tasks only: the design rule's unit weights suit the rig's volts, N m and rad/s,
    and on the field string (hundreds of volts, kN m) the same rule holds nothing.
    """

    rig_only = True
    dc_motor = True

    def _design(self, params: ModelParams, wob: float, speed: float) -> tuple[Any, np.ndarray]:
        key = ("lqr", id(params), round(wob, 6), round(speed, 6))
        if self._memory.get("key") != key:
            volts = drive_command_for_rotation(params, wob, speed)
            lin = linearise_rig(params, wob, speed, volts, self.cfg.control_period)
            self._memory.update(key=key, lin=lin, gain=lqr_gain(lin))
        return self._memory["lin"], self._memory["gain"]

    def _span_fraction(self, volts: float, nominal: float) -> float:
        """Drive span fraction commanding ``volts`` on a drive whose action 0 is ``nominal`` V (clipped to the span)."""
        return float(np.clip((volts / nominal - 1.0) / self.cfg.drive_span, -1.0, 1.0))


class OracleController(_LQRController):
    """Discrete LQR on the true state of the simulated rig (a reference row: it reads the env's batch)."""

    name = "oracle"

    def __post_init__(self) -> None:
        if self.batch is None:
            raise ValueError("controller 'oracle' reads the true state: make it with make_controller(name, env)")

    def act(self, obs: np.ndarray) -> np.ndarray:
        b, i = self.batch, self.row
        # the plant as simulated, at the WOB the target asks for: the oracle knows both
        lin, gain = self._design(b.params[i], float(b.target_wob[i]), float(b.target_speed[i]))
        volts = lin.voltage - float((gain @ lin.deviation(b.states[i]))[0])
        return self.action(self._span_fraction(volts, float(b.nominal[i])), 0.0)


class LQRObserverController(_LQRController):
    """LQR on a model-based observer of the surface signals (top speed, motor current).

    The observer runs the env's **model** (not the plant) through the project's own
    hybrid simulator with the applied voltage, so it knows when the bit sticks, and
    corrects the prediction each step with the steady-state Kalman gain of the sliding
    linearisation (a stuck bit's speed stays 0). The LQR acts on the estimate.
    """

    name = "lqr-observer"

    def act(self, obs: np.ndarray) -> np.ndarray:
        action = self.decide(obs)
        self.commit(obs, action)
        return action

    def decide(self, obs: np.ndarray) -> np.ndarray:
        """The LQR's action on the estimate (the estimate advances in :meth:`commit`)."""
        m, mem, cfg = self.cfg.model, self._memory, self.cfg
        target = self.value(obs, "wob_target")
        w_ref = self.rotation_speed(target)
        lin, gain = self._design(m, target, w_ref)
        idx, keep = lin.index, lin.keep
        if "kalman" not in mem:
            c = np.zeros((2, len(keep)))  # the readings: top speed and motor current
            c[0, idx.table_speed], c[1, idx.current] = 1.0, 1.0
            mem["c"] = c
            res = 2.0 * math.pi / (m.encoder_cpr * cfg.control_period)  # speed from counts per period
            meas = np.array([res, max(m.current_noise_std, 1e-3)])
            mem["kalman"] = kalman_gain(lin, c, meas, OBSERVER_SPEED_SPREAD * w_ref)
            mem["z"] = initial_state(m)[None, :]  # episodes start from rest
            mem["mode"] = np.array([K.STICK], dtype=np.int64)
            mem["packed"] = pack(m.replace(time_step=cfg.time_step))[None, :]
            mem["stats"] = np.zeros((1, 3))
            mem["kernel"] = batch_kernel(1, m.n_disks)
        # mem["z"] estimates the state the readings describe (delay_steps old); the applied
        # controls since then carry it to now
        z, mode, c = mem["z"], mem["mode"], mem["c"]
        y = np.array([self.value(obs, "top_speed"), self.value(obs, "motor_current")])
        with np.errstate(invalid="ignore", over="ignore"):  # a diverged estimate restarts just below
            z[0, keep] += mem["kalman"] @ (y - c @ z[0, keep])
        if mode[0] == K.STICK:
            z[0, idx.bit_speed] = 0.0  # a stuck bit does not turn, whatever the correction says
        if not np.all(np.isfinite(z)) or np.abs(z[0, idx.speeds()]).max() > 10.0 * cfg.speed_bound:
            # the model's prediction left the plant behind (a draw far from the model): restart
            # it from rotation at the target, where the readings pull it in fastest
            z[0], mode[0] = lin.z_eq, K.SLIP
        now, now_mode = z.copy(), mode.copy()
        for past in mem.setdefault("controls", []):
            self._predict(now, now_mode, past)
        volts = lin.voltage - float((gain @ lin.deviation(now[0]))[0])
        if not math.isfinite(volts):
            volts = lin.voltage
        nominal = self.nominal(target)
        u0 = self._span_fraction(volts, nominal)
        action = self.action(u0, 0.0)
        mem["decided"] = (action, self._applied(u0, nominal))  # what commit records for this action
        return action

    def _applied(self, u0: float, nominal: float) -> float:
        """The voltage the motor gets at span fraction ``u0`` of a drive whose action 0 is ``nominal`` V."""
        cfg = self.cfg
        return min(max(nominal * (1.0 + cfg.drive_span * u0), -cfg.model.voltage_max), cfg.model.voltage_max)

    def commit(self, obs: np.ndarray, action: np.ndarray) -> None:
        """Advance the estimate under ``action``, the action the env was given.

        :meth:`act` commits its own action; a residual policy on top of this controller
        (agents.residual) commits the sum, so the observer predicts with the voltage the
        motor really gets.
        """
        mem, cfg = self._memory, self.cfg
        target = self.value(obs, "wob_target")
        decided, applied = mem.pop("decided", (None, 0.0))
        if decided is None or not np.array_equal(decided, action):
            # another action than the one decided (a residual on top): the voltage it commands
            u0 = float(cfg.shape_action(np.clip(np.asarray(action, dtype=np.float64)[:1], -1.0, 1.0))[0])
            applied = self._applied(u0, self.nominal(target))
        mem["controls"].append(np.array([[applied, self.value(obs, "wob_measured")]]))
        z, mode = mem["z"], mem["mode"]
        self._predict(z, mode, mem["controls"].pop(0) if len(mem["controls"]) > cfg.delay_steps else None)

    def _predict(self, z: np.ndarray, mode: np.ndarray, ctrl: np.ndarray | None) -> None:
        """Advance the estimate one control period under ``ctrl`` (None: the readings are not yet due)."""
        if ctrl is not None:
            mem = self._memory
            mem["kernel"](z, mode, mem["packed"], ctrl, self.cfg.time_step, self.cfg.substeps, mem["stats"])


CONTROLLERS = {
    c.name: c
    for c in (
        ConstantController,
        StiffPIController,
        SoftTorqueController,
        DOskilController,
        SteeringController,
        ZTorqueController,
        BitSpeedPIController,
        LQRObserverController,
        OracleController,
    )
}


def make_controller(name: str, env: Any, row: int = 0) -> Controller:
    """Controller ``name`` for ``env`` (a Gymnasium env made by ``gym.make`` or directly), string ``row``."""
    if name == HoldSetpoint.name and is_wave_task(env):
        return HoldSetpoint(env.unwrapped.cfg.action_dim)  # type: ignore[return-value]
    if name not in CONTROLLERS:
        raise ValueError(f"controller = {name!r} is unknown: allowed {', '.join(CONTROLLERS)}")
    base = env.unwrapped
    cls = CONTROLLERS[name]
    if cls.rig_only and not is_rig_task(base.cfg):
        raise ValueError(f"controller {name!r} is for the rig tasks (DrillRig-v0, DrillRigCalibrated-v0)")
    if cls.dc_motor and base.cfg.model.drive != "dc_motor":
        raise ValueError(f"controller {name!r} reads or commands the DC motor: it needs drive = 'dc_motor'")
    window = base.batch.library.window if base.batch.library is not None else None
    return cls(base.cfg, list(base.batch.obs_names), window, base.batch, row)


WAVE_BASELINES = {"stiff-pi": "stiff", "soft-torque": "soft-torque", "z-torque": "z-torque"}
"""The wave tier's baselines: each industrial drive holding the target setpoint (``DrillStringWave-v0`` in
setpoint mode with that ``drive``, action 0). They run inside the drive at the solver's step, as on a rig."""


def is_wave_task(env: Any) -> bool:
    """Whether ``env`` (an env or vector env, or a registered id) is the wave tier's."""
    from drill_env.envs.drill_string_wave import DrillStringWaveEnv, WaveEnvConfig

    if isinstance(env, str):
        import gymnasium as gym

        entry = gym.spec(env).entry_point
        return entry is DrillStringWaveEnv or (isinstance(entry, str) and entry.endswith(":DrillStringWaveEnv"))
    return isinstance(getattr(env.unwrapped, "cfg", None), WaveEnvConfig)


class HoldSetpoint:
    """The action 0 in every step: in setpoint mode, the drive's own controller at the target."""

    name = "hold"

    def __init__(self, action_dim: int) -> None:
        self.action = np.zeros(action_dim, dtype=np.float32)

    def reset(self) -> None:
        """Nothing to forget."""

    def act(self, obs: np.ndarray) -> np.ndarray:
        """The zero action."""
        return self.action.copy()

    def predict(
        self, obs: np.ndarray, state: Any = None, episode_start: Any = None, deterministic: bool = True
    ) -> tuple[np.ndarray, None]:
        """SB3's ``predict``: zeros for each observation."""
        obs = np.asarray(obs)
        return (np.zeros((obs.shape[0], self.action.size), np.float32) if obs.ndim > 1 else self.action.copy()), None


def wave_baseline_kwargs(name: str) -> dict[str, Any]:
    """The env settings a wave baseline runs with: setpoint mode, its drive."""
    if name not in WAVE_BASELINES:
        raise ValueError(f"wave baseline = {name!r} is unknown: allowed {', '.join(WAVE_BASELINES)}")
    return {"mode": "setpoint", "drive": WAVE_BASELINES[name]}
