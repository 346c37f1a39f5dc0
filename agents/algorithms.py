"""The learning algorithms ``train.py`` offers, by rl-zoo name and library, imported on demand.

Two libraries implement the off-policy ones:

``sb3``
    Stable-Baselines3 and sb3-contrib, on PyTorch (the default; always installed).
``sbx``
    Stable Baselines Jax, on JAX: the same algorithms behind the same API, with the
    gradient step compiled by XLA, several times faster on a CPU (``bench --suite
    training`` prints both). An optional extra: ``pip install 'drill_env[sbx]'``.

A run folder's ``args.yml`` records both names, so evaluation loads the class it was
trained with.
"""

from __future__ import annotations

import importlib
from typing import Any

from drill_env.errors import ParameterError

__all__ = ["ALGOS", "LIBRARIES", "algorithm_class", "check_algorithm", "device_kwargs"]

LIBRARIES = ("sb3", "sbx")
"""Libraries an algorithm can come from (see the module docstring)."""

_CLASSES: dict[tuple[str, str], tuple[str, str]] = {
    ("ppo", "sb3"): ("stable_baselines3", "PPO"),
    ("sac", "sb3"): ("stable_baselines3", "SAC"),
    ("ppo_lstm", "sb3"): ("sb3_contrib", "RecurrentPPO"),
    ("tqc", "sb3"): ("sb3_contrib", "TQC"),
    ("crossq", "sb3"): ("sb3_contrib", "CrossQ"),
    ("ppo", "sbx"): ("sbx", "PPO"),
    ("sac", "sbx"): ("sbx", "SAC"),
    ("tqc", "sbx"): ("sbx", "TQC"),
    ("crossq", "sbx"): ("agents.sbx_crossq", "CrossQ"),  # sbx's, its learning rate following a schedule
}
ALGOS = ("ppo", "sac", "ppo_lstm", "tqc", "crossq")
"""rl-zoo names: ``ppo_lstm`` is sb3-contrib's RecurrentPPO, ``tqc`` and ``crossq`` are off-policy like SAC."""

OFF_POLICY = ("sac", "tqc", "crossq")
"""Algorithms with a replay buffer (their hyperparameters differ from PPO's)."""


def check_algorithm(algo: str, library: str = "sb3") -> None:
    """Raise ``ValueError`` naming the field and the allowed values unless ``algo`` exists in ``library``."""
    if algo not in ALGOS:
        raise ParameterError("algo", f"{{name}} {algo!r} is unknown: allowed {', '.join(ALGOS)}")
    if library not in LIBRARIES:
        raise ParameterError("library", f"{{name}} {library!r} is unknown: allowed {', '.join(LIBRARIES)}")
    if (algo, library) not in _CLASSES:
        offered = ", ".join(a for a, lib in _CLASSES if lib == library)
        raise ParameterError("algo", f"{{name}} {algo} is not in the {library} library: allowed there {offered}")


def device_kwargs(library: str) -> dict[str, str]:
    """The device keyword a model of ``library`` takes: SB3's the CPU; sbx's run on JAX's own device, with none."""
    return {"device": "cpu"} if library == "sb3" else {}


def algorithm_class(algo: str, library: str = "sb3") -> Any:
    """The model class of ``algo`` in ``library`` (imported now: torch and jax load slowly)."""
    check_algorithm(algo, library)
    module, name = _CLASSES[(algo, library)]
    try:
        return getattr(importlib.import_module(module), name)
    except ImportError as exc:
        if library == "sbx":
            raise ValueError(
                f"--library sbx needs Stable Baselines Jax, which is not installed ({exc}): "
                "pip install 'drill_env[sbx]'"
            ) from None
        raise
