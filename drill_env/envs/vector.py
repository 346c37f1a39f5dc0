"""Native vector environments: one parallel numba call steps every string."""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from drill_env.envs.config import EnvConfig, env_config
from drill_env.envs.core import DrillBatch

__all__ = ["DrillStringVectorEnv", "DrillRigVectorEnv", "per_env_options"]


PER_ENV_OPTIONS = ("wob", "attractor", "level", "plant", "drift", "start", "rpm")
"""Reset options a vector env takes one per env (a list); ``start`` and ``rpm`` are the wave tier's."""


def per_env_options(options: dict[str, Any] | None, i: int, n: int) -> dict[str, Any]:
    """Options of env ``i``; each key of :data:`PER_ENV_OPTIONS` may be a length-``n`` list."""
    out = {}
    for key, value in (options or {}).items():
        if key == "reset_mask":
            continue
        if key in PER_ENV_OPTIONS and isinstance(value, (list, tuple, np.ndarray)):
            if len(value) != n:
                raise ValueError(f"options[{key!r}] has {len(value)} entries for {n} envs")
            out[key] = value[i].item() if isinstance(value, np.ndarray) else value[i]
        else:
            out[key] = value
    return out


def per_env_seeds(seed: int | Sequence[int | None] | None, n: int) -> list[int | None]:
    """One seed per env: ``None`` for all, ``s + i`` from an int ``s``, or a list of ``n`` seeds as given."""
    if seed is None:
        return [None] * n
    if isinstance(seed, (int, np.integer)):
        return [int(seed) + i for i in range(n)]
    seeds = list(seed)
    if len(seeds) != n:
        raise ValueError(f"got {len(seeds)} seeds for {n} envs")
    return seeds


class DrillStringVectorEnv(VectorEnv):
    """``num_envs`` drill-strings in one batch (see :class:`~drill_env.envs.DrillStringEnv`).

    Autoreset mode ``NEXT_STEP`` (Gymnasium's default): the step after an episode ends
    resets that env and returns its first observation with reward 0. Truncates itself
    after ``max_episode_steps``. ``reset(seed=s)`` seeds env ``i`` with ``s + i`` (a list
    gives one seed per env), so env ``i`` reproduces ``gym.make(...).reset(seed=s + i)``.
    """

    metadata = {"render_modes": [], "autoreset_mode": AutoresetMode.NEXT_STEP, "render_fps": 4}
    family = "DrillString"

    def __init__(
        self,
        num_envs: int = 1,
        config: str | None = None,
        preset: str | None = None,
        model_config: str | None = None,
        overrides: dict[str, Any] | list[str] | None = None,
        max_episode_steps: int | None = None,
        env_config_obj: EnvConfig | None = None,
        render_mode: str | None = None,
        **changes: Any,
    ) -> None:
        if render_mode is not None:
            raise ValueError("the vector env does not render; use the single env's render_mode='rgb_array'")
        cfg = env_config_obj or env_config(
            self.family, config=config, preset_name=preset, model_config=model_config, overrides=overrides, **changes
        )
        self.cfg = cfg
        self.num_envs = int(num_envs)
        self.batch = DrillBatch(cfg, self.num_envs)
        self.max_episode_steps = int(max_episode_steps or cfg.max_episode_steps)
        self.single_action_space = spaces.Box(-1.0, 1.0, (2,), np.float32)
        self.single_observation_space = spaces.Box(self.batch.obs_low, self.batch.obs_high, dtype=np.float32)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.metadata = {**self.metadata, "render_fps": int(round(1.0 / cfg.control_period))}
        self._autoreset = np.zeros(self.num_envs, dtype=bool)
        self._seeded = False

    def reset(
        self, *, seed: int | Sequence[int | None] | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset all envs (or those in ``options["reset_mask"]``)."""
        n = self.num_envs
        seeds = per_env_seeds(seed, n)
        mask = (
            np.ones(n, dtype=bool) if not options or "reset_mask" not in options else np.asarray(options["reset_mask"])
        )
        for i in np.nonzero(mask)[0]:
            rng = self.batch.rngs[i]
            if seeds[i] is not None or not self._seeded:
                rng, _ = seeding.np_random(seeds[i])
            self.batch.reset_index(int(i), rng, per_env_options(options, int(i), n))
        self._seeded = True
        self._autoreset[mask] = False
        return self.batch.observations(), self._reset_info()

    def _reset_info(self) -> dict[str, Any]:
        b = self.batch
        info = {
            "wob_target": b.target_wob.copy(),
            "bit_speed_target": b.target_speed.copy(),
            "stuck": b.modes == 0,
            "attractor": b.start_attractor.copy(),
        }
        return _with_masks(info, np.ones(self.num_envs, dtype=bool))

    def step(self, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """Step every env; envs whose episode ended last step are reset instead."""
        actions = np.asarray(actions, dtype=np.float64).reshape(self.num_envs, *self.single_action_space.shape)
        resetting = self._autoreset.copy()
        for i in np.nonzero(resetting)[0]:
            self.batch.reset_index(int(i), self.batch.rngs[i], None)
        active = ~resetting
        if active.all():
            rewards, info = self.batch.step(actions)
        elif active.any():
            rewards, info = self.batch.step(np.where(active[:, None], actions, 0.0), active)
        else:
            rewards, info = np.zeros(self.num_envs), {}
        truncated = active & (self.batch.steps >= self.max_episode_steps)
        terminated = np.zeros(self.num_envs, dtype=bool)
        self._autoreset = truncated | terminated
        return (
            self.batch.observations(),
            rewards.astype(np.float64),
            terminated,
            truncated,
            _with_masks(info, active),
        )

    def close_extras(self, **kwargs: Any) -> None:
        """Nothing to release (no subprocesses)."""


def _with_masks(info: dict[str, np.ndarray], mask: np.ndarray) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in info.items():
        out[k] = v
        out[f"_{k}"] = mask.copy()
    return out


class DrillRigVectorEnv(DrillStringVectorEnv):
    """The lab rig in one batch (see :class:`~drill_env.envs.DrillRigEnv`)."""

    family = "DrillRig"

    def __init__(self, num_envs: int = 1, shaft: int = 1, **kwargs: Any) -> None:
        from drill_env.envs.drill_rig import rig_kwargs

        super().__init__(num_envs, **rig_kwargs(shaft, kwargs))


class DrillRigCalibratedVectorEnv(DrillStringVectorEnv):
    """The calibrated rig in one batch (see :class:`~drill_env.envs.DrillRigCalibratedEnv`)."""

    family = "DrillRigCalibrated"
