"""The free-running rig's structures: their fit on some windows, and closed-loop block cross-validation."""

import numpy as np
import pytest

from drill_env.calibration import fit as F
from drill_env.calibration import free_run as FR
from drill_env.calibration.record import Record
from drill_env.params import preset


@pytest.fixture(scope="module")
def free_record():
    """12 s of the shipped rig run free at a WOB that swings slowly, recorded as the rig records."""
    q = preset("rig-calibrated")
    n = 12000
    t = np.arange(n) * 1e-3
    wob = 585.0 + 25.0 * np.sin(2 * np.pi * t / 12.0)
    run = F.closed_loop_run([q], n * 1e-3, wob[None, :], 1e-3, start=(8.0, 8.0, 2.2))
    rec = Record(t, run["top_speed"][0], run["bit_speed"][0], run["bit_torque"][0], wob, source="free run")
    return q, F.prepare(rec)


def test_unknown_structures_and_bad_windows_are_refused(free_record):
    q, data = free_record
    with pytest.raises(ValueError, match="not known"):
        FR.closed_loop_cv(q, data, ("drive", "gearbox"))
    with pytest.raises(ValueError, match="fit_windows"):
        F.fit_closed_loop(q, data, fit_windows=[0, 7])
    with pytest.raises(ValueError, match="statistics"):
        F.fit_closed_loop(q, data, statistics="moments")


def test_a_free_run_is_cross_validated_back_to_its_own_drive(free_record):
    q, data = free_record
    out = FR.closed_loop_cv(q, data, ("drive",), folds=3, candidates=24, refine=1)
    entry = out["structures"]["drive"]
    assert [f["predict_s"] for f in entry["folds"]] == [[0.0, 4.0], [4.0, 8.0], [8.0, 12.0]]
    # each fold fits on two windows and predicts the third, which it never saw
    assert entry["heldout_windows"] == 3
    assert entry["heldout_met"] == 3
    c_m = q.gear_ratio**2 * q.torque_constant * q.emf_constant / q.armature_resistance
    j_top = q.J_t + q.J_p + q.J_r
    for fold in entry["folds"]:
        assert abs(fold["values"]["motor_damping"] - c_m) / c_m < 0.02
        assert abs(fold["values"]["J_top"] - j_top) / j_top < 0.15
    ins = entry["in_sample"]
    assert ins["k"] == 2 and ins["n"] == FR.STATISTICS_PER_WINDOW * 3
    assert ins["aic"] == pytest.approx(ins["chi2"] + 4)
    assert out["selected"] == "drive"


def test_the_bit_side_moves_within_its_spread_of_the_replay_values():
    q = preset("rig-calibrated-memory")
    params = {p.name: p for p in FR.structure_parameters(FR.STRUCTURES["drive+bit"], q)}
    assert {"J_top", "motor_damping", "k_b", "mu_sb", "contact_ageing", "wob_exponent"} <= set(params)
    k = params["k_b"]
    assert k.lo == pytest.approx(q.k_b / FR.BIT_SIDE_SPREAD) and k.hi == pytest.approx(q.k_b * FR.BIT_SIDE_SPREAD)
    assert set(p.name for p in FR.structure_parameters(FR.STRUCTURES["drive"], q)) == {"J_top", "motor_damping"}
