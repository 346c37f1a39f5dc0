"""Issue 37, second pass: the figures and findings the first pass left without a test, on the calibration,
free-run, wave, rig, benchmark and tutorial pages.

One row a figure, or one clause's figures from the same files: the page, the result files
(``results/NAME.json``, passed to the row's function in that order), a function of those files that gives
the values, and the text the page holds with them filled in. A word that stands for a reading of a file
("most", "longer", "smaller", "every", "third") is chosen from the file's values too, so a changed file, or
a page reworded away from its file, fails the row. The text is looked for with its line breaks and runs of
spaces as one space, as tests/test_docs_results.py does.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable

import pytest
import yaml

from tests.docs_trace import ROOT
from tests.docs_trace import check as _check
from tests.docs_trace import docs_page as _flat
from tests.docs_trace import load_result as _load
from tests.docs_trace import sci as _sci
from tests.docs_trace import window_label as _label

NUMBERS = ["no", "one", "two", "three", "four", "five", "six", "seven", "eight", "nine", "ten"]
ORDINALS = ["zeroth", "first", "second", "third", "fourth", "fifth", "sixth", "seventh", "eighth", "ninth"]


def _rig_levels() -> tuple[float, ...]:
    """The paper rig's friction levels (N): its evaluation episodes start at them in turn (agents.rollout)."""
    config = yaml.safe_load((ROOT / "drill_env" / "envs" / "configs" / "drill_rig.yaml").read_text())
    return tuple(float(w) for w in config["wob_levels"])


def _policies(result: dict) -> list[dict]:
    """A compare file's trained runs (one row a seed)."""
    return [r for r in result["rows"] if r["run"] is not None]


def _seed(row: dict) -> int:
    return int(re.search(r"seed (\d+)", row["method"])[1])


# --- calibration.md, calibration_memory.md, calibration_results.md -------------------------------------------


def _smaller_jb(memory: dict, plain: dict) -> tuple:
    jb = (r["posterior"]["parameters"]["J_b"]["median"] for r in (memory, plain))
    return ("smaller" if next(jb) < next(jb) else "larger",)


def _posterior_share(memory: dict) -> tuple:
    t = memory["timings_s"]
    return ("most" if t["posterior_s"] > t["total_s"] / 2 else "part",)


def _default_laws_take(memory: dict, plain: dict) -> tuple:
    _check("--laws" not in memory["provenance"]["command"], "the default laws")
    _check("--laws" in plain["provenance"]["command"], "the memoryless laws")
    return ("longer" if memory["timings_s"]["total_s"] > plain["timings_s"]["total_s"] else "less time",)


# --- free_run.md -----------------------------------------------------------------------------------------------


def _stall_window(v: dict) -> tuple:
    """The window that holds the record's one stall (the rig's: no other window stalls)."""
    ((start, _),) = v["whole_record"]["stalls"]["measured"]
    (w,) = [w for w in v["windows"] if w["t0"] <= start < w["t1"]]
    return (_label(w),)


# --- free_run_results.md --------------------------------------------------------------------------------------


def _held_misses(cv: dict, held: dict) -> tuple:
    """The held ``drive+bit``'s held-out misses: how many a fold, and which; the last one the rig's shortest period."""
    folds = cv["structures"]["drive+bit"]["folds"]
    per_fold = {sum(not w["ok"] for w in fold["windows"]) for fold in folds}
    (n,) = per_fold
    misses = [_label(w) for fold in folds for w in fold["windows"] if not w["ok"]]
    shortest = min(held["windows"], key=lambda w: w["measured"]["period_s"])
    _check(_label(shortest) == misses[-1], (shortest, misses))  # "the rig's shortest period"
    return NUMBERS[n], NUMBERS[len(set(misses))], *misses


def _ageing_carries(cv: dict) -> tuple:
    """The preset's (the held whole-record fit's) saturating memory against its fresh contact's break-away."""
    values = cv["structures"]["drive+bit"]["in_sample"]["values"]
    return ("most" if values["contact_ageing"] > values["mu_sb"] else "less",)


# --- wave.md --------------------------------------------------------------------------------------------------


def _grid(a: dict, c: dict) -> tuple:
    _check(a["well"] == "well-a" and c["well"] == "well-c", (a["well"], c["well"]))
    return a["cells"], 1000 * a["time_step"], c["cells"], 1000 * c["time_step"]


