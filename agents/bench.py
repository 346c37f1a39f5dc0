"""Training benchmark: env-steps/s of PPO's ``learn()`` for the shipped configs and thread splits.

``python -m drill_env bench --suite training`` prints one row per setting, measured in one
run: the previous config (16 envs x 256 steps, 512-sample minibatches) against the shipped
``configs/ppo.yml`` (64 x 64, 1024), the shipped config under each split of the cores
between torch (the gradient steps) and numba (the batched env step), the shipped config
on Stable Baselines Jax (sbx's PPO, the same hyperparameters), and every shipped rig
entry (:data:`RIG_ROWS`: full sensors, surface only, the residual policy) with the time one
training seed of it takes. Then SAC with
``configs/sac_sbx.yml``'s hyperparameters on both libraries, PyTorch (SB3) and JAX (sbx):
gradient steps/s and env steps/s side by side, and what one seed of the config costs.
"""

from __future__ import annotations

import os
import time
from pathlib import Path
from typing import Any

import numba
import torch

from agents.threads import configure_threads
from agents.zoo import CONFIGS

__all__ = ["learn_rate", "run_training_bench", "training_report_lines"]

ENV_ID = "drill_env/DrillString-v0"
OLD = {"n_envs": 16, "n_steps": 256, "batch_size": 512}
SHIPPED = {"n_envs": 64, "n_steps": 64, "batch_size": 1024}
RIG_ROWS = (
    ("ppo_rig.yml", "drill_env/DrillRig-v0"),
    ("ppo_rig.yml", "drill_env/DrillRigCalibrated-v0"),
    ("ppo_rig_residual.yml", "drill_env/DrillRigCalibrated-v0"),
    ("ppo_rig_surface.yml", "drill_env/DrillRig-v0"),
)
"""(zoo file in configs/, env id) of each rig row; a quick run measures the first only."""
OFFPOLICY_CONFIGS_BEFORE = {"sac": "sac_sbx.yml", "tqc": "tqc_sbx.yml", "crossq": "crossq_sbx.yml"}
"""The off-policy configs timed by figures written before they recorded theirs."""


