r"""Hyperparameter sweeps on Ray Tune: seeds x hyperparameters, each trial an ordinary ``train.py`` run.

    python -m agents.sweep --config sweeps/sac.yml                  # local Ray, no cluster to start
    python -m agents.sweep --config sweeps/sac.yml --address auto   # join a running Ray cluster
    python -m agents.sweep --config sweeps/sac.yml                  # again: resumes where it stopped

A sweep file names the algorithm, the base hyperparameters (an rl-zoo file such as
``configs/sac.yml``), the training budget, the seeds and the search space::

    algo: sac
    config: configs/sac.yml
    timesteps: 200000
    seeds: [0, 1, 2]
    search: grid               # grid: every combination; optuna: `samples` draws
    space:                     # grid: lists; optuna: lists (categorical) or {low, high, log}
      gradient_steps: [4, 8]
      learning_rate: [3.0e-4, 1.0e-3]
    evaluation: {episodes: 20, tier: window}

Every configuration runs on every seed. A trial writes its hyperparameters as a zoo file
in its run folder, runs ``train.py`` on it in a subprocess (so the folder is exactly what
``train.py`` writes, and the command to repeat it is printed in the results), then
evaluates the run's ``best_model.zip`` with :func:`agents.evaluate.evaluate`. The sweep
prints one row per configuration (mean over seeds of success and stick time), writes
``results.json`` and ``best.yml``: the base zoo file with the best configuration's values,
ready for ``train.py --config``. Training stays Stable-Baselines3; Ray only schedules.
Interrupted sweeps resume: Ray restores the experiment, finished trials keep their
results, and unfinished ``train.py`` runs continue with ``--resume``.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from agents.algorithms import ALGOS, LIBRARIES
from drill_env.cli_support import error_text
from drill_env.io import atomic_write_text

__all__ = ["SweepSpec", "load_sweep", "trial_name", "run_sweep", "results_table", "main"]

ROOT = Path(__file__).resolve().parent.parent
TRAIN_PY = ROOT / "train.py"
SEARCHES = ("grid", "optuna")


class SweepSpec:
    """A checked sweep file (see the module docstring for its fields)."""

    def __init__(self, data: dict[str, Any], path: str) -> None:
        from agents.tiers import TIERS

        allowed = {
            "algo", "env", "config", "timesteps", "seeds", "search", "samples", "space", "evaluation",
            "cpus_per_trial", "eval_freq", "env_kwargs", "name", "library",
        }  # fmt: skip
        unknown = set(data) - allowed
        if unknown:
            raise ValueError(f"{path}: unknown field(s) {sorted(unknown)}; allowed: {', '.join(sorted(allowed))}")
        self.name = str(data.get("name") or Path(path).stem)
        self.algo = str(data.get("algo", "ppo"))
        if self.algo not in ALGOS:
            raise ValueError(f"{path}: algo = {self.algo!r} is unknown: allowed {', '.join(ALGOS)}")
        self.library = str(data.get("library", "sb3"))
        if self.library not in LIBRARIES:
            raise ValueError(f"{path}: library = {self.library!r} is unknown: allowed {', '.join(LIBRARIES)}")
        self.env = str(data.get("env", "drill_env/DrillString-v0"))
        base = Path(data.get("config") or ROOT / "configs" / f"{self.algo}.yml")
        self.config = base if base.is_absolute() else (Path(path).parent / base).resolve()
        if not self.config.is_file():
            alt = (ROOT / base).resolve()
            if not alt.is_file():
                raise ValueError(f"{path}: config = {str(base)!r}: no such file (a zoo-style YAML)")
            self.config = alt
        self.timesteps = int(data.get("timesteps", 100_000))
        if self.timesteps < 1:
            raise ValueError(f"{path}: timesteps = {self.timesteps} must be >= 1")
        self.seeds = [int(s) for s in data.get("seeds", [0])]
        if not self.seeds or len(set(self.seeds)) != len(self.seeds):
            raise ValueError(f"{path}: seeds = {self.seeds} must be a non-empty list of distinct integers")
        self.search = str(data.get("search", "grid"))
        if self.search not in SEARCHES:
            raise ValueError(f"{path}: search = {self.search!r} is unknown: allowed {', '.join(SEARCHES)}")
        self.samples = int(data.get("samples", 8))
        if self.samples < 1:
            raise ValueError(f"{path}: samples = {self.samples} must be >= 1")
        self.space = dict(data.get("space") or {})
        if not self.space:
            raise ValueError(f"{path}: space is empty: name at least one hyperparameter to vary")
        for key, value in self.space.items():
            if isinstance(value, list):
                if not value:
                    raise ValueError(f"{path}: space.{key} is an empty list")
            elif isinstance(value, dict) and self.search == "optuna":
                if set(value) - {"low", "high", "log"} or not {"low", "high"} <= set(value):
                    raise ValueError(f"{path}: space.{key} must be {{low, high[, log]}}")
                if not float(value["low"]) < float(value["high"]):
                    raise ValueError(f"{path}: space.{key}: low must be < high")
            else:
                kind = "a list" if self.search == "grid" else "a list or {low, high, log}"
                raise ValueError(f"{path}: space.{key} must be {kind}")
        ev = dict(data.get("evaluation") or {})
        self.episodes = int(ev.get("episodes", 20))
        self.tier = str(ev.get("tier", "window"))
        self.surface_only = bool(ev.get("surface_only", False))
        if self.episodes < 1:
            raise ValueError(f"{path}: evaluation.episodes = {self.episodes} must be >= 1")
        if self.tier not in TIERS:
            raise ValueError(f"{path}: evaluation.tier = {self.tier!r} is unknown: allowed {', '.join(TIERS)}")
        self.cpus = int(data.get("cpus_per_trial", 1))
        if self.cpus < 1:
            raise ValueError(f"{path}: cpus_per_trial = {self.cpus} must be >= 1")
        self.eval_freq = int(data.get("eval_freq", 20_000))
        self.env_kwargs = dict(data.get("env_kwargs") or {})


def load_sweep(path: str) -> SweepSpec:
    """Read and check a sweep file."""
    from agents.zoo import read_yaml_mapping

    return SweepSpec(read_yaml_mapping(path, "a sweep file, e.g. sweeps/sac.yml"), path)


def _fmt(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.4g}"
    return str(value)


def trial_name(hp: dict[str, Any], seed: int) -> str:
    """The run folder's name: the varied hyperparameters and the seed (stable across resumes)."""
    parts = [f"{k}={_fmt(v)}" for k, v in sorted(hp.items())]
    return ("-".join(parts) + f"-seed{seed}").replace("/", "_").replace(" ", "")


