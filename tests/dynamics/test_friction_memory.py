"""Friction with memory (contact ageing): against SciPy, hand-derived facts, the continuation and the envs."""

import math

import numpy as np
import pytest
from scipy.optimize import brentq, minimize_scalar

from drill_env.dynamics import bit
from drill_env.dynamics import kernels as K
from drill_env.dynamics.model import StateIndex, controls, equilibrium_state, pack, simulate
from drill_env.dynamics.scipy_reference import simulate_reference
from drill_env.params import preset
from tests.dynamics.references import assert_cycles_repeat_with_their_period

# a field string whose sticks age the contact: 1 % more friction per e-fold of contact age
AGEING = {"contact_ageing": 0.01, "ageing_time": 0.5, "memory_slip": 0.5}
FIELD = preset("field").replace(**AGEING)
IDX = StateIndex(4)


def sticks(traj):
    """(entry event, break-away event) of every complete stick."""
    ev = traj.events
    return [(a, b) for a, b in zip(ev, ev[1:]) if a.kind == "slip->stick" and b.kind == "stick->slip"]


@pytest.fixture(scope="module")
def run():
    return simulate(FIELD, 150.0, time_step=0.01)


def test_switches_and_contact_age_match_scipy(run):
    ref = simulate_reference(FIELD, 150.0, rtol=1e-11, atol=1e-11)
    assert [e.kind for e in run.events] == ref.event_kind and len(ref.event_t) > 20
    np.testing.assert_allclose([e.t for e in run.events], ref.event_t, rtol=1e-5)
    np.testing.assert_allclose(run.states[-1, :7], ref.final_state[:7], rtol=1e-4, atol=1e-6)
    assert run.states[-1, IDX.contact_age] == pytest.approx(ref.final_state[7], rel=1e-5)


def test_a_stick_ages_the_contact_by_its_duration_and_breaks_at_the_aged_torque(run):
    q, load = FIELD, FIELD.R_b * FIELD.wob
    for enter, leave in sticks(run):
        aged = leave.state[IDX.contact_age] - enter.state[IDX.contact_age]
        assert aged == pytest.approx(leave.t - enter.t, rel=1e-9)
        torque = K.reaction_torque(leave.state, pack(q))
        assert torque == pytest.approx(
            load * bit.static_friction_coefficient(q, leave.state[IDX.contact_age]), rel=1e-7
        )
        assert torque > load * q.mu_sb * (1 + 1e-3)  # more than a fresh contact holds


def test_ageing_lengthens_the_sticks():
    durations = []
    for b in (0.0, 0.005, 0.01):
        traj = simulate(preset("field").replace(**{**AGEING, "contact_ageing": b}), 150.0, time_step=0.01)
        durations.append(np.mean([leave.t - enter.t for enter, leave in sticks(traj)[-4:]]))
    assert durations[0] < durations[1] < durations[2], durations


def test_a_memoryless_law_ignores_its_memory_fields():
    plain = simulate(preset("field"), 60.0, time_step=0.01)
    other = simulate(preset("field").replace(ageing_time=3.0, memory_slip=0.01), 60.0, time_step=0.01)
    np.testing.assert_array_equal(plain.states, other.states)
    assert np.all(plain.states[:, IDX.contact_age] == 0.0)


@pytest.mark.parametrize("drive", ["torque", "dc_motor"])
def test_steady_sliding_holds_the_contact_age_at_slip_distance_over_speed(drive):
    from drill_env.dynamics.equilibria import constant_rotation_speed

    q = FIELD.replace(drive=drive)
    w = constant_rotation_speed(q, 2.0e4)
    z = equilibrium_state(q, w, 2.0e4)
    assert z[IDX.contact_age] == pytest.approx(q.memory_slip / w)
    dz = np.empty(IDX.dim)
    K.vector_field(z, K.SLIP, pack(q), controls(q, wob=2.0e4), dz)
    dz[IDX.table_angle] -= w
    assert np.abs(dz).max() < 1e-9
    # by hand: u = (c_rt + c_rb) w + R_b W (mu(w) + b ln(1 + D_c / (theta_c w)))
    if drive == "torque":
        mu = q.mu_cb + (q.mu_sb - q.mu_cb) * math.exp(-q.lambda_b * w) + 0.01 * math.log(1 + 0.5 / (0.5 * w))
        assert q.torque == pytest.approx((q.c_rt + q.c_rb) * w + q.R_b * 2.0e4 * mu, rel=1e-12)


