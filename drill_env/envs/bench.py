"""Environment benchmark: API overhead, native vector env against SyncVectorEnv, throughput."""

from __future__ import annotations

import time
from typing import Any

import gymnasium as gym
import numpy as np

from drill_env.dynamics.model import batch_kernel
from drill_env.envs.config import env_config
from drill_env.envs.core import DrillBatch

__all__ = ["run_env_bench", "env_report_lines"]

ENV_ID = "drill_env/DrillString-v0"


def _rate(fn: Any, n: int, repeats: int = 3) -> float:
    """Best calls-per-second of ``fn`` over ``repeats`` runs of ``n`` calls."""
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(n):
            fn()
        best = min(best, time.perf_counter() - t0)
    return n / best


def _native_rate(n: int, rng: np.random.Generator, calls: int) -> float:
    native = gym.make_vec(ENV_ID, num_envs=n)
    native.reset(seed=0)
    acts = rng.uniform(-1, 1, (n, 2)).astype(np.float32)
    return _rate(lambda: native.step(acts), calls) * n


def _under_load(measure: Any) -> float:
    """``measure()`` while one busy-loop process per core runs beside it."""
    import os
    import subprocess
    import sys

    busy = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(os.cpu_count() or 1)]
    try:
        time.sleep(0.5)
        return measure()
    finally:
        for p in busy:
            p.kill()
            p.wait()


def run_env_bench(quick: bool = False) -> dict[str, Any]:
    """Measure and print the environment table; returns the figures."""
    import drill_env.envs  # noqa: F401  (registration)

    n_steps = 300 if quick else 3000
    cfg = env_config("DrillString")
    rng = np.random.default_rng(0)

    env = gym.make(ENV_ID)
    env.reset(seed=0)
    action = np.zeros(2, np.float32)
    single = _rate(lambda: env.step(action), n_steps)

    # the bare kernel for the same simulated time: one string, one control period a call
    batch = DrillBatch(cfg, 1)
    batch.reset_index(0, np.random.default_rng(0), None)
    z, m, p, c, s = batch.states, batch.modes, batch.packed, batch.ctrls, batch.stats
    c[:, 0], c[:, 1] = cfg.nominal_command, batch.target_wob
    h, sub = cfg.time_step, cfg.substeps
    kernel = batch_kernel(1, cfg.model.n_disks)
    bare = _rate(lambda: kernel(z, m, p, c, h, sub, s), n_steps)

    cartpole = gym.make("CartPole-v1")
    cartpole.reset(seed=0)

    def cart_step() -> None:
        _, _, term, trunc, _ = cartpole.step(0)
        if term or trunc:
            cartpole.reset()

    cart = _rate(cart_step, 10 * n_steps)
    figures: dict[str, Any] = {
        "single_env_steps_per_s": single,
        "cartpole_steps_per_s": cart,
        "bare_kernel_steps_per_s": bare,
        "vector": {},
        "control_period_s": cfg.control_period,
        "substeps": cfg.substeps,
        "time_step_s": cfg.time_step,
    }
    for n in (64, 256):
        native = gym.make_vec(ENV_ID, num_envs=n)
        native.reset(seed=0)
        acts = rng.uniform(-1, 1, (n, 2)).astype(np.float32)
        native_rate = _rate(lambda native=native, acts=acts: native.step(acts), max(20, n_steps // 10)) * n
        sync = gym.make_vec(ENV_ID, num_envs=n, vectorization_mode="sync")
        sync.reset(seed=0)
        sync_rate = _rate(lambda sync=sync, acts=acts: sync.step(acts), max(5, n_steps // 100), repeats=1) * n
        figures["vector"][str(n)] = {"native_env_steps_per_s": native_rate, "sync_env_steps_per_s": sync_rate}
    figures["throughput_256"] = figures["vector"]["256"]["native_env_steps_per_s"]
    # under load: another process keeps every core busy (a second training run, say)
    loaded = _under_load(lambda: _native_rate(256, rng, max(20, n_steps // 10)))
    figures["loaded_256"] = loaded
    print("\n".join(env_report_lines(figures)))
    return figures


def env_report_lines(figures: dict[str, Any]) -> list[str]:
    """The environment table, from :func:`run_env_bench`'s figures (``bench --json``'s ``envs``).

    What ``bench --suite envs`` prints, and what the docs' generated table is (``docs/gen_tables.py``).
    """
    single, cart, bare = (
        figures["single_env_steps_per_s"],
        figures["cartpole_steps_per_s"],
        figures["bare_kernel_steps_per_s"],
    )
    rows = [
        (
            "single env via gym.make (default wrappers)",
            single,
            f"target >= 60,000; the API costs {bare / single:.1f}x the bare kernel's time",
        ),
        ("CartPole-v1 via gym.make, same run", cart, f"drill_env single env is {single / cart:.2f}x (target >= 0.4x)"),
        ("bare kernel, same simulated time", bare, ""),
    ]
    for n, v in figures["vector"].items():
        native_rate, sync_rate = v["native_env_steps_per_s"], v["sync_env_steps_per_s"]
        rows.append(
            (
                f"native vector env, {n} envs",
                native_rate,
                f"{native_rate / sync_rate:.0f}x SyncVectorEnv" + (" (target >= 400,000)" if n == "256" else ""),
            )
        )
        rows.append((f"SyncVectorEnv, {n} envs", sync_rate, ""))
    rows.append(
        (
            "native vector env, 256 envs, every core busy elsewhere",
            figures["loaded_256"],
            f"{figures['throughput_256'] / figures['loaded_256']:.1f}x slower than idle (target <= 3x)",
        )
    )
    lines = [
        f"control period {figures['control_period_s']} s = {figures['substeps']} integrator steps of "
        f"{figures['time_step_s']} s",
        "| measure | env-steps/s | ratio |",
        "|---|---|---|",
    ]
    lines += [f"| {name} | {rate:,.0f} | {ratio} |" for name, rate, ratio in rows]
    return [
        *lines,
        "",
        f"native vector env at 256 envs: {figures['throughput_256']:,.0f} env-steps/s (target >= 400,000)",
    ]
