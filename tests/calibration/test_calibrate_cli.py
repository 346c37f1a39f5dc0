"""calibrate and validate end to end on an excerpt; the calibrated model in simulate, continuation and the envs."""

import json

import gymnasium as gym
import numpy as np
import pytest

from drill_env.calibration.calibrate import validate
from drill_env.calibration.record import load_record, shipped_record_path
from drill_env.cli import main
from drill_env.dynamics import bit
from drill_env.params import load_yaml, preset, read_samples

WINDOW_KEYS = {"stick_fraction", "period_s", "bit_speed_p99", "tob_p5", "tob_p95"}


@pytest.fixture(scope="module")
def calibrated(excerpt, tmp_path_factory):
    out = tmp_path_factory.mktemp("cal")
    files = {
        k: out / n
        for k, n in (("out", "rig.yaml"), ("report", "fit.json"), ("plot", "fit.png"), ("samples", "draws.csv"))
    }
    code = main(
        [
            "calibrate",
            "--data",
            str(excerpt),
            "--laws",
            "exponential,gaussian",
            "--walkers",
            "14",
            "--steps",
            "40",
            "--burn",
            "10",
            "--quiet",
        ]
        + [a for k, p in files.items() for a in (f"--{k}", str(p))]
    )
    assert code == 0
    return files


def test_calibrate_writes_model_report_plot_and_draws(calibrated):
    assert sorted(p.name for p in calibrated["out"].parent.iterdir()) == [
        "draws.csv",
        "fit.json",
        "fit.png",
        "rig.yaml",
    ]
    rep = json.loads(calibrated["report"].read_text())
    assert rep["selected_law"] in ("exponential", "gaussian") and len(rep["laws"]) == 2
    post = rep["posterior"]
    assert set(post["parameters"]) == {"k_b", "c_b", "J_b", "mu_sb", "mu_ratio", "lambda_b"}
    for v in post["parameters"].values():
        assert v["q05"] <= v["median"] <= v["q95"]
    assert len(post["correlation"]["matrix"]) == 6
    assert [w["t0"] for w in rep["replay_in_sample"]["windows"]] == [0.0, 4.0]
    assert len(rep["cross_validation"]) == 2 and all(f["windows"] for f in rep["cross_validation"])
    assert rep["closed_loop"]["top_speed_swing_error"] is not None
    assert calibrated["plot"].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    draws = np.genfromtxt(calibrated["samples"], delimiter=",", names=True)
    assert len(draws) == 14 * 30 // 2 and "mu_cb" in draws.dtype.names  # thinned by 2
    model = load_yaml(calibrated["out"])
    assert model.drive == "dc_motor" and model.name == "rig-calibrated"
    assert model.k_b == pytest.approx(post["parameters"]["k_b"]["median"])


@pytest.mark.parametrize("mode", ["replay", "closed-loop"])
def test_validate_reports_every_window(calibrated, excerpt, tmp_path, capsys, mode):
    report, plot = tmp_path / "val.json", tmp_path / "val.png"
    code = main(
        [
            "validate",
            "--model",
            str(calibrated["out"]),
            "--data",
            str(excerpt),
            "--mode",
            mode,
            "--json",
            str(report),
            "--plot",
            str(plot),
        ]
    )
    assert code == 0
    rep = json.loads(report.read_text())
    assert rep["mode"] == mode and len(rep["windows"]) == 2
    # where the file comes from: the command as typed, the version, the commit (a git checkout here)
    import drill_env

    prov = rep["provenance"]
    assert prov["command"] == f"python -m drill_env validate --model {calibrated['out']} --data {excerpt} " + (
        f"--mode {mode} --json {report} --plot {plot}"
    )
    assert prov["version"] == drill_env.__version__
    assert prov["commit"] is None or len(prov["commit"].split("+")[0]) == 40
    for w in rep["windows"]:
        assert {"t0", "t1", "measured", "predicted"} <= set(w)
        assert WINDOW_KEYS <= set(w["measured"]) and WINDOW_KEYS <= set(w["predicted"])
    assert "errors" in rep["whole_record"]
    assert {"n_sticks", "longest_stick_s"} <= set(rep["whole_record"]["predicted"])
    if mode == "closed-loop":  # each window run at its own measured WOB
        data_wob = load_record(excerpt).wob
        for w in rep["windows"]:
            part = data_wob[int(w["t0"] * 1000) : int(w["t1"] * 1000)]
            assert w["wob_N"] == pytest.approx(float(np.median(part)), rel=1e-6)
    assert plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    out = capsys.readouterr().out
    assert "measured/predicted" in out and "\nrecord " in out and "longest_stick_s" in out


