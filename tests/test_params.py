import math

import pytest

from drill_env.dynamics import bit
from drill_env.dynamics import kernels as K
from drill_env.dynamics.equilibria import constant_rotation_speed, field_top_drive_voltage
from drill_env.dynamics.model import pack
from drill_env.params import ModelParams, load_yaml, parse_overrides, preset, rig_torsion_stiffness, save_yaml


@pytest.mark.parametrize(
    ("field", "value", "needle"),
    [
        ("J_t", 0.0, "J_t = 0 is out of range: allowed (0, inf) kg m^2"),
        ("J_b", -1.0, "J_b = -1 is out of range"),
        ("k_p", math.nan, "k_p = nan is not finite"),
        ("c_p", math.inf, "c_p = inf is not finite"),
        ("velocity_band", 0.0, "velocity_band = 0 is out of range: allowed (0, 1] rad/s"),
        ("velocity_band", 2.0, "velocity_band = 2 is out of range"),
        ("n_pipe", 0, "n_pipe = 0 is out of range: allowed [1, 200]"),
        ("n_pipe", 1.5, "n_pipe must be an integer"),
        ("bit_law", "coulomb", "bit_law = 'coulomb' is not allowed: one of 'paper', 'karnopp'"),
        ("mu_cb", -0.1, "mu_cb = -0.1 is out of range: allowed [0, inf)"),
    ],
)
def test_bad_values_name_field_and_range(field, value, needle):
    with pytest.raises(ValueError) as err:
        ModelParams(**{field: value})
    assert needle in str(err.value)


def test_kinetic_friction_above_static_is_rejected():
    with pytest.raises(ValueError, match=r"mu_cb = 0.9 must not exceed mu_sb = 0.8"):
        ModelParams(mu_cb=0.9, mu_sb=0.8)


def test_voltage_beyond_saturation_is_rejected():
    with pytest.raises(ValueError, match=r"voltage = 20 V is outside .* \[-12, 12\] V"):
        preset("rig-shaft1").replace(voltage=20.0)


def test_replace_validates_and_leaves_the_original_alone():
    p = preset("field")
    with pytest.raises(ValueError, match="k_b"):
        p.replace(k_b=-1.0)
    with pytest.raises(ValueError, match="mu_cb"):
        p.replace(mu_cb=float("nan"))
    q = p.replace(k_b=1000.0)
    assert (p.k_b, q.k_b) == (910.0, 1000.0) and q.replace(k_b=910.0) == p


def test_yaml_round_trip_and_unknown_keys(tmp_path):
    p = preset("rig-shaft2").replace(mu_cb=0.4)
    path = tmp_path / "p.yaml"
    save_yaml(p, path)
    assert load_yaml(path) == p
    bad = tmp_path / "bad.yaml"
    bad.write_text("preset: field\nJ_tt: 3\n")
    with pytest.raises(ValueError, match=r"unknown key\(s\) \['J_tt'\]"):
        load_yaml(bad)


def test_shipped_configs_load():
    from pathlib import Path

    paths = sorted(Path(__file__).parents[1].glob("configs/models/*.yaml"))
    assert {p.name for p in paths} >= {"field.yaml", "field-dc-motor.yaml", "field-karnopp-6pipe.yaml"}
    for path in paths:
        params = load_yaml(path)
        assert isinstance(params, ModelParams)
        # every key the file sets is the loaded value (a file that silently falls back to defaults fails)
        import yaml

        for key, value in (yaml.safe_load(path.read_text()) or {}).items():
            if key != "preset":
                assert getattr(params, key) == value, (path.name, key)


def test_overrides_are_typed_and_checked():
    assert parse_overrides(["n_pipe=3", "mu_sb=0.9", "drive=dc_motor"]) == {
        "n_pipe": 3,
        "mu_sb": 0.9,
        "drive": "dc_motor",
    }
    with pytest.raises(ValueError, match="unknown parameter 'foo'"):
        parse_overrides(["foo=1"])
    with pytest.raises(ValueError, match="J_t must be a number"):
        parse_overrides(["J_t=heavy"])
    with pytest.raises(ValueError, match=r"--set expects NAME=VALUE \(wob=600\), got 'mu_sb'"):
        parse_overrides(["mu_sb"])


def test_rig_torsion_constant_is_read_per_degree():
    # the paper's level-1 friction torque of shaft 1: 1.28e-2 per degree times 180 degrees
    k = rig_torsion_stiffness(1.28e-2)
    assert k * math.pi == pytest.approx(2.304, rel=1e-3)
    p = preset("rig-shaft1")
    # two half-shafts in series give back the shaft's own stiffness
    assert 1.0 / (1.0 / p.k_p + 1.0 / p.k_r) == pytest.approx(k)


