"""Gymnasium environments on the simulator kernels and the continuation's attractor library."""

from importlib import import_module
from typing import Any

_LAZY = {
    "EnvConfig": "drill_env.envs.config",
    "RewardWeights": "drill_env.envs.config",
    "env_config": "drill_env.envs.config",
    "DrillRigCalibratedEnv": "drill_env.envs.drill_rig",
    "DrillRigEnv": "drill_env.envs.drill_rig",
    "DrillStringEnv": "drill_env.envs.drill_string",
    "DrillRigCalibratedVectorEnv": "drill_env.envs.vector",
    "DrillRigVectorEnv": "drill_env.envs.vector",
    "DrillStringVectorEnv": "drill_env.envs.vector",
}


def __getattr__(name: str) -> Any:
    """The env classes and config, imported on first access (``register_envs`` needs none of them)."""
    if name in _LAZY:
        value = getattr(import_module(_LAZY[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'drill_env.envs' has no attribute {name!r}")


def __dir__() -> list[str]:
    """Module attributes with the lazy names."""
    return sorted(set(globals()) | set(_LAZY))


__all__ = [
    "DrillRigCalibratedEnv",
    "DrillRigCalibratedVectorEnv",
    "DrillRigEnv",
    "DrillRigVectorEnv",
    "DrillStringEnv",
    "DrillStringVectorEnv",
    "EnvConfig",
    "RewardWeights",
    "env_config",
    "register_envs",
]


def register_envs() -> None:
    """Register ``drill_env/DrillString-v0``, ``DrillRig-v0`` and ``DrillRigCalibrated-v0`` (idempotent)."""
    import gymnasium as gym

    for name, single, vector in (
        ("DrillString", "drill_env.envs.drill_string:DrillStringEnv", "drill_env.envs.vector:DrillStringVectorEnv"),
        ("DrillRig", "drill_env.envs.drill_rig:DrillRigEnv", "drill_env.envs.vector:DrillRigVectorEnv"),
        (
            "DrillRigCalibrated",
            "drill_env.envs.drill_rig:DrillRigCalibratedEnv",
            "drill_env.envs.vector:DrillRigCalibratedVectorEnv",
        ),
    ):
        env_id = f"drill_env/{name}-v0"
        if env_id in gym.registry:
            continue
        # no registry step limit: each env truncates itself at its own config's episode
        # length (episode_seconds / control_period), so changing either changes the episode
        gym.register(id=env_id, entry_point=single, vector_entry_point=vector)
