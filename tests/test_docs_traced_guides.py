"""The guides' measured figures (issue 37): each one formatted from its committed result file and found in its page.

The pages are the tutorials, the agents, rig, benchmark, environment, layer and model guides. A row is one
figure, or the figures a sentence quotes together: the page, the result files (``results/NAME.json``) and a
function of their JSON that gives the sentence's text. Where a sentence's claim rests on the figures (a
ranking, a bound), the function checks it too (:func:`_given`).
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable

import pytest

from tests.docs_trace import ROOT
from tests.docs_trace import given as _given
from tests.docs_trace import load_result as _load
from tests.docs_trace import pct as _pct
from tests.docs_trace import root_page as _flat
from tests.docs_trace import sci as _sci
from tests.docs_trace import trained_runs as _runs

WORDS = {1: "one", 2: "two", 3: "three", 4: "four", 5: "five"}


def _span(values: list[float]) -> str:
    """Percentages as the pages write a range: ``10–35 %``."""
    return f"{100 * min(values):.0f}–{_pct(max(values))}"


def _interval(s: dict) -> str:
    """A summary's success IQM and its interval: ``98 % [95 %, 100 %]``."""
    lo, hi = s["success_ci"]
    return f"{_pct(s['success_iqm'])} [{_pct(lo)}, {_pct(hi)}]"


def _and(items: list) -> str:
    """``0 and 1``, ``2, 3 and 4``."""
    items = [str(i) for i in items]
    return items[0] if len(items) == 1 else ", ".join(items[:-1]) + " and " + items[-1]


def _row(result: dict, tier: str, method: str) -> dict:
    """A compare file's row of one method on one tier."""
    return next(r for r in result["rows"] if r["tier"] == tier and r["method"] == method)


def _baselines(result: dict, tier: str) -> list[dict]:
    return [r for r in result["rows"] if r["tier"] == tier and r["run"] is None]


def _seed(row: dict) -> int:
    return int(re.search(r"seed (\d+)", row["method"]).group(1))


def _five(result: dict, tier: str, prefix: str = "") -> dict:
    """The five-seed summary on one tier (of the variant starting with ``prefix``)."""
    (s,) = [s for s in result["summary"] if s["seeds"] == 5 and s["tier"] == tier and s["variant"].startswith(prefix)]
    return s


def _best_baseline(result: dict, tier: str) -> str:
    """The baseline with the highest success on a tier (one, or the check fails)."""
    rows = _baselines(result, tier)
    top = max(r["success_rate"] for r in rows)
    (best,) = [r["method"] for r in rows if r["success_rate"] == top]
    return best


TIERS = ("window", "mismatch", "drift")


# --- agents_benchmark.md ---------------------------------------------------------------------------------


def _z_torque(full: dict, surface: dict) -> str:
    def cells(result: dict) -> str:
        z = [_row(result, t, "z-torque")["success_rate"] for t in TIERS]
        soft = [_row(result, t, "soft-torque")["success_rate"] for t in TIERS]
        assert all(a < b for a, b in zip(z, soft)), "Z-Torque does worse than SoftTorque on every tier"
        return " / ".join(f"{100 * x:.0f}" for x in z)

    return (
        f"Z-Torque does worse than SoftTorque on every tier: {cells(full)} % with full measurements, "
        f"{cells(surface)} % surface-only"
    )


def _plain_init(result: dict) -> str:
    seeds = _five(result, "window")["per_seed_success"]
    low = min(seeds)
    return (
        f"{WORDS[seeds.count(low)]} seeds of five learned to keep the bit out of stick–slip in {_pct(low)} "
        "of the window's episodes"
    )


def _both_libraries(*results: dict) -> str:
    (iqm,) = {_five(r, t)["success_iqm"] for r in results for t in TIERS}
    return f"Both libraries reach an interquartile mean of {_pct(iqm)} on every tier"


# --- agents_surface.md: PPO with full measurements (results/field-ppo.json) -----------------------------


def _ppo_window_seeds(result: dict) -> str:
    seeds = _five(result, "window")["per_seed_success"]
    return _given(
        min(seeds) >= 0.95,
        f"**Full measurements, window: PPO meets the target on all {WORDS[len(seeds)]} seeds** "
        f"({_span(seeds)}; target 95 %)",
    )


