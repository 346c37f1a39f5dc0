"""The free-running rig's structures: their fit on some windows, and closed-loop block cross-validation."""

import numpy as np
import pytest

from drill_env.calibration import free_run as FR
from drill_env.calibration.closed_loop import _window_measures_of, closed_loop_run, fit_closed_loop, whole_record_wob
from drill_env.calibration.fit_data import prepare
from drill_env.calibration.record import Record
from drill_env.calibration.rig_model import with_top_assembly
from drill_env.dynamics import bit
from drill_env.params import preset


@pytest.fixture(scope="module")
def free_record():
    """12 s of the shipped rig run free at a WOB that swings slowly, recorded as the rig records."""
    q = preset("rig-calibrated")
    n = 12000
    t = np.arange(n) * 1e-3
    wob = 585.0 + 25.0 * np.sin(2 * np.pi * t / 12.0)
    run = closed_loop_run([q], n * 1e-3, wob[None, :], 1e-3, start=(8.0, 8.0, 2.2))
    rec = Record(t, run["top_speed"][0], run["bit_speed"][0], run["bit_torque"][0], wob, source="free run")
    return q, prepare(rec)


def test_unknown_structures_and_bad_windows_are_refused(free_record):
    q, data = free_record
    with pytest.raises(ValueError, match="not known"):
        FR.closed_loop_cv(q, data, ("drive", "gearbox"))
    with pytest.raises(ValueError, match="fit_windows"):
        fit_closed_loop(q, data, fit_windows=[0, 7])
    with pytest.raises(ValueError, match="statistics"):
        fit_closed_loop(q, data, statistics="moments")


def test_a_free_run_is_cross_validated_back_to_its_own_drive(free_record):
    q, data = free_record
    out = FR.closed_loop_cv(q, data, ("drive",), folds=3, candidates=24, refine=1)
    entry = out["structures"]["drive"]
    assert [f["predict_s"] for f in entry["folds"]] == [[0.0, 4.0], [4.0, 8.0], [8.0, 12.0]]
    # each fold fits on two windows and predicts the third, which it never saw
    assert entry["heldout_windows"] == 3
    assert entry["heldout_met"] == 3
    c_m = q.gear_ratio**2 * q.torque_constant * q.emf_constant / q.armature_resistance
    j_top = q.J_t + q.J_p + q.J_r
    for fold in entry["folds"]:
        assert abs(fold["values"]["motor_damping"] - c_m) / c_m < 0.02
        assert abs(fold["values"]["J_top"] - j_top) / j_top < 0.15
    ins = entry["in_sample"]
    assert ins["k"] == 2 and ins["n"] == FR.STATISTICS_PER_WINDOW * 3
    assert ins["aic"] == pytest.approx(ins["chi2"] + 4)
    assert out["selected"] == "drive"


def test_the_bit_side_moves_within_its_spread_of_the_replay_values():
    q = preset("rig-calibrated-memory")
    params = {p.name: p for p in FR.structure_parameters(FR.STRUCTURES["drive+bit"], q)}
    assert {"J_top", "motor_damping", "k_b", "mu_sb", "contact_ageing", "wob_exponent"} <= set(params)
    k = params["k_b"]
    assert k.lo == pytest.approx(q.k_b / FR.BIT_SIDE_SPREAD) and k.hi == pytest.approx(q.k_b * FR.BIT_SIDE_SPREAD)
    assert set(p.name for p in FR.structure_parameters(FR.STRUCTURES["drive"], q)) == {"J_top", "motor_damping"}
    # a memory spread of its own widens the memory's three fields, and only them
    wide = {p.name: p for p in FR.structure_parameters(FR.STRUCTURES["drive+bit"], q, memory_spread=10.0)}
    assert wide["memory_slip"].lo == pytest.approx(q.memory_slip / 10.0)
    assert wide["contact_ageing"].hi == pytest.approx(q.contact_ageing * 10.0)
    assert (wide["k_b"].lo, wide["k_b"].hi) == (k.lo, k.hi)
    with pytest.raises(ValueError, match="memory_spread"):
        FR.structure_parameters(FR.STRUCTURES["drive+bit"], q, memory_spread=0.5)


