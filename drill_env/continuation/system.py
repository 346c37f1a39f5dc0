"""The model as the continuation sees it: reduced state, one free parameter, flows.

The continuation works on the *reduced* state: the kernels' state without the table
angle (it never feeds back), without the armature current for the torque drive (constant
there), and without the contact age for a memoryless friction law (it acts on nothing
there). With memory the contact age is the last reduced coordinate. Vector field,
Jacobian and flows are the simulator's own kernels.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, fields
from functools import cached_property, lru_cache

import numpy as np

from drill_env.dynamics import bit
from drill_env.dynamics import kernels as K
from drill_env.dynamics.model import StateIndex, controls, pack
from drill_env.params import ModelParams

__all__ = ["ContinuationSystem", "CONTROL_PARAMETERS"]

# parameters that reach the kernels as controls rather than packed parameters
CONTROL_PARAMETERS = ("wob", "torque", "voltage")


@dataclass(frozen=True)
class ContinuationSystem:
    """``params`` with ``parameter`` free; maps reduced states to and from kernel states."""

    params: ModelParams
    parameter: str

    def __post_init__(self) -> None:
        floats = [f.name for f in fields(ModelParams) if f.metadata.get("type") is float]
        if self.parameter not in floats:
            raise ValueError(f"parameter = {self.parameter!r} cannot be continued: allowed {', '.join(floats)}")

    # -- layout ------------------------------------------------------------------------
    @cached_property
    def index(self) -> StateIndex:
        """Kernel state layout."""
        return StateIndex(self.params.n_disks)

    @cached_property
    def keep(self) -> np.ndarray:
        """Kernel-state indices that form the reduced state."""
        idx = self.index
        n_mech = 2 * self.params.n_disks - 1
        extra = [idx.current] if self.params.drive == "dc_motor" else []
        if self.params.contact_ageing > 0.0:
            extra.append(idx.contact_age)
        return np.array(list(range(n_mech)) + extra)

    @cached_property
    def contact_age(self) -> int | None:
        """Reduced-state index of the contact age, or None for a memoryless law."""
        return self.dim - 1 if self.params.contact_ageing > 0.0 else None

    @cached_property
    def dim(self) -> int:
        """Reduced state dimension."""
        return len(self.keep)

    @property
    def bit_speed(self) -> int:
        """Reduced-state index of the bit speed (same as the kernel's)."""
        return self.index.bit_speed

    @cached_property
    def scales(self) -> np.ndarray:
        """Reduced coordinate = kernel coordinate times this.

        The armature current is carried as the twist of the first pipe segment its
        torque would hold, ``N K_t i / k_p`` (rad): a field drive's hundreds of amperes
        would otherwise dominate every step length and tangent of the continuation.
        """
        s = np.ones(self.dim)
        if self.params.drive == "dc_motor":
            q = self.params
            s[self.keep.tolist().index(self.index.current)] = q.gear_ratio * q.torque_constant / q.k_p
        return s

    def full(self, x: np.ndarray) -> np.ndarray:
        """Kernel state from a reduced state (table angle zero)."""
        z = np.zeros(self.index.dim)
        z[self.keep] = x / self.scales
        return z

    def reduce(self, z: np.ndarray) -> np.ndarray:
        """Reduced state from a kernel state."""
        return z[self.keep] * self.scales

    # -- parameter ---------------------------------------------------------------------
    def at(self, value: float) -> ModelParams:
        """Parameters with the free parameter set to ``value`` (not re-validated)."""
        return _with_value(self.params, self.parameter, float(value))

    def packed(self, value: float) -> tuple[np.ndarray, np.ndarray]:
        """Packed parameters and controls at ``value``."""
        q = self.at(value)
        return pack(q), controls(q)

    @property
    def value(self) -> float:
        """The free parameter's value in ``params``."""
        return float(getattr(self.params, self.parameter))

    # -- vector field --------------------------------------------------------------------
    def f(self, x: np.ndarray, value: float, mode: int = K.SLIP) -> np.ndarray:
        """Reduced vector field."""
        p, c = self.packed(value)
        dz = np.empty(self.index.dim)
        K.vector_field(self.full(x), mode, p, c, dz)
        return dz[self.keep] * self.scales

    def jac(self, x: np.ndarray, value: float, mode: int = K.SLIP) -> np.ndarray:
        """Reduced Jacobian ``df/dx``."""
        p, c = self.packed(value)
        d = self.index.dim
        jac = np.empty((d, d))
        K.jacobian(self.full(x), mode, p, c, jac)
        sc = self.scales
        return jac[np.ix_(self.keep, self.keep)] * sc[:, None] / sc[None, :]

    def f_param(self, x: np.ndarray, value: float, mode: int = K.SLIP) -> np.ndarray:
        """``df/dparameter`` by central differences."""
        h = 1e-6 * max(abs(value), 1.0)
        return (self.f(x, value + h, mode) - self.f(x, value - h, mode)) / (2 * h)

    def flow(
        self, x: np.ndarray, value: float, duration: float, mode: int = K.SLIP, n_steps: int = 400
    ) -> tuple[np.ndarray, np.ndarray]:
        """State after ``duration`` in one mode, and its sensitivity ``dx(T)/dx(0)``."""
        p, c = self.packed(value)
        d = self.index.dim
        phi = np.empty((d, d))
        z = K.flow_with_sensitivity(self.full(x), mode, p, c, float(duration), int(n_steps), phi)
        sc = self.scales
        return self.reduce(z), phi[np.ix_(self.keep, self.keep)] * sc[:, None] / sc[None, :]

    def flow_end(
        self, x: np.ndarray, value: float, duration: float, mode: int = K.SLIP, n_steps: int = 400
    ) -> np.ndarray:
        """:meth:`flow`'s end state alone (the same numbers, without the sensitivity's cost)."""
        p, c = self.packed(value)
        return self.reduce(K.flow_end(self.full(x), mode, p, c, float(duration), int(n_steps)))

    def samples(
        self, x: np.ndarray, value: float, duration: float, mode: int = K.SLIP, n_steps: int = 400
    ) -> np.ndarray:
        """Reduced states along one mode's flow at ``n_steps + 1`` equal times."""
        p, c = self.packed(value)
        return K.flow_samples(self.full(x), mode, p, c, float(duration), int(n_steps))[:, self.keep] * self.scales

    @cached_property
    def fastest_rate(self) -> float:
        """Largest eigenvalue modulus of the slip and stick Jacobians at rest (1/s)."""
        x = np.zeros(self.dim)
        return float(max(np.abs(np.linalg.eigvals(self.jac(x, self.value, mode))).max() for mode in (K.SLIP, K.STICK)))

    def stable_steps(self, duration: float, minimum: int = 500) -> int:
        """RK4 steps for a flow of ``duration``: at least ``minimum``, and ``h |lambda|max <= 0.7``.

        RK4 is stable to ``h |lambda| ~ 2.8`` on the negative axis; a quarter of that keeps
        the stiff modes of a rig (bit coupling, armature circuit) accurate as well.
        """
        return int(max(minimum, np.ceil(abs(duration) * self.fastest_rate / 0.7)))

    def reaction_torque(self, x: np.ndarray) -> float:
        """Torque the string applies to the bit at reduced state ``x`` (N m)."""
        p, _ = self.packed(self.value)
        return float(K.reaction_torque(self.full(x), p))

    def reaction_torque_gradient(self, value: float) -> np.ndarray:
        """Gradient of the reaction torque at ``value`` (it is linear in the state)."""
        q = self.at(value)
        g = np.zeros(self.dim)
        idx = self.index
        chain = q.chain()
        k_last, c_last = chain.stiffness[-1], chain.damping[-1]  # the connection to the bit's body
        g[idx.bit_twist] = -k_last
        g[idx.collar_speed] = c_last
        g[idx.bit_speed] = -c_last - q.c_rb
        return g

    def breakaway_torque(self, value: float) -> float:
        """Static torque ``mu_sb R_b W_b`` of a fresh contact at ``value`` (N m).

        With memory, a contact that has aged holds more (:meth:`ModelParams.static_friction_coefficient`);
        the boundaries the continuation draws are a fresh contact's.
        """
        q = self.at(value)
        return bit.breakaway_torque(q)

    def breakaway_ratio(self, x: np.ndarray, value: float) -> tuple[float, np.ndarray]:
        """Break-away torque at reduced state ``x`` over a fresh contact's, and its gradient in ``x``.

        ``(mu_sb + b ln(1 + theta / theta_c)) / mu_sb``: the contact age ``theta`` of a
        law with memory raises the torque a stuck bit holds; 1 (gradient 0) without memory.
        With a WOB that answers the torque each threshold bears the WOB it raises
        (:meth:`ModelParams.bit_torque_at`), and the ratio is theirs.
        """
        g = np.zeros(self.dim)
        ia = self.contact_age
        if ia is None:
            return 1.0, g
        q = self.at(value)
        theta = float(x[ia])
        mu = bit.static_friction_coefficient(q, theta)
        dmu = q.contact_ageing * bit.ageing_slope(q, theta) if theta > 0.0 else 0.0  # a negative age counts as 0
        if q.wob_torque_gain == 0.0:
            ratio = mu / q.mu_sb
            g[ia] = dmu / q.mu_sb
            return ratio, g
        # a WOB that answers the torque: the aged threshold bears the WOB it raises itself,
        # T = R_b mu load(W_set + gain T), so dT/dmu = R_b load / (1 - R_b mu gain load')
        fresh = bit.breakaway_torque(q)
        aged = bit.bit_torque_at(q, mu, q.wob)
        w = bit.responding_wob(q, q.wob, aged)
        slope = q.R_b * mu * q.wob_torque_gain * bit.load_slope(q, w) if w > 0.0 else 0.0
        g[ia] = q.R_b * bit.bit_load(q, w) * dmu / (1.0 - slope) / fresh
        return aged / fresh, g


@lru_cache(maxsize=4096)
def _with_value(params: ModelParams, name: str, value: float) -> ModelParams:
    # unchecked on purpose: predictors and finite differences step briefly outside the
    # physical range (a WOB of -1e-6 N next to 0); the branch's own points are checked
    q = copy.copy(params)
    object.__setattr__(q, name, value)
    q.__dict__.pop("_chain", None)  # the chain cached on params may depend on this field
    return q
