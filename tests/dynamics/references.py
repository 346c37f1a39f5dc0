"""Checks the memory laws' tests share: a run against SciPy's, continued cycles against simulated ones."""

import numpy as np
import pytest

from drill_env.dynamics.model import StateIndex, simulate
from drill_env.dynamics.scipy_reference import simulate_reference


def assert_switches_match_scipy(q, traj, t_end: float) -> None:
    """``traj`` (the kernels' run of ``q`` for ``t_end``) switches when SciPy's does and ends at its contact age."""
    ref = simulate_reference(q, t_end, rtol=1e-11, atol=1e-11)
    assert [e.kind for e in traj.events] == ref.event_kind and len(ref.event_t) > 20
    np.testing.assert_allclose([e.t for e in traj.events], ref.event_t, rtol=1e-5)
    # SciPy's state has no drive current or top angle: its contact age is its last coordinate
    assert traj.states[-1, StateIndex(q.n_disks).contact_age] == pytest.approx(ref.final_state[-1], rel=1e-5)


def assert_cycles_repeat_with_their_period(q, ss, targets: tuple[float, ...]) -> None:
    """The continued stick-slip cycles ``ss`` nearest each WOB in ``targets`` are the ones ``q`` settles on."""
    values = np.array([ss.value(pt) for pt in ss.branch.points])
    for target in targets:
        pt = ss.branch.points[int(np.argmin(np.abs(values - target)))]
        t_sl, t_st = ss.durations(pt)
        traj = simulate(q, 30.0, wob=ss.value(pt))
        entries = [e.t for e in traj.events if e.kind == "slip->stick" and e.t > 15.0]
        assert np.diff(entries)[-5:] == pytest.approx(t_sl + t_st, rel=1e-5)
