"""The field diagram against hand-derived equilibria and direct simulation."""

import json
import math
import warnings

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

from drill_env.cli import main
from drill_env.continuation import ContinuationSystem
from drill_env.dynamics import kernels as K
from drill_env.dynamics.analysis import summarize
from drill_env.dynamics.model import equilibrium_state, simulate
from drill_env.params import preset

FIELD = preset("field")


@pytest.fixture(scope="module")
def diagram(field_diagram):
    return field_diagram


def wob_on_branch(speed):
    """Hand-derived slip equilibria: u = (c_rt + c_rb) w + R_b W mu(w), solved for W."""
    q = FIELD
    mu = q.mu_cb + (q.mu_sb - q.mu_cb) * math.exp(-q.lambda_b * speed)
    return (q.torque - (q.c_rt + q.c_rb) * speed) / (q.R_b * mu)


def one(diagram, label):
    points = diagram.special(label)
    assert len(points) == 1, f"expected one {label}, got {len(points)}"
    return points[0]


def test_all_five_special_points_in_the_papers_order(diagram):
    labels = [s.label for s in diagram.special_points]
    assert labels == ["BEB", "GR-SL", "H", "F1", "F2"]


def test_slip_branch_matches_the_hand_derived_equilibria(diagram):
    (branch,) = diagram.branch("equilibrium-slip")
    for p in branch.points[::10]:
        assert p["value"] == pytest.approx(wob_on_branch(p["mean_bit_speed"]), rel=1e-9, abs=1e-6)


def test_fold_is_the_maximum_wob_of_the_equilibria(diagram):
    res = minimize_scalar(lambda w: -wob_on_branch(w), bounds=(0.1, 3.0), method="bounded", options={"xatol": 1e-10})
    f1 = one(diagram, "F1")
    assert f1.value == pytest.approx(-res.fun, rel=1e-9)
    assert f1.mean_bit_speed == pytest.approx(res.x, rel=1e-4)


def test_boundary_equilibrium_is_where_the_resting_torque_reaches_breakaway(diagram):
    assert one(diagram, "BEB").value == pytest.approx(FIELD.torque / (FIELD.mu_sb * FIELD.R_b), rel=1e-10)


def test_hopf_is_subcritical_with_a_pair_on_the_imaginary_axis(diagram):
    h = one(diagram, "H")
    system = ContinuationSystem(FIELD, "wob")
    eig = np.linalg.eigvals(system.jac(system.reduce(h.state), h.value))
    pair = eig[np.argmin(np.abs(eig.real) + (np.abs(eig.imag) < 1e-6))]
    assert abs(pair.real) < 1e-7 and abs(pair.imag) == pytest.approx(h.extra["frequency_rad_s"], rel=1e-9)
    assert h.extra["lyapunov_coefficient"] > 0 and h.extra["subcritical"] is True
    assert h.stable_before is True and h.stable_after is False


def _perturbed_equilibrium(wob, amplitude):
    w = FIELD.replace(wob=wob)
    from drill_env.dynamics.equilibria import constant_rotation_speed

    z = equilibrium_state(w, constant_rotation_speed(w), wob)
    z[0] += amplitude
    return w, z


def test_rotation_is_stable_below_hopf_and_leaves_above_it(diagram):
    h = one(diagram, "H").value
    below, z = _perturbed_equilibrium(h - 300.0, 0.01)
    traj = simulate(below, 400.0, initial=z, time_step=0.02)
    assert traj.events == [] and np.ptp(traj.bit_speed[-2000:]) < 1e-4
    above, z = _perturbed_equilibrium(h + 100.0, 0.01)
    traj = simulate(above, 600.0, initial=z, time_step=0.02)
    assert summarize(traj)["stick_slip"] is True  # subcritical: it jumps to stick-slip


