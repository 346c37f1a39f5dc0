"""drill_env: drill-string stick-slip simulator and reinforcement-learning workbench.

Quick start::

    from drill_env import preset, simulate, summarize
    traj = simulate(preset("field"), 300.0, wob=3.0e4)
    print(summarize(traj)["period_s"])
"""

from drill_env.dynamics import Trajectory, simulate, simulate_batch
from drill_env.dynamics.analysis import summarize
from drill_env.envs import register_envs
from drill_env.params import ModelParams, load_yaml, preset

register_envs()

__version__ = "0.1.0"
__all__ = ["ModelParams", "Trajectory", "load_yaml", "preset", "simulate", "simulate_batch", "summarize", "__version__"]
