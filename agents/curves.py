"""Training curves of one or more runs: evaluation return, curriculum level and success.

    python -m agents.curves --runs runs/ppo-0 runs/ppo-1 --plot curves.png

The evaluation return comes from each run's ``evaluations.npz`` (SB3's ``EvalCallback``:
deterministic episodes on the evaluation env), the curriculum level and the training
success rate from the run's TensorBoard logs (``curriculum/level``,
``curriculum/success_rate``, written by :class:`agents.curriculum.CurriculumCallback`).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from agents.runs import read_run
from drill_env.cli_support import DeprecatedFlag, error_text

__all__ = ["evaluation_curve", "curriculum_curves", "plot_curves", "main"]


def evaluation_curve(run: str | Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(timesteps, mean return, std)`` of a run's periodic evaluations."""
    path = Path(run) / "evaluations.npz"
    if not path.exists():
        raise ValueError(f"--runs {run}: no evaluations.npz (was it trained by train.py?)")
    data = np.load(path)
    results = np.asarray(data["results"], dtype=float)
    return np.asarray(data["timesteps"]), results.mean(axis=1), results.std(axis=1)


def curriculum_curves(run: str | Path) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """``{tag: (steps, values)}`` of the curriculum scalars in a run's TensorBoard logs."""
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    out: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    for folder in sorted((Path(run) / "tb").glob("*")):
        events = EventAccumulator(str(folder), size_guidance={"scalars": 0})
        events.Reload()
        for tag in ("curriculum/level", "curriculum/success_rate"):
            if tag in events.Tags().get("scalars", []):
                rows = events.Scalars(tag)
                steps = np.array([r.step for r in rows])
                values = np.array([r.value for r in rows])
                if tag in out:  # a resumed run logs into a second folder
                    steps, values = np.concatenate([out[tag][0], steps]), np.concatenate([out[tag][1], values])
                out[tag] = (steps, values)
    return out


def plot_curves(runs: list[str], path: str) -> None:
    """Evaluation return (mean and spread over its episodes), curriculum level, training success."""
    from drill_env.plotting import plt, save_figure

    if not runs:
        raise ValueError("--runs needs at least one run folder")
    evaluations = [evaluation_curve(run) for run in runs]  # every run checked before drawing
    fig, ax = plt.subplots(3, 1, figsize=(9, 9), sharex=True, constrained_layout=True)
    for run, (steps, mean, std) in zip(runs, evaluations):
        (line,) = ax[0].plot(steps, mean, label=read_run(run).label)
        ax[0].fill_between(steps, mean - std, mean + std, color=line.get_color(), alpha=0.15)
        curves = curriculum_curves(run)
        for k, tag in ((1, "curriculum/level"), (2, "curriculum/success_rate")):
            if tag in curves:
                ax[k].plot(*curves[tag], color=line.get_color())
    ax[0].set_ylabel("evaluation return")
    ax[0].legend(loc="lower right", fontsize="small")
    ax[1].set(ylabel="curriculum level", ylim=(-0.2, 4.2))
    ax[2].set(ylabel="training success\n(last 32 episodes)", xlabel="environment steps", ylim=(-0.05, 1.05))
    save_figure(fig, path)


def make_parser() -> argparse.ArgumentParser:
    """The argument parser of ``python -m agents.curves`` (the docs' command checks parse with it too)."""
    parser = argparse.ArgumentParser(prog="python -m agents.curves", description=__doc__.splitlines()[0])
    parser.add_argument("--runs", nargs="+", required=True, help="run folders written by train.py")
    parser.add_argument("--plot", default="curves.png", help="PNG to write (default curves.png)")
    parser.add_argument("--out", dest="plot", action=DeprecatedFlag, new="--plot")
    return parser


def main(argv: list[str] | None = None) -> int:
    """Command line; bad input prints one line naming the problem and exits 2."""
    args = make_parser().parse_args(argv)
    try:
        plot_curves(args.runs, args.plot)
    except ValueError as exc:
        print(f"agents.curves: error: {error_text(exc)}", file=sys.stderr)
        return 2
    print(f"wrote {args.plot}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
