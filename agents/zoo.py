"""rl-zoo hyperparameter files: one entry per env id, plus a ``default``."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

__all__ = ["linear_schedule", "load_hyperparams", "read_yaml_mapping"]


def read_yaml_mapping(path: str, what: str) -> dict[str, Any]:
    """The YAML mapping in ``path`` (``--config``), with one-line errors naming the file."""
    if not Path(path).is_file():
        raise ValueError(f"--config {path}: no such file ({what})")
    try:
        data = yaml.safe_load(Path(path).read_text()) or {}
    except yaml.YAMLError as exc:
        raise ValueError(f"--config {path}: not valid YAML ({str(exc).splitlines()[0]})") from None
    if not isinstance(data, dict):
        raise ValueError(f"--config {path}: expected a mapping, not a {type(data).__name__}")
    return data


def load_hyperparams(path: str, env_id: str) -> dict[str, Any]:
    """The config entry for ``env_id`` (or ``default``), rl-zoo style."""
    data = read_yaml_mapping(path, "a zoo-style YAML, e.g. configs/ppo.yml")
    if env_id in data:
        return dict(data[env_id])
    if "default" in data:
        return dict(data["default"])
    raise ValueError(f"{path}: no entry for {env_id!r} and no 'default:' entry")


class linear_schedule:  # noqa: N801  (named like the rl-zoo's helper; a class so a saved model pickles it)
    """``progress_remaining * start``: the rl-zoo's ``lin_<start>`` schedule."""

    def __init__(self, start: float) -> None:
        self.start = start

    def __call__(self, progress_remaining: float) -> float:
        """Value at ``progress_remaining`` (1 at the start of training, 0 at the end)."""
        return progress_remaining * self.start