def _ppo_window_stick(result: dict) -> str:
    sticks = _five(result, "window")["per_seed_stick"]
    return f"It sticks {min(sticks):.4f}–{max(sticks):.4f} of the time"


def _steer_window(result: dict) -> str:
    steer = _row(result, "window", "steer")
    return _given(
        _best_baseline(result, "window") == "steer",
        f"The best baseline, the continuation-based steering heuristic, succeeds in {_pct(steer['success_rate'])} "
        f"but sticks {steer['stick_time_fraction']:.4f} of the time",
    )


def _rop(result: dict) -> str:
    ppo = [r["rop_proxy"] for r in _runs(result, "window")]
    steer, soft = (f"{_row(result, 'window', m)['rop_proxy']:.3f}" for m in ("steer", "soft-torque"))
    text = f"PPO's ROP proxy is {min(ppo):.3f}–{max(ppo):.3f}, against {steer} for steer and soft-torque"
    return _given(steer == soft, text)


def _steer_changed(result: dict) -> str:
    (rate,) = {_row(result, t, "steer")["success_rate"] for t in ("mismatch", "drift")}
    return f"On `mismatch` and `drift` the steering heuristic falls to {_pct(rate)}"


def _soft_changed(result: dict) -> str:
    m, d = (_row(result, t, "soft-torque")["success_rate"] for t in ("mismatch", "drift"))
    best = {_best_baseline(result, t) for t in ("mismatch", "drift")}
    return _given(best == {"soft-torque"}, f"Soft-torque is the best baseline there ({_pct(m)} and {_pct(d)})")


def _ppo_changed(result: dict) -> str:
    m, d = (_five(result, t)["per_seed_success"] for t in ("mismatch", "drift"))
    return f"PPO trained on the nominal model falls to {_span(m)} and {_span(d)}"


# --- agents_surface.md: TQC and CrossQ (results/field-offpolicy.json) -----------------------------------


def _crossq(result: dict) -> str:
    s = _five(result, "window", "CROSSQ")
    seeds = s["per_seed_success"]
    return _given(
        min(seeds) >= 0.95,
        f"CrossQ reaches the window tier's 95 % on each of its {len(seeds)} seeds (IQM {_interval(s)})",
    )


def _tqc(result: dict) -> str:
    s = _five(result, "window", "TQC")
    ok = [i for i, x in enumerate(s["per_seed_success"]) if x >= 0.95]
    missed = [i for i, x in enumerate(s["per_seed_success"]) if x < 0.95]
    return f"TQC does on seeds {_and(ok)}, not on seeds {_and(missed)} (IQM over the five {_interval(s)})"


def _tqc_collapse(result: dict) -> str:
    worst = min(_runs(result, "window", "TQC"), key=lambda r: r["success_rate"])
    classical = [r["rop_proxy"] for r in _baselines(result, "window") if r["method"] != "constant"]
    return (
        f"**Seed {_seed(worst)} collapses once and settles on the wrong speed.** The policy it settles on runs "
        f"the bit fast (its "
        f"window-tier ROP proxy {worst['rop_proxy']:.2f}, the classical controllers' "
        f"{min(classical):.2f}–{max(classical):.2f}, both in the result file)"
    )


def _tqc_partial(result: dict) -> str:
    partial = [r for r in _runs(result, "window", "TQC") if 0 < r["success_rate"] < 0.95]
    assert len(partial) == 2
    a, b = partial
    return (
        f"**Seeds {_seed(a)} and {_seed(b)}** stick {a['stick_time_fraction']:.4f} and "
        f"{b['stick_time_fraction']:.4f} of the time and succeed in {_pct(a['success_rate'])} and "
        f"{_pct(b['success_rate'])} of the episodes"
    )


def _offpolicy_changed(result: dict) -> str:
    cells = [r["success_rate"] for t in ("mismatch", "drift") for r in _runs(result, t)]
    soft = {t: _row(result, t, "soft-torque")["success_rate"] for t in ("mismatch", "drift")}
    below = all(_five(result, t, a)["success_iqm"] < soft[t] for t in soft for a in ("TQC", "CROSSQ"))
    return _given(
        below,
        f"Neither algorithm holds the other tiers ({_span(cells)} per seed, each one's IQM below soft-torque's "
        f"{_pct(soft['mismatch'])} and {_pct(soft['drift'])})",
    )


