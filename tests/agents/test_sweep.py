"""agents.sweep: a two-trial sweep on a local Ray instance, its table, best config and resume."""

from __future__ import annotations

import json
import shutil

import pytest
import yaml

from agents.sweep import load_sweep, main, trial_name

TINY = {
    "algo": "ppo",
    "config": "configs/ppo.yml",
    "timesteps": 128,
    "seeds": [0],
    "search": "grid",
    "space": {"learning_rate": [3.0e-4, 1.0e-3], "n_envs": [2], "n_steps": [64], "batch_size": [64]},
    "evaluation": {"episodes": 2, "tier": "window"},
    "eval_freq": 100000,
    "env_kwargs": {"episode_seconds": 10.0},
}


def test_bad_sweep_files_get_one_line_naming_the_field(tmp_path, capsys):
    for change, message in [
        ({"search": "random"}, "search = 'random' is unknown: allowed grid, optuna"),
        ({"seeds": []}, "seeds = [] must be a non-empty list"),
        ({"space": {}}, "space is empty"),
        ({"evaluation": {"tier": "storm"}}, "evaluation.tier = 'storm' is unknown"),
        ({"budget": 3}, "unknown field(s) ['budget']"),
    ]:
        path = tmp_path / "bad.yml"
        path.write_text(yaml.safe_dump({**TINY, **change}))
        assert main(["--config", str(path), "--out", str(tmp_path / "never")]) == 2
        err = capsys.readouterr().err.strip()
        assert err.count("\n") == 0 and message in err, err
    assert not (tmp_path / "never").exists()


def test_a_two_trial_sweep_runs_locally_writes_its_table_and_best_config_and_resumes(tmp_path, capsys):
    sweep = tmp_path / "tiny.yml"
    sweep.write_text(yaml.safe_dump(TINY))
    out = tmp_path / "out"
    assert main(["--config", str(sweep), "--out", str(out), "--quiet"]) == 0
    printed = capsys.readouterr().out
    assert "| batch_size | learning_rate | n_envs | n_steps | seeds |" in printed
    results = json.loads((out / "results.json").read_text())
    assert len(results["trials"]) == 2 and len(results["configurations"]) == 2
    spec = load_sweep(str(sweep))
    for rate in (3.0e-4, 1.0e-3):
        folder = out / "trials" / trial_name({"learning_rate": rate, "n_envs": 2, "n_steps": 64, "batch_size": 64}, 0)
        # each trial is an ordinary train.py run folder, on its own zoo file
        for name in ("model.zip", "best_model.zip", "vecnormalize.pkl", "args.yml", "config.yml", "hyperparams.yml"):
            assert (folder / name).exists(), name
        used = yaml.safe_load((folder / "config.yml").read_text())[spec.env]
        assert used["learning_rate"] == rate and used["n_envs"] == 2
    best = yaml.safe_load((out / "best.yml").read_text())[spec.env]
    top = results["configurations"][0]
    assert best["learning_rate"] == top["hyperparameters"]["learning_rate"] and best["policy"] == "MlpPolicy"
    # resume: without the Ray state, the trials' own results are reused and nothing retrains
    stamp = {p: p.stat().st_mtime_ns for p in out.glob("trials/*/model.zip")}
    shutil.rmtree(out / "ray")
    assert main(["--config", str(sweep), "--out", str(out), "--quiet"]) == 0
    assert {p: p.stat().st_mtime_ns for p in out.glob("trials/*/model.zip")} == stamp
    again = json.loads((out / "results.json").read_text())
    means = [c["success_mean"] for c in results["configurations"]]
    assert [c["success_mean"] for c in again["configurations"]] == means


@pytest.fixture(autouse=True)
def _shutdown_ray():
    yield
    import ray

    if ray.is_initialized():
        ray.shutdown()
