"""Environment configuration: model, control rate, action ranges, actuator, reward weights.

One frozen dataclass, :class:`EnvConfig`, validated on construction; YAML files in
``configs/envs/`` hold the shipped defaults (``env_config`` loads them).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field, fields
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from drill_env.envs.tiers import resolve_spread
from drill_env.params import ModelParams, load_yaml, parse_overrides, preset

__all__ = [
    "RewardWeights",
    "EnvConfig",
    "env_config",
    "ENV_DEFAULTS",
    "POSTERIOR_SPLITS",
    "SUCCESS_WOB_TOL",
    "SUCCESS_SPEED_TOL",
    "posterior_draws",
    "resolve_model",
]

# what "on target" means, for the reward's precision term and the evaluation's success:
# WOB within 2 % of the target and bit speed within 5 % of rotation at the target WOB
SUCCESS_WOB_TOL = 0.02
SUCCESS_SPEED_TOL = 0.05


@dataclass(frozen=True)
class RewardWeights:
    """Weights of the reward terms (see the environment docstring for the formula)."""

    stick: float = 2.0
    wob_tracking: float = 2.0
    bit_speed_tracking: float = 1.0
    rop: float = 1.0
    effort: float = 0.05
    on_target: float = 1.0

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise ValueError(f"reward.{f.name} = {v!r} must be a finite number >= 0")


def _positive(name: str, value: float, hi: float = math.inf) -> None:
    if not (isinstance(value, (int, float)) and math.isfinite(value) and 0 < value <= hi):
        raise ValueError(f"{name} = {value!r} is out of range: allowed (0, {hi:g}]")


@dataclass(frozen=True)
class EnvConfig:
    """Everything an environment needs besides its random state.

    Actions in ``[-1, 1]`` are first shaped, ``u = sign(a) |a|^action_exponent``, then map
    to a drive command ``nominal * (1 + u0 * drive_span)`` and a WOB command
    ``target + u1 * wob_span`` (clipped to ``[0, wob_max]``): ranges centred on the
    episode's target WOB, wide enough to leave the multistable window on either side. An
    exponent above 1 gives fine resolution near the target and the full span at the ends.
    """

    model: ModelParams = field(default_factory=lambda: preset("field").replace(drive="dc_motor"))
    library: str | None = "field-dc-motor"
    map_starts: str | None = None
    curriculum_region: str | None = None
    control_period: float = 0.25
    time_step: float | None = 0.025  # None: the model's own time_step (its stiffest mode's choice)
    episode_seconds: float = 300.0
    drive_span: float = 0.3
    wob_span: float = 8000.0
    action_exponent: float = 1.0
    wob_max: float = 60000.0
    wob_rate_limit: float = 2000.0
    wob_lag: float = 1.0
    wob_noise_std: float = 50.0
    speed_bound: float = 20.0
    surface_only: bool = False
    twist_observation: bool = False
    observer: bool = False  # append the bit observer's estimates (drill_env.envs.observer)
    error_integrals: bool = False  # append the episode's integrals of the speed and WOB errors (envs.core)
    curriculum_level: int = 0
    wob_levels: tuple[float, ...] | None = None
    target_speed: float | None = None
    posterior: str | None = None
    posterior_split: str = "all"
    plant_spread: str | dict[str, float] | None = None
    drift_probability: float = 0.0
    success_tail_seconds: float = 30.0
    reward: RewardWeights = field(default_factory=RewardWeights)

    def __post_init__(self) -> None:
        _positive("control_period", self.control_period, 60.0)
        if self.time_step is None:
            object.__setattr__(self, "time_step", self.model.time_step)
        _positive("time_step", self.time_step, self.control_period)
        n = self.control_period / self.time_step
        if abs(n - round(n)) > 1e-9:
            raise ValueError(
                f"control_period = {self.control_period} s must be a whole number of time_step = {self.time_step} s"
            )
        _positive("episode_seconds", self.episode_seconds, 86400.0)
        _positive("drive_span", self.drive_span, 1.0)
        _positive("wob_span", self.wob_span)
        _positive("wob_max", self.wob_max)
        if not (isinstance(self.action_exponent, (int, float)) and 1.0 <= self.action_exponent <= 5.0):
            raise ValueError(f"action_exponent = {self.action_exponent!r} is out of range: allowed [1, 5]")
        _positive("wob_rate_limit", self.wob_rate_limit)
        _positive("wob_lag", self.wob_lag, 3600.0)
        _positive("speed_bound", self.speed_bound, 1e4)
        _positive("success_tail_seconds", self.success_tail_seconds, 86400.0)
        if not (math.isfinite(self.wob_noise_std) and self.wob_noise_std >= 0):
            raise ValueError(f"wob_noise_std = {self.wob_noise_std} must be finite and >= 0")
        if self.target_speed is not None:
            _positive("target_speed", self.target_speed, self.speed_bound)
        if self.wob_levels is not None:
            object.__setattr__(self, "wob_levels", tuple(float(w) for w in self.wob_levels))
            if not self.wob_levels or not all(0 < w <= self.wob_max for w in self.wob_levels):
                raise ValueError(f"wob_levels = {self.wob_levels} must be WOBs in (0, wob_max = {self.wob_max:g}] N")
        if self.posterior_split not in POSTERIOR_SPLITS:
            raise ValueError(f"posterior_split = {self.posterior_split!r} is not allowed: one of {POSTERIOR_SPLITS}")
        if self.posterior is not None:
            path = posterior_path(self.posterior)
            if not path.exists():
                raise ValueError(
                    f"posterior = {self.posterior!r}: no such samples file (or a shipped name: "
                    f"{', '.join(SHIPPED_POSTERIORS)})"
                )
        if not (isinstance(self.drift_probability, (int, float)) and 0.0 <= self.drift_probability <= 1.0):
            raise ValueError(f"drift_probability = {self.drift_probability!r} is out of range: allowed [0, 1]")
        if self.plant_spread is not None:
            object.__setattr__(self, "plant_spread", resolve_spread(self.plant_spread))
        if self.curriculum_region is not None and self.map_starts is None:
            raise ValueError(f"curriculum_region = {self.curriculum_region!r} needs map_starts (e.g. 'field-dc-motor')")
        if not (isinstance(self.curriculum_level, int) and 0 <= self.curriculum_level <= 4):
            raise ValueError(f"curriculum_level = {self.curriculum_level!r} is out of range: allowed 0..4")

    def shape_action(self, a: np.ndarray) -> np.ndarray:
        """Normalised action ``a`` in ``[-1, 1]`` to the span fraction ``sign(a) |a|^p``."""
        return np.sign(a) * np.abs(a) ** self.action_exponent

    def action_for(self, u: np.ndarray | float) -> np.ndarray:
        """Inverse of :meth:`shape_action`: the action that commands span fraction ``u``."""
        u = np.clip(np.asarray(u, dtype=np.float64), -1.0, 1.0)
        return np.sign(u) * np.abs(u) ** (1.0 / self.action_exponent)

    @property
    def substeps(self) -> int:
        """Integrator steps per control step."""
        return int(round(self.control_period / self.time_step))

    @property
    def max_episode_steps(self) -> int:
        """Control steps per episode."""
        return int(round(self.episode_seconds / self.control_period))

    @property
    def success_tail_steps(self) -> int:
        """Control steps at the end of an episode that the success rule judges (all, if the episode is shorter)."""
        return min(int(round(self.success_tail_seconds / self.control_period)), self.max_episode_steps)

    @property
    def delay_steps(self) -> int:
        """Measurement delay in whole control periods."""
        return int(round(self.model.measurement_delay / self.control_period))

    @property
    def nominal_command(self) -> float:
        """The drive's nominal command: voltage (V) or table torque (N m)."""
        return self.model.drive_command

    @property
    def current_bound(self) -> float:
        """Largest armature current the drive can carry (A), for the observation bounds."""
        m = self.model
        return 2.0 * m.voltage_max / m.armature_resistance

    def replace(self, **changes: Any) -> EnvConfig:
        """Copy with changes (validated)."""
        return dataclasses.replace(self, **changes)

    @staticmethod
    def evaluation_settings() -> dict[str, Any]:
        """The settings a training run's evaluation env takes: the benchmark's starts (curriculum level 3)."""
        return {"curriculum_level": 3}


