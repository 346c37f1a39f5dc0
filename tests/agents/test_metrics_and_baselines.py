import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from agents.baselines import CONTROLLERS, make_controller
from agents.metrics import EpisodeTrace, episode_metrics, ssi_windows
from drill_env.envs import DrillStringEnv

ROOT = Path(__file__).parents[2]


def test_ssi_of_a_known_waveform():
    dt = 0.25
    t = np.arange(0, 60, dt)
    speed = 2.0 + 1.5 * np.sin(2 * np.pi * t / 5.0)  # whole periods in each 20 s window
    ssi = ssi_windows(speed, dt)
    assert len(ssi) == 3
    np.testing.assert_allclose(ssi, 1.5 / 2.0, rtol=1e-3)
    assert np.isnan(ssi_windows(np.zeros(80), dt)).all()  # a bit that never turns has no index


def test_an_episode_whose_bit_never_turns_has_a_defined_ssi_and_valid_json():
    import json

    from agents.compare import table
    from agents.evaluate import format_ssi, mean_defined
    from drill_env.io import jsonable

    n = 240  # three 20 s windows at 0.25 s
    stuck = episode_metrics(synthetic(np.ones(n), np.full(n, 28000.0), np.zeros(n)))
    assert stuck["ssi_mean"] is None and stuck["ssi_last"] is None and stuck["ssi_stuck_windows"] == 1.0
    speed = np.r_[np.zeros(80), 2.0 + 1.5 * np.sin(2 * np.pi * np.arange(160) * 0.25 / 5.0)]
    half = episode_metrics(synthetic(np.zeros(n), np.full(n, 28000.0), speed))
    assert half["ssi_mean"] == pytest.approx(0.75, rel=1e-3) and half["ssi_stuck_windows"] == pytest.approx(1 / 3)
    # across episodes: the mean of the defined values; None (JSON null) when none is
    assert mean_defined([None, 0.5, 1.0]) == pytest.approx(0.75) and mean_defined([None, None]) is None
    text = json.dumps(jsonable({"ssi": None, "x": float("inf"), "rows": [float("nan"), 1.0]}), allow_nan=False)
    assert json.loads(text) == {"ssi": None, "x": None, "rows": [None, 1.0]}
    assert format_ssi(None) == "stuck"
    row = {"method": "constant", "success_rate": 0.0, "stick_time_fraction": 1.0, "ssi_mean": None}
    row.update(rop_proxy=0.0, wob_tracking_error=0.0, **{"return": -1.0})
    assert "| stuck |" in table([row])


def synthetic(stick, wob, bit, target_wob=28000.0, target_speed=2.0):
    n = len(stick)
    return EpisodeTrace(
        0.25,
        np.asarray(stick, float),
        np.asarray(bit, float),
        np.asarray(bit, float),
        np.asarray(wob, float),
        target_wob,
        target_speed,
        np.ones(n),
        np.zeros(n),
        np.zeros(n),
    )


def test_stick_fraction_and_success_of_constructed_traces():
    n = 400
    stick = np.zeros(n)
    stick[:100] = 1.0  # stuck for the first 25 s, then smooth
    ok = episode_metrics(synthetic(stick, np.full(n, 28100.0), np.full(n, 2.05)))
    assert ok["stick_time_fraction"] == pytest.approx(0.25)
    assert ok["success"] is True
    late = stick.copy()
    late[-3] = 0.2  # a stick inside the last 30 s
    assert episode_metrics(synthetic(late, np.full(n, 28100.0), np.full(n, 2.05)))["success"] is False
    off_wob = episode_metrics(synthetic(stick, np.full(n, 27000.0), np.full(n, 2.05)))
    assert off_wob["success"] is False and off_wob["wob_tracking_error"] == pytest.approx(1000 / 28000)
    slow = episode_metrics(synthetic(stick, np.full(n, 28000.0), np.full(n, 1.85)))
    assert slow["success"] is False
    # which mean missed, and which way: the WOB 1000 N low, the speed 7.5 % low
    assert off_wob["tail_wob_error"] == pytest.approx(-1000 / 28000) and off_wob["tail_speed_error"] == pytest.approx(
        0.025
    )
    assert slow["tail_wob_error"] == 0.0 and slow["tail_speed_error"] == pytest.approx(-0.075)


def test_steering_heuristic_leaves_stick_slip_at_a_wob_inside_the_window():
    env = DrillStringEnv()
    lo, hi = env.batch.library.window
    wob = 0.5 * (lo + hi)
    obs, _ = env.reset(seed=3, options={"wob": wob, "attractor": "S2"})
    ctl = make_controller("steer", env)
    ctl.reset()
    stick_tail = []
    for t in range(env.cfg.max_episode_steps):
        obs, _, _, _, info = env.step(ctl.predict(obs)[0])
        if t >= env.cfg.max_episode_steps - 120:
            stick_tail.append(info["stick_fraction"])
    assert max(stick_tail) == 0.0 and info["wob"] == pytest.approx(wob)


