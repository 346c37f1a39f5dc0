"""Physics layer: numba kernels of the torsional drill-string and their Python face.

Knows nothing of Gymnasium, Stable-Baselines3 or continuation.
"""

from drill_env.dynamics.model import (
    StateIndex,
    SwitchEvent,
    Trajectory,
    controls,
    equilibrium_state,
    initial_state,
    pack,
    simulate,
    simulate_batch,
)

__all__ = [
    "StateIndex",
    "SwitchEvent",
    "Trajectory",
    "controls",
    "equilibrium_state",
    "initial_state",
    "pack",
    "simulate",
    "simulate_batch",
]
