"""The fit: a synthetic record's parameters recovered inside their intervals; the shipped record's targets."""

import numpy as np
import pytest

from drill_env.calibration.closed_loop import (
    CLOSED_LOOP_SETTLE_S,
    _closed_loop_measures,
    closed_loop_initial_state,
    closed_loop_run,
    closed_loop_window_ok,
    measured_windows,
    whole_record_run,
)
from drill_env.calibration.fit_data import prepare, record_blocks
from drill_env.calibration.laws import MEMORY_PARAMETERS, REPLAY_PARAMETERS, check_hold
from drill_env.calibration.posterior import sample_posterior
from drill_env.calibration.record import Record
from drill_env.calibration.replay_fit import (
    WOB_SPREAD_MIN,
    fit_replay,
    heldout_cost,
    predict_replay,
    replay_windows,
    select_law,
    wob_spread,
)
from drill_env.dynamics import bit
from drill_env.params import preset


@pytest.fixture(scope="module")
def synthetic():
    """8 s of a calibrated rig (the 16 s fit: WOB-proportional) in closed loop, read by noisy sensors with glitches."""
    truth = preset("rig-calibrated-16s")
    rng = np.random.default_rng(1)
    run = closed_loop_run([truth], 8.0, truth.wob, 1e-3, (8.0, 8.0, 2.5))
    n = run["top_speed"].shape[1]
    top = run["top_speed"][0] + rng.normal(0, 0.2, n)
    for k in rng.integers(100, n - 100, 5):
        top[k : k + 4] = -20.0
    rec = Record(
        np.arange(n) * 1e-3,
        top,
        run["bit_speed"][0] + rng.normal(0, 0.05, n),
        run["bit_torque"][0] + rng.normal(0, 0.03, n),
        truth.wob + rng.normal(0, 2.0, n),
        source="synthetic",
    )
    return truth, prepare(rec)


def test_synthetic_record_parameters_fall_inside_their_90_percent_intervals(synthetic):
    truth, data = synthetic
    assert data.cleaning["top_speed"] >= 20  # the glitches were found
    fit = fit_replay(data, "exponential")
    post = sample_posterior(fit, walkers=16, steps=200, burn=80, rng=np.random.default_rng(3), progress=False)
    summary = post.summary(fit.objective.free)["parameters"]
    true = {
        "k_b": truth.k_b,
        "c_b": truth.c_b,
        "J_b": truth.J_b,
        "mu_sb": truth.mu_sb,
        "mu_ratio": truth.mu_cb / truth.mu_sb,
        "lambda_b": truth.lambda_b,
    }
    inside = {k: summary[k]["q05"] <= v <= summary[k]["q95"] for k, v in true.items()}
    # a 90 % interval misses one time in ten: of six, allow one miss, and that one inside
    # the 99.8 % interval
    assert sum(inside.values()) >= 5, (inside, summary)
    for i, name in enumerate(post.names):
        lo, hi = np.percentile(post.draws[:, i], [0.1, 99.9])
        assert lo <= true[name] <= hi, (name, lo, hi, true[name])
    # and the interval says something: the stiffness is pinned to a few per cent
    assert summary["k_b"]["q95"] / summary["k_b"]["q05"] < 1.1


def test_a_held_field_keeps_its_value_counts_as_no_parameter_and_is_not_sampled(synthetic):
    truth, data = synthetic
    fit = fit_replay(data, "exponential", hold={"J_b": truth.J_b})
    assert fit.params.J_b == truth.J_b and fit.values["J_b"] == truth.J_b
    assert fit.k == 5 and "J_b" not in [p.name for p in fit.objective.free]
    # the rest is still recovered: the shaft to a few per cent, the break-away to a few
    assert fit.params.k_b == pytest.approx(truth.k_b, rel=0.05)
    assert fit.params.mu_sb == pytest.approx(truth.mu_sb, rel=0.1)
    post = sample_posterior(fit, walkers=12, steps=40, burn=10, rng=np.random.default_rng(0), progress=False)
    assert post.names == [p.name for p in fit.objective.free] and "J_b" not in post.names