def _hyperparams(spec: SweepSpec, hp: dict[str, Any]) -> dict[str, Any]:
    from agents.zoo import load_hyperparams

    base = load_hyperparams(str(spec.config), spec.env)
    return {**base, **hp}


def _run_trial(config: dict[str, Any]) -> dict[str, Any]:
    """One (configuration, seed): train with ``train.py`` in a subprocess, evaluate, return the figures."""
    spec: SweepSpec = config["__spec"]
    seed = spec.seeds[config.get("__trial_index__", 0)] if "seed" not in config else int(config["seed"])
    hp = {k: v for k, v in config.items() if not k.startswith("__") and k != "seed"}
    hp = {k: (int(v) if isinstance(v, float) and k in _INTEGER_HP else v) for k, v in hp.items()}
    folder = Path(config["__out"]) / "trials" / trial_name(hp, seed)
    result_path = folder / "sweep_result.json"
    if result_path.exists():  # finished before an interruption
        return json.loads(result_path.read_text())
    folder.mkdir(parents=True, exist_ok=True)
    zoo = folder / "hyperparams.yml"
    atomic_write_text(zoo, yaml.safe_dump({spec.env: _hyperparams(spec, hp)}, sort_keys=False))
    command = [
        sys.executable, str(TRAIN_PY), "--algo", spec.algo, "--library", spec.library,
        "--env", spec.env, "--config", str(zoo),
        "--timesteps", str(spec.timesteps), "--seed", str(seed), "--eval-freq", str(spec.eval_freq),
        "--threads", str(spec.cpus), "--quiet",
    ]  # fmt: skip
    if spec.env_kwargs:
        command += ["--env-kwargs", *[f"{k}:{json.dumps(v)}" for k, v in spec.env_kwargs.items()]]
    if (folder / "model.zip").exists() and (folder / "args.yml").exists():
        command += ["--resume", str(folder)]  # continue an interrupted run
    else:
        command += ["--out", str(folder)]
    log = folder / "train.log"
    with open(log, "a") as fh:
        done = subprocess.run(command, stdout=fh, stderr=subprocess.STDOUT, cwd=str(ROOT), check=False)
    if done.returncode != 0:
        raise RuntimeError(f"train.py failed for {folder.name} (exit {done.returncode}); see {log}")
    from agents.evaluate import evaluate, surface_only_kwargs
    from agents.threads import configure_threads

    configure_threads(spec.cpus)  # the evaluation runs in this trial's process: its CPUs, as train.py had
    extra = surface_only_kwargs(spec.env, spec.env_kwargs) if spec.surface_only else dict(spec.env_kwargs)
    ev = evaluate(spec.env, "", spec.episodes, 1000, extra, str(folder / "best_model.zip"), tier=spec.tier)
    out = {
        "success": ev["aggregate"]["success_rate"],
        "stick_time": ev["aggregate"]["stick_time_fraction"],
        "return": ev["aggregate"]["return"],
        "seed": seed,
        "hyperparameters": hp,
        "run": str(folder),
        "command": " ".join(c for c in command if c != "--quiet"),
    }
    atomic_write_text(result_path, json.dumps(out, indent=2) + "\n")
    return out


