"""Numerical continuation of the non-smooth drill-string model.

Equilibria (constant rotation and permanent sticking), Hopf and fold points with the
first Lyapunov coefficient, cycles without sticking by shooting, stick-slip cycles as a
two-segment boundary-value problem with saltation-matrix multipliers, grazing-sliding,
the multistable window, and the attractor library that seeds the curriculum. Built on
the simulator's own vector field, Jacobian and flows.
"""

from drill_env.continuation.diagram import Diagram, compute_diagram, load_diagram
from drill_env.continuation.system import ContinuationSystem

__all__ = ["ContinuationSystem", "Diagram", "compute_diagram", "load_diagram"]