def _answering_record(gain: float, seconds: float = 12.0):
    """A free run of the shipped rig whose WOB answers its torque, recorded as its load cell reads it."""
    q = preset("rig-calibrated").replace(wob_torque_gain=gain, wob=585.0 - gain * 2.2)
    n = int(seconds * 1000)
    t = np.arange(n) * 1e-3
    setpoint = q.wob + 20.0 * np.sin(2 * np.pi * t / seconds)
    run = closed_loop_run([q], n * 1e-3, setpoint[None, :], 1e-3, start=(8.0, 8.0, 2.2))
    torque = run["bit_torque"][0]
    wob = np.maximum(setpoint + gain * torque, 0.0)
    rec = Record(t, run["top_speed"][0], run["bit_speed"][0], torque, wob, source="free run")
    return q, setpoint, prepare(rec)


def test_the_setpoint_and_gain_of_an_answering_wob_are_read_back():
    from drill_env.calibration.wob import wob_setpoint, wob_torque_gain

    q, setpoint, data = _answering_record(60.0)
    fit = wob_torque_gain(data.record.wob, data.record.bit_torque, data.fs)
    assert abs(fit["gain_N_per_Nm"] - 60.0) / 60.0 < 0.05 and fit["r2"] > 0.95
    est = wob_setpoint(data.record.wob, data.bit_torque, 60.0, data.fs)
    inner = slice(2000, len(est) - 2000)  # the slow filter's edges
    assert np.max(np.abs(est[inner] - setpoint[inner])) < 10.0  # N, against a 20 N swing
    # a WOB that does not answer gives no gain
    _, _, still = _answering_record(0.0)
    fit0 = wob_torque_gain(
        still.record.wob, still.record.bit_torque, still.data.fs if hasattr(still, "data") else still.fs
    )
    assert fit0 is None or abs(fit0["gain_N_per_Nm"]) < 1.0


def test_an_answering_wob_is_selected_and_its_gain_recovered():
    q, _, data = _answering_record(60.0)
    out = FR.closed_loop_cv(
        q.replace(wob_torque_gain=0.0), data, ("drive", "drive+wob"), candidates=16, refine=1, generations=4
    )
    assert out["selected"] == "drive+wob"
    ans, still = out["structures"]["drive+wob"], out["structures"]["drive"]
    assert ans["heldout_met"] == 3
    # fed the slow setpoint, a WOB held as commanded cannot make the record's cycle as well
    assert np.expm1(ans["heldout_cost"]) < np.expm1(still["heldout_cost"]) / 3
    # the window statistics trade the gain against the drive's damping: the gain within a factor
    # 1.5 (the regression on the record's fast parts, tested above, reads it to 5 %)
    assert 40.0 < ans["in_sample"]["values"]["wob_torque_gain"] < 90.0


def test_the_stall_margin_finds_the_friction_at_which_the_free_run_stalls(shipped_long):
    """Scaled friction: no stall at the fit's own; a bit that out-holds the motor's stall torque stays stalled.

    Hand-derived bound: once the fresh contact's break-away torque at the record's lowest
    WOB exceeds the drive's stall torque ``N K V / R``, a stuck bit can never break free,
    so the first stall lasts to the record's end. On the shipped record, fed its WOB, the
    memoryless rig stalls near the rig's own stall (16.2 s) a fifth of friction up, and
    lets go again as the rig did when the WOB fell.
    """
    data = prepare(shipped_long)
    q = preset("rig-calibrated")
    scales = (*FR.STALL_SCALES, 1.4, 1.6, 1.8, 2.0)  # and up to a bit that out-holds the motor
    margin = FR.stall_margin(q, data, "measured", scales=scales)
    runs = {r["scale"]: r for r in margin["runs"]}
    assert runs[1.0]["stalls"] == []
    first = margin["first"]
    assert 1.05 < first["scale"] <= 1.25
    assert all(r["stalls"] == [] for r in margin["runs"] if r["scale"] < first["scale"])
    a, b = first["stalls"][0]
    assert 15.9 <= a <= 16.7 and b - a >= 0.5 and first["released"][0]
    u0 = q.gear_ratio * q.torque_constant * q.voltage / q.armature_resistance
    w_min = float(np.min(whole_record_wob(q, data, "measured")))
    locked = [r for r in margin["runs"] if q.R_b * bit.bit_load(q, w_min) * q.mu_sb * r["scale"] > u0]
    assert locked, "the scales reach a friction that out-holds the motor"
    for r in locked:
        assert r["stalls"] and not r["released"][0]


