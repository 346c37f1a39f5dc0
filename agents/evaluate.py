r"""Evaluate a trained policy or a classical controller on a drill_env environment.

    python -m agents.evaluate --env drill_env/DrillString-v0 --controller soft-torque \\
        --episodes 20 --seed 0 --json out.json --plot out.png
    python -m agents.evaluate --policy runs/ppo/best_model.zip --episodes 20

Episodes start in stick-slip (S2) or permanent sticking (S3), alternating, at target
WOBs drawn across the multistable window from fixed seeds, so every method meets the
same starts (on the rig, which has no window: from rest at its three friction levels).
Per-episode and aggregate metrics (:mod:`agents.metrics`) go to JSON; the plot shows
the first episode the way the paper's Fig. 10 does.
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import yaml

import drill_env  # noqa: F401  (registers the ids)
from agents.baselines import CONTROLLERS, make_controller
from agents.metrics import EpisodeTrace, episode_metrics
from drill_env.cli_support import error_text
from drill_env.errors import ParameterError
from drill_env.io import atomic_write_text, interruptible, jsonable


def surface_only_kwargs(env_id: str, env_kwargs: dict[str, Any] | None = None) -> dict[str, Any]:
    """``env_kwargs`` with the benchmark's surface variant: what a real rig offers.

    No bit encoder, and every reading (top encoder, motor current, hook load, all noisy)
    one control period of the env late: 0.25 s on the field string, 0.05 s on the rig.
    """
    env_kwargs = dict(env_kwargs or {})
    probe = gym.make(env_id, **env_kwargs).unwrapped
    overrides = {**(env_kwargs.get("overrides") or {}), "measurement_delay": probe.cfg.control_period}
    return {**env_kwargs, "surface_only": True, "overrides": overrides}


# episode length and success window of training episodes: a run trained on shorter episodes
# (more starts from rest per step) is evaluated, and its best model chosen, on the env's own
EPISODE_KEYS = ("episode_seconds", "success_tail_seconds")
# env keywords that shape training only; a run's evaluation leaves them out
TRAINING_ONLY = (
    "plant_spread",
    "drift_probability",
    "curriculum_level",
    "curriculum_region",
    "posterior_split",
    *EPISODE_KEYS,
)

__all__ = [
    "EPISODE_KEYS",
    "TRAINING_ONLY",
    "surface_only_kwargs",
    "RunRecord",
    "evaluate",
    "episode_starts",
    "parse_env_kwargs",
    "add_set_argument",
    "model_overrides",
    "read_run",
    "run_episode",
    "run_episodes",
    "main",
]


def add_set_argument(parser: argparse.ArgumentParser) -> None:
    """``--set NAME=VALUE`` for model parameters, as on every command that builds a model."""
    parser.add_argument(
        "--set", action="append", default=[], metavar="NAME=VALUE", help="override one model parameter (repeatable)"
    )


def model_overrides(items: list[str]) -> dict[str, Any]:
    """Env keywords for ``--set`` items: the env's model overrides (checked when it is built)."""
    from drill_env.params import parse_overrides

    return {"overrides": parse_overrides(items)} if items else {}


def parse_env_kwargs(items: list[str] | None) -> dict[str, Any]:
    """Zoo-style ``--env-kwargs KEY:VALUE ...`` (values read as YAML) into a dict."""
    from drill_env.cli_support import split_assignment

    pairs: dict[str, Any] = {}
    for item in items or []:
        key, text = split_assignment(item, "--env-kwargs", sep=":", example="target_speed:8.0", label="KEY")
        pairs[key] = yaml.safe_load(text)
    return pairs


