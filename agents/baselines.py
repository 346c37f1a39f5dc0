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
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from drill_env.dynamics.equilibria import constant_rotation_speed, drive_command_for_rotation
from drill_env.envs.config import EnvConfig

__all__ = ["Controller", "CONTROLLERS", "make_controller"]


@dataclass
class Controller:
    """Base: holds the env config and observation layout; subclasses implement ``act``."""

    cfg: EnvConfig
    obs_names: list[str]
    window: tuple[float, float] | None = None
    _memory: dict[str, Any] = field(default_factory=dict)

    name = "constant"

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

    def act(self, obs: np.ndarray) -> np.ndarray:
        target = self.value(obs, "wob_target")
        w_ref = self.rotation_speed(target)
        err = w_ref - self.value(obs, "top_speed")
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
        m = self.cfg.model
        impedance = math.sqrt(m.k_p * m.J_p)
        self.kp = 10.0 * impedance
        self.ki = 2.0 * self.kp


class SoftTorqueController(_SpeedPI):
    """SoftTorque-style: P gain = pipe impedance, integral corner below the stick-slip frequency."""

    name = "soft-torque"

    def __post_init__(self) -> None:
        m = self.cfg.model
        impedance = math.sqrt(m.k_p * m.J_p)
        # lowest torsional mode of the string with the bit stuck, the stick-slip frequency scale
        k_total = 1.0 / (1.0 / m.k_p + 1.0 / m.k_r + 1.0 / m.k_b)
        omega_ss = math.sqrt(k_total / (m.J_t + m.J_p + m.J_r))
        self.kp = impedance
        self.ki = impedance * omega_ss / 2.0


class DOskilController(Controller):
    """D-OSKIL-style WOB feedback on bit speed (needs the bottom encoder)."""

    name = "d-oskil"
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


CONTROLLERS = {
    c.name: c
    for c in (ConstantController, StiffPIController, SoftTorqueController, DOskilController, SteeringController)
}


def make_controller(name: str, env: Any) -> Controller:
    """Controller ``name`` for ``env`` (a Gymnasium env made by ``gym.make`` or directly)."""
    if name not in CONTROLLERS:
        raise ValueError(f"controller = {name!r} is unknown: allowed {', '.join(CONTROLLERS)}")
    base = env.unwrapped
    window = base.batch.library.window if base.batch.library is not None else None
    return CONTROLLERS[name](base.cfg, list(base.batch.obs_names), window)