# --- rig.md ---------------------------------------------------------------------------------------------


def _rigid_top(result: dict) -> dict:
    return result["rigid-top"]["rows"]


def _map_row(result: dict) -> dict:
    return result["rig_map"]["rows"]["stall rule (default)"]


def _coexistence_band(top: dict, cont: dict) -> str:
    points = _rigid_top(top)["rigid top (preset)"]["special_points"]
    return (
        f"on the 6 V line between F2 ({points['F2']:.0f} N) and H ({points['H']:.0f} N); "
        f"{100 * _map_row(cont)['regions']['S1+S2']:.1f} % of the box"
    )


def _stick_fraction(top: dict) -> str:
    rows = _rigid_top(top)
    rigid, stiff = rows["rigid top (preset)"]["stick_fraction"], rows["stiff springs"]["stick_fraction"]
    return _given(
        abs(rigid - stiff) <= 0.002,
        f"closed-loop stick fraction within 0.002 ({rigid:.3f} against {stiff:.3f} at "
        f"{top['rigid-top']['closed_loop_wob_N']:.0f} N)",
    )


def _period(top: dict) -> str:
    rows = _rigid_top(top)
    ratio = rows["rigid top (preset)"]["period_s"] / rows["stiff springs"]["period_s"]
    return _given(abs(ratio - 1) <= 0.005, "period within 0.5 %")


def _special_points(top: dict) -> str:
    rows = _rigid_top(top)
    rigid, stiff = rows["rigid top (preset)"]["special_points"], rows["stiff springs"]["special_points"]
    return f"F2 {rigid['F2']:.1f} against {stiff['F2']:.1f} N, H {rigid['H']:.1f} against {stiff['H']:.1f} N"


# --- rig_free_run_control.md ----------------------------------------------------------------------------


def _learn_time(bench: dict, env: str, config: str) -> tuple[str, str]:
    """A rig entry's one-seed ``learn()`` time and its target, from the training bench's report lines."""
    from agents.bench import training_report_lines

    (line,) = [x for x in training_report_lines(bench["training"]) if f"{env}: one seed of configs/{config}," in x]
    return re.search(r": (\d+ s) \(target (\d+ s)\)", line).groups()


def _residual_time(bench: dict) -> str:
    took, target = _learn_time(bench, "drill_env/DrillRigCalibrated-v0", "ppo_rig_residual.yml")
    return f"`bench --suite training` times a seed's `learn()` at {took} (target {target}, docs/benchmarks_training.md)"


def _plain_time(bench: dict) -> str:
    took, target = _learn_time(bench, "drill_env/DrillRigCalibrated-v0", "ppo_rig.yml")
    return f"`bench --suite training` times a seed's `learn()` at {took} (target {target}); the seeds trained"


def _lstm_untimed(bench: dict) -> str:
    timed = bench["training"]["rig_steps_per_s"]
    return _given(not any("ppo_lstm_rig" in k for k in timed), "the training bench does not time this entry")


def _four_rad(result: dict) -> str:
    (times,) = {round(_row(result, "window", m)["rop_proxy"]) for m in ("lqr-observer", "oracle")}
    return f"the first break-away then throws the bit to about {WORDS[times]} times the target (their ROP proxy)"


# --- the benchmark pages, layers.md and model.md --------------------------------------------------------


def _scipy(bench: dict) -> str:
    sim = bench["simulator"]
    return (
        f"({sim['scipy']['method']} at rtol {_sci(sim['scipy']['rtol'], 0)}) against our largest step with the "
        f"same accuracy ({sim['ours']['time_step_s']:g} s)"
    )


def _rk4_steps(bench: dict) -> str:
    sim = bench["simulator"]
    return f"At that step our run is {sim['t_end_s'] / sim['ours']['time_step_s']:.0f} RK4 steps"


def _published_wave(bench: dict) -> str:
    published = next(r for k, r in bench["wave"]["rows"].items() if k.startswith("published"))
    return f"figure ({published['ns_per_cell_update']:.0f} ns, inferred from its 200x on 334 cells at a 1.85 ms step)"