def learn_rate(
    setting: dict[str, int],
    steps: int,
    torch_threads: int,
    numba_threads: int,
    env_id: str = ENV_ID,
    env_kwargs: dict[str, Any] | None = None,
    frame_stack: int = 1,
    residual: tuple[str, float] | None = None,
    library: str = "sb3",
) -> float:
    """Env-steps/s of ``PPO.learn(steps)`` with the default network, after one warm-up rollout.

    The run is PPO exactly as ``train.py`` builds it (``VecMonitor``, ``VecNormalize``,
    ten epochs), without the periodic evaluation, so the figure is the training loop's own.
    ``residual = (controller, scale)`` wraps the env as a residual policy's (agents.residual).
    ``library`` is ``"sb3"`` (PyTorch) or ``"sbx"`` (JAX, whose first rollout also compiles
    the update).
    """
    from stable_baselines3.common.vec_env import VecFrameStack, VecMonitor, VecNormalize

    import drill_env  # noqa: F401  (registration)
    from agents.algorithms import algorithm_class, device_kwargs
    from drill_env.envs.sb3 import make_sb3_vec_env

    torch.set_num_threads(torch_threads)
    numba.set_num_threads(numba_threads)
    n_envs, n_steps = setting["n_envs"], setting["n_steps"]
    raw = make_sb3_vec_env(env_id, num_envs=n_envs, **(env_kwargs or {}))
    if residual is not None:
        from agents.residual import ResidualVecEnv

        raw = ResidualVecEnv(raw, *residual)
    venv = VecNormalize(VecMonitor(raw), gamma=0.99)
    if frame_stack > 1:
        venv = VecFrameStack(venv, frame_stack)  # stacked after normalising, as train.py does
    venv.seed(0)
    device = device_kwargs(library)
    model = algorithm_class("ppo", library)(
        "MlpPolicy",
        venv,
        n_steps=n_steps,
        batch_size=setting["batch_size"],
        n_epochs=10,
        policy_kwargs={"net_arch": [64, 64], "log_std_init": -0.5},
        seed=0,
        **device,
    )
    rollout = n_envs * n_steps
    model.learn(rollout)  # first rollout and update: torch's and numba's first calls
    total = max(1, steps // rollout) * rollout
    t0 = time.perf_counter()
    model.learn(total, reset_num_timesteps=False)
    return total / (time.perf_counter() - t0)


OFFPOLICY_ROWS = (("tqc", "TQC"), ("crossq", "CrossQ"))
"""The other shipped off-policy routes the training bench times on sbx: the algorithm and its name."""


def offpolicy_config(algo: str) -> Path:
    """The config ``train.py --algo ALGO --library sbx`` takes on the field string without ``--config``."""
    from agents.zoo import default_config

    return Path(default_config(ENV_ID, algo, "sbx")[0])


def _training_length(config: Path, env_id: str = ENV_ID) -> float:
    """The env steps one seed of ``config``'s entry for ``env_id`` trains (its ``n_timesteps``)."""
    from agents.zoo import load_hyperparams

    return float(load_hyperparams(str(config), env_id)["n_timesteps"])


def offpolicy_rate(library: str, steps: int, algo: str = "sac", config: Path | None = None) -> tuple[float, float]:
    """(env steps/s, gradient steps/s) of ``algo``'s ``learn(steps)`` with ``config``'s settings and env keywords.

    ``config`` defaults to :func:`offpolicy_config` of ``algo`` (SAC's is timed on both libraries).

    The same hyperparameters, network and env on either library, one thread each, after a
    warm-up that fills the buffer past ``learning_starts`` and compiles JAX's update; no
    periodic evaluation. ``algo`` is ``sac``, or ``tqc`` or ``crossq`` on sbx.
    """
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

    import drill_env  # noqa: F401  (registration)
    from agents.algorithms import algorithm_class, device_kwargs
    from agents.zoo import load_hyperparams, parse_policy_kwargs, rate_schedules
    from drill_env.envs.sb3 import make_sb3_vec_env

    config = config or offpolicy_config(algo)
    hp = load_hyperparams(str(config), ENV_ID)
    n_envs, gradient_steps = int(hp["n_envs"]), int(hp["gradient_steps"])
    raw = make_sb3_vec_env(ENV_ID, num_envs=n_envs, **(hp.get("env_kwargs") or {}))
    venv = VecNormalize(VecMonitor(raw), gamma=float(hp["gamma"]))
    venv.seed(0)
    keys = ("learning_rate", "batch_size", "gamma", "tau", "train_freq", "gradient_steps")
    kwargs = {**{k: hp[k] for k in keys if k in hp}, **rate_schedules(hp)}  # a "lin_" rate, as train.py reads it
    device = device_kwargs(library)
    model = algorithm_class(algo, library)(
        "MlpPolicy",
        venv,
        buffer_size=steps + 4096,
        learning_starts=1024,
        policy_kwargs=parse_policy_kwargs(hp["policy_kwargs"], str(config)),
        seed=0,
        **device,
        **kwargs,
    )
    model.learn(2048)  # past learning_starts: the first updates compile (JAX) or warm up (torch)
    total = max(n_envs, steps // n_envs * n_envs)
    t0 = time.perf_counter()
    model.learn(total, reset_num_timesteps=False)
    rate = total / (time.perf_counter() - t0)
    return rate, rate * gradient_steps / n_envs


def offpolicy_rate_threads(algo: str, steps: int, threads: int, config: Path | None = None) -> tuple[float, float]:
    """:func:`offpolicy_rate` on sbx with ``threads`` for XLA, numba and torch, in a process of its own.

    XLA sizes its thread pool once, when JAX starts (:func:`~agents.threads.configure_threads`),
    and the bench's own process has started it at one thread: so a fresh interpreter, as
    ``train.py --threads N`` runs. Returns (env steps/s, gradient steps/s).
    """
    import json
    import subprocess
    import sys

    config = config or offpolicy_config(algo)
    code = (
        "import json, sys\n"
        "from agents.threads import configure_threads\n"
        f"configure_threads({int(threads)})\n"
        "from agents.bench import offpolicy_rate\n"
        f"print(json.dumps(offpolicy_rate('sbx', {int(steps)}, {algo!r}, {str(config)!r})))\n"
    )
    root = Path(__file__).resolve().parents[1]
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(filter(None, (str(root), os.environ.get("PYTHONPATH"))))}
    env.pop("XLA_FLAGS", None)  # the bench's own one-thread pool must not carry over
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=False, env=env, cwd=root)
    if done.returncode != 0:
        raise RuntimeError(f"the {threads}-thread {algo} rate's process failed:\n{done.stderr[-2000:]}")
    env_rate, gradient_rate = json.loads(done.stdout.strip().splitlines()[-1])
    return float(env_rate), float(gradient_rate)


