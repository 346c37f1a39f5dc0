"""Rig control: the linearisation, the oracle that proves the tasks solvable, the rig baselines."""

import gymnasium as gym
import numpy as np
import pytest

import drill_env  # noqa: F401
from agents.baselines import CONTROLLERS, make_controller, series_stiffness
from agents.evaluate import evaluate, surface_only_kwargs
from agents.model_based import kalman_gain, linearise_rig, lqr_gain
from agents.rollout import episode_starts
from drill_env.dynamics import kernels as K
from drill_env.dynamics.equilibria import drive_command_for_rotation
from drill_env.dynamics.model import batch_kernel, pack
from drill_env.params import preset


def rig_linearisation(dt=0.05, wob=588.5):
    m = preset("rig-shaft1")
    volts = drive_command_for_rotation(m, wob, 4.0)
    return m, volts, linearise_rig(m, wob, 4.0, volts, dt)


def test_equilibrium_holds_and_the_sampled_model_matches_the_nonlinear_flow():
    m, volts, lin = rig_linearisation()
    z = lin.z_eq.copy()
    dz = np.zeros_like(z)
    K.vector_field(z, K.SLIP, pack(m), np.array([volts, 588.5]), dz)
    assert np.abs(dz[lin.keep]).max() < 1e-9  # the nominal voltage holds the rotation: a fixed point
    # a small voltage step over one period, run by the hybrid simulator, against B dv
    dv = 1e-3
    states, modes = z[None, :].copy(), np.array([K.SLIP])
    p = pack(m.replace(time_step=1e-5))[None, :]
    batch_kernel(1, 4)(states, modes, p, np.array([[volts + dv, 588.5]]), 1e-5, 5000, np.zeros((1, 3)))
    np.testing.assert_allclose(lin.deviation(states[0]), lin.B[:, 0] * dv, rtol=1e-3, atol=1e-9)


def test_rotation_is_unstable_open_loop_and_the_lqr_stabilises_it():
    _, _, lin = rig_linearisation()
    assert np.abs(np.linalg.eigvals(lin.A)).max() > 1.0  # the stick-slip the task is about
    gain = lqr_gain(lin)
    assert np.abs(np.linalg.eigvals(lin.A - lin.B @ gain)).max() < 1.0
    c = np.zeros((2, lin.A.shape[0]))
    c[0, lin.index.table_speed], c[1, lin.index.current] = 1.0, 1.0
    m_gain = kalman_gain(lin, c, np.array([0.06, 0.02]), 0.01)
    # the filter's error dynamics (I - M C) A are stable: the surface signals observe the state
    assert np.abs(np.linalg.eigvals((np.eye(len(lin.A)) - m_gain @ c) @ lin.A)).max() < 1.0


def test_oracle_succeeds_at_every_friction_level_of_the_rig():
    result = evaluate("drill_env/DrillRig-v0", "oracle", 3, seed=0)
    assert [e["success"] for e in result["per_episode"]] == [True, True, True]
    # the constant voltage stick-slips at the same starts: the oracle's success is control
    constant = evaluate("drill_env/DrillRig-v0", "constant", 3, seed=0)
    assert constant["aggregate"]["success_rate"] == 0.0


def test_oracle_succeeds_on_held_out_draws_of_the_calibrated_rig():
    result = evaluate("drill_env/DrillRigCalibrated-v0", "oracle", 3, seed=0)
    assert result["aggregate"]["success_rate"] == 1.0
    # at 20 Hz the same oracle cannot hold the identified rig: why the task runs at 100 Hz
    slow = evaluate("drill_env/DrillRigCalibrated-v0", "oracle", 3, seed=0, env_kwargs={"control_period": 0.05})
    assert slow["aggregate"]["success_rate"] < 1.0


def test_calibrated_rig_env_defaults_and_level_draws():
    env = gym.make("drill_env/DrillRigCalibrated-v0")
    cfg = env.unwrapped.cfg
    assert cfg.posterior == "rig-calibrated-free" and cfg.posterior_split == "eval"
    assert cfg.model.name == "rig-calibrated-free" and cfg.target_speed == 8.0
    assert cfg.control_period == 0.01 and cfg.success_tail_steps == 1000
    assert all(526.0 <= w <= 598.0 for w in cfg.wob_levels)  # inside the record's range
    seen = {0: set(), 2: set()}
    for level in seen:
        for s in range(24):
            env.reset(seed=s, options={"level": level})
            seen[level].add(float(env.unwrapped.batch.target_wob[0]))
    assert seen[0] == {cfg.wob_levels[0]} and seen[2] == set(cfg.wob_levels)
    starts = episode_starts(env, 3, seed=0)
    assert [s["wob"] for s in starts] == list(cfg.wob_levels)


