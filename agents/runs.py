"""Run folders that ``train.py`` writes: how a policy was trained (:class:`RunRecord`), and the policy itself."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

__all__ = ["RunRecord", "load_policy", "read_run"]


def load_policy(path: str, algo_name: str | None, library: str = "sb3") -> Any:
    """The model at ``path`` and the VecNormalize statistics beside it (or None)."""
    from agents.algorithms import algorithm_class

    p = Path(path)
    if not p.exists():
        from drill_env.errors import ParameterError

        raise ParameterError.about("policy", f"{path!r} not found")
    if algo_name is None:  # a model without its run folder: guess from the path
        algo_name = "sac" if "sac" in p.as_posix().lower() else "ppo"
    algo = algorithm_class(algo_name, library)
    model = algo.load(p, device="cpu") if library == "sb3" else algo.load(p)
    norm = p.parent / "vecnormalize.pkl"
    stats = None
    if norm.exists():
        import pickle

        with open(norm, "rb") as fh:
            stats = pickle.load(fh)
    return model, stats


@dataclass(frozen=True)
class RunRecord:
    """How a run folder's policy was trained, from its ``args.yml`` and ``config.yml``.

    A policy is evaluated on the env it learned (a surface-only policy cannot even read
    a full observation), with the frame stack it learned on.
    """

    algo: str | None  # None for a folder without args.yml
    env_kwargs: dict[str, Any]  # the config's env_kwargs, then the command line's
    frame_stack: int  # 1 = none
    label: str  # "PPO [64, 64] seed 0 (1M steps)"; the folder path without args.yml
    normalized: bool = False  # trained on VecNormalize statistics: vecnormalize.pkl must be beside the model
    library: str = "sb3"  # sb3 (PyTorch) or sbx (JAX): the library the model was saved by
    residual: str | None = None  # a residual policy's controller (agents.residual), or None
    residual_scale: float = 0.5  # and the scale of the policy's output


def _net_arch(policy_kwargs: Any, folder: Path) -> list[int] | dict[str, Any] | None:
    """The network shape in a config's ``policy_kwargs``: a mapping, or the zoo's string as train.py parses it."""
    if not policy_kwargs:
        return None
    if isinstance(policy_kwargs, str):
        from agents.zoo import parse_policy_kwargs

        policy_kwargs = parse_policy_kwargs(policy_kwargs, where=f"{folder / 'config.yml'}: policy_kwargs")
    return policy_kwargs.get("net_arch")


def read_run(folder: str | Path) -> RunRecord:
    """The :class:`RunRecord` of a run folder written by ``train.py``."""
    folder = Path(folder)

    def load(name: str) -> dict[str, Any]:
        path = folder / name
        return (yaml.safe_load(path.read_text()) or {}) if path.exists() else {}

    args = load("args.yml")
    hp = next(iter(load("config.yml").values()), None) or {}  # one entry: the run's env id
    env_kwargs = {**(hp.get("env_kwargs") or {}), **(args.get("env_kwargs") or {})}
    if args:
        arch = _net_arch(hp.get("policy_kwargs"), folder)
        label = f"{str(args.get('algo', '?')).upper()}{f' {arch}' if arch else ''} seed {args.get('seed', '?')}"
        steps = args.get("timesteps") or hp.get("n_timesteps")
        if steps:
            label += f" ({float(steps) / 1e6:g}M steps)" if steps >= 1e6 else f" ({float(steps) / 1e3:g}k steps)"
        if env_kwargs.get("surface_only"):
            label += ", surface only"
        if env_kwargs.get("observer"):
            label += ", bit observer"
        if env_kwargs.get("error_integrals"):
            label += ", error integrals"
        if env_kwargs.get("plant_spread"):
            label += ", randomised plant"
        if env_kwargs.get("drift_probability"):
            label += " and drift" if env_kwargs.get("plant_spread") else ", trained with drift"
        if env_kwargs.get("episode_seconds"):
            label += f", {float(env_kwargs['episode_seconds']):g} s training episodes"
        if env_kwargs.get("reward"):
            label += ", trained on reward weights of its own"
        if hp.get("select_best", "return") != "return":
            label += f", {hp['select_best']} model kept"
        if env_kwargs.get("well"):  # the wave tier's well, when not the default one
            label += f", {env_kwargs['well']}"
        if env_kwargs.get("mode") == "setpoint":  # the wave tier's advisory mode: the drive it sets
            label += f", setpoint of {env_kwargs.get('drive', 'stiff')}"
    else:
        label = str(folder)
    normalized = bool(args) and bool(hp.get("normalize", True))  # train.py's default
    library = str(args.get("library", "sb3"))
    if library != "sb3":
        algo = str(args.get("algo", "?")).upper()
        label = label.replace(algo, f"{algo} ({library})", 1)
    residual = hp.get("residual")
    scale = float(hp.get("residual_scale", 0.5))
    if residual and args:
        label += f", residual on {residual} (x{scale:g})"
    frame_stack = int(hp.get("frame_stack", 1) or 1)
    return RunRecord(args.get("algo"), env_kwargs, frame_stack, label, normalized, library, residual, scale)