def test_validate_finds_the_long_stick_of_the_long_record(capsys):
    """The 36 s record (Real et al. 2018) holds one stick of 1.43 s (t = 16.05-17.48 s), the motor stalled too."""
    rec = load_record(shipped_record_path("long"))
    params = preset("rig-calibrated")
    report, _, _ = validate(params, rec.window(12.0, 24.0))
    longs = report["whole_record"]["long_sticks"]["measured"]
    assert len(longs) == 1
    np.testing.assert_allclose(longs[0], [4.05, 5.48], atol=0.03)
    by_window = {w["t0"]: w["measured"] for w in report["windows"]}
    assert by_window[4.0]["longest_stick_s"] == pytest.approx(1.43, abs=0.03)
    # a regular stick lasts a few hundredths of a second, a few per cycle of ~0.37 s
    assert by_window[0.0]["longest_stick_s"] < 0.1 and 8 <= by_window[0.0]["n_sticks"] <= 12
    assert report["whole_record"]["measured"]["longest_stick_s"] == pytest.approx(1.43, abs=0.03)
    # through it the shaft holds 3.7 N m, the motor's stall torque, at the record's highest WOB
    held = report["whole_record"]["long_stick_loads"]["measured"][0]
    assert held["torque_Nm"] == pytest.approx(3.74, abs=0.05) and held["wob_N"] == pytest.approx(647, abs=5)
    assert held["torque_Nm"] > by_window[0.0]["tob_p95"] + 0.3  # far above the regular break-aways


def test_the_fit_with_memory_ships_with_its_posterior_and_runs_in_the_envs():
    """rig-calibrated-memory: contact ageing on the WOB law; every draw has its own memory; both rig envs run it."""
    from gymnasium.utils.env_checker import check_env

    q = preset("rig-calibrated-memory")
    assert q.name == "rig-calibrated-memory" and q.memory and q.wob_exponent < 1.0
    # a stick ages the contact: after a second stuck, the bit holds markedly more than a fresh contact
    assert bit.static_friction_coefficient(q, 1.0) > 1.2 * q.mu_sb
    env = gym.make(
        "drill_env/DrillRigCalibrated-v0",
        model="rig-calibrated-memory",
        posterior="rig-calibrated-memory",
        posterior_split="eval",
    )
    check_env(env.unwrapped, skip_render_check=True)
    ages = set()
    for seed in range(3):
        env.reset(seed=seed)
        ages.add(env.unwrapped.batch.params[0].contact_ageing)
        for _ in range(8):
            env.step(env.action_space.sample())
        assert env.unwrapped.batch.states[0, env.unwrapped.batch.index.contact_age] >= 0.0
    assert len(ages) == 3  # each episode draws its own memory


def test_validate_needs_an_existing_model(excerpt, tmp_path, capsys):
    assert main(["validate", "--model", str(tmp_path / "none.yaml"), "--data", str(excerpt)]) == 2
    assert "no such file" in capsys.readouterr().err


def test_calibrated_model_loads_in_simulate_and_the_envs(calibrated, tmp_path):
    summary = tmp_path / "s.json"
    assert main(["simulate", "--config", str(calibrated["out"]), "--t-end", "6", "--json", str(summary)]) == 0
    assert json.loads(summary.read_text())["preset"] == "rig-calibrated"
    env = gym.make("drill_env/DrillRig-v0", model=str(calibrated["out"]))
    assert env.unwrapped.cfg.model == load_yaml(calibrated["out"])
    env.reset(seed=0)
    obs, *_ = env.step(np.zeros(2, dtype=np.float32))
    assert np.isfinite(obs).all()


def test_shipped_calibrated_preset_and_posterior_randomisation():
    from gymnasium.utils.env_checker import check_env

    env = gym.make("drill_env/DrillRig-v0", model="rig-calibrated", posterior="rig-calibrated", posterior_split="train")
    check_env(env.unwrapped, skip_render_check=True)
    seen = set()
    for seed in range(6):
        env.reset(seed=seed)
        seen.add(env.unwrapped.batch.params[0].k_b)
    assert len(seen) > 3  # each episode draws its own model
    train = env.unwrapped.batch.posterior
    evaluation = gym.make(
        "drill_env/DrillRig-v0", model="rig-calibrated", posterior="rig-calibrated", posterior_split="eval"
    ).unwrapped.batch.posterior
    assert train and evaluation and not ({d["k_b"] for d in train} & {d["k_b"] for d in evaluation})
    base = preset("rig-calibrated")
    assert base.name == "rig-calibrated" and base.drive == "dc_motor"
    assert {d["k_b"] for d in train} != {base.k_b}
    # the cross-regime fit: a torque on bit growing slower than the WOB, every draw with its own exponent
    assert 0.1 < base.wob_exponent < 0.6 and base.wob_reference == pytest.approx(585.0, abs=10.0)
    assert len({d["wob_exponent"] for d in train}) > 100
    drawn = env.unwrapped.batch.params[0]
    assert drawn.wob_reference == base.wob_reference and drawn.wob_exponent != base.wob_exponent


