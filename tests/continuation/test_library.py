"""The packaged attractor libraries: reproducible, and each attractor is what it claims."""

import json

import numpy as np
import pytest

from drill_env.cli import main
from drill_env.continuation.library import SHIPPED, build_library, load_library, shipped_library, shipped_path
from drill_env.dynamics import kernels as K
from drill_env.dynamics.analysis import summarize
from drill_env.dynamics.model import simulate


@pytest.fixture(scope="module")
def library():
    return shipped_library("field-dc-motor")


def test_shipped_library_matches_a_regeneration(tmp_path):
    out = tmp_path / "lib.json"
    assert main(["attractors", "--name", "field-dc-motor", "--out", str(out), "--quiet"]) == 0
    fresh, shipped = json.loads(out.read_text()), json.loads(open(shipped_path("field-dc-motor")).read())
    assert fresh["model"] == shipped["model"]
    np.testing.assert_allclose(fresh["window"], shipped["window"], rtol=1e-8)
    for a, b in zip(fresh["entries"], shipped["entries"], strict=True):
        np.testing.assert_allclose(a["S1"], b["S1"], rtol=1e-8, atol=1e-9)
        np.testing.assert_allclose(a["S3"], b["S3"], rtol=1e-8, atol=1e-9)
        np.testing.assert_allclose(a["S2"]["states"], b["S2"]["states"], rtol=1e-6, atol=1e-7)
        assert a["S2"]["modes"] == b["S2"]["modes"]


def test_every_shipped_library_loads_and_matches_its_model():
    for name, make in SHIPPED.items():
        lib = shipped_library(name)
        assert lib.model == make()
        assert lib.window[0] < lib.window[1]
        assert np.all((lib.wob > lib.window[0]) & (lib.wob < lib.window[1]))


def test_rotation_and_sticking_entries_stay_put(library):
    for i in (0, len(library.wob) - 1):
        q = library.model.replace(wob=float(library.wob[i]))
        z1, _ = library.sample(np.random.default_rng(0), i, "S1")
        rot = simulate(q, 200.0, initial=z1, time_step=0.02)
        assert rot.events == [] and np.ptp(rot.bit_speed) < 1e-6
        z3, mode = library.sample(np.random.default_rng(0), i, "S3")
        assert mode == K.STICK
        stuck = simulate(q, 200.0, initial=z3, time_step=0.02)
        assert stuck.events == [] and np.all(stuck.mode == K.STICK)


def test_cycle_samples_lie_on_a_stable_stick_slip_cycle(library):
    rng = np.random.default_rng(1)
    i = len(library.wob) // 2
    q = library.model.replace(wob=float(library.wob[i]))
    z, _ = library.sample(rng, i, "S2")
    traj = simulate(q, 300.0, initial=z, time_step=0.005)
    s = summarize(traj, 50.0)
    assert s["stick_slip"] and s["period_s"] == pytest.approx(library.cycle_period[i], rel=1e-4)
    assert set(library.cycle_modes[i]) == {K.STICK, K.SLIP}


def test_bad_attractor_name_and_format_are_rejected(library, tmp_path):
    with pytest.raises(ValueError, match="attractor = 'S4' is unknown"):
        library.sample(np.random.default_rng(0), 0, "S4")
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"format": "drill_env.attractors", "version": 99, "entries": []}))
    with pytest.raises(ValueError, match="version 99 is not supported"):
        load_library(bad)


def test_no_window_no_library():
    from drill_env.params import preset

    with pytest.raises(ValueError, match="has no multistable window"):
        build_library(preset("field").replace(torque=1500.0), n_wob=2)
