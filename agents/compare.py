"""Compare trained policies with every classical baseline on the same evaluation episodes.

python -m agents.compare --runs runs/ppo-0 runs/sac-0 --episodes 20 --json out/compare.json
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from agents.baselines import CONTROLLERS
from agents.evaluate import (
    PICKLE_WARNING,
    SURFACE_ONLY,
    add_set_argument,
    evaluate,
    model_overrides,
    parse_env_kwargs,
    read_run,
)
from drill_env.io import atomic_write_text

__all__ = ["compare", "table", "main"]

COLUMNS = (
    ("success_rate", "success", "{:.0%}"),
    ("stick_time_fraction", "stick time", "{:.4f}"),
    ("ssi_mean", "SSI", "{:.3f}"),
    ("rop_proxy", "ROP proxy", "{:.3f}"),
    ("wob_tracking_error", "WOB error", "{:.4f}"),
    ("return", "return", "{:.0f}"),
)


def compare(
    env_id: str,
    runs: list[str],
    episodes: int,
    seed: int,
    surface_only: bool,
    env_kwargs: dict | None = None,
) -> list[dict]:
    """Aggregate metrics of each baseline and each run's ``best_model.zip``.

    ``env_kwargs`` go to every env, over each run's own (e.g. evaluation on held-out
    posterior draws: ``posterior_split: eval``).
    """
    kwargs = {**(env_kwargs or {}), **(SURFACE_ONLY if surface_only else {})}
    rows = []
    for name in CONTROLLERS:
        if surface_only and name == "d-oskil":
            continue  # needs the bottom encoder
        rows.append({"method": name, **evaluate(env_id, name, episodes, seed, kwargs)["aggregate"]})
    for run in runs:
        model = Path(run) / "best_model.zip"
        rows.append(
            {"method": read_run(run).label, **evaluate(env_id, "", episodes, seed, kwargs, str(model))["aggregate"]}
        )
    return rows


def table(rows: list[dict]) -> str:
    """Markdown table of the comparison."""
    head = "| method | " + " | ".join(c[1] for c in COLUMNS) + " |"
    sep = "|---|" + "---|" * len(COLUMNS)
    body = ["| " + r["method"] + " | " + " | ".join(f.format(r[k]) for k, _, f in COLUMNS) + " |" for r in rows]
    return "\n".join([head, sep, *body])


def main(argv: list[str] | None = None) -> int:
    """Command line."""
    parser = argparse.ArgumentParser(
        prog="python -m agents.compare",
        description=__doc__.splitlines()[0],
        epilog=PICKLE_WARNING,
    )
    parser.add_argument("--env", default="drill_env/DrillString-v0", help="environment id (default DrillString-v0)")
    parser.add_argument("--runs", nargs="*", default=[], help="run folders with best_model.zip")
    parser.add_argument("--episodes", type=int, default=20, help="episodes per policy (default 20)")
    parser.add_argument("--seed", type=int, default=1000, help="seed of the first episode (default 1000)")
    add_set_argument(parser)
    parser.add_argument("--surface-only", action="store_true", help="surface measurements, 0.25 s late")
    parser.add_argument("--json", help="write the rows as JSON")
    parser.add_argument("--env-kwargs", nargs="*", default=None, metavar="KEY:VALUE", help="env keywords for every env")
    args = parser.parse_args(argv)
    try:
        extra = {**parse_env_kwargs(args.env_kwargs), **model_overrides(args.set)}
        rows = compare(args.env, args.runs, args.episodes, args.seed, args.surface_only, extra)
    except ValueError as exc:
        print(f"agents.compare: error: {exc}", file=sys.stderr)
        return 2
    print(table(rows))
    if args.json:
        atomic_write_text(args.json, json.dumps(rows, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
