"""The record's drive line by equation error, and what a stall holds against it."""

import numpy as np

from drill_env.calibration.metrics import drive_line


def _line_record(u0: float, c_m: float, j_top: float, fs: float = 1000.0, seconds: float = 8.0):
    """A top whose speed swings as a DC drive at constant voltage drives it against a known torque."""
    t = np.arange(int(seconds * fs)) / fs
    w = 8.0 + 3.0 * np.sin(2 * np.pi * 2.7 * t) + 1.0 * np.sin(2 * np.pi * 0.9 * t + 0.3)
    dw = np.gradient(w, 1.0 / fs)
    torque = u0 - c_m * w - j_top * dw
    return t, w, torque


def test_a_known_drive_line_is_recovered():
    t, w, torque = _line_record(3.6, 0.17, 0.0025)
    line = drive_line(t, w, torque, 1000.0)
    assert abs(line["stall_torque_Nm"] - 3.6) < 0.01
    assert abs(line["damping_Nms_per_rad"] - 0.17) / 0.17 < 0.01
    assert abs(line["top_inertia_kgm2"] - 0.0025) / 0.0025 < 0.05
    assert line["r2"] > 0.99
    assert line["stalls"] == []


def test_a_stall_held_above_the_line_is_reported_above_it():
    fs = 1000.0
    t, w, torque = _line_record(3.6, 0.17, 0.0025)
    bit = w.copy()
    stop = (t >= 3.0) & (t < 4.2)  # the whole string stands for 1.2 s, held at 3.8 N m
    w[stop], bit[stop], torque[stop] = 0.0, 0.0, 3.8
    line = drive_line(t, w, torque, fs, bit)
    assert len(line["stalls"]) == 1
    st = line["stalls"][0]
    assert 1.0 < st["end_s"] - st["start_s"] < 1.3
    assert abs(st["torque_Nm"] - 3.8) < 0.05
    assert st["over_line"] > 0.1  # a limit below the line could not hold this


def test_a_top_that_never_turns_identifies_no_drive():
    t = np.arange(4000) / 1000.0
    assert drive_line(t, np.zeros_like(t), np.full_like(t, 2.0), 1000.0) is None


def test_the_shipped_record_stalls_above_its_drive_line(shipped_long):
    rec = shipped_long
    line = drive_line(rec.t, rec.top_speed, rec.bit_torque, 1.0 / rec.dt, rec.bit_speed)
    assert 3.4 < line["stall_torque_Nm"] < 3.9 and line["r2"] > 0.8
    assert len(line["stalls"]) == 1
    assert line["stalls"][0]["over_line"] > 0.05


def test_each_windows_stall_torque_follows_a_drive_that_steps_between_windows():
    fs = 1000.0
    t, w, torque = _line_record(3.6, 0.17, 0.0025)
    torque[t >= 4.0] += 0.2  # the voltage steps up at the second window: its line sits 0.2 N m higher
    line = drive_line(t, w, torque, fs, window_s=4.0)
    first, second = (win["stall_torque_Nm"] for win in line["windows"])
    assert abs(first - 3.6) < 0.03 and abs(second - 3.8) < 0.03
    assert [(win["t0"], win["t1"]) for win in line["windows"]] == [(0.0, 4.0), (4.0, 8.0)]
    assert "windows" not in drive_line(t, w, torque, fs)  # only when asked


def test_the_slip_torque_leaves_the_sticks_out():
    from drill_env.calibration.metrics import wob_answer

    fs = 1000.0
    t = np.arange(8000) / fs
    stuck = (t % 2.0) < 0.4  # a fifth of the time stuck, at 4 N m; slipping at 2 N m
    bit = np.where(stuck, 0.0, 10.0)
    torque = np.where(stuck, 4.0, 2.0)
    wob = np.full_like(t, 600.0)
    answer = wob_answer(t, wob, bit, torque, fs)
    for win in answer["windows"] + [answer["record"]]:
        assert abs(win["slip_torque_Nm"] - 2.0) < 0.1  # the mean of all would be 2.4
    assert wob_answer(t, wob, np.zeros_like(t), torque, fs)["record"]["slip_torque_Nm"] is None
