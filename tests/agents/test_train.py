import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pytest
import yaml

ROOT = Path(__file__).parents[2]


def jax_leaves(tree):
    """The arrays of a JAX pytree (a network's parameters), in order."""
    import jax

    return jax.tree_util.tree_leaves(tree)


def run(*args):
    return subprocess.run([sys.executable, "train.py", *args], cwd=ROOT, capture_output=True, text=True)


def evaluate_run(policy, capsys):
    """One evaluation episode of a trained policy through the CLI (in this process): exit code, output."""
    from agents.evaluate import main

    capsys.readouterr()
    code = main(["--policy", str(policy), "--episodes", "1"])
    captured = capsys.readouterr()
    return code, captured.out, captured.err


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
        "--quiet",
    )
    assert res.returncode == 0, res.stderr
    names = {p.name for p in out.iterdir()}
    assert {"model.zip", "best_model.zip", "vecnormalize.pkl", "config.yml", "args.yml", "evaluations.npz"} <= names
    assert "drill_env/DrillString-v0" in yaml.safe_load((out / "config.yml").read_text())
    assert not [n for n in names if n.endswith(".tmp") or n.startswith(".")]
    res = run("--resume", str(out), "--timesteps", "8192", "--quiet")
    assert res.returncode == 0, res.stderr
    assert "(8192 steps)" in res.stdout
    # a total already reached says so (the old spelling of --quiet still works, with a notice)
    res = run("--resume", str(out), "--timesteps", "8192", "--no-progress")
    assert res.returncode == 0, res.stderr
    assert "already trained 8192 of 8192 steps; nothing to do" in res.stderr
    assert "--no-progress is deprecated; use --quiet" in res.stderr
    # a copy of the policy without its normalisation statistics is refused, not run on raw readings
    from agents.evaluate import evaluate

    bare = tmp_path / "bare"
    bare.mkdir()
    for name in ("best_model.zip", "config.yml", "args.yml"):
        shutil.copy(out / name, bare / name)
    with pytest.raises(ValueError, match="trained with normalize, but no vecnormalize.pkl"):
        evaluate("drill_env/DrillString-v0", "", 1, 0, policy_path=str(bare / "best_model.zip"))
    # a run trained with reward weights of its own is evaluated on the env's reward: its return compares
    reweighted = tmp_path / "reweighted"
    shutil.copytree(out, reweighted)
    config = yaml.safe_load((out / "config.yml").read_text())
    hp = config["drill_env/DrillString-v0"]
    hp["env_kwargs"] = {**(hp.get("env_kwargs") or {}), "reward": {"stick": 40.0, "bit_speed_tracking": 9.0}}
    (reweighted / "config.yml").write_text(yaml.safe_dump(config))
    from agents.runs import read_run

    assert read_run(reweighted).env_kwargs["reward"]["stick"] == 40.0
    own, other = (
        evaluate("drill_env/DrillString-v0", "", 1, 0, policy_path=str(d / "best_model.zip"))["aggregate"]["return"]
        for d in (out, reweighted)
    )
    assert other == own


def test_sac_smoke(tmp_path):
    res = run("--algo", "sac", "--timesteps", "600", "--eval-freq", "100000", "--out", str(tmp_path / "sac"), "--quiet")
    assert res.returncode == 0, res.stderr
    assert (tmp_path / "sac" / "model.zip").exists()