def _entry_rate(config: Path, env_id: str, steps: int, library: str = "sb3") -> tuple[float, int]:
    """Env-steps/s of a shipped PPO entry on ``env_id`` (one thread each), and its training length.

    The entry's rollout, minibatch, env keywords, frame stack and residual controller, as
    ``train.py`` builds it.
    """
    from agents.zoo import load_hyperparams

    hp = load_hyperparams(str(config), env_id)
    setting = {k: int(hp[k]) for k in ("n_envs", "n_steps", "batch_size")}
    residual = (hp["residual"], float(hp.get("residual_scale", 0.5))) if hp.get("residual") else None
    stack = int(hp.get("frame_stack", 1) or 1)
    rate = learn_rate(setting, steps, 1, 1, env_id, hp.get("env_kwargs"), stack, residual, library)
    return rate, int(float(hp["n_timesteps"]))


def _default_route_rate(library: str, steps: int) -> tuple[float, str]:
    """Env-steps/s of ``make train``'s config on ``library`` (one thread each), and the config's name.

    The config is the one ``train.py`` takes for PPO on the field string without ``--config``
    (``agents.zoo.BEST_CONFIGS``), so the row times what ``make train`` trains.
    """
    from agents.zoo import default_config

    path = Path(default_config(ENV_ID, "ppo", library)[0])
    return _entry_rate(path, ENV_ID, steps, library)[0], path.name