# --- rig.md ---------------------------------------------------------------------------------------------------


def _sixteen_s_bit(cont: dict) -> tuple:
    _check("--preset rig-calibrated-16s " in cont["provenance"]["command"], cont["provenance"])
    m = cont["model"]
    return _sci(m["J_b"], 1), m["k_b"], math.sqrt(m["k_b"] / m["J_b"]) / (2 * math.pi)


def _failed_episodes(surface: dict) -> tuple:
    levels = _rig_levels()
    failed = [(_seed(r), i) for r in _policies(surface) for i, ok in enumerate(r["per_episode_success"]) if not ok]
    (at,) = {levels[i % len(levels)] for _, i in failed}
    _check(at == max(levels), at)  # "the highest friction level"
    (a, i), (b, j) = failed
    return NUMBERS[len(failed)], at, a, ORDINALS[i + 1], b, ORDINALS[j + 1]


def _every_level(ppo: dict) -> tuple:
    held = all(all(r["per_episode_success"]) for r in _policies(ppo))
    return "Every" if held else "Not every", NUMBERS[len(_rig_levels())]


def _no_three(bench: dict) -> tuple:
    regions = bench["rig_map"]["rows"]["stall rule (default)"]["regions"]
    three = [k for k in regions if {"S1", "S2", "S3"} <= set(k.split("+"))]
    return ("No region" if not three else "A region",)


# --- rig_free_run_control.md ----------------------------------------------------------------------------------


def _times_the_lqr(ppo: dict) -> tuple:
    (lqr,) = [r["stick_time_fraction"] for r in ppo["rows"] if r["method"] == "lqr-observer"]
    ratios = [r["stick_time_fraction"] / lqr for r in _policies(ppo)]
    return min(ratios), max(ratios)


# --- benchmarks_tiers.md --------------------------------------------------------------------------------------


def _rotates_at(cont: dict) -> tuple:
    """The preset's own WOB (the record's median), where the continuation says the model rotates."""
    wob = cont["model"]["wob"]
    _check(any(f"the model rotates at wob = {wob:.6g}" in w for w in cont["warnings"]), cont["warnings"])
    return (wob,)


# --- tutorials/first_env.md -----------------------------------------------------------------------------------


def _best_on_mismatch(field: dict) -> tuple:
    baselines = [r for r in field["rows"] if r["run"] is None and r["tier"] == "mismatch"]
    best = max(r["success_rate"] for r in baselines)
    (name,) = [r["method"] for r in baselines if r["success_rate"] == best]
    return (name,)


# --- benchmarks.md: the simulator and envs runs ---------------------------------------------------------------


def _scipy_within(bench: dict) -> tuple:
    """Both runs the speed-up compares hold the settled period within the bench's 1e-4 of the reference."""
    sim = bench["simulator"]
    _check(max(sim["scipy"]["period_rel_error"], sim["ours"]["period_rel_error"]) <= 1e-4, sim)
    return (_sci(sim["reference"]["rtol"], 0),)


def _kernel_in_env_step(bench: dict) -> tuple:
    """The bare kernel's time for one control step (µs), and the single env's step against it."""
    envs = bench["envs"]
    bare, single = envs["bare_kernel_steps_per_s"], envs["single_env_steps_per_s"]
    return 1e6 / bare, bare / single


def _api_step(bench: dict) -> tuple:
    """A control step's RK4 steps, the Gymnasium step against the bare kernel; the vector env's rate above it."""
    envs = bench["envs"]
    single = envs["single_env_steps_per_s"]
    vector = [v["native_env_steps_per_s"] for v in envs["vector"].values()]
    _check(min(vector) > single, (vector, single))  # "the native vector env amortises it"
    _check(math.isclose(envs["substeps"] * envs["time_step_s"], envs["control_period_s"]), envs)
    return envs["substeps"], envs["bare_kernel_steps_per_s"] / single


def _busy_machine(bench: dict) -> tuple:
    envs = bench["envs"]
    return (envs["throughput_256"] / envs["loaded_256"],)


# --- benchmarks_tiers.md: the rigid-top and map runs ---------------------------------------------------------


