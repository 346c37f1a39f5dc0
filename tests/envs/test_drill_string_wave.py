"""The wave tier's environments: both env checkers, the vector env against the single one, the modes, the tiers."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import drill_env  # noqa: F401 (registers the envs)
from drill_env.envs.drill_string_wave import DrillStringWaveEnv, WaveEnvConfig
from drill_env.envs.step_kernel import INFO_KEYS

SHORT = dict(episode_seconds=5.0, warmup_seconds=20.0)


@pytest.mark.parametrize(
    "changes", [{}, {"mode": "torque"}, {"downhole": True}, {"well": "well-c", "well_changes": {"wob": 100e3}}]
)
def test_gymnasium_env_checker(changes):
    env = gym.make("drill_env/DrillStringWave-v0", **SHORT, **changes)
    check_env(env.unwrapped, skip_render_check=True)
    obs, _ = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    _, _, _, _, info = env.step(env.action_space.sample())
    assert set(INFO_KEYS) <= set(info)
    assert env.action_space.shape == ((2,) if changes.get("well_changes") else (1,))


def test_sb3_env_checker_and_vec_env():
    from stable_baselines3.common.env_checker import check_env as sb3_check

    from drill_env.envs.sb3 import make_sb3_vec_env

    sb3_check(DrillStringWaveEnv(**SHORT), warn=True)
    vec = make_sb3_vec_env("drill_env/DrillStringWave-v0", num_envs=3, **SHORT)
    obs = vec.reset()
    assert obs.shape == (3, 4)
    ended = []
    for _ in range(60):
        obs, rewards, dones, infos = vec.step(np.zeros((3, 1)))
        ended += [infos[i] for i in np.flatnonzero(dones)]
    assert len(ended) == 3 and all("terminal_observation" in i for i in ended)  # 5 s episodes of 0.1 s steps


def test_vector_env_is_the_single_env_per_index():
    vec = gym.make_vec("drill_env/DrillStringWave-v0", num_envs=3, vectorization_mode="vector_entry_point", **SHORT)
    obs_v, _ = vec.reset(seed=5)
    singles = [gym.make("drill_env/DrillStringWave-v0", **SHORT) for _ in range(3)]
    obs_s = [e.reset(seed=5 + i)[0] for i, e in enumerate(singles)]
    np.testing.assert_array_equal(obs_v, np.stack(obs_s))
    rng = np.random.default_rng(0)
    for _ in range(20):
        a = rng.uniform(-1, 1, (3, 1)).astype(np.float32)
        obs_v, r_v, _, _, _ = vec.step(a)
        for i, e in enumerate(singles):
            o, r, *_ = e.step(a[i])
            np.testing.assert_array_equal(obs_v[i], o)
            assert r_v[i] == r


def test_holding_the_setpoint_leaves_the_stiff_pi_in_stick_slip_and_rotation_steady():
    env = DrillStringWaveEnv(episode_seconds=20.0)
    env.reset(seed=0, options={"start": "stick-slip", "rpm": 40.0})
    stick = [env.step(np.zeros(1))[4]["stick_fraction"] for _ in range(200)]
    assert np.mean(stick) > 0.3  # the stiff PI's own stick-slip, at 40 rpm in Well A
    env.reset(seed=0, options={"start": "rotation"})
    infos = [env.step(np.zeros(1))[4] for _ in range(100)]
    assert max(i["stick_fraction"] for i in infos) == 0.0
    assert infos[-1]["mean_bit_speed"] == pytest.approx(infos[-1]["bit_speed_target"], rel=0.01)
    assert infos[-1]["reward_on_target"] > 0.9 and infos[-1]["reward_wob_tracking"] == 0.0  # off bottom: no WOB term


def test_torque_mode_holds_steady_rotation_at_the_reference_torque():
    env = DrillStringWaveEnv(mode="torque", episode_seconds=20.0)
    obs, _ = env.reset(seed=1, options={"start": "rotation"})
    for _ in range(100):
        obs, _, _, _, info = env.step(np.zeros(1))
    assert info["mean_bit_speed"] == pytest.approx(info["bit_speed_target"], rel=0.02)
    assert info["drive_command"] == pytest.approx(env.unwrapped.batch.ref_torque[0])


def test_mismatch_and_drift_change_the_plant_and_report_it():
    env = DrillStringWaveEnv(plant_spread="mismatch", start="rotation", **SHORT)
    grids = []
    for s in range(3):
        env.reset(seed=s)
        grids.append(env.batch.batch.grids[0])
    assert len({g.kinetic.sum() for g in grids}) == 3 and len({g.dt for g in grids}) == 3
    env = DrillStringWaveEnv(start="rotation", episode_seconds=10.0)
    env.reset(seed=0, options={"drift": {"friction_time": 2.0, "friction_scale": 1.2}})
    scales = [env.step(np.zeros(1))[4]["friction_scale"] for _ in range(40)]
    assert scales[10] == 1.0 and scales[-1] == 1.2


def test_bad_settings_name_the_field():
    for changes, needle in (
        ({"mode": "speed"}, "mode"),
        ({"plant_spread": "huge"}, "plant_spread"),
        ({"control_period": 0.0}, "control_period"),
        ({"nonsense": 1}, "nonsense"),
    ):
        with pytest.raises(ValueError, match=needle):
            DrillStringWaveEnv(**changes)
    env = DrillStringWaveEnv(**SHORT)
    with pytest.raises(ValueError, match="start"):
        env.reset(seed=0, options={"start": "spinning"})
    env.reset(seed=0)
    with pytest.raises(ValueError, match="finite"):
        env.step(np.array([np.nan]))


def test_each_episode_draws_its_target_in_the_band_and_the_benchmark_spreads_its_starts():
    env = DrillStringWaveEnv(start="rotation", **SHORT)
    targets = []
    for s in range(4):
        _, info = env.reset(seed=s)
        targets.append(info["bit_speed_target"] * 60 / (2 * np.pi))
    assert all(25.0 <= t <= 45.0 for t in targets) and len(set(targets)) == 4
    _, info = env.reset(seed=0, options={"rpm": 30.0})
    assert info["bit_speed_target"] == pytest.approx(np.pi)
    starts = env.batch.evaluation_starts(6, seed=3)
    assert all(s["start"] == "stick-slip" and 25 <= s["rpm"] <= 45 for s in starts)
    assert starts == env.batch.evaluation_starts(6, seed=3)
    with pytest.raises(ValueError, match="rpm"):
        env.reset(seed=0, options={"rpm": -1.0})
    with pytest.raises(ValueError, match="rpm_range"):
        DrillStringWaveEnv(rpm_range=(50.0, 20.0))


def test_config_is_frozen_and_validated():
    cfg = WaveEnvConfig()
    assert cfg.action_dim == 1 and cfg.nominal_well().rpm == 40.0
    assert WaveEnvConfig(well_changes={"wob": 50e3}).action_dim == 2


def test_the_compiled_step_counts_clips_limits_the_wob_rate_and_skips_inactive_wells():
    """wave_commands: clipped actions counted per active well, torques inside [0, T_max], the WOB's rate limit."""
    from drill_env.dynamics.kernels import wave as WK
    from drill_env.envs.wave_step import wave_commands, wave_outcome

    n = 3
    actions = np.array([[2.0, 1.0], [-0.5, -3.0], [0.25, 0.0]])
    active = np.array([True, True, False])
    clipped = np.zeros(n)
    drives, bits = np.zeros((n, WK.N_DRIVE)), np.zeros((n, WK.N_BIT))
    wob = np.full(n, 1e5)
    ref, t_max, rate = np.full(n, 1e4), 1.5e4, 500.0
    a, command, rows = wave_commands(
        actions, active, clipped, 1.0, False, np.full(n, 4.0), ref, 0.6, 1.0, t_max, drives, WK.WD_TFF,
        True, np.full(n, 1e5), 2e4, 0.9, rate, wob, bits, WK.WB_WOB,
    )  # fmt: skip
    assert rows.tolist() == [True, True, False] and clipped.tolist() == [1.0, 1.0, 0.0]
    assert np.abs(a).max() == 1.0 and command.tolist() == [t_max, 5e3, 1.25e4]
    assert drives[:, WK.WD_TFF].tolist() == [t_max, 5e3, 0.0]  # the inactive well keeps its command
    # the WOB moves toward its command by at most the rate per step, and not at all while inactive
    assert wob[0] == 1e5 + rate and wob[1] == 1e5 - rate and wob[2] == 1e5
    assert bits[:, WK.WB_WOB].tolist() == wob.tolist()
    # the period's means are the ledger's differences over the period, the reward the shared law's
    tops = np.zeros((n, WK.N_TOP))
    ledger = np.array([WK.WT_ANGLE, WK.WT_BIT_ANGLE, WK.WT_BIT_STUCK, WK.WT_TORQUE_INT])
    tops[:, ledger] = [[0.5, 0.4, 0.02, 1000.0]] * n
    last = np.zeros((n, 4))
    weights = np.array([-2.0, -2.0, -1.0, 1.0, -0.05, 1.0, 0.02, 0.05])
    rewards, terms, top, bit, stick, torque, effort = wave_outcome(
        tops, ledger, last, active, 0.1, weights, wob, np.full(n, 1e5), np.full(n, 4.0), a, np.zeros((n, 2))
    )
    assert top.tolist() == [5.0] * 3 and bit == pytest.approx([4.0] * 3) and stick == pytest.approx([0.2] * 3)
    assert torque.tolist() == [1e4] * 3 and effort.tolist() == pytest.approx([2.0, 1.25, 0.0625])
    assert last[2].tolist() == [0.0] * 4 and last[0].tolist() == [0.5, 0.4, 0.02, 1000.0]
    assert rewards[2] == 0.0 and rewards[0] == pytest.approx(terms[0, :6].sum())
