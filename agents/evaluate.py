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
import sys
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import yaml

import drill_env  # noqa: F401  (registers the ids)
from agents.baselines import (
    CONTROLLERS,
    WAVE_BASELINES,
    HoldSetpoint,
    is_wave_task,
    make_controller,
    wave_baseline_kwargs,
)
from agents.rollout import episode_starts, run_episodes
from agents.runs import load_policy, read_run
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
    if is_wave_task(probe):  # the wave tier observes the surface by default, one period late
        return env_kwargs
    overrides = {**(env_kwargs.get("overrides") or {}), "measurement_delay": probe.cfg.control_period}
    return {**env_kwargs, "surface_only": True, "overrides": overrides}


# episode length and success window of training episodes: a run trained on shorter episodes
# (more starts from rest per step) is evaluated, and its best model chosen, on the env's own
EPISODE_KEYS = ("episode_seconds", "success_tail_seconds")
# the reward's weights: a run trained with weights of its own is evaluated, and its best model
# chosen, on the env's reward, so that its return column compares with every other row's
REWARD_KEYS = ("reward",)
# env keywords that shape training only; a run's evaluation leaves them out
TRAINING_ONLY = (
    "plant_spread",
    "drift_probability",
    "curriculum_level",
    "curriculum_region",
    "posterior_split",
    *EPISODE_KEYS,
    *REWARD_KEYS,
)

__all__ = [
    "EPISODE_KEYS",
    "REWARD_KEYS",
    "TRAINING_ONLY",
    "surface_only_kwargs",
    "evaluate",
    "parse_env_kwargs",
    "add_set_argument",
    "model_overrides",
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
        raise ParameterError("tier", f"{{name}} {tier!r} is unknown: allowed {', '.join(TIERS)}")
    record = read_run(Path(policy_path).parent) if policy_path else None
    wave = is_wave_task(env_id)
    if record is None and wave and policy_name in WAVE_BASELINES:
        # an industrial drive holding its setpoint: the wave env in setpoint mode with that drive
        env_kwargs = {**(env_kwargs or {}), **wave_baseline_kwargs(policy_name)}
    if record is not None:
        # the run's observation keywords, not its training randomisation: the tier picks the plant
        trained = {k: v for k, v in record.env_kwargs.items() if k not in TRAINING_ONLY}
        env_kwargs = {**trained, **(env_kwargs or {})}
    venv = gym.make_vec(env_id, num_envs=episodes, vectorization_mode="vector_entry_point", **(env_kwargs or {}))
    norm, frame_stack, policy, controller = None, 1, None, None
    if record is not None:
        policy, norm = load_policy(policy_path, record.algo, record.library)
        if record.normalized and norm is None:
            # a policy fed raw readings instead of the statistics it learned on acts at random
            raise ValueError(f"{policy_path}: the run trained with normalize, but no vecnormalize.pkl is beside it")
        frame_stack = record.frame_stack
    elif wave:
        if policy_name not in WAVE_BASELINES:
            raise ValueError(f"controller {policy_name!r} is not the wave tier's: allowed {', '.join(WAVE_BASELINES)}")
        controller = HoldSetpoint.name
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
    """The first episode as the paper's Fig. 10 draws one, with the share of each step stuck.

    Speeds, the stuck share, the bottom angle, the motor current, the WOB and the actions.
    Panels of channels an env does not have (no motor on the wave tier, no WOB off bottom)
    are left out.
    """
    from drill_env.plotting import plt, save_figure

    tr = result["_first_trace"]
    t = np.arange(len(tr["top"])) * result["_dt"]
    has_current = bool(np.any(tr["current"] != 0.0))
    has_wob = bool(np.any(tr["wob"] != 0.0) or np.any(tr["wob_target"] != 0.0))
    panels = ["speed", "stick", *(["angle", "current"] if has_current else []), *(["wob"] if has_wob else []), "action"]
    fig, axes = plt.subplots(len(panels), 1, figsize=(10, 2.2 * len(panels)), sharex=True, constrained_layout=True)
    ax = dict(zip(panels, axes))
    ax["speed"].plot(t, tr["top"], label="top")
    ax["speed"].plot(t, tr["bit"], label="bottom (bit)")
    rpm = result["per_episode"][0].get("rpm") if result.get("per_episode") else None
    if rpm:  # the wave tier's episodes draw their target speed
        ax["speed"].axhline(float(rpm) * 2 * np.pi / 60, color="k", ls=":", label="bit speed target")
    ax["speed"].set_ylabel("speed (rad/s)")
    ax["speed"].legend(loc="upper right")
    ax["stick"].fill_between(t, tr["stick"], step="pre", color="tab:red", alpha=0.6)
    ax["stick"].set(ylabel="stuck share", ylim=(-0.05, 1.05))
    if has_current:
        ax["angle"].plot(t, tr["bit_angle"], color="tab:purple")
        ax["angle"].set_ylabel("bottom angle (rad)")
        ax["current"].plot(t, tr["current"], color="tab:green")
        ax["current"].set_ylabel("motor current (A)")
    if has_wob:
        ax["wob"].plot(t, tr["wob"] / 1e3, color="tab:brown", label="WOB at the bit")
        ax["wob"].plot(t, tr["wob_target"] / 1e3, color="k", ls=":", label="target (as it was at each step)")
        ax["wob"].set_ylabel("WOB (kN)")
        ax["wob"].legend(loc="upper right")
    ax["action"].plot(t, tr["a0"], label="drive action")
    if has_wob:
        ax["action"].plot(t, tr["a1"], label="WOB action")
    ax["action"].set(ylabel="action", xlabel="time (s)", ylim=(-1.1, 1.1))
    ax["action"].legend(loc="upper right")
    import textwrap

    fig.suptitle(textwrap.fill(f"{result['label']} on {result['env']} (episode 1)", 110), fontsize="medium")
    save_figure(fig, path)


PICKLE_WARNING = (
    "Model zips and vecnormalize.pkl are Python pickles: loading one runs the code inside it. "
    "Load only files you made or trust."
)


def make_parser() -> argparse.ArgumentParser:
    """The argument parser of ``python -m agents.evaluate`` (the docs' command checks parse with it too)."""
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
    group.add_argument(
        "--controller", choices=sorted({*CONTROLLERS, *WAVE_BASELINES}), default=None, help="classical controller"
    )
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
    return parser


@interruptible("python -m agents.evaluate")
def main(argv: list[str] | None = None) -> int:
    """Command line; bad input prints one line naming the problem and exits 2."""
    args = make_parser().parse_args(argv)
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
        from drill_env.io import command_provenance

        payload = {**command_provenance("python -m agents.evaluate", argv), **public}  # what made the file
        atomic_write_text(args.json, json.dumps(jsonable(payload), indent=2, allow_nan=False) + "\n")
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