def run_training_bench(quick: bool = False) -> dict[str, Any]:
    """Measure and print the training table; returns the figures."""
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1
    steps = 16_384 if quick else 131_072
    before = (torch.get_num_threads(), numba.get_num_threads())
    try:
        old = learn_rate(OLD, steps, cores, cores)
        # quick (smoke) runs measure the default split only
        pairs = [(1, 1)] if quick else [(t, n) for t in sorted({1, cores}) for n in sorted({1, cores})]
        splits = {(t, n): learn_rate(SHIPPED, steps, t, n) for t, n in pairs}
        rigs = {(c, e): _entry_rate(CONFIGS / c, e, steps) for c, e in (RIG_ROWS[:1] if quick else RIG_ROWS)}
        torch.set_num_threads(1)
        numba.set_num_threads(1)
        configure_threads(1)  # XLA's pool, before sbx imports JAX
        sbx_ppo = learn_rate(SHIPPED, steps, 1, 1, library="sbx")
        default_route = {lib: _default_route_rate(lib, steps) for lib in ("sb3", "sbx")}
        sac_steps = 4_096 if quick else 32_768
        offpolicy = {algo: offpolicy_config(algo) for algo in ("sac", *(a for a, _ in OFFPOLICY_ROWS))}
        sac = {lib: offpolicy_rate(lib, sac_steps, "sac", offpolicy["sac"]) for lib in ("sb3", "sbx")}
        # quick (smoke) runs leave them out: each JAX algorithm compiles its own update
        others = {} if quick else {a: offpolicy_rate("sbx", sac_steps, a, offpolicy[a]) for a, _ in OFFPOLICY_ROWS}
        # each seed's wall time on every core: train.py --threads <cores> (a process each, for XLA's pool)
        threaded = (
            {}
            if quick or cores < 2
            else {
                a: offpolicy_rate_threads(a, sac_steps, cores, offpolicy[a])
                for a in ("sac", *(a for a, _ in OFFPOLICY_ROWS))
            }
        )
    finally:
        torch.set_num_threads(before[0])
        numba.set_num_threads(before[1])
    best = max(splits, key=splits.get)
    figures = {
        "sac_steps_per_s": {lib: {"env": e, "gradient": g} for lib, (e, g) in sac.items()},
        "offpolicy_sbx_steps_per_s": {algo: {"env": e, "gradient": g} for algo, (e, g) in others.items()},
        "offpolicy_sbx_threaded_steps_per_s": {algo: {"env": e, "gradient": g} for algo, (e, g) in threaded.items()},
        "offpolicy_configs": {algo: config.name for algo, config in offpolicy.items()},
        "rig_steps_per_s": {f"{env_id} {config}": rate for (config, env_id), (rate, _) in rigs.items()},
        "previous_config_steps_per_s": old,
        "sbx_ppo_steps_per_s": sbx_ppo,
        "make_train_steps_per_s": {lib: {"config": name, "rate": rate} for lib, (rate, name) in default_route.items()},
        "shipped_config_steps_per_s": {f"torch{t}_numba{n}": r for (t, n), r in splits.items()},
        "fastest_split": {"torch_threads": best[0], "numba_threads": best[1]},
        "cores": cores,
        "steps_per_row": steps,
        "sac_steps_per_row": sac_steps,
    }
    print("\n".join(training_report_lines(figures)))
    return figures