def test_sac_on_jax_trains_resumes_and_evaluates_as_the_library_it_was_saved_by(tmp_path, capsys):
    """`--library sbx`: Stable Baselines Jax's SAC behind the same run folder, resume and evaluation."""
    out = tmp_path / "sbx"
    config = tmp_path / "sac_sbx.yml"
    hp = yaml.safe_load((ROOT / "configs" / "sac_sbx.yml").read_text())["drill_env/DrillString-v0"]
    config.write_text(yaml.safe_dump({"default": {**hp, "n_envs": 2, "learning_starts": 100, "gradient_steps": 1}}))
    common = ("--eval-freq", "100000", "--quiet")
    res = run(
        "--algo", "sac", "--library", "sbx", "--config", str(config), "--timesteps", "400", "--out", str(out), *common
    )
    assert res.returncode == 0, res.stderr
    assert yaml.safe_load((out / "args.yml").read_text())["library"] == "sbx"
    res = run("--resume", str(out), "--timesteps", "600", *common)
    assert res.returncode == 0, res.stderr
    assert "(600 steps)" in res.stdout
    from agents.runs import read_run

    assert read_run(out).library == "sbx" and read_run(out).label.startswith("SAC (sbx)")
    code, stdout, stderr = evaluate_run(out / "best_model.zip", capsys)
    assert code == 0, stderr
    assert stdout.startswith(str(out / "best_model.zip"))


def test_algorithm_and_library_are_checked_by_name():
    from agents.algorithms import algorithm_class, check_algorithm

    # the library names the parameter, the command line its flag
    with pytest.raises(ValueError, match="^algo 'a2c' is unknown: allowed ppo, sac, ppo_lstm, tqc, crossq"):
        check_algorithm("a2c")
    with pytest.raises(
        ValueError, match="^algo ppo_lstm is not in the sbx library: allowed there ppo, sac, tqc, crossq"
    ):
        check_algorithm("ppo_lstm", "sbx")
    assert algorithm_class("crossq", "sb3").__name__ == "CrossQ"
    res = run("--algo", "ppo_lstm", "--library", "sbx", "--out", "/nonexistent/never")
    assert res.returncode == 2 and "--algo ppo_lstm is not in the sbx library" in res.stderr


def test_bad_input_is_named(tmp_path):
    res = run("--resume", str(tmp_path / "nothing"))
    assert res.returncode == 2 and "no model.zip to continue from" in res.stderr
    res = run("--config", str(tmp_path / "missing.yml"), "--out", str(tmp_path / "never"))
    assert res.returncode == 2
    assert res.stderr.strip().splitlines() == [
        f"train.py: error: --config {tmp_path / 'missing.yml'}: no such file (a zoo-style YAML, e.g. configs/ppo.yml)"
    ]
    assert not (tmp_path / "never").exists()


def test_a_best_model_rule_other_than_return_or_success_is_refused(tmp_path):
    config = tmp_path / "ppo.yml"
    config.write_text(yaml.safe_dump({"default": {"n_timesteps": 1000, "select_best": "speed"}}))
    res = run("--config", str(config), "--out", str(tmp_path / "run"))
    assert res.returncode == 2
    assert res.stderr.strip().splitlines()[-1] == (
        "train.py: error: select_best = 'speed' is not allowed: one of 'return', 'success', 'final'"
    )
    assert not (tmp_path / "run").exists()


def test_select_best_final_keeps_the_last_model(tmp_path):
    """``select_best: final``: best_model.zip is the model at the end, not an earlier evaluation's."""
    import torch
    from stable_baselines3 import PPO

    config = tmp_path / "ppo.yml"
    entry = {"n_envs": 4, "n_steps": 256, "batch_size": 256, "n_timesteps": 4096, "select_best": "final"}
    config.write_text(yaml.safe_dump({"default": entry}))
    out = tmp_path / "run"
    res = run("--config", str(config), "--eval-freq", "1024", "--eval-episodes", "1", "--out", str(out), "--quiet")
    assert res.returncode == 0, res.stderr[-2000:]
    final, best = PPO.load(out / "model.zip"), PPO.load(out / "best_model.zip")
    for a, b in zip(final.policy.state_dict().values(), best.policy.state_dict().values()):
        assert torch.equal(a, b)
    assert len(np.load(out / "evaluations.npz")["timesteps"]) >= 3  # the evaluations still ran


