"""How the regular sticks' break-away grows with their age: the regression, and what free runs give."""

import numpy as np
import pytest

from drill_env.calibration.closed_loop import AGE_TOLERANCE, ClosedLoopObjective, closed_loop_run
from drill_env.calibration.fit_data import prepare
from drill_env.calibration.metrics import AGE_MIN_STICKS, BREAKAWAY_FILTER_HZ, breakaway, breakaway_age, stick_rows
from drill_env.calibration.record import Record
from drill_env.calibration.signals import STICK_FILTER_HZ, lowpass
from drill_env.calibration.validation_report import _add_breakaway
from drill_env.params import preset


def _rows(durations, wobs, torques):
    n = len(durations)
    return np.column_stack([np.arange(n, dtype=float), durations, torques, wobs, wobs, durations])


def test_the_regression_reads_back_the_exponents_of_a_known_law():
    rng = np.random.default_rng(3)
    d = rng.uniform(0.03, 0.08, 60)
    w = rng.uniform(540.0, 650.0, 60)
    t = 0.01 * w**0.6 * d**0.2 * np.exp(0.01 * rng.standard_normal(60))
    got = breakaway_age(_rows(d, w, t))
    assert got["age_exponent"] == pytest.approx(0.2, abs=0.03)
    assert got["wob_exponent"] == pytest.approx(0.6, abs=0.05)
    assert 0.0 < got["age_exponent_se"] < 0.03 and got["count"] == 60
    # one WOB (a free run fed a held WOB): the WOB term is left out, the age's is the same
    held = breakaway_age(_rows(d, np.full(60, 600.0), 0.01 * 600.0**0.6 * d**0.2))
    assert held["wob_exponent"] is None and held["age_exponent"] == pytest.approx(0.2, abs=1e-9)
    # too few sticks, or no spread in their durations: no regression
    assert breakaway_age(_rows(d[: AGE_MIN_STICKS - 1], w[: AGE_MIN_STICKS - 1], t[: AGE_MIN_STICKS - 1])) is None
    assert breakaway_age(_rows(np.full(20, 0.05), w[:20], t[:20])) is None


def _free_run_rows(q, seconds=12.0):
    n = int(seconds * 1000)
    tt = np.arange(n) * 1e-3
    wob = 680.0 + 30.0 * np.sin(2 * np.pi * tt / 6.0)  # where both presets stick and slip
    run = closed_loop_run([q], n * 1e-3, wob[None, :], 1e-3, start=(8.0, 0.0, 3.0))
    fs = 1000.0
    rows = stick_rows(
        lowpass(run["bit_speed"][0], fs, STICK_FILTER_HZ),
        lowpass(run["bit_torque"][0], fs, BREAKAWAY_FILTER_HZ),
        lowpass(wob, fs, BREAKAWAY_FILTER_HZ),
        fs,
    )
    return rows, Record(tt, run["top_speed"][0], run["bit_speed"][0], run["bit_torque"][0], wob, source="free run")


@pytest.fixture(scope="module")
def memoryless():
    return (preset("rig-calibrated"), *_free_run_rows(preset("rig-calibrated")))


def test_a_memoryless_bit_breaks_away_at_its_wob_however_long_it_stuck(memoryless):
    _, rows, _ = memoryless
    got = breakaway_age(rows[rows[:, 1] < 0.5])
    assert got is not None and got["count"] >= 20
    # its threshold is the WOB's alone: a longer stick only began at a lower torque (what is
    # left is the 50 Hz filter's reading of the peak; the shipped record's is 0.17)
    assert abs(got["age_exponent"]) < 0.03


def test_a_memory_that_grows_through_the_stick_breaks_away_later_the_longer_it_stuck(memoryless):
    rows, _ = _free_run_rows(preset("rig-calibrated-memory"))
    got = breakaway_age(rows[rows[:, 1] < 0.5])
    plain = breakaway_age(memoryless[1][memoryless[1][:, 1] < 0.5])
    assert got is not None and got["age_exponent"] > plain["age_exponent"] + 2 * got["age_exponent_se"]


def test_validate_reports_the_growth_beside_the_wob_line(memoryless):
    _, _, rec = memoryless
    fs = 1000.0
    ba = breakaway(lowpass(rec.bit_speed, fs, STICK_FILTER_HZ), rec.bit_torque, rec.wob, fs)
    lines: list[str] = []
    _add_breakaway(lines, "measured", ba)
    age = ba["regular"]["age"]
    assert any(f"T_b ~ d^{age['age_exponent']:.3f}" in line for line in lines)


def test_the_age_statistic_is_one_more_term_of_the_free_runs_cost(memoryless):
    q, _, rec = memoryless
    data = prepare(rec)
    plain = ClosedLoopObjective(q, data, wob="measured", statistics="window")
    aged = ClosedLoopObjective(q, data, wob="measured", statistics="window+age")
    u = np.zeros((1, len(plain.free)))
    for i, p in enumerate(plain.free):  # the drive that made the record
        u[0, i] = p.to_u({"J_top": q.J_t + q.J_p + q.J_r, "motor_damping": 0.1725}[p.name])
    c_plain, c_aged = plain.window_costs(u), aged.window_costs(u)
    assert c_aged.shape == (1, c_plain.shape[1] + 1)
    np.testing.assert_allclose(c_aged[:, :-1], c_plain)
    # the model that made the record grows its break-away as the record does, within the tolerance
    assert c_aged[0, -1] < 1.0
    assert aged.age_target["age_exponent"] == pytest.approx(aged.age_cost([])["measured"]["age_exponent"])
    assert AGE_TOLERANCE > 0


def test_a_record_with_too_few_sticks_refuses_the_age_statistic():
    q = preset("rig-calibrated")
    n = 8000
    tt = np.arange(n) * 1e-3
    run = closed_loop_run([q], n * 1e-3, 400.0, 1e-3, start=(8.0, 8.0, 1.5))  # a low WOB: it turns, no stick
    rec = Record(tt, run["top_speed"][0], run["bit_speed"][0], run["bit_torque"][0], np.full(n, 400.0), source="x")
    with pytest.raises(ValueError, match="window\\+age"):
        ClosedLoopObjective(q, prepare(rec), wob="measured", statistics="window+age")


def test_a_cross_validation_with_the_age_statistic_reports_it_per_fold_and_counts_it(memoryless):
    from drill_env.calibration import free_run as FR

    q, _, rec = memoryless
    out = FR.closed_loop_cv(
        q, prepare(rec), ("drive",), folds=3, wob="measured", candidates=16, refine=1, statistics="window+age"
    )
    assert out["statistics"] == "window+age"
    entry = out["structures"]["drive"]
    for fold in entry["folds"]:
        assert fold["age"]["measured"]["count"] >= AGE_MIN_STICKS
        assert fold["age"]["cost"] >= 0.0
    ins = entry["in_sample"]
    assert ins["n"] == FR.STATISTICS_PER_WINDOW * 3 + 1  # the age exponent is one statistic more
    assert ins["chi2"] == pytest.approx(sum(w["cost"] for w in ins["windows"]) + ins["age"]["cost"])
    lines = FR.report_lines(out)
    assert sum("break-away ~ d^e" in line for line in lines) == 4  # three folds and the whole record
    with pytest.raises(ValueError, match="statistics"):
        FR.closed_loop_cv(q, prepare(rec), ("drive",), statistics="moments")