# zoo hyperparameters that SB3 needs as integers (an optuna range gives floats)
_INTEGER_HP = {"n_envs", "n_steps", "batch_size", "n_epochs", "gradient_steps", "train_freq", "buffer_size"}


def _trainable(config: dict[str, Any]) -> None:
    from ray import tune

    tune.report(_run_trial(config))


def _param_space(spec: SweepSpec) -> tuple[dict[str, Any], Any]:
    """Ray's parameter space and search algorithm for the sweep."""
    from ray import tune

    if spec.search == "grid":
        space = {k: tune.grid_search(list(v)) for k, v in spec.space.items()}
        space["seed"] = tune.grid_search(list(spec.seeds))
        return space, None
    from ray.tune.search import Repeater
    from ray.tune.search.optuna import OptunaSearch

    space = {}
    for k, v in spec.space.items():
        if isinstance(v, list):
            space[k] = tune.choice(v)
        elif k in _INTEGER_HP:
            space[k] = (
                tune.lograndint(int(v["low"]), int(v["high"]))
                if v.get("log")
                else tune.randint(int(v["low"]), int(v["high"]) + 1)
            )
        else:
            space[k] = (tune.loguniform if v.get("log") else tune.uniform)(float(v["low"]), float(v["high"]))
    searcher = OptunaSearch(metric="success", mode="max", seed=spec.seeds[0])
    # every configuration on every seed; the searcher sees the mean over the seeds
    return space, Repeater(searcher, repeat=len(spec.seeds), set_index=True)


def run_sweep(spec: SweepSpec, out: Path, address: str | None = None, quiet: bool = False) -> list[dict[str, Any]]:
    """Run (or resume) the sweep on Ray Tune; returns every trial's figures."""
    import ray
    from ray import tune

    if not TRAIN_PY.exists():
        raise ValueError(f"the sweep runs {TRAIN_PY}, which is missing (run from a checkout of the repository)")
    out = out.resolve()
    out.mkdir(parents=True, exist_ok=True)
    os.environ.setdefault("RAY_CHDIR_TO_TRIAL_DIR", "0")
    if not ray.is_initialized():
        if address:
            ray.init(address=address, include_dashboard=False, log_to_driver=not quiet)
        else:
            ray.init(include_dashboard=False, log_to_driver=not quiet, configure_logging=False)
    space, searcher = _param_space(spec)
    space = {**space, "__spec": spec, "__out": str(out)}
    trainable = tune.with_resources(_trainable, {"cpu": spec.cpus})
    storage = out / "ray"
    experiment = storage / spec.name
    if tune.Tuner.can_restore(str(experiment)):
        tuner = tune.Tuner.restore(str(experiment), trainable=trainable, resume_errored=True, param_space=space)
    else:
        samples = 1 if spec.search == "grid" else spec.samples * len(spec.seeds)
        tuner = tune.Tuner(
            trainable,
            param_space=space,
            tune_config=tune.TuneConfig(search_alg=searcher, num_samples=samples, metric="success", mode="max"),
            run_config=tune.RunConfig(name=spec.name, storage_path=str(storage), verbose=0 if quiet else 1),
        )
    grid = tuner.fit()
    errors = [r.error for r in grid if r.error is not None]
    if errors:
        raise RuntimeError(f"{len(errors)} trial(s) failed; the first: {errors[0]}")
    return [dict(r.metrics) for r in grid]


