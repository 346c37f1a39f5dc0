"""Stalls (top and bit stopped together) told apart from sticks (the bit alone), and validate's report of them."""

import json

import numpy as np
import pytest

from drill_env.calibration.calibrate import validate
from drill_env.calibration.metrics import (
    STALL_MIN_S,
    SWING_TARGET,
    breakaway,
    long_sticks,
    stall_phases,
    window_measures,
)
from drill_env.calibration.record import load_record, shipped_record_path
from drill_env.cli import main
from drill_env.params import preset

FS = 1000.0
N = 4000  # 4 s at 1 kHz, one validation window


def _signals() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A 10 Hz low-passed-like window: top turning at 8 rad/s, bit stick-slipping with brief sticks every 0.4 s."""
    t = np.arange(N) / FS
    top = np.full(N, 8.0)
    # brief sticks (0.05 s below the threshold each) while the top turns: sticks, never stalls
    bit = np.where((t % 0.4) < 0.05, 0.1, 12.0)
    torque = np.full(N, 2.5)
    return top, bit, torque


def test_a_joint_stop_of_one_second_is_one_stall_of_one_second():
    top, bit, torque = _signals()
    bit[900:2100] = 0.05  # the bit stuck 0.9-2.1 s; the top only 1.0-2.0 s: the stall is where both stop
    top[1000:2000] = 0.1
    stalls = stall_phases(top, bit, FS)
    assert len(stalls) == 1
    (a, b) = stalls[0]
    assert a == pytest.approx(1.0, abs=1 / FS) and b - a == pytest.approx(1.0, abs=1 / FS)
    m = window_measures(bit, torque, FS, top)
    assert m["n_stalls"] == 1
    assert m["longest_stall_s"] == pytest.approx(1.0, abs=1 / FS)
    assert m["stall_fraction"] == pytest.approx(0.25, abs=1 / N)
    # the stall lies inside a long stick of 1.2 s, the bit's own
    assert long_sticks(bit, FS) == [pytest.approx([0.9, 2.1], abs=1 / FS)]
    # times count from t0, as long_sticks' do
    assert stall_phases(top, bit, FS, t0=12.0)[0][0] == pytest.approx(13.0, abs=1 / FS)


def test_the_bit_stuck_while_the_top_turns_is_a_stick_not_a_stall():
    top, bit, torque = _signals()
    bit[1100:2100] = 0.05  # stuck a whole second, the top turning on at 8 rad/s
    assert stall_phases(top, bit, FS) == []
    m = window_measures(bit, torque, FS, top)
    assert m["longest_stick_s"] == pytest.approx(1.0, abs=1 / FS) and m["n_sticks"] > 1
    assert (m["n_stalls"], m["longest_stall_s"], m["stall_fraction"]) == (0, 0.0, 0.0)
    # the top stopped with the bit turning is no stall either: it takes both
    top2, bit2, _ = _signals()
    top2[1000:2000] = 0.1
    assert stall_phases(top2, bit2, FS) == []


def test_a_short_joint_stop_is_no_stall():
    top, bit, torque = _signals()
    bit[1000:1300] = 0.05
    top[1000:1300] = 0.1  # 0.3 s of both stopped: shorter than STALL_MIN_S
    assert STALL_MIN_S == 0.5
    assert stall_phases(top, bit, FS) == []
    assert window_measures(bit, torque, FS, top)["n_stalls"] == 0
    # seen, and left out only for its length
    assert stall_phases(top, bit, FS, min_s=0.25) == [pytest.approx([1.0, 1.3], abs=1 / FS)]


def test_window_measures_without_the_top_speed_have_no_stall_measures():
    top, bit, torque = _signals()
    assert not {"n_stalls", "longest_stall_s", "stall_fraction"} & set(window_measures(bit, torque, FS))
    with pytest.raises(ValueError, match="sampled alike"):
        stall_phases(top[:-1], bit, FS)


def test_break_away_reads_the_regular_sticks_line_and_sets_a_long_stick_against_it():
    """Sticks that break away on T_b = 0.02 W^0.8, and one long stick that holds 1.5 times its line."""
    rng = np.random.default_rng(3)
    t = np.arange(20000) / FS
    bit = np.full_like(t, 12.0)
    torque = np.full_like(t, 1.5)
    wob = np.full_like(t, 550.0)
    onsets = np.arange(0.2, 15.0, 0.4)
    for a in onsets:  # 0.05 s sticks, the torque rising to the break-away 20 ms before the stick ends
        i0, i1 = int(a * FS), int((a + 0.05) * FS)
        w = 450.0 + 250.0 * rng.random()
        bit[i0:i1] = 0.1
        # the load's level held 40 ms on either side: what breakaway's filter reads is the level
        wob[i0 - 40 : i1 + 40] = w
        torque[i0 : i1 - 20] = np.linspace(2.0, 0.02 * w**0.8, i1 - 20 - i0)
        torque[i1 - 20 : i1 + 20] = 0.02 * w**0.8
    i0, i1 = int(16.0 * FS), int(17.2 * FS)  # the long stick: 1.2 s at 600 N, holding 1.5 x the line
    level = 1.5 * 0.02 * 600.0**0.8
    bit[i0:i1], wob[i0 - 100 : i1 + 100] = 0.05, 600.0
    torque[i0:i1] = level
    torque[i0 - 100 : i0] = np.linspace(1.5, level, 100)  # ramps: a step would ring in the filter
    torque[i1 : i1 + 100] = np.linspace(level, 1.5, 100)
    ba = breakaway(bit, torque, wob, FS)
    reg = ba["regular"]
    assert reg["count"] == len(onsets)
    assert reg["wob_exponent"] == pytest.approx(0.8, abs=0.01) and reg["r"] > 0.99
    assert reg["duration_median_s"] == pytest.approx(0.05, abs=2 / FS)
    (long,) = ba["long"]
    assert long["start_s"] == pytest.approx(16.0, abs=1 / FS) and long["duration_s"] == pytest.approx(1.2, abs=1 / FS)
    assert long["torque_Nm"] / long["line_torque_Nm"] == pytest.approx(1.5, rel=0.01)
    at_wob = [w for a in onsets for w in [wob[int(a * FS)]] if w >= 600.0]
    assert long["regular_at_wob"] == len(at_wob) > 0
    assert long["regular_at_wob_max_Nm"] <= 1.01 * 0.02 * 700.0**0.8  # the filter rings a little
    assert breakaway(np.full_like(t, 5.0), torque, wob, FS) is None  # never stuck
    # one WOB throughout (a free run fed a held WOB): the sticks are counted, no line is fitted
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        held = breakaway(bit, torque, np.full_like(t, 550.0), FS)
    assert held["regular"]["count"] == len(onsets) and held["regular"]["wob_exponent"] is None
    assert held["long"][0]["line_torque_Nm"] is None


def test_break_away_sets_the_wob_a_long_stick_began_at_against_the_regular_sticks():
    """The approach WOB is the slip's before the stick: a long stick begun above every regular one is named so."""
    t = np.arange(20000) / FS
    bit = np.full_like(t, 12.0)
    torque = np.full_like(t, 1.5)
    wob = np.full_like(t, 550.0)
    for a in np.arange(0.5, 14.0, 0.5):  # regular sticks, each begun from a slip at 550-600 N
        i0, i1 = int(a * FS), int((a + 0.05) * FS)
        wob[i0 - 300 : i1] = 550.0 + 50.0 * (a % 1.0)
        bit[i0:i1] = 0.1
        torque[i0:i1] = np.linspace(2.0, 2.6, i1 - i0)
    i0, i1 = int(16.0 * FS), int(17.0 * FS)  # the long stick, begun from a slip at 650 N
    wob[i0 - 400 : i1] = 650.0
    bit[i0:i1] = 0.05
    torque[i0:i1] = 3.0
    (long,) = breakaway(bit, torque, wob, FS)["long"]
    assert long["approach_wob_N"] == pytest.approx(650.0, abs=1.0) and long["regular_approached_at_or_above"] == 0
    reg = breakaway(bit, torque, wob, FS)["regular"]
    assert reg["approach_wob_max_N"] == pytest.approx(575.0, abs=1.0)
    # begun at the regular sticks' own WOB, it is counted among them
    wob[i0 - 400 : i1] = 560.0
    assert breakaway(bit, torque, wob, FS)["long"][0]["regular_approached_at_or_above"] > 0