def test_unstable_cycle_separates_rotation_from_stick_slip(diagram):
    # subcritical Hopf: below H an unstable cycle surrounds the stable equilibrium; start
    # just inside it and the string settles to rotation, just outside and it sticks
    (smooth,) = diagram.branch("periodic-smooth")
    p = smooth.points[len(smooth.points) // 2]
    system = ContinuationSystem(FIELD, "wob")
    q, z_eq = _perturbed_equilibrium(p["value"], 0.0)
    on_cycle = np.array(p["start_state"])
    for factor, sticks in ((0.9, False), (1.1, True)):
        z = z_eq + factor * (on_cycle - z_eq)
        z[system.index.table_angle] = 0.0
        traj = simulate(q, 800.0, initial=z, time_step=0.02)
        assert (len(traj.events) > 0) is sticks, factor


def test_stick_slip_cycle_matches_the_settled_simulation(diagram):
    (branch,) = diagram.branch("periodic-stick-slip")
    p = min(branch.points, key=lambda p: abs(p["value"] - 30000.0) if p["stable"] else 1e9)
    traj = simulate(FIELD.replace(wob=p["value"]), 600.0, time_step=0.005)
    assert summarize(traj, 300.0)["period_s"] == pytest.approx(p["period_s"], rel=1e-4)


def test_cycle_stability_claims_hold_in_simulation(diagram):
    (branch,) = diagram.branch("periodic-stick-slip")
    stable = [p for p in branch.points if p["stable"] and p["stick_duration_s"] > 0.5]
    unstable = [p for p in branch.points if not p["stable"] and p["mean_bit_speed"] > 0.2]
    for p, should_stay in ((stable[len(stable) // 2], True), (unstable[len(unstable) // 3], False)):
        z = np.array(p["start_state"])
        traj = simulate(FIELD.replace(wob=p["value"]), 40 * p["period_s"] // 0.005 * 0.005, initial=z, time_step=0.005)
        # the start state sits on the break-away surface, so whether t = 0 itself counts as
        # a break-away is a matter of rounding: measure between later break-aways only
        breaks = np.array([e.t for e in traj.events if e.kind == "stick->slip" and e.t > 1.0])
        periods = np.diff(breaks)
        stays = len(periods) > 30 and np.allclose(periods, p["period_s"], rtol=1e-3)
        assert stays is should_stay, (p["value"], p["stable"], periods[-5:])


def test_trivial_multipliers_are_one(diagram):
    for kind in ("periodic-smooth", "periodic-stick-slip"):
        (branch,) = diagram.branch(kind)
        errors = [p["trivial_multiplier_error"] for p in branch.points]
        assert max(errors) < 1e-5, kind


def test_grazing_sliding_joins_the_two_cycle_branches(diagram):
    gr = one(diagram, "GR-SL")
    (smooth,) = diagram.branch("periodic-smooth")
    assert smooth.points[-1]["value"] == pytest.approx(gr.value, rel=1e-3)
    assert smooth.points[-1]["min_bit_speed"] < 1e-2
    assert gr.stable_after is True


def test_window_holds_three_attractors_in_simulation(diagram):
    w = diagram.multistable_window
    assert w is not None and w["min"] < 28800 < w["max"]
    assert w["min"] == pytest.approx(one(diagram, "GR-SL").value)
    assert w["max"] == pytest.approx(one(diagram, "H").value)
    wob = 0.5 * (w["min"] + w["max"])
    q = FIELD.replace(wob=wob)
    system = ContinuationSystem(FIELD, "wob")
    from drill_env.continuation.equilibria import stick_equilibrium

    x_stuck, _ = stick_equilibrium(system, wob)
    stuck = simulate(q, 200.0, initial=system.full(x_stuck), time_step=0.02)
    _, z = _perturbed_equilibrium(wob, 0.01)
    rotating = simulate(q, 300.0, initial=z, time_step=0.02)
    from_rest = simulate(q, 300.0, time_step=0.02)
    assert stuck.events == [] and np.all(stuck.mode == K.STICK)
    assert summarize(rotating)["stick_fraction"] == 0.0 and summarize(rotating)["ssi"] < 1e-3
    assert summarize(from_rest)["stick_slip"] is True


def test_json_and_plot_from_the_cli(tmp_path, capsys, monkeypatch, field_diagram):
    """The CLI writes the diagram it computes: the session's, for the same call."""
    import drill_env.continuation as continuation

    calls = []
    monkeypatch.setattr(continuation, "compute_diagram", lambda *a, **k: calls.append(a[1:]) or field_diagram)
    out, png = tmp_path / "d.json", tmp_path / "d.png"
    assert (
        main(
            [
                "continuation",
                "--preset",
                "field",
                "--from",
                "0",
                "--to",
                "40000",
                "--json",
                str(out),
                "--plot",
                str(png),
                "--quiet",
            ]
        )
        == 0
    )
    doc = json.loads(out.read_text())
    # what made the file comes first: the command line as typed, the version, the commit
    assert next(iter(doc)) == "provenance"
    assert doc["provenance"]["command"].startswith("python -m drill_env continuation --preset field --from 0")
    assert doc["parameter"] == "wob"
    labels = {s["label"] for s in doc["special_points"]}
    assert labels == {"H", "F1", "BEB", "F2", "GR-SL"}
    h = next(s for s in doc["special_points"] if s["label"] == "H")
    assert {"wob", "mean_bit_speed", "stable_before", "stable_after", "lyapunov_coefficient", "subcritical"} <= set(h)
    kinds = {b["kind"] for b in doc["branches"]}
    assert kinds == {"equilibrium-slip", "equilibrium-stick", "periodic-smooth", "periodic-stick-slip"}
    for b in doc["branches"]:
        assert b["stop_reason"]
        p = b["points"][0]
        assert {"wob", "mean_bit_speed", "stable", "period_s"} <= set(p)
        assert ("eigenvalues" in p) or ("multipliers" in p)
    assert doc["multistable_window"]["min"] < doc["multistable_window"]["max"]
    assert png.read_bytes()[:4] == b"\x89PNG"
    printed = capsys.readouterr().out
    assert "multistable window" in printed
    assert calls == [("wob", 0.0, 40000.0)]
    # the file prints as the command did: the docs' quotes of the report are regenerated from it
    from drill_env.continuation.diagram import diagram_lines

    assert printed == "\n".join(diagram_lines(doc)) + "\n"
    assert diagram_lines(doc) == field_diagram.summary_lines()


def test_bad_parameter_is_named(capsys):
    assert main(["continuation", "--param", "drive", "--quiet"]) == 2
    assert "parameter = 'drive' cannot be continued" in capsys.readouterr().err


def test_continuation_bench_sweep_finds_the_diagrams_window(field_diagram, monkeypatch, capsys):
    """The bench's brute-force sweep brackets the continuation's window to its grid spacing.

    The diagram is the session's (the same call the bench makes), so only the sweep runs.
    """
    from drill_env.continuation import bench

    calls = []
    monkeypatch.setattr(bench, "compute_diagram", lambda *a, **k: calls.append(a) or field_diagram)
    cont = bench.run_continuation_bench(quick=True)
    assert calls == [(preset("field"), "wob", 0.0, 40000.0)]
    assert set(cont["special_points"]) == {"H", "F1", "BEB", "F2", "GR-SL"}
    spacing = cont["brute_force"]["spacing_N"]
    assert cont["brute_force"]["window"][0] == pytest.approx(cont["window"][0], abs=spacing)
    assert cont["brute_force"]["window"][1] == pytest.approx(cont["window"][1], abs=spacing)
    assert "| brute-force sweep," in capsys.readouterr().out


def test_stick_slip_cycles_start_where_the_model_settles_into_them():
    """The calibrated rig rotates at its own WOB (585 N): the cycles start from a settled run elsewhere.

    Its stick-slip cycles fold at F2 below the Hopf point (a subcritical Hopf, as on the
    field string), and the cycle continued there is the one a simulation settles into.
    """
    from drill_env.continuation import compute_diagram

    rig = preset("rig-calibrated")
    with warnings.catch_warnings():
        # trial points whose flows overflow are rejected quietly (NumPy's warnings were noise)
        warnings.simplefilter("error", RuntimeWarning)
        diagram = compute_diagram(rig, "wob", 0.0, 1000.0)
    assert any("started from a settled simulation" in w for w in diagram.warnings)
    (f2,) = diagram.special("F2")
    (hopf,) = diagram.special("H")
    assert rig.wob < f2.value < hopf.value
    (branch,) = diagram.branch("periodic-stick-slip")
    p = min((p for p in branch.points if p["stable"]), key=lambda p: abs(p["value"] - 700.0))
    traj = simulate(rig.replace(wob=p["value"]), 60.0)
    assert summarize(traj, 30.0)["period_s"] == pytest.approx(p["period_s"], rel=1e-3)
