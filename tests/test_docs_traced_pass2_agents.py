"""The agents pages' findings a second pass of issue 37 found untraced: each one checked on its result files.

The pages are the README, agents_benchmark.md, agents_surface.md, results.md and the first-training tutorial.
A row is one sentence (or clause) of a page: the page, the result files (``results/NAME.json``) and a function
of their JSON that gives the sentence's text. Most of these sentences state a finding without a figure (a
ranking, "on every tier", "the same success"); the function checks the finding on the files (:func:`_given`)
and formats whatever figures the sentence quotes from them.
"""

from __future__ import annotations

from collections.abc import Callable

import pytest

from tests.docs_trace import ROOT
from tests.docs_trace import given as _given
from tests.docs_trace import load_result as _load
from tests.docs_trace import pct as _pct
from tests.docs_trace import root_page as _flat
from tests.docs_trace import trained_runs as _runs

TIERS = ("window", "mismatch", "drift")
CHANGED = ("mismatch", "drift")


def _five(result: dict, tier: str, prefix: str = "") -> dict:
    """The five-seed summary on one tier (of the variant starting with ``prefix``)."""
    (s,) = [s for s in result["summary"] if s["seeds"] == 5 and s["tier"] == tier and s["variant"].startswith(prefix)]
    return s


def _baseline(result: dict, tier: str, method: str) -> dict:
    (s,) = [s for s in result["summary"] if s["seeds"] == 1 and s["tier"] == tier and s["variant"] == method]
    return s


def _row(result: dict, tier: str, method: str) -> dict:
    return next(r for r in result["rows"] if r["tier"] == tier and r["method"] == method)


# --- the wave tier: README.md and results.md (results/wave-compare.json) ---------------------------------


def _above_z_torque(wave: dict) -> tuple[bool, bool]:
    """Whether PPO's IQM beats Z-Torque's on every tier, and whether every seed sticks less than it on every tier."""
    ppo = {t: _five(wave, t) for t in TIERS}
    z = {t: _baseline(wave, t, "z-torque") for t in TIERS}
    more = all(ppo[t]["success_iqm"] > z[t]["success_iqm"] for t in TIERS)
    less = all(max(ppo[t]["per_seed_stick"]) < z[t]["stick_iqm"] for t in TIERS)
    return more, less


def _readme_wave(wave: dict) -> str:
    more, less = _above_z_torque(wave)
    ppo, z = _five(wave, "window"), _baseline(wave, "window", "z-torque")
    return _given(
        more and less,
        f"succeeds more often than Z-Torque on every tier (IQM {_pct(ppo['success_iqm'])} against "
        f"{_pct(z['success_iqm'])} from stick–slip starts) and sticks less on every seed",
    )


def _results_wave(wave: dict) -> str:
    more, less = _above_z_torque(wave)
    best = set()
    for t in TIERS:  # the industrial drives: the baselines, Z-Torque the best of them on every tier
        drives = [s for s in wave["summary"] if s["seeds"] == 1 and s["tier"] == t]
        top = max(s["success_iqm"] for s in drives)
        best |= {s["variant"] for s in drives if s["success_iqm"] == top}
    return _given(
        more and less and best == {"z-torque"},
        "(`ppo_wave`) beats the best industrial drive on every tier, and sticks less on every seed.",
    )


# --- results.md: the free-running rig (results/rig-free-*.json) ----------------------------------------


def _lqr_holds(ppo: dict) -> str:
    return _given(
        _row(ppo, "window", "lqr-observer")["success_rate"] == 1.0,
        "On the free-running rig the LQR with an observer holds every held-out draw",
    )


def _residual_keeps(residual: dict) -> str:
    lqr = _row(residual, "window", "lqr-observer")
    s = _five(residual, "window")
    same = s["success_iqm"] == lqr["success_rate"] and f"{s['stick_iqm']:.4f}" == f"{lqr['stick_time_fraction']:.4f}"
    return _given(same, "and the residual policy keeps the LQR's figures")


# --- agents_benchmark.md and first_training.md: PPO on JAX ---------------------------------------------


def _contains(interval: list[float], x: float) -> bool:
    return interval[0] <= x <= interval[1]