def test_crossq_on_jax_follows_a_learning_rate_schedule():
    """sbx's own CrossQ keeps its first rate; ours sets the schedule's value before each update, as sbx's SAC."""
    import gymnasium as gym
    import numpy as np

    from agents.algorithms import algorithm_class
    from agents.zoo import linear_schedule

    env = gym.make("Pendulum-v1")
    crossq = algorithm_class("crossq", "sbx")
    model = crossq("MlpPolicy", env, learning_rate=linear_schedule(1e-3), learning_starts=50, seed=0)
    model.learn(200)
    actor, critic = model.policy.actor_state.opt_state, model.policy.qf_state.opt_state
    # the last update's progress remaining is 1 / 200 or less: the rate has decayed from 1e-3 to about 0
    for state in (actor, critic):
        assert 0.0 <= float(state.hyperparams["learning_rate"]) <= 1e-3 / 200
        assert np.isclose(float(state.hyperparams["b1"]), 0.5)  # CrossQ's Adam, as sbx sets it unwrapped
    constant = crossq("MlpPolicy", env, learning_rate=1e-3, learning_starts=50, seed=0)
    assert not hasattr(constant.policy.actor_state.opt_state, "hyperparams")  # unchanged for a number
    saved = model.policy.actor_state.params
    with tempfile.TemporaryDirectory() as d:
        model.save(f"{d}/m.zip")
        back = crossq.load(f"{d}/m.zip", env=env)
    assert all(np.allclose(a, b) for a, b in zip(jax_leaves(saved), jax_leaves(back.policy.actor_state.params)))
    back.learn(100, reset_num_timesteps=False)  # a loaded run trains on


def test_frame_stacked_surface_only_run_evaluates_on_its_own_env(tmp_path, capsys):
    hp = yaml.safe_load((ROOT / "configs" / "ppo.yml").read_text())["default"]
    config = tmp_path / "ppo.yml"
    config.write_text(yaml.safe_dump({"default": {**hp, "frame_stack": 3, "n_envs": 4}}))
    out = tmp_path / "run"
    res = run(
        *("--config", str(config), "--timesteps", "2048", "--eval-freq", "100000", "--out", str(out)),
        *("--quiet", "--env-kwargs", "surface_only:True"),
    )
    assert res.returncode == 0, res.stderr
    # evaluate picks up surface_only and the stack from the run folder (else the shapes clash)
    code, stdout, stderr = evaluate_run(out / "best_model.zip", capsys)
    assert code == 0, stderr
    assert "success" in stdout


def test_evaluation_frame_stack_matches_sb3():
    import numpy as np
    from gymnasium import spaces
    from stable_baselines3.common.vec_env.stacked_observations import StackedObservations

    from agents.rollout import FrameStack

    rng = np.random.default_rng(0)
    space = spaces.Box(-10, 10, (5,), np.float32)
    ours, theirs = FrameStack(3, 4, 5), StackedObservations(3, 4, space)  # three envs, as a batch
    obs = rng.normal(size=(3, 5)).astype(np.float32)
    np.testing.assert_array_equal(ours.push(obs), theirs.reset(obs))
    for _ in range(6):
        obs = rng.normal(size=(3, 5)).astype(np.float32)
        stacked, _ = theirs.update(obs, np.array([False] * 3), [{}] * 3)
        np.testing.assert_array_equal(ours.push(obs), stacked)


def test_every_agent_config_is_zoo_format_and_builds_its_env():
    import gymnasium as gym

    import drill_env  # noqa: F401

    configs = sorted((ROOT / "configs").glob("*.yml"))
    assert {p.name for p in configs} >= {"ppo.yml", "sac.yml", "ppo_surface.yml", "ppo_lstm.yml"}
    for path in configs:
        data = yaml.safe_load(path.read_text())
        # a config for the lumped tier carries its default; one for another tier names its env only
        assert "default" in data or (data and all(k in gym.registry for k in data)), path
        for env_id, hp in data.items():
            assert env_id == "default" or env_id in gym.registry, (path, env_id)
            assert float(hp["n_timesteps"]) >= 1e5 and hp["policy"] in ("MlpPolicy", "MlpLstmPolicy")
            env = gym.make("drill_env/DrillString-v0" if env_id == "default" else env_id, **hp.get("env_kwargs", {}))
            env.reset(seed=0)
    surface = yaml.safe_load((ROOT / "configs" / "ppo_surface.yml").read_text())["default"]["env_kwargs"]
    env = gym.make("drill_env/DrillString-v0", **surface).unwrapped
    assert env.cfg.surface_only and env.cfg.delay_steps == 1


