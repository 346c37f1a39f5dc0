"""A memory that saturates (ageing_law='saturating'): against SciPy, hand-derived bounds and finite differences."""

import math

import numpy as np
import pytest

from drill_env.dynamics import bit
from drill_env.dynamics import kernels as K
from drill_env.dynamics.model import StateIndex, controls, pack, simulate
from drill_env.dynamics.scipy_reference import simulate_reference
from drill_env.params import preset
from tests.dynamics.finite_differences import field_jacobian

# the contact's strength rises by 1 % of the load within a few 0.5 s of contact, then levels off
SATURATING = {"contact_ageing": 0.01, "ageing_time": 0.5, "memory_slip": 0.5, "ageing_law": "saturating"}
FIELD = preset("field").replace(**SATURATING)
IDX = StateIndex(4)


@pytest.fixture(scope="module")
def run():
    return simulate(FIELD, 150.0, time_step=0.01)


def _sticks(traj):
    ev = traj.events
    return [(a, b) for a, b in zip(ev, ev[1:]) if a.kind == "slip->stick" and b.kind == "stick->slip"]


def test_switches_and_contact_age_match_scipy(run):
    ref = simulate_reference(FIELD, 150.0, rtol=1e-11, atol=1e-11)
    assert [e.kind for e in run.events] == ref.event_kind and len(ref.event_t) > 20
    np.testing.assert_allclose([e.t for e in run.events], ref.event_t, rtol=1e-5)
    assert run.states[-1, IDX.contact_age] == pytest.approx(ref.final_state[7], rel=1e-5)


def test_the_aged_break_away_is_the_saturating_law_and_never_more_than_mu_s_plus_b(run):
    q, load = FIELD, FIELD.R_b * FIELD.wob
    found = _sticks(run)
    assert len(found) > 5
    for _, leave in found:
        theta = leave.state[IDX.contact_age]
        torque = K.reaction_torque(leave.state, pack(q))
        by_hand = load * (q.mu_sb + q.contact_ageing * (1.0 - math.exp(-theta / q.ageing_time)))
        assert torque == pytest.approx(by_hand, rel=1e-7)
        assert load * q.mu_sb < torque < load * (q.mu_sb + q.contact_ageing)
    # the same contact age under the logarithmic law holds more (ln(1 + x) > 1 - exp(-x))
    log = q.replace(ageing_law="logarithmic")
    assert bit.static_friction_coefficient(log, 2.0) > bit.static_friction_coefficient(q, 2.0)
    assert bit.static_friction_coefficient(q, 1e6) == pytest.approx(q.mu_sb + q.contact_ageing, rel=1e-12)


@pytest.mark.parametrize("mode", [K.STICK, K.SLIP])
def test_jacobian_matches_finite_differences(mode):
    q = FIELD.replace(wob_exponent=0.7, wob_reference=2.5e4, wob_torque_gain=0.5)
    p, ctrl = pack(q), controls(q)
    rng = np.random.default_rng(5)
    z = rng.normal(size=IDX.dim) * 0.1
    z[IDX.bit_speed] = 0.0 if mode == K.STICK else 1.3
    z[IDX.twist(-1)] = -3.0
    z[IDX.contact_age] = 0.4
    jac = np.zeros((IDX.dim, IDX.dim))
    K.jacobian(z, mode, p, ctrl, jac)
    np.testing.assert_allclose(jac, field_jacobian(z, mode, p, ctrl), rtol=1e-5, atol=1e-6)


def test_steady_sliding_memory_is_b_times_the_saturating_factor_at_the_steady_age():
    q = FIELD
    for w in (0.3, 2.0, 10.0):
        theta = q.memory_slip / w
        by_hand = q.R_b * q.wob * q.contact_ageing * (1.0 - math.exp(-theta / q.ageing_time))
        assert K.steady_memory_torque(w, pack(q), q.wob) == pytest.approx(by_hand, rel=1e-12)
        assert bit.steady_memory_coefficient(q, w) * q.R_b * q.wob == pytest.approx(by_hand, rel=1e-12)
