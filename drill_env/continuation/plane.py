"""Two-parameter continuation of the codimension-one points H, F1, BEB, GR-SL and F2.

Each curve is the solution set of a *defining system* in the state-like unknowns and
both parameters, followed by the same pseudo-arclength continuation as the branches:

* **BEB**: the resting string with the bit stuck, whose reaction torque equals the
  break-away torque: ``f_stick(x)[free] = 0`` and ``T_r(x) = mu_sb R_b W``.
* **F1**: a slip equilibrium with a zero eigenvalue, by a minimally augmented system:
  ``f(x) = 0`` and ``g(x) = 0``, ``g`` the last entry of the bordered solve
  ``[[J, b], [c^T, 0]] [v; g] = [0; 1]`` (Govaerts). The quadratic normal-form
  coefficient ``p . B(q, q)`` is tested along it (zero at a cusp) and ``p . q`` (zero at
  a Bogdanov-Takens point, where H ends).
* **H**: a slip equilibrium with eigenvalues ``+-i omega``: ``f(x) = 0``,
  ``J q = i omega q`` in real form, and ``c . q = 1`` fixing the eigenvector. The first
  Lyapunov coefficient is computed along it; its sign changes are located as
  generalised-Hopf points ``GH``.
* **GR-SL**: the grazing orbit: a stick-slip cycle whose stick duration is zero, i.e. a
  slip orbit that starts and ends at bit speed 0 with the reaction torque at break-away
  (the bit acceleration vanishes there: the orbit touches the switching surface).
* **F2**: a fold of stick-slip cycles: the two-segment cycle problem with a singular
  Jacobian, again minimally augmented.

Every curve starts on the one-parameter diagram at one value of the second parameter,
from the point located there, and is continued both ways until it leaves the box or a
codimension-two point ends it, or it stalls (the reason is kept: near a point where the
defining system turns singular, Newton converges only linearly and the step collapses,
see :data:`drill_env.continuation.palc.STALLED`). Curves over stick-slip cycles use a
fixed number of RK4 steps per segment (the discrete flow maps must stay smooth in the
unknowns); when the cycle grows beyond what those steps resolve, the curve is re-meshed
with more steps and continued.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, fields
from functools import lru_cache
from typing import Any, Callable

import numpy as np

from drill_env.continuation.cycles import stick_slip_equations
from drill_env.continuation.equilibria import _bilinear, first_lyapunov_coefficient
from drill_env.continuation.palc import Branch, BranchPoint, Settings, continue_branch, fd_columns, newton
from drill_env.continuation.system import ContinuationSystem, _with_value
from drill_env.dynamics import kernels as K
from drill_env.errors import ParameterError
from drill_env.params import ModelParams

__all__ = ["PlaneSystem", "Curve", "CURVE_LABELS", "continue_curve", "PLANE_ALIASES"]

CURVE_LABELS = ("H", "F1", "BEB", "GR-SL", "F2")

# parameters read the way drillers read them, continued through the one they stand for:
# name -> (model parameter, factor: model value = factor(params) * alias value, unit)
PLANE_ALIASES: dict[str, tuple[str, Callable[[ModelParams], float], str]] = {
    # no-load table speed of a DC drive: back-EMF balances the voltage, V = K_e N w
    "table_rpm": ("voltage", lambda q: q.emf_constant * q.gear_ratio * 2 * math.pi / 60.0, "rpm"),
}


# float fields that never reach the vector field (sensors, integrator, Karnopp band)
NOT_IN_FIELD = ("sample_period", "current_noise_std", "measurement_delay", "time_step", "velocity_band")
DC_DRIVE_ONLY = (
    "voltage",
    "voltage_max",
    "armature_resistance",
    "armature_inductance",
    "torque_constant",
    "emf_constant",
    "gear_ratio",
    "table_rpm",
)


def continuable_parameters(params: ModelParams | None = None) -> list[str]:
    """Float model parameters (and aliases) a map can be drawn over, for ``params``' drive."""
    names = [f.name for f in fields(ModelParams) if f.metadata.get("type") is float and f.name not in NOT_IN_FIELD]
    names += list(PLANE_ALIASES)
    if params is not None:
        drop = ("torque",) if params.drive == "dc_motor" else DC_DRIVE_ONLY
        names = [n for n in names if n not in drop]
    return names


@lru_cache(maxsize=8192)
def _system_at(params: ModelParams, x_name: str, y_name: str, y_value: float) -> ContinuationSystem:
    return ContinuationSystem(_with_value(params, y_name, y_value), x_name)


