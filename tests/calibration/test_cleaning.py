"""Glitch and burst rejection: injected faults are gone, everything else is untouched."""

import numpy as np

from drill_env.calibration.cleaning import clean_record, reject_bursts, reject_glitches
from drill_env.calibration.record import Record, stick_onsets
from drill_env.calibration.signals import onset_times, stick_phases, stuck_mask


def test_shipped_record_glitches_are_the_encoder_spikes(shipped):
    cleaned = clean_record(shipped)
    counts = cleaned.summary()
    # three spikes to about -20 rad/s in the top speed, nothing in the other channels
    assert counts["bit_speed"] == counts["bit_torque"] == counts["wob"] == 0
    assert 20 < counts["top_speed"] < 150
    assert shipped.top_speed.min() < -15 and cleaned.record.top_speed.min() > -1.0


def test_injected_spikes_and_burst_are_removed_and_the_rest_untouched(shipped):
    rng = np.random.default_rng(7)
    base, _ = reject_glitches(shipped.top_speed, 1000.0)  # a clean top speed to start from
    dirty = base.copy()
    spikes = [1200, 3400, 5600, 9100, 13000]
    for k in spikes:
        width = int(rng.integers(1, 5))
        dirty[k : k + width] = -20.0 + rng.normal(0, 0.5, width)
    burst = slice(6500, 7800)  # 1.3 s of a noisy encoder
    dirty[burst] += rng.normal(0, 4.0, burst.stop - burst.start)
    x, m_g = reject_glitches(dirty, 1000.0)
    cleaned, m_b = reject_bursts(x, 1000.0)
    mask = m_g | m_b
    for k in spikes:
        assert mask[k], k
        assert abs(cleaned[k] - base[k]) < 1.5
    assert mask[burst].mean() > 0.95
    assert np.sqrt(np.mean((cleaned[burst] - base[burst]) ** 2)) < 1.0
    # untouched outside the mask, and the mask stays close to the faults
    assert np.array_equal(cleaned[~mask], dirty[~mask])
    near = np.zeros_like(mask)
    for k in spikes:
        near[k - 30 : k + 30] = True
    near[burst.start - 200 : burst.stop + 200] = True
    assert not (mask & ~near).any()


def test_clean_signal_is_left_alone():
    t = np.arange(8000) / 1000.0
    x = 8.0 + 5.0 * np.sin(2 * np.pi * 2.7 * t) + 2.0 * np.sin(2 * np.pi * 8.1 * t)
    y, mask = reject_glitches(x, 1000.0)
    z, burst = reject_bursts(y, 1000.0)
    assert not mask.any() and not burst.any() and np.array_equal(z, x)


def test_stuck_is_the_10hz_lowpassed_bit_speed_below_half_a_rad_per_s():
    fs = 1000.0
    t = np.arange(4000) / fs
    # stuck for 0.1 s of every 0.5 s, sliding at 10 rad/s in between
    phase = (t % 0.5) / 0.5
    w = np.where(phase < 0.2, 0.0, 10.0 * np.sin(np.pi * (phase - 0.2) / 0.8))
    stuck = stuck_mask(w, fs)
    assert 0.12 < stuck.mean() < 0.24
    assert not stuck[(phase > 0.4) & (phase < 0.9)].any()
    onsets = np.asarray(stick_onsets(type("R", (), {"bit_speed": w, "dt": 1 / fs})()))
    np.testing.assert_allclose(np.diff(onsets), 0.5, atol=2e-3)


def test_stick_phases_merge_filter_ripple_and_keep_the_window_edges():
    fs = 1000.0
    stuck = np.zeros(3000, dtype=bool)
    stuck[:50] = True  # a phase already running at the first sample
    stuck[500:800] = True
    stuck[805:1200] = True  # 5 ms of slip (ripple, < MIN_SLIP_S): the same phase
    stuck[2000:2040] = True
    stuck[2900:] = True  # still running at the last sample
    phases = stick_phases(stuck, fs)
    np.testing.assert_allclose(phases, [[0.0, 0.05], [0.5, 1.2], [2.0, 2.04], [2.9, 3.0]])
    # onsets: the phase running at the start has none
    np.testing.assert_allclose(onset_times(stuck, fs), [0.5, 2.0, 2.9])
    assert stick_phases(np.zeros(10, dtype=bool), fs).shape == (0, 2)


def test_encoder_dither_at_standstill_keeps_the_angle_and_a_lone_glitch_is_filled():
    """A standing shaft read as +2 rad/s with bursts at -18 (mean 0, as on the 36 s record) must not turn."""
    fs = 1000.0
    t = np.arange(6000) / fs
    speed = np.where((t > 2.0) & (t < 3.5), 0.0, 8.0 + 2.0 * np.sin(2 * np.pi * 1.3 * t))
    raw = speed + np.random.default_rng(0).normal(0.0, 0.05, len(t))  # encoder noise
    still = np.flatnonzero((t > 2.0) & (t < 3.5))
    raw[still] = np.where(np.arange(len(still)) % 30 >= 27, -18.0, 2.0)  # angle kept: 27 x 2 - 3 x 18 = 0
    raw[4500] = -20.0  # a lone glitch while turning
    rec = Record(
        t=t, top_speed=raw, bit_speed=speed, bit_torque=np.ones_like(t), wob=np.full_like(t, 500.0), source="x"
    )
    cleaned = clean_record(rec)
    top = cleaned.record.top_speed
    # the standstill: no angle gained (filling the negative readings alone would add 3 rad)
    around = (t > 1.5) & (t < 4.0)
    assert abs(np.sum(top[around] - raw[around]) / fs) < 0.05
    assert abs(np.mean(top[still[100:-100]])) < 0.1
    assert cleaned.averaged["top_speed"][still].all()
    # the lone glitch is replaced from its neighbours, and the averaged stretch is not left out of the cost
    assert cleaned.masks["top_speed"][4500] and abs(top[4500] - speed[4500]) < 0.3
    assert not cleaned.rejected[still[200:-200]].any()
    assert cleaned.summary()["top_speed_dither"] > 1400
