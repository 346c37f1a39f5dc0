"""Stable-Baselines3 ``VecEnv`` on the native batch (no subprocesses, one kernel call a step)."""

from __future__ import annotations

from typing import Any, Sequence

import gymnasium as gym
import numpy as np
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvIndices, VecEnvObs, VecEnvStepReturn

from drill_env.envs.vector import DrillStringVectorEnv

__all__ = ["SB3VecEnv", "make_sb3_vec_env"]


class SB3VecEnv(VecEnv):
    """SB3 view of a :class:`DrillStringVectorEnv` (or the rig's).

    SB3 semantics: an env whose episode ends is reset at once; its info carries
    ``terminal_observation`` and ``TimeLimit.truncated``, and the returned observation is
    the new episode's first.
    """

    def __init__(self, vec: DrillStringVectorEnv) -> None:
        self.vec = vec
        super().__init__(vec.num_envs, vec.single_observation_space, vec.single_action_space)
        self._actions: np.ndarray | None = None
        self._seeds: list[int | None] = [None] * vec.num_envs
        self._options: list[dict[str, Any]] = [{} for _ in range(vec.num_envs)]
        self.render_mode = None

    def reset(self) -> VecEnvObs:
        """Reset every env (seeds from :meth:`seed`, options from ``set_options``)."""
        seeds = self._seeds if any(s is not None for s in self._seeds) else None
        options = None
        if any(self._options):
            keys = set().union(*self._options)
            options = {k: [o.get(k) for o in self._options] for k in keys}
        obs, _ = self.vec.reset(seed=seeds, options=options)
        self._seeds = [None] * self.num_envs
        self._reset_infos = [{} for _ in range(self.num_envs)]
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        """Store the actions for :meth:`step_wait`."""
        self._actions = np.asarray(actions)

    def step_wait(self) -> VecEnvStepReturn:
        """Step, then reset finished envs right away (SB3 autoreset)."""
        b = self.vec.batch
        rewards, info = b.step(self._actions)
        obs = b.observations()
        truncated = b.steps >= self.vec.max_episode_steps
        dones = truncated.copy()
        # one list per key, then one dict per env: indexing numpy arrays element by element costs
        # a tenth of a PPO rollout's time on the lumped string
        keys = list(info)
        columns = [np.asarray(v).tolist() for v in info.values()]
        infos: list[dict[str, Any]] = [dict(zip(keys, row)) for row in zip(*columns)] if keys else [{} for _ in dones]
        for i in np.nonzero(dones)[0]:
            infos[i]["terminal_observation"] = obs[i].copy()
            infos[i]["TimeLimit.truncated"] = True
            infos[i]["episode_steps"] = int(b.steps[i])
            b.reset_index(int(i), b.rngs[i], None)
        if dones.any():
            obs = b.observations()
        return obs, rewards.astype(np.float32), dones, infos

    def close(self) -> None:
        """Nothing to release."""

    def seed(self, seed: int | None = None) -> Sequence[None | int]:
        """Seed env ``i`` with ``seed + i`` at the next reset."""
        if seed is None:
            return [None] * self.num_envs
        self._seeds = [seed + i for i in range(self.num_envs)]
        return self._seeds

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        """Attribute of the vector env, repeated per env (``render_mode``, ``cfg``, ...)."""
        value = getattr(self.vec, attr_name)
        return [value for _ in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        """Set an attribute on the vector env (``curriculum_level`` changes the config)."""
        if attr_name == "curriculum_level":
            self.vec.batch.cfg = self.vec.batch.cfg.replace(curriculum_level=int(value))
            self.vec.cfg = self.vec.batch.cfg
            return
        setattr(self.vec, attr_name, value)

    def env_method(
        self, method_name: str, *method_args: Any, indices: VecEnvIndices = None, **kwargs: Any
    ) -> list[Any]:
        """Call a method of the vector env once, result repeated per env."""
        result = getattr(self.vec, method_name)(*method_args, **kwargs)
        return [result for _ in self._get_indices(indices)]

    def env_is_wrapped(self, wrapper_class: type[gym.Wrapper], indices: VecEnvIndices = None) -> list[bool]:
        """No Gymnasium wrappers inside the native batch."""
        return [False for _ in self._get_indices(indices)]

    def get_images(self) -> Sequence[np.ndarray | None]:
        """No rendering in the batch."""
        return [None] * self.num_envs


def make_sb3_vec_env(env_id: str = "drill_env/DrillString-v0", num_envs: int = 8, **kwargs: Any) -> SB3VecEnv:
    """An :class:`SB3VecEnv` for a registered id (``kwargs`` as for ``gym.make_vec``)."""
    vec = gym.make_vec(env_id, num_envs=num_envs, vectorization_mode="vector_entry_point", **kwargs)
    return SB3VecEnv(vec.unwrapped if hasattr(vec, "unwrapped") else vec)
