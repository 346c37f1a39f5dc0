"""A drive with a current limit (current_limit): simulator, Jacobian and equilibria against independent references."""

import numpy as np
import pytest
from scipy.optimize import brentq

from drill_env.dynamics import bit
from drill_env.dynamics import kernels as K
from drill_env.dynamics.equilibria import constant_rotation_speed, drive_command_for_rotation, drive_torque_at
from drill_env.dynamics.model import StateIndex, controls, equilibrium_state, pack, simulate
from drill_env.dynamics.scipy_reference import simulate_reference
from drill_env.params import preset
from tests.dynamics.finite_differences import field_jacobian


@pytest.fixture(scope="module")
def dc_field():
    # the field string on its DC top drive: 3237 N m at stall, a break-away of 3600 N m at 30 kN
    return preset("field").replace(drive="dc_motor")


def _limited(q, share):
    """``q`` with its current limited to ``share`` of the stall current ``V / R``."""
    return q.replace(current_limit=share * q.voltage / q.armature_resistance)


@pytest.mark.parametrize("share", [None, 0.97, 0.9])
def test_switch_times_match_scipy(dc_field, share):
    # the unlimited DC drive too: the SciPy reference's own drive, written apart from the kernels
    q = dc_field if share is None else _limited(dc_field, share)
    ref = simulate_reference(q, 60.0, rtol=1e-11, atol=1e-11)
    traj = simulate(q, 60.0, record_every=10)
    assert [e.kind for e in traj.events] == ref.event_kind and len(ref.event_t) >= 6
    np.testing.assert_allclose([e.t for e in traj.events], ref.event_t, rtol=1e-7)


def test_the_current_reaches_the_limit_and_never_passes_it(dc_field):
    q = _limited(dc_field, 0.9)
    current = simulate(q, 30.0, record_every=1).states[:, StateIndex(q.n_disks).current]
    assert current.max() == pytest.approx(q.current_limit, rel=1e-9)
    # the limit changes the run: unlimited, the current rises above it in every stick
    free = simulate(dc_field, 30.0, record_every=1).states[:, StateIndex(q.n_disks).current]
    assert free.max() > 1.05 * q.current_limit


def test_the_limit_lengthens_each_stick(dc_field):
    # less torque near stall: the string winds up more slowly, so each stick lasts longer
    def stick_times(q):
        ev = simulate(q, 60.0, record_every=10).events
        return [b.t - a.t for a, b in zip(ev, ev[1:]) if a.kind == "slip->stick" and b.kind == "stick->slip"]

    assert np.mean(stick_times(_limited(dc_field, 0.9))) > 1.1 * np.mean(stick_times(dc_field))


@pytest.mark.parametrize("active", [True, False])
@pytest.mark.parametrize("mode", [K.SLIP, K.STICK])
def test_jacobian_matches_finite_differences(dc_field, mode, active):
    q = _limited(dc_field, 0.9)
    p = pack(q)
    ctrl = controls(q)
    idx = StateIndex(q.n_disks)
    rng = np.random.default_rng(5)
    z = rng.normal(size=idx.dim) * 0.1
    z[idx.bit_speed] = 0.0 if mode == K.STICK else 1.3
    z[idx.twist(-1)] = -3.0
    # the table slow (the limit holds the voltage) or fast (the line's voltage is below it)
    z[idx.table_speed] = 0.2 if active else 30.0
    z[idx.current] = 500.0
    emf = q.emf_constant * q.gear_ratio * z[idx.table_speed]
    assert (q.voltage - emf > q.armature_resistance * q.current_limit) == active
    jac = np.zeros((idx.dim, idx.dim))
    K.jacobian(z, mode, p, ctrl, jac)
    np.testing.assert_allclose(jac, field_jacobian(z, mode, p, ctrl), rtol=1e-5, atol=1e-6)
    # where the limit holds, the current's rate no longer depends on the speed
    assert (jac[idx.current, idx.table_speed] == 0.0) == active


def test_the_drive_curve_is_the_line_within_the_limit(dc_field):
    q = _limited(dc_field, 0.9)
    gain = q.gear_ratio * q.torque_constant / q.armature_resistance
    line = lambda w: gain * (q.voltage - q.emf_constant * q.gear_ratio * w)  # noqa: E731 - by hand
    limit = q.gear_ratio * q.torque_constant * q.current_limit
    assert q.torque_limit == pytest.approx(limit, rel=1e-15)
    for w in (0.0, 1.0, 3.0, 10.0):
        assert drive_torque_at(q, w) == pytest.approx(min(line(w), limit), rel=1e-12)
    assert drive_torque_at(dc_field, 0.0) == pytest.approx(line(0.0), rel=1e-12)


def test_constant_rotation_on_the_limit_balances_by_hand(dc_field):
    # a limit low enough that the balance lies where the drive is flat at it (about 2.4 rad/s)
    q = _limited(dc_field, 0.83).replace(wob=2.0e4)
    limit = q.torque_limit

    def balance(w: float) -> float:  # flat drive: T_max = (c_rt + c_rb) w + R_b W mu(w)
        mu = q.mu_cb + (q.mu_sb - q.mu_cb) * np.exp(-q.lambda_b * w)
        return limit - (q.c_rt + q.c_rb) * w - q.R_b * q.wob * mu

    w_hand = brentq(balance, 1e-3, 20.0, xtol=1e-14)
    emf = q.emf_constant * q.gear_ratio * w_hand
    assert q.voltage - emf > q.armature_resistance * q.current_limit  # the limit holds there
    w = constant_rotation_speed(q)
    assert w == pytest.approx(w_hand, rel=1e-9)
    # and the state there is at rest in the field: the current at the limit, every rate zero
    z = equilibrium_state(q, w)
    idx = StateIndex(q.n_disks)
    assert z[idx.current] == pytest.approx(q.current_limit, rel=1e-9)
    dz = np.zeros(idx.dim)
    K.vector_field(z, K.SLIP, pack(q), controls(q), dz)
    dz[idx.table_angle] -= w
    assert np.abs(dz).max() < 1e-6 * q.current_limit


def test_a_speed_beyond_the_limit_is_refused_by_name(dc_field):
    q = _limited(dc_field, 0.5)
    torque = (q.c_rt + q.c_rb) * 1.0 + bit.bit_torque_at(q, bit.friction_coefficient(q, 1.0), q.wob)
    assert torque > q.torque_limit
    with pytest.raises(ValueError, match="current_limit"):
        drive_command_for_rotation(q, q.wob, 1.0)


def test_bad_limits_are_refused_by_name():
    with pytest.raises(ValueError, match="current_limit = -1 is out of range"):
        preset("rig-calibrated").replace(current_limit=-1.0)
    with pytest.raises(ValueError, match="current_limit = 5 A needs drive='dc_motor'"):
        preset("field").replace(current_limit=5.0)


def test_no_limit_is_the_drive_as_before(dc_field):
    # a limit far above the stall current never acts: the run of no limit, to rounding
    a = simulate(dc_field, 20.0, record_every=10)
    b = simulate(_limited(dc_field, 10.0), 20.0, record_every=10)
    np.testing.assert_allclose([e.t for e in a.events], [e.t for e in b.events], rtol=1e-13)
    np.testing.assert_allclose(a.states, b.states, rtol=1e-12, atol=1e-9)