def _load_policy(path: str, algo_name: str | None, library: str = "sb3") -> Any:
    """The model at ``path`` and the VecNormalize statistics beside it (or None)."""
    from agents.algorithms import algorithm_class

    p = Path(path)
    if not p.exists():
        raise ValueError(f"--policy {path!r} not found")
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
        arch = re.search(r"net_arch\s*=\s*(\[[^\]]*\])", str(hp.get("policy_kwargs", "")))
        label = (
            f"{str(args.get('algo', '?')).upper()}{f' {arch.group(1)}' if arch else ''} seed {args.get('seed', '?')}"
        )
        steps = args.get("timesteps") or hp.get("n_timesteps")
        if steps:
            label += f" ({float(steps) / 1e6:g}M steps)" if steps >= 1e6 else f" ({float(steps) / 1e3:g}k steps)"
        if env_kwargs.get("surface_only"):
            label += ", surface only"
        if env_kwargs.get("observer"):
            label += ", bit observer"
        if env_kwargs.get("plant_spread"):
            label += ", randomised plant"
        if env_kwargs.get("drift_probability"):
            label += " and drift" if env_kwargs.get("plant_spread") else ", trained with drift"
        if env_kwargs.get("episode_seconds"):
            label += f", {float(env_kwargs['episode_seconds']):g} s training episodes"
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


class _FrameStack:
    """The last ``frames`` (normalised) observations of each of ``n`` envs, oldest first.

    Zeros before an episode's first observation: what SB3's ``VecFrameStack`` feeds a
    policy trained with ``frame_stack: frames``.
    """

    def __init__(self, n: int, frames: int, obs_dim: int) -> None:
        self.stack = np.zeros((n, frames * obs_dim), dtype=np.float32)
        self.obs_dim = obs_dim

    def push(self, obs: np.ndarray) -> np.ndarray:
        """Add one observation per env, ``(n, obs_dim)``; returns the stacks."""
        self.stack = np.roll(self.stack, -self.obs_dim, axis=1)
        self.stack[:, -self.obs_dim :] = obs
        return self.stack.copy()


# what an evaluation records at each step (arrays of shape (steps, envs))
TRACE_KEYS = (
    "stick", "bit", "top", "wob", "wob_target", "rop", "power", "reward", "current", "a0", "a1", "bit_angle", "fric",
)  # fmt: skip


def _record_step(
    rec: dict[str, np.ndarray], t: int, batch: Any, info: dict[str, Any], action: Any, reward: Any
) -> None:
    """Row ``t`` of the trace after a step of ``batch`` (a single env's info holds scalars, a vector env's arrays)."""
    idx = batch.index
    z = batch.states
    rec["stick"][t] = info["stick_fraction"]
    rec["bit"][t] = info["mean_bit_speed"]
    rec["top"][t] = z[:, 0]
    rec["wob"][t] = info["wob"]
    rec["wob_target"][t] = info["wob_target"]
    rec["rop"][t] = info["rop_proxy"]
    current = z[:, idx.current]
    rec["power"][t] = info["drive_command"] * current if batch.cfg.model.drive == "dc_motor" else 0.0
    rec["reward"][t] = reward
    rec["current"][t] = current
    a = np.clip(np.asarray(action, dtype=np.float64).reshape(batch.n, 2), -1, 1)
    rec["a0"][t], rec["a1"][t] = a[:, 0], a[:, 1]
    rec["bit_angle"][t] = z[:, idx.table_angle] + z[:, idx.twists()].sum(axis=1)
    rec["fric"][t] = info["friction_scale"]


def run_episode(
    env: gym.Env, policy: Any, seed: int, options: dict[str, Any], norm: Any = None, frame_stack: int = 1
) -> dict[str, Any]:
    """One episode; returns metrics and the trace arrays for plotting."""
    obs, info = env.reset(seed=seed, options=options)
    base = env.unwrapped
    stack = _FrameStack(1, frame_stack, len(obs))
    if hasattr(policy, "reset"):
        policy.reset()
    rec = {k: np.zeros((base.max_episode_steps, 1)) for k in TRACE_KEYS}
    t, done = 0, False
    state, start = None, np.array([True])  # recurrent policies carry a hidden state
    while not done:
        o = obs if norm is None else norm.normalize_obs(obs[None, :])[0]
        if frame_stack > 1:
            o = stack.push(o[None, :])[0]
        action, state = policy.predict(o, state=state, episode_start=start, deterministic=True)
        start = np.array([False])
        obs, reward, term, trunc, info = env.step(action)
        done = term or trunc
        _record_step(rec, t, base.batch, info, action, reward)
        t += 1
    arrays = {k: v[:t, 0].copy() for k, v in rec.items()}
    batch = base.batch
    cfg = base.cfg
    return _episode_result(
        arrays, cfg.control_period, batch.target_wob[0], batch.target_speed[0], options, seed, cfg.success_tail_seconds
    )