POSTERIOR_SPLITS = ("all", "train", "eval")
"""Which posterior draws an env samples: all, the even-numbered (train) or the odd-numbered (eval).

Training on ``train`` and evaluating on ``eval`` keeps the evaluation's models unseen.
"""


SHIPPED_POSTERIORS = (
    "rig-calibrated",
    "rig-calibrated-0.4",
    "rig-calibrated-16s",
    "rig-calibrated-free",
    "rig-calibrated-memory",
)
"""Posterior draws shipped beside the calibrated presets of the same names."""


def posterior_path(spec: str) -> Path:
    """The samples file of ``spec``: a path, or a shipped name (:data:`SHIPPED_POSTERIORS`)."""
    if spec in SHIPPED_POSTERIORS:
        return Path(str(resources.files("drill_env") / "data" / f"{spec}-samples.csv"))
    return Path(spec)


def posterior_draws(spec: str, split: str = "all") -> list[dict[str, float]]:
    """Posterior draws (model-field dicts) of ``spec``, restricted to ``split``."""
    from drill_env.params import read_samples

    draws = read_samples(posterior_path(spec))
    if split == "train":
        return draws[0::2]
    if split == "eval":
        return draws[1::2]
    return draws


def resolve_model(spec: str) -> ModelParams:
    """A model from a preset name or a YAML model file (what ``model=`` accepts)."""
    from drill_env.params import PRESETS

    if spec in PRESETS:
        return preset(spec)
    path = Path(spec)
    if not path.exists():
        raise ValueError(f"model = {spec!r} is neither a preset ({', '.join(sorted(PRESETS))}) nor a model file")
    return load_yaml(path)


