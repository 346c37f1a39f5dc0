"""The training-time evaluation's direct actions are SB3's ``predict`` actions, bit for bit, and its evaluations too."""

import numpy as np
import pytest


@pytest.fixture(scope="module")
def ppo_on_the_field_string():
    """A PPO model on DrillString-v0 with normalised observations, a few updates in (weights off their init)."""
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

    from drill_env.envs.sb3 import make_sb3_vec_env

    venv = VecNormalize(VecMonitor(make_sb3_vec_env("drill_env/DrillString-v0", num_envs=4)))
    venv.seed(3)
    model = PPO(
        "MlpPolicy",
        venv,
        n_steps=64,
        batch_size=128,
        n_epochs=2,
        seed=3,
        device="cpu",
        policy_kwargs={"net_arch": [64, 64], "log_std_init": -0.5},
    )
    model.learn(512)
    return model, venv


def test_direct_actions_are_predicts_bit_for_bit(ppo_on_the_field_string):
    from agents.eval_callback import _direct, mean_actions

    model, venv = ppo_on_the_field_string
    assert _direct(model.policy)
    model.policy.set_training_mode(False)
    rng = np.random.default_rng(0)
    obs = venv.normalize_obs(np.stack([venv.reset()] * 3).reshape(-1, venv.observation_space.shape[0]))
    # normalised observations are float64, as VecNormalize hands them over; far ones clip at the bounds
    for batch in (obs, 5.0 * rng.standard_normal((16, obs.shape[1])), obs[:1]):
        expected, _ = model.predict(batch, deterministic=True)
        got = mean_actions(model.policy, batch)
        assert got.dtype == expected.dtype and np.array_equal(got, expected)
    import torch as th

    bias = model.policy.action_net.bias
    with th.no_grad():
        bias += 3.0  # means beyond the bounds: both clip them
    try:
        expected, _ = model.predict(obs, deterministic=True)
        got = mean_actions(model.policy, obs)
        assert np.array_equal(got, expected) and np.all(got == 1.0)
    finally:
        with th.no_grad():
            bias -= 3.0


def test_the_evaluations_equal_sb3s_own_callback(ppo_on_the_field_string, tmp_path):
    """The same episodes' returns and lengths through evaluate_policy with either predictor."""
    from stable_baselines3.common.evaluation import evaluate_policy
    from stable_baselines3.common.vec_env import VecMonitor

    from agents.eval_callback import _MeanPredictor
    from drill_env.envs.sb3 import make_sb3_vec_env

    model, _ = ppo_on_the_field_string
    runs = []
    for predictor in (model, _MeanPredictor(model)):
        env = VecMonitor(make_sb3_vec_env("drill_env/DrillString-v0", num_envs=2, episode_seconds=20.0))
        env.seed(11)
        runs.append(evaluate_policy(predictor, env, n_eval_episodes=2, deterministic=True, return_episode_rewards=True))
    assert runs[0] == runs[1] and len(runs[0][0]) == 2


def test_other_policies_keep_predict():
    import gymnasium as gym
    from sb3_contrib import RecurrentPPO
    from stable_baselines3 import PPO, SAC

    from agents.eval_callback import _direct

    env = gym.make("Pendulum-v1")
    assert not _direct(SAC("MlpPolicy", env, device="cpu").policy)  # squashed
    assert not _direct(RecurrentPPO("MlpLstmPolicy", env, device="cpu", n_steps=8, batch_size=8).policy)
    assert not _direct(PPO("MlpPolicy", env, use_sde=True, device="cpu", n_steps=8, batch_size=8).policy)
    assert _direct(PPO("MlpPolicy", env, device="cpu", n_steps=8, batch_size=8).policy)


def test_evaluate_episodes_is_sb3s_evaluate_policy(ppo_on_the_field_string):
    """The same returns and lengths in the same order, for a direct policy and a predict one, shares uneven."""
    from stable_baselines3.common.evaluation import evaluate_policy
    from stable_baselines3.common.vec_env import VecMonitor

    from agents.eval_callback import _MeanPredictor, evaluate_episodes
    from drill_env.envs.sb3 import make_sb3_vec_env

    model, _ = ppo_on_the_field_string
    for predictor, episodes in ((_MeanPredictor(model), 5), (model, 3)):
        runs = []
        for evaluate in (evaluate_policy, evaluate_episodes):
            env = VecMonitor(make_sb3_vec_env("drill_env/DrillString-v0", num_envs=2, episode_seconds=10.0))
            env.seed(5)
            kwargs = {"return_episode_rewards": True} if evaluate is evaluate_policy else {}
            runs.append(evaluate(predictor, env, n_eval_episodes=episodes, deterministic=True, **kwargs))
        assert len(runs[1][0]) == episodes and runs[0] == runs[1]


def test_evaluate_episodes_refuses_an_unmonitored_env(ppo_on_the_field_string):
    from agents.eval_callback import evaluate_episodes
    from drill_env.envs.sb3 import make_sb3_vec_env

    model, _ = ppo_on_the_field_string
    with pytest.raises(ValueError, match="VecMonitor"):
        evaluate_episodes(model, make_sb3_vec_env("drill_env/DrillString-v0", num_envs=2), 2)


