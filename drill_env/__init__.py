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

from drill_env.dynamics import Trajectory, simulate, simulate_batch  # noqa: E402
from drill_env.dynamics.analysis import summarize  # noqa: E402
from drill_env.envs import register_envs  # noqa: E402
from drill_env.params import ModelParams, load_yaml, preset  # noqa: E402

register_envs()

__version__ = "0.1.0"
__all__ = ["ModelParams", "Trajectory", "load_yaml", "preset", "simulate", "simulate_batch", "summarize", "__version__"]
