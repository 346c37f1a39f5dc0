"""Evaluation tiers (mismatch, drift), the env's plant and drift options, and the seed statistics."""

from __future__ import annotations

import itertools

import gymnasium as gym
import numpy as np
import pytest
from scipy.stats import trim_mean

import drill_env  # noqa: F401
from agents.evaluate import evaluate
from agents.rollout import episode_starts, run_episode
from agents.tiers import tier_options
from drill_env.dynamics import kernels as K
from drill_env.dynamics.equilibria import constant_rotation_speed
from drill_env.envs.tiers import MISMATCH_SPREAD, draw_drift

ENV = "drill_env/DrillString-v0"


@pytest.fixture(scope="module")
def env():
    return gym.make(ENV)


def test_mismatch_draws_follow_the_documented_ranges_seeded_and_disjoint_from_training(env):
    starts = episode_starts(env, 40, seed=1000)
    draws = [o["plant"] for o in tier_options(env, "mismatch", starts, 1000)]
    base = env.unwrapped.cfg.model
    rel = {k: np.array([d[k] / getattr(base, k) - 1.0 for d in draws]) for k in MISMATCH_SPREAD}
    assert set(draws[0]) == set(MISMATCH_SPREAD)
    assert MISMATCH_SPREAD["k_b"] == 0.10 and MISMATCH_SPREAD["c_rb"] == 0.20 and MISMATCH_SPREAD["mu_sb"] == 0.03
    for name, spread in MISMATCH_SPREAD.items():
        assert np.all(np.abs(rel[name]) <= spread), name
        # uniform over the whole range: 40 draws reach past 70 % of it on both sides
        assert rel[name].max() > 0.7 * spread and rel[name].min() < -0.7 * spread, name
    # the starts are the window's, each with its own plant; reproducible, and seed-dependent
    assert [{k: v for k, v in o.items() if k != "plant"} for o in tier_options(env, "mismatch", starts, 1000)] == starts
    assert tier_options(env, "mismatch", starts, 1000)[3]["plant"] == draws[3]
    assert tier_options(env, "mismatch", starts, 2000)[3]["plant"] != draws[3]
    # training with plant_spread draws from the envs' own streams: none of the evaluation plants
    train = gym.make_vec(ENV, num_envs=64, vectorization_mode="vector_entry_point", plant_spread="mismatch")
    train.reset(seed=0)
    trained = {round(p.k_b, 9) for p in train.unwrapped.batch.params}
    assert len(trained) == 64
    assert not trained & {round(d["k_b"], 9) for d in draws}


def test_plant_changes_the_string_but_not_the_references(env):
    base = env.unwrapped
    env.reset(seed=5, options={"wob": 28000.0, "attractor": "S1"})
    target, nominal = base.batch.target_speed[0], base.batch.nominal[0]
    env.reset(seed=5, options={"wob": 28000.0, "attractor": "S1", "plant": {"c_rb": 100.0, "mu_cb": 0.46}})
    assert base.batch.target_speed[0] == target and base.batch.nominal[0] == nominal
    assert base.batch.params[0].c_rb == 100.0 and base.batch.reference[0].c_rb == base.cfg.model.c_rb
    assert base.batch.packed[0, K.P_MUC] == 0.46
    with pytest.raises(ValueError, match="plant must be a mapping of model fields other than n_pipe"):
        env.reset(seed=5, options={"plant": {"wob": 1.0}})
    with pytest.raises(ValueError, match=r"plant_spread.k_x: not a float model parameter"):
        gym.make(ENV, plant_spread={"k_x": 0.1})
    with pytest.raises(ValueError, match=r"plant_spread.k_b = 1.5 is out of range: allowed \[0, 1\)"):
        gym.make(ENV, plant_spread={"k_b": 1.5})


def test_drift_draws_keep_the_setpoint_in_both_windows():
    window, T = (26666.7, 29931.3), 300.0
    rng = np.random.default_rng(3)
    ramps = 0
    for _ in range(300):
        w0 = window[0] + (window[1] - window[0]) * rng.uniform(0.05, 0.95)
        d = draw_drift(rng, window, T, w0)
        f = d["friction_scale"]
        assert 0.01 <= abs(f - 1.0) <= 0.05
        assert 0.2 * T <= d["friction_time"] <= 0.6 * T and 0.2 * T <= d["wob_time"] <= 0.6 * T
        assert d["friction_time"] + d["friction_ramp"] <= 0.6 * T + 1e-9
        lo, hi = max(window[0], window[0] / f), min(window[1], window[1] / f)
        assert lo + 0.05 * (hi - lo) - 1e-6 <= d["wob"] <= lo + 0.95 * (hi - lo) + 1e-6
        assert abs(d["wob"] - w0) >= 0.2 * (hi - lo) or abs(d["wob"] - w0) >= 0.45 * (hi - lo) - 1e-6
        ramps += d["friction_ramp"] > 0
    assert 100 < ramps < 200  # steps and ramps equally likely


