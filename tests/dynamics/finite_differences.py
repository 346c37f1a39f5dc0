"""Central finite differences of the kernels' vector field: the reference the Jacobian tests check against."""

import numpy as np

from drill_env.dynamics import kernels as K


def field_jacobian(z: np.ndarray, mode: int, p: np.ndarray, ctrl: np.ndarray, rel_step: float = 1e-6) -> np.ndarray:
    """d f / d z of ``K.vector_field`` at ``z`` in ``mode``, by central differences of relative step ``rel_step``."""
    dim = len(z)
    num = np.zeros((dim, dim))
    f0, f1 = np.zeros(dim), np.zeros(dim)
    for j in range(dim):
        h = rel_step * max(1.0, abs(z[j]))
        zp, zm = z.copy(), z.copy()
        zp[j] += h
        zm[j] -= h
        K.vector_field(zp, mode, p, ctrl, f1)
        K.vector_field(zm, mode, p, ctrl, f0)
        num[:, j] = (f1 - f0) / (2 * h)
    return num