def test_field_equilibrium_speed_solves_the_torque_balance():
    p = preset("field").replace(drive="torque")
    w = constant_rotation_speed(p, 3.0e4, 3200.0)
    t_sl = p.R_b * 3.0e4 * (p.mu_cb + (p.mu_sb - p.mu_cb) * math.exp(-p.lambda_b * w))
    assert 3200.0 == pytest.approx((p.c_rt + p.c_rb) * w + t_sl, rel=1e-12)
    # the upper of the two roots at 30 kN (hand check: about 1.5 rad/s)
    assert 1.3 < w < 1.7


def test_field_top_drive_voltage_reproduces_the_paper_operating_point():
    p = preset("field")
    assert p.motor_damping == pytest.approx(25.0)
    w_paper = constant_rotation_speed(p.replace(drive="torque"), 3.0e4, 3200.0)
    w_motor = constant_rotation_speed(p.replace(drive="dc_motor"), 3.0e4, p.voltage)
    assert w_motor == pytest.approx(w_paper, rel=1e-9)
    assert p.voltage == pytest.approx(field_top_drive_voltage(p))


@pytest.mark.parametrize(
    ("text", "needle"), [("", "the file is empty"), ("k_b: [1,\n", "not valid YAML at line 2"), ("- 1\n", "mapping")]
)
def test_bad_parameter_files_get_one_line_naming_the_file(tmp_path, text, needle):
    path = tmp_path / "model.yaml"
    path.write_text(text)
    with pytest.raises(ValueError, match=needle) as err:
        load_yaml(path)
    assert str(path) in str(err.value) and "\n" not in str(err.value)


def test_bad_posterior_files_get_one_line_naming_the_file(tmp_path):
    from drill_env.params import read_samples

    for text, needle in (
        ("", "the file is empty"),
        ("k_b,c_b\n", "a header row but no draws"),
        ("k_b\nx\n", "non-numeric"),
    ):
        path = tmp_path / "draws.csv"
        path.write_text(text)
        with pytest.raises(ValueError, match=needle):
            read_samples(path)


def test_the_parameters_need_no_physics_and_agree_with_it():
    """The field voltage is a number solved once, and the parameters' friction law is the simulator's sliding torque."""
    import drill_env.params as P
    from drill_env.dynamics import equilibria

    base = ModelParams(name="field", **P.FIELD_TOP_DRIVE)
    assert P.FIELD_TOP_DRIVE_VOLTAGE == pytest.approx(equilibria.field_top_drive_voltage(base), rel=1e-12)
    for delta, ageing in ((1.0, 0.0), (1.5, 0.0), (2.0, 0.0), (1.0, 0.03)):
        q = preset("field").replace(stribeck_exponent=delta, contact_ageing=ageing)
        for w in (0.0, 0.3, 2.0, 9.0):
            # the kernels' sliding torque over R_b W, plus the memory steady sliding holds
            sliding = (K.slip_friction(w, pack(q), q.wob) + K.steady_memory_torque(w, pack(q), q.wob)) / (q.R_b * q.wob)
            assert bit.friction_coefficient(q, w) == pytest.approx(sliding, rel=1e-14)
            # the steady memory term is the kernels' own
            memory = K.steady_memory_torque(w, pack(q), q.wob) / (q.R_b * q.wob)
            assert memory == pytest.approx(
                bit.friction_coefficient(q, w)
                - bit.friction_coefficient(preset("field").replace(stribeck_exponent=delta), w),
                rel=1e-12,
                abs=1e-15,
            )
    with pytest.raises(AttributeError, match="import it from drill_env.dynamics.equilibria"):
        P.constant_rotation_speed  # noqa: B018


def test_the_citation_file_names_this_version_and_the_papers_the_data_ask_for():
    """CITATION.cff moves with the package's version and cites the record's paper with its DOI."""
    from pathlib import Path

    import yaml

    import drill_env

    cff = yaml.safe_load((Path(__file__).resolve().parents[1] / "CITATION.cff").read_text())
    assert cff["cff-version"] == "1.2.0" and str(cff["version"]) == drill_env.__version__
    dois = {r.get("doi") for r in cff["references"]}
    assert "10.1016/j.petrol.2018.07.008" in dois  # drill_env/data/README.md: cite it wherever the data are used
    assert any(r["title"].startswith("Numerical and experimental studies of stick-slip") for r in cff["references"])


def test_the_source_commit_is_the_checkouts_or_none(tmp_path, monkeypatch):
    """In a git checkout, HEAD (with ``+changes`` if the sources differ from it); outside one, None."""
    import subprocess
    from pathlib import Path

    import drill_env.io as io

    root = Path(io.__file__).resolve().parents[1]
    head = subprocess.run(["git", "-C", str(root), "rev-parse", "HEAD"], capture_output=True, text=True)
    commit = io.source_commit()
    if head.returncode == 0:
        assert commit is not None and commit.split("+")[0] == head.stdout.strip()
    else:
        assert commit is None
    monkeypatch.setattr(subprocess, "run", _no_git)  # no git on the machine
    assert io.source_commit() is None


def _no_git(*args, **kwargs):
    raise FileNotFoundError("git")
