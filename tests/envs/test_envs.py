"""Gymnasium environments: API contracts, determinism, vector equivalence, robustness."""

import warnings
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import drill_env  # noqa: F401  (registers the ids)
from drill_env.envs import DrillStringEnv, DrillStringVectorEnv
from drill_env.envs.sb3 import SB3VecEnv, make_sb3_vec_env

ENV_ID = "drill_env/DrillString-v0"


def test_gymnasium_env_checker_passes_without_warnings():
    from gymnasium.utils.env_checker import check_env

    env = gym.make(ENV_ID).unwrapped
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env, skip_render_check=True)


def test_sb3_env_checker_passes_without_warnings():
    from stable_baselines3.common.env_checker import check_env

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(DrillStringEnv(), warn=True)


def test_spaces_and_registration():
    env = gym.make(ENV_ID)
    assert env.spec.max_episode_steps is None  # the env truncates itself, at its config's length
    assert env.unwrapped.max_episode_steps == 1200
    assert env.action_space == gym.spaces.Box(-1, 1, (2,), np.float32)
    assert env.observation_space.shape == (8,) and np.all(np.isfinite(env.observation_space.high))
    surface = gym.make(ENV_ID, surface_only=True)
    assert surface.observation_space.shape == (7,)
    assert env.metadata["render_fps"] == 4


def rollout(env, seed, n, options=None, action_seed=0):
    rng = np.random.default_rng(action_seed)
    obs, _ = env.reset(seed=seed, options=options)
    out = [obs]
    rewards = []
    for _ in range(n):
        obs, r, term, trunc, info = env.step(rng.uniform(-1, 1, 2).astype(np.float32))
        out.append(obs)
        rewards.append(r)
    return np.array(out), np.array(rewards)


def test_seeded_rollouts_are_bit_identical():
    a = rollout(gym.make(ENV_ID), 7, 200)
    b = rollout(gym.make(ENV_ID), 7, 200)
    c = rollout(gym.make(ENV_ID), 8, 200)
    np.testing.assert_array_equal(a[0], b[0])
    np.testing.assert_array_equal(a[1], b[1])
    assert not np.array_equal(a[0], c[0])


def test_block_noise_draws_leave_every_stream_as_per_step_draws_do():
    """Noise is drawn 64 steps at a time; resets mid-block and user draws see per-step streams."""
    envs = [gym.make(ENV_ID), gym.make(ENV_ID)]
    envs[1].unwrapped.batch.noise_block = 1  # one step per draw: the per-step stream
    traces = []
    for env in envs:
        a = rollout(env, 3, 100)  # 100 = 64 + 36: a reset in the middle of a block
        b = rollout(env, None, 50)  # no seed: the reset draws continue the same generator
        traces.append((a, b, env.unwrapped.np_random.random(3)))
    (a0, b0, u0), (a1, b1, u1) = traces
    np.testing.assert_array_equal(a0[0], a1[0])
    np.testing.assert_array_equal(b0[0], b1[0])
    np.testing.assert_array_equal(u0, u1)
    venvs = [gym.make_vec(ENV_ID, num_envs=3), gym.make_vec(ENV_ID, num_envs=3)]
    venvs[1].unwrapped.batch.noise_block = 1
    obs = []
    for venv in venvs:
        venv.reset(seed=1)
        for _ in range(70):
            venv.step(np.full((3, 2), 0.3))
        venv.reset(options={"reset_mask": np.array([True, False, True])})
        obs.append([venv.step(np.full((3, 2), -0.2))[0] for _ in range(10)])
    np.testing.assert_array_equal(obs[0], obs[1])


