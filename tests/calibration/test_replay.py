"""Replay against an independent reference: SciPy's solve_ivp with events on the driven bit."""

import numpy as np
import pytest

from drill_env.calibration.record import load_record
from drill_env.calibration.replay import replay
from drill_env.calibration.scipy_replay import scipy_replay
from drill_env.dynamics import bit
from drill_env.params import preset

DT = 1e-3


@pytest.mark.parametrize(
    ("model", "wob"),
    [
        ("rig-calibrated", 560.0),
        ("rig-calibrated", 700.0),
        ("rig-calibrated-memory", 620.0),
        ("rig-calibrated:saturating", 620.0),
        ("rig-calibrated:delayed", 620.0),
        ("rig-calibrated:power", 620.0),
    ],
)
def test_replay_matches_solve_ivp_with_events(model, wob):
    """The kernel's replay (a WOB law; friction with memory, logarithmic, saturating, delayed, power) against SciPy."""
    name, _, law = model.partition(":")
    q = preset(name)
    if law:  # a memory that levels off at b = 0.05 within a few 20 ms of contact
        q = q.replace(ageing_law=law, contact_ageing=0.05, ageing_time=0.02, memory_slip=0.4, ageing_exponent=0.4)
    t = np.arange(0.0, 3.0, DT)
    top = 8.0 + 5.0 * np.sin(2 * np.pi * 2.6 * t)
    wobs = wob * (1.0 + 0.05 * np.sin(2 * np.pi * 2.6 * t + 1.0))  # the WOB swings with the cycle too
    start = (8.0, q.R_b * wobs[0] * bit.friction_coefficient(q, 8.0))
    ref = scipy_replay(q, t, top, wobs, start)
    res = replay(q, top, wobs, DT, start)
    stuck = ref == 0.0
    assert 0.02 < stuck.mean() < 0.6  # the driven bit sticks and slips
    assert np.max(np.abs(res.bit_speed - ref)) < 0.02 * np.max(ref)
    assert np.mean(res.mode == 0) == pytest.approx(stuck.mean(), abs=0.005)


def test_a_batch_of_unlike_sets_is_their_single_replays_bit_for_bit(shipped):
    """Rows reordered so the threads' shares cost alike still give each set its own replay, in its place."""
    from drill_env.calibration.replay import balanced_order, replay, replay_batch, replay_substeps

    rec = shipped.window(0.0, 2.0)
    base = preset("rig-calibrated-memory")
    # inertias a factor 10 apart: 2 to 20 substeps a sample, the spread of a posterior's walkers
    sets = [base.replace(J_b=base.J_b * f) for f in (0.25, 1.0, 3.0, 0.5, 0.3, 2.0, 1.5)]
    cost = np.array([replay_substeps(q, rec.dt) for q in sets])
    assert cost.max() >= 3 * cost.min()
    start = (float(rec.bit_speed[0]), float(rec.bit_torque[0]))
    batch = replay_batch(sets, rec.top_speed, rec.wob, rec.dt, start)
    for i, q in enumerate(sets):
        one = replay(q, rec.top_speed, rec.wob, rec.dt, start)
        assert np.array_equal(batch.bit_speed[i], one.bit_speed) and np.array_equal(batch.mode[i], one.mode)
        assert np.array_equal(batch.bit_torque[i], one.bit_torque)
    order = balanced_order(cost, 2)
    assert sorted(order) == list(range(len(sets)))
    first, second = cost[order[:4]].sum(), cost[order[4:]].sum()  # numba's shares: 4 rows, then 3
    assert abs(first - second) <= cost.max()


def test_a_stuck_bit_never_holds_more_than_its_break_away_torque():
    """A fold's fit that once re-stuck on the threshold and then wound the shaft up to 145 N m.

    The bit re-sticks within a substep; if the torque passes the break-away threshold in that
    step's remainder, the bit must break away at the next one. The bound is the largest
    threshold the record allows: its highest WOB and a contact as old as the record.
    """
    from drill_env.calibration.fit_data import prepare
    from drill_env.calibration.laws import apply_values, law_template
    from drill_env.calibration.record import shipped_record_path
    from drill_env.calibration.replay_fit import predict_replay
    from drill_env.calibration.rig_model import rig_template

    data = prepare(load_record(shipped_record_path("long")))
    law = "generalised-wob-ageing"
    values = {  # the 24-36 s fold's fit of this law (fitted on 0-24 s)
        "k_b": 2.0654631155350938, "c_b": 0.10298133834098072, "J_b": 0.00028986090927196726,
        "mu_sb": 0.25183573870708365, "mu_ratio": 0.0013925349323333151, "lambda_b": 0.05651349814861573,
        "stribeck_exponent": 1.2604083545977571, "wob_exponent": 0.45881803373003593,
        "contact_ageing": 0.04440054811920177, "ageing_time": 0.0034179520373596958,
        "memory_slip": 0.4872458661630694,
    }  # fmt: skip
    q = apply_values(law_template(rig_template(), law, data.wob), law, values)
    pred = predict_replay(q, data)
    age = len(data.t) * data.dt
    bound = (
        q.R_b * bit.bit_load(q, float(np.max(data.wob))) * (q.mu_sb + q.contact_ageing * np.log1p(age / q.ageing_time))
    )
    assert bound < 6.0
    assert np.max(np.abs(pred["bit_torque"])) <= bound
    stuck = pred["bit_speed"] == 0.0
    assert 0.05 < stuck.mean() < 0.5  # it sticks and slips to the record's end
    assert not stuck[-2000:].all()
