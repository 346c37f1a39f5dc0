import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from drill_env.cli import main

ROOT = Path(__file__).parents[1]
REQUIRED = {
    "preset",
    "wob",
    "t_end",
    "stick_slip",
    "period_s",
    "stick_duration_s",
    "stick_fraction",
    "mean_bit_speed",
    "ssi",
    "n_stick_events",
}


def test_simulate_writes_summary_plot_and_csv(tmp_path):
    out = tmp_path / "out"
    cmd = [
        sys.executable,
        "-m",
        "drill_env",
        "simulate",
        "--preset",
        "field",
        "--wob",
        "30000",
        "--t-end",
        "300",
        "--json",
        str(out / "s.json"),
        "--plot",
        str(out / "p.png"),
        "--csv",
        str(out / "c.csv"),
    ]
    res = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT, check=True)
    assert "stick_slip=True" in res.stdout
    summary = json.loads((out / "s.json").read_text())
    assert REQUIRED <= set(summary)
    assert summary["preset"] == "field" and summary["wob"] == 30000.0
    assert summary["stick_slip"] is True
    assert 6.5 < summary["period_s"] < 7.5
    assert 0 < summary["stick_fraction"] < 1
    assert (out / "p.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    header = (out / "c.csv").read_text().splitlines()[1]
    assert header.startswith("t_s,mode,speed_table_rad_s")
    assert sorted(p.name for p in out.iterdir()) == ["c.csv", "p.png", "s.json"]  # no temporary files left


def test_set_config_and_initial_rotation(tmp_path, capsys):
    summary = tmp_path / "s.json"
    rc = main(
        [
            "simulate",
            "--config",
            str(ROOT / "configs/models/field.yaml"),
            "--set",
            "wob=10000",
            "--initial",
            "rotation",
            "--t-end",
            "100",
            "--json",
            str(summary),
        ]
    )
    assert rc == 0
    s = json.loads(summary.read_text())
    assert s["preset"] == "field" and s["wob"] == 10000.0
    assert s["stick_slip"] is False and s["period_s"] is None and s["stick_fraction"] == 0.0
    assert s["n_stick_events"] == 0


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--set", "J_t=-5"], "J_t = -5 is out of range: allowed (0, inf) kg m^2"),
        (["--set", "mu_cb=0.95"], "mu_cb = 0.95 must not exceed mu_sb = 0.8"),
        (["--set", "nonsense=1"], "unknown parameter 'nonsense'"),
        (["--wob", "-3"], "--wob = -3.0 N must be finite and >= 0"),
        (["--preset", "moon"], "preset = 'moon' is unknown"),
    ],
)
def test_bad_input_is_named_and_writes_nothing(tmp_path, capsys, args, needle):
    summary = tmp_path / "s.json"
    rc = main(["simulate", "--t-end", "10", "--json", str(summary), *args])
    assert rc == 2
    assert needle in capsys.readouterr().err
    assert not summary.exists()
    assert list(tmp_path.iterdir()) == []


def test_params_command_lists_units_and_ranges(capsys):
    assert main(["params", "--preset", "rig-shaft1"]) == 0
    text = capsys.readouterr().out
    assert "k_p" in text and "N m/rad" in text and "(0, inf)" in text


def test_bench_quick_runs_and_writes_json(tmp_path):
    path = tmp_path / "bench.json"
    res = subprocess.run(
        # the suites this test checks: the continuation's sweep is checked against the
        # session's diagram in tests/continuation; envs' under-load row would busy-loop
        # every core beside the other test workers
        [sys.executable, "-m", "drill_env", "bench", "--suite", "simulator", "training"]
        + ["--quick", "--json", str(path)],
        capture_output=True,
        text=True,
        cwd=ROOT,
        check=True,
    )
    figures = json.loads(path.read_text())
    assert figures["simulator"]["speedup_vs_scipy"] > 1.0
    assert set(figures["simulator"]["throughput_substeps_per_s"]) == {"1", "64", "1024"}
    assert "SciPy solve_ivp" in res.stdout
    training = figures["training"]  # speeds are the benchmark's to report, not a test's to judge
    assert set(training["shipped_config_steps_per_s"]) == {"torch1_numba1"}  # quick: the default split
    assert training["fastest_split"] == {"torch_threads": 1, "numba_threads": 1}
    assert set(training["rig_steps_per_s"]) == {"drill_env/DrillRig-v0 ppo_rig.yml"}  # quick: the paper's rig only
    assert "| previous config, 16 envs x 256 steps, minibatch 512 |" in res.stdout
    # SAC on both libraries, side by side in the same run
    assert set(training["sac_steps_per_s"]) == {"sb3", "sbx"} and "| sbx (JAX) |" in res.stdout
    assert training["offpolicy_sbx_steps_per_s"] == {}  # quick: TQC's and CrossQ's rows are the full run's
    # PPO's shipped config on sbx beside SB3's
    assert training["sbx_ppo_steps_per_s"] > 0 and "| configs/ppo.yml on sbx (JAX)" in res.stdout