@pytest.mark.parametrize("episode_seed", [21, None])
def test_every_evaluation_plays_the_same_episodes(ppo_on_the_field_string, tmp_path, episode_seed):
    """With an episode seed two evaluations of one policy return the same; without it (SB3's way) new plants.

    On randomised plants, a best model picked across evaluations that each draw new episodes
    is picked by the draw.
    """
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

    from agents.eval_callback import DirectEvalCallback
    from drill_env.envs.sb3 import make_sb3_vec_env

    model, _ = ppo_on_the_field_string
    raw = make_sb3_vec_env("drill_env/DrillString-v0", num_envs=2, episode_seconds=10.0, plant_spread="mismatch")
    env = VecNormalize(VecMonitor(raw), training=False, norm_reward=False)
    env.seed(21)
    callback = DirectEvalCallback(
        env, n_eval_episodes=2, eval_freq=1, log_path=str(tmp_path), episode_seed=episode_seed
    )
    callback.init_callback(model)
    returns = []
    for _ in range(2):
        callback.on_step()
        returns.append(callback.evaluations_results[-1])
    assert len(returns[0]) == 2
    assert (returns[0] == returns[1]) is (episode_seed is not None)


class Hold:
    """Zero actions: the nominal drive voltage and the target WOB."""

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        return np.zeros((len(observation), 2), dtype=np.float32), None


def test_judged_episodes_judge_each_episode_by_the_evaluations_rule(ppo_on_the_field_string):
    """Each episode's success, from the same steps replayed by hand through ``tail_success``."""
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

    from agents.eval_callback import judged_episodes
    from agents.metrics import tail_success
    from drill_env.envs.sb3 import make_sb3_vec_env

    model, _ = ppo_on_the_field_string
    tail = 8

    def env():
        raw = make_sb3_vec_env("drill_env/DrillString-v0", num_envs=2, episode_seconds=5.0)
        out = VecNormalize(VecMonitor(raw), training=False, norm_reward=False)
        out.seed(5)
        return out

    # the hand replay: zero actions (the nominal drive, the target WOB), every step's info kept
    rewards, lengths, successes = judged_episodes(Hold(), env(), 4, tail_steps=tail)
    assert len(rewards) == len(successes) == 4
    by_hand, venv = [], env()
    venv.reset()
    steps: list[list[dict]] = [[], []]
    counts = [0, 0]
    while min(counts) < 2:
        _, _, dones, infos = venv.step(np.zeros((2, 2), dtype=np.float32))
        for i in range(2):
            steps[i].append(infos[i])
            if dones[i]:
                if counts[i] < 2:
                    t = steps[i][-tail:]
                    col = {k: np.array([s[k] for s in t]) for k in ("stick_fraction", "wob", "mean_bit_speed")}
                    by_hand.append(
                        (
                            counts[i] * 2 + i,
                            tail_success(
                                col["stick_fraction"],
                                col["wob"],
                                t[0]["wob_target"],
                                col["mean_bit_speed"],
                                t[0]["bit_speed_target"],
                            ),
                        )
                    )
                    counts[i] += 1
                steps[i] = []
    # judged_episodes lists episodes as they end: both envs end together (equal lengths), env 0 first
    assert successes == [s for _, s in sorted(by_hand)]
    assert rewards == evaluate_returns(env(), 4)
    _, _, none = judged_episodes(Hold(), env(), 2)
    assert none == []  # without a success window nothing is judged


def evaluate_returns(venv, n):
    """The same episodes' returns through SB3's evaluate_policy with zero actions."""
    from stable_baselines3.common.evaluation import evaluate_policy

    returns, _ = evaluate_policy(Hold(), venv, n_eval_episodes=n, return_episode_rewards=True, warn=False)
    return [float(r) for r in returns]


@pytest.mark.parametrize(("select", "saved_at"), [("return", [0]), ("success", [0, 1, 2]), ("final", [])])
def test_the_best_model_is_chosen_by_success_then_return_or_by_return(tmp_path, monkeypatch, select, saved_at):
    """Scripted evaluations (return, success): 10 / half, 5 / all, 8 / all. SB3's rule keeps the first."""
    from stable_baselines3.common.vec_env import VecMonitor

    import agents.eval_callback as ec
    from drill_env.envs.sb3 import make_sb3_vec_env

    script = iter(
        [([10.0, 10.0], [1, 1], [True, False]), ([5.0, 5.0], [1, 1], [True, True]), ([8.0, 8.0], [1, 1], [True, True])]
    )
    monkeypatch.setattr(ec, "judged_episodes", lambda *a, **k: next(script))

    class Model:
        """What the callback asks of a model: its normaliser (none), a logger, and save."""

        def __init__(self):
            self.saves: list[int] = []
            self.policy = None  # not a PPO actor: the callback asks the model itself
            self.logger = type("Logger", (), {"record": lambda *a, **k: None, "dump": lambda *a, **k: None})()

        def get_vec_normalize_env(self):
            return None

        def save(self, path):
            self.saves.append(callback.n_calls - 1)

    env = VecMonitor(make_sb3_vec_env("drill_env/DrillString-v0", num_envs=1))
    callback = ec.DirectEvalCallback(
        env, n_eval_episodes=2, eval_freq=1, best_model_save_path=str(tmp_path), select=select, tail_steps=4
    )
    model = Model()
    callback.model = model
    for _ in range(3):
        callback.n_calls += 1
        callback._on_step()
    assert model.saves == saved_at
    with pytest.raises(ValueError, match="select_best = 'speed' is not allowed: one of 'return', 'success', 'final'"):
        ec.DirectEvalCallback(env, select="speed")
    with pytest.raises(ValueError, match="needs the env's success window"):
        ec.DirectEvalCallback(env, select="success")