def test_the_free_running_preset_runs_free_as_its_docs_say(shipped_long):
    """rig-calibrated-free on the median WOB held: the windows, the top swing and the stall docs/free_run.md quote."""
    from pathlib import Path

    from drill_env.calibration.calibrate import CITATION, validate
    from drill_env.calibration.fit_data import prepare

    q = preset("rig-calibrated-free")
    assert q.name == "rig-calibrated-free" and q.drive == "dc_motor" and q.memory and q.ageing_law == "saturating"
    path = Path(FR.__file__).resolve().parents[1] / "data" / "rig-calibrated-free.yaml"
    assert CITATION in path.read_text()
    report, _, _ = validate(q, shipped_long, mode="closed-loop", wob="held")
    assert sum(w["closed_loop_ok"] for w in report["windows"]) >= 7
    shipped, _, _ = validate(preset("rig-calibrated"), shipped_long, mode="closed-loop", wob="held")
    # the free fit's top swings as the rig's does (4 %), the replay-era preset's does not
    err = report["whole_record"]["top_speed_swing_error"]
    assert err < 0.1 and err < shipped["whole_record"]["top_speed_swing_error"]
    # fed the record's own WOB with a fifth more friction, it stalls where the rig did, and lets go
    margin = FR.stall_margin(q, prepare(shipped_long), "measured", scales=np.array([1.15, 1.2]))
    first = margin["first"]
    assert first is not None and first["scale"] == 1.2, margin["runs"]
    (start, end), released = first["stalls"][0], first["released"][0]
    assert abs(start - 16.2) < 0.3 and 0.8 < end - start < 1.6 and released, first


def test_a_compliant_coupling_makes_three_bodies_with_the_top_inertia_shared_as_asked():
    q = preset("rig-calibrated")
    J_top = q.J_t + q.J_p + q.J_r
    c = with_top_assembly(q, J_top, coupling_ratio=3.0, motor_share=0.4, coupling_damping=0.2)
    chain = c.chain()
    assert chain.bodies == ("table", "pipe1+collar", "bit")
    assert chain.inertia[0] == pytest.approx(0.4 * J_top) and sum(chain.inertia[:2]) == pytest.approx(J_top)
    assert chain.stiffness[0] == pytest.approx(3.0 * q.k_b)
    j_eff = chain.inertia[0] * chain.inertia[1] / J_top  # the two sides against each other
    assert chain.damping[0] == pytest.approx(0.2 * 2.0 * np.sqrt(3.0 * q.k_b * j_eff))
    # the step it is given resolves it: a tenth of the step gives the same cycle
    runs = [closed_loop_run([x], 8.0, 700.0, 1e-3, (8.0, 8.0, 2.2)) for x in (c, c.replace(time_step=c.time_step / 10))]
    m = [_window_measures_of({k: v[0] for k, v in r.items()}, 1000.0) for r in runs]
    assert c.time_step >= 5e-4 and m[0]["stick_fraction"] > 0.3, (c.time_step, m[0])
    assert abs(m[0]["stick_fraction"] - m[1]["stick_fraction"]) < 1e-3, m
    assert m[0]["period_s"] == pytest.approx(m[1]["period_s"], rel=5e-3), m
    for bad in ({"coupling_ratio": 0.1}, {"coupling_ratio": 3.0, "motor_share": 1.0}):
        with pytest.raises(ValueError, match="coupling_ratio = .*allowed 0.3 to 30 times the shaft"):
            with_top_assembly(q, J_top, **bad)


def test_replay_cannot_see_the_coupling_and_a_stiff_one_runs_free_as_the_rigid_top():
    from drill_env.calibration.replay import replay_batch

    q = preset("rig-calibrated")
    J_top = q.J_t + q.J_p + q.J_r
    rigid = with_top_assembly(q, J_top)
    stiff = with_top_assembly(q, J_top, coupling_ratio=30.0, coupling_damping=0.5)
    soft = with_top_assembly(q, J_top, coupling_ratio=1.0, coupling_damping=0.5)
    t = np.arange(3000) * 1e-3
    top = 8.0 + 2.0 * np.sin(2 * np.pi * t / 0.37)
    res = replay_batch([rigid, soft], top, np.full(len(t), 585.0), 1e-3, (8.0, 2.2))
    np.testing.assert_array_equal(res.bit_speed[0], res.bit_speed[1])  # replay imposes the top's speed
    runs = [closed_loop_run([c], 8.0, 700.0, 1e-3, (8.0, 8.0, 2.2)) for c in (rigid, stiff, soft)]
    m = [_window_measures_of({k: v[0] for k, v in r.items()}, 1000.0) for r in runs]
    # the stiffest coupling allowed stays near the rigid top's cycle; one as soft as the shaft
    # lengthens the period and lets the top swing: the two misses of the free-running rig
    assert abs(m[1]["stick_fraction"] - m[0]["stick_fraction"]) < 0.1, m
    assert m[1]["period_s"] == pytest.approx(m[0]["period_s"], rel=0.08), m
    assert m[2]["period_s"] > 1.5 * m[0]["period_s"] and m[2]["top_speed_swing"] > 2.0 * m[0]["top_speed_swing"], m


