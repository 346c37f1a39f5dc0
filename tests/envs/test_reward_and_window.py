"""The default reward ranks behaviours as a driller would; the default model has its window."""

import numpy as np
import pytest

from drill_env.continuation import compute_diagram
from drill_env.envs import DrillStringEnv, env_config


def episode(attractor, policy, wob=28500.0, seed=0):
    env = DrillStringEnv()
    env.reset(seed=seed, options={"wob": wob, "attractor": attractor})
    total, tail = 0.0, []
    for t in range(env.cfg.max_episode_steps):
        _, r, _, _, info = env.step(policy(t))
        total += r
        if t >= env.cfg.max_episode_steps - 120:
            tail.append((info["stick_fraction"], info["wob"]))
    return total, np.array(tail).mean(axis=0)


def steer(t):
    """Drop WOB out of the window for 60 s, then back to the target."""
    return np.array([0.0, -1.0 if t < 240 else 0.0])


def hold(t):
    return np.zeros(2)


def park_low(t):
    return np.array([0.0, -1.0])


@pytest.fixture(scope="module")
def returns():
    return {
        "steer from S2": episode("S2", steer),
        "steer from S3": episode("S3", steer),
        "stay in S2": episode("S2", hold),
        "stay stuck": episode("S3", hold),
        "park WOB low": episode("S2", park_low),
    }


def test_steering_to_rotation_at_the_target_ends_without_sticking(returns):
    for key in ("steer from S2", "steer from S3"):
        stick, wob = returns[key][1]
        assert stick == 0.0 and wob == pytest.approx(28500.0)


def test_reward_ranks_steering_above_staying_and_parking(returns):
    best = min(returns["steer from S2"][0], returns["steer from S3"][0])
    for worse in ("stay in S2", "stay stuck", "park WOB low"):
        assert best > returns[worse][0], worse
    # parking off target does not stick, but drills slower and off target
    assert returns["park WOB low"][1][0] == 0.0 and returns["park WOB low"][1][1] < 21000
    assert returns["stay stuck"][0] < returns["stay in S2"][0]


def test_every_reward_term_is_reported():
    env = DrillStringEnv()
    env.reset(seed=0)
    _, r, _, _, info = env.step(np.array([0.2, -0.3]))
    terms = [k for k in info if k.startswith("reward_")]
    assert len(terms) == 6 and sum(info[k] for k in terms) == pytest.approx(r)


def test_default_drill_string_model_has_a_multistable_window():
    cfg = env_config("DrillString")
    diagram = compute_diagram(cfg.model, "wob", 0.0, 40000.0)
    w = diagram.multistable_window
    assert w is not None, "the env's default model lost its S1+S2+S3 window"
    assert 27000 < w["min"] < w["max"] < 30000
    # the curriculum's library was computed on the same dynamics (sensors aside) and window
    from drill_env.dynamics.model import pack

    env = DrillStringEnv()
    np.testing.assert_array_equal(pack(env.batch.library.model), pack(cfg.model))
    assert env.batch.library.window == pytest.approx((w["min"], w["max"]), rel=1e-6)


def test_rig_has_no_multistable_window_so_its_episodes_start_from_rest():
    """Continuation: the rig's rotation loses stability (H) below where sticking begins (BEB)."""
    from drill_env.continuation import ContinuationSystem
    from drill_env.continuation.equilibria import TEST_HOPF, boundary_equilibrium_value, slip_equilibria

    cfg = env_config("DrillRig")
    system = ContinuationSystem(cfg.model, "wob")
    eq = slip_equilibria(system, 0.0, 1500.0)
    first_hopf = min(eq.value(p) for k, p in eq.branch.special if k == TEST_HOPF)
    beb = boundary_equilibrium_value(system, 0.0, 1500.0)
    assert first_hopf < beb  # no WOB where rotation and permanent sticking are both stable
    from drill_env.envs import DrillRigEnv

    env = DrillRigEnv(shaft=2)
    _, info = env.reset(seed=0, options={"level": 0})
    assert info["stuck"] and info["wob_target"] == pytest.approx(230.5)
    # from curriculum level 2 on every friction level comes up (the evaluation's level 3 too)
    targets = {env.reset(seed=s, options={"level": 4})[1]["wob_target"] for s in range(20)}
    assert targets == {230.5, 588.5, 922.5}


def test_rig_env_passes_the_checkers():
    import warnings

    from gymnasium.utils.env_checker import check_env

    from drill_env.envs import DrillRigEnv

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(DrillRigEnv(shaft=1), skip_render_check=True)


def test_on_target_term_pays_one_in_rotation_at_the_target_and_nothing_when_stuck():
    env = DrillStringEnv()
    env.reset(seed=0, options={"wob": 28500.0, "attractor": "S1"})
    for _ in range(400):  # 100 s: the library's S1 point is the nearest WOB's; let it settle
        _, _, _, _, info = env.step(np.zeros(2))
    assert info["stick_fraction"] == 0.0 and info["reward_on_target"] == pytest.approx(1.0, abs=1e-3)
    env.reset(seed=0, options={"wob": 28500.0, "attractor": "S3"})
    _, _, _, _, info = env.step(np.zeros(2))
    assert info["stick_fraction"] == pytest.approx(1.0) and info["reward_on_target"] == pytest.approx(0.0, abs=1e-12)


def test_action_exponent_gives_fine_wob_steps_near_the_target_and_the_full_span_at_the_ends():
    cfg = env_config("DrillString")
    assert cfg.action_exponent == 3.0
    a = np.linspace(-1, 1, 41)
    np.testing.assert_allclose(cfg.action_for(cfg.shape_action(a)), a, atol=1e-12)
    env = DrillStringEnv()
    for action, offset in ((0.1, 8.0), (-1.0, -8000.0)):
        env.reset(seed=0, options={"wob": 28500.0, "attractor": "S1"})
        for _ in range(80):  # 20 s: lag and rate limit settle
            _, _, _, _, info = env.step(np.array([0.0, action]))
        assert info["wob"] == pytest.approx(28500.0 + offset, abs=1e-6 * 28500)
    with pytest.raises(ValueError, match="action_exponent"):
        env_config("DrillString", action_exponent=0.5)