def test_vector_env_reproduces_single_envs_exactly():
    n, steps, seed = 4, 120, 11
    venv = gym.make_vec(ENV_ID, num_envs=n)
    assert isinstance(venv.unwrapped, DrillStringVectorEnv)
    assert venv.metadata["autoreset_mode"] == gym.vector.AutoresetMode.NEXT_STEP
    rng = np.random.default_rng(5)
    actions = rng.uniform(-1, 1, (steps, n, 2)).astype(np.float32)
    obs_v = [venv.reset(seed=seed)[0]]
    rew_v = []
    for t in range(steps):
        o, r, *_ = venv.step(actions[t])
        obs_v.append(o)
        rew_v.append(r)
    obs_v, rew_v = np.array(obs_v), np.array(rew_v)
    for i in range(n):
        env = gym.make(ENV_ID)
        obs = [env.reset(seed=seed + i)[0]]
        rew = []
        for t in range(steps):
            o, r, *_ = env.step(actions[t, i])
            obs.append(o)
            rew.append(r)
        np.testing.assert_array_equal(np.array(obs), obs_v[:, i])
        np.testing.assert_array_equal(np.array(rew), rew_v[:, i])


def test_vector_env_truncates_itself_and_autoresets_next_step():
    venv = DrillStringVectorEnv(num_envs=3, max_episode_steps=5)
    venv.reset(seed=0)
    for _ in range(4):
        _, _, term, trunc, _ = venv.step(np.zeros((3, 2)))
        assert not trunc.any() and not term.any()
    _, _, _, trunc, _ = venv.step(np.zeros((3, 2)))
    assert trunc.all()
    obs, rew, _, trunc, _ = venv.step(np.zeros((3, 2)))
    assert not trunc.any() and np.all(rew == 0.0)
    assert np.all(venv.batch.steps == 0)


def test_per_env_options_and_seeds():
    venv = DrillStringVectorEnv(num_envs=3)
    venv.reset(seed=[1, 2, 3], options={"wob": [27500.0, 28500.0, 29500.0], "attractor": ["S1", "S2", "S3"]})
    np.testing.assert_array_equal(venv.batch.target_wob, [27500.0, 28500.0, 29500.0])
    assert venv.batch.modes[0] == 1 and venv.batch.modes[2] == 0


def test_non_finite_actions_raise_and_out_of_range_are_clipped():
    env = DrillStringEnv()
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"action must be finite: allowed range \[-1, 1\]"):
        env.step(np.array([np.nan, 0.0]))
    _, _, _, _, info = env.step(np.array([3.0, -7.0]))
    assert info["action_clipped"] and info["clipped_actions"] == 1
    assert info["drive_command"] == pytest.approx(env.cfg.nominal_command * 1.3)


def test_reset_options_are_validated():
    env = DrillStringEnv()
    with pytest.raises(ValueError, match="attractor = 'S9' is not allowed"):
        env.reset(seed=0, options={"attractor": "S9"})
    with pytest.raises(ValueError, match="level = 7 is out of range: allowed 0..4"):
        env.reset(seed=0, options={"level": 7})
    with pytest.raises(ValueError, match=r"unknown reset option\(s\) \['speed'\]"):
        env.reset(seed=0, options={"speed": 1})
    with pytest.raises(ValueError, match="mu_cb = 0.95 must not exceed"):
        env.reset(seed=0, options={"params": {"mu_cb": 0.95}})


def test_domain_randomisation_draws_inside_the_range():
    env = DrillStringEnv()
    seen = []
    for seed in range(10):
        env.reset(seed=seed, options={"params": {"mu_cb": [0.42, 0.47], "c_b": 200.0}})
        seen.append(env.batch.params[0].mu_cb)
        assert env.batch.params[0].c_b == 200.0
    assert 0.42 <= min(seen) < max(seen) <= 0.47


