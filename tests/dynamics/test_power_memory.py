"""The power-law memory (ageing_law 'power', b (theta / (theta + theta_c))^p): SciPy, by hand, finite differences."""

import math

import numpy as np
import pytest

from drill_env import bit_laws
from drill_env.dynamics import bit
from drill_env.dynamics import kernels as K
from drill_env.dynamics.model import StateIndex, controls, pack, simulate
from drill_env.params import preset
from tests.dynamics.finite_differences import field_jacobian
from tests.dynamics.references import assert_cycles_repeat_with_their_period, assert_switches_match_scipy

# a contact that gains up to 1 % of the load, growing as the age's 0.3th power while younger than 0.5 s
POWER = {"contact_ageing": 0.01, "ageing_time": 0.5, "memory_slip": 0.5, "ageing_law": "power", "ageing_exponent": 0.3}
FIELD = preset("field").replace(**POWER)
IDX = StateIndex(4)


def _growth(x: float, p: float) -> float:
    """r^p of r = x / (1 + x), and below the knee r = 0.05 the quadratic through 0 with r^p's value and slope there."""
    k, r = 0.05, x / (1.0 + x)
    if r >= k:
        return r**p
    a, b = (2.0 - p) * k ** (p - 1.0), (p - 1.0) * k ** (p - 2.0)  # g = a r + b r^2: g(k) = k^p, g'(k) = p k^(p-1)
    return a * r + b * r * r


@pytest.fixture(scope="module")
def run():
    return FIELD, simulate(FIELD, 150.0, time_step=0.01)


def test_switches_and_contact_age_match_scipy(run):
    assert_switches_match_scipy(*run, 150.0)


def test_the_aged_break_away_is_the_power_of_the_age_and_never_more_than_mu_s_plus_b(run):
    (q, traj), load = run, FIELD.R_b * FIELD.wob
    ev = traj.events
    leaves = [b for a, b in zip(ev, ev[1:]) if a.kind == "slip->stick" and b.kind == "stick->slip"]
    assert len(leaves) > 5
    for leave in leaves:
        theta = leave.state[IDX.contact_age]
        by_hand = load * (q.mu_sb + q.contact_ageing * (theta / (theta + q.ageing_time)) ** q.ageing_exponent)
        assert K.reaction_torque(leave.state, pack(q)) == pytest.approx(by_hand, rel=1e-7)
        assert load * q.mu_sb < by_hand < load * (q.mu_sb + q.contact_ageing)
    assert bit.static_friction_coefficient(q, 1e9) == pytest.approx(q.mu_sb + q.contact_ageing, rel=1e-8)


@pytest.mark.parametrize("p", [0.17, 0.5, 1.0, 1.6])
def test_the_growth_is_c1_through_the_knee_and_its_relative_growth_is_p_in_a_young_contact(p):
    q = FIELD.replace(ageing_exponent=p)
    for x in (0.0, 0.01, 0.03, 0.05, 0.0526, 0.06, 0.2, 1.0, 7.0):
        assert bit.ageing_factor(q, x * q.ageing_time) == pytest.approx(_growth(x, p), rel=1e-12, abs=1e-300)
    k, h = q.ageing_time / 19.0, 1e-9  # r = 0.05 at theta = theta_c / 19
    assert bit.ageing_factor(q, k - h) == pytest.approx(bit.ageing_factor(q, k + h), rel=1e-6)
    assert bit.ageing_slope(q, k - h) == pytest.approx(bit.ageing_slope(q, k + h), rel=1e-6)
    # d ln g / d ln theta = p theta_c / (theta + theta_c) above the knee: near p while young, 0 once old
    for theta in (0.1, 1.0, 30.0):
        rel = theta * bit.ageing_slope(q, theta) / bit.ageing_factor(q, theta)
        assert rel == pytest.approx(p * q.ageing_time / (theta + q.ageing_time), rel=1e-12)
    # slope by central differences, and finite at a fresh contact
    for theta in (0.004, 0.1, 2.0):
        d = 1e-6 * theta
        fd = (bit.ageing_factor(q, theta + d) - bit.ageing_factor(q, theta - d)) / (2 * d)
        assert bit.ageing_slope(q, theta) == pytest.approx(fd, rel=1e-6)
    assert bit.ageing_slope(q, 0.0) == pytest.approx((2.0 - p) * 0.05 ** (p - 1.0) / q.ageing_time, rel=1e-12)


