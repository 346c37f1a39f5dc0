"""Integration with located switches: against SciPy, convergence order, no chatter, batches."""

import numpy as np
import pytest

from drill_env.dynamics import kernels as K
from drill_env.dynamics.analysis import summarize
from drill_env.dynamics.model import StateIndex, initial_state, pack, simulate, simulate_batch
from drill_env.dynamics.scipy_reference import settled_period, simulate_reference
from drill_env.params import preset

T_END = 300.0


@pytest.fixture(scope="module")
def field():
    return preset("field")


@pytest.fixture(scope="module")
def reference(field):
    return simulate_reference(field, T_END, rtol=1e-11, atol=1e-11)


def test_event_times_and_period_match_scipy(field, reference):
    traj = simulate(field, T_END, time_step=0.01)
    ours = np.array([e.t for e in traj.events])
    assert [e.kind for e in traj.events] == reference.event_kind
    assert len(ours) > 60  # a real stick-slip run, not a trivial one
    np.testing.assert_allclose(ours, reference.event_t, rtol=1e-4)
    period_ref = settled_period(reference.event_t, reference.event_kind, T_END / 2)
    assert summarize(traj)["period_s"] == pytest.approx(period_ref, rel=1e-4)
    np.testing.assert_allclose(traj.states[-1, :7], reference.final_state, rtol=1e-4, atol=1e-6)


def test_switch_times_converge_at_fourth_order(field, reference):
    errors = []
    for h in (0.04, 0.02, 0.01):
        traj = simulate(field, 60.0, time_step=h)
        ours = np.array([e.t for e in traj.events])
        errors.append(np.abs(ours - reference.event_t[: len(ours)]).max())
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all(orders > 3.6), orders


def test_stick_slip_cycle_has_two_clean_switches_per_period(field):
    traj = simulate(field, T_END, time_step=0.01)
    kinds = [e.kind for e in traj.events]
    # strictly alternating, never a switch straight back (chatter)
    assert all(a != b for a, b in zip(kinds, kinds[1:]))
    gaps = np.diff([e.t for e in traj.events])
    assert gaps.min() > 1.0
    # the bit never runs backwards under the paper's law, and is exactly at rest when stuck
    assert traj.bit_speed.min() >= 0.0
    assert np.all(traj.bit_speed[traj.mode == K.STICK] == 0.0)
    for e in traj.events_of("slip->stick"):
        assert e.state[StateIndex(4).bit_speed] == 0.0


def test_stuck_time_accounts_for_located_switches(field):
    traj = simulate(field, T_END, time_step=0.01)
    ev = traj.events
    exact = sum(b.t - a.t for a, b in zip(ev, ev[1:]) if a.kind == "slip->stick")
    exact += ev[0].t  # stuck from rest until the first break-away
    if ev[-1].kind == "slip->stick":
        exact += T_END - ev[-1].t
    assert traj.stuck_time.sum() == pytest.approx(exact, rel=1e-12)


def test_low_wob_settles_to_constant_rotation(field):
    traj = simulate(field, T_END, wob=1.0e4, time_step=0.02)
    s = summarize(traj)
    assert s["stick_slip"] is False and s["period_s"] is None and s["stick_fraction"] == 0.0
    assert s["ssi"] < 1e-3


def test_high_wob_sticks_for_good(field):
    traj = simulate(field, 100.0, wob=8.0e4, time_step=0.02)
    s = summarize(traj)
    assert s["stick_fraction"] == 1.0 and s["mean_bit_speed"] == 0.0 and s["ssi"] is None
    assert traj.events == []


def test_batch_equals_single_runs_bit_for_bit(field):
    wobs = [1.5e4, 3.0e4, 4.5e4]
    plist = [field.replace(wob=w) for w in wobs]
    z0 = np.tile(initial_state(field), (3, 1))
    states, modes, stats = simulate_batch(plist, z0, 50.0)
    for i, q in enumerate(plist):
        traj = simulate(q, 50.0)
        np.testing.assert_array_equal(states[i], traj.states[-1])
        assert modes[i] == traj.mode[-1]
        assert stats[i, 0] == pytest.approx(traj.stuck_time.sum(), rel=1e-12)
        assert stats[i, 2] == len(traj.events)


