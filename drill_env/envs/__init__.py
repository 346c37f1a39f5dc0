"""Gymnasium environments on the simulator kernels and the continuation's attractor library."""

from drill_env.lazy import lazy_attributes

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
    "DrillStringWaveEnv": "drill_env.envs.drill_string_wave",
    "DrillStringWaveVectorEnv": "drill_env.envs.drill_string_wave",
    "WaveEnvConfig": "drill_env.envs.drill_string_wave",
}


__all__ = [*_LAZY, "register_envs"]

__getattr__, __dir__ = lazy_attributes(__name__, _LAZY)


def register_envs() -> None:
    """Register the ``drill_env/`` ids: DrillString, DrillRig, DrillRigCalibrated, DrillStringWave (idempotent)."""
    import gymnasium as gym

    for name, single, vector in (
        ("DrillString", "drill_env.envs.drill_string:DrillStringEnv", "drill_env.envs.vector:DrillStringVectorEnv"),
        ("DrillRig", "drill_env.envs.drill_rig:DrillRigEnv", "drill_env.envs.vector:DrillRigVectorEnv"),
        (
            "DrillRigCalibrated",
            "drill_env.envs.drill_rig:DrillRigCalibratedEnv",
            "drill_env.envs.vector:DrillRigCalibratedVectorEnv",
        ),
        (
            "DrillStringWave",
            "drill_env.envs.drill_string_wave:DrillStringWaveEnv",
            "drill_env.envs.drill_string_wave:DrillStringWaveVectorEnv",
        ),
    ):
        env_id = f"drill_env/{name}-v0"
        if env_id in gym.registry:
            continue
        # no registry step limit: each env truncates itself at its own config's episode
        # length (episode_seconds / control_period), so changing either changes the episode
        gym.register(id=env_id, entry_point=single, vector_entry_point=vector)
