"""A WOB that answers the bit (wob_torque_gain): simulator, Jacobian and equilibria against independent references."""

import numpy as np
import pytest
from scipy.optimize import brentq

from drill_env.dynamics import bit
from drill_env.dynamics import kernels as K
from drill_env.dynamics.equilibria import constant_rotation_speed
from drill_env.dynamics.model import StateIndex, controls, pack, simulate
from drill_env.dynamics.scipy_reference import simulate_reference
from drill_env.params import preset
from tests.dynamics.finite_differences import field_jacobian


@pytest.fixture(scope="module")
def answering():
    # the field string whose WOB rises 3 N per N m of torque on bit, from a setpoint of 20 kN
    return preset("field").replace(wob_torque_gain=3.0, wob=2.0e4)


def test_switch_times_match_scipy(answering):
    ref = simulate_reference(answering, 120.0, rtol=1e-11, atol=1e-11)
    traj = simulate(answering, 120.0, time_step=0.01)
    assert [e.kind for e in traj.events] == ref.event_kind and len(ref.event_t) > 20
    np.testing.assert_allclose([e.t for e in traj.events], ref.event_t, rtol=1e-6)


def test_switch_times_match_scipy_with_a_wob_power_law(answering):
    q = answering.replace(wob_exponent=0.7, wob_reference=2.5e4)
    ref = simulate_reference(q, 120.0, rtol=1e-11, atol=1e-11)
    traj = simulate(q, 120.0, time_step=0.01)
    assert [e.kind for e in traj.events] == ref.event_kind and len(ref.event_t) > 10
    np.testing.assert_allclose([e.t for e in traj.events], ref.event_t, rtol=1e-6)


def test_the_load_cell_reads_the_setpoint_plus_the_response(answering):
    traj = simulate(answering, 60.0, time_step=0.01)
    p = pack(answering)
    tau = np.array([K.reaction_torque(z, p) for z in traj.states])
    np.testing.assert_allclose(traj.wob, 2.0e4 + 3.0 * tau, rtol=1e-12)
    assert traj.wob.max() - traj.wob.min() > 5e3  # the WOB swings with the cycle


def test_a_zero_gain_is_the_wob_as_commanded():
    q = preset("field")
    a = simulate(q, 60.0, time_step=0.01)
    b = simulate(q.replace(wob_torque_gain=0.0), 60.0, time_step=0.01)
    np.testing.assert_array_equal(a.states, b.states)
    assert np.all(a.wob == q.wob)


@pytest.mark.parametrize("mode", [K.SLIP, K.STICK])
def test_jacobian_matches_finite_differences(answering, mode):
    q = answering.replace(wob_exponent=0.7, wob_reference=2.5e4, contact_ageing=0.05)
    p = pack(q)
    ctrl = controls(q)
    idx = StateIndex(q.n_disks)
    rng = np.random.default_rng(3)
    z = rng.normal(size=idx.dim) * 0.1
    z[idx.bit_speed] = 0.0 if mode == K.STICK else 1.3
    z[idx.twist(-1)] = -3.0  # a twist that holds the bit with a few kN m
    z[idx.contact_age] = 0.4
    jac = np.zeros((idx.dim, idx.dim))
    K.jacobian(z, mode, p, ctrl, jac)
    np.testing.assert_allclose(jac, field_jacobian(z, mode, p, ctrl), rtol=1e-5, atol=1e-6)


def test_constant_rotation_balances_the_torque_that_bears_its_own_wob(answering):
    # hand-derived with the WOB law proportional: T = R mu W_set / (1 - R mu gain)
    q = answering.replace(drive="torque")
    w = constant_rotation_speed(q)

    def mu(s: float) -> float:
        return q.mu_cb + (q.mu_sb - q.mu_cb) * np.exp(-q.lambda_b * s)

    def residual(s: float) -> float:
        r = q.R_b * mu(s)
        return q.torque - (q.c_rt + q.c_rb) * s - r * q.wob / (1.0 - r * q.wob_torque_gain)

    # the fastest root: the residual falls through 0 between its peak and the no-load speed
    grid = np.linspace(1e-3, q.torque / (q.c_rt + q.c_rb), 4001)
    peak = grid[int(np.argmax([residual(s) for s in grid]))]
    assert w == pytest.approx(brentq(residual, peak, grid[-1]), rel=1e-9)
    r0 = q.R_b * q.mu_sb
    assert bit.breakaway_torque(q) == pytest.approx(r0 * q.wob / (1.0 - r0 * q.wob_torque_gain), rel=1e-12)


def test_a_wob_that_outgrows_the_torque_is_refused():
    q = preset("field").replace(wob_torque_gain=20.0)  # R_b mu_s gain = 2.4 > 1: the bit locks
    with pytest.raises(ValueError, match="wob_torque_gain"):
        _ = bit.breakaway_torque(q)
