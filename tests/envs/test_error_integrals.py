"""The error integrals: the episode's integrals of the relative speed and WOB errors, as observation entries."""

import gymnasium as gym
import numpy as np
from gymnasium.utils.env_checker import check_env

import drill_env  # noqa: F401  (registers the envs)
from drill_env.envs.core import ERROR_INTEGRAL_BOUND, ERROR_INTEGRAL_NAMES
from drill_env.envs.vector import DrillStringVectorEnv


def test_the_integrals_are_the_last_entries_and_only_with_the_option() -> None:
    env = gym.make("drill_env/DrillString-v0", error_integrals=True, observer=True, surface_only=True)
    names = list(env.unwrapped.batch.obs_names)
    assert names[-2:] == list(ERROR_INTEGRAL_NAMES) and names[-4:-2] == ["bit_speed_estimate", "twist_estimate"]
    assert env.observation_space.shape == (len(names),)
    assert env.observation_space.high[-1] == ERROR_INTEGRAL_BOUND
    check_env(env.unwrapped, skip_render_check=True)
    plain = gym.make("drill_env/DrillString-v0")
    assert not set(ERROR_INTEGRAL_NAMES) & set(plain.unwrapped.batch.obs_names)


def test_the_integrals_sum_the_readings_relative_errors_and_restart_at_reset() -> None:
    env = gym.make("drill_env/DrillString-v0", error_integrals=True)
    names = list(env.unwrapped.batch.obs_names)
    dt = env.unwrapped.batch.cfg.control_period
    obs, _ = env.reset(seed=3)
    assert obs[-2] == 0.0 and obs[-1] == 0.0
    # the rectangle rule by hand, on the readings each new observation holds
    by_hand = np.zeros(2)
    for k in range(40):
        obs, *_ = env.step(np.array([0.3 if k < 20 else -0.2, 0.05], np.float32))
        top, target = obs[names.index("top_speed")], obs[names.index("bit_speed_target")]
        wob, wob_target = obs[names.index("wob_measured")], obs[names.index("wob_target")]
        by_hand += dt * np.array([(top - target) / target, (wob - wob_target) / wob_target])
    np.testing.assert_allclose(obs[-2:], by_hand, rtol=1e-5, atol=1e-6)
    assert abs(by_hand[0]) > 0.05  # the drive steps moved the speed: the test has something to sum
    obs, _ = env.reset(seed=4)
    assert obs[-2] == 0.0 and obs[-1] == 0.0


def test_the_integrals_are_held_within_their_bound() -> None:
    # the drive at its lowest for long: the top speed's error near -100 % integrates past the bound
    env = gym.make("drill_env/DrillString-v0", error_integrals=True)
    env.reset(seed=0)
    seen = []
    for _ in range(80):
        obs, *_ = env.step(np.array([-1.0, 1.0], np.float32))
        seen.append(obs[-2:].copy())
    seen = np.array(seen)
    assert np.all(np.abs(seen) <= ERROR_INTEGRAL_BOUND)
    assert np.isclose(np.abs(seen).max(), ERROR_INTEGRAL_BOUND)


def test_the_vector_env_integrates_every_string_on_its_own() -> None:
    venv = DrillStringVectorEnv(num_envs=3, error_integrals=True)
    obs, _ = venv.reset(seed=5)
    assert np.all(obs[:, -2:] == 0.0)
    for _ in range(6):
        obs, *_ = venv.step(np.tile([0.2, 0.0], (3, 1)).astype(np.float32))
    assert np.all(np.isfinite(obs[:, -2:])) and len({round(float(x), 6) for x in obs[:, -2]}) > 1