def test_a_drift_episode_changes_friction_and_setpoint_at_the_logged_time(env):
    base = env.unwrapped
    drift = {"friction_time": 10.0, "friction_ramp": 5.0, "friction_scale": 1.04, "wob_time": 20.0, "wob": 27500.0}
    _, info = env.reset(seed=2, options={"wob": 28500.0, "attractor": "S2", "drift": drift})
    assert info["drift"] == drift
    mu0 = base.batch.packed[0, [K.P_MUC, K.P_MUS]].copy()
    scale, target = [], []
    for _ in range(100):
        _, _, _, _, step_info = env.step(np.zeros(2, np.float32))
        scale.append(step_info["friction_scale"])
        target.append(step_info["wob_target"])
    t = np.arange(100) * base.cfg.control_period  # time at the start of each step
    np.testing.assert_allclose(scale, np.clip(1.0 + 0.04 * (t - 10.0) / 5.0, 1.0, 1.04), rtol=0, atol=1e-12)
    np.testing.assert_allclose(base.batch.packed[0, [K.P_MUC, K.P_MUS]], 1.04 * mu0, rtol=1e-12)
    assert all(w == 28500.0 for w, ti in zip(target, t) if ti < 20.0)
    assert all(w == 27500.0 for w, ti in zip(target, t) if ti >= 20.0)
    ref = base.batch.reference[0]
    assert base.batch.target_speed[0] == pytest.approx(constant_rotation_speed(ref, 27500.0, ref.drive_command))
    with pytest.raises(ValueError, match="drift must be a mapping with exactly the keys"):
        env.reset(seed=2, options={"drift": {"wob": 1.0}})
    with pytest.raises(ValueError, match=r"drift.friction_scale = 3.0 is out of range: allowed \[0.5, 1.5\]"):
        env.reset(seed=2, options={"drift": {**drift, "friction_scale": 3.0}})


def test_drift_tier_logs_its_schedule_and_the_trace_follows_it():
    result = evaluate(ENV, "steer", 2, 1000, {"episode_seconds": 120.0}, tier="drift")
    ep = result["per_episode"][0]
    d = ep["drift"]
    tr = result["_first_trace"]
    t = np.arange(len(tr["fric"])) * result["_dt"]
    assert np.all(tr["fric"][t < d["friction_time"]] == 1.0)
    assert tr["fric"][-1] == pytest.approx(d["friction_scale"])
    assert np.all(tr["wob_target"][t < d["wob_time"]] == ep["wob"])
    assert np.all(tr["wob_target"][t >= d["wob_time"]] == d["wob"])


def test_the_batched_evaluation_plays_the_single_env_episodes():
    from agents.baselines import make_controller

    env = gym.make(ENV, episode_seconds=60.0)
    starts = episode_starts(env, 3, 1000)
    single = [run_episode(env, make_controller("soft-torque", env), 1000 + k, s) for k, s in enumerate(starts)]
    batched = evaluate(ENV, "soft-torque", 3, 1000, {"episode_seconds": 60.0})["per_episode"]
    for a, b in zip(single, batched):
        for key in ("stick_time_fraction", "ssi_mean", "wob_tracking_error", "return"):
            assert b[key] == pytest.approx(a["metrics"][key], rel=1e-9, abs=1e-12), key


def test_iqm_and_its_bootstrap_interval_on_scores_with_a_known_answer():
    from agents.stats import iqm_estimates

    rng = np.random.default_rng(0)
    scores = np.array([[0.0], [0.5], [0.6], [0.7], [1.0]])
    flat = np.array([[0.3, 0.3], [0.3, 0.3], [0.3, 0.3]])
    est = iqm_estimates({"five": scores, "flat": flat, "one": np.array([[0.4]])}, rng, reps=4000)
    assert est["five"].iqm == pytest.approx(0.6)  # the middle three of five
    assert (est["flat"].lo, est["flat"].iqm, est["flat"].hi) == pytest.approx((0.3, 0.3, 0.3))
    assert est["one"].runs == 1 and est["one"].format() == "0.40"
    # against the exact bootstrap distribution: all 4^4 resamples of four runs
    four = np.array([0.1, 0.4, 0.5, 0.9])
    exact = np.sort([trim_mean(four[list(idx)], 0.25) for idx in itertools.product(range(4), repeat=4)])
    e = iqm_estimates({"four": four[:, None]}, np.random.default_rng(1), reps=20000)["four"]
    assert np.quantile(exact, 0.015) <= e.lo <= np.quantile(exact, 0.035)
    assert np.quantile(exact, 0.965) <= e.hi <= np.quantile(exact, 0.985)
    with pytest.raises(ValueError, match="must be a finite \\(runs, tasks\\) matrix"):
        iqm_estimates({"bad": np.array([1.0, np.nan])}, rng)