def test_run_label_names_algorithm_network_seed_and_budget(tmp_path):
    from agents.runs import read_run

    (tmp_path / "args.yml").write_text(yaml.safe_dump({"algo": "sac", "seed": 3, "timesteps": None}))
    hp = {"n_timesteps": 3e5, "policy_kwargs": "dict(net_arch=[256, 256])"}
    (tmp_path / "config.yml").write_text(yaml.safe_dump({"drill_env/DrillString-v0": hp}))
    assert read_run(tmp_path).label == "SAC [256, 256] seed 3 (300k steps)"
    hp.update(learning_rate="lin_1e-3", select_best="final")
    (tmp_path / "config.yml").write_text(yaml.safe_dump({"drill_env/DrillString-v0": hp}))
    assert read_run(tmp_path).label == ("SAC [256, 256] seed 3 (300k steps), final model kept")
    assert read_run(tmp_path / "missing").label == str(tmp_path / "missing")


def test_training_curves_plot_and_name_a_missing_run(tmp_path):
    import numpy as np

    from agents.curves import evaluation_curve, main

    run = tmp_path / "run"
    run.mkdir()
    (run / "args.yml").write_text(yaml.safe_dump({"algo": "ppo", "seed": 0, "env_kwargs": {"surface_only": True}}))
    np.savez(run / "evaluations.npz", timesteps=np.array([10, 20]), results=np.array([[1.0, 3.0], [5.0, 5.0]]))
    steps, mean, std = evaluation_curve(run)
    np.testing.assert_array_equal(mean, [2.0, 5.0])
    np.testing.assert_array_equal(std, [1.0, 0.0])
    out = tmp_path / "curves.png"
    assert main(["--runs", str(run), "--plot", str(out)]) == 0
    assert out.read_bytes()[:4] == b"\x89PNG"
    assert main(["--runs", str(tmp_path / "nothing"), "--out", str(tmp_path / "x.png")]) == 2
    assert not (tmp_path / "x.png").exists()


def test_recurrent_ppo_smoke_trains_and_evaluates_with_its_hidden_state(tmp_path, capsys):
    out = tmp_path / "lstm"
    res = run(*("--algo", "ppo_lstm", "--timesteps", "1024", "--eval-freq", "100000", "--out", str(out), "--quiet"))
    assert res.returncode == 0, res.stderr
    assert yaml.safe_load((out / "config.yml").read_text())["drill_env/DrillString-v0"]["policy"] == "MlpLstmPolicy"
    code, stdout, stderr = evaluate_run(out / "best_model.zip", capsys)
    assert code == 0, stderr
    assert stdout.startswith(str(out / "best_model.zip"))


def test_policy_kwargs_are_parsed_not_evaluated():
    import torch

    from agents.zoo import parse_policy_kwargs

    assert parse_policy_kwargs("dict(net_arch=[64, 64], log_std_init=-0.5, ortho_init=False)") == {
        "net_arch": [64, 64],
        "log_std_init": -0.5,
        "ortho_init": False,
    }
    got = parse_policy_kwargs(
        "dict(net_arch=dict(pi=[32], vf=[32]), activation_fn=nn.ReLU, optimizer_class=th.optim.Adam)"
    )
    assert got["net_arch"] == {"pi": [32], "vf": [32]}
    assert got["activation_fn"] is torch.nn.ReLU and got["optimizer_class"] is torch.optim.Adam
    assert parse_policy_kwargs("{'net_arch': [8]}") == {"net_arch": [8]}
    # the escape an eval with empty builtins lets through, and other code
    escape = "dict(x=().__class__.__base__.__subclasses__())"
    for text, needle in (
        (escape, "is not allowed"),
        ("__import__('os').system('true')", "is not allowed"),
        ("dict(**{'a': 1})", "unpacks a mapping"),
        ("[64, 64]", "must be dict"),
        ("dict(net_arch=[64,", "not a Python expression"),
    ):
        with pytest.raises(ValueError, match=needle) as err:
            parse_policy_kwargs(text, "ppo.yml: policy_kwargs")
        assert str(err.value).startswith("ppo.yml: policy_kwargs: ") and "\n" not in str(err.value)
    # every shipped config parses
    from pathlib import Path

    import yaml

    for path in Path(__file__).resolve().parents[2].glob("configs/*.yml"):
        for name, entry in yaml.safe_load(path.read_text()).items():
            if isinstance(entry, dict) and isinstance(entry.get("policy_kwargs"), str):
                assert isinstance(parse_policy_kwargs(entry["policy_kwargs"], f"{path.name}: {name}"), dict)


