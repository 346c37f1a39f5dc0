"""Equilibria of the drill-string, for continuation.

The constant-rotation (slip) branch with its Hopf and fold points and the first Lyapunov
coefficient, the permanent-sticking branch, and the boundary equilibrium between them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from drill_env.continuation.palc import (
    Branch,
    BranchPoint,
    Settings,
    continue_branch,
    correct_at_fixed_parameter,
    tangent,
)
from drill_env.continuation.system import ContinuationSystem
from drill_env.dynamics import kernels as K
from drill_env.dynamics.equilibria import constant_rotation_speed
from drill_env.dynamics.model import equilibrium_state

__all__ = [
    "SlipEquilibriumBranch",
    "slip_equilibria",
    "stick_equilibrium",
    "stick_equilibria",
    "first_lyapunov_coefficient",
    "boundary_equilibrium_value",
]

TEST_HOPF, TEST_FOLD, TEST_BEB = 0, 1, 2


@dataclass
class SlipEquilibriumBranch:
    """Continued slip equilibria with eigenvalues, and located H, F1, BEB points."""

    system: ContinuationSystem
    scale: float
    branch: Branch

    def value(self, point: BranchPoint) -> float:
        """Parameter value of a point (unscaled)."""
        return float(point.u[-1] * self.scale)

    def state(self, point: BranchPoint) -> np.ndarray:
        """Reduced state of a point."""
        return point.u[:-1]

    def eigenvalues(self, point: BranchPoint) -> np.ndarray:
        """Eigenvalues of the slip-mode Jacobian at a point."""
        return np.linalg.eigvals(self.system.jac(self.state(point), self.value(point)))


def _hopf_test(eig: np.ndarray) -> float:
    """Largest real part among complex pairs (zero at a Hopf point)."""
    complex_pairs = eig[np.abs(eig.imag) > 1e-8]
    return float(complex_pairs.real.max()) if len(complex_pairs) else -1.0


def slip_equilibria(
    system: ContinuationSystem, start: float, stop: float, settings: Settings | None = None
) -> SlipEquilibriumBranch:
    """Continue constant-rotation equilibria from parameter ``start`` towards ``stop``.

    Stops when the parameter leaves ``[min(start, stop), max(start, stop)]`` or the bit
    speed reaches 0 (the boundary-equilibrium point, located). Hopf points (a complex
    pair crossing the imaginary axis) and folds (the parameter's tangent component
    changing sign) are located on the way.
    """
    settings = settings or Settings(ds=0.02, ds_max=0.05, max_points=2000)
    scale = max(abs(start), abs(stop), 1.0)
    q0 = system.at(start)
    x0 = system.reduce(equilibrium_state(q0, constant_rotation_speed(q0), q0.wob))

    def residual(u: np.ndarray) -> np.ndarray:
        return system.f(u[:-1], u[-1] * scale)

    def jacobian(u: np.ndarray) -> np.ndarray:
        x, v = u[:-1], u[-1] * scale
        return np.hstack([system.jac(x, v), system.f_param(x, v)[:, None] * scale])

    u0 = np.append(x0, start / scale)
    u0 = correct_at_fixed_parameter(residual, jacobian, u0, settings)
    if u0 is None:
        raise RuntimeError(f"no slip equilibrium found at {system.parameter} = {start}")
    direction = np.zeros_like(u0)
    direction[-1] = 1.0 if stop >= start else -1.0
    t0 = tangent(jacobian(u0), direction)
    lo, hi = sorted((start, stop))

    def tests(u: np.ndarray, t: np.ndarray) -> np.ndarray:
        eig = np.linalg.eigvals(system.jac(u[:-1], u[-1] * scale))
        return np.array([_hopf_test(eig), t[-1], u[system.bit_speed]])

    def stop_fn(u: np.ndarray) -> str | None:
        v = u[-1] * scale
        if u[system.bit_speed] <= 0.0:
            return "bit speed reached 0: boundary equilibrium (BEB)"
        if not lo - 1e-9 * scale <= v <= hi + 1e-9 * scale:
            return f"{system.parameter} left [{lo:g}, {hi:g}]"
        return None

    branch = continue_branch(residual, jacobian, u0, t0, settings, tests=tests, stop=stop_fn)
    # the Hopf test jumps where a complex pair becomes two real eigenvalues (an unstable pair
    # turning into a real pair, say): its sign changes there without a crossing of the axis
    branch.special = [
        (k, pt)
        for k, pt in branch.special
        if k != TEST_HOPF or _has_imaginary_pair(np.linalg.eigvals(system.jac(pt.u[:-1], pt.u[-1] * scale)))
    ]
    return SlipEquilibriumBranch(system, scale, branch)


def _has_imaginary_pair(eig: np.ndarray) -> bool:
    """A complex pair on the imaginary axis (to the located point's accuracy): a Hopf point."""
    pairs = eig[eig.imag > 1e-8]
    return bool(np.any(np.abs(pairs.real) <= 1e-3 * np.abs(pairs.imag)))


def stick_equilibrium(system: ContinuationSystem, value: float) -> tuple[np.ndarray, np.ndarray]:
    """The string at rest with the bit stuck: state, and eigenvalues of the stick mode.

    The stick-mode field is affine in the state, so the equilibrium is one linear
    solve with the bit speed held at 0. With memory the contact age is no part of it
    (it grows for as long as the bit stays stuck): the state holds a fresh contact's 0.
    """
    d = system.dim
    free = np.array([i for i in range(d) if i not in (system.bit_speed, system.contact_age)])
    x = np.zeros(d)
    a = system.jac(x, value, K.STICK)[np.ix_(free, free)]
    b = system.f(x, value, K.STICK)[free]
    x[free] = np.linalg.solve(a, -b)
    return x, np.linalg.eigvals(a)


def boundary_equilibrium_value(system: ContinuationSystem, lo: float, hi: float) -> float | None:
    """Parameter where the resting reaction torque equals the break-away torque (BEB)."""

    def margin(v: float) -> float:
        x, _ = stick_equilibrium(system, v)
        return system.breakaway_torque(v) - _reaction_torque(system, x, v)

    grid = np.linspace(lo, hi, 65)
    values = [margin(v) for v in grid]
    for (a, fa), (b, fb) in zip(zip(grid, values), zip(grid[1:], values[1:])):
        if fa == 0.0:
            return float(a)
        if fa * fb < 0:
            for _ in range(100):
                m = 0.5 * (a + b)
                fm = margin(m)
                if fa * fm <= 0:
                    b, fb = m, fm
                else:
                    a, fa = m, fm
                if b - a < 1e-12 * max(abs(m), 1.0):
                    break
            return 0.5 * (a + b)
    return None


def _reaction_torque(system: ContinuationSystem, x: np.ndarray, value: float) -> float:
    p, _ = system.packed(value)
    return float(K.reaction_torque(system.full(x), p))


def stick_equilibria(system: ContinuationSystem, values: np.ndarray) -> list[dict]:
    """Sticking equilibria at ``values`` where they exist (reaction below break-away)."""
    out = []
    for v in values:
        x, eig = stick_equilibrium(system, float(v))
        if _reaction_torque(system, x, float(v)) < system.breakaway_torque(float(v)):
            out.append({"value": float(v), "state": x, "eigenvalues": eig, "stable": bool(eig.real.max() < 0)})
    return out


def _bilinear(system: ContinuationSystem, x: np.ndarray, value: float, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Second derivative ``B(a, b)`` of the slip field (complex arguments allowed)."""
    if np.iscomplexobj(a) or np.iscomplexobj(b):
        a_r, a_i, b_r, b_i = a.real, a.imag, b.real, b.imag
        rr = _bilinear(system, x, value, a_r, b_r)
        ii = _bilinear(system, x, value, a_i, b_i)
        ri = _bilinear(system, x, value, a_r, b_i)
        ir = _bilinear(system, x, value, a_i, b_r)
        return (rr - ii) + 1j * (ri + ir)
    h = 1e-4 / max(np.linalg.norm(b), 1e-300)
    return (system.jac(x + h * b, value) @ a - system.jac(x - h * b, value) @ a) / (2 * h)


def _trilinear_qqqbar(system: ContinuationSystem, x: np.ndarray, value: float, q: np.ndarray) -> np.ndarray:
    """``C(q, q, conj(q))`` by polarisation into real third directional derivatives."""
    a, b = q.real, q.imag

    def cube(v: np.ndarray) -> np.ndarray:
        nv = np.linalg.norm(v)
        if nv == 0:
            return np.zeros_like(v)
        h = 2e-3 / nv
        jp, jm = system.jac(x + h * v, value), system.jac(x - h * v, value)
        j0 = system.jac(x, value)
        return (jp @ v - 2 * j0 @ v + jm @ v) / h**2

    c_aaa, c_bbb = cube(a), cube(b)
    c_p, c_m = cube(a + b), cube(a - b)
    c_aab = (c_p - c_m - 2 * c_bbb) / 6.0
    c_abb = (c_p + c_m - 2 * c_aaa) / 6.0
    return (c_aaa + c_abb) + 1j * (c_aab + c_bbb)


def first_lyapunov_coefficient(system: ContinuationSystem, x: np.ndarray, value: float) -> tuple[float, float]:
    """First Lyapunov coefficient ``l1`` and frequency ``omega`` at a Hopf point.

    Kuznetsov's formula (Elements of Applied Bifurcation Theory, eq. 3.20) with the
    multilinear forms of the simulator's own vector field. ``l1 > 0``: subcritical.
    """
    a = system.jac(x, value)
    eig, vecs = np.linalg.eig(a)
    k = int(np.argmin(np.abs(eig.real) + (np.abs(eig.imag) < 1e-8) * 1e9 + (eig.imag < 0) * 1e9))
    omega = float(eig[k].imag)
    q = vecs[:, k]
    q = q / np.linalg.norm(q)
    eig_t, vecs_t = np.linalg.eig(a.T)
    j = int(np.argmin(np.abs(eig_t - (-1j * omega))))
    p = vecs_t[:, j]
    p = p / np.conj(np.conj(p) @ q)  # <p, q> = conj(p) . q = 1
    b_qq = _bilinear(system, x, value, q, q)
    b_qqbar = _bilinear(system, x, value, q, np.conj(q))
    c = _trilinear_qqqbar(system, x, value, q)
    n = len(x)
    term2 = _bilinear(system, x, value, q, np.linalg.solve(a, b_qqbar))
    term3 = _bilinear(system, x, value, np.conj(q), np.linalg.solve(2j * omega * np.eye(n) - a, b_qq))
    l1 = np.real(np.conj(p) @ (c - 2 * term2 + term3)) / (2 * omega)
    return float(l1), omega
