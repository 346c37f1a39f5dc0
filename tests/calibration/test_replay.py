"""Replay against an independent reference: SciPy's solve_ivp with events on the driven bit."""

import numpy as np
import pytest

from drill_env.calibration.replay import replay
from drill_env.calibration.scipy_replay import scipy_replay
from drill_env.params import preset

DT = 1e-3


@pytest.mark.parametrize(
    ("model", "wob"), [("rig-calibrated", 560.0), ("rig-calibrated", 700.0), ("rig-calibrated-memory", 620.0)]
)
def test_replay_matches_solve_ivp_with_events(model, wob):
    """The kernel's replay (a WOB law, and friction with memory) against SciPy with events."""
    q = preset(model)
    t = np.arange(0.0, 3.0, DT)
    top = 8.0 + 5.0 * np.sin(2 * np.pi * 2.6 * t)
    wobs = wob * (1.0 + 0.05 * np.sin(2 * np.pi * 2.6 * t + 1.0))  # the WOB swings with the cycle too
    start = (8.0, q.R_b * wobs[0] * q.friction_coefficient(8.0))
    ref = scipy_replay(q, t, top, wobs, start)
    res = replay(q, top, wobs, DT, start)
    stuck = ref == 0.0
    assert 0.02 < stuck.mean() < 0.6  # the driven bit sticks and slips
    assert np.max(np.abs(res.bit_speed - ref)) < 0.02 * np.max(ref)
    assert np.mean(res.mode == 0) == pytest.approx(stuck.mean(), abs=0.005)