def _config_dir() -> Path:
    return Path(str(resources.files("drill_env") / "envs" / "configs"))


ENV_DEFAULTS = {
    "DrillString": "drill_string.yaml",
    "DrillRig": "drill_rig.yaml",
    "DrillRigCalibrated": "drill_rig_calibrated.yaml",
}


def env_config(
    name: str = "DrillString",
    *,
    config: str | None = None,
    preset_name: str | None = None,
    model_config: str | None = None,
    overrides: dict[str, Any] | list[str] | None = None,
    **env_changes: Any,
) -> EnvConfig:
    """Build an :class:`EnvConfig`: the shipped YAML of ``name`` (or ``config``), then changes.

    ``preset_name``/``model_config`` replace the model, as does ``model=`` (a preset name
    or a model file, e.g. one written by ``calibrate``); ``overrides`` change model
    parameters (a dict or ``NAME=VALUE`` strings), other keywords change env fields.
    """
    path = Path(config) if config else _config_dir() / ENV_DEFAULTS[name]
    data = yaml.safe_load(path.read_text()) or {}
    model_spec = data.pop("model", {}) or {}
    reward = RewardWeights(**(data.pop("reward", {}) or {}))
    known = {f.name for f in fields(EnvConfig)} - {"model", "reward"}
    unknown = set(data) - known
    if unknown:
        raise ValueError(f"{path}: unknown key(s) {sorted(unknown)}; known: {sorted(known)}")
    base_preset = model_spec.pop("preset", "field")
    model = preset(preset_name or base_preset)
    if model_config:
        model = load_yaml(model_config)  # a whole model file: the env YAML's model changes do not apply
    elif model_spec:
        model = model.replace(**model_spec)
    if isinstance(env_changes.get("model"), (str, Path)):
        model = resolve_model(str(env_changes.pop("model")))
    if isinstance(overrides, list):
        overrides = parse_overrides(overrides)
    if overrides:
        model = model.replace(**overrides)
    if "reward" in env_changes and isinstance(env_changes["reward"], dict):
        env_changes["reward"] = dataclasses.replace(reward, **env_changes["reward"])
    cfg = EnvConfig(model=model, reward=reward, **data)
    return cfg.replace(**env_changes) if env_changes else cfg
