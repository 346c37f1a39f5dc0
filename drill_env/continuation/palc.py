"""Pseudo-arclength continuation with adaptive steps and located test-function zeros.

A branch is a curve ``R(u) = 0`` with ``R: R^{n+1} -> R^n``; ``u`` holds the unknowns and,
last, the scaled continuation parameter. Each step predicts along the tangent, corrects
with Newton on ``[R(u); t.(u - u_pred)] = 0``, then

* grows the step after an easy correction (few Newton iterations),
* halves it after a failed correction,
* rejects a step whose tangent turns by more than ``max_turn`` (and halves it).

Test functions evaluated at every accepted point mark special points; a sign change is
located by re-correcting from the previous point with a secant search on the step.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np

__all__ = [
    "Settings",
    "BranchPoint",
    "Branch",
    "continue_branch",
    "correct_at_fixed_parameter",
    "fd_columns",
    "newton",
    "tangent",
]

Residual = Callable[[np.ndarray], np.ndarray]
Jacobian = Callable[[np.ndarray], np.ndarray]


STALL_POINTS = 50
"""Default of :attr:`Settings.stall_points` (``bench --suite map`` raises it to time the branches without the rule)."""


@dataclass(frozen=True)
class Settings:
    """Step control of the continuation (lengths in the scaled unknowns)."""

    ds: float = 0.02
    ds_min: float = 1e-7
    ds_max: float = 0.2
    max_points: int = 400
    newton_tol: float = 1e-9
    newton_max_iter: int = 12
    easy_iter: int = 3
    grow: float = 1.6
    max_turn: float = 0.35
    # a branch whose step stays below stall_fraction * ds for stall_points accepted points in
    # a row has stalled (see STALLED); the default is read when a Settings is made
    stall_points: int = field(default_factory=lambda: STALL_POINTS)
    stall_fraction: float = 1e-2


STALLED = "stalled"
"""How the stop reason of a branch whose step collapsed begins (the rest gives the settings' figures).

Near a point where the defining system turns singular (condition numbers of 1e7 and more:
where a branch or curve ends, e.g. a stick-slip cycle about to meet the boundary
equilibrium, a grazing orbit about to touch zero speed a second time), Newton converges
only linearly, so every step needs more than ``easy_iter`` iterations, the step is halved
and never grows back, and the branch creeps on for hundreds of points within a few
newtons. The points so far are kept; the branch ends there.
"""


@dataclass
class BranchPoint:
    """An accepted point: unknowns ``u`` (parameter last, scaled) and unit tangent."""

    u: np.ndarray
    t: np.ndarray
    tests: np.ndarray = field(default_factory=lambda: np.zeros(0))


@dataclass
class Branch:
    """Accepted points, located special points and why the branch stopped."""

    points: list[BranchPoint]
    special: list[tuple[int, BranchPoint]]  # (test index, located point)
    stop_reason: str


def fd_columns(residual: Residual, u: np.ndarray, columns: tuple[int, ...] = (-1,), h: float = 1e-6) -> np.ndarray:
    """Central differences of ``residual`` in the unknowns ``columns`` (absolute step ``h``).

    For the parameter columns of Jacobians whose state columns are exact (flow
    sensitivities); the unknowns are scaled to O(1), so one absolute step suits them.
    """
    cols = []
    for i in columns:
        up, um = u.copy(), u.copy()
        up[i] += h
        um[i] -= h
        cols.append((residual(up) - residual(um)) / (2 * h))
    return np.array(cols).T


def newton(
    residual: Residual, jacobian: Jacobian, u: np.ndarray, t: np.ndarray, u_pred: np.ndarray, settings: Settings
) -> tuple[np.ndarray | None, int]:
    """Correct ``u`` onto the branch in the hyperplane through ``u_pred`` normal to ``t``."""
    for it in range(1, settings.newton_max_iter + 1):
        r = np.append(residual(u), t @ (u - u_pred))
        if not np.all(np.isfinite(r)):
            return None, it
        a = np.vstack([jacobian(u), t])
        try:
            du = np.linalg.solve(a, -r)
        except np.linalg.LinAlgError:
            return None, it
        u = u + du
        if np.linalg.norm(du) <= settings.newton_tol * (1.0 + np.linalg.norm(u)):
            if np.linalg.norm(residual(u)) < 1e-6 * (1.0 + np.linalg.norm(r)):
                return u, it
    return None, settings.newton_max_iter


def correct_at_fixed_parameter(
    residual: Residual, jacobian: Jacobian, u: np.ndarray, settings: Settings
) -> np.ndarray | None:
    """Newton on ``R(u) = 0`` with the parameter (last unknown) held at ``u[-1]``."""
    fixed = np.zeros_like(u)
    fixed[-1] = 1.0
    return newton(residual, jacobian, u, fixed, u, settings)[0]


def tangent(jac: np.ndarray, previous: np.ndarray) -> np.ndarray:
    """Unit null vector of ``jac`` (n x n+1), oriented along ``previous``."""
    a = np.vstack([jac, previous])
    b = np.zeros(a.shape[0])
    b[-1] = 1.0
    t = np.linalg.solve(a, b)
    t /= np.linalg.norm(t)
    return t if t @ previous >= 0 else -t


def continue_branch(
    residual: Residual,
    jacobian: Jacobian,
    u0: np.ndarray,
    t0: np.ndarray,
    settings: Settings,
    *,
    tests: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None,
    stop: Callable[[np.ndarray], str | None] | None = None,
    progress: Callable[[BranchPoint], None] | None = None,
) -> Branch:
    """Follow the branch from ``u0`` (already on it) in the direction ``t0``.

    ``tests(u, t)`` returns test-function values; every sign change between accepted
    points is located and reported. ``stop(u)`` returns a reason to end the branch (the
    point is kept) or ``None``.
    """
    t0 = tangent(jacobian(u0), t0 / np.linalg.norm(t0))
    first = BranchPoint(u0, t0, tests(u0, t0) if tests else np.zeros(0))
    points = [first]
    special: list[tuple[int, BranchPoint]] = []
    ds = settings.ds
    reason = f"reached max_points = {settings.max_points}"
    small = 0  # accepted points in a row with a collapsed step
    while len(points) < settings.max_points:
        prev = points[-1]
        u_pred = prev.u + ds * prev.t
        u_new, iters = newton(residual, jacobian, u_pred, prev.t, u_pred, settings)
        t_new = None
        if u_new is not None:
            try:
                t_new = tangent(jacobian(u_new), prev.t)
            except np.linalg.LinAlgError:
                u_new = None
        if u_new is None or t_new is None or np.arccos(np.clip(t_new @ prev.t, -1, 1)) > settings.max_turn:
            ds *= 0.5
            if ds < settings.ds_min:
                why = "corrector failed" if u_new is None else "tangent turned too fast"
                reason = f"step size below ds_min ({why}) at u[-1] = {prev.u[-1]:.6g}"
                break
            continue
        point = BranchPoint(u_new, t_new, tests(u_new, t_new) if tests else np.zeros(0))
        if tests is not None:
            for k in np.nonzero(np.sign(point.tests) * np.sign(prev.tests) < 0)[0]:
                located = _locate(residual, jacobian, prev, ds, int(k), tests, settings)
                if located is not None:
                    special.append((int(k), located))
        points.append(point)
        if progress is not None:
            progress(point)
        if stop is not None:
            why = stop(u_new)
            if why:
                reason = why
                break
        small = small + 1 if ds < settings.stall_fraction * settings.ds else 0
        if small >= settings.stall_points:
            reason = (
                f"{STALLED}: the step stayed under {settings.stall_fraction:.0%} of its initial size "
                f"for {settings.stall_points} points (a degenerate end of the branch)"
            )
            break
        if iters <= settings.easy_iter:
            ds = min(ds * settings.grow, settings.ds_max)
    return Branch(points, special, reason)


def _locate(
    residual: Residual,
    jacobian: Jacobian,
    prev: BranchPoint,
    ds: float,
    k: int,
    tests: Callable[[np.ndarray, np.ndarray], np.ndarray],
    settings: Settings,
) -> BranchPoint | None:
    """Secant search on the step length for the zero of test ``k`` between two points."""
    a, fa = 0.0, prev.tests[k]
    b = ds
    pb = _point_at(residual, jacobian, prev, b, tests, settings)
    if pb is None:
        return None
    fb = pb.tests[k]
    best = pb
    for _ in range(40):
        if fb == fa:
            break
        s = b - fb * (b - a) / (fb - fa)
        if not (min(a, b) < s < max(a, b)):
            s = 0.5 * (a + b)
        ps = _point_at(residual, jacobian, prev, s, tests, settings)
        if ps is None:
            return best
        fs = ps.tests[k]
        best = ps
        if abs(s - b) < 1e-12 * max(abs(ds), 1e-300) or fs == 0.0:
            break
        # keep a bracket (Illinois-style fallback when the secant stalls)
        if np.sign(fs) == np.sign(fb):
            fa = fa * 0.5
        else:
            a, fa = b, fb
        b, fb = s, fs
    return best


def _point_at(
    residual: Residual,
    jacobian: Jacobian,
    prev: BranchPoint,
    s: float,
    tests: Callable[[np.ndarray, np.ndarray], np.ndarray],
    settings: Settings,
) -> BranchPoint | None:
    u_pred = prev.u + s * prev.t
    tight = Settings(**{**settings.__dict__, "newton_tol": min(settings.newton_tol, 1e-11), "newton_max_iter": 20})
    u, _ = newton(residual, jacobian, u_pred, prev.t, u_pred, tight)
    if u is None:
        return None
    t = tangent(jacobian(u), prev.t)
    return BranchPoint(u, t, tests(u, t))
