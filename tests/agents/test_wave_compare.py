"""The wave tier in the evaluation: the industrial drives as baselines, its tiers, its metrics off bottom."""

from __future__ import annotations

import numpy as np

from agents.compare import compare
from agents.evaluate import evaluate

ENV = "drill_env/DrillStringWave-v0"
SHORT = {"episode_seconds": 6.0, "success_tail_seconds": 2.0}


def test_each_industrial_drive_is_a_baseline_on_every_tier():
    rows = compare(
        ENV,
        [],
        episodes=2,
        seed=0,
        surface_only=False,
        env_kwargs=SHORT,
        tiers=("window", "mismatch", "drift"),
        progress=False,
    )
    assert {(r["tier"], r["method"]) for r in rows} == {
        (t, m) for t in ("window", "mismatch", "drift") for m in ("stiff-pi", "soft-torque", "z-torque")
    }
    for r in rows:
        assert 0.0 <= r["stick_time_fraction"] <= 1.0 and r["wob_tracking_error"] == 0.0  # off bottom


def test_a_baseline_runs_its_drive_and_the_tiers_change_the_plant():
    stiff = evaluate(ENV, "stiff-pi", 2, 0, dict(SHORT))
    z = evaluate(ENV, "z-torque", 2, 0, dict(SHORT))
    # the same starts (the stiff PI's stick-slip), another drive: other episodes
    assert stiff["per_episode"][0]["start"] == z["per_episode"][0]["start"] == "stick-slip"
    assert stiff["aggregate"]["return"] != z["aggregate"]["return"]
    mism = evaluate(ENV, "stiff-pi", 2, 0, dict(SHORT), tier="mismatch")
    plants = [e["plant"] for e in mism["per_episode"]]
    assert plants[0]["mud_damping"] != plants[1]["mud_damping"]
    assert np.isfinite(mism["aggregate"]["return"])