def _jax_against_sb3(jax: dict, sb3: dict) -> str:
    """The nominal PPO on both libraries: which tiers agree within their intervals, and the drift tier's order."""
    j, s = ({t: _five(r, t) for t in TIERS} for r in (jax, sb3))

    def agree(t: str) -> bool:  # each IQM inside the other's interval
        return _contains(s[t]["success_ci"], j[t]["success_iqm"]) and _contains(j[t]["success_ci"], s[t]["success_iqm"])

    drift_lower = j["drift"]["success_iqm"] < s["drift"]["success_iqm"]
    overlap = j["drift"]["success_ci"][1] >= s["drift"]["success_ci"][0]
    return _given(
        agree("window") and agree("mismatch") and not agree("drift") and drift_lower and overlap,
        "The window and the mismatch tiers agree within their intervals; on the drift tier the JAX runs' IQM is "
        "lower, its interval overlapping SB3's. So `make train` stayed on SB3 then, the route with the better "
        "drift figures.",
    )


def _jax_route(sb3: dict, jax: dict, bench: dict) -> tuple[bool, bool, bool]:
    """The error-integral PPO on both libraries: the same IQMs, none lower on JAX, and JAX's route the faster."""
    same = all(_five(jax, t)["success_iqm"] == _five(sb3, t)["success_iqm"] for t in TIERS)
    not_lower = all(_five(jax, t)["success_iqm"] >= _five(sb3, t)["success_iqm"] for t in TIERS)
    route = bench["training"]["make_train_steps_per_s"]
    assert route["sbx"]["config"] == "ppo_integral_sbx.yml" and route["sb3"]["config"] == "ppo_integral.yml"
    return same, not_lower, route["sbx"]["rate"] > route["sb3"]["rate"]


def _default_route(sb3: dict, jax: dict, bench: dict) -> str:
    _, not_lower, faster = _jax_route(sb3, jax, bench)
    return _given(not_lower and faster, "The success is the same or better, and the JAX route is the faster (below)")


def _tutorial_route(sb3: dict, jax: dict, bench: dict) -> str:
    same, _, faster = _jax_route(sb3, jax, bench)
    return _given(same and faster, "with the same success and faster")


# --- agents_surface.md: the off-policy algorithms ------------------------------------------------------

ALGORITHMS = {  # the algorithm's variant prefix: its nominal file and its error-integral file
    "SAC": ("field-sac-sbx", "field-sac-integral"),
    "TQC": ("field-offpolicy", "field-offpolicy-integral"),
    "CROSSQ": ("field-offpolicy", "field-offpolicy-integral"),
}
OFFPOLICY_FILES = ("field-sac-sbx", "field-sac-integral", "field-offpolicy", "field-offpolicy-integral")


def _nominal_and_integral(files: dict[str, dict], algo: str) -> tuple[dict[str, float], dict[str, float]]:
    nominal, integral = (files[name] for name in ALGORITHMS[algo])
    iqm = lambda r: {t: _five(r, t, algo)["success_iqm"] for t in TIERS}  # noqa: E731
    return iqm(nominal), iqm(integral)


def _offpolicy_gain(*results: dict) -> str:
    files = dict(zip(OFFPOLICY_FILES, results))
    rise = all(
        integral[t] > nominal[t]
        for algo in ALGORITHMS
        for nominal, integral in [_nominal_and_integral(files, algo)]
        for t in CHANGED
    )
    return _given(rise, "TQC and CrossQ gain on the changed strings too.")  # "too": as SAC does


def _none_of_the_three(*results: dict) -> str:
    """Of the integral routes only TQC holds 95 % of the window on every seed and 90 % IQM on both changed tiers."""
    files = dict(zip(OFFPOLICY_FILES, results))
    meets = [
        a
        for a in ALGORITHMS
        if min(r["success_rate"] for r in _runs(files[ALGORITHMS[a][1]], "window", a)) >= 0.95
        and all(_nominal_and_integral(files, a)[1][t] >= 0.90 for t in CHANGED)
    ]
    return _given(
        meets == ["TQC"],
        "TQC holds 95 % or more of the window on every seed: the one of the three that reaches 95 % on every seed "
        "and 90 % on both changed tiers.",
    )


def _integral_best(*results: dict) -> str:
    """TQC's and CrossQ's integral configs are their sbx defaults and beat their nominal ones (mean IQM over the
    tiers); SAC's default is the decaying rate's, which beats its integral config, which beats its nominal one."""
    from agents.zoo import BEST_CONFIGS

    *offpolicy, decay = results
    files = dict(zip(OFFPOLICY_FILES, offpolicy))
    better = []
    for algo in ALGORITHMS:
        default = f"{algo.lower()}_integral{'_decay' if algo == 'SAC' else ''}.yml"
        assert BEST_CONFIGS[("drill_env/DrillString-v0", algo.lower(), "sbx")] == default
        nominal, integral = _nominal_and_integral(files, algo)
        better.append(sum(integral.values()) > sum(nominal.values()))
    decayed = {t: _five(decay, t, "SAC")["success_iqm"] for t in TIERS}
    better.append(sum(decayed.values()) > sum(_nominal_and_integral(files, "SAC")[1].values()))
    return _given(
        all(better),
        "TQC's and CrossQ's integral configs are `train.py --library sbx`'s defaults, the best each has shipped "
        "across the three tiers; SAC's is the next one.",
    )


