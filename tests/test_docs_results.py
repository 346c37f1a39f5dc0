"""The docs' results tables are the committed result files' (results/): a table typed by hand would drift."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _cells(row: str) -> str:
    """A markdown row without its first cell (the method's label, which a page may shorten)."""
    return "|" + row.split("|", 2)[2]


WAVE_RESULTS = sorted((ROOT / "results").glob("wave-compare*.json"))


@pytest.mark.parametrize("path", WAVE_RESULTS, ids=[p.stem for p in WAVE_RESULTS])
def test_the_wave_tiers_tables_are_the_compare_runs(path):
    """wave_control.md's summary and per-seed tables, and Well A's row in results.md, from the results files."""
    from agents.compare import summary_table

    result = json.loads(path.read_text())
    assert result["episodes"] == 20 and result["tiers"] == ["window", "mismatch", "drift"]
    assert result["command"].startswith("python -m agents.compare") and result["version"]
    wave, results = ((ROOT / "docs" / name).read_text() for name in ("wave_control.md", "results.md"))
    for row in summary_table(result["summary"]).splitlines()[2:]:
        assert _cells(row) in wave, row
    ppo = [s for s in result["summary"] if s["seeds"] == 5]
    assert len(ppo) == 3  # one PPO variant, on each tier
    by_tier = {s["tier"]: s for s in ppo}
    for seed in range(5):
        cells = " | ".join(
            f"{by_tier[t]['per_seed_success'][seed]:.0%} ({by_tier[t]['per_seed_stick'][seed]:.4f})"
            for t in result["tiers"]
        )
        assert f"| {seed} | {cells} |" in wave, seed
    quoted = " | ".join(
        f"{s['success_iqm']:.0%} [{s['success_ci'][0]:.0%}, {s['success_ci'][1]:.0%}] ({s['stick_iqm']:.4f})"
        for s in (by_tier[t] for t in result["tiers"])
    )
    if path.stem == "wave-compare":  # Well A's, which results.md quotes
        assert quoted in results


RIG_RESULTS = [ROOT / "results" / f"rig-free-{name}.json" for name in ("residual", "ppo", "lstm")]


def _pct(x: float) -> str:
    return f"{100 * x:.0f} %"


@pytest.mark.parametrize("path", RIG_RESULTS, ids=[p.stem for p in RIG_RESULTS])
def test_the_free_running_rigs_tables_are_the_compare_runs(path):
    """rig_free_run_control.md: every seed's row, the best classical row and the quoted IQM, from the results files."""
    import re

    from agents.compare import table

    result = json.loads(path.read_text())
    assert result["command"].startswith("python -m agents.compare") and result["version"]
    assert result["episodes"] == 9 and result["tiers"] == ["window"]
    page = (ROOT / "docs" / "rig_free_run_control.md").read_text()
    flat = re.sub(r"\s+", " ", page)
    rows = [r for r in result["rows"] if r["tier"] == "window"]
    shown = [r for r in rows if r["run"] is not None or r["method"] == "lqr-observer"]
    assert len(shown) == 6  # five seeds and the LQR
    for row in table(shown).splitlines()[2:]:
        assert _cells(row) in page, row
    (policy,) = [s for s in result["summary"] if s["seeds"] == 5]
    lo, hi = policy["success_ci"]
    assert f"**{_pct(policy['success_iqm'])} [{_pct(lo)}, {_pct(hi)}]**" in flat
    lo, hi = policy["stick_ci"]
    assert f"**{policy['stick_iqm']:.4f} [{lo:.4f}, {hi:.4f}]**" in flat


def test_the_readmes_results_paragraph_quotes_the_results_files():
    """The README's figures for the free-running rig and the wave tier are the committed results'."""
    import re

    readme = re.sub(r"\s+", " ", (ROOT / "README.md").read_text())
    residual = json.loads((ROOT / "results" / "rig-free-residual.json").read_text())
    (policy,) = [s for s in residual["summary"] if s["seeds"] == 5]
    assert residual["episodes"] == 9 and policy["per_seed_success"] == [1.0] * 5
    assert "succeeds in all 9 held-out episodes on each of 5 seeds" in readme
    wave = json.loads((ROOT / "results" / "wave-compare.json").read_text())
    window = {s["variant"]: s for s in wave["summary"] if s["tier"] == "window"}
    ppo = next(s for s in window.values() if s["seeds"] == 5)
    ztorque = next(s for v, s in window.items() if v.startswith("z-torque"))
    assert f"(IQM {_pct(ppo['success_iqm'])} against {_pct(ztorque['success_iqm'])} from stick–slip starts)" in readme


ROBUSTNESS_RIGS = ("rig-calibrated-memory", "rig-calibrated", "rig-calibrated-16s")


def _robustness_row(label: str, policies: dict, lstm: dict) -> str:
    """The robustness table's row from the compare files, up to its last (free-text) cell."""

    def five(result: dict, residual: bool) -> dict:
        (s,) = [s for s in result["summary"] if s["seeds"] == 5 and ("residual" in s["variant"]) == residual]
        return s

    def iqm(s: dict) -> str:
        return f"{s['success_iqm']:.0%} [{s['success_ci'][0]:.0%}, {s['success_ci'][1]:.0%}]"

    def baseline(name: str) -> str:
        r = next(r for r in policies["rows"] if r["method"] == name)  # a baseline's row is the same in every file
        return f"{r['success_rate']:.0%}, {r['stick_time_fraction']:.4f}"

    res, ppo, rec = five(policies, True), five(policies, False), five(lstm, False)
    stick = f"{res['stick_iqm']:.4f} [{res['stick_ci'][0]:.4f}, {res['stick_ci'][1]:.4f}]"
    return (
        f"| {label} | {iqm(res)} | {stick} | {iqm(ppo)}, {ppo['stick_iqm']:.4f} | {iqm(rec)}, {rec['stick_iqm']:.4f} "
        f"| {baseline('lqr-observer')} | {baseline('oracle')} |"
    )


def test_the_robustness_table_is_the_compare_runs():
    """rig_free_run_control.md: the same policies on every calibrated rig, and the per-seed figures it quotes."""
    import re

    page = (ROOT / "docs" / "rig_free_run_control.md").read_text()
    flat = re.sub(r"\s+", " ", page)
    load = lambda name: json.loads((ROOT / "results" / f"{name}.json").read_text())  # noqa: E731
    residual, plain = load("rig-free-residual"), load("rig-free-ppo")
    both = {**residual, "rows": residual["rows"] + plain["rows"], "summary": residual["summary"] + plain["summary"]}
    assert _robustness_row("`rig-calibrated-free` (trained on)", both, load("rig-free-lstm")) in page
    quoted = []
    for m in ROBUSTNESS_RIGS:
        policies, lstm = load(f"rig-free-on-{m}"), load(f"rig-free-lstm-on-{m}")
        assert f"--env-kwargs model:{m} posterior:{m}" in policies["command"]
        assert _robustness_row(f"`{m}`", policies, lstm) in page, m
        (ppo,) = [s for s in policies["summary"] if s["seeds"] == 5 and "residual" not in s["variant"]]
        quoted.append(" / ".join(f"{x * 100:.0f}" for x in ppo["per_seed_success"]) + " %")
    assert (
        f"per seed {quoted[0]} on the memory fit, {quoted[1]} on `rig-calibrated` and {quoted[2]} on the 16 s fit"
        in flat
    )


# validate's report lines a page quotes, by how they begin (its window table is quoted in part, so left out)
REPORT_PREFIXES = (
    "sticks of 0.5 s",
    "stalls of 0.5 s",
    "stall margin",
    "closed loop (",
    "break-away,",
    "  long stick",
    "    it began",
    "the record's drive line",
    "  its stall torque per window",
    "  stall ",
)
WHOLE_TABLES = {"calibration_results.md"}
"""Pages whose closed-loop validate reports (a block that opens with the window table's header) are quoted
whole: every line of such a block is checked, and no other block of the page."""
VALIDATE_QUOTES = {
    "calibration_results.md": ["validate-rig-calibrated-closed-loop"],
    "free_run.md": ["validate-rig-calibrated-closed-loop"],
    "free_run_results.md": [
        "validate-free-held",
        "validate-free-measured",
        "validate-free-delayed-held",
        "validate-free-delayed-measured",
    ],
    "free_run_stall.md": [
        "validate-free-limit-held",
        "validate-free-limit-measured",
        "validate-free-delayed-fitted-measured-measured",
        "validate-free-delayed-fitted-measured-held",
        "validate-free-delayed-fitted-measured-limit",
        "validate-free-delayed-limit-measured",
    ],
}


@pytest.mark.parametrize("page", sorted(VALIDATE_QUOTES))
def test_quoted_validate_output_is_the_results_files(page):
    """Every report line the page quotes in a code block is a line of a committed validate report's text."""
    from drill_env.calibration.validation_report import validation_lines

    lines: set[str] = set()
    for name in VALIDATE_QUOTES[page]:
        report = json.loads((ROOT / "results" / f"{name}.json").read_text())
        assert report["provenance"]["command"].startswith("python -m drill_env validate")
        assert f"--json results/{name}.json" in report["provenance"]["command"]
        lines |= set(validation_lines(report))
    quoted, fence, block = [], None, []  # fence: the open block's language ("" for a plain one), None outside
    for line in (ROOT / "docs" / page).read_text().splitlines():
        if line.startswith("```"):
            fence, block = (line[3:].strip(), []) if fence is None else (None, [])
        elif fence == "":
            block.append(line)
            if page in WHOLE_TABLES:  # its closed-loop reports only, whole: the page quotes calibrate's too
                if block[0].startswith("window") and "closed-loop targets" in block[0]:
                    quoted.append(line)
            elif line.startswith(REPORT_PREFIXES):
                quoted.append(line)
    assert len(quoted) >= 4
    missing = [line for line in quoted if line not in lines]
    assert not missing, "quoted lines no committed report prints:\n" + "\n".join(missing)


def _origin(result: dict) -> dict:
    """The provenance of a result file: its ``provenance`` block, or (agents.compare's older form) its top level."""
    return result.get("provenance") or {k: result.get(k) for k in ("command", "version", "commit")}


ALL_RESULTS = sorted((ROOT / "results").glob("*.json"))


@pytest.mark.parametrize("path", ALL_RESULTS, ids=[p.stem for p in ALL_RESULTS])
def test_every_result_file_says_what_made_it_and_is_of_this_version(path):
    """A result file names its command and was made by this version; a commit it names is in the history, clean.

    A release that changes results bumps the version, so every file it leaves unregenerated fails here;
    ``python docs/results_age.py`` lists the commits that touched the measured code since each file's own.
    """
    import subprocess

    from drill_env.version import __version__

    origin = _origin(json.loads(path.read_text()))
    assert origin["command"] and origin["command"].startswith("python "), origin
    assert origin["version"] == __version__, f"{path.name}: made by {origin['version']}, the package is {__version__}"
    commit = origin.get("commit")
    if commit is None:
        return
    assert not commit.endswith("+changes"), f"{path.name}: made from sources with uncommitted changes ({commit})"
    shallow = subprocess.run(
        ["git", "-C", str(ROOT), "rev-parse", "--is-shallow-repository"], capture_output=True, text=True
    )
    if shallow.returncode != 0 or shallow.stdout.strip() != "false":
        return  # not a checkout, or one without the whole history: nothing to look the commit up in
    git = subprocess.run(["git", "-C", str(ROOT), "cat-file", "-e", f"{commit}^{{commit}}"], capture_output=True)
    assert git.returncode == 0, f"{path.name}: its commit {commit} is not in this history"


def test_the_field_strings_ppo_and_baseline_rows_are_the_compare_run():
    """agents_benchmark.md's plain-PPO and baseline rows (summary and every tier) and results.md's PPO row."""
    from agents.compare import summary_table, table

    result = json.loads((ROOT / "results" / "field-ppo.json").read_text())
    assert result["episodes"] == 20 and result["tiers"] == ["window", "mismatch", "drift"]
    page = (ROOT / "docs" / "agents_benchmark.md").read_text()
    full = page[: page.index("Surface only:")]
    for row in summary_table(result["summary"]).splitlines()[2:]:
        assert row in full, row
    for tier in result["tiers"]:
        section = page.split(f"### tier: {tier}")[1].split("###")[0]
        for row in table([r for r in result["rows"] if r["tier"] == tier]).splitlines()[2:]:
            assert row in section, (tier, row)
    by = {(s["tier"], s["variant"]): s for s in result["summary"]}
    ppo = next(v for (t, v), s in by.items() if s["seeds"] == 5)

    def iqm(tier: str) -> str:
        s = by[(tier, ppo)]
        return f"{s['success_iqm']:.0%} [{s['success_ci'][0]:.0%}, {s['success_ci'][1]:.0%}]"

    cells = " | ".join(iqm(t) for t in result["tiers"]) + f" | {by[('mismatch', ppo)]['stick_iqm']:.4f} |"
    assert f"| PPO (`ppo`) | {cells}" in (ROOT / "docs" / "results.md").read_text()


def test_the_off_policy_seed_rows_are_the_compare_run():
    """agents_surface.md's TQC and CrossQ table, every seed run, from results/field-offpolicy.json.

    The seed rows are a generated block of that file (docs/gen_tables.py's ``offpolicy-seeds``,
    checked against it by tests/test_docs_tables.py); results.md's summary rows are checked here.
    """
    result = json.loads((ROOT / "results" / "field-offpolicy.json").read_text())
    assert result["episodes"] == 20 and result["tiers"] == ["window", "mismatch", "drift"]
    page = (ROOT / "docs" / "agents_surface.md").read_text()
    assert "<!-- generated: offpolicy-seeds from results/field-offpolicy.json -->" in page
    by = {(s["tier"], s["variant"]): s for s in result["summary"]}
    crossq = next(v for (t, v), s in by.items() if v.startswith("CROSSQ"))

    def iqm(tier: str) -> str:
        s = by[(tier, crossq)]
        return f"{s['success_iqm']:.0%} [{s['success_ci'][0]:.0%}, {s['success_ci'][1]:.0%}]"

    cells = " | ".join(iqm(t) for t in result["tiers"]) + f" | {by[('mismatch', crossq)]['stick_iqm']:.4f} |"
    assert cells in (ROOT / "docs" / "results.md").read_text()
    tqc = next(v for (t, v), s in by.items() if v.startswith("TQC"))
    seeds = by[("window", tqc)]["seeds"]
    s = {t: by[(t, tqc)] for t in result["tiers"]}
    cells = " | ".join(
        f"{s[t]['success_iqm']:.0%} [{s[t]['success_ci'][0]:.0%}, {s[t]['success_ci'][1]:.0%}]" for t in result["tiers"]
    )
    row = f"| TQC on JAX (`tqc_sbx`, `--algo tqc --library sbx`; seeds 0–{seeds - 1}) | {cells} | "
    assert row + f"{s['mismatch']['stick_iqm']:.4f} |" in (ROOT / "docs" / "results.md").read_text()


def test_the_jax_ppo_tables_are_the_compare_runs():
    """agents_benchmark.md's PPO-on-JAX section: both initialisations' summaries and seeds, and SB3's quoted IQMs."""
    import re

    from agents.compare import summary_table

    page = (ROOT / "docs" / "agents_benchmark.md").read_text()
    section = page[page.index("## PPO on JAX") :]

    def iqm(result: dict, tier: str) -> str:
        s = next(s for s in result["summary"] if s["seeds"] == 5 and s["tier"] == tier)
        return f"{s['success_iqm']:.0%} [{s['success_ci'][0]:.0%}, {s['success_ci'][1]:.0%}]"

    quoted = []
    for name in ("field-ppo-sbx", "field-ppo-sbx-plain-init", "field-ppo"):
        result = json.loads((ROOT / "results" / f"{name}.json").read_text())
        assert result["episodes"] == 20 and result["tiers"] == ["window", "mismatch", "drift"]
        quoted.append(" / ".join(iqm(result, t) for t in result["tiers"]))
        if name == "field-ppo":
            continue
        assert all("(sbx)" in r["method"] for r in result["rows"] if r["run"] is not None)  # JAX runs, each
        row = summary_table([s for s in result["summary"] if s["seeds"] == 5]).splitlines()[2]
        assert _cells(row) in section, name
        by_run: dict[str, dict[str, dict]] = {}
        for r in result["rows"]:
            if r["run"] is not None:
                by_run.setdefault(r["method"], {})[r["tier"]] = r
        assert len(by_run) == 5
        for method, tiers in by_run.items():
            seed = re.search(r"seed (\d+)", method).group(1)
            cells = " | ".join(f"{tiers[t]['success_rate']:.0%}" for t in result["tiers"])
            assert f"| {seed} | {cells} | {tiers['window']['stick_time_fraction']:.4f} |" in section, (name, seed)
    flat = " ".join(section.split())
    assert f"{quoted[0]} on JAX, {quoted[2]} on SB3" in flat
    jax = json.loads((ROOT / "results" / "field-ppo-sbx.json").read_text())
    stick = next(s for s in jax["summary"] if s["seeds"] == 5 and s["tier"] == "mismatch")["stick_iqm"]
    row = "| PPO on JAX (`ppo_sbx`, `--library sbx`; [agents_benchmark.md](agents_benchmark.md)) | "
    assert row + " | ".join(quoted[0].split(" / ")) + f" | {stick:.4f} |" in (ROOT / "docs" / "results.md").read_text()
    # the speed, from the bench run's file
    bench = json.loads((ROOT / "results" / "bench-training.json").read_text())["training"]
    sb3, sbx = bench["shipped_config_steps_per_s"]["torch1_numba1"], bench["sbx_ppo_steps_per_s"]
    assert f"ran {sbx:,.0f} env-steps/s on sbx against {sb3:,.0f} on SB3" in flat
    assert f"{sbx / sb3:.2f} times, {1e6 / sbx:.0f} s against {1e6 / sb3:.0f} s for 1M steps" in flat


def test_the_jax_speed_up_quoted_is_the_bench_files():
    """agents.md and agents_surface.md quote SAC's gradient-step ratio (sbx / SB3) of results/bench-training.json."""
    sac = json.loads((ROOT / "results" / "bench-training.json").read_text())["training"]["sac_steps_per_s"]
    ratio = f"{sac['sbx']['gradient'] / sac['sb3']['gradient']:.2f}"
    for page in ("agents.md", "agents_surface.md"):
        flat = " ".join((ROOT / "docs" / page).read_text().split())
        assert f"ran {ratio} times as fast as" in flat or f"ran it {ratio} times as fast as" in flat, page


def _bench(suite: str) -> dict:
    """The figures of results/bench-SUITE.json (``bench --suite SUITE --json``)."""
    return json.loads((ROOT / "results" / f"bench-{suite}.json").read_text())


def _flat(page: str) -> str:
    return " ".join((ROOT / "docs" / page).read_text().split())


def test_benchmarks_md_quotes_its_result_files():
    """The sentences of benchmarks.md that quote the simulator, continuation and envs runs."""
    flat = _flat("benchmarks.md")
    sim = _bench("simulator")["simulator"]
    rate = sim["throughput_substeps_per_s"]
    one, lanes, floor = rate["1"], rate["1024"], sim["plain_rk4_substeps_per_s"]
    slip = sim["one_string_stick_slip"]
    ns = 1e9 / one
    quotes = [
        f"One string: {one / 1e6:.1f} M substeps/s in the run above (target 25 M).",
        f"runs {slip['ours'] / 1e6:.1f} M, where the friction law's",
        f"the lanes take 1024 strings at {lanes / 1e6:.1f} M substeps/s (target 60 M), "
        f"{lanes / sim['scalar_batch_1024_substeps_per_s']:.2f} times the scalar batch kernel",
        f"and {lanes / floor:.1f} times the floor's one string",
        f'"Ours at least 6x the floor on one string": {one / floor:.1f}x on the bench\'s string, '
        f"{slip['ours'] / slip['floor']:.1f}x in stick–slip",
        f"{1e9 / floor:.0f} ns a substep in the run above",
        f"Six times our floor would be {1e9 / floor / 6:.0f} ns",
        f"our {ns:.0f} ns a substep is {176 / ns:.1f}–{200 / ns:.1f} times faster",
        f"same accuracy (0.25 s): {sim['speedup_vs_scipy']:.0f}x in the run above (target 300x)",
        f"the first `simulate` took {sim['first_call_s']['cold_cache']:.1f} s and the first env step "
        f"{sim['first_call_s']['env_cold_cache']:.1f} s in the simulator run above",
    ]
    cont = _bench("continuation")["continuation"]
    brute = cont["brute_force"]
    quotes += [
        f"takes {cont['speedup']:.1f} times as long but places the window's upper end "
        f"{brute['window'][1] - cont['window'][1]:.0f} N too high",
    ]
    envs = _bench("envs")["envs"]
    quotes.append(
        f"The single env runs {envs['single_env_steps_per_s'] / envs['cartpole_steps_per_s']:.2f}x CartPole's"
    )
    missing = [q for q in quotes if q not in flat]
    assert not missing, missing
    assert brute["spacing_N"] == 10.0 and "A brute-force sweep at 10 N resolution" in flat


def test_benchmarks_tiers_md_quotes_its_result_files():
    """The sentences of benchmarks_tiers.md that quote the wave, rigid-top and map runs."""
    flat = _flat("benchmarks_tiers.md")
    rows = _bench("wave")["wave"]["rows"]
    single = rows["Well A, 10 m cells, stick-slip (one core)"]
    batch = next(r for k, r in rows.items() if " wells batched (" in k)
    published = next(r for k, r in rows.items() if k.startswith("published"))
    ratio = batch["real_time_factor"] / single["real_time_factor"]
    quotes = [
        f"runs {single['real_time_factor']:,.0f} times faster than real time: {single['cells']} cells, "
        f"{1 / single['time_step_s']:.0f} steps per simulated second, {single['ns_per_cell_update']:.1f} ns per "
        "cell update (target 1000x)",
        f"the solver is {published['ns_per_cell_update'] / single['ns_per_cell_update']:.1f} times cheaper",
        f"is not met**: {ratio:.1f}x here",
        f"makes {rows['DrillStringWave-v0']['steps_per_s']:,.0f} steps/s here (target 3,000)",
    ]
    assert ratio < 4.0
    top = _bench("rigid-top")["rigid-top"]["rows"]
    rigid, stiff = top["rigid top (preset)"], top["stiff springs"]
    assert max(rigid["continuation_s"], stiff["continuation_s"]) <= 20.0  # "Both chains are inside the 20 s target"
    points = [abs(rigid["special_points"][k] - stiff["special_points"][k]) for k in rigid["special_points"]]
    relative = max(d / stiff["special_points"][k] for d, k in zip(points, rigid["special_points"]))
    quotes.append(f"Special points within {max(points):.1f} N ({100 * relative:.1f} %), stick fraction within 0.002")
    assert abs(rigid["stick_fraction"] - stiff["stick_fraction"]) <= 0.002
    assert abs(rigid["period_s"] / stiff["period_s"] - 1) <= 0.005  # "period within 0.5 %"
    rig_map = _bench("continuation")["rig_map"]["rows"]["stall rule (default)"]
    quotes.append(f"The nominal model's map took {rig_map['map_s']:.1f} s in this run (target 30 s)")
    missing = [q for q in quotes if q not in flat]
    assert not missing, missing


def test_benchmarks_training_md_quotes_the_calibration_run():
    """The calibration section's sentences quote results/bench-calibration.json."""
    flat = _flat("benchmarks_training.md")
    cal = _bench("calibration")["calibration"]
    runs = {k: r["total_s"] for k, r in cal["runs"].items()}
    quotes = [
        f"With the preset's laws the 36 s record took {runs['preset']:.1f} s in this run (target 120 s); with the "
        f"default laws it took {runs['long']:.1f} s, and the 16 s record {runs['short']:.1f} s.",
        f"so its ratio ({24 * cal['replay_ms'] / cal['batch24_ms']:.1f}x here)",
        f"runs {cal['scipy_replay_ms'] / cal['replay_ms']:.0f}x faster in the kernel than in SciPy with events, and "
        f"the two agree to {cal['replay_max_bit_speed_gap_rad_s']:.3f} rad/s",
    ]
    missing = [q for q in quotes if q not in flat]
    assert not missing, missing
    assert min(runs["short"], runs["long"]) > runs["preset"]  # "The default laws take longer on both records"