def _rigid_cost_a_step(bench: dict) -> tuple:
    """The 200 s simulation's wall time a step, rigid top against stiff springs; their bodies and steps."""
    top = bench["rigid-top"]
    rigid, stiff = top["rows"]["rigid top (preset)"], top["rows"]["stiff springs"]
    t = top["closed_loop_simulated_s"]  # the table's "simulate 200 s", the same on both chains
    a, b = (r["simulate_s"] / (t / r["time_step_s"]) for r in (rigid, stiff))
    return (
        "more" if a > b else "less",
        NUMBERS[rigid["bodies"]],
        NUMBERS[stiff["bodies"]],
        NUMBERS[round(rigid["time_step_s"] / stiff["time_step_s"])],
    )


def _closed_loop_gains(bench: dict) -> tuple:
    speedup = bench["rigid-top"]["speedup"]
    return "less" if speedup["closed_loop"] < speedup["simulate"] else "more", speedup["env_steps"]


def _continuation_faster(bench: dict) -> tuple:
    top = bench["rigid-top"]
    slowest = max(r["continuation_s"] for r in top["rows"].values())
    return top["speedup"]["continuation"], "inside" if slowest <= 20.0 else "not both inside"


def _grid_cheap(bench: dict) -> tuple:
    """The field map's brute-force grid against the map, and its cell (WOB by torque)."""
    m = bench["continuation"]["stability_map"]
    (x0, x1), (y0, y1), n = m["x_range"], m["y_range"], m["grid_n"]
    return "cheap" if m["grid_s"] < m["map_s"] else "dear", (x1 - x0) / n, (y1 - y0) / n


Row = tuple[str, tuple[str, ...], Callable[..., tuple], str]