def _rigid_pays(top: dict) -> str:
    speedup = top["rigid-top"]["speedup"]
    return (
        f"run {speedup['simulate']:.1f}x faster; closed-loop runs, such as closed-loop validation, "
        f"{speedup['closed_loop']:.1f}x"
    )


def _fastest_split(bench: dict) -> str:
    training = bench["training"]
    split = training["fastest_split"]
    rates = training["shipped_config_steps_per_s"]
    fastest = max(rates, key=rates.get)
    assert fastest == f"torch{split['torch_threads']}_numba{split['numba_threads']}"
    assert split["torch_threads"] > 1  # "Threads pay only on idle cores: in this run ..."
    return f"{WORDS[split['torch_threads']]} torch threads were the fastest split"


def _first_calls(bench: dict) -> str:
    first = bench["simulator"]["first_call_s"]
    return (
        f"the first `simulate` took {first['cold_cache']:.1f} s and the first env step {first['env_cold_cache']:.1f} s "
        f"in the simulator bench's run, and with the cache {first['warm_cache']:.1f} s and "
        f"{first['env_warm_cache']:.1f} s"
    )


def _dc_window(result: dict) -> str:
    w = result["multistable_window"]
    return f"confirms the three-attractor window survives that drive ({w['min'] / 1000:.2f}–{w['max'] / 1000:.2f} kN)"


ROWS: list[tuple[str, str, tuple[str, ...], Callable[..., str]]] = [
    ("z-torque", "docs/agents_benchmark.md", ("field-ppo", "field-lstm-surface"), _z_torque),
    ("sbx-plain-init", "docs/agents_benchmark.md", ("field-ppo-sbx-plain-init",), _plain_init),
    ("integrals", "docs/agents_benchmark.md", ("field-ppo-integral", "field-ppo-integral-sbx"), _both_libraries),
    ("ppo-window-seeds", "docs/agents_surface.md", ("field-ppo",), _ppo_window_seeds),
    ("ppo-window-stick", "docs/agents_surface.md", ("field-ppo",), _ppo_window_stick),
    ("steer-window", "docs/agents_surface.md", ("field-ppo",), _steer_window),
    ("rop", "docs/agents_surface.md", ("field-ppo",), _rop),
    ("steer-changed", "docs/agents_surface.md", ("field-ppo",), _steer_changed),
    ("soft-changed", "docs/agents_surface.md", ("field-ppo",), _soft_changed),
    ("ppo-changed", "docs/agents_surface.md", ("field-ppo",), _ppo_changed),
    ("crossq", "docs/agents_surface.md", ("field-offpolicy",), _crossq),
    ("tqc", "docs/agents_surface.md", ("field-offpolicy",), _tqc),
    ("tqc-collapse", "docs/agents_surface.md", ("field-offpolicy",), _tqc_collapse),
    ("tqc-partial", "docs/agents_surface.md", ("field-offpolicy",), _tqc_partial),
    ("offpolicy-changed", "docs/agents_surface.md", ("field-offpolicy",), _offpolicy_changed),
    ("coexistence", "docs/rig.md", ("bench-rigid-top", "bench-continuation"), _coexistence_band),
    (
        "map-time",
        "docs/rig.md",
        ("bench-continuation",),
        lambda c: f"The map of the nominal model took {_map_row(c)['map_s']:.1f} s in the continuation bench's run",
    ),
    ("stick-fraction", "docs/rig.md", ("bench-rigid-top",), _stick_fraction),
    ("period", "docs/rig.md", ("bench-rigid-top",), _period),
    ("special-points", "docs/rig.md", ("bench-rigid-top",), _special_points),
    (
        "top-speed",
        "docs/rig_free_run_control.md",
        ("validate-free-held",),
        lambda v: f"(its mean top speed, {v['whole_record']['measured']['top_speed_mean']:.1f} rad/s at 6 V)",
    ),
    (
        "residual-lqr",
        "docs/rig_free_run_control.md",
        ("rig-free-residual",),
        lambda r: f"the LQR's own ({_row(r, 'window', 'lqr-observer')['stick_time_fraction']:.4f}, the first",
    ),
    ("residual-time", "docs/rig_free_run_control.md", ("bench-training",), _residual_time),
    ("plain-time", "docs/rig_free_run_control.md", ("bench-training",), _plain_time),
    ("lstm-untimed", "docs/rig_free_run_control.md", ("bench-training",), _lstm_untimed),
    ("four-rad", "docs/rig_free_run_control.md", ("rig-free-baselines-4rad",), _four_rad),
    ("scipy-match", "docs/benchmarks.md", ("bench-simulator",), _scipy),
    ("rk4-steps", "docs/benchmarks.md", ("bench-simulator",), _rk4_steps),
    ("published-wave", "docs/benchmarks_tiers.md", ("bench-wave",), _published_wave),
    ("rigid-pays", "docs/benchmarks_tiers.md", ("bench-rigid-top",), _rigid_pays),
    ("fastest-split", "docs/benchmarks_training.md", ("bench-training",), _fastest_split),
    ("first-calls", "docs/layers.md", ("bench-simulator",), _first_calls),
    ("dc-window", "docs/model.md", ("continuation-field-dc",), _dc_window),
]