@pytest.fixture(scope="module")
def diagram():
    from drill_env.continuation import compute_diagram

    return compute_diagram(FIELD, "wob", 0.0, 40000.0)


def wob_on_branch(speed):
    """Hand-derived slip equilibria with the steady memory term, solved for the WOB."""
    q = FIELD
    mu = q.mu_cb + (q.mu_sb - q.mu_cb) * math.exp(-q.lambda_b * speed)
    mu += q.contact_ageing * math.log1p(q.memory_slip / (q.ageing_time * speed))
    return (q.torque - (q.c_rt + q.c_rb) * speed) / (q.R_b * mu)


def test_continuation_with_memory_finds_the_fold_and_the_hopf_of_the_hand_derived_branch(diagram):
    from drill_env.continuation import ContinuationSystem

    labels = [s.label for s in diagram.special_points]
    # F2: the stick-slip cycles, breaking away at the aged contact's torque, fold just
    # below F1 (their stable side is the simulated cycle: see the rig's test below)
    assert labels[:5] == ["BEB", "GR-SL", "H", "F2", "F1"]
    # GR-SL, where the stick-slip cycles begin, is where the cycles without sticking graze
    (gr,) = diagram.special("GR-SL")
    smooth = next(b for b in diagram.branches if b.kind == "periodic-smooth")
    assert gr.value == pytest.approx(smooth.values().min(), rel=1e-6)
    (f1,) = diagram.special("F1")
    res = minimize_scalar(lambda w: -wob_on_branch(w), bounds=(0.1, 3.0), method="bounded", options={"xatol": 1e-10})
    assert f1.value == pytest.approx(-res.fun, rel=1e-9)
    # Hopf: where the largest real part of the slip Jacobian at the equilibria crosses 0
    # (brute force along the upper branch; the contact age is part of the linearisation)
    system = ContinuationSystem(FIELD, "wob")
    assert system.dim == 8 and system.contact_age == 7

    def growth(wob):
        from drill_env.dynamics.equilibria import constant_rotation_speed

        q = FIELD.replace(wob=wob)
        x = system.reduce(equilibrium_state(q, constant_rotation_speed(q), wob))
        return np.linalg.eigvals(system.jac(x, wob)).real.max()

    (h,) = diagram.special("H")
    assert h.value == pytest.approx(brentq(growth, 25000.0, f1.value - 1.0, xtol=1e-6), rel=1e-6)
    # the memory moves the Hopf point: a memoryless string's is at another WOB
    assert abs(h.value - 29931.3) > 100.0


def test_stick_slip_cycles_with_memory_are_the_simulated_ones_and_end_where_the_stick_never_ends():
    """The cycles break away at the aged contact's torque; past the branch's end the bit stalls."""
    from drill_env.continuation import ContinuationSystem
    from drill_env.continuation.cycles import stick_slip_cycles, stick_slip_guess_from_simulation

    q = preset("rig-calibrated-memory")
    system = ContinuationSystem(q, "wob")
    guess = stick_slip_guess_from_simulation(system, 700.0, t_end=20.0)
    ss = stick_slip_cycles(system, guess, 700.0, +1.0, (0.0, 1000.0))
    assert_cycles_repeat_with_their_period(q, ss, (700.0, 760.0, 820.0))
    assert "break-away turned tangential" in ss.branch.stop_reason
    end = ss.branch.points[-1]
    x0 = system.full(ss.start_state(end.u))  # the last cycle's break-away state
    # just below the end the string goes on stick-slipping; just above it the bit stays stuck
    below = simulate(q, 10.0, wob=ss.value(end) - 2.0, initial=x0)
    above = simulate(q, 10.0, wob=ss.value(end) + 2.0, initial=x0)
    assert sum(e.kind == "slip->stick" for e in below.events) > 10
    assert not above.events and above.bit_speed.max() == 0.0