def test_old_flag_names_still_work_for_one_version_with_a_notice(tmp_path, capsys):
    out = tmp_path / "s.json"
    assert main(["simulate", "--t-end", "10", "--summary", str(out)]) == 0
    assert "--summary is deprecated and will be removed; use --json" in capsys.readouterr().err
    assert json.loads(out.read_text())["preset"] == "field"


def test_every_command_is_listed_with_one_line_of_help(capsys):
    with pytest.raises(SystemExit):
        main(["--help"])
    text = capsys.readouterr().out
    for command in (
        "simulate", "bench", "continuation", "stability-map", "attractors", "calibrate", "validate", "rig-tests",
        "compile", "params",
    ):  # fmt: skip
        assert f"    {command} " in text


# every signature the numba dispatchers hold after some code ran, as JSON
SIGNATURES = """
import json
from drill_env.dynamics import kernels, sensors
from drill_env.envs import step_kernel
from drill_env.calibration import replay as replay_module
held = {}
for module in (kernels, sensors, step_kernel, replay_module):
    for name, obj in vars(module).items():
        if hasattr(obj, "signatures") and hasattr(obj, "py_func"):
            held[module.__name__ + "." + name] = sorted(map(str, obj.signatures))
print(json.dumps(held))
"""

WARMUP = """
from drill_env.warmup import GROUPS
for group in GROUPS.values():
    for _, task in group:
        task()
"""

# everyday calls of each layer, with their own arguments (not the warm-up's)
EVERYDAY = """
import numpy as np, gymnasium as gym, drill_env
from drill_env import preset, simulate, simulate_batch
from drill_env.continuation.system import ContinuationSystem
from drill_env.calibration.replay import replay, replay_batch
field = preset("field")
end = simulate(field, 20.0, wob=3.0e4).states[-1]
simulate(field.replace(n_pipe=3), 5.0)
from drill_env.dynamics.sensors import measure
measure(simulate(preset("rig-shaft2"), 1.0), np.random.default_rng(2))
simulate_batch(field, np.tile(end, (64, 1)), 1.0)
simulate_batch(field, end[None, :], 1.0)
env = gym.make("drill_env/DrillString-v0"); env.reset(seed=1); env.step(np.ones(2, np.float32))
venv = gym.make_vec("drill_env/DrillString-v0", num_envs=32); venv.reset(seed=1); venv.step(np.ones((32, 2)))
rig = gym.make("drill_env/DrillRig-v0"); rig.reset(seed=1); rig.step(np.ones(2, np.float32))
cal = gym.make("drill_env/DrillRigCalibrated-v0"); cal.reset(seed=1); cal.step(np.ones(2, np.float32))
shaft = preset("rig-shaft2")
replay(shaft, np.full(50, 3.0), np.full(50, 900.0), 0.01, (3.0, 0.0))
replay_batch([shaft] * 3, np.full(50, 3.0), np.full(50, 900.0), 0.01, (3.0, 0.0))
from drill_env.calibration.closed_loop import closed_loop_run
closed_loop_run([preset("rig-calibrated")] * 2, 0.5, 900.0, 1e-3, (4.0, 4.0, 1.0))
system = ContinuationSystem(field, "wob")
x = system.reduce(end)
system.flow(x, 3.0e4, 2.0)
system.flow_end(x, 3.0e4, 2.0)
system.samples(x, 3.0e4, 2.0)
system.jac(x, 3.0e4)
system.reaction_torque(x)
"""


def test_compile_covers_every_signature_that_everyday_calls_use():
    """``compile`` (run by ``make setup``) leaves no kernel for a first call to compile.

    Compared as the signatures each dispatcher holds after the warm-up's own calls and
    after everyday calls, each in a fresh process (on the same cache, so both are quick).
    """

    def held(code: str) -> dict[str, set[str]]:
        out = subprocess.run([sys.executable, "-c", code + SIGNATURES], cwd=ROOT, capture_output=True, text=True)
        assert out.returncode == 0, out.stderr
        return {k: set(v) for k, v in json.loads(out.stdout.strip().splitlines()[-1]).items()}

    warm, everyday = held(WARMUP), held(EVERYDAY)
    assert any(everyday.values())
    missing = {name: sigs - warm[name] for name, sigs in everyday.items() if sigs - warm[name]}
    assert missing == {}


def test_compile_runs_and_names_bad_input(capsys):
    assert main(["compile", "--quiet", "--jobs", "1"]) == 0
    assert main(["compile", "--jobs", "0"]) == 2
    assert "jobs = 0 must be >= 1" in capsys.readouterr().err