def _episode_result(
    arrays: dict[str, np.ndarray],
    dt: float,
    wob_target: float,
    speed_target: float,
    options: dict,
    seed: int,
    tail_s: float = 30.0,
) -> dict[str, Any]:
    """Metrics of one recorded episode, judged against the targets it ended with over its last ``tail_s``."""
    trace = EpisodeTrace(
        dt=dt,
        stick_fraction=arrays["stick"],
        bit_speed=arrays["bit"],
        top_speed=arrays["top"],
        wob=arrays["wob"],
        wob_target=float(wob_target),
        bit_speed_target=float(speed_target),
        rop_proxy=arrays["rop"],
        power=arrays["power"],
        reward=arrays["reward"],
    )
    return {
        "metrics": episode_metrics(trace, tail_s),
        "options": options,
        "seed": seed,
        "trace": arrays,
    }


def episode_starts(env: gym.Env, episodes: int, seed: int) -> list[dict[str, Any]]:
    """The fixed evaluation starts: reset options for each episode, from ``seed``.

    With an attractor library: S2 and S3 alternately at target WOBs drawn across the
    multistable window (5-95 %). Without one (the rig): from rest with the bit stuck, at
    the config's WOB levels in turn, as the paper's tests start.
    """
    base = env.unwrapped
    lib = base.batch.library
    if lib is None:
        levels = base.cfg.wob_levels or (base.cfg.model.wob,)
        return [{"attractor": "S3", "wob": float(levels[k % len(levels)])} for k in range(episodes)]
    rng = np.random.default_rng(seed)
    lo, hi = lib.window
    return [
        {"attractor": "S2" if k % 2 == 0 else "S3", "wob": float(lo + (hi - lo) * rng.uniform(0.05, 0.95))}
        for k in range(episodes)
    ]


def run_episodes(
    venv: Any,
    policy: Any,
    seed: int,
    options: list[dict[str, Any]],
    norm: Any = None,
    frame_stack: int = 1,
    controller: str | None = None,
    residual: tuple[str, float] | None = None,
) -> list[dict[str, Any]]:
    """Episode ``k`` of ``options`` in env ``k`` of the native vector env, all stepped together.

    Env ``k`` is seeded ``seed + k``, so episode ``k`` is the one :func:`run_episode`
    plays with that seed and options. A trained policy acts on the whole batch in one
    call; a classical ``controller`` gets one instance per env (they keep state).
    ``residual`` (controller name, scale): the policy's output is a residual on that
    controller's action (agents.residual), as the run was trained.
    """
    n = venv.num_envs
    if len(options) != n:
        raise ValueError(f"{len(options)} episode options for {n} envs")
    keys = sorted({k for o in options for k in o})
    batched = {k: [o.get(k) for o in options] for k in keys}
    for k in ("level", "params", "region"):
        if k in batched and any(v != batched[k][0] for v in batched[k]):
            raise ValueError(f"reset option {k!r} must be the same in every episode of a batch")
        if k in batched:
            batched[k] = batched[k][0]
    obs, _ = venv.reset(seed=seed, options=batched)
    controllers = [make_controller(controller, venv, k) for k in range(n)] if controller else None
    base = None
    if residual is not None:
        from agents.residual import Residual

        base = Residual(residual[0], venv, residual[1])
        base.observe(obs)
    stack = _FrameStack(n, frame_stack, obs.shape[1]) if frame_stack > 1 else None
    b = venv.batch
    rec = {k: np.zeros((venv.max_episode_steps, n)) for k in TRACE_KEYS}
    state, start = None, np.ones(n, dtype=bool)
    for t in range(venv.max_episode_steps):
        if controllers is not None:
            action = np.stack([c.act(o) for c, o in zip(controllers, obs)]).astype(np.float32)  # as predict gives
        else:
            o = obs if norm is None else norm.normalize_obs(obs)
            if stack is not None:
                o = stack.push(o)
            action, state = policy.predict(o, state=state, episode_start=start, deterministic=True)
            if base is not None:
                action = base.combine(action)
        start[:] = False
        obs, reward, _, _, info = venv.step(action)
        if base is not None:
            base.observe(obs)
        _record_step(rec, t, b, info, action, reward)
    results = []
    for k, o in enumerate(options):
        arrays = {name: v[:, k].copy() for name, v in rec.items()}
        cfg = b.cfg
        targets = (b.target_wob[k], b.target_speed[k])
        results.append(_episode_result(arrays, cfg.control_period, *targets, o, seed + k, cfg.success_tail_seconds))
    return results


