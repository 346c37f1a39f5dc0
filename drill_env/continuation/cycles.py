"""Periodic orbits: cycles without sticking (shooting) and stick-slip cycles (segments).

**Cycles without sticking** solve ``phi_T(x0) = x0`` with the phase condition
``(x0 - x_ref) . f(x_ref) = 0`` (``x_ref`` the previous point's ``x0``), started from a
Hopf point along its eigenvector. Floquet multipliers are the eigenvalues of the
monodromy matrix; one is the trivial multiplier 1, whose error is reported.

**Stick-slip cycles** are a two-segment boundary-value problem. The cycle starts at
break-away (bit speed 0, reaction torque = break-away torque), slips for ``T_slip``
until the bit speed is back to 0, sticks for ``T_stick`` until the reaction torque
reaches break-away again, and closes. Unknowns: the start state without the bit speed,
``T_slip``, ``T_stick`` and the parameter. The monodromy matrix is
``Phi_stick P Phi_slip``: the saltation matrix of the slip->stick switch is the
projection ``P`` that zeroes the bit speed (the stick field has the bit at rest and
matches ``P f_slip`` there); at break-away the two fields agree, so that saltation
matrix is the identity.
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
    fd_columns,
    newton,
)
from drill_env.continuation.system import ContinuationSystem
from drill_env.dynamics import kernels as K

__all__ = [
    "SmoothCycleBranch",
    "StickSlipBranch",
    "smooth_cycles_from_hopf",
    "stick_slip_cycles",
    "stick_slip_equations",
    "grazing_orbit",
    "stick_slip_guess_from_simulation",
    "min_bit_speed",
    "nontrivial_multipliers",
]

N_STEPS = 500
# a stick-slip branch with memory ends where the break-away turns tangential: the
# margin's slope at break-away (over a period, in units of the torque held) goes to 0
# there, and the corrector stalls just before it. On the calibrated rig with memory the
# slope is 0.12 at 700 N and falls below this 4 % of it within 0.01 % of the end's WOB
BREAKAWAY_SLOPE_END = 0.005


def min_bit_speed(samples: np.ndarray, bit: int) -> float:
    """Minimum bit speed along sampled states, refined by a parabola through the grid minimum."""
    y = samples[:, bit]
    k = int(np.argmin(y))
    if 0 < k < len(y) - 1:
        a, b, c = y[k - 1], y[k], y[k + 1]
        den = a - 2 * b + c
        if den > 0:
            return float(b - (a - c) ** 2 / (8 * den))
    return float(y[k])


@dataclass
class SmoothCycleBranch:
    """Cycles without sticking: ``u = (x0, T, parameter/scale)``; ``steps`` RK4 steps per period."""

    system: ContinuationSystem
    scale: float
    branch: Branch
    steps: int = N_STEPS

    def value(self, point: BranchPoint) -> float:
        """Parameter value (unscaled)."""
        return float(point.u[-1] * self.scale)

    def period(self, point: BranchPoint) -> float:
        """Period (s)."""
        return float(point.u[-2])

    def multipliers(self, point: BranchPoint) -> np.ndarray:
        """Floquet multipliers (eigenvalues of the monodromy matrix)."""
        n = self.system.dim
        _, phi = self.system.flow(point.u[:n], self.value(point), point.u[n], K.SLIP, self.steps)
        return np.linalg.eigvals(phi)

    def orbit(self, point: BranchPoint) -> np.ndarray:
        """Reduced states along the cycle (``steps + 1`` of them)."""
        d = self.system.dim
        return self.system.samples(point.u[:d], self.value(point), point.u[d], K.SLIP, self.steps)


def nontrivial_multipliers(mults: np.ndarray) -> tuple[np.ndarray, float]:
    """Multipliers without the one closest to 1, and that one's distance from 1."""
    k = int(np.argmin(np.abs(mults - 1.0)))
    return np.delete(mults, k), float(abs(mults[k] - 1.0))


