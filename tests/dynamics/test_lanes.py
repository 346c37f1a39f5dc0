"""The SIMD-lane batch kernel against the scalar one, and its exponential against libm."""

import numpy as np
import pytest
from numba import njit

from drill_env.dynamics import kernels as K
from drill_env.dynamics.lanes import LANES, advance_batch4_lanes, exp_lanes
from drill_env.dynamics.model import batch_kernel, controls, initial_state, pack, simulate_batch
from drill_env.params import preset


@njit(cache=True)
def _exp_all(x: np.ndarray) -> np.ndarray:
    out = np.empty_like(x)
    for i in range(x.shape[0]):
        out[i] = exp_lanes(x[i])
    return out


def test_lane_exponential_is_libms_within_two_ulp():
    x = np.concatenate([np.linspace(-708.0, 5.0, 100_001), -np.random.default_rng(0).exponential(3.0, 50_000)])
    ref = np.exp(x)
    rel = np.abs(_exp_all(x) - ref) / ref
    assert np.max(rel) <= 2 * np.finfo(float).eps
    assert np.isnan(_exp_all(np.array([np.nan]))[0])
    assert _exp_all(np.array([-1000.0]))[0] == pytest.approx(np.exp(-708.0))


def _batch(plist):
    p = np.ascontiguousarray(np.stack([pack(q) for q in plist]))
    ctrl = np.ascontiguousarray(np.stack([controls(q) for q in plist]))
    z0 = np.tile(initial_state(plist[0]), (len(plist), 1))
    return p, ctrl, z0


def _run(kernel, p, ctrl, z0, steps, h=0.01):
    z = z0.copy()
    modes = np.full(len(z), -1, dtype=np.int64)
    stats = np.zeros((len(z), 3))
    kernel(z, modes, p, ctrl, h, steps, stats)
    return z, modes, stats


def test_lanes_follow_the_scalar_kernel_within_rounding():
    """Rotation, stick-slip and sticking; a DC-motor and a torque drive; a Karnopp group and a short last group."""
    field = preset("field")
    wobs = np.random.default_rng(1).uniform(1.0e4, 6.0e4, 3 * LANES + 5)
    wobs[[0, 3]] = 2.0e3  # low enough to rotate after the start-up stick
    plist = [field.replace(wob=float(w)) for w in wobs]
    plist[LANES : 2 * LANES] = [q.replace(drive="torque", torque=9000.0) for q in plist[LANES : 2 * LANES]]
    plist[2 * LANES + 3] = plist[2 * LANES + 3].replace(bit_law="karnopp")  # the whole group goes scalar
    p, ctrl, z0 = _batch(plist)
    ref = _run(K.advance_batch4, p, ctrl, z0, 5000)
    ours = _run(advance_batch4_lanes, p, ctrl, z0, 5000)
    stuck = ref[2][:, 0] / 50.0
    assert (stuck < 0.05).any() and ((stuck > 0.05) & (stuck < 0.95)).any() and (stuck > 0.999).any()
    np.testing.assert_array_equal(ours[1], ref[1])  # modes
    np.testing.assert_array_equal(ours[2][:, 1:], ref[2][:, 1:])  # stick entries and switches
    np.testing.assert_allclose(ours[2][:, 0], ref[2][:, 0], rtol=0, atol=1e-9)  # stuck time (s)
    scale = np.max(np.abs(ref[0]), axis=0) + 1.0
    assert np.max(np.abs(ours[0] - ref[0]) / scale) < 1e-9
    # the Karnopp group and the short last group take the scalar kernel itself: equal bit for bit
    for b in list(range(2 * LANES, 3 * LANES)) + list(range(3 * LANES, len(plist))):
        np.testing.assert_array_equal(ours[0][b], ref[0][b])


def test_parallel_batches_of_four_disk_strings_use_the_lanes():
    field = preset("field")
    assert batch_kernel(64, 4) is advance_batch4_lanes
    assert batch_kernel(1, 4) is K.advance_batch_serial4
    assert batch_kernel(64, 2) is K.advance_batch
    assert batch_kernel(64, 4, lanes=False) is K.advance_batch4
    # simulate_batch through the lanes agrees with the scalar kernel's stuck time
    plist = [field.replace(wob=float(w)) for w in np.linspace(1.5e4, 4.5e4, 2 * LANES)]
    z0 = np.tile(initial_state(field), (len(plist), 1))
    _, _, stats = simulate_batch(plist, z0, 20.0, time_step=0.01)
    p, ctrl, _ = _batch(plist)
    ref = _run(K.advance_batch4, p, ctrl, z0, 2000)
    np.testing.assert_allclose(stats[:, 0], ref[2][:, 0], atol=1e-9)
    # lanes=False: the scalar kernel, each string bit for bit its own single run
    scalar, _, _ = simulate_batch(plist, z0, 20.0, time_step=0.01, lanes=False)
    for i in (0, len(plist) - 1):
        single, _, _ = simulate_batch(plist[i], z0[i : i + 1], 20.0, time_step=0.01)
        np.testing.assert_array_equal(scalar[i], single[0])