def test_curriculum_levels_start_where_they_say():
    env = DrillStringEnv()
    lo, hi = env.batch.library.window

    def starts(level):
        out = []
        for seed in range(60):
            _, info = env.reset(seed=seed, options={"level": level})
            out.append((info["attractor"], (info["wob_target"] - lo) / (hi - lo)))
        return out

    easy = starts(0)
    assert {a for a, _ in easy} == {"S2"} and all(0.05 <= f <= 0.3 for _, f in easy)
    bench = starts(3)  # the evaluation's mix
    assert {a for a, _ in bench} == {"S2", "S3"} and all(0.05 <= f <= 0.95 for _, f in bench)
    assert min(f for _, f in bench) < 0.2 and max(f for _, f in bench) > 0.8
    hard = starts(4)  # half deep sticking, half the evaluation's mix
    deep = [f for a, f in hard if a == "S3" and f >= 0.5]
    assert 0.5 < len(deep) / len(hard) < 0.95
    assert any(a == "S2" and f > 0.5 for a, f in hard) and any(f < 0.5 for _, f in hard)


def test_render_returns_a_picture():
    env = gym.make(ENV_ID, render_mode="rgb_array")
    env.reset(seed=0)
    for _ in range(5):
        env.step(env.action_space.sample())
    img = env.render()
    assert img.dtype == np.uint8 and img.ndim == 3 and img.shape[2] == 3 and img.std() > 0


def test_million_random_and_extreme_actions_stay_finite_and_in_bounds():
    n, steps = 250, 4000
    venv = DrillStringVectorEnv(num_envs=n, max_episode_steps=400)
    space = venv.single_observation_space
    venv.reset(seed=0, options={"level": [i % 5 for i in range(n)]})
    rng = np.random.default_rng(0)
    corners = np.array([[-1, -1], [-1, 1], [1, -1], [1, 1]], dtype=float)
    for t in range(steps):
        kind = t % 4
        if kind == 0:
            a = rng.uniform(-1, 1, (n, 2))
        elif kind == 1:
            a = corners[rng.integers(4, size=n)]
        elif kind == 2:
            a = rng.uniform(-1e6, 1e6, (n, 2))
        else:
            a = np.sign(rng.normal(size=(n, 2))) * 1e300
        obs, rew, term, trunc, info = venv.step(a)
        assert np.all(np.isfinite(obs)) and np.all(np.isfinite(rew))
        assert np.all(obs >= space.low) and np.all(obs <= space.high)
        assert np.all(np.isfinite(venv.batch.states))


def test_sb3_adapter_resets_with_terminal_observation():
    from stable_baselines3.common.vec_env import VecEnv

    venv = make_sb3_vec_env(ENV_ID, num_envs=2, max_episode_steps=3)
    assert isinstance(venv, VecEnv) and isinstance(venv, SB3VecEnv)
    venv.seed(0)
    obs = venv.reset()
    assert obs.shape == (2, 8)
    for _ in range(2):
        obs, rew, dones, infos = venv.step(np.zeros((2, 2)))
        assert not dones.any()
    obs, rew, dones, infos = venv.step(np.zeros((2, 2)))
    assert dones.all()
    for info in infos:
        assert info["TimeLimit.truncated"] is True and info["terminal_observation"].shape == (8,)
    assert np.all(venv.vec.batch.steps == 0)


def test_region_resets_draw_wob_and_drive_across_the_multistable_band_on_each_attractor():
    env = DrillStringEnv()
    nominal = env.batch.cfg.nominal_command
    drawn = []
    for seed, attractor in zip(range(9), ["S1", "S2", "S3"] * 3):
        _, info = env.reset(seed=seed, options={"region": "multistable", "attractor": attractor})
        drawn.append((info["wob_target"], env.batch.nominal[0]))
        stuck = []
        for _ in range(120):  # 30 s at the drawn setting, zero action
            _, _, _, _, step = env.step(np.zeros(2, dtype=np.float32))
            stuck.append(step["stick_fraction"])
        stuck = np.array(stuck)
        if attractor == "S1":
            assert stuck.max() == 0.0
        elif attractor == "S3":
            assert stuck.min() > 1.0 - 1e-9
        else:
            assert 0.0 < stuck.mean() < 1.0
    wobs, volts = np.array(drawn).T
    # across the band, not along one drive setting
    assert np.ptp(volts) > 0.02 * nominal and np.ptp(wobs) > 500.0
    with pytest.raises(ValueError, match="exclude each other"):
        env.reset(seed=0, options={"region": "multistable", "wob": 28000.0})
    with pytest.raises(ValueError, match="not in the map starts"):
        env.reset(seed=0, options={"region": "S9"})


