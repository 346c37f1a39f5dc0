"""Curriculum callback: raise the env's reset level as the training success rate rises."""

from __future__ import annotations

from collections import deque

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback

from agents.metrics import TailJudge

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
        self._judge: TailJudge | None = None

    def _on_training_start(self) -> None:
        cfg = self.training_env.get_attr("cfg")[0]
        self.level = int(cfg.curriculum_level)
        if self.tail_steps is None:
            self.tail_steps = cfg.success_tail_steps
        self._judge = TailJudge(self.training_env.num_envs, self.tail_steps)

    def _on_step(self) -> bool:
        assert self._judge is not None
        for _, success in self._judge.step(self.locals["infos"], self.locals["dones"]):
            self.results.append(success)
        if len(self.results) == self.window and np.mean(self.results) >= self.threshold and self.level < self.max_level:
            self.level += 1
            self.training_env.set_attr("curriculum_level", self.level)
            self.results.clear()
        if self.results:
            self.logger.record("curriculum/level", self.level)
            self.logger.record("curriculum/success_rate", float(np.mean(self.results)))
        return True