ROWS: dict[str, Row] = {
    "calibration-memory-smaller-jb": (
        "calibration.md",
        ("calibrate-rig-calibrated-memory", "calibrate-rig-calibrated"),
        _smaller_jb,
        "The law with memory's walkers reach a {} `J_b` than the memoryless law's",
    ),
    "memory-posterior-takes-most": (
        "calibration_memory.md",
        ("calibrate-rig-calibrated-memory",),
        _posterior_share,
        "**Time.** The posterior takes {} of the calibration (the run's `timings_s`)",
    ),
    "results-default-laws-longer": (
        "calibration_results.md",
        ("calibrate-rig-calibrated-memory", "calibrate-rig-calibrated"),
        _default_laws_take,
        "With the default laws, which add the law with memory, the same record takes {} (next section).",
    ),
    "free-stall-window": (
        "free_run.md",
        ("validate-free-held",),
        _stall_window,
        "so a stall in {} and none elsewhere can only come from the WOB as the record has it",
    ),
    "free-results-held-misses": (
        "free_run_results.md",
        ("free-run-saturating-held", "validate-free-held"),
        _held_misses,
        "Every fold of the held `drive+bit` misses {} window of its block, the same {} in all: {} (the rig's bit "
        "barely counts as sticking there, a knife edge for any model), {} (the stall) and {} (the rig's shortest "
        "period,",
    ),
    "free-results-ageing-carries": (
        "free_run_results.md",
        ("free-run-saturating-held",),
        _ageing_carries,
        "and carries {} of the break-away torque:",
    ),
    "wave-grid": (
        "wave.md",
        ("wave-sim-well-a-60-stiff", "wave-sim-well-c-40-stiff"),
        _grid,
        "| grid (10 m cells) | {} cells, {:.2f} ms step | {} cells, {:.2f} ms step |",
    ),
    "rig-16s-bit": (
        "rig.md",
        ("continuation-rig-calibrated-16s",),
        _sixteen_s_bit,
        "bit ({} kg m²) sits behind a soft shaft ({:.2f} N m/rad): a torsional mode near {:.0f} Hz (the 16 s fit's "
        "preset values",
    ),
    "rig-no-three-attractors": (
        "rig.md",
        ("bench-continuation",),
        _no_three,
        "{} of the nominal map holds all three attractors.",
    ),
    "rig-every-level": (
        "rig.md",
        ("rig-ppo",),
        _every_level,
        "{} seed holds all {} friction levels.",
    ),
    "rig-failed-episodes": (
        "rig.md",
        ("rig-ppo-surface",),
        _failed_episodes,
        "**The {} failed episodes** are at {} N, the highest friction level: seed {}'s {} and seed {}'s {} "
        "(`agents.evaluate --surface-only --json`",
    ),
    "free-control-times-the-lqr": (
        "rig_free_run_control.md",
        ("rig-free-ppo",),
        _times_the_lqr,
        "every seed sticks {:.0f}–{:.0f} times as long as the LQR",
    ),
    "tiers-closed-loop-wob": (
        "benchmarks_tiers.md",
        ("continuation-rig-calibrated",),
        _rotates_at,
        "at its own WOB, the record's median ({:.0f} N), the drive rotates,",
    ),
    "tiers-map-rotates-at": (
        "benchmarks_tiers.md",
        ("continuation-rig-calibrated",),
        _rotates_at,
        "(the model rotates at its own {:.0f} N).",
    ),
    "first-env-best-on-mismatch": (
        "tutorials/first_env.md",
        ("field-ppo",),
        _best_on_mismatch,
        "(here the {} PI, the best classical controller on the mismatch tier)",
    ),
    "bench-scipy-within": (
        "benchmarks.md",
        ("bench-simulator",),
        _scipy_within,
        "the loosest `solve_ivp` tolerance whose settled period is within 1e-4 of the {} reference",
    ),
    "bench-kernel-in-env-step": (
        "benchmarks.md",
        ("bench-envs",),
        _kernel_in_env_step,
        "a single env's step is {:.1f} microseconds of kernel inside a Python step that costs {:.1f} times as "
        "much (the environments table's first rows)",
    ),
    "bench-api-step": (
        "benchmarks.md",
        ("bench-envs",),
        _api_step,
        "A control step is only {} RK4 steps, so a step through the Gymnasium API (wrappers, the info dict) takes "
        "{:.1f} times the kernel's time (the first row); the native vector env amortises it.",
    ),
    "bench-busy-machine": (
        "benchmarks.md",
        ("bench-envs",),
        _busy_machine,
        "The table's last row measures the 256-env env with it, beside one busy loop per core: {:.1f}x slower "
        "than idle (target 3x).",
    ),
    "tiers-rigid-cost-a-step": (
        "benchmarks_tiers.md",
        ("bench-rigid-top",),
        _rigid_cost_a_step,
        "The general chain's kernel costs {} a step on {} bodies than the unrolled {}-disk kernel, but the step "
        "is {} times longer.",
    ),
    "tiers-closed-loop-gains": (
        "benchmarks_tiers.md",
        ("bench-rigid-top",),
        _closed_loop_gains,
        "A closed-loop run samples every 1 ms and gains {} than a long simulation. An env step, which adds "
        "Gymnasium's and the env's own Python, gains {:.1f}x.",
    ),
    "tiers-continuation-faster": (
        "benchmarks_tiers.md",
        ("bench-rigid-top",),
        _continuation_faster,
        "**The continuation** runs {:.1f}x faster on the rigid top. Its Hopf test no longer takes the point where "
        "a complex pair turns into two real eigenvalues for a second Hopf point, and so no longer searches for "
        "that point's cycle (no committed run times it before that change). Both chains are {} the 20 s target.",
    ),
    "tiers-grid-cheap": (
        "benchmarks_tiers.md",
        ("bench-continuation",),
        _grid_cheap,
        "The grid is {} at this size because it runs on the batched compiled kernel. Its resolution is one cell "
        "({:.0f} N x {:.0f} N m)",
    ),
}


@pytest.mark.parametrize(("page", "files", "values", "template"), ROWS.values(), ids=ROWS.keys())
def test_the_page_quotes_what_its_result_files_give(page, files, values, template):
    """The row's text, with the values (and the words) its result files give, is on its page."""
    text = " ".join(template.format(*values(*(_load(name) for name in files))).split())
    assert text in _flat(page), f"{page} should say: {text}"


def test_every_row_reads_committed_result_files_on_this_passes_pages():
    """Each row's files are in results/, and each page is one this pass checked."""
    pages = {
        "calibration.md",
        "calibration_memory.md",
        "calibration_results.md",
        "free_run.md",
        "free_run_results.md",
        "wave.md",
        "rig.md",
        "rig_free_run_control.md",
        "benchmarks.md",
        "benchmarks_tiers.md",
        "tutorials/first_env.md",
    }
    for page, files, _, _ in ROWS.values():
        assert page in pages and (ROOT / "docs" / page).is_file(), page
        assert files and all((ROOT / "results" / f"{name}.json").is_file() for name in files), files
