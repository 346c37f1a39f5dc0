"""drill_env: drill-string stick-slip simulator and reinforcement-learning workbench.

Quick start::

    from drill_env import preset, simulate, summarize
    traj = simulate(preset("field"), 300.0, wob=3.0e4)
    print(summarize(traj)["period_s"])
"""

import os

# Numba's OpenMP threads otherwise spin at the end of every parallel step and take the
# cores from the Python thread when another process is busy: the 256-env vector env then
# ran 3.6x slower than idle, against 1.9x when waiting threads sleep (same idle speed,
# see docs/benchmarks.md). It must be set before the OpenMP runtime starts; a user's
# own setting wins.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

from drill_env.dynamics import Trajectory, simulate, simulate_batch  # noqa: E402
from drill_env.dynamics.analysis import summarize  # noqa: E402
from drill_env.envs import register_envs  # noqa: E402
from drill_env.params import ModelParams, load_yaml, preset  # noqa: E402

register_envs()

__version__ = "0.1.0"
__all__ = ["ModelParams", "Trajectory", "load_yaml", "preset", "simulate", "simulate_batch", "summarize", "__version__"]