def test_a_coupled_rig_run_free_is_cross_validated_back_to_its_coupling():
    q = preset("rig-calibrated")
    J_top = q.J_t + q.J_p + q.J_r
    truth = with_top_assembly(q, J_top, coupling_ratio=3.0, motor_share=0.5, coupling_damping=0.2)
    n = 12000
    t = np.arange(n) * 1e-3
    wob = 585.0 + 25.0 * np.sin(2 * np.pi * t / 12.0)
    run = closed_loop_run([truth], n * 1e-3, wob[None, :], 1e-3, start=(8.0, 8.0, 2.2))
    data = prepare(Record(t, run["top_speed"][0], run["bit_speed"][0], run["bit_torque"][0], wob, source="coupled"))
    out = FR.closed_loop_cv(q, data, ("drive", "drive+coupling"), candidates=24, refine=1, generations=6)
    coupled, rigid = out["structures"]["drive+coupling"], out["structures"]["drive"]
    assert out["selected"] == "drive+coupling", (coupled["heldout_met"], rigid["heldout_met"])
    assert np.expm1(coupled["heldout_cost"]) < np.expm1(rigid["heldout_cost"])
    assert 1.5 < coupled["in_sample"]["values"]["coupling_ratio"] < 6.0


def test_a_held_wob_feeds_every_window_the_whole_records_median(free_record):
    import dataclasses

    from drill_env.calibration.closed_loop import closed_loop_windows
    from drill_env.calibration.fit_data import record_windows

    q, data = free_record
    spans = record_windows(data)
    held = closed_loop_windows([q], data, spans, "held")[0]
    flat = np.full(len(data.t), float(np.median(data.record.wob)))
    still = dataclasses.replace(data, wob=flat, record=dataclasses.replace(data.record, wob=flat))
    same = closed_loop_windows([q], still, spans, "measured")[0]
    swinging = closed_loop_windows([q], data, spans, "median")[0]
    for a, b in zip(held, same):
        np.testing.assert_array_equal(a["bit_speed"], b["bit_speed"])
    # each window's own median is another WOB where the record's swings (585 +- 25 N)
    assert not np.array_equal(held[0]["bit_speed"], swinging[0]["bit_speed"])


def test_the_free_run_posterior_brackets_the_drive_that_ran_the_record(free_record):
    """The posterior about the whole-record fit (no folds) holds the true drive; its mode is the fit."""
    from drill_env.calibration.posterior import sample_free_run_posterior

    q, data = free_record
    out = FR.closed_loop_cv(q, data, ("drive",), folds=0, candidates=24, refine=1)
    assert out["structures"]["drive"]["folds"] == [] and out["selected_by"].startswith("BIC")
    fit = out["structures"]["drive"]["fit"]
    post = sample_free_run_posterior(fit, walkers=8, steps=40, burn=15, progress=False, rng=np.random.default_rng(1))
    summary = post.summary(fit.objective.free)["parameters"]
    c_m = q.gear_ratio**2 * q.torque_constant * q.emf_constant / q.armature_resistance
    truth = {"motor_damping": c_m, "J_top": q.J_t + q.J_p + q.J_r}
    print({k: (v["q05"], v["median"], v["q95"], truth[k]) for k, v in summary.items()})
    for name, value in truth.items():
        assert summary[name]["q05"] <= value <= summary[name]["q95"], name
    # the fit's cost is the posterior's mode: no draw costs much less than the fit
    costs = fit.objective.cost(post.u_draws)
    assert costs.min() > fit.cost - 0.05


def test_a_free_run_can_be_fitted_fed_the_records_own_wob(free_record):
    """``wob="measured"`` reaches the fit: its windows are the model's runs fed the record's WOB sample by sample."""
    from drill_env.calibration.closed_loop import closed_loop_windows
    from drill_env.calibration.fit_data import record_windows
    from drill_env.cli import make_parser

    q, data = free_record
    out = FR.closed_loop_cv(q, data, ("drive",), folds=0, wob="measured", candidates=8, refine=1)
    assert out["wob"] == "measured"
    fitted = out["structures"]["drive"]["params"]
    spans = record_windows(data)
    runs = {mode: closed_loop_windows([fitted], data, spans, mode)[0] for mode in ("measured", "held")}
    fit = out["structures"]["drive"]["in_sample"]["windows"]
    for mode, expect in (("measured", True), ("held", False)):
        got = [_window_measures_of(run, data.fs)[k] for run in runs[mode] for k in ("top_speed_mean", "bit_speed_p99")]
        want = [w["predicted"][k] for w in fit for k in ("top_speed_mean", "bit_speed_p99")]
        assert (got == pytest.approx(want, rel=1e-12)) is expect, mode
    args = make_parser().parse_args(["free-run", "--model", "m.yaml", "--data", "d.csv", "--wob", "measured"])
    assert args.wob == "measured"