def test_exponent_one_is_the_hyperbola_and_the_wob_law_keeps_its_values():
    """p = 1 is theta / (theta + theta_c) on both sides of the knee; the WOB law shares the knee's power unchanged."""
    q = FIELD.replace(ageing_exponent=1.0)
    for theta in (0.001, 0.3, 4.0):
        assert bit.ageing_factor(q, theta) == pytest.approx(theta / (theta + q.ageing_time), rel=1e-12)
    for x, alpha in ((0.01, 0.7), (0.5, 0.7), (3.0, 1.4)):
        by_hand = x**alpha if x >= 0.05 else 0.05 ** (alpha - 1.0) * x * ((2.0 - alpha) + (alpha - 1.0) * x / 0.05)
        assert bit_laws.load_of(x * 2.5e4, alpha, 2.5e4) == pytest.approx(2.5e4 * by_hand, rel=1e-12)


@pytest.mark.parametrize("mode", [K.STICK, K.SLIP])
@pytest.mark.parametrize("age", [0.4, 0.01])  # above and below the knee (theta_c / 19 = 0.026 s)
def test_jacobian_matches_finite_differences(mode, age):
    q = FIELD.replace(wob_exponent=0.7, wob_reference=2.5e4, wob_torque_gain=0.5)
    p, ctrl = pack(q), controls(q)
    rng = np.random.default_rng(5)
    z = rng.normal(size=IDX.dim) * 0.1
    z[IDX.bit_speed] = 0.0 if mode == K.STICK else 1.3
    z[IDX.twist(-1)] = -3.0
    z[IDX.contact_age] = age
    jac = np.zeros((IDX.dim, IDX.dim))
    K.jacobian(z, mode, p, ctrl, jac)
    np.testing.assert_allclose(jac, field_jacobian(z, mode, p, ctrl), rtol=1e-5, atol=1e-6)


def test_steady_sliding_memory_is_b_times_the_power_of_the_steady_age():
    q = FIELD
    for w in (0.3, 2.0, 10.0, 50.0):  # the last below the knee
        theta = q.memory_slip / w
        by_hand = q.R_b * q.wob * q.contact_ageing * _growth(theta / q.ageing_time, q.ageing_exponent)
        assert K.steady_memory_torque(w, pack(q), q.wob) == pytest.approx(by_hand, rel=1e-12)
        assert bit.steady_memory_coefficient(q, w) * q.R_b * q.wob == pytest.approx(by_hand, rel=1e-12)


def test_a_bad_exponent_is_refused_by_name():
    with pytest.raises(ValueError, match="ageing_exponent"):
        FIELD.replace(ageing_exponent=0.0)
    with pytest.raises(ValueError, match="ageing_exponent"):
        FIELD.replace(ageing_exponent=math.inf)


def _power_rig():
    """The memory rig with a power-law memory: a fresh contact holds 90 % of its strength at 0.1 s."""
    q = preset("rig-calibrated-memory")
    total = bit.static_friction_coefficient(q, 0.1)
    b = 0.1 * total / 0.5**0.5  # the memory's 10 % at 0.1 s of contact, theta_c = 0.1 s
    return q.replace(ageing_law="power", ageing_exponent=0.5, ageing_time=0.1, mu_sb=0.9 * total, contact_ageing=b)


def test_the_continuations_stick_slip_cycles_are_the_simulated_ones():
    """Cycles continued in the WOB through the power-law memory repeat with the simulated period."""
    from drill_env.continuation import ContinuationSystem
    from drill_env.continuation.cycles import stick_slip_cycles, stick_slip_guess_from_simulation

    q = _power_rig()
    system = ContinuationSystem(q, "wob")
    assert system.contact_age == system.dim - 1
    guess = stick_slip_guess_from_simulation(system, 600.0, t_end=20.0)
    ss = stick_slip_cycles(system, guess, 600.0, +1.0, (0.0, 800.0))
    assert max(ss.value(pt) for pt in ss.branch.points) > 700.0
    assert_cycles_repeat_with_their_period(q, ss, (600.0, 650.0, 700.0))