def training_report_lines(figures: dict[str, Any]) -> list[str]:
    """The training tables as markdown, from :func:`run_training_bench`'s figures (``bench --json``'s ``training``).

    What ``bench --suite training`` prints, and what the docs' generated training table is
    (``docs/gen_tables.py``), so the two cannot differ. Each rig entry's one-seed time is its
    config's ``n_timesteps`` over its rate. Figures written before they recorded their cores
    and row lengths read as 2 cores, 131,072 PPO and 32,768 SAC steps a row.
    """
    import yaml

    cores = int(figures.get("cores", 2))
    old = figures["previous_config_steps_per_s"]
    splits = {
        (int(k[5 : k.index("_")]), int(k[k.index("numba") + 5 :])): r
        for k, r in figures["shipped_config_steps_per_s"].items()
    }
    best = (figures["fastest_split"]["torch_threads"], figures["fastest_split"]["numba_threads"])
    sbx_ppo = figures["sbx_ppo_steps_per_s"]
    lines = [
        f"PPO learn() on {ENV_ID}, {int(figures.get('steps_per_row', 131_072)):,} env steps per row, {cores} cores, "
        "no periodic evaluation",
        "",
        "| setting | torch threads | numba threads | env-steps/s | ratio |",
        "|---|---|---|---|---|",
        f"| previous config, 16 envs x 256 steps, minibatch 512 | {cores} | {cores} | {old:,.0f} | 1.00x |",
    ]
    for (t, n), rate in splits.items():
        mark = " (fastest)" if (t, n) == best else ""
        lines.append(
            f"| configs/ppo.yml, 64 envs x 64 steps, minibatch 1024 | {t} | {n} | {rate:,.0f} "
            f"| {rate / old:.2f}x{mark} |"
        )
    lines.append(
        f"| configs/ppo.yml on sbx (JAX), 64 envs x 64 steps, minibatch 1024 | 1 (XLA) | 1 | {sbx_ppo:,.0f} "
        f"| {sbx_ppo / old:.2f}x |"
    )
    rigs = []
    for config, env_id in RIG_ROWS:
        rate = figures["rig_steps_per_s"].get(f"{env_id} {config}")
        if rate is not None:
            total = int(_training_length(CONFIGS / config, env_id))
            rigs.append((config, env_id, rate, total))
            lines.append(f"| {env_id}, configs/{config} | 1 | 1 | {rate:,.0f} | {rate / old:.2f}x |")
    lines += [
        "",
        f"* 1M steps of learn() at the fastest split: {1e6 / splits[best]:.0f} s on SB3, {1e6 / sbx_ppo:.0f} s on sbx "
        f"(sbx / SB3 at one thread each: {sbx_ppo / splits[(1, 1)]:.2f}x; target: make train's training <= 45 s)",
    ]
    route = figures.get("make_train_steps_per_s")  # figures written before this row lack it
    if route:
        sb3, sbx = route["sb3"], route["sbx"]
        lines.append(
            f"* make train's config, 1M steps of learn() at one thread each: {1e6 / sb3['rate']:.0f} s on SB3 "
            f"(configs/{sb3['config']}), {1e6 / sbx['rate']:.0f} s on sbx (configs/{sbx['config']}); sbx / SB3 "
            f"{sbx['rate'] / sb3['rate']:.2f}x (target <= 45 s)"
        )
    for config, env_id, rate, total in rigs:
        lines.append(
            f"* {env_id}: one seed of configs/{config}, {total:,} steps of learn(): {total / rate:.0f} s (target 300 s)"
        )
    configs = {**OFFPOLICY_CONFIGS_BEFORE, **figures.get("offpolicy_configs", {})}
    sac_config = CONFIGS / configs["sac"]
    hp = yaml.safe_load(sac_config.read_text())[ENV_ID]
    sac = figures["sac_steps_per_s"]
    lines += [
        "",
        f"Off-policy learn() on {ENV_ID}: SAC with configs/{configs['sac']}'s settings ({hp['n_envs']} envs, "
        f"{hp['gradient_steps']} gradient steps per vector step, {hp['policy_kwargs']}) on both libraries, TQC and "
        f"CrossQ with their configs on sbx; {int(figures.get('sac_steps_per_row', 32_768)):,} env steps per row, "
        "one thread",
        "",
        "| library | env-steps/s | gradient steps/s | ratio | one seed of the config |",
        "|---|---|---|---|---|",
    ]
    budget = _training_length(sac_config)
    rows = [("SB3 (PyTorch)" if lib == "sb3" else "sbx (JAX)", rates, budget) for lib, rates in sac.items()]
    for algo, name in OFFPOLICY_ROWS:  # figures written before these rows hold SAC's only
        rates = figures.get("offpolicy_sbx_steps_per_s", {}).get(algo)
        if rates is not None:
            config = CONFIGS / configs[algo]
            rows.append((f"{name}, sbx (JAX), configs/{config.name}", rates, _training_length(config)))
    for label, rates, length in rows:
        lines.append(
            f"| {label} | {rates['env']:,.0f} | {rates['gradient']:,.0f} | "
            f"{rates['env'] / sac['sb3']['env']:.2f}x | {length / rates['env'] / 60:.1f} min (target 15 min) |"
        )
    threaded = figures.get("offpolicy_sbx_threaded_steps_per_s") or {}  # figures written before lack these rows
    names = {"sac": "SAC", **dict(OFFPOLICY_ROWS)}
    for algo, rates in threaded.items():
        config = CONFIGS / configs[algo]
        one = sac["sbx"] if algo == "sac" else figures["offpolicy_sbx_steps_per_s"][algo]
        lines.append(
            f"| {names[algo]}, sbx (JAX), configs/{config.name}, {cores} threads (train.py --threads {cores}) "
            f"| {rates['env']:,.0f} | {rates['gradient']:,.0f} | {rates['env'] / sac['sb3']['env']:.2f}x "
            f"({rates['env'] / one['env']:.2f}x one thread) | {_training_length(config) / rates['env'] / 60:.1f} min "
            "(target 15 min) |"
        )
    return lines