def _stalling_record(current_share: float = 0.0, friction: float = 1.0):
    """16 s of the free-running preset (its WOB law made proportional): 590 N, raised to 640 N for 1.5 s twice.

    ``current_share`` limits the drive's current to that share of its stall current ``V / R``
    (0: no limit); ``friction`` scales the bit's friction. Either way the string stalls for
    1.1-1.4 s in each raised spell (at 5 and 13 s) and sticks and slips between them.
    """
    q = preset("rig-calibrated-free").replace(wob_exponent=1.0)
    q = q.replace(mu_sb=q.mu_sb * friction, mu_cb=q.mu_cb * friction, contact_ageing=q.contact_ageing * friction)
    truth = q.replace(current_limit=current_share * q.voltage / q.armature_resistance)
    n = 16000
    t = np.arange(n) * 1e-3
    spells = sum(0.5 * (np.tanh((t - a) / 0.1) - np.tanh((t - a - 1.5) / 0.1)) for a in (5.0, 13.0))
    wob = 590.0 + 50.0 * spells
    run = closed_loop_run([truth], n * 1e-3, wob[None, :], 1e-3, start=(8.0, 8.0, 2.2))
    rec = Record(t, run["top_speed"][0], run["bit_speed"][0], run["bit_torque"][0], wob, source="stalling")
    return q, prepare(rec)


def test_a_current_limited_drive_is_selected_its_limit_recovered_and_its_stalls_come_back():
    q, data = _stalling_record(current_share=0.86)
    stalls = FR.record_stalls(data)
    assert len(stalls) == 2 and all(b - a > 1.0 for a, b in stalls)  # one in each raised spell
    # the bit side is the truth's: only the drive's structure is in question
    out = FR.closed_loop_cv(q, data, ("drive", "drive+limit"), folds=2, candidates=12, refine=1, generations=3)
    limited, line = out["structures"]["drive+limit"], out["structures"]["drive"]
    assert out["selected"] == "drive+limit", (limited["heldout_met"], line["heldout_met"])
    assert np.expm1(limited["heldout_cost"]) < np.expm1(line["heldout_cost"])
    assert 0.81 < limited["in_sample"]["values"]["limit_share"] < 0.91
    # each stall of a second or more comes back as a stall of about its length, in sample and held out
    # (predicted 1.0-1.2 s against 1.3-1.6 s)
    for windows in (limited["in_sample"]["windows"], [w for f in limited["folds"] for w in f["windows"]]):
        for w in windows:
            if w["measured"]["longest_stick_s"] >= 1.0:
                assert w["predicted"]["longest_stick_s"] >= 0.9, w
    assert out["notes"] == []


def test_a_record_stalled_by_its_friction_keeps_the_linear_drive():
    # no limit in the truth: the stalls come from a bit that out-holds the drive's line at high WOB
    q, data = _stalling_record(friction=1.14)
    assert len(FR.record_stalls(data)) == 2
    # the whole-record fits alone, by BIC: a limit that does not act costs a parameter
    out = FR.closed_loop_cv(q, data, ("drive", "drive+limit"), folds=0, candidates=16, refine=1, generations=4)
    share = out["structures"]["drive+limit"]["in_sample"]["values"]["limit_share"]
    assert out["selected"] == "drive" or share >= 0.97, (out["selected"], share)


def test_without_a_stall_the_limit_is_not_identified_and_the_rest_is_fitted(free_record):
    q, data = free_record
    assert FR.record_stalls(data) == []
    out = FR.closed_loop_cv(q, data, ("drive+limit",), folds=0, candidates=8, refine=1)
    assert len(out["notes"]) == 1 and "cannot be identified" in out["notes"][0]
    entry = out["structures"]["drive+limit"]
    assert entry["parameters"] == ["J_top", "motor_damping"] and entry["params"].current_limit == 0.0
    assert any(line.startswith("note: the record has no stall") for line in FR.report_lines(out))