def test_the_16_s_fit_stays_loadable_by_name():
    old = preset("rig-calibrated-16s")
    assert old.name == "rig-calibrated-16s" and old.wob_exponent == 1.0
    env = gym.make("drill_env/DrillRig-v0", model="rig-calibrated-16s", posterior="rig-calibrated-16s")
    env.reset(seed=0)
    q = env.unwrapped.batch.params[0]
    assert q.wob_exponent == 1.0 and q.k_b != preset("rig-calibrated").k_b


def test_the_0_4_drive_stays_loadable_by_name():
    """0.4's rig-calibrated: the same bit side, the drive fitted at the median WOB held constant."""
    old, new = preset("rig-calibrated-0.4"), preset("rig-calibrated")
    assert old.name == "rig-calibrated-0.4"
    assert old.k_b == pytest.approx(new.k_b, rel=1e-6) and old.wob_exponent == pytest.approx(new.wob_exponent, rel=1e-6)
    assert old.J_t + old.J_p + old.J_r != pytest.approx(new.J_t + new.J_p + new.J_r, rel=0.01)
    env = gym.make("drill_env/DrillRigCalibrated-v0", model="rig-calibrated-0.4", posterior="rig-calibrated-0.4")
    env.reset(seed=0)
    q = env.unwrapped.batch.params[0]
    assert q.torque_constant == old.torque_constant and q.k_b != old.k_b  # the drive of 0.4, a posterior draw


def test_bad_env_model_and_posterior_are_refused():
    with pytest.raises(ValueError, match="neither a preset"):
        gym.make("drill_env/DrillRig-v0", model="no-such-model")
    with pytest.raises(ValueError, match="posterior_split"):
        gym.make("drill_env/DrillRig-v0", model="rig-calibrated", posterior="rig-calibrated", posterior_split="test")


def test_closed_loop_sticks_on_the_records_wob_swings():
    """Fed the record's WOB, free runs stick and slip as the rig does; at each window's median WOB they rotate.

    The rig's WOB swings by 40-100 N within a window, and it is highest while the bit is
    stuck: the calibrated drive reproduces the record on those swings, in three of these
    four windows (the fourth, 16-20 s, holds the long stick, a motor stall).
    """
    rec = load_record(shipped_record_path("long"))
    measured, _, _ = validate(preset("rig-calibrated"), rec.window(12.0, 28.0), mode="closed-loop")
    assert measured["wob"] == "measured"
    windows = measured["windows"]
    assert all(w["bit_speed_nrmse"] is None for w in windows)
    assert sum(w["closed_loop_ok"] for w in windows) >= 3
    assert all(w["predicted"]["stick_fraction"] > 0.05 for w in windows)
    median, _, _ = validate(preset("rig-calibrated"), rec.window(12.0, 28.0), mode="closed-loop", wob="median")
    assert max(w["wob_N"] for w in median["windows"]) < 610.0
    assert all(w["predicted"]["stick_fraction"] < 0.02 for w in median["windows"])
    with pytest.raises(ValueError, match="wob = 'mean' is not allowed"):
        validate(preset("rig-calibrated"), rec.window(12.0, 28.0), mode="closed-loop", wob="mean")


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--steps", "-1"], "--steps -1: allowed 0 (no posterior) or more"),
        (["--walkers", "1"], "--walkers 1: allowed 2 or more"),
        (["--steps", "50", "--burn", "50"], "--burn 50: allowed 0 to 49"),
        (["--hold", "J_b"], "--hold expects NAME=VALUE (J_b=3.1e-4), got 'J_b'"),
        (["--hold", "J_b=stiff"], "--hold J_b='stiff': the value must be a number (J_b=3.1e-4)"),
        (["--hold", "J_b=1"], "hold: J_b = 1 is outside its allowed range 1e-05 to 0.1 kg m^2"),
        (["--hold", "memory_slip=0.1"], "hold: 'memory_slip' is not a field the exponential law fits"),
        (["--hold", "J_b=1e-4", "--hold", "J_b=2e-4"], "--hold J_b is given twice (0.0001 and 0.0002)"),
    ],
)
def test_bad_posterior_sizes_name_the_flag_and_its_range(excerpt, tmp_path, capsys, args, message):
    out = tmp_path / "model.yaml"
    assert main(["calibrate", "--data", str(excerpt), "--save-model", str(out), *args]) == 2
    assert message in capsys.readouterr().err
    assert not out.exists()