def test_batch_in_pieces_equals_one_call(field):
    z0 = np.tile(initial_state(field), (2, 1))
    whole, m_whole, _ = simulate_batch(field, z0, 40.0)
    part, m_part, _ = simulate_batch(field, z0, 20.0)
    part, m_part, _ = simulate_batch(field, part, 20.0, modes=m_part)
    np.testing.assert_allclose(part, whole, rtol=1e-12, atol=1e-12)
    np.testing.assert_array_equal(m_part, m_whole)


def test_lowering_wob_releases_a_stuck_bit_at_once(field):
    # stuck, with reaction torque building: cut the WOB below the break-away level
    z = initial_state(field)
    stuck, modes, _ = simulate_batch(field.replace(wob=8e4), z[None, :], 10.0)
    assert modes[0] == K.STICK
    t_r = K.reaction_torque(stuck[0], pack(field))
    low_wob = 0.5 * t_r / (field.mu_sb * field.R_b)
    _, modes, stats = simulate_batch(field.replace(wob=low_wob), stuck, 0.02, modes=modes)
    assert modes[0] == K.SLIP and stats[0, 0] == 0.0


def test_n_pipe_chain_runs_and_converges(field):
    q = field.replace(n_pipe=4, k_p=4 * 700.0, J_p=2800.0 / 4)
    a = simulate(q, 100.0, time_step=0.01)
    b = simulate(q, 100.0, time_step=0.005)
    ta = np.array([e.t for e in a.events])
    tb = np.array([e.t for e in b.events])
    assert len(ta) == len(tb) > 4
    np.testing.assert_allclose(ta, tb, rtol=1e-6)


def test_karnopp_law_runs_backwards_under_reversed_drive(field):
    q = field.replace(bit_law="karnopp", velocity_band=1e-3)
    traj = simulate(q, 200.0, command=-3200.0, time_step=0.01)
    assert traj.bit_speed[-500:].mean() < -0.1
    assert {e.to_mode for e in traj.events} >= {"band-", "slip-"}


def test_karnopp_law_with_thin_band_follows_the_paper(field):
    paper = simulate(field, 100.0, time_step=0.01)
    karnopp = simulate(field.replace(bit_law="karnopp", velocity_band=1e-6), 100.0, time_step=0.01)
    t_p = [e.t for e in paper.events_of("slip->stick")]
    t_k = [e.t for e in karnopp.events if e.to_mode == "stick"]
    assert len(t_p) == len(t_k)
    np.testing.assert_allclose(t_k, t_p, rtol=1e-3)


def test_plain_python_kernels_match_the_compiled_ones(field):
    """NUMBA_DISABLE_JIT=1 (coverage, debugging) runs the same kernels to the same numbers."""
    import json
    import os
    import subprocess
    import sys

    code = (
        "import json; from drill_env import preset, simulate; "
        "t = simulate(preset('field'), 30.0, time_step=0.05); "
        "print(json.dumps([[e.t for e in t.events], t.states[-1].tolist()]))"
    )
    env = {**os.environ, "NUMBA_DISABLE_JIT": "1"}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    events, final = json.loads(out.stdout)
    traj = simulate(field, 30.0, time_step=0.05)
    np.testing.assert_allclose(events, [e.t for e in traj.events], rtol=1e-12)
    np.testing.assert_allclose(final, traj.states[-1], rtol=1e-10, atol=1e-12)


@pytest.mark.parametrize("delta", [2.0, 1.5])
def test_generalised_stribeck_law_matches_scipy(field, delta):
    # the Gaussian (delta 2) and an intermediate exponent: switch times against solve_ivp
    q = field.replace(stribeck_exponent=delta)
    ref = simulate_reference(q, 120.0, rtol=1e-11, atol=1e-11)
    traj = simulate(q, 120.0, time_step=0.01)
    assert [e.kind for e in traj.events] == ref.event_kind and len(ref.event_t) > 10
    np.testing.assert_allclose([e.t for e in traj.events], ref.event_t, rtol=1e-4)


def test_wob_power_law_matches_scipy(field):
    # a torque on bit that grows slower than the WOB: switch times against solve_ivp
    q = field.replace(wob_exponent=0.7, wob_reference=2.5e4)
    ref = simulate_reference(q, 120.0, rtol=1e-11, atol=1e-11)
    traj = simulate(q, 120.0, time_step=0.01)
    assert [e.kind for e in traj.events] == ref.event_kind and len(ref.event_t) > 10
    np.testing.assert_allclose([e.t for e in traj.events], ref.event_t, rtol=1e-4)