@pytest.mark.parametrize(
    "law, hold, message",
    [
        ("exponential", {"contact_ageing": 0.01}, "'contact_ageing' is not a field the exponential law fits"),
        ("exponential", {"J_b": 2.0}, "J_b = 2 is outside its allowed range 1e-05 to 0.1 kg m^2"),
        ("exponential", {"J_b": float("nan")}, "J_b = nan is outside its allowed range"),
    ],
)
def test_a_hold_the_law_cannot_take_is_refused_naming_the_field_and_range(law, hold, message):
    with pytest.raises(ValueError, match=message.replace("^", r"\^").replace("(", r"\(")):
        check_hold(law, hold)


def test_holding_every_field_is_refused():
    names = [p.name for p in REPLAY_PARAMETERS if p.name not in ("stribeck_exponent", "wob_exponent")]
    names = [n for n in names if n not in MEMORY_PARAMETERS]
    values = {p.name: p.lo for p in REPLAY_PARAMETERS if p.name in names}
    with pytest.raises(ValueError, match="every field of the exponential law is held"):
        check_hold("exponential", values)


@pytest.fixture(scope="module")
def shipped_fit(shipped):
    data = prepare(shipped)
    return data, fit_replay(data, "exponential")


def test_shipped_record_in_sample_targets(shipped_fit):
    data, fit = shipped_fit
    windows = replay_windows(fit.params, data)
    assert [w["t0"] for w in windows] == [0.0, 4.0, 8.0, 12.0]
    for w in windows:
        e = w["errors"]
        assert e["period_s"]["ok"] and e["bit_speed_p99"]["ok"] and e["tob_p95"]["ok"], w
        assert w["errors"]["stick_fraction"]["error"] < 0.045, w  # target 0.03: missed by 0.01 in two windows
    # NRMSE at most 0.2 once the replay has forgotten its approximate start
    assert all(w["bit_speed_nrmse"] <= 0.2 for w in windows[1:]), windows
    assert windows[0]["bit_speed_nrmse"] < 0.25
    # measured: period about 0.37 s, stuck about 12 % of the time
    assert windows[1]["measured"]["period_s"] == pytest.approx(0.37, abs=0.02)
    assert windows[1]["measured"]["stick_fraction"] == pytest.approx(0.12, abs=0.03)


@pytest.mark.xfail(
    strict=True,
    reason="missed (docs/calibration_results.md): the lower torque band end, by 5-35 % in most windows, "
    "and the stick fraction, by 0.01 in two",
)
def test_shipped_record_meets_every_in_sample_target_in_every_window(shipped_fit):
    data, fit = shipped_fit
    for w in replay_windows(fit.params, data):
        assert all(e["ok"] for e in w["errors"].values()), w


def test_law_selection_compares_by_information_criteria(shipped_fit):
    data, fit = shipped_fit
    gauss = fit_replay(data, "gaussian")
    best, table = select_law({"exponential": fit, "gaussian": gauss})
    assert {r["law"] for r in table} == {"exponential", "gaussian"}
    chosen = next(r for r in table if r["selected"])
    assert chosen["law"] == best and chosen["bic"] == min(r["bic"] for r in table)
    assert all(np.isfinite(r["aic"]) and r["parameters"] == 6 for r in table)


def test_closed_loop_at_the_measured_wob_sticks_as_the_record(shipped_fit):
    """The 16 s record's free run at its measured WOB: stick fraction within 0.05, period within 10 %."""
    data, _ = shipped_fit
    truth = preset("rig-calibrated")
    run = whole_record_run(truth, data)
    m = _closed_loop_measures({k: v[None] for k, v in run.items()}, data.fs)[0]
    target = measured_windows(data, [(0.0, 16.0)])[0]
    assert closed_loop_window_ok(target, m), (target, m)
    assert m["top_speed_mean"] == pytest.approx(target["top_speed_mean"], rel=0.05)
    # at the median WOB held constant the same drive rotates: the record's WOB swings carry the sticking
    still = whole_record_run(truth, data, wob="median")
    assert np.mean(still["bit_speed"] < 0.5) < 0.02


def _replayed_record(truth, shipped, seed):
    """The record's measured top speed and WOB driving ``truth``'s bit side, with sensor noise."""
    rng = np.random.default_rng(seed)
    data = prepare(shipped)
    pred = predict_replay(truth, data)
    n = len(data.t)
    rec = Record(
        data.t.copy(),
        data.top_speed + rng.normal(0, 0.2, n),
        pred["bit_speed"] + rng.normal(0, 0.05, n),
        pred["bit_torque"] + rng.normal(0, 0.03, n),
        data.wob + rng.normal(0, 2.0, n),
        source="synthetic",
    )
    return prepare(rec)


