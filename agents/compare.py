"""Compare trained policies with every classical baseline on the same evaluation episodes.

python -m agents.compare --runs runs/ppo-0 runs/sac-0 --episodes 20 --json out/compare.json
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np

from agents.baselines import CONTROLLERS, WAVE_BASELINES, is_rig_task, is_wave_task
from agents.evaluate import (
    PICKLE_WARNING,
    add_set_argument,
    evaluate,
    model_overrides,
    parse_env_kwargs,
    surface_only_kwargs,
)
from agents.runs import read_run
from drill_env.cli_support import error_text
from drill_env.errors import ParameterError
from drill_env.io import atomic_write_text, interruptible, jsonable

__all__ = ["compare", "summarise", "summary_table", "table", "variant_of", "main"]

COLUMNS = (
    ("success_rate", "success", "{:.0%}"),
    ("stick_time_fraction", "stick time", "{:.4f}"),
    ("ssi_mean", "SSI", "{:.3f}"),
    ("rop_proxy", "ROP proxy", "{:.3f}"),
    ("wob_tracking_error", "WOB error", "{:.4f}"),
    ("return", "return", "{:.0f}"),
)


def variant_of(label: str) -> str:
    """A run's label without its seed: the runs of one variant share it."""
    return re.sub(r" seed \S+", "", label)


def compare(
    env_id: str,
    runs: list[str],
    episodes: int,
    seed: int,
    surface_only: bool,
    env_kwargs: dict | None = None,
    tiers: tuple[str, ...] = ("window",),
    progress: bool = True,
) -> list[dict]:
    """One row per (tier, method): each baseline and each run's ``best_model.zip``.

    ``env_kwargs`` go to every env, over each run's own (e.g. evaluation on held-out
    posterior draws: ``posterior_split: eval``). Rows carry the tier, the run folder
    and the variant (the label without the seed) for :func:`summarise`.
    """
    from tqdm import tqdm

    for run in runs:  # checked before the baselines' evaluation, not after it
        if not (Path(run) / "best_model.zip").is_file():
            raise ParameterError("runs", f"{{name}} {run!r}: no best_model.zip in it (train.py --out writes one)")
    kwargs = surface_only_kwargs(env_id, env_kwargs) if surface_only else dict(env_kwargs or {})
    probe_env = gym.make(env_id, **kwargs)
    probe = probe_env.unwrapped.cfg
    if is_wave_task(probe_env):
        names = list(WAVE_BASELINES)  # the industrial drives, each holding the setpoint
    else:
        names = [
            n
            for n, c in CONTROLLERS.items()
            if not (surface_only and c.bit_encoder) and not (c.rig_only and not is_rig_task(probe))
        ]
    jobs = [(tier, name, None) for tier in tiers for name in names] + [
        (tier, None, run) for tier in tiers for run in runs
    ]
    rows = []
    # disable=None: the bar on a terminal only, not carriage-return frames in a log
    for tier, name, run in tqdm(jobs, desc="evaluating", unit="policy", disable=None if progress else True):
        if run is None:
            result = evaluate(env_id, name, episodes, seed, kwargs, tier=tier)
            label = name
        else:
            label = read_run(run).label
            result = evaluate(env_id, "", episodes, seed, kwargs, str(Path(run) / "best_model.zip"), tier=tier)
        rows.append(
            {
                "method": label,
                "variant": variant_of(label),
                "tier": tier,
                "run": run,
                **result["aggregate"],
                "per_episode_success": [bool(e["success"]) for e in result["per_episode"]],
            }
        )
    return rows


def summarise(rows: list[dict], rng: np.random.Generator, reps: int = 5000) -> list[dict]:
    """Per (tier, variant): IQM and 95 % stratified-bootstrap interval over the variant's seeds.

    Scores are each seed's success rate and stick-time fraction on the tier's episodes
    (:func:`agents.stats.iqm_estimates`); a baseline is one deterministic run.
    """
    from agents.stats import iqm_estimates

    groups: dict[tuple[str, str], list[dict]] = {}
    for r in rows:
        groups.setdefault((r["tier"], r["variant"]), []).append(r)
    out = []
    for (tier, variant), members in groups.items():
        scores = {
            "success": np.array([[m["success_rate"]] for m in members]),
            "stick": np.array([[m["stick_time_fraction"]] for m in members]),
        }
        est = iqm_estimates(scores, rng, reps=reps)
        out.append(
            {
                "tier": tier,
                "variant": variant,
                "seeds": len(members),
                "success_iqm": est["success"].iqm,
                "success_ci": [est["success"].lo, est["success"].hi],
                "stick_iqm": est["stick"].iqm,
                "stick_ci": [est["stick"].lo, est["stick"].hi],
                "per_seed_success": [m["success_rate"] for m in members],
                "per_seed_stick": [m["stick_time_fraction"] for m in members],
            }
        )
    return out


