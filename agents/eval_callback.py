"""Training-time evaluation with the policy's deterministic actions computed directly: the same actions, faster.

SB3's ``EvalCallback`` asks ``model.predict`` for every step of every evaluation episode.
For a Gaussian actor-critic policy (PPO's ``MlpPolicy``) a deterministic action is the
actor's mean, but ``predict`` builds a ``torch.distributions.Normal`` around it first, with
its argument checks, on every call: on ``DrillString-v0`` that made the evaluations about a
fifth of ``train.py``'s time. :func:`mean_actions` runs the same torch operations on the
same tensors in the same order and skips the distribution, so its actions are equal to
``predict``'s bit for bit (``tests/agents/test_eval_callback.py``); every other policy
(recurrent, state-dependent exploration, squashed, sbx's) keeps ``predict``.

Every evaluation plays **the same episodes** (``episode_seed``). SB3's ``EvalCallback``
carries the eval env's random stream on from one evaluation to the next, so each one
draws new plants and starts, and the best model is the checkpoint that drew the easiest
ones: CrossQ's seed 3 with the error integrals kept a checkpoint of 160k steps, 80 % on
the window tier, where each of its checkpoints every 100k steps judged on one fixed set
of 16 episodes picks one at 100 %. Reseeded before every evaluation, every checkpoint is
compared on the same episodes (common random numbers), so the return differences are the
policies'.

The episodes themselves are played by :func:`evaluate_episodes`, SB3's
``evaluate_policy`` without its per-env Python loop and per-step callback: the same
episodes, returns and lengths (``VecMonitor``'s), at about a third of its time a step.
"""

from __future__ import annotations

import os
from typing import Any

import numpy as np
from stable_baselines3.common.callbacks import EvalCallback

from agents.metrics import TailJudge

__all__ = [
    "SELECT_BEST",
    "DirectEvalCallback",
    "check_select_best",
    "evaluate_episodes",
    "judged_episodes",
    "mean_actions",
]

SELECT_BEST = ("return", "success", "final")
"""How the best model is chosen: the highest mean return (SB3's rule); the most episodes that
succeed by the evaluation's rule, the mean return breaking ties; or the model at the end of
training (``train.py`` writes it; the callback then saves none)."""


def check_select_best(select: str) -> str:
    """``select`` if it is one of :data:`SELECT_BEST`, else ``ValueError`` naming the key and the allowed values."""
    if select not in SELECT_BEST:
        raise ValueError(f"select_best = {select!r} is not allowed: one of {', '.join(map(repr, SELECT_BEST))}")
    return str(select)


def _direct(policy: Any) -> bool:
    """Whether ``policy``'s deterministic action is its actor's mean, unclipped by a squash."""
    from stable_baselines3.common.distributions import DiagGaussianDistribution
    from stable_baselines3.common.policies import ActorCriticPolicy

    return (
        type(policy).__module__.startswith("stable_baselines3.")
        and isinstance(policy, ActorCriticPolicy)
        and type(policy.action_dist) is DiagGaussianDistribution
        and not policy.squash_output
        and not getattr(policy, "use_sde", False)
    )


def mean_actions(policy: Any, observation: np.ndarray) -> np.ndarray:
    """``policy.predict(observation, deterministic=True)[0]`` for a batch of Box observations, without the distribution.

    The steps of SB3's ``predict``: the observations as a tensor, the actor's features,
    latent and mean action under ``no_grad``, then clipped to the action space. Only for a
    policy :func:`_direct` accepts, in evaluation mode (``predict`` sets it on every call,
    a walk over every module that cost as much as the actions; the caller sets it once).
    """
    import torch as th

    obs = np.array(observation).reshape((-1, *policy.observation_space.shape))
    with th.no_grad():
        features = policy.extract_features(th.as_tensor(obs, device=policy.device), policy.pi_features_extractor)
        mean = policy.action_net(policy.mlp_extractor.forward_actor(features))
    actions = mean.cpu().numpy().reshape((-1, *policy.action_space.shape))
    return np.clip(actions, policy.action_space.low, policy.action_space.high)


class _MeanPredictor:
    """The model, with ``predict`` answered by :func:`mean_actions` for deterministic batches."""

    def __init__(self, model: Any) -> None:
        self._model = model
        model.policy.set_training_mode(False)  # once for the whole evaluation, as predict would on every call

    def predict(
        self, observation: Any, state: Any = None, episode_start: Any = None, deterministic: bool = False
    ) -> tuple[np.ndarray, Any]:
        if deterministic and state is None and isinstance(observation, np.ndarray):
            return mean_actions(self._model.policy, observation), None
        return self._model.predict(observation, state=state, episode_start=episode_start, deterministic=deterministic)

    def __getattr__(self, name: str) -> Any:
        return getattr(self._model, name)


def evaluate_episodes(
    predictor: Any, env: Any, n_eval_episodes: int, deterministic: bool = True
) -> tuple[list[float], list[int]]:
    """Returns and lengths of ``n_eval_episodes`` episodes of a ``VecMonitor``-wrapped vector env.

    :func:`judged_episodes` without the success rule; see it for the order.
    """
    rewards, lengths, _ = judged_episodes(predictor, env, n_eval_episodes, deterministic)
    return rewards, lengths