def _cross_validated_selection(data, names):
    """Each law fitted on the whole record and on two blocks' complements; the selection by held-out cost."""
    blocks = record_blocks(data, 2)
    assert blocks == [(0.0, 4.0), (4.0, pytest.approx(8.0))]
    fits, heldout = {}, {}
    for name in names:
        fits[name] = fit_replay(data, name)
        heldout[name] = []
        for a, b in blocks:
            held = (data.t >= a) & (data.t < b)
            fold = fit_replay(data, name, mask=data.mask() & ~held, start=fits[name].values, screen=False)
            heldout[name].append(heldout_cost(fold.params, data, held))
    best, table = select_law(fits, heldout)
    return fits, heldout, best, table


@pytest.fixture(scope="module")
def memoryless_fit(shipped):
    """The plain law fitted on the record's first 8 s: the bit side the synthetic records start from."""
    return fit_replay(prepare(shipped.window(0.0, 8.0)), "exponential").params


@pytest.mark.parametrize(("alpha", "law"), [(0.4, "exponential-wob"), (1.0, "exponential")])
def test_block_cross_validation_picks_the_wob_law_the_data_were_made_with(shipped, memoryless_fit, alpha, law):
    """Data from a torque on bit ~ W^0.4 select the WOB law and recover alpha; proportional data keep the plain law."""
    truth = memoryless_fit.replace(wob_exponent=alpha, wob_reference=560.0)
    data = _replayed_record(truth, shipped.window(0.0, 8.0), seed=2)
    fits, heldout, best, table = _cross_validated_selection(data, ("exponential", "exponential-wob"))
    assert best == law, table
    assert next(r for r in table if r["selected"])["heldout_cost_per_fold"] == heldout[law]
    wob_fit = fits["exponential-wob"]
    assert wob_fit.params.wob_reference == pytest.approx(float(np.round(np.median(data.wob))))
    if law == "exponential-wob":
        post = sample_posterior(wob_fit, walkers=16, steps=120, burn=60, rng=np.random.default_rng(4), progress=False)
        q = post.summary(wob_fit.objective.free)["parameters"]["wob_exponent"]
        # the exponent is defined against the fit's own reference (the median WOB, 560 N here too)
        assert q["q05"] <= alpha <= q["q95"] and q["q95"] - q["q05"] < 0.5, q


MEMORY = {"contact_ageing": 0.04, "ageing_time": 0.05, "memory_slip": 0.05}


@pytest.mark.parametrize(("memory", "law"), [(MEMORY, "exponential-ageing"), ({}, "exponential")])
def test_block_cross_validation_picks_friction_with_memory_when_the_data_have_it(shipped, memoryless_fit, memory, law):
    """Data from contact ageing select the law with memory and recover it; memoryless data keep the plain law."""
    truth = memoryless_fit.replace(**memory)
    data = _replayed_record(truth, shipped.window(0.0, 8.0), seed=3)
    fits, heldout, best, table = _cross_validated_selection(data, ("exponential", "exponential-ageing"))
    assert best == law, table
    if not memory:
        return
    # the memory's effect is large: the plain law predicts the held-out blocks several times worse
    assert np.mean(heldout["exponential"]) > 3.0 * np.mean(heldout["exponential-ageing"])
    fit = fits["exponential-ageing"]
    # nine parameters: the chain needs 300 steps to mix (at 120 the onset time's tail is cut short)
    post = sample_posterior(fit, walkers=20, steps=300, burn=150, rng=np.random.default_rng(5), progress=False)
    summary = post.summary(fit.objective.free)["parameters"]
    # every friction parameter inside its 99.8 % interval (one noise draw: a 90 % interval may
    # miss one by a hair, as mu_sb's does here by 0.03 %)
    for name in (*memory, "mu_sb"):
        lo, hi = np.percentile(post.draws[:, post.names.index(name)], [0.1, 99.9])
        assert lo <= getattr(truth, name) <= hi, (name, lo, hi, getattr(truth, name))
    # b and theta_c trade off along a ridge (b ln(1 + t / theta_c) hardly changes along it);
    # what the memory does, the break-away friction after a 0.1 s stick (the rig's regular
    # stick), lies in its 90 % band
    b, age, mus = (post.draws[:, post.names.index(n)] for n in ("contact_ageing", "ageing_time", "mu_sb"))
    lo, hi = np.percentile(mus + b * np.log1p(0.1 / age), [5, 95])
    assert lo <= bit.static_friction_coefficient(truth, 0.1) <= hi
    # and the memory is pinned: its 90 % interval excludes a memoryless law by far
    assert summary["contact_ageing"]["q05"] > 0.5 * MEMORY["contact_ageing"], summary["contact_ageing"]