def table(rows: list[dict]) -> str:
    """Markdown table of the comparison (one tier's rows)."""
    head = "| method | " + " | ".join(c[1] for c in COLUMNS) + " |"
    sep = "|---|" + "---|" * len(COLUMNS)

    def cell(r: dict, k: str, f: str) -> str:
        if r.get(k) is None:
            return "stuck" if k == "ssi_mean" else "-"
        return f.format(r[k])

    body = ["| " + r["method"] + " | " + " | ".join(cell(r, k, f) for k, _, f in COLUMNS) + " |" for r in rows]
    return "\n".join([head, sep, *body])


def summary_table(summary: list[dict]) -> str:
    """Markdown table: one row per variant, IQM [95 % CI] of success and stick time on each tier."""
    tiers = list(dict.fromkeys(s["tier"] for s in summary))
    variants = list(dict.fromkeys(s["variant"] for s in summary))
    cell = {(s["tier"], s["variant"]): s for s in summary}
    head = "| method | seeds | " + " | ".join(f"{t}: success | {t}: stick time" for t in tiers) + " |"
    sep = "|---|---|" + "---|---|" * len(tiers)
    body = []
    for v in variants:
        parts = []
        for t in tiers:
            s = cell.get((t, v))
            if s is None:
                parts += ["", ""]
                continue
            one = s["seeds"] < 2
            parts.append(
                f"{s['success_iqm']:.0%}"
                if one
                else f"{s['success_iqm']:.0%} [{s['success_ci'][0]:.0%}, {s['success_ci'][1]:.0%}]"
            )
            parts.append(
                f"{s['stick_iqm']:.4f}"
                if one
                else f"{s['stick_iqm']:.4f} [{s['stick_ci'][0]:.4f}, {s['stick_ci'][1]:.4f}]"
            )
        seeds = max(cell[(t, v)]["seeds"] for t in tiers if (t, v) in cell)
        body.append(f"| {v} | {seeds} | " + " | ".join(parts) + " |")
    return "\n".join([head, sep, *body])


def make_parser() -> argparse.ArgumentParser:
    """The argument parser of ``python -m agents.compare`` (the docs' command checks parse with it too)."""
    from agents.tiers import TIERS

    parser = argparse.ArgumentParser(
        prog="python -m agents.compare",
        description=__doc__.splitlines()[0],
        epilog=PICKLE_WARNING,
    )
    parser.add_argument("--env", default="drill_env/DrillString-v0", help="environment id (default DrillString-v0)")
    parser.add_argument("--runs", nargs="*", default=[], help="run folders with best_model.zip")
    parser.add_argument("--episodes", type=int, default=20, help="episodes per policy (default 20)")
    parser.add_argument("--seed", type=int, default=1000, help="seed of the first episode (default 1000)")
    parser.add_argument(
        "--tier",
        nargs="+",
        default=["window"],
        metavar="TIER",
        help=f"evaluation tiers, one or more of {', '.join(TIERS)} (default window)",
    )
    add_set_argument(parser)
    parser.add_argument(
        "--surface-only", action="store_true", help="surface measurements only, one control period late"
    )
    parser.add_argument("--json", help="write the per-seed rows and the seed statistics as JSON")
    parser.add_argument("--env-kwargs", nargs="*", default=None, metavar="KEY:VALUE", help="env keywords for every env")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    return parser


@interruptible("python -m agents.compare")
def main(argv: list[str] | None = None) -> int:
    """Command line."""
    from agents.tiers import TIERS

    args = make_parser().parse_args(argv)
    try:
        for t in args.tier:
            if t not in TIERS:
                raise ValueError(f"--tier {t!r} is unknown: allowed {', '.join(TIERS)}")
        extra = {**parse_env_kwargs(args.env_kwargs), **model_overrides(args.set)}
        rows = compare(
            args.env, args.runs, args.episodes, args.seed, args.surface_only, extra, tuple(args.tier), not args.quiet
        )
    except ValueError as exc:
        print(f"agents.compare: error: {error_text(exc)}", file=sys.stderr)
        return 2
    for t in args.tier:
        if len(args.tier) > 1:
            print(f"\n### tier: {t}\n")
        print(table([r for r in rows if r["tier"] == t]))
    summary = summarise(rows, np.random.default_rng(args.seed))
    if any(s["seeds"] > 1 for s in summary) or len(args.tier) > 1:
        print("\nIQM [95 % stratified-bootstrap interval] over training seeds:\n")
        print(summary_table(summary))
    if args.json:
        from drill_env.io import command_provenance

        # what made this file, and with what (the commit too, where the sources are a git checkout)
        payload = {
            **command_provenance("python -m agents.compare", argv),
            "tiers": args.tier,
            "episodes": args.episodes,
            "seed": args.seed,
            "rows": rows,
            "summary": summary,
        }
        atomic_write_text(args.json, json.dumps(jsonable(payload), indent=2, allow_nan=False) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
