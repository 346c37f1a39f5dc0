import subprocess
import sys
from pathlib import Path

import yaml

ROOT = Path(__file__).parents[2]


def run(*args):
    return subprocess.run([sys.executable, "train.py", *args], cwd=ROOT, capture_output=True, text=True)


def test_train_smoke_writes_a_zoo_style_run_and_resume_continues(tmp_path):
    out = tmp_path / "run"
    res = run(
        "--algo",
        "ppo",
        "--timesteps",
        "4096",
        "--eval-freq",
        "2048",
        "--eval-episodes",
        "1",
        "--out",
        str(out),
        "--no-progress",
    )
    assert res.returncode == 0, res.stderr
    names = {p.name for p in out.iterdir()}
    assert {"model.zip", "best_model.zip", "vecnormalize.pkl", "config.yml", "args.yml", "evaluations.npz"} <= names
    assert "drill_env/DrillString-v0" in yaml.safe_load((out / "config.yml").read_text())
    assert not [n for n in names if n.endswith(".tmp") or n.startswith(".")]
    res = run("--resume", str(out), "--timesteps", "8192", "--no-progress")
    assert res.returncode == 0, res.stderr
    assert "(8192 steps)" in res.stdout


def test_sac_smoke(tmp_path):
    res = run(
        "--algo", "sac", "--timesteps", "600", "--eval-freq", "100000", "--out", str(tmp_path / "sac"), "--no-progress"
    )
    assert res.returncode == 0, res.stderr
    assert (tmp_path / "sac" / "model.zip").exists()


def test_bad_input_is_named(tmp_path):
    res = run("--resume", str(tmp_path / "nothing"))
    assert res.returncode == 2 and "no model.zip to continue from" in res.stderr