def test_a_changed_source_drops_the_numba_cache(tmp_path, monkeypatch):
    """Numba keys a cache on one file; a change anywhere in the package must drop all of it."""
    from drill_env import kernel_cache

    pkg = tmp_path / "pkg"
    (pkg / "sub" / "__pycache__").mkdir(parents=True)
    (pkg / "__pycache__").mkdir()
    (pkg / "kernels.py").write_text("P_CHAIN = 17\n")
    (pkg / "sub" / "step.py").write_text("x = 1\n")
    cached = pkg / "sub" / "__pycache__" / "step.f-1.py311.nbi"
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    monkeypatch.setattr(kernel_cache, "_package", lambda: pkg)
    cached.write_text("stale")
    assert kernel_cache.clear_stale_cache() and not cached.exists()  # no stamp yet: dropped
    cached.write_text("fresh")
    assert not kernel_cache.clear_stale_cache() and cached.exists()  # same sources: kept
    (pkg / "kernels.py").write_text("P_CHAIN = 19\n")  # another file than the cached one
    assert kernel_cache.clear_stale_cache() and not cached.exists()
    assert not list(pkg.rglob(".kernel-sources.*"))  # the stamp's partial file renamed, not left


def test_import_drops_a_cache_compiled_from_other_sources(tmp_path):
    """``import drill_env`` itself drops a stale cache: a kernel run on it reads the wrong parameters."""
    import shutil

    import drill_env

    copy = tmp_path / "drill_env"
    shutil.copytree(Path(drill_env.__file__).parent, copy, ignore=shutil.ignore_patterns("__pycache__"))
    cached = copy / "dynamics" / "__pycache__" / "model.simulate-1.py311.nbi"
    cached.parent.mkdir()
    cached.write_text("compiled from other sources")
    (copy / "__pycache__").mkdir()
    (copy / "__pycache__" / ".kernel-sources").write_text("a hash of other sources\n")
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    probe = "import drill_env, sys; sys.exit(0 if drill_env.__file__.startswith(sys.argv[1]) else 3)"
    done = subprocess.run(
        [sys.executable, "-c", probe, str(copy)], cwd=tmp_path, env={**env, "PYTHONPATH": str(tmp_path)}, check=False
    )
    assert done.returncode == 0  # the copy was imported, not the installed package
    assert not cached.exists()
    assert (copy / "__pycache__" / ".kernel-sources").read_text() != "a hash of other sources\n"


def test_ctrl_c_prints_one_line_and_exits_130(tmp_path):
    """A long command stopped by SIGINT: one line on stderr, status 130, no traceback, no output file."""
    import signal
    import subprocess
    import sys
    import time

    out = tmp_path / "diagram.json"
    cmd = [sys.executable, "-m", "drill_env", "continuation", "--preset", "field", "--json", str(out)]
    # Ctrl-C's default disposition in the child: an ignored SIGINT is inherited across exec,
    # and a test worker that ran Ray or a process pool before may have left it ignored
    # (then Python installs no KeyboardInterrupt handler and the command runs to the end)
    proc = subprocess.Popen(
        cmd,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    first = proc.stdout.readline()  # the first progress line: past the imports, inside the continuation
    assert first.strip(), first
    time.sleep(0.5)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    lines = [line for line in err.splitlines() if line.strip()]
    assert lines[-1].startswith("drill-env: interrupted") and "Traceback" not in err, err
    assert not out.exists()


def test_a_parameter_error_names_the_parameter_in_python_and_the_flag_on_the_command_line(capsys):
    from drill_env.continuation import compute_diagram
    from drill_env.errors import ParameterError
    from drill_env.params import preset as load_preset

    with pytest.raises(ParameterError, match=r"^start and stop must be two different finite values, got 5.0, 5.0"):
        compute_diagram(load_preset("field"), "wob", 5.0, 5.0)
    assert main(["continuation", "--from", "5", "--to", "5"]) == 2
    assert "--from/--to must be two different finite values, got 5.0, 5.0" in capsys.readouterr().err
    err = ParameterError("wob_from", "{name} is bad")
    assert str(err) == "wob_from is bad" and err.for_flag() == "--wob-from is bad"
    assert err.for_flag({"wob_from": "--from"}) == "--from is bad"


def test_simulate_well_and_wave_map_commands(tmp_path, capsys):
    import json as _json

    out = tmp_path / "w.json"
    assert main(["simulate", "--well", "well-a", "--set", "rpm=40", "--t-end", "20", "--json", str(out)]) == 0
    d = _json.loads(out.read_text())
    assert d["well"] == "well-a" and d["cells"] == 250 and 0 <= d["stick_fraction"] <= 1
    assert d["provenance"]["command"].startswith("python -m drill_env simulate --well well-a --set rpm=40")
    m = tmp_path / "m.json"
    assert (
        main(["wave-map", "--rpm", "40,80", "--values", "1.0", "--t-end", "60", "--window", "20", "--json", str(m)])
        == 0
    )
    assert len(_json.loads(m.read_text())["rpm"]) == 2
    assert main(["simulate", "--well", "well-a", "--set", "rpmx=4", "--t-end", "5"]) == 2
    assert "unknown well field 'rpmx'" in capsys.readouterr().err
