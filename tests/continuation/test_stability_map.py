"""The two-parameter stability map against closed forms, independent equilibria and simulation."""

import contextlib
import io
import json
import math

import numpy as np
import pytest
from scipy.optimize import brentq

from drill_env.cli import main
from drill_env.continuation.palc import STALLED
from drill_env.dynamics.scipy_reference import slip_field
from drill_env.params import preset

FIELD = preset("field")
BOX = ["--x", "wob", "--from", "10000", "--to", "40000", "--y", "torque", "--from2", "2800", "--to2", "3600"]


@pytest.fixture(scope="module")
def field_map(tmp_path_factory):
    """One map for the module, made by the CLI (JSON, plot and a coarse grid check)."""
    d = tmp_path_factory.mktemp("map")
    with contextlib.redirect_stdout(io.StringIO()) as printed:
        rc = main(
            ["stability-map", "--preset", "field", *BOX, "--json", str(d / "map.json"), "--plot", str(d / "map.png")]
            + ["--check", "8", "--quiet"]
        )
    assert rc == 0
    (d / "printed.txt").write_text(printed.getvalue())  # what the command printed, for the report's test
    return json.loads((d / "map.json").read_text()), d


def curve(doc, label):
    (c,) = [c for c in doc["curves"] if c["label"] == label]
    return c


def balance(q, wob, torque, w):
    """Hand-derived torque balance of constant rotation: u - (c_rt + c_rb) w - R_b W mu(w)."""
    mu = q.mu_cb + (q.mu_sb - q.mu_cb) * math.exp(-q.lambda_b * w)
    return torque - (q.c_rt + q.c_rb) * w - q.R_b * wob * mu


def reference_jacobian(q, wob, torque, w):
    """Jacobian of the SciPy reference's own slip field, by central differences, at rotation ``w``."""
    t_below = q.c_rb * w + q.R_b * wob * (q.mu_cb + (q.mu_sb - q.mu_cb) * math.exp(-q.lambda_b * w))
    z = np.array([w, -t_below / q.k_p, w, -t_below / q.k_r, w, -t_below / q.k_b, w])
    f = slip_field(q, wob, torque)
    assert np.abs(f(0.0, z)).max() < 1e-9 * t_below
    jac = np.zeros((7, 7))
    for i in range(7):
        h = 1e-6 * max(1.0, abs(z[i]))
        zp, zm = z.copy(), z.copy()
        zp[i] += h
        zm[i] -= h
        jac[:, i] = (np.array(f(0.0, zp)) - np.array(f(0.0, zm))) / (2 * h)
    return jac


def test_the_map_has_all_five_curves_across_the_box_and_a_json_schema(field_map):
    doc, d = field_map
    assert doc["format"] == "drill_env.stability_map"
    assert doc["provenance"]["command"].startswith("python -m drill_env stability-map --preset field")
    assert doc["x"]["name"] == "wob" and doc["y"]["name"] == "torque"
    assert doc["operating_point"] == [30000.0, 3200.0]
    assert sorted(c["label"] for c in doc["curves"]) == ["BEB", "F1", "F2", "GR-SL", "H"]
    for c in doc["curves"]:
        ys = [p["y"] for p in c["points"]]
        assert min(ys) < 2800 + 40 and max(ys) > 3600 - 40, c["label"]  # spans the box
        assert all("x" in p and "mean_bit_speed" in p for p in c["points"])
        assert not any(r.startswith(STALLED) for r in c["stop_reasons"]), c["label"]  # they end at the box's edges
    for r in doc["regions"]:
        assert r["polygons"] and all(p["exterior"][0] == p["exterior"][-1] for p in r["polygons"])
    assert abs(sum(r["area_fraction"] for r in doc["regions"]) - 1.0) < 1e-6
    assert {"S1", "S3", "S1+S2+S3"} <= {r["attractors"] for r in doc["regions"]}
    assert (d / "map.png").stat().st_size > 20000