def mean_defined(values: list[float | None]) -> float | None:
    """Mean over the defined values (an SSI is undefined in an episode whose bit never turned); None if none is."""
    defined = [float(v) for v in values if v is not None and np.isfinite(v)]
    return float(np.mean(defined)) if defined else None


def format_ssi(value: float | None) -> str:
    """An SSI for a table: three decimals, or "stuck" when the bit never turned (no index defined)."""
    return "stuck" if value is None else f"{value:.3f}"


def evaluate(
    env_id: str,
    policy_name: str,
    episodes: int,
    seed: int,
    env_kwargs: dict[str, Any] | None = None,
    policy_path: str | None = None,
    tier: str = "window",
) -> dict[str, Any]:
    """Run ``episodes`` evaluation episodes of ``tier``; returns per-episode and aggregate metrics.

    The episodes run side by side in the native vector env (one env per episode).
    """
    from agents.tiers import TIERS, tier_options

    if episodes < 1:
        raise ParameterError("episodes", f"{{name}} = {episodes} must be >= 1")
    if tier not in TIERS:
        raise ValueError(f"--tier {tier!r} is unknown: allowed {', '.join(TIERS)}")
    record = read_run(Path(policy_path).parent) if policy_path else None
    if record is not None:
        # the run's observation keywords, not its training randomisation: the tier picks the plant
        trained = {k: v for k, v in record.env_kwargs.items() if k not in TRAINING_ONLY}
        env_kwargs = {**trained, **(env_kwargs or {})}
    venv = gym.make_vec(env_id, num_envs=episodes, vectorization_mode="vector_entry_point", **(env_kwargs or {}))
    norm, frame_stack, policy, controller = None, 1, None, None
    if record is not None:
        policy, norm = _load_policy(policy_path, record.algo, record.library)
        if record.normalized and norm is None:
            # a policy fed raw readings instead of the statistics it learned on acts at random
            raise ValueError(f"{policy_path}: the run trained with normalize, but no vecnormalize.pkl is beside it")
        frame_stack = record.frame_stack
    else:
        make_controller(policy_name, venv)  # checks the name and the env (d-oskil needs the bit encoder)
        controller = policy_name
    options = tier_options(venv, tier, episode_starts(venv, episodes, seed), seed)
    residual = (record.residual, record.residual_scale) if record is not None and record.residual else None
    results = run_episodes(venv, policy, seed, options, norm, frame_stack, controller, residual)
    keys = [k for k in results[0]["metrics"] if k != "success"]
    aggregate = {k: mean_defined([r["metrics"][k] for r in results]) for k in keys}
    aggregate["success_rate"] = float(np.mean([r["metrics"]["success"] for r in results]))
    return {
        "env": env_id,
        "policy": policy_path or policy_name,
        "label": record.label if record is not None else policy_name,
        "tier": tier,
        "episodes": episodes,
        "seed": seed,
        "aggregate": aggregate,
        "per_episode": [{**r["metrics"], "seed": r["seed"], **r["options"]} for r in results],
        "_first_trace": results[0]["trace"],
        "_dt": venv.cfg.control_period,
    }


