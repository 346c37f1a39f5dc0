"""Compile the numba kernels ahead of their first use (``python -m drill_env compile``).

Numba compiles a kernel on its first call and caches the machine code next to the
source (``__pycache__``, or ``NUMBA_CACHE_DIR``). ``make setup`` runs this once, so the
first simulation, env step, continuation or calibration starts from the cache instead
of waiting for the compiler. The kernels are compiled with the argument types the
library passes them, by calling the public functions on tiny problems, in two worker
processes. Processes share no compiler state, so each group compiles the step loop it
links (the simulator's and the env step's are separate entry points anyway).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context

import numpy as np

from drill_env.kernel_cache import clear_stale_cache

__all__ = ["GROUPS", "clear_stale_cache", "compile_kernels"]


def _simulator() -> None:
    from drill_env import preset, simulate, simulate_batch
    from drill_env.dynamics.model import PARALLEL_FROM, initial_state
    from drill_env.dynamics.sensors import measure

    field = preset("field")
    simulate(field, 0.5)  # the unrolled four-disk step loop
    measure(simulate(preset("rig-shaft1"), 0.1), np.random.default_rng(0))  # the rig's encoders
    simulate(field.replace(n_pipe=2), 0.5)  # the general chain
    for n in (1, PARALLEL_FROM):  # serial and parallel batch kernels
        simulate_batch(field, np.tile(initial_state(field), (n, 1)), 0.1, time_step=0.05)


def _continuation() -> None:
    from drill_env import preset
    from drill_env.continuation.system import ContinuationSystem
    from drill_env.dynamics.model import equilibrium_state

    system = ContinuationSystem(preset("field"), "wob")
    x = np.zeros(system.dim)
    equilibrium_state(system.params, 1.0)  # the friction law, called from Python
    system.reaction_torque(x)
    system.f(x, system.value)
    system.jac(x, system.value)
    system.flow(x, system.value, 0.1, n_steps=2)
    system.flow_end(x, system.value, 0.1, n_steps=2)
    system.samples(x, system.value, 0.1, n_steps=2)


def _envs() -> None:
    import gymnasium as gym

    import drill_env  # noqa: F401  (registration)
    from drill_env.dynamics.model import PARALLEL_FROM

    # the calibrated rig: a two-body chain (its rigid top assembly), the general step kernel
    for env_id in ("drill_env/DrillString-v0", "drill_env/DrillRig-v0", "drill_env/DrillRigCalibrated-v0"):
        env = gym.make(env_id)
        env.reset(seed=0)
        env.step(env.action_space.sample())
    venv = gym.make_vec("drill_env/DrillString-v0", num_envs=PARALLEL_FROM)
    venv.reset(seed=0)
    venv.step(np.zeros((PARALLEL_FROM, 2), np.float32))


def _calibration() -> None:
    from drill_env import preset
    from drill_env.calibration.closed_loop import closed_loop_run
    from drill_env.calibration.replay import replay, replay_batch
    from drill_env.calibration.signals import lowpass

    rig = preset("rig-shaft1")
    top, wob = np.full(40, 4.0), np.full(40, rig.wob)
    replay(rig, top, wob, 0.01, (4.0, 0.0))
    replay_batch([rig, rig], top, wob, 0.01, (4.0, 0.0))
    lowpass(np.ones((2, 40)), 1000.0, 10.0)
    closed_loop_run([rig], 0.01, rig.wob, 1e-3)
    calibrated = preset("rig-calibrated")  # two bodies: the general chain's kernels
    closed_loop_run([calibrated], 0.01, calibrated.wob, 1e-3)


GROUPS: dict[str, list[tuple[str, Callable[[], None]]]] = {
    "simulator and continuation": [("simulator", _simulator), ("continuation", _continuation)],
    "environments and calibration": [("environments", _envs), ("calibration", _calibration)],
}
"""The kernels to compile, in groups that run side by side (one process each)."""


def _run_group(name: str) -> list[tuple[str, float]]:
    times = []
    for label, task in GROUPS[name]:
        t0 = time.perf_counter()
        task()
        times.append((label, time.perf_counter() - t0))
    return times


def compile_kernels(jobs: int = 2, quiet: bool = False) -> dict[str, float]:
    """Compile (or load from the cache) every kernel; returns seconds per task.

    ``jobs`` worker processes (at most one per group). Run it again after changing a
    kernel's source: when any source changed, the cache is dropped first
    (:func:`~drill_env.kernel_cache.clear_stale_cache`, which ``import drill_env`` runs too)
    and everything compiles afresh.
    """
    if jobs < 1:
        raise ValueError(f"jobs = {jobs} must be >= 1")
    t0 = time.perf_counter()
    if clear_stale_cache() and not quiet:  # import drill_env checked already, unless a source changed since
        print("the package's sources changed since the last compile: its numba cache was dropped", flush=True)
    if not quiet:
        groups = "; ".join(GROUPS)
        print(f"compiling the numba kernels in {min(jobs, len(GROUPS))} process(es): {groups} ...", flush=True)
    with ProcessPoolExecutor(max_workers=min(jobs, len(GROUPS)), mp_context=get_context("spawn")) as pool:
        results = dict(zip(GROUPS, pool.map(_run_group, GROUPS), strict=True))
    out = {label: secs for times in results.values() for label, secs in times}
    if not quiet:
        for label, secs in out.items():
            print(f"compiled {label:14s} {secs:5.1f} s")
        print(f"kernels ready in {time.perf_counter() - t0:.1f} s (cached for later runs)")
    return out