def _tqc_none(result: dict) -> str:
    worst = min(_runs(result, "window", "TQC"), key=lambda r: r["success_rate"])
    return _given(
        worst["success_rate"] == 0.0, "both in the result file): it succeeds in none of the window's episodes."
    )


def _over_speed_at_the_top(crossq: dict) -> str:
    """CrossQ seed 3's failed window episodes: over-speed at the three highest WOBs, where the target is lowest."""
    eps = crossq["per_episode"]
    failed = [e for e in eps if not e["success"]]
    fast = [e for e in failed if e["tail_speed_error"] > 0.05 and e["stick_time_fraction"] < 0.01]
    top3 = sorted(e["wob"] for e in eps)[-3:]
    lo, hi = min(e["tail_speed_error"] for e in fast), max(e["tail_speed_error"] for e in fast)
    target = sorted(eps, key=lambda e: e["tail_bit_speed"] / (1.0 + e["tail_speed_error"]))  # lowest first
    return _given(
        len(failed) == 4
        and len(fast) == 3
        and sorted(e["wob"] for e in fast) == top3
        and all(abs(e["tail_wob_error"]) < 0.02 for e in fast)
        and sorted(e["wob"] for e in target[:3]) == top3,
        f"three of its four failed window episodes turn the bit {100 * lo:.0f}–{100 * hi:.0f} % faster than the "
        f"target (the tolerance is 5 %), WOB on target, no stick, and they are the three highest WOBs of the twenty "
        f"({top3[0] / 1000:.1f}–{top3[-1] / 1000:.1f} kN), where the target speed is lowest; the fourth sticks",
    )


ROWS: list[tuple[str, str, tuple[str, ...], Callable[..., str]]] = [
    ("readme-wave", "README.md", ("wave-compare",), _readme_wave),
    ("results-wave", "docs/results.md", ("wave-compare",), _results_wave),
    ("results-lqr", "docs/results.md", ("rig-free-ppo",), _lqr_holds),
    ("results-residual", "docs/results.md", ("rig-free-residual",), _residual_keeps),
    ("jax-intervals", "docs/agents_benchmark.md", ("field-ppo-sbx", "field-ppo"), _jax_against_sb3),
    (
        "jax-default-route",
        "docs/agents_benchmark.md",
        ("field-ppo-integral", "field-ppo-integral-sbx", "bench-training"),
        _default_route,
    ),
    (
        "tutorial-route",
        "docs/tutorials/first_training.md",
        ("field-ppo-integral", "field-ppo-integral-sbx", "bench-training"),
        _tutorial_route,
    ),
    ("offpolicy-gain", "docs/agents_surface.md", OFFPOLICY_FILES, _offpolicy_gain),
    ("offpolicy-none", "docs/agents_surface.md", OFFPOLICY_FILES, _none_of_the_three),
    ("offpolicy-best", "docs/agents_surface.md", (*OFFPOLICY_FILES, "field-sac-integral-decay"), _integral_best),
    ("tqc-none", "docs/agents_surface.md", ("field-offpolicy",), _tqc_none),
    (
        "offpolicy-over-speed",
        "docs/agents_surface.md",
        ("evaluate-crossq-integral-3-window",),
        _over_speed_at_the_top,
    ),
]


@pytest.mark.parametrize(("page", "files", "text"), [r[1:] for r in ROWS], ids=[r[0] for r in ROWS])
def test_the_agents_pages_findings_are_their_result_files(page, files, text):
    """Each row's sentence, its finding checked and its figures formatted from the committed files, is in its page."""
    quoted = text(*(_load(name) for name in files))
    assert " ".join(quoted.split()) in _flat(page), f"{page} no longer says: {quoted}"


def test_benchmarks_training_md_says_how_train_py_evaluates():
    """benchmarks_training.md: the periodic evaluation's episodes and frequency are train.py's defaults."""
    import sys

    sys.path.insert(0, str(ROOT))
    import train

    defaults = train.TrainArgs()
    quoted = (
        f"`train.py` also evaluates {defaults.eval_episodes} of the env's episodes (the same ones every time) every "
        f"{defaults.eval_freq // 1000}k steps, side by side"
    )
    assert defaults.eval_episodes <= train.MAX_EVAL_ENVS  # "side by side": one batch
    assert quoted in _flat("docs/benchmarks_training.md")
