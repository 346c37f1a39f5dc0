"""drill_env: drill-string stick-slip simulator and reinforcement-learning workbench.

Quick start::

    from drill_env import preset, simulate, summarize
    traj = simulate(preset("field"), 300.0, wob=3.0e4)
    print(summarize(traj)["period_s"])
"""

import os

# Numba's OpenMP threads spin after each parallel step before they sleep. With GNU
# OpenMP's default spin (300,000 polls) they kept the cores from the Python thread when
# another process was busy: the 256-env vector env ran 3.6x slower than idle. With
# 10,000 it loses about 2x and keeps its idle speed and launch latency (~3 us; sleeping
# at once, OMP_WAIT_POLICY=passive, costs ~19 us a launch). See docs/benchmarks.md. Read
# when OpenMP starts, so it is set on import; a user's own setting wins.
os.environ.setdefault("GOMP_SPINCOUNT", "10000")

# Before any kernel loads: a cache compiled from other sources would run stale machine code
# (kernel_cache says why), silently; the check costs about 2 ms.
from drill_env.kernel_cache import clear_stale_cache  # noqa: E402

clear_stale_cache()

from drill_env.envs import register_envs  # noqa: E402
from drill_env.lazy import lazy_attributes  # noqa: E402

# Registering the envs needs only their entry-point strings; the kernels, the env modules
# and the convenience names below load on first use (``import drill_env`` stays light:
# every ``--help`` and every worker process pays it).
register_envs()

# the package version: one number, written in drill_env/version.py (pyproject.toml reads it there)
from drill_env.version import __version__  # noqa: E402

_LAZY = {
    "ModelParams": "drill_env.params",
    "load_yaml": "drill_env.params",
    "preset": "drill_env.params",
    "Trajectory": "drill_env.dynamics.model",
    "simulate": "drill_env.dynamics.model",
    "simulate_batch": "drill_env.dynamics.model",
    "summarize": "drill_env.dynamics.analysis",
}

__all__ = [*_LAZY, "__version__"]


__getattr__, __dir__ = lazy_attributes(__name__, _LAZY)