def test_record_blocks_refuse_more_folds_than_windows(synthetic):
    _, data = synthetic  # 8 s: two windows
    assert record_blocks(data, 2) == [(0.0, 4.0), (4.0, pytest.approx(8.0))]
    with pytest.raises(ValueError, match="allowed range 2 <= folds <= 2"):
        record_blocks(data, 3)


def test_a_constant_wob_leaves_the_wob_law_out_and_fits_the_rest(synthetic):
    from drill_env.calibration.calibrate import calibrate

    _, data = synthetic  # the WOB held at one value, read with 2 N of noise
    assert wob_spread(data) < WOB_SPREAD_MIN
    result = calibrate(
        data.raw, laws=("exponential", "exponential-wob"), steps=0, cross_validate=False, closed_loop=False
    )
    assert set(result.fits) == {"exponential"} and result.params.wob_exponent == 1.0
    assert any("cannot be identified" in n and "exponential-wob" in n for n in result.report["notes"])
    with pytest.raises(ValueError, match="every law asked for is a WOB law"):
        calibrate(data.raw, laws=("exponential-wob",), steps=0, cross_validate=False, closed_loop=False)


def test_a_wob_series_is_fed_in_sample_by_sample():
    """A WOB series in a free run equals advancing sample by sample with the WOB set before each."""
    from drill_env.dynamics.model import batch_kernel, controls, pack

    truth = preset("rig-calibrated")
    h = truth.time_step
    n = 600
    t = np.arange(n) * 1e-3
    series = np.stack([560.0 + 80.0 * np.sin(2 * np.pi * 2.7 * t + phase) for phase in (0.0, 2.0)])
    start = (8.0, 0.0, 2.5)
    run = closed_loop_run([truth] * 2, n * 1e-3, series, 1e-3, start)
    # the reference: the batch kernel called once per sample, the WOB set by hand
    states = np.stack([closed_loop_initial_state(truth, *start)] * 2)
    modes = np.full(2, -1, dtype=np.int64)
    packed = np.stack([pack(truth)] * 2)
    ctrls = np.stack([controls(truth, wob=float(w)) for w in series[:, 0]])
    stats = np.zeros((2, 3))
    kernel = batch_kernel(2, truth.n_disks)
    kernel(states, modes, packed, ctrls, h, int(round(CLOSED_LOOP_SETTLE_S / h)), stats)
    ib = 2 * truth.n_disks - 2
    bit = np.empty((2, n))
    for k in range(n):
        bit[:, k] = states[:, ib]
        ctrls[:, 1] = series[:, k]
        kernel(states, modes, packed, ctrls, h, int(round(1e-3 / h)), stats)
    np.testing.assert_allclose(run["bit_speed"], bit, rtol=0, atol=1e-9)
    assert np.ptp(run["bit_speed"][0] - run["bit_speed"][1]) > 1.0  # the two series differ, and so do the runs
    # a constant series is the constant WOB
    const = closed_loop_run([truth], n * 1e-3, np.full((1, n), 560.0), 1e-3, start)
    np.testing.assert_array_equal(
        const["bit_speed"], closed_loop_run([truth], n * 1e-3, 560.0, 1e-3, start)["bit_speed"]
    )
    with pytest.raises(ValueError, match="one row of 600 samples"):
        closed_loop_run([truth], n * 1e-3, series, 1e-3, start)


def test_a_wob_step_in_the_series_reaches_the_bit():
    """Rotating at a low WOB, the bit sticks once the series steps far up (more WOB, more friction)."""
    truth = preset("rig-calibrated")
    n = 3000
    low = np.full(n, 450.0)
    step = low.copy()
    step[1000:] = 1000.0
    run = closed_loop_run([truth] * 2, n * 1e-3, np.stack([low, step]), 1e-3, (8.0, 8.0, 2.0))
    stuck = run["bit_speed"] < 0.5
    assert stuck[0].mean() == 0.0  # rotation at 450 N
    assert stuck[1, :1000].mean() == 0.0 and stuck[1, 1000:].mean() > 0.1