def judged_episodes(
    predictor: Any, env: Any, n_eval_episodes: int, deterministic: bool = True, tail_steps: int | None = None
) -> tuple[list[float], list[int], list[bool]]:
    """Returns, lengths and (with ``tail_steps``) successes of ``n_eval_episodes`` episodes.

    Success is the evaluation's rule on each episode's last ``tail_steps`` steps
    (:class:`~agents.metrics.TailJudge`); without ``tail_steps`` the list is empty.

    What ``evaluate_policy(..., return_episode_rewards=True)`` returns, in its order: the
    episodes divided among the envs as it divides them (env ``i`` plays
    ``(n_eval_episodes + i) // n_envs``), each episode's return and length from the
    monitor's ``info["episode"]``, the policy's state passed on and its episode starts set
    from the ends. Only the envs that ended a step are visited in Python.
    """
    from stable_baselines3.common.vec_env import VecMonitor, is_vecenv_wrapped

    if not is_vecenv_wrapped(env, VecMonitor):  # without it no step says where an episode ended
        raise ValueError("evaluate_episodes: the eval env must be wrapped in VecMonitor")
    n_envs = env.num_envs
    targets = np.array([(n_eval_episodes + i) // n_envs for i in range(n_envs)], dtype=int)
    counts = np.zeros(n_envs, dtype=int)
    rewards: list[float] = []
    lengths: list[int] = []
    successes: list[bool] = []
    judge = TailJudge(n_envs, tail_steps) if tail_steps else None
    observations = env.reset()
    states = None
    starts = np.ones(n_envs, dtype=bool)
    while (counts < targets).any():
        actions, states = predictor.predict(
            observations, state=states, episode_start=starts, deterministic=deterministic
        )
        observations, _, dones, infos = env.step(actions)
        counting = counts < targets
        starts = np.where(counting, dones, starts)  # an env past its share keeps its last start flag, as SB3's
        judged = dict(judge.step(infos, dones)) if judge is not None else {}
        for i in np.flatnonzero(dones & counting):
            episode = infos[i].get("episode")
            if episode is not None:  # a monitor's true end of an episode
                rewards.append(float(episode["r"]))
                lengths.append(int(episode["l"]))
                if judge is not None:
                    successes.append(judged[i])
                counts[i] += 1
    return rewards, lengths, successes


class DirectEvalCallback(EvalCallback):
    """SB3's ``EvalCallback`` (the same evaluations, files, logs and best model), played by :func:`evaluate_episodes`.

    The actions of a policy whose deterministic action is its actor's mean come from
    :func:`mean_actions`; any other policy's from its ``predict``. The eval env must be
    ``VecMonitor``-wrapped (``train.py``'s is), so that episode returns are the raw rewards.
    """

    def __init__(
        self,
        eval_env: Any,
        *args: Any,
        episode_seed: int | None = None,
        select: str = "return",
        tail_steps: int | None = None,
        **kwargs: Any,
    ) -> None:
        """SB3's ``EvalCallback`` arguments; ``episode_seed`` reseeds the eval env before every evaluation.

        With a seed every evaluation plays the same episodes; ``None`` carries the env's
        random stream on, as SB3's callback does. ``select`` (:data:`SELECT_BEST`):
        ``"success"`` keeps the model that succeeds in the most evaluation episodes, judged
        on their last ``tail_steps`` steps (the env's success window), the mean return
        breaking ties; the successes go to ``evaluations.npz`` and ``eval/success_rate``.
        ``"final"`` saves no best model (``train.py`` keeps the last one).
        """
        check_select_best(select)
        if select == "success" and not tail_steps:
            raise ValueError("select_best = 'success' needs the env's success window (tail_steps)")
        super().__init__(eval_env, *args, **kwargs)
        self.episode_seed = episode_seed
        self.select = select
        self.tail_steps = tail_steps if select == "success" else None
        self.best_success = -1.0

    def _on_step(self) -> bool:
        from stable_baselines3.common.vec_env import sync_envs_normalization

        if not (self.eval_freq > 0 and self.n_calls % self.eval_freq == 0):
            return True
        if self.model.get_vec_normalize_env() is not None:
            sync_envs_normalization(self.training_env, self.eval_env)
        if self.episode_seed is not None:
            self.eval_env.seed(self.episode_seed)  # the same episodes as every evaluation before
        predictor = _MeanPredictor(self.model) if _direct(self.model.policy) else self.model
        episode_rewards, episode_lengths, successes = judged_episodes(
            predictor, self.eval_env, self.n_eval_episodes, self.deterministic, self.tail_steps
        )
        if successes:
            self.evaluations_successes.append(successes)
        if self.log_path is not None:
            self.evaluations_timesteps.append(self.num_timesteps)
            self.evaluations_results.append(episode_rewards)
            self.evaluations_length.append(episode_lengths)
            extra = {"successes": self.evaluations_successes} if successes else {}
            np.savez(
                self.log_path,
                timesteps=self.evaluations_timesteps,
                results=self.evaluations_results,
                ep_lengths=self.evaluations_length,
                **extra,
            )
        mean_reward = float(np.mean(episode_rewards))
        self.last_mean_reward = mean_reward
        self.logger.record("eval/mean_reward", mean_reward)
        self.logger.record("eval/mean_ep_length", float(np.mean(episode_lengths)))
        success = float(np.mean(successes)) if successes else -1.0
        if successes:
            self.logger.record("eval/success_rate", success)
        self.logger.record("time/total_timesteps", self.num_timesteps, exclude="tensorboard")
        self.logger.dump(self.num_timesteps)
        continue_training = True
        if self.select == "final":
            better = False  # the run's last model is kept, by train.py
        elif self.select == "success":
            # the benchmark's own measure first: a return earned in the transient must not buy a worse tail
            better = (success, mean_reward) > (self.best_success, self.best_mean_reward)
        else:
            better = mean_reward > self.best_mean_reward
        if better:
            if self.best_model_save_path is not None:
                self.model.save(os.path.join(self.best_model_save_path, "best_model"))
            self.best_mean_reward = mean_reward
            self.best_success = success
            if self.callback_on_new_best is not None:
                continue_training = self.callback_on_new_best.on_step()
        if self.callback is not None:
            continue_training = continue_training and self._on_event()
        return continue_training
