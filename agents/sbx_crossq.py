"""sbx's CrossQ with its learning rate following a schedule, as sbx's SAC and TQC do.

sbx 0.28's CrossQ builds its optimisers at the schedule's first value and never updates
them: an rl-zoo ``lin_1e-3`` trained at 1e-3 throughout (a run on seed 3 evaluated exactly
as the one at a constant 1e-3). :class:`CrossQ` wraps the optimiser in
``optax.inject_hyperparams`` (Adam with CrossQ's own ``b1 = 0.5``, as sbx sets it) and
sets the rate before each update, the step sbx's SAC takes. A constant rate trains as
before: the optimiser is wrapped only for a schedule.
"""

from __future__ import annotations

from typing import Any

import optax
from sbx import CrossQ as _SbxCrossQ

__all__ = ["CrossQ"]


class CrossQ(_SbxCrossQ):
    """:class:`sbx.CrossQ` whose actor and critic optimisers follow ``learning_rate`` when it is a schedule."""

    def __init__(self, policy: Any, env: Any, learning_rate: Any = 1e-3, **kwargs: Any) -> None:
        if callable(learning_rate) and kwargs.get("_init_setup_model", True):
            policy_kwargs = dict(kwargs.pop("policy_kwargs", None) or {})
            optimizer = policy_kwargs.get("optimizer_class", optax.adam)
            if "optimizer_kwargs" not in policy_kwargs:
                # CrossQPolicy's own default for Adam, which it recognises only unwrapped
                policy_kwargs["optimizer_kwargs"] = {"b1": 0.5} if optimizer in (optax.adam, optax.adamw) else {}
            policy_kwargs["optimizer_class"] = optax.inject_hyperparams(optimizer)
            kwargs["policy_kwargs"] = policy_kwargs
        super().__init__(policy, env, learning_rate=learning_rate, **kwargs)

    def train(self, gradient_steps: int, batch_size: int) -> None:
        """Set the optimisers' rate to the schedule's value now (where they carry one), then sbx's update."""
        actor, critic = self.policy.actor_state.opt_state, self.policy.qf_state.opt_state
        if hasattr(actor, "hyperparams"):
            rate = self.lr_schedule(self._current_progress_remaining)
            self._update_learning_rate(actor, learning_rate=rate, name="learning_rate_actor")
            self._update_learning_rate(
                critic, learning_rate=self.initial_qf_learning_rate or rate, name="learning_rate_critic"
            )
        super().train(gradient_steps, batch_size)