def test_twist_reading_is_the_encoders_difference():
    env = gym.make("drill_env/DrillRig-v0", twist_observation=True)
    obs, _ = env.reset(seed=0)
    names = env.unwrapped.batch.obs_names
    assert names[-1] == "shaft_twist" and env.observation_space.shape == (9,)
    for _ in range(40):
        obs, *_ = env.step(np.array([0.5, 0.0], np.float32))
    z = env.unwrapped.batch.states[0]
    true_twist = -(z[1] + z[3] + z[5])  # top minus bottom angle
    resolution = 2 * np.pi / env.unwrapped.cfg.model.encoder_cpr
    assert abs(true_twist) > 0.5 and obs[-1] == pytest.approx(true_twist, abs=2 * resolution)
    surface = gym.make("drill_env/DrillRig-v0", twist_observation=True, surface_only=True)
    assert "shaft_twist" not in surface.unwrapped.batch.obs_names  # needs the bit encoder


def test_rig_impedance_rule_keeps_the_field_string_and_uses_the_first_mode_on_the_rig():
    field = gym.make("drill_env/DrillString-v0")
    m = field.unwrapped.cfg.model
    assert make_controller("soft-torque", field).kp == pytest.approx(np.sqrt(m.k_p * m.J_p))
    rig = gym.make("drill_env/DrillRig-v0")
    r = rig.unwrapped.cfg.model
    expected = np.sqrt(series_stiffness(r) * (r.J_p + r.J_r + r.J_b))
    assert make_controller("soft-torque", rig).kp == pytest.approx(expected)
    assert expected > 10 * np.sqrt(r.k_p * r.J_p)  # a light shaft over a heavy BHA


def test_rig_controllers_refuse_what_they_cannot_do():
    surface = gym.make("drill_env/DrillRig-v0", surface_only=True)
    for name, ctl in CONTROLLERS.items():
        if ctl.bit_encoder:
            with pytest.raises(ValueError, match="needs the bottom speed"):
                make_controller(name, surface)
    torque_drive = gym.make("drill_env/DrillString-v0", model="field")
    with pytest.raises(ValueError, match="dc_motor"):
        make_controller("z-torque", torque_drive)
    torque_rig = gym.make("drill_env/DrillRig-v0", overrides={"drive": "torque"})
    for name in ("oracle", "lqr-observer"):
        with pytest.raises(ValueError, match="dc_motor"):
            make_controller(name, torque_rig)


def test_surface_variant_delays_readings_by_the_envs_own_control_period():
    assert surface_only_kwargs("drill_env/DrillRig-v0")["overrides"]["measurement_delay"] == 0.05
    kw = surface_only_kwargs("drill_env/DrillString-v0", {"overrides": {"k_p": 710.0}})
    assert kw["overrides"] == {"k_p": 710.0, "measurement_delay": 0.25} and kw["surface_only"]


def test_rig_training_config_shows_every_friction_level_from_the_first_rollout():
    # a one-level start gave VecNormalize a constant target WOB: the next level then arrived at
    # tens of standard deviations (docs/rig.md)
    from pathlib import Path
    from types import SimpleNamespace

    from agents.curriculum import CurriculumCallback
    from agents.zoo import load_hyperparams
    from drill_env.envs.sb3 import make_sb3_vec_env

    config = Path(__file__).parents[2] / "configs" / "ppo_rig.yml"
    for env_id in ("drill_env/DrillRig-v0", "drill_env/DrillRigCalibrated-v0"):
        hp = load_hyperparams(str(config), env_id)
        venv = make_sb3_vec_env(env_id, num_envs=hp["n_envs"], **hp["env_kwargs"])
        venv.seed(0)
        venv.reset()
        cfg = venv.get_attr("cfg")[0]
        assert set(venv.vec.batch.target_wob.tolist()) == set(cfg.wob_levels)
        callback = CurriculumCallback()
        callback.model = SimpleNamespace(get_env=lambda venv=venv: venv)  # SB3 sets the model before training
        callback._on_training_start()
        assert callback.tail_steps == cfg.success_tail_steps  # the evaluation's own tail