@dataclass(frozen=True)
class PlaneSystem:
    """``params`` with two free parameters ``x`` and ``y`` over a box.

    ``x``/``y`` may be an alias (``table_rpm``); the continuation then runs in the model
    parameter it stands for, and values are converted at the edges (``to_model``,
    ``to_axis``).
    """

    params: ModelParams
    x: str
    y: str
    x_range: tuple[float, float]
    y_range: tuple[float, float]

    def __post_init__(self) -> None:
        allowed = continuable_parameters(self.params)
        for field_name, name in (("x", self.x), ("y", self.y)):
            if name not in allowed:
                raise ParameterError(
                    field_name,
                    f"{{name}} = {name!r} cannot be continued in this model (drive = {self.params.drive!r}): "
                    f"allowed {', '.join(allowed)}",
                )
        if self.model_name(self.x) == self.model_name(self.y):
            raise ParameterError("x/y", f"{{name}} are the same parameter ({self.x!r}); choose two different ones")
        for field_name, (lo, hi) in (("x_range", self.x_range), ("y_range", self.y_range)):
            if not (math.isfinite(lo) and math.isfinite(hi)) or not lo < hi:
                raise ParameterError(field_name, f"{{name}} must be finite with from < to, got [{lo}, {hi}]")

    # -- names and units -------------------------------------------------------------------
    @staticmethod
    def model_name(name: str) -> str:
        """Model parameter behind an axis name."""
        return PLANE_ALIASES[name][0] if name in PLANE_ALIASES else name

    @staticmethod
    def unit(name: str) -> str:
        """Unit of an axis name."""
        if name in PLANE_ALIASES:
            return PLANE_ALIASES[name][2]
        return str(ModelParams.__dataclass_fields__[name].metadata.get("unit", "-"))

    def factor(self, name: str) -> float:
        """Model value per axis value (1 unless ``name`` is an alias)."""
        return PLANE_ALIASES[name][1](self.params) if name in PLANE_ALIASES else 1.0

    def to_model(self, a: float, b: float) -> tuple[float, float]:
        """Model parameter values of axis values ``(a, b)``."""
        return a * self.factor(self.x), b * self.factor(self.y)

    def to_axis(self, a: float, b: float) -> tuple[float, float]:
        """Axis values of model parameter values ``(a, b)``."""
        return a / self.factor(self.x), b / self.factor(self.y)

    @property
    def x_model(self) -> str:
        """Model parameter on the horizontal axis."""
        return self.model_name(self.x)

    @property
    def y_model(self) -> str:
        """Model parameter on the vertical axis."""
        return self.model_name(self.y)

    @property
    def scales(self) -> tuple[float, float]:
        """Unknown = model value / scale, so both parameters are O(1) in the continuation."""
        lo, hi = self.to_model(self.x_range[0], self.y_range[0])
        lo2, hi2 = self.to_model(self.x_range[1], self.y_range[1])
        return max(abs(lo), abs(lo2), 1.0), max(abs(hi), abs(hi2), 1.0)

    def operating_point(self) -> tuple[float, float]:
        """The preset's own ``(x, y)`` in axis units."""
        return self.to_axis(float(getattr(self.params, self.x_model)), float(getattr(self.params, self.y_model)))

    def line(self, b: float) -> ContinuationSystem:
        """The one-parameter system in ``x`` at model value ``b`` of ``y``."""
        return _system_at(self.params, self.x_model, self.y_model, float(b))

    def at(self, a: float, b: float) -> ModelParams:
        """Model parameters at model values ``(a, b)``."""
        return _with_value(_with_value(self.params, self.y_model, float(b)), self.x_model, float(a))

    def inside(self, a: float, b: float, margin: float = 0.0) -> bool:
        """Whether model values ``(a, b)`` lie in the box (widened by ``margin`` of its size)."""
        ax, ay = self.to_axis(a, b)
        (x0, x1), (y0, y1) = self.x_range, self.y_range
        mx, my = margin * (x1 - x0), margin * (y1 - y0)
        return x0 - mx <= ax <= x1 + mx and y0 - my <= ay <= y1 + my


