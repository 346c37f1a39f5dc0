"""Train PPO, recurrent PPO, SAC, TQC or CrossQ on a drill_env environment (rl-zoo-style configs).

    python train.py                                   # PPO on DrillString-v0, configs/ppo_integral.yml
    python train.py --algo sac --timesteps 200000 --seed 1 --out runs/sac-1
    python train.py --algo sac --library sbx --config configs/sac_sbx.yml   # SAC on JAX
    python train.py --resume runs/ppo                 # continue a run where it stopped
    python train.py --seeds 0 1 2 3 4 --out runs/ppo  # five runs in turn: runs/ppo-0 .. runs/ppo-4

The run folder holds, as the rl-zoo's do: ``model.zip`` (latest), ``best_model.zip``
(best periodic evaluation), ``vecnormalize.pkl``, ``config.yml`` (the hyperparameters
used), ``args.yml``, ``checkpoints/``, ``evaluations.npz`` and TensorBoard logs in
``tb/``. Every file is written atomically; Ctrl-C leaves a loadable ``model.zip``.
Training steps the native batched environment through the SB3 ``VecEnv`` adapter, and a
curriculum callback raises the reset level as the training success rate rises.

Besides the rl-zoo's keys, a config may hold ``frame_stack`` (the last N observations,
stacked after normalising) and ``residual: <controller>`` with ``residual_scale``: the
policy then learns a correction added to that classical controller's action
(agents.residual; configs/ppo_rig_residual.yml), and ``select_best: success``: the best
model is the one that succeeds in the most evaluation episodes, by the benchmark's rule on
their last steps, the return breaking ties, or ``select_best: final``: the model at the end of
training (``return``, the default, is SB3's rule: the highest mean return, which a policy
can earn in the transient and lose in the tail).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import sys
import tempfile
import zipfile
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

import drill_env  # noqa: F401  (registers the ids)
from agents.algorithms import ALGOS, LIBRARIES, algorithm_class, check_algorithm, device_kwargs
from agents.threads import configure_threads
from agents.zoo import default_config, load_hyperparams, parse_policy_kwargs, rate_schedules
from drill_env.cli_support import error_text
from drill_env.io import INTERRUPTED, atomic_write_text

MAX_EVAL_ENVS = 16  # evaluation episodes run side by side, at most this many at once
# a checkpoint every this many evaluations' steps: SB3's save writes every attribute as JSON
# (0.3 s a save), which at every evaluation took a sixth of a 1M-step run; Ctrl-C saves anyway
CHECKPOINT_EVALS = 5


def eval_seed(seed: int) -> int:
    """The seed of a run's evaluation episodes: reseeded with it before every evaluation, apart from training's."""
    return 10_000 + seed


@dataclass
class TrainArgs:
    """Command-line arguments (also written to ``args.yml``)."""

    algo: str = "ppo"  # ppo, sac, ppo_lstm, tqc or crossq (agents.algorithms)
    library: str = "sb3"  # sb3 (PyTorch) or sbx (JAX; the sbx extra)
    env: str = "drill_env/DrillString-v0"  # registered environment id
    config: str | None = None  # zoo-style YAML; default the best shipped one (BEST_CONFIGS), else configs/<algo>.yml
    timesteps: int | None = None  # total env steps; default the config's n_timesteps
    seed: int = 0  # seeds the policy and the training envs
    out: str | None = None  # run folder; default runs/<algo>-<seed>
    resume: str | None = None  # run folder to continue
    eval_freq: int = 20_000  # env steps between evaluations
    eval_episodes: int = 16  # episodes per evaluation, the same ones every time (one batch of MAX_EVAL_ENVS)
    progress: bool = True  # progress bar
    threads: int | None = None  # threads for torch and for numba; default 1 (see agents.threads)
    env_kwargs: dict[str, Any] | None = None  # extra env keywords (zoo style --env-kwargs key:value)


def _atomic_save(save: Any, path: Path) -> None:
    """Save through ``save(tmp)`` then rename (a half-written model never replaces a good one)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=path.suffix)
    os.close(fd)
    try:
        save(tmp)
        os.replace(tmp, path)
    finally:
        Path(tmp).unlink(missing_ok=True)


