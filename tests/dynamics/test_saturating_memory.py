"""Memories that level off (ageing_law 'saturating', 'delayed') against SciPy, bounds by hand, finite differences."""

import math

import numpy as np
import pytest

from drill_env.dynamics import bit
from drill_env.dynamics import kernels as K
from drill_env.dynamics.model import StateIndex, controls, pack, simulate
from drill_env.params import preset
from tests.dynamics.finite_differences import field_jacobian
from tests.dynamics.references import assert_switches_match_scipy

# the contact's strength rises by 1 % of the load within a few 0.5 s of contact, then levels off
SATURATING = {"contact_ageing": 0.01, "ageing_time": 0.5, "memory_slip": 0.5, "ageing_law": "saturating"}
FIELD = preset("field").replace(**SATURATING)
IDX = StateIndex(4)
GROWTH = {  # each law's growth with the contact's age x = theta / theta_c, by hand
    "saturating": lambda x: 1.0 - math.exp(-x),
    "delayed": lambda x: 1.0 - math.exp(-x * x),
}


@pytest.fixture(scope="module", params=sorted(GROWTH))
def law(request):
    return request.param


@pytest.fixture(scope="module")
def run(law):
    q = FIELD.replace(ageing_law=law)
    return q, simulate(q, 150.0, time_step=0.01)


def _sticks(traj):
    ev = traj.events
    return [(a, b) for a, b in zip(ev, ev[1:]) if a.kind == "slip->stick" and b.kind == "stick->slip"]


def test_switches_and_contact_age_match_scipy(run):
    assert_switches_match_scipy(*run, 150.0)


def test_the_aged_break_away_is_the_law_and_never_more_than_mu_s_plus_b(run, law):
    (q, traj), load = run, FIELD.R_b * FIELD.wob
    found = _sticks(traj)
    assert len(found) > 5
    for _, leave in found:
        theta = leave.state[IDX.contact_age]
        torque = K.reaction_torque(leave.state, pack(q))
        by_hand = load * (q.mu_sb + q.contact_ageing * GROWTH[law](theta / q.ageing_time))
        assert torque == pytest.approx(by_hand, rel=1e-7)
        assert load * q.mu_sb < torque < load * (q.mu_sb + q.contact_ageing)
    # the same contact age under the logarithmic law holds more (ln(1 + x) > 1 - exp(-x) >= 1 - exp(-x^2) for x <= 1)
    log = q.replace(ageing_law="logarithmic")
    assert bit.static_friction_coefficient(log, 0.4) > bit.static_friction_coefficient(q, 0.4)
    assert bit.static_friction_coefficient(q, 1e6) == pytest.approx(q.mu_sb + q.contact_ageing, rel=1e-12)


def test_the_delayed_memory_hardly_grows_in_a_short_stick_and_catches_up_in_a_long_one():
    """At a tenth of theta_c the delayed law holds a tenth of the saturating one's gain; both level off at b."""
    sat, delayed = FIELD, FIELD.replace(ageing_law="delayed")
    short, long = 0.1 * FIELD.ageing_time, 5.0 * FIELD.ageing_time
    assert bit.ageing_factor(delayed, short) == pytest.approx(1.0 - math.exp(-0.01), rel=1e-12)
    assert bit.ageing_factor(delayed, short) < 0.11 * bit.ageing_factor(sat, short)
    assert bit.ageing_factor(delayed, long) > bit.ageing_factor(sat, long) > 0.99
    # its slope is 0 at a fresh contact and the derivative of the factor elsewhere
    assert bit.ageing_slope(delayed, 0.0) == 0.0
    h = 1e-6
    for theta in (0.1, 0.35, 1.2):
        fd = (bit.ageing_factor(delayed, theta + h) - bit.ageing_factor(delayed, theta - h)) / (2 * h)
        assert bit.ageing_slope(delayed, theta) == pytest.approx(fd, rel=1e-6)


@pytest.mark.parametrize("mode", [K.STICK, K.SLIP])
@pytest.mark.parametrize("ageing_law", sorted(GROWTH))
def test_jacobian_matches_finite_differences(mode, ageing_law):
    q = FIELD.replace(wob_exponent=0.7, wob_reference=2.5e4, wob_torque_gain=0.5, ageing_law=ageing_law)
    p, ctrl = pack(q), controls(q)
    rng = np.random.default_rng(5)
    z = rng.normal(size=IDX.dim) * 0.1
    z[IDX.bit_speed] = 0.0 if mode == K.STICK else 1.3
    z[IDX.twist(-1)] = -3.0
    z[IDX.contact_age] = 0.4
    jac = np.zeros((IDX.dim, IDX.dim))
    K.jacobian(z, mode, p, ctrl, jac)
    np.testing.assert_allclose(jac, field_jacobian(z, mode, p, ctrl), rtol=1e-5, atol=1e-6)


@pytest.mark.parametrize("ageing_law", sorted(GROWTH))
def test_steady_sliding_memory_is_b_times_the_factor_at_the_steady_age(ageing_law):
    q = FIELD.replace(ageing_law=ageing_law)
    for w in (0.3, 2.0, 10.0):
        theta = q.memory_slip / w
        by_hand = q.R_b * q.wob * q.contact_ageing * GROWTH[ageing_law](theta / q.ageing_time)
        assert K.steady_memory_torque(w, pack(q), q.wob) == pytest.approx(by_hand, rel=1e-12)
        assert bit.steady_memory_coefficient(q, w) * q.R_b * q.wob == pytest.approx(by_hand, rel=1e-12)