@dataclass
class Curve:
    """One continued curve: axis-unit points with their data, located points, end reasons."""

    label: str
    points: list[dict[str, Any]]
    specials: list[dict[str, Any]] = field(default_factory=list)
    stop_reasons: list[str] = field(default_factory=list)
    seconds: float = 0.0
    rk4_steps: int | None = None

    def xy(self) -> np.ndarray:
        """``(n, 2)`` axis coordinates."""
        return np.array([[p["x"], p["y"]] for p in self.points]) if self.points else np.zeros((0, 2))

    def to_json(self) -> dict[str, Any]:
        """JSON form."""
        return {
            "label": self.label,
            "n_points": len(self.points),
            "points": self.points,
            "special_points": self.specials,
            "stop_reasons": self.stop_reasons,
            "seconds": self.seconds,
            "rk4_steps": self.rk4_steps,
        }


# -- defining systems -------------------------------------------------------------------------


def fd_jacobian(residual: Callable[[np.ndarray], np.ndarray], u: np.ndarray, rel: float = 1e-6) -> np.ndarray:
    """Central-difference Jacobian of ``residual`` at ``u`` (steps relative to each unknown)."""
    cols = []
    for i in range(len(u)):
        h = rel * max(1.0, abs(u[i]))
        up, um = u.copy(), u.copy()
        up[i] += h
        um[i] -= h
        cols.append((residual(up) - residual(um)) / (2 * h))
    return np.array(cols).T