def test_validate_says_whether_the_wob_answers_the_torque():
    """A WOB made from the torque is found on its line; one that is an input is uncorrelated; the rig's answers."""
    from drill_env.calibration.metrics import wob_answer

    rng = np.random.default_rng(7)
    fs, n = 1000.0, 8000
    t = np.arange(n) / fs
    bit = np.clip(8.0 + 9.0 * np.sin(2 * np.pi * t / 0.37), 0.0, None)  # sticks every 0.37 s
    torque = 2.2 - 0.08 * (bit - 8.0) + rng.normal(0, 0.02, n)
    coupled = wob_answer(t, 400.0 + 77.0 * torque + rng.normal(0, 2.0, n), bit, torque, fs)
    line = coupled["record"]["on_torque"]
    assert line["slope_N_per_Nm"] == pytest.approx(77.0, rel=0.03)
    assert line["intercept_N"] == pytest.approx(400, rel=0.02)
    assert line["r2"] > 0.95 and all(w["r_bit_speed"] < -0.9 for w in coupled["windows"])
    held = wob_answer(t, 560.0 + rng.normal(0, 20.0, n), bit, torque, fs)
    assert abs(held["record"]["r_torque"]) < 0.1 and held["record"]["on_torque"]["r2"] < 0.01
    constant = wob_answer(t, np.full(n, 560.0), bit, torque, fs)
    assert constant["record"]["r_torque"] is None and constant["record"]["on_torque"] is None
    # the rig's WOB rises with its torque and is highest while the bit is stuck (Real et al. 2018)
    report, _, _ = validate(preset("rig-calibrated"), load_record(shipped_record_path("long")).window(12.0, 24.0))
    assert all(w["r_torque"] > 0.7 and w["r_bit_speed"] < -0.4 for w in report["wob_answer"]["windows"])


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--structures", "drive,drive+motor"], "--structures: 'drive+motor' is not a known structure"),
        (["--generations", "-1"], "--generations -1: allowed 0 or more"),
        (["--folds", "9"], "folds = 9: a 8 s record holds 2 window(s) of 4 s; allowed range 2 <= folds <= 2"),
        (["--folds", "1"], "folds = 1: allowed 0 (no cross-validation: the whole-record fit only) or 2 and more"),
        (["--samples", "s.csv", "--posterior-steps", "1"], "--posterior-steps 1: allowed 2 or more"),
        (["--samples", "s.csv", "--walkers", "2"], "--walkers 2: allowed 4 or more"),
        (["--memory-spread", "0.5"], "--memory-spread 0.5: allowed 1 or more"),
    ],
)
def test_free_run_refuses_bad_input_and_writes_nothing(calibrated, excerpt, tmp_path, capsys, args, message):
    out, report = tmp_path / "free.yaml", tmp_path / "cv.json"
    argv = ["free-run", "--model", str(calibrated["out"]), "--data", str(excerpt), "--quiet"]
    assert main([*argv, "--save-model", str(out), "--json", str(report), *args]) == 2
    assert message in capsys.readouterr().err
    assert not out.exists() and not report.exists()


def test_free_run_end_to_end_writes_a_model_with_its_provenance(calibrated, excerpt, tmp_path, capsys):
    """Two folds of one window each: the drive fitted free-running, reported per fold, saved with its source."""
    from drill_env.calibration.calibrate import CITATION, record_citation

    out, report = tmp_path / "free.yaml", tmp_path / "cv.json"
    argv = ["free-run", "--model", str(calibrated["out"]), "--data", str(excerpt), "--structures", "drive"]
    assert (
        main([*argv, "--folds", "2", "--generations", "0", "--quiet", "--save-model", str(out), "--json", str(report)])
        == 0
    )
    text = capsys.readouterr().out
    assert "drive" in text and "selected" in text
    rep = json.loads(report.read_text())
    assert rep["selected"] == "drive" and len(rep["structures"]["drive"]["folds"]) == 2
    q = load_yaml(out)
    assert q.J_t > 0 and q.wob_torque_gain == 0.0
    header = out.read_text().splitlines()[:3]
    assert "free-run" in header[0] and "excerpt.csv" in header[1] and "Data:" not in "".join(header)
    assert record_citation(load_record(shipped_record_path("long"))) == CITATION


