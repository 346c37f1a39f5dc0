"""The bit observer: estimates of the bit from the surface readings, as observation entries."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import drill_env  # noqa: F401  (registers the envs)
from drill_env.envs.observer import OBSERVER_NAMES


def _run(env_id: str, steps: int, drive: float, **kwargs) -> tuple[np.ndarray, np.ndarray, list[str]]:
    env = gym.make(env_id, surface_only=True, observer=True, **kwargs)
    obs, _ = env.reset(seed=4)
    b = env.unwrapped.batch
    names = list(b.obs_names)
    first = obs.copy()
    rows = []
    for _ in range(steps):
        obs, *_ = env.step(np.array([drive, 0.0], np.float32))
        z = b.states[0]
        rows.append((z[b.index.bit_speed], obs[names.index("bit_speed_estimate")], obs[names.index("top_speed")]))
    env.close()
    return first, np.array(rows), names


def test_the_estimates_are_the_last_entries_and_only_with_the_option() -> None:
    env = gym.make("drill_env/DrillRig-v0", surface_only=True, observer=True)
    names = list(env.unwrapped.batch.obs_names)
    assert names[-2:] == list(OBSERVER_NAMES) and "bottom_speed" not in names
    assert env.observation_space.shape == (len(names),)
    check_env(env.unwrapped, skip_render_check=True)
    plain = gym.make("drill_env/DrillRig-v0", surface_only=True)
    assert not set(OBSERVER_NAMES) & set(plain.unwrapped.batch.obs_names)


def test_the_bit_at_rest_is_estimated_stuck() -> None:
    first, _, names = _run("drill_env/DrillRig-v0", 1, 0.0)
    assert first[names.index("bit_speed_estimate")] == 0.0


@pytest.mark.parametrize(
    ("env_id", "kwargs"),
    [
        ("drill_env/DrillRig-v0", {}),
        # the observer runs the env's model: on the model itself (a posterior draw of the
        # free-running fit, whose spread is wide, leaves it about 30 % off the bit's swing)
        ("drill_env/DrillRigCalibrated-v0", {"posterior": None}),
        (
            "drill_env/DrillRigCalibrated-v0",
            {"model": "rig-calibrated", "posterior": "rig-calibrated", "target_speed": 4.0},
        ),
    ],
)
def test_the_estimate_follows_the_bit_through_stick_slip(env_id: str, kwargs: dict) -> None:
    # a drive that leaves the rig in stick-slip: the bit's speed swings, the top's much less
    _, rows, _ = _run(env_id, 400, 0.3, **kwargs)
    true, estimate, top = rows[100:].T
    assert true.std() > 1.0  # the bit sticks and slips
    error = np.sqrt(np.mean((estimate - true) ** 2))
    assert error < 0.25 * true.std()
    # the top encoder alone, the reading a policy had before, is a far worse guess
    assert error < 0.5 * np.sqrt(np.mean((top - true) ** 2))


def test_the_observer_needs_the_motor_current() -> None:
    with pytest.raises(ValueError, match="observer = True needs drive = 'dc_motor'"):
        gym.make("drill_env/DrillString-v0", observer=True, overrides={"drive": "torque"}).reset(seed=0)