def test_the_long_records_long_stick_is_a_measured_stall_and_replay_cannot_tell_one():
    """Through the 36 s record's long stick the motor stood still too: the cleaned top speed averages near 0."""
    report, _, _ = validate(preset("rig-calibrated"), load_record(shipped_record_path("long")))
    whole = report["whole_record"]
    stalls = whole["stalls"]
    assert len(stalls["measured"]) == 1
    a, b = stalls["measured"][0]
    assert 16.0 <= a <= 16.3 and 1.2 <= b - a <= 1.5
    (stick,) = whole["long_sticks"]["measured"]
    assert stick[0] <= a and b <= stick[1]  # a stall is a stick with the top stopped too
    held = whole["stall_loads"]["measured"][0]
    assert held["torque_Nm"] == pytest.approx(3.8, abs=0.1) and held["wob_N"] == pytest.approx(650, abs=10)
    # replay drives the bit with the record's top speed: no predicted stall to report, and why
    assert stalls["predicted"] is None and whole["stall_loads"]["predicted"] is None
    assert "top speed" in stalls["reason"] and "closed-loop" in stalls["reason"]
    # the stall held a third more than regular sticks at its WOB or above broke away at
    (long,) = whole["breakaway"]["measured"]["long"]
    assert long["torque_Nm"] > 1.2 * long["regular_at_wob_max_Nm"] and long["regular_at_wob"] >= 5
    # and it began from the record's heaviest slip: no regular stick began at its WOB (647 N, at most 611 N)
    assert long["regular_approached_at_or_above"] == 0
    assert long["approach_wob_N"] > 1.04 * whole["breakaway"]["measured"]["regular"]["approach_wob_max_N"]


