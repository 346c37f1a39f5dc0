"""Training-time evaluation with the policy's deterministic actions computed directly: the same actions, faster.

SB3's ``EvalCallback`` asks ``model.predict`` for every step of every evaluation episode.
For a Gaussian actor-critic policy (PPO's ``MlpPolicy``) a deterministic action is the
actor's mean, but ``predict`` builds a ``torch.distributions.Normal`` around it first, with
its argument checks, on every call: on ``DrillString-v0`` that made the evaluations about a
fifth of ``train.py``'s time. :func:`mean_actions` runs the same torch operations on the
same tensors in the same order and skips the distribution, so its actions are equal to
``predict``'s bit for bit (``tests/agents/test_eval_callback.py``); every other policy
(recurrent, state-dependent exploration, squashed, sbx's) keeps ``predict``.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from stable_baselines3.common.callbacks import EvalCallback

__all__ = ["DirectEvalCallback", "mean_actions"]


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


class DirectEvalCallback(EvalCallback):
    """SB3's ``EvalCallback`` (the same evaluations, files and best model), its actions from :func:`mean_actions`.

    For a policy whose deterministic action is not its actor's mean it is ``EvalCallback``
    as it is.
    """

    def _on_step(self) -> bool:
        model = self.model
        if not _direct(model.policy):
            return super()._on_step()
        self.model = _MeanPredictor(model)  # evaluate_policy calls self.model.predict; all else passes through
        try:
            return super()._on_step()
        finally:
            self.model = model
