"""Residual policies (agents.residual): a zero residual is the controller, a residual adds to it."""

import gymnasium as gym
import numpy as np
import pytest

import drill_env  # noqa: F401
from agents.residual import ResidualVecEnv, check_residual
from agents.rollout import episode_starts, run_episodes
from drill_env.envs.sb3 import make_sb3_vec_env

ENV = "drill_env/DrillRigCalibrated-v0"
SHORT = {"episode_seconds": 2.0, "success_tail_seconds": 1.0}


class Constant:
    """A policy that always outputs ``value`` (SB3's ``predict`` signature)."""

    def __init__(self, value):
        self.value = np.asarray(value, dtype=np.float32)

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        return np.tile(self.value, (len(obs), 1)), state


def episodes(**kw):
    venv = gym.make_vec(ENV, num_envs=3, vectorization_mode="vector_entry_point", **SHORT)
    return run_episodes(venv, seed=1000, options=episode_starts(venv, 3, 1000), **kw)


def test_a_zero_residual_is_the_controller_itself():
    alone = episodes(policy=None, controller="lqr-observer")
    summed = episodes(policy=Constant([0.0, 0.0]), residual=("lqr-observer", 0.5))
    for a, b in zip(alone, summed):
        for key in ("stick", "bit", "wob", "a0", "a1"):
            np.testing.assert_array_equal(a["trace"][key], b["trace"][key])
    # and the controller does control: the bit leaves its rest and turns near the target
    target = gym.make(ENV).unwrapped.cfg.target_speed
    assert all(abs(r["trace"]["bit"][-50:].mean() - target) < 0.25 * target for r in alone)


def test_the_residual_adds_to_the_controllers_action_and_moves_the_plant():
    summed = episodes(policy=Constant([0.0, 0.4]), residual=("lqr-observer", 0.5))
    alone = episodes(policy=None, controller="lqr-observer")
    for a, b in zip(alone, summed):
        # the LQR holds the WOB at its target (action 0): the sum is 0.5 * 0.4 on the WOB channel
        np.testing.assert_allclose(b["trace"]["a1"], 0.2, atol=1e-6)
        # the env's WOB answers: 300 N * 0.2^3 above target once the lag and rate limit settle
        assert b["trace"]["wob"][-1] - a["trace"]["wob"][-1] > 0.5 * 300.0 * 0.2**3


def test_the_vecenv_wrapper_sums_and_restarts_each_controller_with_its_episode():
    from agents.baselines import make_controller

    raw = make_sb3_vec_env(ENV, num_envs=2, **SHORT)
    venv = ResidualVecEnv(raw, "lqr-observer", 0.5)
    venv.seed(1000)
    venv.reset()
    steps = raw.vec.max_episode_steps
    drive = raw.vec.batch.obs_names.index("prev_drive")
    for t in range(steps):
        base = venv.residual._base.copy()
        obs, _, dones, _ = venv.step(np.full((2, 2), 0.1))
        if t < steps - 1:  # the env's previous-action reading is what the wrapper passed down
            np.testing.assert_allclose(obs[:, drive], np.clip(base[:, 0] + 0.05, -1, 1), atol=1e-6)
    assert dones.all()  # SB3 auto-reset: obs is the new episodes' first reading
    # each controller restarted with its episode: its estimate is a fresh controller's on that reading
    fresh = make_controller("lqr-observer", raw.vec, 0)
    fresh.decide(obs[0])
    np.testing.assert_array_equal(venv.residual.controllers[0]._memory["z"], fresh._memory["z"])
    # without the restart it would still hold the old episode's rotation
    assert np.abs(fresh._memory["z"][0, 1:]).max() < 1.0


@pytest.mark.parametrize(
    ("name", "scale", "message"),
    [("pid", 0.5, "residual = 'pid' is unknown: allowed"), ("oracle", 0.0, r"residual_scale = 0.0 is out of range")],
)
def test_bad_residual_keys_name_the_key_and_the_allowed_values(name, scale, message):
    with pytest.raises(ValueError, match=message):
        check_residual(name, scale)


def test_a_residual_run_trains_and_evaluates_as_it_was_trained(tmp_path, monkeypatch):
    """train.py with configs/ppo_rig_residual.yml's keys, then agents.evaluate on the run folder.

    The run trained on short episodes; its evaluation runs the env's own episodes.
    """
    import subprocess
    import sys
    from pathlib import Path

    import yaml

    from agents.evaluate import evaluate
    from agents.runs import read_run

    root = Path(__file__).parents[2]
    hp = yaml.safe_load((root / "configs" / "ppo_rig_residual.yml").read_text())[ENV]
    hp.update(n_envs=2, n_steps=64, batch_size=64, n_epochs=1)
    hp["env_kwargs"] = {**hp["env_kwargs"], **SHORT}
    config = tmp_path / "residual.yml"
    config.write_text(yaml.safe_dump({ENV: hp}))
    out = tmp_path / "run"
    cmd = [sys.executable, str(root / "train.py"), "--env", ENV, "--config", str(config), "--timesteps", "256"]
    res = subprocess.run(
        [*cmd, "--eval-freq", "100000", "--out", str(out), "--quiet"], capture_output=True, text=True, cwd=root
    )
    assert res.returncode == 0, res.stderr
    record = read_run(out)
    assert (record.residual, record.residual_scale) == ("lqr-observer", 0.5)
    assert record.label.endswith("2 s training episodes, residual on lqr-observer (x0.5)")
    import agents.evaluate as evaluation

    made, original = [], gym.make_vec

    def make_vec(*args, **kwargs):
        made.append(kwargs)
        return original(*args, **kwargs)

    monkeypatch.setattr(evaluation.gym, "make_vec", make_vec)
    result = evaluate(ENV, "", 2, 1000, policy_path=str(out / "model.zip"))
    assert len(result["per_episode"]) == 2
    assert made and not any(k in made[-1] for k in SHORT)  # the env's 20 s episodes, not the training's 2 s
    bad = tmp_path / "bad.yml"
    bad.write_text(yaml.safe_dump({ENV: {**hp, "residual": "pid"}}))
    bad_cmd = [sys.executable, str(root / "train.py"), "--env", ENV, "--config", str(bad), "--timesteps", "256"]
    res = subprocess.run(
        [*bad_cmd, "--out", str(tmp_path / "never"), "--quiet"], capture_output=True, text=True, cwd=root
    )
    assert res.returncode != 0 and "residual = 'pid' is unknown" in res.stderr
    assert not (tmp_path / "never").exists()