def wrapper_keys(hp: dict[str, Any]) -> tuple[int, str | None, float]:
    """The zoo keys that wrap the envs, checked: ``frame_stack``, ``residual``, ``residual_scale``.

    ``ValueError`` naming the key and its allowed values; :func:`train` calls it before it
    writes anything.
    """
    frame_stack = int(hp.get("frame_stack", 1) or 1)
    if not 1 <= frame_stack <= 64:
        raise ValueError(f"frame_stack = {frame_stack} is out of range: allowed 1..64")
    residual, scale = hp.get("residual"), hp.get("residual_scale", 0.5)
    if residual is None:
        if "residual_scale" in hp:
            raise ValueError("residual_scale is set without residual: name the controller (residual: lqr-observer)")
        return frame_stack, None, 0.5
    from agents.residual import check_residual

    return (frame_stack, *check_residual(residual, scale))


def build(args: TrainArgs, hp: dict[str, Any], run: Path) -> tuple[Any, Any, Any]:
    """Model, training VecEnv and evaluation VecEnv from the hyperparameters."""
    from stable_baselines3.common.vec_env import VecFrameStack, VecMonitor, VecNormalize

    from drill_env.envs.sb3 import make_sb3_vec_env

    hp = dict(hp)
    n_envs = int(hp.pop("n_envs", 16))
    hp.pop("n_timesteps", None)
    normalize = hp.pop("normalize", True)
    frame_stack, residual, residual_scale = wrapper_keys(hp)
    for key in ("frame_stack", "residual", "residual_scale", "select_best"):
        hp.pop(key, None)
    env_kwargs = {**(hp.pop("env_kwargs", {}) or {}), **(args.env_kwargs or {})}
    hp.update(rate_schedules(hp))
    policy = hp.pop("policy", "MlpPolicy")
    policy_kwargs = hp.pop("policy_kwargs", None)
    if isinstance(policy_kwargs, str):
        # zoo files write policy_kwargs as a Python expression such as "dict(net_arch=[64, 64])":
        # parsed, never evaluated (an attribute chain escapes an eval with empty builtins)
        policy_kwargs = parse_policy_kwargs(policy_kwargs, f"{args.config or args.algo + '.yml'}: policy_kwargs")

    def raw(n: int, **kwargs: Any) -> Any:
        env = make_sb3_vec_env(args.env, num_envs=n, **kwargs)
        if residual is None:
            return env
        from agents.residual import ResidualVecEnv

        # the controller reads the raw readings, under the normalising and stacking wrappers
        return ResidualVecEnv(env, residual, residual_scale)

    venv = VecMonitor(raw(n_envs, **env_kwargs))
    venv.seed(args.seed)
    # one env per evaluation episode, stepped together: SB3's evaluate_policy spreads the
    # episodes over the envs, and one batched policy call per step replaces eight
    n_eval_envs = max(1, min(args.eval_episodes, MAX_EVAL_ENVS))
    # on the env's own episodes and reward (EPISODE_KEYS and REWARD_KEYS shape training only), every start
    from agents.evaluate import EPISODE_KEYS, REWARD_KEYS

    eval_kwargs = {k: v for k, v in env_kwargs.items() if k not in (*EPISODE_KEYS, *REWARD_KEYS)}
    # the benchmark's starts (the env's config says which: the lumped tier's level 3, the wave tier's stick-slip)
    import gymnasium as gym

    evaluation = gym.make(args.env, **eval_kwargs).unwrapped.cfg.evaluation_settings()
    eval_venv = VecMonitor(raw(n_eval_envs, **{**eval_kwargs, **evaluation}))
    norm_path = run / "vecnormalize.pkl"
    if normalize:
        norm_kwargs = normalize if isinstance(normalize, dict) else {}
        if args.resume and norm_path.exists():
            venv = VecNormalize.load(str(norm_path), venv)
        else:
            venv = VecNormalize(venv, gamma=hp.get("gamma", 0.99), **norm_kwargs)
        eval_venv = VecNormalize(eval_venv, training=False, **{**norm_kwargs, "norm_reward": False})
    if frame_stack > 1:
        # stacked after normalising, as the rl-zoo does: the statistics are per reading
        venv, eval_venv = VecFrameStack(venv, frame_stack), VecFrameStack(eval_venv, frame_stack)
    algo = algorithm_class(args.algo, args.library)
    device = device_kwargs(args.library)
    if args.resume:
        model = algo.load(run / "model.zip", env=venv, tensorboard_log=str(run / "tb"), **device)
    else:
        model = algo(
            policy,
            venv,
            seed=args.seed,
            tensorboard_log=str(run / "tb"),
            verbose=0,
            policy_kwargs=policy_kwargs,
            **device,
            **hp,
        )
    return model, venv, eval_venv


