"""Reading records: CSV and MATLAB, column maps and units, and every bad input refused cleanly."""

import math

import numpy as np
import pytest
from scipy.io import savemat

from drill_env.calibration.record import RecordError, load_record, parse_mapping, shipped_record_path
from drill_env.cli import main

from .conftest import write_csv


def test_shipped_record_is_the_papers_stick_slip(shipped):
    assert len(shipped) == 16000 and shipped.dt == pytest.approx(1e-3)
    assert shipped.duration == pytest.approx(15.999)
    assert 500 < np.median(shipped.wob) < 650


def test_csv_and_mat_in_other_units_read_back_to_si(shipped, tmp_path):
    rec = shipped.window(0.0, 3.0)
    rpm = 60.0 / (2.0 * math.pi)
    cols = {
        "time_ms": rec.t * 1e3,
        "motor_rpm": rec.top_speed * rpm,
        "bit_rpm": rec.bit_speed * rpm,
        "tob": rec.bit_torque,
        "wob_kN": rec.wob / 1e3,
    }
    mapping = parse_mapping("t=time_ms,top_speed=motor_rpm,bit_speed=bit_rpm,bit_torque=tob,wob=wob_kN", "columns")
    units = parse_mapping("t=ms,top_speed=rpm,bit_speed=rpm,wob=kN", "units")
    write_csv(tmp_path / "log.csv", cols)
    savemat(tmp_path / "log.mat", cols)
    for name in ("log.csv", "log.mat"):
        got = load_record(tmp_path / name, mapping, units)
        for channel in ("t", "top_speed", "bit_speed", "bit_torque", "wob"):
            np.testing.assert_allclose(
                getattr(got, channel),
                getattr(rec, channel) - (rec.t[0] if channel == "t" else 0),
                rtol=1e-7,
                atol=1e-9,
                err_msg=f"{name}: {channel}",
            )


def _bad_records(shipped, tmp_path):
    rec = shipped.window(0.0, 3.0)
    base = {
        "t_s": rec.t,
        "top_speed_rad_s": rec.top_speed,
        "bit_speed_rad_s": rec.bit_speed,
        "bit_torque_Nm": rec.bit_torque,
        "wob_N": rec.wob,
    }
    cases = {}

    def case(name, changes, message):
        cols = {**base, **changes}
        cols = {k: v for k, v in cols.items() if v is not None}
        path = tmp_path / f"{name}.csv"
        write_csv(path, cols)
        cases[name] = (path, message)

    case("misnamed_column", {"bit_torque_Nm": None, "torque": rec.bit_torque}, "missing column(s) bit_torque")
    t = rec.t.copy()
    t[500], t[501] = t[501], t[500]
    case("time_not_increasing", {"t_s": t}, "t: time is not increasing")
    t = rec.t.copy()
    t[1000:] += 0.0005
    case("irregular_rate", {"t_s": t}, "t: irregular sample rate")
    tq = rec.bit_torque.copy()
    tq[700:760] = np.nan
    case("nan_gap", {"bit_torque_Nm": tq}, "bit_torque: 60 missing (NaN)")
    short = {k: v[:300] for k, v in base.items()}
    case("too_short", short, "complete stick-slip cycle")
    case("rpm_as_rad_s", {"bit_speed_rad_s": rec.bit_speed * 60 / (2 * math.pi)}, "bit_speed: mean")
    t = rec.t.copy()
    t[1500:] += 0.25  # a quarter of a second lost in the logger
    case("time_gap", {"t_s": t}, "t: irregular sample rate: step 0.251 s at t = 1.499 s")
    (tmp_path / "empty.csv").write_text("")
    cases["empty"] = (tmp_path / "empty.csv", "empty.csv: the file is empty")
    (tmp_path / "header_only.csv").write_text(",".join(base) + "\n")
    cases["header_only"] = (tmp_path / "header_only.csv", "header_only.csv: a header row but no data rows")
    return cases


@pytest.mark.parametrize(
    "name",
    [
        "misnamed_column",
        "time_not_increasing",
        "irregular_rate",
        "nan_gap",
        "too_short",
        "rpm_as_rad_s",
        "time_gap",
        "empty",
        "header_only",
    ],
)
def test_bad_record_gets_one_error_line_and_nothing_is_written(shipped, tmp_path, capsys, name):
    path, message = _bad_records(shipped, tmp_path)[name]
    outs = [tmp_path / "out" / f for f in ("m.yaml", "fit.json", "fit.png", "s.csv")]
    code = main(
        [
            "calibrate",
            "--data",
            str(path),
            "--save-model",
            str(outs[0]),
            "--json",
            str(outs[1]),
            "--plot",
            str(outs[2]),
            "--samples",
            str(outs[3]),
            "--quiet",
        ]
    )
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2
    assert len(err) == 1 and message in err[0], err
    assert not (tmp_path / "out").exists()


def test_rpm_message_names_the_fix(shipped, tmp_path, capsys):
    """In Python the fix names the parameter (``units``); on the command line, its flag."""
    path, _ = _bad_records(shipped, tmp_path)["rpm_as_rad_s"]
    with pytest.raises(RecordError, match="pass units bit_speed=rpm") as exc:
        load_record(path)
    assert "--" not in str(exc.value)
    assert main(["validate", "--model", "drill_env/data/rig-calibrated.yaml", "--data", str(path)]) == 2
    assert "pass --units bit_speed=rpm" in capsys.readouterr().err


def test_bad_column_and_unit_maps(shipped, tmp_path):
    with pytest.raises(RecordError, match="unknown channel 'speed'"):
        parse_mapping("speed=x", "columns")
    with pytest.raises(RecordError, match="given twice"):
        parse_mapping("t=a,t=b", "columns")
    with pytest.raises(RecordError, match="wob='lbf' is not allowed"):
        load_record(shipped_record_path(), units={"wob": "lbf"})
    with pytest.raises(RecordError, match="^path .*missing.csv: no such file"):
        load_record(tmp_path / "missing.csv")
    with pytest.raises(RecordError, match="^columns: unknown channel"):
        parse_mapping("speed=x", "columns")


@pytest.mark.parametrize(("order", "cutoff"), [(4, 10.0), (4, 40.0), (3, 7.0)])
def test_lowpass_is_scipys_sosfiltfilt_bit_for_bit(shipped, order, cutoff):
    """The parallel zero-phase filter is SciPy's, on the record's rows and on noise (order 3: a first-order section)."""
    from scipy.signal import butter, sosfiltfilt

    from drill_env.calibration.signals import lowpass

    noise = np.random.default_rng(0).standard_normal((3, 5000))
    rows = np.stack([shipped.bit_speed, shipped.bit_torque, shipped.wob])
    for x in (noise, rows, rows[0, :200]):
        assert np.array_equal(
            lowpass(x, 1000.0, cutoff, order), sosfiltfilt(butter(order, cutoff, fs=1000.0, output="sos"), x)
        )
    nan_row = noise.copy()
    nan_row[1, 100] = np.nan  # a NaN spreads through its row as in SciPy, and no further
    out = lowpass(nan_row, 1000.0, cutoff, order)
    assert np.isnan(out[1]).all() and np.isfinite(out[[0, 2]]).all()
    with pytest.raises(ValueError, match="too short to low-pass"):
        lowpass(noise[0, :10], 1000.0, cutoff, order)