def test_closed_loop_validate_reports_the_top_swing_and_stalls_per_window(tmp_path, capsys):
    path = tmp_path / "val.json"
    data = shipped_record_path("long")
    args = ["validate", "--model", str(data.parent / "rig-calibrated.yaml"), "--data", str(data)]
    assert main([*args, "--mode", "closed-loop", "--json", str(path)]) == 0
    out = capsys.readouterr().out
    rep = json.loads(path.read_text())
    rows = [*rep["windows"], rep["whole_record"]]
    for w in rows:
        m, p = w["measured"]["top_speed_swing"], w["predicted"]["top_speed_swing"]
        err = w["errors"]["top_speed_swing"]
        assert err["error"] == pytest.approx(abs(p - m) / m) and err["limit"] == SWING_TARGET
        assert err["ok"] is (err["error"] <= SWING_TARGET)
        assert {"n_stalls", "longest_stall_s", "stall_fraction"} <= set(w["measured"]) & set(w["predicted"])
    assert {w["errors"]["top_speed_swing"]["ok"] for w in rep["windows"]} == {True, False}  # both kinds shown
    assert rep["whole_record"]["top_speed_swing_ok"] is rep["whole_record"]["errors"]["top_speed_swing"]["ok"]
    assert "top_speed_swing" in rep["summary"]["all_within_targets"]
    by_window = {w["t0"]: w for w in rep["windows"]}
    assert by_window[16.0]["measured"]["n_stalls"] == 1 and by_window[12.0]["measured"]["n_stalls"] == 0
    stalls = rep["whole_record"]["stalls"]
    assert isinstance(stalls["predicted"], list) and stalls["reason"] is None
    assert len(stalls["measured"]) == 1
    # the printed table: a top-swing column (the sixth cell, 22 wide after the 9-wide label), * where it misses
    lines = out.splitlines()
    assert lines[0][10 + 23 * 5 : 10 + 23 * 6].strip() == "top swing"
    for line, w in zip(lines[1 : len(rows) + 1], rows):
        cell = line[10 + 23 * 5 : 10 + 23 * 6]
        m, p = w["measured"]["top_speed_swing"], w["predicted"]["top_speed_swing"]
        assert cell.split()[0] == f"{m:.4g}/{p:.4g}"
        assert cell.rstrip().endswith("*") is (not w["errors"]["top_speed_swing"]["ok"])
    assert "stalls of 0.5 s or longer, measured: 16.2" in out
    assert "stalls of 0.5 s or longer, predicted: " in out
    assert "break-away, measured: " in out and "  long stick 16.0" in out
    assert "stall margin (measured WOB; the bit's friction x0.8 to x1.25): stalls from x1.2" in out
    # the setpoint the free-run fit feeds, as validate's WOB too
    assert main([*args, "--mode", "closed-loop", "--wob", "setpoint"]) == 0
    assert "closed loop (setpoint WOB)" in capsys.readouterr().out
    # replay says it cannot tell a stall
    assert main([*args, "--mode", "replay"]) == 0
    assert "stalls of 0.5 s or longer, predicted: cannot tell (replay imposes" in capsys.readouterr().out
