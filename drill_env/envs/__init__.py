"""Gymnasium environments on the simulator kernels and the continuation's attractor library."""

from drill_env.envs.config import EnvConfig, RewardWeights, env_config
from drill_env.envs.drill_rig import DrillRigCalibratedEnv, DrillRigEnv
from drill_env.envs.drill_string import DrillStringEnv
from drill_env.envs.vector import DrillRigCalibratedVectorEnv, DrillRigVectorEnv, DrillStringVectorEnv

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
