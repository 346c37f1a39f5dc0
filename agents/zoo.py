"""rl-zoo hyperparameter files: one entry per env id, plus a ``default``."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

__all__ = [
    "BEST_CONFIGS",
    "CONFIGS",
    "default_config",
    "linear_schedule",
    "rate_schedules",
    "load_hyperparams",
    "parse_policy_kwargs",
    "read_yaml_mapping",
]

CONFIGS = Path(__file__).resolve().parents[1] / "configs"
"""The shipped zoo files (``configs/`` at the repository's root)."""

# the names a zoo file's policy_kwargs may use besides literals: what SB3 policies take,
# in the zoo's spellings (nn., th.optim.) and torch's own
_ACTIVATIONS = ("ReLU", "Tanh", "ELU", "LeakyReLU", "SiLU", "GELU")
_OPTIMISERS = ("Adam", "AdamW", "RMSprop", "SGD")
_POLICY_NAMES = {
    **{f"{head}.{a}": ("torch.nn", a) for head in ("nn", "torch.nn") for a in _ACTIVATIONS},
    **{f"{head}.{o}": ("torch.optim", o) for head in ("th.optim", "torch.optim") for o in _OPTIMISERS},
}


def parse_policy_kwargs(text: str, where: str = "policy_kwargs") -> dict[str, Any]:
    """A zoo file's ``policy_kwargs`` string, such as ``"dict(net_arch=[64, 64], activation_fn=nn.ReLU)"``.

    Parsed with :mod:`ast`, never evaluated: the ``dict(...)`` call or a ``{...}`` literal,
    holding literals (numbers, strings, booleans, None, lists, tuples, dicts) and the
    activation functions and optimisers SB3 policies take (``nn.ReLU``, ``th.optim.Adam``,
    ...). Anything else is refused in one line naming it.
    """
    import ast
    import importlib

    def refuse(node: ast.AST, why: str) -> ValueError:
        return ValueError(
            f"{where}: {ast.unparse(node)!r} {why}; allowed: literals and {', '.join(sorted(_POLICY_NAMES))}"
        )

    def dotted(node: ast.AST) -> str | None:
        if isinstance(node, ast.Name):
            return node.id
        if isinstance(node, ast.Attribute):
            head = dotted(node.value)
            return None if head is None else f"{head}.{node.attr}"
        return None

    def value(node: ast.AST) -> Any:
        if isinstance(node, ast.Constant):
            return node.value
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
            inner = value(node.operand)
            if isinstance(inner, (int, float)) and not isinstance(inner, bool):
                return -inner if isinstance(node.op, ast.USub) else inner
            raise refuse(node, "is not a number")
        if isinstance(node, (ast.List, ast.Tuple)):
            items = [value(e) for e in node.elts]
            return items if isinstance(node, ast.List) else tuple(items)
        if isinstance(node, ast.Dict):
            if any(k is None for k in node.keys):
                raise refuse(node, "unpacks a mapping")
            return {value(k): value(v) for k, v in zip(node.keys, node.values)}
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id == "dict" and not node.args:
            if any(k.arg is None for k in node.keywords):
                raise refuse(node, "unpacks a mapping")
            return {k.arg: value(k.value) for k in node.keywords}
        name = dotted(node)
        if name is not None and name in _POLICY_NAMES:
            module, attr = _POLICY_NAMES[name]
            return getattr(importlib.import_module(module), attr)
        raise refuse(node, "is not allowed")

    try:
        tree = ast.parse(text.strip(), mode="eval")
    except SyntaxError as exc:
        raise ValueError(f"{where}: {text!r} is not a Python expression ({exc.msg})") from None
    out = value(tree.body)
    if not isinstance(out, dict):
        raise ValueError(f"{where}: {text!r} must be dict(...) or a {{...}} mapping")
    return out


def read_yaml_mapping(path: str, what: str) -> dict[str, Any]:
    """The YAML mapping in ``path`` (parameter ``config``), with one-line errors naming the file."""
    from drill_env.errors import ParameterError

    if not Path(path).is_file():
        raise ParameterError.about("config", f"{path}: no such file ({what})")
    try:
        data = yaml.safe_load(Path(path).read_text()) or {}
    except yaml.YAMLError as exc:
        raise ParameterError.about("config", f"{path}: not valid YAML ({str(exc).splitlines()[0]})") from None
    if not isinstance(data, dict):
        raise ParameterError.about("config", f"{path}: expected a mapping, not a {type(data).__name__}")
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


def rate_schedules(hp: dict[str, Any]) -> dict[str, Any]:
    """``hp``'s rates given as the rl-zoo's linear schedules, as schedules: ``"lin_3e-4"`` decays from 3e-4 to 0.

    ``learning_rate`` and ``clip_range``; ``ValueError`` naming the key where the string is no number.
    """
    out: dict[str, Any] = {}
    for key in ("learning_rate", "clip_range"):
        if isinstance(hp.get(key), str) and hp[key].startswith("lin_"):
            try:
                start = float(hp[key][4:])
            except ValueError:
                raise ValueError(f"{key} = {hp[key]!r}: expected lin_<number>, e.g. lin_3e-4") from None
            out[key] = linear_schedule(start)
    return out


BEST_CONFIGS: dict[tuple[str, str, str], str] = {
    ("drill_env/DrillString-v0", "ppo", "sb3"): "ppo_integral.yml",  # ppo.yml: the nominal plant only
    ("drill_env/DrillString-v0", "ppo", "sbx"): "ppo_integral_sbx.yml",  # make train's (ppo_sbx.yml: nominal plant)
    ("drill_env/DrillString-v0", "ppo_lstm", "sb3"): "ppo_lstm_robust.yml",
    ("drill_env/DrillString-v0", "sac", "sbx"): "sac_integral_decay.yml",  # sac_integral.yml: a constant rate
    ("drill_env/DrillString-v0", "tqc", "sbx"): "tqc_integral.yml",  # *_sbx.yml: the nominal plant
    ("drill_env/DrillString-v0", "crossq", "sbx"): "crossq_integral.yml",
    ("drill_env/DrillRig-v0", "ppo", "sb3"): "ppo_rig.yml",
    ("drill_env/DrillRigCalibrated-v0", "ppo", "sb3"): "ppo_rig_residual.yml",
    ("drill_env/DrillRigCalibrated-v0", "ppo_lstm", "sb3"): "ppo_lstm_rig.yml",
    ("drill_env/DrillStringWave-v0", "ppo", "sb3"): "ppo_wave.yml",
}
"""The config a run takes without ``--config``: per (env, algorithm, library), the shipped entry
docs/results.md names as the best; any other combination takes ``configs/<algo>.yml``."""


def default_config(env: str, algo: str, library: str) -> tuple[str, str | None]:
    """The config file a run takes without ``--config``, and a line saying why (or ``None``)."""
    name = BEST_CONFIGS.get((env, algo, library))
    if name is not None:
        why = f"config configs/{name}: the best shipped entry for {env} and {algo} (docs/results.md)"
        return str(CONFIGS / name), why
    if (env, algo, "sbx") in BEST_CONFIGS and library == "sb3":
        best = BEST_CONFIGS[(env, algo, "sbx")]
        return str(CONFIGS / f"{algo}.yml"), (
            f"config configs/{algo}.yml on SB3; the results' {algo} is the JAX route: "
            f"--library sbx (configs/{best}), pip install 'drill_env[sbx]'"
        )
    return str(CONFIGS / f"{algo}.yml"), None
