"""The bench's floor kernel is the same string as ours: a ratio against it compares like with like."""

import numpy as np
import pytest

from drill_env.bench_floor import plain_parameters, plain_rk4
from drill_env.dynamics.model import initial_state, simulate
from drill_env.params import preset

H = 1e-3  # small enough that testing switches at step ends costs little accuracy
T_END = 300.0
SETTLE = 100.0


@pytest.mark.parametrize("wob", [3.0e4, 1.5e4])  # stick-slip, and rotation at the paper's string
def test_plain_rk4_simulates_the_same_string_as_the_kernels(wob):
    field = preset("field")
    z = initial_state(field)[:7].copy()
    p = plain_parameters(field, wob)
    n_settle = int(round(SETTLE / H))
    plain_rk4(z, p, H, n_settle)
    stuck, turn = plain_rk4(z, p, H, int(round((T_END - SETTLE) / H)))
    ours = simulate(field, T_END, wob=wob, time_step=H, record_every=100)
    keep = ours.t > SETTLE
    ours_stuck = float(ours.stuck_time[keep].sum()) / (T_END - SETTLE)
    ours_speed = float(np.mean(ours.bit_speed[keep]))
    assert stuck / (T_END - SETTLE) == pytest.approx(ours_stuck, abs=0.002)
    assert turn / (T_END - SETTLE) == pytest.approx(ours_speed, rel=0.002)
    if wob == 3.0e4:
        assert ours_stuck > 0.1  # the case does stick-slip: the switch tests are exercised


def test_plain_parameters_refuse_another_model():
    with pytest.raises(ValueError, match="four-disk string on the torque drive"):
        plain_parameters(preset("rig-shaft1"), 500.0)
