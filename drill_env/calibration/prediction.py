"""What a model predicts for a record, run either way ``validate`` runs it: replayed, or free-running.

:func:`predict_record` makes every run of the model that a validation compares, in one
place: the replay against the record's top speed, or the free run over the whole record,
each window's own free run and the stall margin. What follows (the window measures, the
stalls and the report) works on the :class:`Prediction` alone, not on the parameters.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from drill_env.calibration.closed_loop import closed_loop_windows, free_run_with_wob
from drill_env.calibration.fit_data import FitData, record_windows
from drill_env.calibration.free_run import stall_margin
from drill_env.calibration.replay_fit import predict_replay
from drill_env.params import ModelParams

__all__ = ["MODES", "Prediction", "check_mode", "predict_record"]

MODES = ("replay", "closed-loop")
"""How a validation runs the model: driven by the record's top speed, or on its own at its voltage."""


def check_mode(mode: str) -> None:
    """Refuse a ``mode`` that is not one of :data:`MODES`, naming the allowed ones."""
    if mode not in MODES:
        raise ValueError(f"mode = {mode!r} is not allowed: {' or '.join(repr(m) for m in MODES)}")


@dataclass
class Prediction:
    """A model's runs against one record.

    ``signals``: the predicted ``bit_speed`` and ``bit_torque`` over the record (and, run
    free, its own ``top_speed``); ``wob_seen``: the WOB the model's bit bore (the record's in
    a replay; run free, the command it was fed plus its own response); ``window_runs``: run
    free, each window's own run (10 Hz low-passed signals), else ``None``; ``stall_margin``:
    run free, :func:`~drill_env.calibration.free_run.stall_margin`, else ``None``.
    """

    signals: dict[str, np.ndarray]
    wob_seen: np.ndarray
    window_runs: list[dict[str, np.ndarray]] | None = None
    stall_margin: dict[str, Any] | None = None


def predict_record(
    params: ModelParams, data: FitData, *, mode: str, wob: str, window_s: float, margin: bool = True
) -> Prediction:
    """Every run of ``params`` a validation of ``data`` compares (``mode`` one of :data:`MODES`).

    Free-running, ``wob`` says what the model is fed (see
    :data:`~drill_env.calibration.closed_loop.CLOSED_LOOP_WOB`); each window of
    ``window_s`` gets its own run from the record's state there, and ``margin`` adds the
    stall margin (a batch of whole-record runs with the bit's friction scaled).
    """
    check_mode(mode)
    if mode == "replay":
        return Prediction(predict_replay(params, data), data.record.wob)
    signals, wob_seen = free_run_with_wob(params, data, wob)
    runs = closed_loop_windows([params], data, record_windows(data, window_s), wob)[0]
    return Prediction(signals, wob_seen, runs, stall_margin(params, data, wob) if margin else None)