def test_the_memory_rigs_stick_slip_cycles_begin_where_its_smooth_cycles_graze():
    """GR-SL of the rig with memory: where the cycles without sticking touch bit speed 0, just above F2.

    The contact age's rate holds ``|w|``; in slip it is taken with the mode's sign, so the
    flow stays smooth through ``w = 0`` and Newton converges on the grazing orbit (with the
    kink it oscillated about 639.830 N and never converged).
    """
    from drill_env.continuation import compute_diagram

    d = compute_diagram(preset("rig-calibrated-memory"), "wob", 0.0, 1000.0)
    (gr,) = d.special("GR-SL")
    (f2,) = d.special("F2")
    smooth = next(b for b in d.branches if b.kind == "periodic-smooth")
    assert gr.value == pytest.approx(smooth.values().min(), rel=1e-6)
    assert 0.0 < gr.value - f2.value < 1.0  # the fold of the stick-slip cycles lies just below
    ss = next(b for b in d.branches if b.kind == "periodic-stick-slip")
    assert "grazing-sliding" in ss.stop_reason and "break-away turned tangential" in ss.stop_reason


def test_both_rig_envs_run_friction_with_memory():
    import gymnasium as gym
    from gymnasium.utils.env_checker import check_env

    import drill_env  # noqa: F401  (registers the envs)

    overrides = {"contact_ageing": 0.02, "ageing_time": 0.05, "memory_slip": 0.05}
    for env_id in ("drill_env/DrillRig-v0", "drill_env/DrillString-v0"):
        env = gym.make(env_id, overrides=overrides, observer=True, surface_only=True)
        check_env(env.unwrapped, skip_render_check=True)
        env.reset(seed=0)
        for _ in range(20):
            _, _, term, trunc, _ = env.step(env.action_space.sample())
            if term or trunc:
                break
        age = env.unwrapped.batch.states[0, env.unwrapped.batch.index.contact_age]
        assert np.isfinite(age) and age >= 0.0


def test_the_stability_map_of_the_memory_rig_knows_its_stall_as_permanent_sticking(tmp_path):
    """Past F1 at low voltage the memory rig stalls: the map calls it permanent sticking, as the grid does.

    A fresh contact there breaks away below the motor's stall torque, so the resting
    string is no sticking equilibrium; the contact that keeps ageing holds it all the same.
    """
    import json

    from drill_env.cli import main

    q = preset("rig-calibrated-memory")
    wob, volts = 900.0, 5.25
    stall = q.gear_ratio * q.torque_constant * volts / q.armature_resistance
    assert q.R_b * bit.bit_load(q, wob) * q.mu_sb < stall  # a fresh contact cannot hold it
    out = tmp_path / "map.json"
    box = ["--x", "wob", "--from", "800", "--to", "1000", "--y", "voltage", "--from2", "5.0", "--to2", "5.5"]
    assert (
        main(
            ["stability-map", "--preset", "rig-calibrated-memory", *box, "--check", "4", "--json", str(out), "--quiet"]
        )
        == 0
    )
    doc = json.loads(out.read_text())
    assert [(r["attractors"], round(r["area_fraction"], 6)) for r in doc["regions"]] == [("S3", 1.0)]
    assert doc["grid_check"]["agreement"] == 1.0  # every start ends stuck, the rest start included
