"""Curriculum callback: raise the env's reset level as the training success rate rises."""

from __future__ import annotations

from collections import deque

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback

from agents.metrics import tail_success

__all__ = ["CurriculumCallback"]


class CurriculumCallback(BaseCallback):
    """Move from level ``k`` to ``k + 1`` when ``threshold`` of the last ``window`` episodes succeed.

    Success is judged on each training episode's last ``tail_steps`` steps (by default the
    env's own success tail, as the evaluation judges it) from the per-step ``info`` the
    environments report. The level goes to the envs through
    ``set_attr("curriculum_level", ...)`` and applies from their next reset.
    """

    def __init__(
        self, threshold: float = 0.8, window: int = 32, tail_steps: int | None = None, max_level: int = 4
    ) -> None:
        super().__init__()
        self.threshold = threshold
        self.window = window
        self.tail_steps = tail_steps
        self.max_level = max_level
        self.level = 0
        self.results: deque[bool] = deque(maxlen=window)
        self._tails: list[deque] = []

    def _on_training_start(self) -> None:
        cfg = self.training_env.get_attr("cfg")[0]
        self.level = int(cfg.curriculum_level)
        if self.tail_steps is None:
            self.tail_steps = cfg.success_tail_steps
        self._tails = [deque(maxlen=self.tail_steps) for _ in range(self.training_env.num_envs)]

    def _on_step(self) -> bool:
        infos = self.locals["infos"]
        dones = self.locals["dones"]
        for i, info in enumerate(infos):
            self._tails[i].append(
                (
                    info["stick_fraction"],
                    info["wob"],
                    info["wob_target"],
                    info["mean_bit_speed"],
                    info["bit_speed_target"],
                )
            )
            if dones[i]:
                tail = np.array(self._tails[i])
                self.results.append(tail_success(tail[:, 0], tail[:, 1], tail[0, 2], tail[:, 3], tail[0, 4]))
                self._tails[i].clear()
        if len(self.results) == self.window and np.mean(self.results) >= self.threshold and self.level < self.max_level:
            self.level += 1
            self.training_env.set_attr("curriculum_level", self.level)
            self.results.clear()
        if self.results:
            self.logger.record("curriculum/level", self.level)
            self.logger.record("curriculum/success_rate", float(np.mean(self.results)))
        return True
