import numpy as np
import pytest

from drill_env.dynamics.model import simulate
from drill_env.dynamics.sensors import delayed, encoder_counts, encoder_speed, measure
from drill_env.params import preset


def test_encoder_speed_of_constant_rotation_is_exact_to_one_count():
    cpr, ts, w = 2048.0, 1e-3, 3.7
    t = np.arange(0, 1.0, ts)
    counts = encoder_counts(w * t, cpr)
    speed = encoder_speed(counts, cpr, ts)[1:]
    resolution = 2 * np.pi / (cpr * ts)
    assert np.all(np.abs(speed - w) <= resolution + 1e-12)
    assert speed.mean() == pytest.approx(w, abs=resolution / len(speed) * 2)
    # the readings are whole multiples of the resolution (quantised)
    assert np.allclose(speed / resolution, np.round(speed / resolution))


def test_encoder_counts_floor_negative_angles():
    assert list(encoder_counts(np.array([-1e-9, 0.0, 2 * np.pi]), 4.0)) == [-1, 0, 4]


def test_delay_holds_first_value():
    x = np.arange(5.0)
    assert list(delayed(x, 2)) == [0.0, 0.0, 0.0, 1.0, 2.0]
    assert list(delayed(x, 0)) == list(x)


def test_measurements_are_seeded_and_delayed():
    q = preset("rig-shaft1").replace(measurement_delay=5e-3, current_noise_std=0.05)
    traj = simulate(q, 2.0)
    a = measure(traj, np.random.default_rng(3))
    b = measure(traj, np.random.default_rng(3))
    c = measure(traj, np.random.default_rng(4))
    np.testing.assert_array_equal(a.current, b.current)
    assert not np.array_equal(a.current, c.current)
    undelayed = measure(
        traj.__class__(**{**traj.__dict__, "params": q.replace(measurement_delay=0.0)}), np.random.default_rng(3)
    )
    np.testing.assert_array_equal(a.top_speed[5:], undelayed.top_speed[:-5])
    # delayed noise: against the delayed true current it is zero-mean with the set spread
    true_delayed = delayed(np.interp(a.t, traj.t, traj.current), 5)
    noise = a.current - true_delayed
    assert np.std(noise) == pytest.approx(0.05, rel=0.15)
    assert abs(np.mean(noise)) < 4 * 0.05 / np.sqrt(len(noise))
    # and it is white: neighbouring samples are uncorrelated (a held or filtered noise is not)
    assert abs(np.corrcoef(noise[:-1], noise[1:])[0, 1]) < 0.1