def _bordered(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> tuple[np.ndarray, float, np.ndarray, float]:
    """Right and left solutions of ``[[A, b], [c^T, 0]]``: ``(v, g)`` and ``(w, g)``."""
    n = a.shape[0]
    m = np.zeros((n + 1, n + 1))
    m[:n, :n], m[:n, n], m[n, :n] = a, b, c
    rhs = np.zeros(n + 1)
    rhs[n] = 1.0
    right = np.linalg.solve(m, rhs)
    left = np.linalg.solve(m.T, rhs)
    return right[:n], float(right[n]), left[:n], float(left[n])


@dataclass
class _Problem:
    """A defining system: unknowns ``u = (z, a/sx, b/sy)``, residual, Jacobian, tests."""

    plane: PlaneSystem
    residual: Callable[[np.ndarray], np.ndarray]
    jacobian: Callable[[np.ndarray], np.ndarray]
    describe: Callable[[np.ndarray], dict[str, Any]]
    tests: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None
    test_labels: tuple[str, ...] = ()
    valid: Callable[[np.ndarray], str | None] | None = None
    on_accept: Callable[[np.ndarray], None] | None = None

    def values(self, u: np.ndarray) -> tuple[float, float]:
        """Model parameter values of unknowns ``u``."""
        sx, sy = self.plane.scales
        return float(u[-2] * sx), float(u[-1] * sy)


def _unknowns(plane: PlaneSystem, z: np.ndarray, a: float, b: float) -> np.ndarray:
    sx, sy = plane.scales
    return np.concatenate([z, [a / sx, b / sy]])


def beb_problem(plane: PlaneSystem) -> _Problem:
    """The boundary equilibrium: resting, stuck string at break-away."""
    sx, sy = plane.scales
    probe = plane.line(getattr(plane.params, plane.y_model))
    n, bit = probe.dim, probe.bit_speed
    free = np.array([i for i in range(n) if i != bit])

    def residual(u: np.ndarray) -> np.ndarray:
        a, b = u[-2] * sx, u[-1] * sy
        sys = plane.line(b)
        x = np.zeros(n)
        x[free] = u[:-2]
        rest = sys.f(x, a, K.STICK)[free]
        torque = sys.reaction_torque_gradient(a) @ x / sys.breakaway_torque(a) - 1.0
        return np.append(rest, torque)

    def describe(u: np.ndarray) -> dict[str, Any]:
        return {"mean_bit_speed": 0.0, "reaction_torque_Nm": float(plane.line(u[-1] * sy).breakaway_torque(u[-2] * sx))}

    return _Problem(plane, residual, lambda u: fd_jacobian(residual, u), describe)


def fold_problem(plane: PlaneSystem, x0: np.ndarray, a0: float, b0: float) -> tuple[_Problem, np.ndarray]:
    """Fold of slip equilibria, minimally augmented; returns the problem and its start."""
    sx, sy = plane.scales
    sys0 = plane.line(b0)
    n, bit = sys0.dim, sys0.bit_speed
    jac0 = sys0.jac(x0, a0)
    _, vecs = np.linalg.eig(jac0)
    w, vl = np.linalg.eig(jac0.T)
    k = int(np.argmin(np.abs(np.linalg.eigvals(jac0))))
    border = {"b": np.real(vl[:, int(np.argmin(np.abs(w)))]), "c": np.real(vecs[:, k])}

    def g_of(x: np.ndarray, a: float, b: float) -> tuple[np.ndarray, float, np.ndarray]:
        v, g, wl, _ = _bordered(plane.line(b).jac(x, a), border["b"], border["c"])
        return v, g, wl

    def residual(u: np.ndarray) -> np.ndarray:
        a, b = u[-2] * sx, u[-1] * sy
        return np.append(plane.line(b).f(u[:n], a), g_of(u[:n], a, b)[1])

    def tests(u: np.ndarray, t: np.ndarray) -> np.ndarray:
        a, b = u[-2] * sx, u[-1] * sy
        v, _, wl = g_of(u[:n], a, b)
        q, p = v / np.linalg.norm(v), wl / np.linalg.norm(wl)
        c2 = float(p @ _bilinear(plane.line(b), u[:n], a, q, q))
        return np.array([c2, float(p @ q)])

    def describe(u: np.ndarray) -> dict[str, Any]:
        a, b = u[-2] * sx, u[-1] * sy
        eig = np.linalg.eigvals(plane.line(b).jac(u[:n], a))
        return {"mean_bit_speed": float(u[bit]), "eigenvalues": [[float(e.real), float(e.imag)] for e in eig]}

    def valid(u: np.ndarray) -> str | None:
        return "bit speed reached 0 (the fold meets the boundary equilibrium)" if u[bit] <= 0 else None

    def on_accept(u: np.ndarray) -> None:
        a, b = u[-2] * sx, u[-1] * sy
        v, _, wl = g_of(u[:n], a, b)
        border["c"], border["b"] = v / np.linalg.norm(v), wl / np.linalg.norm(wl)

    prob = _Problem(
        plane, residual, lambda u: fd_jacobian(residual, u), describe, tests, ("cusp", "BT"), valid, on_accept
    )
    return prob, _unknowns(plane, x0, a0, b0)


def hopf_problem(plane: PlaneSystem, x0: np.ndarray, a0: float, b0: float) -> tuple[_Problem, np.ndarray]:
    """Hopf points: equilibrium with an eigenpair ``+-i omega``; returns problem and start."""
    sx, sy = plane.scales
    sys0 = plane.line(b0)
    n, bit = sys0.dim, sys0.bit_speed
    eig, vecs = np.linalg.eig(sys0.jac(x0, a0))
    k = int(np.argmin(np.abs(eig.real) + (eig.imag <= 1e-8) * 1e9))
    omega0 = float(eig[k].imag)
    q = vecs[:, k]
    c = np.real(q) / (np.real(q) @ np.real(q))
    # rotate q so that c . q is real, then scale it to 1
    q = q / (c @ q)

    def residual(u: np.ndarray) -> np.ndarray:
        a, b = u[-2] * sx, u[-1] * sy
        x, qr, qi, om = u[:n], u[n : 2 * n], u[2 * n : 3 * n], u[3 * n]
        sys = plane.line(b)
        j = sys.jac(x, a)
        return np.concatenate([sys.f(x, a), j @ qr + om * qi, j @ qi - om * qr, [c @ qr - 1.0, c @ qi]])

    def lyapunov(u: np.ndarray) -> tuple[float, float]:
        a, b = u[-2] * sx, u[-1] * sy
        return first_lyapunov_coefficient(plane.line(b), u[:n], a)

    def tests(u: np.ndarray, t: np.ndarray) -> np.ndarray:
        return np.array([lyapunov(u)[0]])

    def describe(u: np.ndarray) -> dict[str, Any]:
        l1, _ = lyapunov(u)
        om = float(u[3 * n])
        return {
            "mean_bit_speed": float(u[bit]),
            "frequency_rad_s": om,
            "period_s": 2 * math.pi / om if om > 0 else None,
            "lyapunov_coefficient": l1,
            "subcritical": bool(l1 > 0),
        }

    def valid(u: np.ndarray) -> str | None:
        if u[bit] <= 0:
            return "bit speed reached 0 (the Hopf curve meets the boundary equilibrium)"
        if u[3 * n] < 1e-3 * omega0:
            return "frequency reached 0: Bogdanov-Takens point (H meets F1)"
        return None

    u0 = np.concatenate([x0, q.real, q.imag, [omega0], [a0 / sx, b0 / sy]])
    return _Problem(plane, residual, lambda u: fd_jacobian(residual, u), describe, tests, ("GH",), valid), u0


def _cycle_steps(plane: PlaneSystem, b: float, duration: float) -> int:
    return plane.line(b).stable_steps(1.5 * duration)


def grazing_problem(
    plane: PlaneSystem, w0: np.ndarray, a0: float, b0: float, steps: int
) -> tuple[_Problem, np.ndarray]:
    """Grazing-sliding: ``w = (start state without bit speed, T_slip)`` with ``T_stick = 0``."""
    sx, sy = plane.scales
    m = plane.line(b0).dim - 1

    def equations(u: np.ndarray, with_jac: bool) -> tuple[np.ndarray, np.ndarray | None]:
        a, b = u[-2] * sx, u[-1] * sy
        w = np.append(u[: m + 1], 0.0)
        return stick_slip_equations(plane.line(b), steps, w, a, with_jac)

    def residual(u: np.ndarray) -> np.ndarray:
        return equations(u, False)[0]

    def jacobian(u: np.ndarray) -> np.ndarray:
        _, jac_w = equations(u, True)
        return np.hstack([jac_w[:, : m + 1], fd_columns(residual, u, (-2, -1))])

    def describe(u: np.ndarray) -> dict[str, Any]:
        a, b = u[-2] * sx, u[-1] * sy
        sys = plane.line(b)
        xs = np.insert(u[:m], sys.bit_speed, 0.0)
        y = sys.samples(xs, a, u[m], K.SLIP, steps)[:, sys.bit_speed]
        return {"mean_bit_speed": float(np.trapezoid(y, dx=u[m] / steps) / u[m]), "period_s": float(u[m])}

    def valid(u: np.ndarray) -> str | None:
        if u[m] <= 0:
            return "slip duration reached 0"
        a, b = u[-2] * sx, u[-1] * sy
        sys = plane.line(b)
        xs = np.insert(u[:m], sys.bit_speed, 0.0)
        y = sys.samples(xs, a, u[m], K.SLIP, steps)[:, sys.bit_speed]
        k = max(2, steps // 50)
        if y[k:-k].min() < 0:
            return "the grazing orbit crosses bit speed 0 inside its slip (no longer admissible)"
        return None

    u0 = np.concatenate([w0[: m + 1], [a0 / sx, b0 / sy]])
    return _Problem(plane, residual, jacobian, describe, valid=valid), u0


def cycle_fold_problem(
    plane: PlaneSystem, w0: np.ndarray, a0: float, b0: float, steps: int
) -> tuple[_Problem, np.ndarray]:
    """Fold of stick-slip cycles: ``w = (start state without bit speed, T_slip, T_stick)``."""
    sx, sy = plane.scales
    m = plane.line(b0).dim - 1
    _, jac0 = stick_slip_equations(plane.line(b0), steps, w0, a0, True)
    u_s, _, vt = np.linalg.svd(jac0)
    border = {"b": u_s[:, -1], "c": vt[-1]}

    def residual(u: np.ndarray) -> np.ndarray:
        a, b = u[-2] * sx, u[-1] * sy
        r, jac_w = stick_slip_equations(plane.line(b), steps, u[: m + 2], a, True)
        _, g, _, _ = _bordered(jac_w, border["b"], border["c"])
        return np.append(r, g)

    def describe(u: np.ndarray) -> dict[str, Any]:
        a, b = u[-2] * sx, u[-1] * sy
        sys = plane.line(b)
        xs = np.insert(u[:m], sys.bit_speed, 0.0)
        y = sys.samples(xs, a, u[m], K.SLIP, steps)[:, sys.bit_speed]
        period = float(u[m] + u[m + 1])
        return {
            "mean_bit_speed": float(np.trapezoid(y, dx=u[m] / steps) / period),
            "period_s": period,
            "stick_duration_s": float(u[m + 1]),
        }

    def valid(u: np.ndarray) -> str | None:
        if u[m + 1] <= 0:
            return "stick duration reached 0: the fold of cycles meets grazing-sliding"
        if u[m] <= 0:
            return "slip duration reached 0"
        return None

    def on_accept(u: np.ndarray) -> None:
        a, b = u[-2] * sx, u[-1] * sy
        _, jac_w = stick_slip_equations(plane.line(b), steps, u[: m + 2], a, True)
        v, _, wl, _ = _bordered(jac_w, border["b"], border["c"])
        border["c"], border["b"] = v / np.linalg.norm(v), wl / np.linalg.norm(wl)

    u0 = np.concatenate([w0[: m + 2], [a0 / sx, b0 / sy]])
    prob = _Problem(plane, residual, lambda u: fd_jacobian(residual, u), describe, valid=valid, on_accept=on_accept)
    return prob, u0


# -- following a curve ------------------------------------------------------------------------


def correct_at_y(prob: _Problem, u: np.ndarray, b: float, settings: Settings) -> np.ndarray | None:
    """Newton on the defining system with the second parameter held at model value ``b``."""
    u = u.copy()
    u[-1] = b / prob.plane.scales[1]
    fixed = np.zeros_like(u)
    fixed[-1] = 1.0
    return newton(prob.residual, prob.jacobian, u, fixed, u, settings)[0]


def continue_curve(
    label: str,
    prob: _Problem,
    u0: np.ndarray,
    settings: Settings | None = None,
    remesh: Callable[[np.ndarray], _Problem | None] | None = None,
) -> Curve:
    """Follow ``prob`` from ``u0`` both ways through the box; a :class:`Curve` in axis units.

    ``remesh(u)`` (cycle curves) returns a finer problem when the current one no longer
    resolves the cycle at ``u``, and ``None`` otherwise.
    """
    t_start = time.perf_counter()
    settings = settings or Settings(ds=0.01, ds_max=0.05, max_points=600, newton_tol=1e-10, max_turn=0.5)
    plane = prob.plane
    u0c = newton(prob.residual, prob.jacobian, u0, _unit(len(u0), -1), u0, settings)[0]
    if u0c is None:
        raise RuntimeError(f"{label}: the start point does not satisfy the defining system")
    halves: list[tuple[list[BranchPoint], list[tuple[int, BranchPoint]], str, _Problem]] = []
    for sense in (+1.0, -1.0):
        current = prob
        pts: list[BranchPoint] = []
        specials: list[tuple[int, BranchPoint]] = []
        start = u0c
        direction = _null_direction(prob.jacobian(u0c)) * sense
        reason = ""
        for _ in range(6):
            if current.on_accept is not None:
                current.on_accept(start)

            def stop(u: np.ndarray, cur: _Problem = current) -> str | None:
                if cur.on_accept is not None:
                    cur.on_accept(u)
                a, b = cur.values(u)
                if not plane.inside(a, b, margin=0.02):
                    return "left the box"
                why = cur.valid(u) if cur.valid else None
                if why:
                    return why
                if remesh is not None and remesh(u) is not None:
                    return "remesh"
                return None

            br: Branch = continue_branch(
                current.residual, current.jacobian, start, direction, settings, tests=current.tests, stop=stop
            )
            pts += br.points if not pts else br.points[1:]
            specials += br.special
            reason = br.stop_reason
            if reason != "remesh" or remesh is None:
                break
            finer = remesh(br.points[-1].u)
            assert finer is not None
            current = finer
            start, direction = br.points[-1].u, br.points[-1].t
        halves.append((pts, specials, reason, current))
    (fw, fw_sp, fw_reason, fw_prob), (bw, bw_sp, bw_reason, bw_prob) = halves
    ordered = [(p, bw_prob) for p in bw[::-1]] + [(p, fw_prob) for p in fw[1:]]
    curve = Curve(label, [], stop_reasons=[bw_reason, fw_reason])
    for p, pr in ordered:
        # the points that stopped each half lie just beyond the box: kept, so the curve
        # reaches the box's edge (the regions clip it there)
        a, b = pr.values(p.u)
        ax, ay = plane.to_axis(a, b)
        curve.points.append({"x": ax, "y": ay, **pr.describe(p.u)})
    for k, p in fw_sp + bw_sp:
        a, b = prob.values(p.u)
        if plane.inside(a, b):
            ax, ay = plane.to_axis(a, b)
            curve.specials.append({"label": prob.test_labels[k], "x": ax, "y": ay, **prob.describe(p.u)})
    curve.seconds = time.perf_counter() - t_start
    return curve


def _null_direction(jac: np.ndarray) -> np.ndarray:
    """Unit null vector of ``jac`` (n x n+1), oriented towards growing ``y`` (else ``x``)."""
    t = np.linalg.svd(jac)[2][-1]
    key = t[-1] if abs(t[-1]) > 1e-6 else t[-2]
    return t if key >= 0 else -t


def _unit(n: int, i: int) -> np.ndarray:
    e = np.zeros(n)
    e[i] = 1.0
    return e
