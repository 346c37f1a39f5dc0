"""Pseudo-arclength continuation's step control: a branch whose step collapses ends as stalled."""

import numpy as np

from drill_env.continuation.palc import STALLED, Settings, continue_branch


def circle(u):
    return np.array([u[0] ** 2 + u[1] ** 2 - 1.0])


def exact(u):
    return np.array([[2.0 * u[0], 2.0 * u[1]]])


def five_times_too_steep(u):
    # Newton then converges only linearly (each step a fifth of the true one), as it does
    # near a singular end of a branch: the step is halved and never grows back
    return 5.0 * exact(u)


def test_a_branch_whose_newton_converges_linearly_stalls_and_an_exact_one_does_not():
    settings = Settings(ds=0.02, ds_max=0.1, max_points=400, newton_tol=1e-10)
    start, up = np.array([1.0, 0.0]), np.array([0.0, 1.0])
    good = continue_branch(circle, exact, start, up, settings)
    assert good.stop_reason == f"reached max_points = {settings.max_points}"
    bad = continue_branch(circle, five_times_too_steep, start, up, settings)
    assert bad.stop_reason.startswith(STALLED) and f"for {settings.stall_points} points" in bad.stop_reason
    assert len(bad.points) == settings.stall_points + 1  # the step collapsed at once
    # the points found are on the branch all the same
    assert max(abs(circle(p.u)[0]) for p in bad.points) < 1e-8