def smooth_cycles_from_hopf(
    system: ContinuationSystem,
    x_hopf: np.ndarray,
    value_hopf: float,
    omega: float,
    bounds: tuple[float, float],
    settings: Settings | None = None,
    amplitude: float = 1e-3,
) -> SmoothCycleBranch:
    """Continue the cycles born at a Hopf point until they graze ``bit speed = 0``.

    Test functions: fold (parameter tangent), grazing (minimum bit speed along the
    orbit), and a stability change (largest non-trivial multiplier modulus minus 1).
    """
    # a generous turn limit: next to the Hopf point the tangent swings from the
    # amplitude direction towards the parameter within a few steps
    settings = settings or Settings(ds=0.01, ds_max=0.08, max_points=300, newton_tol=1e-9, max_turn=1.0)
    n = system.dim
    scale = max(abs(bounds[0]), abs(bounds[1]), 1.0)
    eig, vecs = np.linalg.eig(system.jac(x_hopf, value_hopf))
    k = int(np.argmin(np.abs(eig - 1j * omega)))
    q = vecs[:, k] / np.linalg.norm(vecs[:, k])
    ref = {"x": x_hopf.copy(), "f": -omega * q.imag}
    # one step count for the whole branch keeps the discrete flow map smooth in the unknowns
    steps = system.stable_steps(1.5 * 2 * np.pi / omega)

    def residual(u: np.ndarray) -> np.ndarray:
        x0, period, v = u[:n], u[n], u[n + 1] * scale
        x1 = system.flow_end(x0, v, period, K.SLIP, steps)
        return np.append(x1 - x0, (x0 - ref["x"]) @ ref["f"])

    def jacobian(u: np.ndarray) -> np.ndarray:
        x0, period, v = u[:n], u[n], u[n + 1] * scale
        x1, phi = system.flow(x0, v, period, K.SLIP, steps)
        h = 1e-6 * scale
        xp = system.flow_end(x0, v + h, period, K.SLIP, steps)
        xm = system.flow_end(x0, v - h, period, K.SLIP, steps)
        jac = np.zeros((n + 1, n + 2))
        jac[:n, :n] = phi - np.eye(n)
        jac[:n, n] = system.f(x1, v)
        jac[:n, n + 1] = (xp - xm) / (2 * h) * scale
        jac[n, :n] = ref["f"]
        return jac

    # first cycle: amplitude fixed along Re(q) by the corrector's hyperplane
    t_amp = np.zeros(n + 2)
    t_amp[:n] = q.real / np.linalg.norm(q.real)
    u_pred = np.concatenate([x_hopf + amplitude * t_amp[:n], [2 * np.pi / omega, value_hopf / scale]])
    u0, _ = newton(residual, jacobian, u_pred, t_amp, u_pred, settings)
    if u0 is None:
        raise RuntimeError("could not converge the first cycle next to the Hopf point")
    ref["x"], ref["f"] = u0[:n].copy(), system.f(u0[:n], u0[n + 1] * scale)
    direction = u0 - np.concatenate([x_hopf, [2 * np.pi / omega, value_hopf / scale]])

    def tests(u: np.ndarray, t: np.ndarray) -> np.ndarray:
        x0, period, v = u[:n], u[n], u[n + 1] * scale
        _, phi = system.flow(x0, v, period, K.SLIP, steps)
        rest, _ = nontrivial_multipliers(np.linalg.eigvals(phi))
        orbit = system.samples(x0, v, period, K.SLIP, steps)
        return np.array([t[-1], min_bit_speed(orbit, system.bit_speed), np.abs(rest).max() - 1.0])

    def stop_fn(u: np.ndarray) -> str | None:
        v = u[n + 1] * scale
        orbit = system.samples(u[:n], v, u[n], K.SLIP, steps)
        if min_bit_speed(orbit, system.bit_speed) < 0:
            return "minimum bit speed reached 0: grazing (the cycle would stick)"
        if not bounds[0] <= v <= bounds[1]:
            return f"{system.parameter} left [{bounds[0]:g}, {bounds[1]:g}]"
        return None

    def update_phase(point: BranchPoint) -> None:
        ref["x"] = point.u[:n].copy()
        ref["f"] = system.f(point.u[:n], point.u[n + 1] * scale)

    branch = continue_branch(
        residual, jacobian, u0, direction, settings, tests=tests, stop=stop_fn, progress=update_phase
    )
    return SmoothCycleBranch(system, scale, branch, steps)