def summarise_trials(trials: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """One row per configuration: the mean and spread over its seeds, best first."""
    groups: dict[str, list[dict[str, Any]]] = {}
    for t in trials:
        groups.setdefault(json.dumps(t["hyperparameters"], sort_keys=True), []).append(t)
    rows = []
    for key, members in groups.items():
        success = np.array([m["success"] for m in members])
        stick = np.array([m["stick_time"] for m in members])
        rows.append(
            {
                "hyperparameters": json.loads(key),
                "seeds": sorted(m["seed"] for m in members),
                "success_mean": float(success.mean()),
                "success_min": float(success.min()),
                "stick_time_mean": float(stick.mean()),
                "runs": [m["run"] for m in sorted(members, key=lambda m: m["seed"])],
            }
        )
    rows.sort(key=lambda r: (-r["success_mean"], r["stick_time_mean"]))
    return rows


def results_table(rows: list[dict[str, Any]]) -> str:
    """Markdown table of :func:`summarise_trials` rows."""
    keys = sorted({k for r in rows for k in r["hyperparameters"]})
    head = "| " + " | ".join(keys) + " | seeds | success (mean) | success (worst seed) | stick time (mean) |"
    sep = "|" + "---|" * (len(keys) + 4)
    body = [
        "| "
        + " | ".join(_fmt(r["hyperparameters"].get(k, "")) for k in keys)
        + f" | {len(r['seeds'])} | {r['success_mean']:.0%} | {r['success_min']:.0%} | {r['stick_time_mean']:.4f} |"
        for r in rows
    ]
    return "\n".join([head, sep, *body])


def write_best(spec: SweepSpec, rows: list[dict[str, Any]], path: Path) -> dict[str, Any]:
    """The base zoo file with the best configuration's values, for ``train.py --config``."""
    data = yaml.safe_load(spec.config.read_text()) or {}
    best = rows[0]["hyperparameters"]
    entry = {**_hyperparams(spec, {}), **best}
    data = {k: v for k, v in data.items() if k not in (spec.env, "default")}
    data[spec.env] = entry
    header = (
        f"# best of sweep {spec.name!r}: success {rows[0]['success_mean']:.0%} (mean of {len(rows[0]['seeds'])} seeds, "
        f"{spec.tier} tier, {spec.episodes} episodes), stick time {rows[0]['stick_time_mean']:.4f}\n"
    )
    atomic_write_text(path, header + yaml.safe_dump(data, sort_keys=False))
    return entry


def make_parser() -> argparse.ArgumentParser:
    """The argument parser of ``python -m agents.sweep`` (the docs' command checks parse with it too)."""
    parser = argparse.ArgumentParser(prog="python -m agents.sweep", description=__doc__.splitlines()[0])
    parser.add_argument("--config", required=True, help="sweep file (YAML), e.g. sweeps/sac.yml")
    parser.add_argument("--out", help="sweep folder: trials, Ray state, results (default sweeps/runs/<name>)")
    parser.add_argument("--address", help="join this Ray cluster (e.g. 'auto'); default: a local Ray instance")
    parser.add_argument("--json", help="also write the results table as JSON here")
    parser.add_argument("--quiet", action="store_true", help="no Ray progress output")
    return parser


def main(argv: list[str] | None = None) -> int:
    """Command line; bad input prints one line and exits 2."""
    args = make_parser().parse_args(argv)
    try:
        spec = load_sweep(args.config)
        out = Path(args.out or ROOT / "sweeps" / "runs" / spec.name)
        trials = run_sweep(spec, out, args.address, args.quiet)
    except (ValueError, RuntimeError) as exc:
        print(f"agents.sweep: error: {error_text(exc)}", file=sys.stderr)
        return 2
    rows = summarise_trials(trials)
    print(results_table(rows))
    best = write_best(spec, rows, out / "best.yml")
    payload = {"sweep": spec.name, "trials": trials, "configurations": rows, "best": best}
    atomic_write_text(out / "results.json", json.dumps(payload, indent=2, default=str) + "\n")
    if args.json:
        atomic_write_text(args.json, json.dumps(payload, indent=2, default=str) + "\n")
    print(f"\nbest hyperparameters (rl-zoo format): {out / 'best.yml'}")
    print(f"repeat the best run: {trials[[t['run'] for t in trials].index(rows[0]['runs'][0])]['command']}")
    if not math.isfinite(rows[0]["success_mean"]):
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