def select_best(hp: dict[str, Any]) -> str:
    """The zoo key ``select_best``: how the best model is chosen (``agents.eval_callback.SELECT_BEST``), checked.

    ``"return"`` (the default, SB3's rule), ``"success"``: the most evaluation episodes
    that succeed by the benchmark's rule, the return breaking ties, or ``"final"``: the model
    at the end of training (the periodic evaluations still run, for the curves).
    """
    from agents.eval_callback import check_select_best

    return check_select_best(hp.get("select_best", "return"))


def make_callbacks(args: TrainArgs, run: Path, eval_venv: Any, n_envs: int, select: str = "return") -> Any:
    """Evaluation (best model, chosen by ``select``), checkpoints and the curriculum; frequencies in env steps."""
    from stable_baselines3.common.callbacks import CallbackList, CheckpointCallback

    from agents.curriculum import CurriculumCallback
    from agents.eval_callback import DirectEvalCallback

    # SB3's EvalCallback, its deterministic actions without building a distribution per step
    eval_cb = DirectEvalCallback(
        eval_venv,
        best_model_save_path=str(run),
        log_path=str(run),
        eval_freq=max(1, args.eval_freq // max(n_envs, 1)),
        n_eval_episodes=args.eval_episodes,
        deterministic=True,
        verbose=0,
        episode_seed=eval_seed(args.seed),
        select=select,
        # the env's own success window, as the evaluation judges an episode
        tail_steps=getattr(eval_venv.get_attr("cfg")[0], "success_tail_steps", None) if select == "success" else None,
    )
    ckpt_cb = CheckpointCallback(
        save_freq=max(1, CHECKPOINT_EVALS * args.eval_freq // n_envs),
        save_path=str(run / "checkpoints"),
        save_vecnormalize=True,
    )
    callbacks = [eval_cb, ckpt_cb]
    if hasattr(eval_venv.get_attr("cfg")[0], "curriculum_level"):  # an env with curriculum levels (the lumped tier)
        callbacks.append(CurriculumCallback())
    return CallbackList(callbacks)


def save_run(model: Any, run: Path) -> None:
    """Latest model and normalisation statistics, atomically."""
    _atomic_save(lambda tmp: model.save(tmp), run / "model.zip")
    from stable_baselines3.common.vec_env import unwrap_vec_normalize

    norm = unwrap_vec_normalize(model.get_env())
    if norm is not None:
        _atomic_save(lambda tmp: norm.save(tmp), run / "vecnormalize.pkl")


def train(args: TrainArgs) -> Path:
    """Train and return the run folder."""
    check_algorithm(args.algo, args.library)
    run = Path(args.resume or args.out or f"runs/{args.algo}-{args.seed}")
    if args.resume:
        if not (run / "model.zip").exists():
            raise ValueError(f"--resume {run}: no model.zip to continue from")
        saved = yaml.safe_load((run / "args.yml").read_text())
        args = TrainArgs(**{**saved, "resume": str(run), "timesteps": args.timesteps or saved.get("timesteps")})
    config = args.config
    if config is None:
        config, why = default_config(args.env, args.algo, args.library)
        if why and not args.resume:
            print(f"train.py: {why}", file=sys.stderr)
    hp = load_hyperparams(config, args.env)
    total = int(args.timesteps or hp.get("n_timesteps", 200_000))
    if total < 1:
        raise ValueError(f"--timesteps = {total} must be >= 1")
    if args.eval_freq < 1:
        raise ValueError(f"--eval-freq = {args.eval_freq} must be >= 1 (env steps between evaluations)")
    if args.eval_episodes < 1:
        raise ValueError(f"--eval-episodes = {args.eval_episodes} must be >= 1")
    wrapper_keys(hp)  # a bad key or rate is said before the run folder is made
    rate_schedules(hp)
    select = select_best(hp)
    done = saved_steps(run) if args.resume else None
    if done is not None and done >= total:  # said before torch loads, and nothing is rewritten
        print(
            f"--resume {run}: already trained {done} of {total} steps; nothing to do "
            "(pass a larger --timesteps to continue)",
            file=sys.stderr,
        )
        return run
    configure_threads(args.threads)
    run.mkdir(parents=True, exist_ok=True)
    atomic_write_text(run / "config.yml", yaml.safe_dump({args.env: hp}, sort_keys=False))
    atomic_write_text(run / "args.yml", yaml.safe_dump(asdict(args), sort_keys=False))
    model, venv, eval_venv = build(args, hp, run)
    callbacks = make_callbacks(args, run, eval_venv, venv.num_envs, select)
    remaining = total - model.num_timesteps if args.resume else total
    if remaining <= 0:
        print(
            f"--resume {run}: already trained {model.num_timesteps} of {total} steps; nothing to do "
            "(pass a larger --timesteps to continue)",
            file=sys.stderr,
        )
        return run
    interrupted = False
    try:
        if remaining > 0:
            model.learn(
                total_timesteps=remaining,
                callback=callbacks,
                # on a terminal only: in a log file each redraw would be one more line
                progress_bar=args.progress and sys.stderr.isatty(),
                reset_num_timesteps=not args.resume,
                tb_log_name=args.algo,
            )
    except KeyboardInterrupt:
        print("\ntrain.py: interrupted; saving a loadable model", file=sys.stderr)
        interrupted = True
    finally:
        save_run(model, run)
    if select == "final" or not (run / "best_model.zip").exists():
        # "final": the model at the end of training is the one kept (a rate decayed to 0 has converged)
        _atomic_save(lambda tmp: model.save(tmp), run / "best_model.zip")
    print(f"run folder: {run} ({model.num_timesteps} steps)")
    if interrupted:
        raise KeyboardInterrupt  # saved; main reports it and exits 130
    return run


def parse_runs(argv: list[str] | None = None) -> list[TrainArgs]:
    """The runs a command line asks for: one, or one per ``--seeds`` entry (each its own folder)."""
    seeds: list[int] = []
    args = parse_args(argv, seeds)
    if not seeds:
        return [args]
    if args.resume:
        raise ValueError("--seeds trains new runs; --resume continues one: give one of them")
    if len(set(seeds)) != len(seeds):
        raise ValueError(f"--seeds {' '.join(map(str, seeds))}: a seed is given twice")
    runs = []
    for seed in seeds:
        if args.out is None:
            out = None  # runs/<algo>-<seed>
        elif "{seed}" in args.out:
            out = args.out.replace("{seed}", str(seed))
        else:
            out = f"{args.out}-{seed}"
        runs.append(dataclasses.replace(args, seed=seed, out=out))
    return runs


def make_parser() -> argparse.ArgumentParser:
    """The argument parser of ``python train.py`` (the docs' command checks parse with it too)."""
    parser = argparse.ArgumentParser(prog="python train.py", description=__doc__.splitlines()[0])
    d = TrainArgs()
    parser.add_argument("--algo", default=d.algo, choices=ALGOS, help=f"algorithm (default {d.algo})")
    parser.add_argument(
        "--library",
        default=d.library,
        choices=LIBRARIES,
        help=f"sb3 (PyTorch) or sbx (JAX, pip install 'drill_env[sbx]'; default {d.library})",
    )
    parser.add_argument("--env", default=d.env, help=f"Gymnasium env id (default {d.env})")
    parser.add_argument(
        "--config",
        default=d.config,
        help="zoo-style YAML (default: the best shipped entry for the env and algorithm, else configs/<algo>.yml)",
    )
    parser.add_argument("--timesteps", type=int, default=d.timesteps, help="total env steps (default: the config's)")
    parser.add_argument("--seed", type=int, default=d.seed, help=f"seed of the envs and the model (default {d.seed})")
    parser.add_argument(
        "--seeds",
        type=int,
        nargs="+",
        default=None,
        metavar="SEED",
        help="train one run per seed, in turn (--out gets -<seed> appended, or fills a {seed} in it)",
    )
    parser.add_argument("--out", default=d.out, help="run folder (default runs/<algo>-<seed>)")
    parser.add_argument("--resume", default=d.resume, help="run folder to continue (up to --timesteps in total)")
    parser.add_argument(
        "--eval-freq", type=int, default=d.eval_freq, help=f"env steps between evaluations (default {d.eval_freq})"
    )
    parser.add_argument(
        "--eval-episodes",
        type=int,
        default=d.eval_episodes,
        help=f"episodes per evaluation (default {d.eval_episodes})",
    )
    parser.add_argument(
        "--threads",
        type=int,
        default=d.threads,
        help="threads for torch and numba (default 1, the fastest: bench --suite training)",
    )
    parser.add_argument("--quiet", dest="progress", action="store_false", help="no progress bar")
    parser.add_argument(
        "--no-progress", dest="no_progress_old", action="store_true", help="deprecated spelling of --quiet"
    )
    parser.add_argument("--env-kwargs", nargs="*", default=None, metavar="KEY:VALUE", help="extra env keywords")
    return parser


def parse_args(argv: list[str] | None = None, seeds: list[int] | None = None) -> TrainArgs:
    """Parse the command line into :class:`TrainArgs`; ``--seeds`` go into ``seeds`` (see :func:`parse_runs`)."""
    ns = make_parser().parse_args(argv)
    values = vars(ns)
    many = values.pop("seeds")  # parse_runs makes one TrainArgs per seed
    if seeds is not None and many:
        seeds.extend(many)
    if values.pop("no_progress_old"):
        print("train.py: --no-progress is deprecated; use --quiet", file=sys.stderr)
        values["progress"] = False
    if ns.env_kwargs:
        from agents.evaluate import parse_env_kwargs

        try:
            values["env_kwargs"] = parse_env_kwargs(ns.env_kwargs)
        except ValueError as exc:
            raise SystemExit(f"train.py: error: {error_text(exc)}") from None
    return TrainArgs(**values)


def saved_steps(run: Path) -> int | None:
    """Env steps the run's ``model.zip`` has trained, from the zip's JSON (no torch needed)."""
    try:
        with zipfile.ZipFile(run / "model.zip") as z:
            return int(json.loads(z.read("data"))["num_timesteps"])
    except (OSError, KeyError, ValueError, zipfile.BadZipFile):
        return None  # not an SB3 zip we can read without loading it: build() decides


def main(argv: list[str] | None = None) -> int:
    """Entry point; bad input prints one line and exits 2."""
    try:
        for args in parse_runs(argv):
            train(args)
    except ValueError as exc:
        print(f"train.py: error: {error_text(exc)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return INTERRUPTED  # the run folder holds a loadable model (said above)
    return 0


if __name__ == "__main__":
    np.set_printoptions(precision=4)
    sys.exit(main())
