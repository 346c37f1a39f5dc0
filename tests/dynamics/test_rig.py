"""The rig model against the six experimental trends of the paper's twelve tests."""

import pytest

from drill_env.dynamics.rig import run_rig_tests


@pytest.fixture(scope="module")
def tests():
    return {(r.shaft, r.level, r.target_speed): r for r in run_rig_tests()}


def test_each_test_runs_at_its_motor_speed_within_the_voltage_limit(tests):
    assert len(tests) == 12
    for r in tests.values():
        assert r.summary["mean_table_speed"] == pytest.approx(r.target_speed, abs=0.05)
        assert 0 < r.voltage <= 12.0


def test_trend1_shaft1_sticks_in_every_test(tests):
    assert all(r.sticks and r.summary["min_bit_speed"] == 0.0 for (s, _, _), r in tests.items() if s == 1)


def test_trend2_shaft2_sticks_least_and_only_with_high_friction(tests):
    # the paper: shaft 2 reaches zero speed only at level 3. The model reproduces level 1
    # (no sticking) and level 3 (sticking) but also sticks at level 2 (see docs/rig.md)
    for speed in (2.7, 5.3):
        assert not tests[(2, 1, speed)].sticks
    for speed in (2.7, 4.6):
        assert tests[(2, 3, speed)].sticks
    for (shaft, level, speed), r in tests.items():
        if shaft == 2:
            assert r.summary["stick_fraction"] < tests[(1, level, speed)].summary["stick_fraction"]


def test_trend3_stick_phases_are_shorter_with_the_stiffer_shaft(tests):
    pairs = [(k, tests[(2,) + k[1:]]) for k in tests if k[0] == 1 and tests[(2,) + k[1:]].sticks]
    assert len(pairs) >= 2
    for k, r2 in pairs:
        assert r2.summary["stick_duration_s"] < tests[k].summary["stick_duration_s"]


def test_trend4_higher_speed_gives_shorter_stick_and_period(tests):
    n = 0
    for shaft in (1, 2):
        for level, fast in ((1, 5.3), (2, 5.3), (3, 4.6)):
            slow_r, fast_r = tests[(shaft, level, 2.7)], tests[(shaft, level, fast)]
            if slow_r.sticks and fast_r.sticks:
                n += 1
                assert fast_r.summary["stick_duration_s"] < slow_r.summary["stick_duration_s"]
                assert fast_r.summary["period_s"] < slow_r.summary["period_s"]
    assert n >= 4


def test_trend5_higher_friction_sticks_more_longer_and_bursts_harder(tests):
    n = 0
    for shaft in (1, 2):
        for speed, levels in ((2.7, (1, 2, 3)), (5.3, (1, 2))):
            for lo, hi in zip(levels, levels[1:]):
                a, b = tests[(shaft, lo, speed)], tests[(shaft, hi, speed)]
                assert b.summary["stick_fraction"] > a.summary["stick_fraction"]
                if a.sticks:
                    n += 1
                    assert b.summary["period_s"] > a.summary["period_s"]
                    assert b.peak_bit_speed_after_stick > a.peak_bit_speed_after_stick
    assert n >= 4


def test_trend6_motor_current_is_higher_while_stuck(tests):
    sticking = [r for r in tests.values() if r.sticks]
    assert len(sticking) == 10
    for r in sticking:
        assert r.current_stuck > r.current_slipping


def test_the_table_prints_every_test_and_dashes_where_a_measure_does_not_apply(tests):
    from drill_env.dynamics.rig import rig_test_figures, rig_test_lines

    figures = rig_test_figures(list(tests.values()))
    lines = rig_test_lines(figures)
    assert len(lines) == 2 + 12 and all(line.count("|") == 12 for line in lines)
    # shaft 2 at level 1 slides: no stick phase, period, burst or current while stuck
    slides = next(line for line in lines if line.startswith("| 2 | 1 | 2.31 | 2.7 |"))
    assert "| no | 0.000 | - | - | - | - / " in slides