def plot_episode(result: dict[str, Any], path: str) -> None:
    """Top and bottom speed, bottom angle, motor current, WOB and drive actions (Fig. 10 style)."""
    from drill_env.plotting import plt, save_figure

    tr = result["_first_trace"]
    t = np.arange(len(tr["top"])) * result["_dt"]
    fig, ax = plt.subplots(5, 1, figsize=(10, 11), sharex=True, constrained_layout=True)
    ax[0].plot(t, tr["top"], label="top")
    ax[0].plot(t, tr["bit"], label="bottom (bit)")
    ax[0].set_ylabel("speed (rad/s)")
    ax[0].legend(loc="upper right")
    ax[1].plot(t, tr["bit_angle"], color="tab:purple")
    ax[1].set_ylabel("bottom angle (rad)")
    ax[2].plot(t, tr["current"], color="tab:green")
    ax[2].set_ylabel("motor current (A)")
    ax[3].plot(t, tr["wob"] / 1e3, color="tab:brown", label="WOB at the bit")
    ax[3].plot(t, tr["wob_target"] / 1e3, color="k", ls=":", label="target (as it was at each step)")
    ax[3].set_ylabel("WOB (kN)")
    ax[3].legend(loc="upper right")
    ax[4].plot(t, tr["a0"], label="drive action")
    ax[4].plot(t, tr["a1"], label="WOB action")
    ax[4].set(ylabel="action", xlabel="time (s)", ylim=(-1.1, 1.1))
    ax[4].legend(loc="upper right")
    fig.suptitle(f"{result['label']} on {result['env']} (episode 1)")
    save_figure(fig, path)


PICKLE_WARNING = (
    "Model zips and vecnormalize.pkl are Python pickles: loading one runs the code inside it. "
    "Load only files you made or trust."
)


@interruptible("python -m agents.evaluate")
def main(argv: list[str] | None = None) -> int:
    """Command line; bad input prints one line naming the problem and exits 2."""
    parser = argparse.ArgumentParser(
        prog="python -m agents.evaluate",
        description=__doc__.splitlines()[0],
        epilog=PICKLE_WARNING,
    )
    parser.add_argument("--env", default="drill_env/DrillString-v0", help="environment id (default DrillString-v0)")
    group = parser.add_mutually_exclusive_group()
    group.add_argument(
        "--policy", help="trained model zip (vecnormalize.pkl and the run's env keywords beside it are used)"
    )
    group.add_argument("--controller", choices=sorted(CONTROLLERS), default=None, help="classical controller")
    parser.add_argument("--episodes", type=int, default=10, help="evaluation episodes (default 10)")
    parser.add_argument("--seed", type=int, default=1000, help="seed of the first episode (default 1000)")
    parser.add_argument(
        "--surface-only", action="store_true", help="surface measurements only, 0.25 s late (the benchmark variant)"
    )
    parser.add_argument(
        "--tier",
        default="window",
        choices=("window", "mismatch", "drift"),
        help="window: the benchmark; mismatch: a plant drawn around the model per episode; "
        "drift: friction and WOB setpoint change mid-episode (default window)",
    )
    add_set_argument(parser)
    parser.add_argument("--env-kwargs", nargs="*", default=None, metavar="KEY:VALUE", help="extra env keywords")
    parser.add_argument("--json", help="write metrics as JSON")
    parser.add_argument("--plot", help="write the first episode's plot")
    args = parser.parse_args(argv)
    try:
        env_kwargs = {**parse_env_kwargs(args.env_kwargs), **model_overrides(args.set)}
        if args.surface_only:
            env_kwargs = surface_only_kwargs(args.env, env_kwargs)
        result = evaluate(
            args.env, args.controller or "constant", args.episodes, args.seed, env_kwargs, args.policy, args.tier
        )
    except ValueError as exc:
        print(f"agents.evaluate: error: {error_text(exc)}", file=sys.stderr)
        return 2
    public = {k: v for k, v in result.items() if not k.startswith("_")}
    if args.json:
        atomic_write_text(args.json, json.dumps(jsonable(public), indent=2, allow_nan=False) + "\n")
    if args.plot:
        plot_episode(result, args.plot)
    agg = result["aggregate"]
    print(
        f"{public['policy']} ({args.tier}): success {agg['success_rate']:.0%}, "
        f"stick time {agg['stick_time_fraction']:.4f}, "
        f"SSI {format_ssi(agg['ssi_mean'])}, ROP proxy {agg['rop_proxy']:.3f}, "
        f"WOB error {agg['wob_tracking_error']:.4f}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