def test_seeds_make_one_run_per_seed_each_in_its_own_folder():
    """`--seeds 0 1 2` names runs/<out>-0 .. -2 (or fills {seed}); a repeated seed and --resume are refused."""
    from train import parse_runs

    runs = parse_runs(["--seeds", "0", "1", "2", "--out", "runs/ppo-wave"])
    assert [(r.seed, r.out) for r in runs] == [(0, "runs/ppo-wave-0"), (1, "runs/ppo-wave-1"), (2, "runs/ppo-wave-2")]
    assert [r.out for r in parse_runs(["--seeds", "3", "4", "--out", "runs/s{seed}/ppo"])] == [
        "runs/s3/ppo",
        "runs/s4/ppo",
    ]
    assert [(r.seed, r.out) for r in parse_runs(["--seeds", "5"])] == [(5, None)]  # the default runs/<algo>-5
    assert [(r.seed, r.out) for r in parse_runs(["--seed", "7"])] == [(7, None)]
    with pytest.raises(ValueError, match="given twice"):
        parse_runs(["--seeds", "1", "1"])
    with pytest.raises(ValueError, match="--resume"):
        parse_runs(["--seeds", "1", "2", "--resume", "runs/x"])


def test_without_a_config_a_run_takes_the_best_shipped_entry_for_its_env():
    """BEST_CONFIGS: every entry exists and holds its env; other pairs take configs/<algo>.yml; SAC on SB3 says so."""
    from agents.zoo import BEST_CONFIGS, default_config

    for (env, algo, library), name in BEST_CONFIGS.items():
        path = ROOT / "configs" / name
        assert path.is_file() and env in yaml.safe_load(path.read_text()), name
        got, why = default_config(env, algo, library)
        assert Path(got).name == name and name in why
    assert Path(default_config("drill_env/DrillRig-v0", "ppo", "sb3")[0]).name == "ppo_rig.yml"
    got, why = default_config("drill_env/DrillString-v0", "sac", "sb3")
    assert Path(got).name == "sac.yml" and "--library sbx" in why and "sac_integral_decay.yml" in why
    assert default_config("drill_env/DrillRig-v0", "tqc", "sbx") == (str(ROOT / "configs" / "tqc.yml"), None)


@pytest.mark.parametrize("threads", [1, 2])
def test_jax_starts_with_every_thread_count(threads):
    """``train.py --threads N --library sbx``: the XLA flags set before JAX starts must be ones XLA reads."""
    code = (
        "import os, sys\n"
        "from agents.threads import configure_threads\n"
        f"configure_threads({threads})\n"
        "import jax, jax.numpy as jnp\n"
        "assert float(jax.jit(lambda x: (x * x).sum())(jnp.arange(4.0))) == 14.0\n"
        "print(os.environ.get('XLA_FLAGS', ''))\n"
    )
    env = {k: v for k, v in os.environ.items() if k not in ("XLA_FLAGS", "NUMBA_NUM_THREADS")}
    done = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, env=env, check=False, timeout=300
    )
    assert done.returncode == 0, done.stderr[-2000:]
    # one thread: Eigen's multithreading off; more: XLA's own pool, no flag
    assert ("xla_cpu_multi_thread_eigen=false" in done.stdout) == (threads == 1)
