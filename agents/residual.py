"""Residual policies: a learnt correction added to a classical controller's action.

A run trained with the zoo keys ``residual: <controller>`` and ``residual_scale: s``
acts with ``clip(a_c + s * a_pi, -1, 1)``: ``a_c`` is what the named controller
(agents.baselines) commands on the same raw readings, ``a_pi`` the policy's output. A
policy that outputs 0 is the controller itself, so training starts from the controller's
success and the policy learns what the controller lacks (residual policy learning,
Silver et al. 2018; Johannink et al. 2019). ``train.py`` wraps the training and
evaluation envs in :class:`ResidualVecEnv`; ``agents.evaluate`` and ``agents.compare``
rebuild the same sum for the run's episodes.

Controllers with an observer (``lqr-observer``) are told the summed action, so their
estimate runs on the voltage the motor really gets.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from stable_baselines3.common.vec_env import VecEnvWrapper
from stable_baselines3.common.vec_env.base_vec_env import VecEnvObs, VecEnvStepReturn

from agents.baselines import CONTROLLERS, make_controller

__all__ = ["Residual", "ResidualVecEnv", "check_residual"]


def check_residual(name: Any, scale: Any) -> tuple[str, float]:
    """Validated ``(controller, scale)``; ``ValueError`` naming the zoo key and the allowed values."""
    if name not in CONTROLLERS:
        raise ValueError(f"residual = {name!r} is unknown: allowed {', '.join(CONTROLLERS)}")
    try:
        s = float(scale)
    except (TypeError, ValueError):
        raise ValueError(f"residual_scale = {scale!r} must be a number in (0, 2]") from None
    if not 0.0 < s <= 2.0:
        raise ValueError(f"residual_scale = {s!r} is out of range: allowed (0, 2]")
    return str(name), s


class Residual:
    """One controller per env of a native vector env, and the sum with a policy's output.

    ``env`` is what :func:`agents.baselines.make_controller` takes (``gym.make_vec``'s
    native vector env, or :class:`drill_env.envs.sb3.SB3VecEnv`'s ``vec``).
    """

    def __init__(self, name: str, env: Any, scale: float) -> None:
        self.name, self.scale = check_residual(name, scale)
        self.controllers = [make_controller(self.name, env, k) for k in range(env.num_envs)]
        self._base = np.zeros((len(self.controllers), 2))
        self._obs: np.ndarray | None = None

    def observe(self, obs: np.ndarray) -> None:
        """The controllers' actions on the raw observations ``obs`` (one row per env)."""
        self._obs = np.asarray(obs)
        for k, c in enumerate(self.controllers):
            self._base[k] = c.decide(self._obs[k]) if hasattr(c, "commit") else c.act(self._obs[k])

    def combine(self, policy_actions: np.ndarray) -> np.ndarray:
        """``clip(controller + scale * policy, -1, 1)``, shape ``(n, 2)``; observers are told the sum."""
        if self._obs is None:
            raise RuntimeError("Residual.combine before observe: reset the env first")
        total = np.clip(self._base + self.scale * np.asarray(policy_actions, dtype=np.float64).reshape(-1, 2), -1, 1)
        for k, c in enumerate(self.controllers):
            if hasattr(c, "commit"):
                c.commit(self._obs[k], total[k])
        return total.astype(np.float32)

    def reset(self, k: int | None = None) -> None:
        """Forget controller ``k``'s state (all of them when ``None``): its episode starts anew."""
        for c in self.controllers if k is None else [self.controllers[k]]:
            c.reset()


class ResidualVecEnv(VecEnvWrapper):
    """An SB3 ``VecEnv`` (drill_env's :class:`~drill_env.envs.sb3.SB3VecEnv`) whose actions are residuals.

    Observations, rewards and episode ends are the wrapped env's; only the action passed
    down is ``clip(a_c + scale * a, -1, 1)``. Wrap the raw env (inside ``VecNormalize``
    and ``VecFrameStack``): the controllers read raw readings.
    """

    def __init__(self, venv: Any, name: str, scale: float) -> None:
        super().__init__(venv)
        native = getattr(venv, "vec", None)
        if native is None:
            raise ValueError("ResidualVecEnv wraps drill_env's SB3VecEnv (make_sb3_vec_env), directly")
        self.residual = Residual(name, native, scale)

    def reset(self) -> VecEnvObs:
        """Reset every env and every controller."""
        obs = self.venv.reset()
        self.residual.reset()
        self.residual.observe(obs)
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        """Pass the controller's action plus the scaled residual down."""
        self.venv.step_async(self.residual.combine(actions))

    def step_wait(self) -> VecEnvStepReturn:
        """Step; the controllers of envs whose episode ended start over on the new episode."""
        obs, rewards, dones, infos = self.venv.step_wait()
        for k in np.nonzero(dones)[0]:
            self.residual.reset(int(k))
        self.residual.observe(obs)
        return obs, rewards, dones, infos