def test_the_map_file_prints_as_the_command_did(field_map):
    """``map_lines`` of the JSON file is the command's report: the docs' quotes of it are regenerated from the file."""
    from drill_env.continuation.stability_map import map_lines

    doc, d = field_map
    assert (d / "printed.txt").read_text() == "\n".join(map_lines(doc)) + "\n"


def test_beb_curve_is_the_closed_form(field_map):
    doc, _ = field_map
    q = FIELD
    for p in curve(doc, "BEB")["points"]:
        assert p["x"] == pytest.approx(p["y"] / (q.mu_sb * q.R_b), rel=1e-9)


@pytest.mark.parametrize("torque", [2900.0, 3200.0, 3500.0])
def test_hopf_and_fold_curves_against_independent_equilibria(field_map, torque):
    doc, _ = field_map
    q = FIELD
    for label in ("H", "F1"):
        pts = curve(doc, label)["points"]
        p = min(pts, key=lambda p: abs(p["y"] - torque))
        wob, u = p["x"], p["y"]
        if label == "H":
            # the rotation speed solves the hand-derived balance; the curve's bit speed is it
            w = brentq(
                lambda s, wob=wob, u=u: balance(q, wob, u, s), 0.9 * p["mean_bit_speed"], 2 * p["mean_bit_speed"]
            )
            eig = np.linalg.eigvals(reference_jacobian(q, wob, u, p["mean_bit_speed"]))
            pair = eig[np.argmin(np.abs(eig.real) + (np.abs(eig.imag) < 1e-6))]
            assert w == pytest.approx(p["mean_bit_speed"], rel=1e-7)
            assert abs(pair.real) < 1e-6 * abs(pair.imag)
            assert abs(pair.imag) == pytest.approx(p["frequency_rad_s"], rel=1e-6)
            assert p["lyapunov_coefficient"] > 0  # subcritical, as the paper finds
        else:
            # a fold of equilibria is a double root of the balance
            h = 1e-5
            slope = (balance(q, wob, u, p["mean_bit_speed"] + h) - balance(q, wob, u, p["mean_bit_speed"] - h)) / (
                2 * h
            )
            assert abs(balance(q, wob, u, p["mean_bit_speed"])) < 1e-6 * u
            assert abs(slope) < 1e-5 * u


def test_curves_cross_the_operating_line_at_the_one_parameter_points(field_map, field_diagram):
    doc, _ = field_map
    diagram = field_diagram  # over 0-40 kN: the same located points as the map's 10-40 kN diagram
    checks = {c["label"]: c for c in doc["line_check"]}
    assert set(checks) == {"H", "F1", "BEB", "GR-SL", "F2"}
    for s in diagram.special_points:
        if s.label in checks:
            assert checks[s.label]["y"] == 3200.0
            assert checks[s.label]["curve_x"] == pytest.approx(s.value, rel=1e-8), s.label


def test_a_coarse_grid_of_simulations_agrees_with_the_regions(field_map):
    doc, _ = field_map
    g = doc["grid_check"]
    assert g["n"] == 8 and len(g["cells"]) == 64
    assert g["agreement"] >= 0.95
    assert g["all_disagreements_near_curves"]
    # the grid finds the multistable band itself: some cell reaches all three attractors
    assert any(c["grid"] == "S1+S2+S3" for c in g["cells"])


@pytest.mark.parametrize(
    "args, message",
    [
        (["--x", "wob", "--y", "wob"], "same parameter"),
        (["--from", "5000", "--to", "5000"], "--from/--to must be finite with from < to"),
        (["--from2", "3000", "--to2", "2000"], "--from2/--to2 must be finite with from < to"),
        (["--x", "n_pipe"], "cannot be continued"),
        (["--y", "voltage"], "cannot be continued in this model (drive = 'torque')"),
        (["--check", "1"], "--check must be at least 2"),
    ],
)
def test_bad_map_input_gets_one_error_line_and_writes_nothing(tmp_path, capsys, args, message):
    out = tmp_path / "map.json"
    assert main(["stability-map", *args, "--json", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0]
    assert not out.exists()