def test_every_controller_acts_within_bounds():
    env = DrillStringEnv()
    obs, _ = env.reset(seed=0)
    for name, cls in CONTROLLERS.items():
        if cls.rig_only:
            with pytest.raises(ValueError, match="is for the rig tasks"):
                make_controller(name, env)
            continue
        ctl = make_controller(name, env)
        a, _ = ctl.predict(obs)
        assert a.shape == (2,) and np.all(np.abs(a) <= 1)
    with pytest.raises(ValueError, match="needs the bottom speed"):
        make_controller("d-oskil", DrillStringEnv(surface_only=True))


def test_evaluate_cli_smoke(tmp_path):
    out, png = tmp_path / "e.json", tmp_path / "e.png"
    subprocess.run(
        [
            sys.executable,
            "-m",
            "agents.evaluate",
            "--controller",
            "steer",
            "--episodes",
            "2",
            "--seed",
            "0",
            "--json",
            str(out),
            "--plot",
            str(png),
        ],
        cwd=ROOT,
        check=True,
        capture_output=True,
        text=True,
    )
    doc = json.loads(out.read_text())
    assert len(doc["per_episode"]) == 2 and 0.0 <= doc["aggregate"]["success_rate"] <= 1.0
    assert {"stick_time_fraction", "ssi_mean", "wob_tracking_error", "rop_proxy", "energy_MJ"} <= set(doc["aggregate"])
    assert png.read_bytes()[:4] == b"\x89PNG"
    bad = subprocess.run(
        [sys.executable, "-m", "agents.evaluate", "--episodes", "0"], cwd=ROOT, capture_output=True, text=True
    )
    assert bad.returncode == 2 and "--episodes = 0 must be >= 1" in bad.stderr


def test_compare_table_lists_every_baseline(capsys):
    from agents.compare import main as compare_main

    assert compare_main(["--episodes", "1", "--seed", "0"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("| method | success |")
    for name, cls in CONTROLLERS.items():
        assert (f"| {name} |" in out) != cls.rig_only  # the LQR rows are the rigs' only


def test_rig_baselines_use_the_episode_nominal_drive_and_target_speed():
    import gymnasium as gym

    from agents.rollout import episode_starts

    env = gym.make("drill_env/DrillRig-v0")
    starts = episode_starts(env, 4, seed=0)
    assert [s["wob"] for s in starts] == [230.5, 588.5, 922.5, 230.5]
    assert {s["attractor"] for s in starts} == {"S3"}
    ctl = make_controller("constant", env)
    for start in starts[:3]:
        obs, _ = env.reset(seed=0, options=start)
        batch = env.unwrapped.batch
        assert ctl.nominal(start["wob"]) == pytest.approx(batch.nominal[0], rel=1e-12)
        assert ctl.rotation_speed(start["wob"]) == batch.target_speed[0] == 4.0
        _, _, _, _, info = env.step(ctl.predict(obs)[0])
        assert info["drive_command"] == pytest.approx(batch.nominal[0], rel=1e-12)


def test_env_kwargs_parse_yaml_values_and_refuse_bad_items():
    from agents.evaluate import parse_env_kwargs

    got = parse_env_kwargs(["model:rig-calibrated", "wob_levels:[575.0,640.0]", "target_speed:8.5"])
    assert got == {"model": "rig-calibrated", "wob_levels": [575.0, 640.0], "target_speed": 8.5}
    with pytest.raises(ValueError, match="KEY:VALUE"):
        parse_env_kwargs(["target_speed=8.5"])


def test_evaluate_and_compare_take_model_overrides_with_set(tmp_path, capsys):
    import json

    from agents import compare, evaluate

    out = {}
    for label, extra in (("nominal", []), ("stickier", ["--set", "mu_sb=0.83"])):
        path = tmp_path / f"{label}.json"
        assert evaluate.main(["--controller", "constant", "--episodes", "1", *extra, "--json", str(path)]) == 0
        written = json.loads(path.read_text())
        out[label] = written["aggregate"]["stick_time_fraction"]
        # where the file comes from, as compare's say: the command as typed, the version (and commit)
        assert written["command"] == "python -m agents.evaluate --controller constant --episodes 1 " + " ".join(
            [*extra, "--json", str(path)]
        )
        assert written["version"]
    # a higher static friction coefficient makes the uncontrolled string stick longer
    assert out["stickier"] > out["nominal"]
    capsys.readouterr()
    assert compare.main(["--episodes", "1", "--set", "nonsense=1"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "unknown parameter 'nonsense' in --set" in err[0]


def test_compare_checks_its_run_folders_before_any_evaluation(tmp_path, capsys, monkeypatch):
    """A missing run folder is named as ``--runs`` before the baselines are evaluated, not after."""
    from agents import compare

    def no_evaluation(*args, **kwargs):
        raise AssertionError("a baseline was evaluated before the run folders were checked")

    monkeypatch.setattr(compare, "evaluate", no_evaluation)
    assert compare.main(["--episodes", "1", "--runs", str(tmp_path / "missing")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--runs" in err[0] and "missing" in err[0] and "no best_model.zip" in err[0]