@pytest.mark.parametrize(("page", "files", "text"), [r[1:] for r in ROWS], ids=[r[0] for r in ROWS])
def test_the_guides_figures_are_their_result_files(page, files, text):
    """Each row's sentence, its figures formatted from the committed result files, is in its page."""
    quoted = text(*(_load(name) for name in files))
    assert quoted in _flat(page), f"{page} no longer says: {quoted}"


def test_the_rig_maps_quoted_lines_are_the_bench_files():
    """rig.md's ``stability-map`` lines: the nominal map's curves and regions of results/bench-continuation.json.

    The bench runs the same map (:data:`drill_env.continuation.bench.RIG_MAP_BOX`, the nominal preset); the
    lines are formatted by ``stability-map``'s own report (:func:`map_lines`), every line of the block among them.
    """
    from drill_env.continuation.bench import RIG_MAP_BOX
    from drill_env.continuation.stability_map import REGION_NAMES, map_lines

    bench = _load("bench-continuation")["rig_map"]
    row = bench["rows"]["stall rule (default)"]
    assert [bench["wob_range_N"], bench["voltage_range_V"]] == [list(r) for r in RIG_MAP_BOX]
    doc = {
        "x": {"name": "wob"},
        "y": {"name": "voltage"},
        "curves": [{"label": k, "n_points": n, "stop_reasons": row["stops"][k]} for k, n in row["curves"].items()],
        "special_points": [],
        "regions": [{"attractors": k, "area_fraction": a, "name": REGION_NAMES[k]} for k, a in row["regions"].items()],
        "line_check": [],
        "grid_check": None,
        "probability": None,
        "warnings": [],
        "timings_s": {"total": row["map_s"]},
    }
    lines = {x for x in map_lines(doc) if not x.startswith("map computed in")}  # the bench's time is not the command's
    page = (ROOT / "docs" / "rig.md").read_text()
    command = page.index("python -m drill_env stability-map --preset rig-calibrated")
    after = page.index("\n```\n", command) + len("\n```\n")  # past the command's own block
    block = re.search(r"^```\n(.*?)^```$", page[after:], re.M | re.S).group(1).splitlines()
    assert len(block) == len(row["curves"]) + len(row["regions"]) + 1  # the header, every curve and region
    missing = [line for line in block if line not in lines]
    assert not missing, "quoted lines the bench file does not give:\n" + "\n".join(missing)


def test_rig_mds_calibrated_bit_is_the_shipped_presets():
    """rig.md quotes the shipped rig-calibrated preset's bit inertia and stiffness: model fields, from its file."""
    import yaml

    preset = yaml.safe_load((ROOT / "drill_env" / "data" / "rig-calibrated.yaml").read_text())
    quoted = (
        f"the shipped `rig-calibrated` preset's bit, {_sci(preset['J_b'], 1)} kg m² behind {preset['k_b']:.2f} "
        "N m/rad in `drill_env/data/rig-calibrated.yaml`, has its mode near "
        f"{math.sqrt(preset['k_b'] / preset['J_b']) / (2 * math.pi):.0f} Hz"
    )
    assert quoted in _flat("docs/rig.md")