def test_compiled_step_reproduces_the_numpy_step_it_replaced():
    """Seeded rollouts against the NumPy step (recorded before the step moved into compiled code).

    Observations match bit for bit over 300 steps of random (partly out-of-range) actions;
    rewards to rounding (NumPy's SIMD exp and power differ from the C library's in the last
    bit for a few per cent of arguments).
    """
    ref = np.load(Path(__file__).parent / "data" / "numpy_step_rollouts.npz")
    for env_id, kw, key in (
        ("drill_env/DrillString-v0", {}, "DrillString-v0"),
        ("drill_env/DrillString-v0", {"surface_only": True}, "DrillString-v0-surface"),
        ("drill_env/DrillRig-v0", {}, "DrillRig-v0"),
    ):
        env = gym.make(env_id, **kw)
        obs, _ = env.reset(seed=3)
        rng = np.random.default_rng(7)
        got_obs, got_rew = [obs], []
        for _ in range(300):
            obs, r, _, _, _ = env.step(rng.uniform(-1.2, 1.2, 2).astype(np.float32))
            got_obs.append(obs)
            got_rew.append(r)
        np.testing.assert_array_equal(np.array(got_obs), ref[f"{key}_obs"])
        np.testing.assert_allclose(got_rew, ref[f"{key}_rew"], rtol=1e-10, atol=1e-12)


def test_parallel_step_kernel_matches_the_serial_one_row_for_row():
    """Large batches spread rows over the cores; the results may not depend on it."""
    import numba

    threads = numba.get_num_threads()
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)  # every core, whatever the suite set
    try:
        _compare_parallel_and_serial_steps()
    finally:
        numba.set_num_threads(threads)


def _compare_parallel_and_serial_steps():
    from drill_env.envs import step_kernel as SK
    from drill_env.envs.config import env_config
    from drill_env.envs.core import DrillBatch

    cfg = env_config("DrillString")
    batches = [DrillBatch(cfg, 24), DrillBatch(cfg, 24)]
    batches[1]._step_kernel = SK.env_step4  # the serial kernel on the same batch size
    assert batches[0]._step_kernel is SK.env_step_parallel4
    for b in batches:
        for i in range(24):
            b.reset_index(i, np.random.default_rng(100 + i), {"attractor": ["S1", "S2", "S3"][i % 3]})
    rng = np.random.default_rng(5)
    for _ in range(40):
        actions = rng.uniform(-1.1, 1.1, (24, 2))
        (r0, i0), (r1, i1) = (b.step(actions) for b in batches)
        np.testing.assert_array_equal(r0, r1)
        np.testing.assert_array_equal(batches[0].observations(), batches[1].observations())
        np.testing.assert_array_equal(i0["stick_fraction"], i1["stick_fraction"])


@pytest.mark.parametrize("control_period, steps", [(0.25, 1200), (0.5, 600)])
def test_episodes_last_the_configs_seconds_single_and_vector(control_period, steps):
    env = gym.make(ENV_ID, control_period=control_period, time_step=0.025)
    env.reset(seed=0)
    n = 0
    truncated = False
    while not truncated:
        _, _, _, truncated, _ = env.step(np.zeros(2, np.float32))
        n += 1
    assert n == steps and n * control_period == 300.0
    vec = gym.make_vec(ENV_ID, num_envs=2, vectorization_mode="vector_entry_point", control_period=control_period)
    vec.reset(seed=0)
    for k in range(steps):
        _, _, _, trunc, _ = vec.step(np.zeros((2, 2), np.float32))
        assert trunc.all() == (k == steps - 1)