@dataclass
class StickSlipBranch:
    """Stick-slip cycles: ``u = (start state without bit speed, T_slip, T_stick, parameter/scale)``.

    ``steps`` RK4 steps per segment.
    """

    system: ContinuationSystem
    scale: float
    branch: Branch
    steps: int = N_STEPS

    @property
    def free(self) -> np.ndarray:
        """Reduced-state indices other than the bit speed."""
        return np.array([i for i in range(self.system.dim) if i != self.system.bit_speed])

    def start_state(self, u: np.ndarray) -> np.ndarray:
        """Break-away state (bit speed 0) of unknowns ``u``."""
        x = np.zeros(self.system.dim)
        x[self.free] = u[: self.system.dim - 1]
        return x

    def value(self, point: BranchPoint) -> float:
        """Parameter value (unscaled)."""
        return float(point.u[-1] * self.scale)

    def durations(self, point: BranchPoint) -> tuple[float, float]:
        """``(T_slip, T_stick)`` in seconds."""
        m = self.system.dim - 1
        return float(point.u[m]), float(point.u[m + 1])

    def monodromy(self, point: BranchPoint) -> np.ndarray:
        """``Phi_stick P Phi_slip`` at the cycle."""
        v = self.value(point)
        t_sl, t_st = self.durations(point)
        x1, phi1 = self.system.flow(self.start_state(point.u), v, t_sl, K.SLIP, self.steps)
        x1[self.system.bit_speed] = 0.0
        _, phi2 = self.system.flow(x1, v, t_st, K.STICK, self.steps)
        proj = np.eye(self.system.dim)
        proj[self.system.bit_speed, self.system.bit_speed] = 0.0
        return phi2 @ proj @ phi1

    def multipliers(self, point: BranchPoint) -> np.ndarray:
        """Multipliers of the cycle (one is 0 from the projection, one is the trivial 1)."""
        return np.linalg.eigvals(self.monodromy(point))

    def mean_bit_speed(self, point: BranchPoint, n: int | None = None) -> float:
        """Mean bit speed over one period (rad/s); the bit is at rest while stuck."""
        n = self.steps if n is None else n
        v = self.value(point)
        t_sl, t_st = self.durations(point)
        slip = self.system.samples(self.start_state(point.u), v, t_sl, K.SLIP, n)
        return float(np.trapezoid(slip[:, self.system.bit_speed], dx=t_sl / n) / (t_sl + t_st))

    def slip_margin(self, point: BranchPoint, n: int | None = None) -> float:
        """Least bit speed inside the slip segment (away from its two ends, where it is 0)."""
        n = self.steps if n is None else n
        v = self.value(point)
        t_sl, _ = self.durations(point)
        y = self.system.samples(self.start_state(point.u), v, t_sl, K.SLIP, n)[:, self.system.bit_speed]
        k = max(2, n // 50)
        return float(y[k:-k].min())

    def breakaway_slope(self, point: BranchPoint) -> float:
        """How steeply the stick ends: ``d/dt (tau_r - tau_s)`` at break-away, times the period, over ``tau_s``.

        Positive on an admissible cycle. With friction with memory the torque a stuck bit
        holds grows with the contact's age, so along a branch the reaction torque can come
        to reach it only tangentially (the slope goes to 0); past that the stick never ends.
        """
        v = self.value(point)
        t_sl, t_st = self.durations(point)
        x1 = self.system.flow_end(self.start_state(point.u), v, t_sl, K.SLIP, self.steps)
        x1[self.system.bit_speed] = 0.0
        x2 = self.system.flow_end(x1, v, t_st, K.STICK, self.steps)
        grad = self.system.reaction_torque_gradient(v) / self.system.breakaway_torque(v)
        ratio, d_ratio = self.system.breakaway_ratio(x2, v)
        return float((grad - d_ratio) @ self.system.f(x2, v, K.STICK) * (t_sl + t_st) / ratio)

    def orbit(self, point: BranchPoint, n: int | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Times and reduced states along one cycle (slip segment then stick segment)."""
        n = self.steps if n is None else n
        v = self.value(point)
        t_sl, t_st = self.durations(point)
        slip = self.system.samples(self.start_state(point.u), v, t_sl, K.SLIP, n)
        x1 = slip[-1].copy()
        x1[self.system.bit_speed] = 0.0
        n_st = max(2, int(round(n * t_st / max(t_sl, 1e-12))))
        stick = self.system.samples(x1, v, max(t_st, 0.0), K.STICK, n_st) if t_st > 0 else x1[None, :]
        times = np.concatenate([np.linspace(0, t_sl, n + 1), t_sl + np.linspace(0, max(t_st, 0.0), len(stick))[1:]])
        return times, np.vstack([slip, stick[1:]])


def stick_slip_guess_from_simulation(system: ContinuationSystem, value: float, t_end: float = 400.0) -> np.ndarray:
    """Unknowns of the settled stick-slip cycle at ``value`` from a simulation from rest."""
    from drill_env.dynamics.model import simulate

    q = system.at(value)
    traj = simulate(q, round(t_end / q.time_step) * q.time_step)
    breaks = [e for e in traj.events if e.kind == "stick->slip"]
    if len(breaks) < 3:
        raise RuntimeError(f"no settled stick-slip at {system.parameter} = {value} to start from")
    last, prev = breaks[-1], breaks[-2]
    stick_entry = next(e for e in traj.events if e.kind == "slip->stick" and prev.t < e.t < last.t)
    x = system.reduce(prev.state)
    free = [i for i in range(system.dim) if i != system.bit_speed]
    return np.concatenate([x[free], [stick_entry.t - prev.t, last.t - stick_entry.t]])


def stick_slip_equations(
    system: ContinuationSystem, steps: int, w: np.ndarray, value: float, with_jac: bool
) -> tuple[np.ndarray, np.ndarray | None]:
    """Residual of the two-segment stick-slip problem and its Jacobian in ``w``.

    ``w = (start state without the bit speed, T_slip, T_stick)``; ``steps`` RK4 steps
    per segment. The rows: the closing condition on the free coordinates, the bit speed
    at the end of slip, and the reaction torque at the end of stick minus the break-away
    torque there, over a fresh contact's break-away torque (every row O(1); with memory
    the torque at break-away grows with the contact's age). The Jacobian is exact for the discrete flows
    (their sensitivities and the saltation projection).
    """
    n = system.dim
    m = n - 1
    bit = system.bit_speed
    free = np.array([i for i in range(n) if i != bit])
    proj = np.eye(n)
    proj[bit, bit] = 0.0
    xs = np.zeros(n)
    xs[free] = w[:m]
    t_sl, t_st = w[m], w[m + 1]
    if with_jac:
        x1, phi1 = system.flow(xs, value, t_sl, K.SLIP, steps)
    else:
        x1 = system.flow_end(xs, value, t_sl, K.SLIP, steps)
    x1p = x1.copy()
    x1p[bit] = 0.0
    if with_jac:
        x2, phi2 = system.flow(x1p, value, t_st, K.STICK, steps)
    else:
        x2 = system.flow_end(x1p, value, t_st, K.STICK, steps)
    t0 = system.breakaway_torque(value)
    grad = system.reaction_torque_gradient(value) / t0
    if system.contact_age is None:
        r = np.concatenate([(x2 - xs)[free], [x1[bit], grad @ x2 - 1.0]])
    else:
        # with memory the stick ends where the reaction torque reaches what the aged
        # contact holds, not a fresh contact's torque: the age at the end of the stick
        # enters the break-away row (and its gradient the row's Jacobian)
        ratio, d_ratio = system.breakaway_ratio(x2, value)
        r = np.concatenate([(x2 - xs)[free], [x1[bit], grad @ x2 - ratio]])
        grad = grad - d_ratio
    if not with_jac:
        return r, None
    jac = np.zeros((m + 2, m + 2))
    # a trial point far off the branch can make a flow overflow: the Jacobian then holds
    # inf/NaN, which the corrector rejects like the residual's; NumPy need not warn about it
    with np.errstate(invalid="ignore", over="ignore"):
        d_xs = phi2 @ proj @ phi1
        f1 = system.f(x1, value, K.SLIP)
        f2 = system.f(x2, value, K.STICK)
        jac[:m, :m] = d_xs[np.ix_(free, free)] - np.eye(m)
        jac[:m, m] = (phi2 @ proj @ f1)[free]
        jac[:m, m + 1] = f2[free]
        jac[m, :m] = phi1[bit, free]
        jac[m, m] = f1[bit]
        jac[m + 1, :m] = (grad @ d_xs)[free]
        jac[m + 1, m] = grad @ (phi2 @ proj @ f1)
        jac[m + 1, m + 1] = grad @ f2
    return r, jac


def grazing_orbit(
    system: ContinuationSystem, steps: int, w: np.ndarray, value: float, scale: float
) -> tuple[np.ndarray, float]:
    """The grazing-sliding orbit near ``(w, value)``: a stick-slip cycle with no stick.

    Unknowns ``(start state without bit speed, T_slip, parameter)``: the two-segment
    problem with ``T_stick = 0`` is square. Returns ``(w, value)``.
    """
    m = system.dim - 1

    def residual(u: np.ndarray) -> np.ndarray:
        return stick_slip_equations(system, steps, np.append(u[:-1], 0.0), u[-1] * scale, False)[0]

    def jacobian(u: np.ndarray) -> np.ndarray:
        _, jac_w = stick_slip_equations(system, steps, np.append(u[:-1], 0.0), u[-1] * scale, True)
        return np.hstack([jac_w[:, : m + 1], fd_columns(residual, u)])

    u = np.append(w[: m + 1], value / scale)
    tight = Settings(newton_tol=1e-12, newton_max_iter=30)
    for _ in range(tight.newton_max_iter):
        du = np.linalg.solve(jacobian(u), -residual(u))
        u = u + du
        if np.linalg.norm(du) <= tight.newton_tol * (1 + np.linalg.norm(u)):
            break
    else:
        raise RuntimeError(f"the grazing orbit did not converge near {system.parameter} = {value:.6g}")
    return u[:-1], float(u[-1] * scale)


def stick_slip_cycles(
    system: ContinuationSystem,
    guess: np.ndarray,
    value: float,
    direction: float,
    bounds: tuple[float, float],
    settings: Settings | None = None,
    start_direction_stick: bool = False,
) -> StickSlipBranch:
    """Continue stick-slip cycles from ``guess`` (see :func:`stick_slip_guess_from_simulation`).

    ``direction`` (+1/-1) is the initial sense of the parameter, or, with
    ``start_direction_stick``, of the stick duration (to leave a grazing orbit). Test functions: fold
    (parameter tangent), the stick duration (zero at grazing-sliding), and a stability
    change. Stops at grazing-sliding (stick segment gone), when the slip segment
    vanishes, or at the bounds.
    """
    settings = settings or Settings(ds=0.01, ds_max=0.06, max_points=400, newton_tol=1e-9)
    m = system.dim - 1
    scale = max(abs(bounds[0]), abs(bounds[1]), 1.0)
    # one step count per segment for the whole branch (smooth discrete maps); sized for
    # the longest segment the branch is likely to meet
    steps = system.stable_steps(1.5 * (guess[-1] + guess[-2]))

    def segments(u: np.ndarray, with_jac: bool) -> tuple:
        r, jac_w = stick_slip_equations(system, steps, u[:-1], u[-1] * scale, with_jac)
        if not with_jac:
            return r, None
        return r, np.hstack([jac_w, fd_columns(lambda v: segments(v, False)[0], u)])

    def residual(u: np.ndarray) -> np.ndarray:
        return segments(u, False)[0]

    def jacobian(u: np.ndarray) -> np.ndarray:
        return segments(u, True)[1]

    u0 = np.append(guess, value / scale)
    u0 = correct_at_fixed_parameter(residual, jacobian, u0, settings)
    if u0 is None:
        raise RuntimeError(f"stick-slip cycle did not converge at {system.parameter} = {value}")
    out = StickSlipBranch(system, scale, Branch([], [], ""), steps)
    m_ref = out.mean_bit_speed(BranchPoint(u0, np.zeros_like(u0)))
    t0 = np.zeros_like(u0)
    t0[m + 1 if start_direction_stick else -1] = direction

    def tests(u: np.ndarray, t: np.ndarray) -> np.ndarray:
        point = BranchPoint(u, t)
        rest, _ = nontrivial_multipliers(out.multipliers(point))
        rest = rest[np.argsort(np.abs(rest))][1:]  # drop the projection's zero multiplier
        return np.array([t[-1], u[m + 1], np.abs(rest).max() - 1.0, out.mean_bit_speed(point)])

    def stop_fn(u: np.ndarray) -> str | None:
        v = u[-1] * scale
        point = BranchPoint(u, np.zeros_like(u))
        if u[m + 1] <= 0:
            return "stick duration reached 0: grazing-sliding (GR-SL)"
        if u[m] <= 0:
            return "slip duration reached 0"
        if out.mean_bit_speed(point) <= 1e-3 * m_ref:
            # the cycle collapses onto the resting string; steps would crawl from here
            return "cycle shrank onto the resting string: boundary equilibrium (BEB)"
        if out.slip_margin(point) < 0:
            return "slip segment reaches bit speed 0 before its end (cycle no longer admissible)"
        if system.contact_age is not None and out.breakaway_slope(point) < BREAKAWAY_SLOPE_END:
            return (
                "the break-away turned tangential: the reaction torque only just reaches what the aged "
                "contact holds (past it the stick never ends: the bit stalls)"
            )
        if not bounds[0] <= v <= bounds[1]:
            return f"{system.parameter} left [{bounds[0]:g}, {bounds[1]:g}]"
        return None

    out.branch = continue_branch(residual, jacobian, u0, t0, settings, tests=tests, stop=stop_fn)
    return out