def test_free_run_without_folds_samples_a_posterior_the_env_reads(calibrated, excerpt, tmp_path, capsys):
    """--folds 0: the whole-record fit alone; --samples: its posterior as the envs' draws, named in the header."""
    out, samples, report = tmp_path / "free.yaml", tmp_path / "free-samples.csv", tmp_path / "free.json"
    argv = ["free-run", "--model", str(calibrated["out"]), "--data", str(excerpt), "--structures", "drive"]
    argv += ["--folds", "0", "--generations", "0", "--quiet", "--save-model", str(out), "--json", str(report)]
    assert main([*argv, "--samples", str(samples), "--posterior-steps", "6", "--walkers", "6"]) == 0
    text = capsys.readouterr().out
    assert "no held-out windows" in text and "selected by BIC (no cross-validation): drive" in text
    assert "posterior: 12 draws (6 walkers x 6 steps" in text
    rep = json.loads(report.read_text())
    assert rep["structures"]["drive"]["folds"] == [] and rep["posterior"]["n_draws"] == 12
    assert "Posterior draws (12, the free run's cost read as a likelihood): free-samples.csv." in out.read_text()
    draws = read_samples(samples)
    q = load_yaml(out)
    # every draw is a whole drive: the motor's constants and the top's inertia, not the fit's coordinates
    assert set(draws[0]) >= {"J_t", "armature_resistance", "torque_constant", "emf_constant"}
    damping = []
    for d in draws:
        m = q.replace(**d)
        damping.append(m.gear_ratio**2 * m.torque_constant * m.emf_constant / m.armature_resistance)
    # each row is its draw: the rows' back-EMF damping has the posterior's median, and it moves
    assert np.median(damping) == pytest.approx(rep["posterior"]["parameters"]["motor_damping"]["median"], rel=1e-6)
    assert np.std(damping) > 0
    env = gym.make("drill_env/DrillRigCalibrated-v0", model=str(out), posterior=str(samples), posterior_split="all")
    obs, _ = env.reset(seed=0)
    assert np.all(np.isfinite(obs))


def test_every_hold_given_is_kept_whether_repeated_or_comma_separated():
    """A repeated ``--hold`` adds its fields: an earlier one is not dropped for the last (argparse's default)."""
    from drill_env.cli import _parse_hold, make_parser

    args = make_parser().parse_args(["calibrate", "--data", "x.csv", "--hold", "J_b=1e-4", "--hold", "k_b=2,c_b=0.1"])
    assert _parse_hold(args.hold) == {"J_b": 1e-4, "k_b": 2.0, "c_b": 0.1}
    assert _parse_hold("J_b=1e-4,k_b=2") == {"J_b": 1e-4, "k_b": 2.0} and _parse_hold(None) == {}


def test_a_held_field_is_kept_reported_and_written_in_the_header(excerpt, tmp_path):
    out, report = tmp_path / "held.yaml", tmp_path / "held.json"
    argv = ["calibrate", "--data", str(excerpt), "--laws", "exponential", "--hold", "J_b=2.5e-4"]
    argv += ["--steps", "0", "--no-cv", "--no-closed-loop", "--quiet", "--save-model", str(out), "--json", str(report)]
    assert main(argv) == 0
    rep = json.loads(report.read_text())
    assert rep["model"]["held"] == {"J_b": 2.5e-4} and rep["laws"][0]["parameters"] == 5
    assert load_yaml(out).J_b == 2.5e-4
    assert "# Held at given values, not fitted: J_b = 0.00025." in out.read_text()


def test_free_run_takes_each_windows_median_wob(calibrated, excerpt, tmp_path, capsys):
    """--wob median: the report says so, and its windows are run at their own medians, not at the record's."""
    argv = ["free-run", "--model", str(calibrated["out"]), "--data", str(excerpt), "--structures", "drive"]
    reports = {}
    for wob in ("median", "held"):
        report = tmp_path / f"cv-{wob}.json"
        assert main([*argv, "--folds", "0", "--generations", "0", "--quiet", "--wob", wob, "--json", str(report)]) == 0
        assert f"({wob} WOB)" in capsys.readouterr().out
        reports[wob] = json.loads(report.read_text())
    assert reports["median"]["wob"] == "median"
    windows = {w: r["structures"]["drive"]["in_sample"]["windows"] for w, r in reports.items()}
    assert len(windows["median"]) == len(windows["held"]) >= 2
    # the same fit's start, other loads: the predicted windows differ
    assert [w["predicted"] for w in windows["median"]] != [w["predicted"] for w in windows["held"]]
