"""The docs' results tables are the committed result files' (results/): a table typed by hand would drift."""

from __future__ import annotations

import json
import re

import pytest

from tests.docs_trace import ROOT
from tests.docs_trace import load_result as _load
from tests.docs_trace import pct as _pct
from tests.docs_trace import root_page as _flat


def _cells(row: str) -> str:
    """A markdown row without its first cell (the method's label, which a page may shorten)."""
    return "|" + row.split("|", 2)[2]


WAVE_RESULTS = sorted((ROOT / "results").glob("wave-compare*.json"))


@pytest.mark.parametrize("path", WAVE_RESULTS, ids=[p.stem for p in WAVE_RESULTS])
def test_the_wave_tiers_tables_are_the_compare_runs(path):
    """wave_control.md's summary and per-seed tables, and the figures results.md quotes, from the results files.

    results.md's Well A table is a generated block of results/wave-compare.json (docs/gen_tables.py).
    """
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
    flat = " ".join(results.split())
    ztorque = {s["tier"]: s for s in result["summary"] if s["variant"] == "z-torque"}
    if path.stem == "wave-compare":  # Well A's worst seed, below Z-Torque on every tier
        worst = min(range(5), key=lambda i: by_tier["window"]["per_seed_success"][i])
        cells = " / ".join(f"{by_tier[t]['per_seed_success'][worst] * 100:.0f}" for t in result["tiers"])
        assert all(by_tier[t]["per_seed_success"][worst] < ztorque[t]["success_iqm"] for t in result["tiers"])
        assert f"The worst seed ({worst}) is below Z-Torque on every tier ({cells} %)" in flat
    else:  # Well C, where the same config does not beat Z-Torque
        ppo_c = " / ".join(f"{by_tier[t]['success_iqm'] * 100:.0f}" for t in result["tiers"])
        z_c = " / ".join(f"{ztorque[t]['success_iqm'] * 100:.0f}" for t in result["tiers"])
        assert f"({ppo_c} % against {z_c} %)" in flat


RIG_RESULTS = [
    *(("rig_free_run_control.md", ROOT / "results" / f"rig-free-{name}.json") for name in ("residual", "ppo", "lstm")),
    ("rig.md", ROOT / "results" / "rig-ppo.json"),
    ("rig.md", ROOT / "results" / "rig-ppo-surface.json"),
]


@pytest.mark.parametrize(("page", "path"), RIG_RESULTS, ids=[p.stem for _, p in RIG_RESULTS])
def test_the_rigs_policy_tables_are_the_compare_runs(page, path):
    """rig_free_run_control.md and rig.md: the IQMs they quote in bold, from the results files.

    The tables themselves are generated blocks of the same files (docs/gen_tables.py's ``compare-table*``).
    """

    result = json.loads(path.read_text())
    assert result["command"].startswith("python -m agents.compare") and result["version"]
    assert result["episodes"] == 9 and result["tiers"] == ["window"]
    page = (ROOT / "docs" / page).read_text()
    flat = re.sub(r"\s+", " ", page)
    assert "<!-- generated: compare-table" in page and f"from results/{path.name} -->" in page
    (policy,) = [s for s in result["summary"] if s["seeds"] == 5]
    lo, hi = policy["success_ci"]
    assert f"**{_pct(policy['success_iqm'])} [{_pct(lo)}, {_pct(hi)}]**" in flat
    lo, hi = policy["stick_ci"]
    assert f"**{policy['stick_iqm']:.4f} [{lo:.4f}, {hi:.4f}]**" in flat


def test_the_readmes_results_paragraph_quotes_the_results_files():
    """The README's figures for the free-running rig and the wave tier are the committed results'."""

    readme = re.sub(r"\s+", " ", (ROOT / "README.md").read_text())
    field = json.loads((ROOT / "results" / "field-ppo.json").read_text())
    (ppo,) = [s for s in field["summary"] if s["seeds"] == 5 and s["tier"] == "window"]
    assert f"PPO succeeds with an interquartile mean of {_pct(ppo['success_iqm'])} over 5 seeds" in readme
    robust = json.loads((ROOT / "results" / "field-robust.json").read_text())
    (lstm,) = [s for s in robust["summary"] if s["tier"] == "mismatch" and s["variant"].startswith("PPO_LSTM")]
    assert f"recurrent PPO trained on randomised strings {_pct(lstm['success_iqm'])} when the string differs" in readme
    lowest = 1.0
    for name in ("field-ppo-integral.json", "field-ppo-integral-sbx.json"):  # "on either library"
        integral = json.loads((ROOT / "results" / name).read_text())
        tiers = {s["tier"]: s for s in integral["summary"] if s["seeds"] == 5}
        assert len(tiers) == 3 and {s["success_iqm"] for s in tiers.values()} == {1.0}
        lowest = min(lowest, *(r["success_rate"] for r in integral["rows"] if r["run"] is not None))
    assert f"of 100 % on either library, every seed at {_pct(lowest)} or more" in readme
    from agents.zoo import BEST_CONFIGS

    # "what make train trains": the Makefile's default library, and each library's default entry
    assert "LIBRARY ?= sbx" in (ROOT / "Makefile").read_text()
    assert BEST_CONFIGS[("drill_env/DrillString-v0", "ppo", "sbx")] == "ppo_integral_sbx.yml"
    assert BEST_CONFIGS[("drill_env/DrillString-v0", "ppo", "sb3")] == "ppo_integral.yml"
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
    """The robustness table's row from the compare files, the best other classical controller last."""

    def five(result: dict, residual: bool) -> dict:
        (s,) = [s for s in result["summary"] if s["seeds"] == 5 and ("residual" in s["variant"]) == residual]
        return s

    def iqm(s: dict) -> str:
        return f"{s['success_iqm']:.0%} [{s['success_ci'][0]:.0%}, {s['success_ci'][1]:.0%}]"

    def baseline(name: str) -> str:
        r = next(r for r in policies["rows"] if r["method"] == name)  # a baseline's row is the same in every file
        return f"{r['success_rate']:.0%}, {r['stick_time_fraction']:.4f}"

    # the best of the other classical controllers: every one with the top success, and their stick times
    others = {  # by name: ``policies`` may join two files, each with the baselines
        r["method"]: r for r in policies["rows"] if r["run"] is None and r["method"] not in ("lqr-observer", "oracle")
    }.values()
    top = max(r["success_rate"] for r in others)
    best = [r for r in others if r["success_rate"] == top]
    other = f"{', '.join(r['method'] for r in best)} {top:.0%}, " + " / ".join(
        f"{r['stick_time_fraction']:.4f}" for r in best
    )
    res, ppo, rec = five(policies, True), five(policies, False), five(lstm, False)
    stick = f"{res['stick_iqm']:.4f} [{res['stick_ci'][0]:.4f}, {res['stick_ci'][1]:.4f}]"
    return (
        f"| {label} | {iqm(res)} | {stick} | {iqm(ppo)}, {ppo['stick_iqm']:.4f} | {iqm(rec)}, {rec['stick_iqm']:.4f} "
        f"| {baseline('lqr-observer')} | {baseline('oracle')} | {other} |"
    )


def test_the_robustness_table_is_the_compare_runs():
    """rig_free_run_control.md: the same policies on every calibrated rig, and the per-seed figures it quotes."""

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
WHOLE_TABLES = {"calibration_results.md", "calibration_memory.md", "calibration_16s.md"}
"""Pages whose validate reports (a block that opens with the window table's header or one of its rows) are
quoted whole: every line of such a block is checked, and no other block of the page (they quote calibrate's,
continuation's and stability-map's printouts too)."""
VALIDATE_QUOTES = {
    "calibration_results.md": ["validate-rig-calibrated", "validate-rig-calibrated-closed-loop"],
    "calibration_memory.md": ["validate-rig-calibrated-memory", "validate-rig-calibrated-memory-closed-loop"],
    "calibration_16s.md": ["validate-rig-calibrated-16s", "validate-rig-calibrated-16s-long"],
    "free_run.md": ["validate-rig-calibrated-closed-loop"],
}
"""Pages that quote validate's printout (free_run_results.md and free_run_stall.md generate theirs:
``validate-summary`` and ``validate-stalls`` blocks, whose commands are checked below). The calibration
pages' reports are generated blocks too (``validate-windows``); this reading of them stays a second check."""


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
            if page in WHOLE_TABLES:  # its validate reports only, whole
                if re.match(r"window |\s*\d+-\d+\s+s ", block[0]):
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


def test_the_jax_ppo_tables_are_the_compare_runs():
    """agents_benchmark.md's PPO-on-JAX section: both initialisations' summaries and seeds, and SB3's quoted IQMs."""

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
    # the speed, from the bench run's file
    bench = json.loads((ROOT / "results" / "bench-training.json").read_text())["training"]
    sb3, sbx = bench["shipped_config_steps_per_s"]["torch1_numba1"], bench["sbx_ppo_steps_per_s"]
    assert f"ran {sbx:,.0f} env-steps/s on sbx against {sb3:,.0f} on SB3" in flat
    assert f"{sbx / sb3:.2f} times, {1e6 / sbx:.0f} s against {1e6 / sb3:.0f} s for 1M steps" in flat
    route = bench["make_train_steps_per_s"]
    jax, torch = 1e6 / route["sbx"]["rate"], 1e6 / route["sb3"]["rate"]
    assert f"`make train`'s own config ran {jax:.0f} s on sbx and {torch:.0f} s on SB3 for 1M steps" in flat
    assert route["sbx"]["config"] == "ppo_integral_sbx.yml" and route["sb3"]["config"] == "ppo_integral.yml"
    assert ("is missed in that run on either library" in flat) == (min(jax, torch) > 45)


def test_the_jax_speed_up_quoted_is_the_bench_files():
    """agents.md and agents_surface.md quote SAC's gradient-step ratio (sbx / SB3) of results/bench-training.json."""
    sac = json.loads((ROOT / "results" / "bench-training.json").read_text())["training"]["sac_steps_per_s"]
    ratio = f"{sac['sbx']['gradient'] / sac['sb3']['gradient']:.2f}"
    for page in ("agents.md", "agents_surface.md"):
        flat = " ".join((ROOT / "docs" / page).read_text().split())
        assert f"ran {ratio} times as fast as" in flat or f"ran it {ratio} times as fast as" in flat, page


def _policy_by_tier(result: dict) -> dict[str, dict]:
    """A compare file's one five-seed variant, its summary per tier."""
    return {s["tier"]: s for s in result["summary"] if s["seeds"] == 5}


def _tier_row(result: dict, tier: str, method: str) -> dict:
    """A compare file's row of one method on one tier."""
    return next(r for r in result["rows"] if r["tier"] == tier and r["method"] == method)


def _row(result: dict, method: str) -> dict:
    return next(r for r in result["rows"] if r["method"] == method)


def _runs(result: dict, residual: bool | None = None) -> list[dict]:
    """A compare file's trained runs (only the residual ones, or only the others, where ``residual`` says)."""
    runs = [r for r in result["rows"] if r["run"] is not None]
    return runs if residual is None else [r for r in runs if ("residual" in r["method"]) == residual]


def _speed_loops(result: dict) -> list[dict]:
    """The classical rows other than the LQR with an observer and the oracle."""
    return [r for r in result["rows"] if r["run"] is None and r["method"] not in ("lqr-observer", "oracle")]


WORDS = {1: "one", 2: "two", 3: "three", 4: "four", 5: "five", 9: "nine"}


def test_the_results_pages_rig_sentences_are_the_compare_runs():
    """results.md: the free-running rig's sentences, and the paper rig rows' baseline cells, from the compare files."""
    flat = _flat("docs/results.md")
    ppo, lstm = _load("rig-free-ppo"), _load("rig-free-lstm")
    lqr = _row(ppo, "lqr-observer")["stick_time_fraction"]
    sticks = [r["stick_time_fraction"] for r in _runs(ppo)]
    worst = min(r["success_rate"] for r in _runs(ppo))
    assert min(sticks) > lqr
    assert (
        f"plain PPO's worst seed holds {_pct(worst)} and every seed sticks longer than the LQR "
        f"({min(sticks):.4f}–{max(sticks):.4f} against {lqr:.4f})" in flat
    )
    (rec,) = [s for s in lstm["summary"] if s["seeds"] == 5]
    (plain,) = [s for s in ppo["summary"] if s["seeds"] == 5]
    assert rec["per_seed_success"] == [1.0] * 5 and rec["stick_iqm"] < plain["stick_iqm"]
    assert f"sticking less than plain PPO (IQM {rec['stick_iqm']:.4f})" in flat
    for m in ROBUSTNESS_RIGS:
        assert all(r["success_rate"] == 1.0 for r in _runs(_load(f"rig-free-on-{m}"), residual=True)), m
    assert "hold every episode on the three other calibrated rigs too" in flat
    for name, label in (
        ("rig-ppo", "(paper's rig, `ppo_rig`)"),
        ("rig-ppo-surface", "`DrillRig-v0`, surface sensors"),
    ):
        result = _load(name)
        assert result["episodes"] == 9 and "--env drill_env/DrillRig-v0" in result["command"]
        top = max(_speed_loops(result), key=lambda r: r["success_rate"])
        (policy,) = [s for s in result["summary"] if s["seeds"] == 5]
        lo, hi = policy["success_ci"]
        cells = (
            f"| {policy['success_iqm']:.0%} [{lo:.0%}, {hi:.0%}] "
            f"| {_row(result, 'oracle')['success_rate']:.0%} | {_row(result, 'lqr-observer')['success_rate']:.0%} "
            f"| {top['success_rate']:.0%} ({top['method']}) |"
        )
        row = next(line for line in (ROOT / "docs" / "results.md").read_text().splitlines() if label in line)
        assert row.endswith(cells), (name, row)


def test_rig_mds_sentences_are_the_baseline_runs_and_the_bench():
    """rig.md: the LQR's and the oracle's figures its sentences quote, and the surface entry's training time."""

    from agents.bench import training_report_lines

    flat = _flat("docs/rig.md")
    full, surface = _load("rig-baselines"), _load("rig-baselines-surface")
    lqr, lqr_s = _row(full, "lqr-observer"), _row(surface, "lqr-observer")
    assert (
        f"succeeds in {_pct(lqr['success_rate'])} on `DrillRig-v0` ({_pct(lqr_s['success_rate'])} with surface" in flat
    )
    oracle = _row(full, "oracle")["stick_time_fraction"]
    assert (
        f"the LQR with an observer ({lqr['stick_time_fraction']:.4f}), and even less than the oracle ({oracle:.4f})"
        in flat
    )
    oracle_s = _row(surface, "oracle")["stick_time_fraction"]
    policy = [r for r in _load("rig-ppo-surface")["rows"] if r["run"] is not None]
    below = sum(r["stick_time_fraction"] < oracle_s for r in policy)
    assert all(r["stick_time_fraction"] < lqr_s["stick_time_fraction"] for r in policy) and below == 4
    assert (
        f"LQR with an observer** ({lqr_s['stick_time_fraction']:.4f}), and four of five less than the full-state "
        f"oracle ({oracle_s:.4f})" in flat
    )
    failed = [(r["method"], i) for r in policy for i, ok in enumerate(r["per_episode_success"]) if not ok]
    assert [(re.search(r"seed (\d)", m).group(1), i + 1) for m, i in failed] == [("1", 3), ("2", 6)]
    assert "The two failed episodes** are at 922.5 N" in flat
    lines = training_report_lines(_load("bench-training")["training"])
    (line,) = [x for x in lines if "configs/ppo_rig_surface.yml" in x and "steps of learn()" in x]
    took, target = re.search(r": (\d+ s) \(target (\d+ s)\)", line).groups()
    assert f"times a seed's `learn()` at {took} (target {target}," in flat


def test_rig_free_run_controls_sentences_are_the_compare_runs():
    """rig_free_run_control.md: the per-seed and per-rig figures its sentences quote, from the compare files."""

    flat = _flat("docs/rig_free_run_control.md")
    ppo, lstm, residual = _load("rig-free-ppo"), _load("rig-free-lstm"), _load("rig-free-residual")
    success = [r["success_rate"] for r in _runs(ppo)]
    (short,) = [i for i, x in enumerate(success) if x < 1]
    assert (
        f"{WORDS[success.count(1.0)]} seeds of five hold every episode, seed {short} "
        f"{WORDS[round(success[short] * 9)]} of nine" in flat
    )
    others = [r["ssi_mean"] for r in lstm["rows"] if r["run"] is None] + [
        r["ssi_mean"] for r in _runs(ppo) + _runs(residual)
    ]
    below = sum(r["ssi_mean"] < min(others) for r in _runs(lstm))
    assert f"{WORDS[below].capitalize()} of the five seeds have a lower SSI than any other controller" in flat
    on = {m: (_load(f"rig-free-on-{m}"), _load(f"rig-free-lstm-on-{m}")) for m in ROBUSTNESS_RIGS}

    def rec(m: str) -> dict:
        (s,) = [s for s in on[m][1]["summary"] if s["seeds"] == 5]
        return s

    def lqr(result: dict) -> float:
        return _row(result, "lqr-observer")["stick_time_fraction"]

    near = ("rig-calibrated-memory", "rig-calibrated")
    lo, hi = sorted(rec(m)["success_iqm"] for m in near)
    assert f"they succeed in {lo * 100:.0f}–{_pct(hi)} of the memory fit's and `rig-calibrated`'s episodes" in flat
    lo, hi = sorted(rec(m)["stick_iqm"] / lqr(on[m][0]) for m in near)
    assert f"they stick {lo:.1f}–{hi:.1f} times as long as the LQR there" in flat
    sixteen = on["rig-calibrated-16s"][0]
    assert rec("rig-calibrated-16s")["success_iqm"] == max(r["success_rate"] for r in _speed_loops(sixteen))
    assert f"on the 16 s fit they fall to {_pct(rec('rig-calibrated-16s')['success_iqm'])}, the best classical" in flat
    every = [residual] + [on[m][0] for m in ROBUSTNESS_RIGS]
    cells = [r for result in every for r in _runs(result, residual=True)]
    assert len(cells) == 20 and all(r["success_rate"] == 1.0 for r in cells)
    rigs = dict(zip(("rig-calibrated-free", *ROBUSTNESS_RIGS), every))
    rig, cell = max(  # the residual cell that sticks longest against its rig's LQR
        ((name, r) for name, result in rigs.items() for r in _runs(result, residual=True)),
        key=lambda c: c[1]["stick_time_fraction"] / lqr(rigs[c[0]]),
    )
    base = lqr(rigs[rig])
    longest = cell["stick_time_fraction"] / base
    seed = re.search(r"seed (\d+)", cell["method"]).group(1)
    memory = on["rig-calibrated-memory"][0]
    (res_memory,) = [s for s in memory["summary"] if s["seeds"] == 5 and "residual" in s["variant"]]
    assert res_memory["stick_iqm"] < lqr(memory)  # "and less on the memory fit"
    assert (
        f"sticks about as long as the LQR on the same rig: {(longest - 1) * 100:.0f} % longer at most (seed {seed} on "
        f"`{rig}`, {cell['stick_time_fraction']:.5f} against {base:.5f}), and less on the memory fit "
        f"({res_memory['stick_iqm']:.4f} against {lqr(memory):.4f})" in flat
    )
    ratios = [r["stick_time_fraction"] / lqr(on[m][0]) for m in ROBUSTNESS_RIGS for r in _runs(on[m][0], False)]
    assert f"sticking {min(ratios):.0f}–{max(ratios):.0f} times as long as the LQR" in flat
    assert all(_row(memory, m)["success_rate"] == 1.0 for m in ("soft-torque", "d-oskil"))
    assert max(r["success_rate"] for r in _speed_loops(residual)) == 1 / 9
    assert (
        "soft-torque and d-oskil hold the memory fit, where on `rig-calibrated-free` no speed loop holds more than "
        "one episode in nine" in flat
    )


def _heldout(result: dict) -> list[dict]:
    """A ``calibrate --json`` file's held-out windows, block after block."""
    return [w for fold in result["cross_validation"] for w in fold["windows"]]


def _err(window: dict, key: str) -> float:
    return window["errors"][key]["error"]


def test_the_calibration_results_prose_quotes_its_files():
    """calibration_results.md: the laws, the held-out targets met and missed, from the calibrate and validate files.

    The held-out table and calibrate's report are generated blocks of results/calibrate-rig-calibrated.json;
    the sentences that quote them are checked here.
    """
    flat = _flat("docs/calibration_results.md")
    run, memory, record16 = (_load(f"calibrate-{n}") for n in ("rig-calibrated", "rig-calibrated-memory", "16s-record"))
    laws = {law["law"]: law for law in run["laws"]}
    wob, exp = laws["exponential-wob"], laws["exponential"]
    a = run["posterior"]["parameters"]["wob_exponent"]
    lower = sum(x < y for x, y in zip(wob["heldout_cost_per_fold"], exp["heldout_cost_per_fold"]))
    bic = min(law["bic"] for n, law in laws.items() if n != "exponential-wob") - wob["bic"]
    assert (
        f"`W^{a['median']:.2f}` (90 % interval {a['q05']:.2f}–{a['q95']:.2f}) predicts the held-out blocks best: its "
        f"mean held-out cost is {wob['heldout_cost']:.3f} against {exp['heldout_cost']:.3f} for the proportional "
        f"exponential law, lower in {['no', 'one', 'two', 'all'][lower]} blocks of three, and BIC prefers it by "
        f"{bic:.0f}." in flat
    )
    # the two presets on this record, windows before the long stick: 16 s fit, WOB law, measured
    before = [w for w in _load("validate-rig-calibrated-16s-long")["windows"] if w["t1"] <= 16.0]
    wob_law = [w for w in _load("validate-rig-calibrated")["windows"] if w["t1"] <= 16.0]

    def span(ws: list[dict], side: str) -> str:
        xs = [w[side]["stick_fraction"] for w in ws]
        return f"{min(xs):.2f}–{max(xs):.2f}"

    assert len(before) == 4
    assert (
        f"reads the bit stuck {span(before, 'predicted')} of the time in the four windows before the long stick "
        f"(measured {span(before, 'measured')}); the WOB law reads {span(wob_law, 'predicted')}" in flat
    )
    held16 = [law["heldout_cost"] for law in record16["laws"]]
    assert f"within {100 * (max(held16) / min(held16) - 1):.0f} % of each other held out" in flat
    w = _heldout(run)
    assert len(w) == 9
    long = w[4]
    assert long["t0"] == 16.0
    assert (
        f"predicts a stick of {long['predicted']['longest_stick_s']:.2f} s against "
        f"{long['measured']['longest_stick_s']:.2f} s measured" in flat
    )
    assert f"every stick fraction is within {max(_err(x, 'stick_fraction') for x in w[3:6]):.3f}" in flat
    period = [_err(x, "period_s") for x in w]
    assert f"within 5 % in {sum(p <= 0.05 for p in period)} of 9 held-out windows" in flat
    assert f"the long stick's ({100 * period[4]:.1f} % off)" in flat
    p99 = [_err(x, "bit_speed_p99") for x in w]
    numbers = ["no", "one", "two", "three", "four", "five", "six", "seven", "eight", "nine"]
    within = numbers[sum(p <= 0.05 for p in p99)]
    assert f"within {100 * max(p99):.0f} % in every held-out window, within 5 % in {within}." in flat
    assert f"this version's run above: {run['closed_loop']['windows_ok']} of 9" in flat
    p5, p5_memory = [_err(x, "tob_p5") for x in w], [_err(x, "tob_p5") for x in _heldout(memory)]
    high = f"{100 * min(p5[3:]):.0f}–{100 * max(p5[3:]):.0f} % high"
    assert f"{high} in the held-out windows after the first block" in flat
    better = [x - y for x, y in zip(p5, p5_memory) if y < x]
    assert (
        f"lowers it in {numbers[len(better)]} of the nine held-out windows, by up to {100 * max(better):.0f} points, "
        f"and leaves it {100 * min(p5_memory[3:]):.0f}–{100 * max(p5_memory[3:]):.0f} % high after the first block"
        in flat
    )
    stick = [_err(x, "stick_fraction") for x in w]
    off = [s for s in stick if s > 0.03]
    assert (
        f"**Stick fraction within 0.03** in {9 - len(off)} of 9 held-out windows, the block 12–24 s "
        f"({min(off):.3f}–{max(off):.3f} off in the others" in flat
    )
    nrmse = [x["bit_speed_nrmse"] for x in w]
    high = [n for n in nrmse if n > 0.15]
    assert (
        f"**NRMSE ≤ 0.15** in {9 - len(high)} of 9 held-out windows ({nrmse[4]:.3f}, the long stick's; "
        f"{min(high):.3f}–{max(high):.3f} in the others)" in flat
    )


def test_the_memory_pages_prose_quotes_its_files():
    """calibration_memory.md: the memory's fitted values, its held-out comparison and its continuation points."""
    import math

    flat = _flat("docs/calibration_memory.md")
    memory, run = _load("calibrate-rig-calibrated-memory"), _load("calibrate-rig-calibrated")
    post = memory["posterior"]["parameters"]

    def m(name: str) -> float:
        return post[name]["median"]

    def interval(name: str, f: str) -> str:
        return f"{post[name]['q05']:{f}}–{post[name]['q95']:{f}}"

    def holds(theta: float) -> float:
        return m("mu_sb") + m("contact_ageing") * math.log1p(theta / m("ageing_time"))

    laws = {law["law"]: law for law in memory["laws"]}
    a, b = laws["exponential-wob-ageing"], laws["exponential-wob"]
    assert round(2 * math.pi / m("memory_slip")) == 14  # "about a fourteenth of a turn"
    assert (
        f"a fresh contact breaks away at `mu_sb = {m('mu_sb'):.2f}` (90 % interval {interval('mu_sb', '.2f')}), lower "
        f"than the memoryless fit's {run['posterior']['parameters']['mu_sb']['median']:.2f}. The contact gains "
        f"`b = {m('contact_ageing'):.3f}` ({interval('contact_ageing', '.3f')}) per e-fold of its age past "
        f"`ageing_time = {m('ageing_time'):.3f} s`, so after a regular stick of 0.06 s it holds {holds(0.06):.2f}, "
        f"after 0.5 s {holds(0.5):.2f}, and after the long stick's 1.4 s {holds(1.4):.2f}. Sliding renews it over "
        f"`memory_slip = {m('memory_slip'):.2f} rad` of bit rotation ({interval('memory_slip', '.2f')})" in flat
    )
    assert (
        f"(cost {a['cost']:.3f} against {b['cost']:.3f}, BIC {b['bic'] - a['bic']:.1f} lower) and held out "
        f"({a['heldout_cost']:.3f} against {b['heldout_cost']:.3f}: lower in the two blocks without the long stick, "
        f"higher, {a['heldout_cost_per_fold'][1]:.3f} against {b['heldout_cost_per_fold'][1]:.3f}, in the block" in flat
    )
    assert [x < y for x, y in zip(a["heldout_cost_per_fold"], b["heldout_cost_per_fold"])] == [True, False, True]
    mw, rw = _heldout(memory), _heldout(run)
    nm, nr = [w["bit_speed_nrmse"] for w in mw], [w["bit_speed_nrmse"] for w in rw]
    assert (
        f"the bit-speed NRMSE is lower in {sum(x < y for x, y in zip(nm, nr))} windows of 9 "
        f"({sum(x <= 0.15 for x in nm)} of 9 within 0.15, against {sum(x <= 0.15 for x in nr)}); the long stick's "
        f"block predicts a stick of {mw[4]['predicted']['longest_stick_s']:.2f} s (measured "
        f"{mw[4]['measured']['longest_stick_s']:.2f} s; target ≥ 1.0 s). It is worse in the long stick's window "
        f"itself (NRMSE {nm[4]:.3f} against {nr[4]:.3f}" in flat
    )
    for ws in (mw, rw):
        assert sum(_err(w, "stick_fraction") <= 0.03 for w in ws) == 3
        assert sum(_err(w, "tob_p5") <= 0.1 for w in ws) == 3
    t = memory["timings_s"]
    assert t["posterior_s"] > t["total_s"] / 2  # "The posterior takes most of the calibration"
    # the continuations quoted: the memory fit's points and the memoryless one's
    points = {s["label"]: s["wob"] for s in _load("continuation-rig-calibrated-memory")["special_points"]}
    plain = {s["label"]: s["wob"] for s in _load("continuation-rig-calibrated")["special_points"]}
    assert f"Rotation loses stability at H = {points['H']:.0f} N (the memoryless fit: {plain['H']:.0f} N)" in flat
    assert f"the equilibria fold at F1 = {points['F1']:.0f} N" in flat
    assert f"begin at GR-SL = {points['GR-SL']:.2f} N" in flat and f"fold back at F2 = {points['F2']:.2f} N" in flat
    assert f"fold at F2 = {plain['F2']:.1f} N and rotation loses stability at H = {plain['H']:.1f} N" in flat


def test_the_continuation_pages_quote_their_files():
    """continuation.md's multistable windows, stability_map.md's band and calibration_16s.md's points."""
    torque, dc = (_load(f"continuation-field-{d}") for d in ("torque", "dc"))

    def window(r: dict, digits: int, scale: float = 1.0, sep: str = " ") -> str:
        w = r["multistable_window"]
        return (
            f"{w['min'] / scale:,.{digits}f}".replace(",", sep)
            + " – "
            + f"{w['max'] / scale:,.{digits}f}".replace(",", sep)
        )

    flat = _flat("docs/continuation.md")
    assert f"**{window(torque, 1)} N** for the paper's torque drive, **{window(dc, 1)} N** for the DC drive" in flat
    assert f"the band is {window(torque, 2, 1000.0).replace(' – ', '–')} kN" in _flat("docs/stability_map.md")
    field_map = _load("stability-map-field")
    # "on the field map they are at most 1e-8 N"; the three crossings, in kN m
    assert max(abs(c["difference"]) for c in field_map["line_check"]) <= 1e-8
    crossings = {tuple(c["curves"]): c["y"] for c in field_map["special_points"] if c["label"] == "crossing"}
    assert {k: round(v / 1000, 2 if k == ("F1", "F2") else 1) for k, v in crossings.items()} == {
        ("BEB", "GR-SL"): 2.6,
        ("F1", "F2"): 3.55,
        ("H", "F2"): 4.0,
    }
    points = {s["label"]: s["wob"] for s in _load("continuation-rig-calibrated-16s")["special_points"]}
    flat = _flat("docs/calibration_16s.md")
    assert f"Constant rotation loses stability at H = {points['H']:.1f} N" in flat
    assert f"Permanent sticking begins at BEB = {points['BEB']:.1f} N, above H" in flat
    assert f"fold F2 = {points['F2']:.1f} N up to the sticking region" in flat
    from drill_env.params import preset

    wob = preset("rig-calibrated-16s").wob
    assert f"the record's {wob:.1f} N, lies **{wob - points['F2']:.1f} N above F2**" in flat
    record16 = _load("calibrate-16s-record")
    held = [law["heldout_cost"] for law in record16["laws"]]
    assert record16["selected_law"] == "exponential"
    assert f"within {100 * (max(held) / min(held) - 1):.0f} % of each other and the exponential law" in flat
    before = [w for w in _load("validate-rig-calibrated-16s-long")["windows"] if w["t1"] <= 16.0]
    sticks = [w["predicted"]["stick_fraction"] for w in before]
    measured = [w["measured"]["stick_fraction"] for w in before]
    assert (
        f"stuck {min(sticks):.2f}–{max(sticks):.2f} of the time against "
        f"{min(measured):.2f}–{max(measured):.2f} measured" in flat
    )


def test_the_wave_pages_controller_findings_and_well_rows_are_the_simulate_runs():
    """wave.md: the controllers' bullets under their generated tables, the wells' computed rows, Well A at 40 rpm.

    The two controller tables are generated blocks of results/wave-sim-*.json (``simulate --well ... --json``).
    """
    flat = _flat("docs/wave.md")

    def run(well: str, rpm: int, controller: str, on_bottom: bool = False) -> dict:
        return _load(f"wave-sim-{well}-{rpm}-{controller}" + ("-wob" if on_bottom else ""))

    stick = {
        (w, r, c, b): run(w, r, c, b)["stick_fraction"]
        for w in ("well-a", "well-c")
        for b, rpms in ((False, (40, 60)), (True, (40, 80)))
        for r in rpms
        for c in ("stiff", "soft-torque", "z-torque")
    }
    # the stiff PI keeps the cycle on Well A at 40 rpm and on Well C; the others remove it on Well A off bottom
    assert stick[("well-a", 40, "stiff", False)] > 0.3 and stick[("well-c", 40, "stiff", False)] > 0.1
    assert stick[("well-a", 40, "soft-torque", False)] == stick[("well-a", 40, "z-torque", False)] == 0
    # on bottom, on Well A, only Z-Torque does
    assert stick[("well-a", 40, "soft-torque", True)] > 0.3 and stick[("well-a", 40, "z-torque", True)] == 0
    # on Well C, SoftTorque shortens the sticks and Z-Torque lengthens them, overshooting after a break-off
    for b in (False, True):
        assert stick[("well-c", 40, "soft-torque", b)] < stick[("well-c", 40, "stiff", b)]
        assert stick[("well-c", 40, "z-torque", b)] > stick[("well-c", 40, "stiff", b)]
    overshoot = max(run("well-c", r, "z-torque")["bit_speed_max"] for r in (40, 60))
    assert f"overshoots the speed (up to {int(overshoot)} rad/s)" in flat
    # the wells' table: the rows simulate computes, each well at its own setpoint
    for well, rpm, column in (("well-a", 60, 1), ("well-c", 40, 2)):
        r = run(well, rpm, "stiff")
        rows = {
            line.split("|")[1].strip(): line.split("|")[column + 1].strip()
            for line in (ROOT / "docs" / "wave.md").read_text().splitlines()
            if line.startswith("| ") and line.count("|") == 4
        }
        assert rows["first mode, top fixed"] == f"{r['first_mode_hz']:.3f} Hz"
        breakoff = f"{r['breakoff_torque'] / 1e3:.1f} kN m, {r['breakoff_twist']:.1f} rad"
        assert rows["break-off torque, twist"] == breakoff
        sign = "<" if r["build_up_time"] < r["free_period"] else ">"
        assert rows["build-up time against free period, at the setpoint"] == (
            f"{r['build_up_time']:.2f} s {sign} {r['free_period']:.2f} s: **{r['character']}**"
        )
    slow = run("well-a", 40, "stiff")
    assert slow["character"] == "stick-dominated"
    assert f"At 40 rpm Well A's build-up time is {slow['build_up_time']:.2f} s, so it too becomes stick" in flat


def _bench(suite: str) -> dict:
    """The figures of results/bench-SUITE.json (``bench --suite SUITE --json``)."""
    return json.loads((ROOT / "results" / f"bench-{suite}.json").read_text())


def test_benchmarks_md_quotes_its_result_files():
    """The sentences of benchmarks.md that quote the simulator, continuation and envs runs."""
    flat = _flat("docs/benchmarks.md")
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
    flat = _flat("docs/benchmarks_tiers.md")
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
    flat = _flat("docs/benchmarks_training.md")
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


def test_the_robust_policies_sentences_are_the_compare_run():
    """agents_surface.md's randomised and robust recurrent figures: results/field-robust.json's."""
    robust = _load("field-robust")
    flat = _flat("docs/agents_surface.md")

    def seeds(prefix: str, tier: str) -> list[float]:
        (s,) = [s for s in robust["summary"] if s["tier"] == tier and s["variant"].startswith(prefix)]
        return s

    def span(values: list[float]) -> str:
        return f"{100 * min(values):.0f}–{100 * max(values):.0f} %"

    memoryless = {t: seeds("PPO [64, 64]", t)["per_seed_success"] for t in robust["tiers"]}
    assert (
        f"reaches {span(memoryless['mismatch'])} on `mismatch` and {span(memoryless['drift'])} on `drift`, "
        f"and gives up window success for it ({span(memoryless['window'])})" in flat
    )
    lstm = {t: seeds("PPO_LSTM", t) for t in robust["tiers"]}
    assert (
        f"IQM {_pct(lstm['mismatch']['success_iqm'])} on `mismatch` (target 90 %) and "
        f"{_pct(lstm['drift']['success_iqm'])} on `drift` (target 85 %), with {_pct(lstm['window']['success_iqm'])} "
        f"on `window`. It sticks {lstm['mismatch']['stick_iqm']:.4f} of the time on `mismatch` (IQM)" in flat
    )
    soft = _tier_row(robust, "mismatch", "soft-torque")
    assert f"under a twentieth of soft-torque's {soft['stick_time_fraction']:.4f}" in flat
    assert soft["stick_time_fraction"] > 20 * lstm["mismatch"]["stick_iqm"]
    for tier in robust["tiers"]:
        per_seed = " / ".join(f"{100 * x:.0f}" for x in lstm[tier]["per_seed_success"])
        assert f"`{tier}` {per_seed} %" in flat, tier
    assert "holds every tier on every seed" in flat
    assert all(x == 1.0 for t in robust["tiers"] for x in lstm[t]["per_seed_success"])


def test_the_surface_observer_policys_sentences_are_the_compare_run():
    """agents_surface.md's targets line for the surface-only PPO with the bit observer: its compare file's."""
    result = _load("field-surface-observer")
    flat = _flat("docs/agents_surface.md")
    policy = _policy_by_tier(result)

    def base(tier: str, method: str) -> float:
        return _tier_row(result, tier, method)["stick_time_fraction"]

    w, m, d = (_pct(policy[t]["success_iqm"]) for t in ("window", "mismatch", "drift"))
    assert f"window {w} (95 %), mismatch {m} (90 %), drift {d} (85 %)" in flat
    for tier in result["tiers"]:  # the IQM below every baseline's, as the line says
        baselines = [r["stick_time_fraction"] for r in result["rows"] if r["tier"] == tier and r["run"] is None]
        assert policy[tier]["stick_iqm"] < min(baselines), tier
    assert (
        f"({policy['window']['stick_iqm']:.4f} against the steering heuristic's {base('window', 'steer'):.4f} on the "
        f"window; {policy['mismatch']['stick_iqm']:.4f} against soft-torque's {base('mismatch', 'soft-torque'):.4f} "
        f"and the heuristic's {base('mismatch', 'steer'):.4f} on mismatch)" in flat
    )


def test_the_surface_recurrent_policys_sentences_are_the_compare_run():
    """agents_surface.md's line on the recurrent surface-only PPO: its compare file's figures."""
    result = _load("field-lstm-surface")
    flat = _flat("docs/agents_surface.md")
    policy = _policy_by_tier(result)

    seeds = " / ".join(f"{100 * x:.0f}" for x in policy["window"]["per_seed_success"])
    assert f"window {_pct(policy['window']['success_iqm'])} (IQM; target 90 %), per seed {seeds} %" in flat
    assert (
        f"It sticks {policy['window']['stick_iqm']:.4f} of the time on the window (IQM), against the steering "
        f"heuristic's {_tier_row(result, 'window', 'steer')['stick_time_fraction']:.4f}" in flat
    )
    m, d = _pct(policy["mismatch"]["success_iqm"]), _pct(policy["drift"]["success_iqm"])
    soft_m, soft_d = (_pct(_tier_row(result, t, "soft-torque")["success_rate"]) for t in ("mismatch", "drift"))
    assert f"it holds {m} and {d}, below soft-torque's {soft_m} and {soft_d}" in flat
    assert policy["mismatch"]["success_iqm"] < _tier_row(result, "mismatch", "soft-torque")["success_rate"]


FREE_RUN_PAGES = ("free_run_results.md", "free_run_stall.md", "free_run_power.md")
UNSHIPPED_FITS = {"rig-free-slow.yaml"}
"""Free-run fits whose validate runs have no result file (the fit is not shipped; free-run takes an hour)."""


def _page_commands(page: str) -> list[str]:
    """The commands of a page's ``bash`` blocks, one line each, a ``for x in ...; do`` loop's body once per value."""

    commands: list[str] = []
    text = (ROOT / "docs" / page).read_text()
    for block in re.findall(r"```bash\n(.*?)```", text, re.S):
        loop: tuple[str, list[str]] | None = None
        for line in block.replace("\\\n", " ").splitlines():
            line = " ".join(line.split())
            if m := re.fullmatch(r"for (\w+) in (.*); do", line):
                loop = (m[1], m[2].split())
            elif line == "done":
                loop = None
            elif line:
                commands += [line.replace(f"${loop[0]}", v) for v in loop[1]] if loop else [line]
    return commands


@pytest.mark.parametrize("page", FREE_RUN_PAGES)
def test_the_free_run_pages_validate_and_calibrate_files_are_their_commands(page):
    """Every validate (and quoted calibrate) command of the page names its result file, and that file was made by it.

    A file made in another checkout names its model by that checkout's path (``/tmp/wt5/rig-....yaml``);
    the page names the file the page's commands write, in the working folder. Every result file a
    generated ``validate-*`` or ``calibrate-held`` block reads is one of those commands'.
    """

    made: dict[str, str] = {}
    for command in _page_commands(page):
        words = command.split()
        if words[:4] in (["python", "-m", "drill_env", "validate"], ["python", "-m", "drill_env", "calibrate"]):
            # a calibrate that only makes a free run's start (its model file) quotes nothing, so needs no file
            start = words[3] == "calibrate" and "--save-model" in words
            # the slow memory's fit is a free run's and not shipped: the page quotes none of its figures
            start |= words[3] == "validate" and words[words.index("--model") + 1] in UNSHIPPED_FITS
            assert "--json" in words or start, f"{page}: a command without its result file: {command}"
            if "--json" in words:
                made[words[words.index("--json") + 1]] = command
    for path, command in made.items():
        origin = json.loads((ROOT / path).read_text())["provenance"]["command"]
        assert re.sub(r"--model /tmp/[^ ]*/", "--model ", origin) == command, path
    text = (ROOT / "docs" / page).read_text()
    read = re.findall(r"<!-- generated: (?:validate-[\w-]+|calibrate-held) from (.*?) -->", text)
    files = {f for block in read for f in block.split(", ")}
    assert files and files <= set(made), f"{page}: generated from files no command of the page makes"


def _windows(name: str, side: str, key: str, skip: tuple[float, ...] = ()) -> list[float]:
    """A validate file's ``side`` (measured, predicted) ``key`` per window, less the windows starting at ``skip``."""
    return [w[side][key] for w in _load(name)["windows"] if w["t0"] not in skip]


def _regular(name: str, side: str, key: str) -> list[float]:
    """A validate file's windows after the first (its knife edge) but the stall's (16-20 s)."""
    return _windows(name, side, key, skip=(0.0, 16.0))


def _span(xs: list[float], f: str) -> str:
    return f"{min(xs):{f}}–{max(xs):{f}}"


def _margin(name: str) -> dict:
    return _load(name)["stall_margin"]["first"]


def _free_preset() -> dict:
    """The shipped free-running preset's fields (drill_env/data/rig-calibrated-free.yaml)."""
    import yaml

    return yaml.safe_load((ROOT / "drill_env" / "data" / "rig-calibrated-free.yaml").read_text())


def test_the_free_run_results_prose_quotes_its_files():
    """free_run_results.md: the replay costs, the preset's top and friction runs, the delayed memory's."""
    flat = _flat("docs/free_run_results.md")
    cost = {n: _load(f"calibrate-{n}") for n in ("saturating-replay", "rig-slow", "rig-delayed")}
    cost |= {jb: _load(f"calibrate-hold-jb-{jb}") for jb in ("3e-5", "1e-4", "3.1e-4", "1e-3")}
    cost = {k: next(law["cost"] for law in v["laws"] if law["selected"]) for k, v in cost.items()}
    fitted = _load("calibrate-saturating-replay")["model"]["parameters"]
    assert (
        f"lower bound ({fitted['J_b']:.0e} kg m^2), which needs a {fitted['time_step']:.0e} s step".replace("e-0", "e-")
        in flat
    )
    best = cost["saturating-replay"]
    assert f"flat to 1e-4 ({100 * (cost['1e-4'] / best - 1):.1f} %)" in flat
    assert cost["1e-4"] / best < 1.01 < cost["3.1e-4"] / best  # "the largest value within 1 % of the optimum"
    assert (
        f"The replay fits it {100 * (cost['rig-slow'] / cost['1e-4'] - 1):.0f} % worse (cost {cost['rig-slow']:.4f} "
        f"against {cost['1e-4']:.4f})" in flat
    )
    assert (
        f"the replay costs {cost['rig-delayed']:.4f}, between the preset's {cost['1e-4']:.4f} and the slow "
        f"memory's {cost['rig-slow']:.4f}" in flat
    )
    # the record's own windows, as every validate report measures them
    wob = _load("validate-free-held")["wob_answer"]
    medians = [w["wob_median_N"] for w in wob["windows"]]
    spread = (max(medians) - min(medians)) / wob["record"]["wob_median_N"]
    assert medians.index(min(medians)) == 4 and medians.index(max(medians)) == 1  # 16-20 s and 4-8 s
    assert (
        f"Its medians run from {min(medians):.0f} N (16–20 s) to {max(medians):.0f} N (4–8 s), "
        f"{100 * spread:.0f} % of the record's median, and the stick fraction stays at "
        f"{_span(_regular('validate-free-held', 'measured', 'stick_fraction'), '.2f')} and the period at "
        f"{_span(_regular('validate-free-held', 'measured', 'period_s'), '.2f')} s in every regular window; the "
        f"0–4 s window at {medians[0]:.0f} N barely sticks" in flat
    )
    assert f"moves by {100 * spread:.0f} % between windows (medians {min(medians):.1f}–{max(medians):.1f} N" in flat
    # the preset held, fed the record's WOB, and with a tenth more friction
    held, measured = _load("validate-free-held"), _load("validate-free-measured")
    met = sum(w["closed_loop_ok"] for w in held["windows"])
    assert (
        f"Held, it meets {met} of 9 windows and swings its top within "
        f"{100 * held['whole_record']['top_speed_swing_error']:.1f} % of the rig's" in flat
    )
    (a, b), (ra, rb) = _margin("validate-free-measured")["stalls"][0], measured["whole_record"]["stalls"]["measured"][0]
    stall = f"it stalls at {a:.2f} s for {b - a:.2f} s and lets go: the rig stalls at {ra:.2f} s for {rb - ra:.2f} s"
    assert stall in flat
    assert round(_margin("validate-free-measured")["scale"], 1) == 1.2  # "a fifth of friction away"
    top = set(_windows("validate-free-held", "predicted", "top_speed_mean"))
    assert len(top) == 1  # "in every window"
    rig_top = (
        _regular("validate-free-held", "measured", "top_speed_mean")
        + _windows("validate-free-held", "measured", "top_speed_mean")[:1]
    )
    stall_top = _windows("validate-free-held", "measured", "top_speed_mean")[4]
    assert (
        f"turns its top at {top.pop():.2f} rad/s in every window, against the rig's {_span(rig_top, '.2f')} rad/s "
        f"({stall_top:.2f} in the stall's window)" in flat
    )
    f11 = "validate-free-friction-1.1"
    sticks = set(_windows(f11, "predicted", "stick_fraction"))
    (preset,) = set(_windows("validate-free-held", "predicted", "stick_fraction"))
    assert len(sticks) == 1 and not any(w["closed_loop_ok"] for w in _load(f11)["windows"])
    (period,), (longest,), (ftop,) = (
        set(_windows(f11, "predicted", k)) for k in ("period_s", "longest_stick_s", "top_speed_mean")
    )
    assert (
        f"it sticks {sticks.pop():.3f} of the time in every window (period {period:.3f} s, longest stick "
        f"{longest:.2f} s, the top at {ftop:.2f} rad/s) and meets none of the 9, where the preset sticks {preset:.3f}"
        in flat
    )
    setpoint = sum(w["closed_loop_ok"] for w in _load("validate-free-setpoint")["windows"])
    assert f"On the setpoint it meets {setpoint} of 9 windows" in flat
    # the memory with an onset: its top, and its friction runs
    runs = ["validate-free-delayed-held", *(f"validate-free-delayed-held-friction-{f}" for f in ("1.05", "1.1"))]
    (dtop,) = set(_windows(runs[0], "predicted", "top_speed_mean"))
    assert (
        f"its mean speed is {dtop:.2f} rad/s in every window, against the rig's "
        f"{_span(_regular(runs[0], 'measured', 'top_speed_mean'), '.2f')} rad/s in the regular windows (the preset's "
        f"{_windows('validate-free-held', 'predicted', 'top_speed_mean')[0]:.2f})" in flat
    )
    whole = [_load(n)["whole_record"] for n in runs]
    mets = [sum(w["closed_loop_ok"] for w in _load(n)["windows"]) for n in runs]
    assert (
        "its stick fraction over the record goes "
        + " → ".join(f"{w['predicted']['stick_fraction']:.3f}" for w in whole)
        + " and its period "
        + " → ".join(f"{w['predicted']['period_s']:.3g}" for w in whole)
        + " s"
        in flat
    )
    assert (
        "the windows met go " + " → ".join(map(str, mets)) + f": at 5 % its period is "
        f"{whole[1]['predicted']['period_s']:.3g} s against the rig's {whole[1]['measured']['period_s']:.3g} s" in flat
    )
    regular = _load("validate-free-delayed-held")["whole_record"]["breakaway"]["measured"]["regular"]
    assert f"where the rig's regular break-aways give {regular['wob_exponent']:.2f}" in flat


def test_the_free_run_stall_prose_quotes_its_files():
    """free_run_stall.md: the limit's current and torque, its stall against the rig's, the margins quoted."""

    flat = _flat("docs/free_run_stall.md")
    preset = _free_preset()
    stall_current = preset["voltage"] / preset["armature_resistance"]
    limit = 10.47
    torque = limit * preset["torque_constant"] * preset["gear_ratio"]
    assert (
        f"limited to {limit / stall_current:.2f} of its stall current (`V / R` is {stall_current:.2f} A; the limit "
        f"{limit} A, {torque:.2f} N m at the table)" in flat
    )
    fm = "validate-free-delayed-fitted-measured-measured"
    assert sum(w["closed_loop_ok"] for w in _load(fm)["windows"]) == 7  # "the first that meets 7 of the 9"
    assert f", the preset's {preset['wob_exponent']:.2f})" in flat  # its fit's own is free-run's, not shipped
    lm, lh = _load("validate-free-limit-measured"), _load("validate-free-limit-held")
    (a, b), (ra, rb) = lm["whole_record"]["stalls"]["predicted"][0], lm["whole_record"]["stalls"]["measured"][0]
    assert _margin("validate-free-limit-measured")["scale"] == 1.0  # "stalls with its own friction"
    assert f"{ra - a:.2f} s before the rig and {(b - a) - (rb - ra):.1f} s longer" in flat
    met = [sum(w["closed_loop_ok"] for w in r["windows"]) for r in (lm, lh)]
    plain = [sum(w["closed_loop_ok"] for w in _load(f"validate-free-{n}")["windows"]) for n in ("measured", "held")]
    assert met == plain
    assert f"({met[0]} of 9 fed the measured WOB, {met[1]} of 9 held)" in flat
    loads = lm["whole_record"]["stall_loads"]
    assert (
        f"the stall's torque ({loads['predicted'][0]['torque_Nm']:.2f} N m, the limit's, against the rig's "
        f"{loads['measured'][0]['torque_Nm']:.2f}) and its margin (held, "
        f"{100 * (_margin('validate-free-limit-held')['scale'] - 1):.1f} % more friction stalls it for good" in flat
    )
    dl = _load("validate-free-delayed-fitted-measured-limit")
    assert sum(w["closed_loop_ok"] for w in dl["windows"]) == 7
    first = _margin("validate-free-delayed-fitted-measured-limit")
    assert f"brings a stall to within {100 * (first['scale'] - 1):.1f} % of its friction" in flat
    (a, b), (ra, rb) = first["stalls"][0], dl["whole_record"]["stalls"]["measured"][0]
    assert f"at {a:.2f} s for {b - a:.2f} s against the rig's {ra:.2f} s for {rb - ra:.2f} s" in flat
    fit = "validate-free-delayed-limit-measured"
    assert sum(w["closed_loop_ok"] for w in _load(fit)["windows"]) == 7
    assert f"stalls only from {100 * (_margin(fit)['scale'] - 1):.0f} % more friction" in flat


def test_the_free_run_onset_section_quotes_its_files():
    """free_run_stall.md's onset section: the fold, the subcritical Hopf, the 5 % less friction, the other exponent."""

    flat = _flat("docs/free_run_stall.md")
    held = _load("validate-free-held")["windows"]
    regular = [w for w in held if w["measured"]["n_stalls"] == 0 and w["t0"] > 0]
    sf = [w["measured"]["stick_fraction"] for w in regular]
    loads = _wob_windows("validate-free-held", "wob_median_N")
    assert (
        f"for {min(sf):.2f}–{max(sf):.2f} of the time across window medians of {min(loads):.0f}–{max(loads):.0f} N"
        in (flat)
    )
    points = {p["label"]: p for p in _load("continuation-rig-calibrated-free")["special_points"]}
    assert points["H"]["lyapunov_coefficient"] > 0  # "a subcritical Hopf point"
    assert abs(points["F-smooth"]["wob"] - points["GR-SL"]["wob"]) < 1.0  # "fold back at almost the same WOB"
    preset = _free_preset()
    assert 0 < preset["wob"] / points["GR-SL"]["wob"] - 1 < 0.05  # "just above that point"
    lower = _load("validate-free-friction-0.95")
    assert all(
        w["predicted"]["stick_fraction"] == 0 and w["predicted"]["top_speed_swing"] < 1e-6 for w in lower["windows"]
    )
    first = held[0]["measured"]
    cycles = (held[0]["t1"] - held[0]["t0"]) / held[1]["measured"]["period_s"]
    assert 0.55 < 1 - first["n_sticks"] / cycles < 0.72  # "two cycles in three ... without sticking"
    d2 = {p["label"]: p for p in _load("continuation-rig-calibrated-free-delta-2")["special_points"]}
    assert d2["H"]["lyapunov_coefficient"] > 0 and d2["F-smooth"]["stable_after"]
    assert d2["F-smooth"]["wob"] + 10 < d2["GR-SL"]["wob"] < d2["H"]["wob"]  # a band of stable smooth cycles


def _wob_windows(name: str, key: str) -> list[float]:
    """A validate file's per-window figure of the record's WOB (``wob_answer``)."""
    return [w[key] for w in _load(name)["wob_answer"]["windows"]]


def test_the_calibration_pages_record_and_cleaning_figures_are_the_files():
    """calibration.md: the 36 s record's windows, its WOB's swings, the samples cleaning replaced and averaged."""
    flat = _flat("docs/calibration.md")
    val = "validate-rig-calibrated"
    medians, sticks = _wob_windows(val, "wob_median_N"), _windows(val, "measured", "stick_fraction")
    longest = _load(val)["whole_record"]["measured"]["longest_stick_s"]
    assert (
        f"median WOB {_span(medians, '.0f')} N per 4 s window, stick fractions {_span(sticks, '.2f')}, one stick of "
        f"{longest:.1f} s)" in flat
    )
    assert f"it swings by {_span(_wob_windows(val, 'wob_sd_N'), '.0f')} N (standard deviation)" in flat
    r_speed, r_torque = _wob_windows(val, "r_bit_speed"), _wob_windows(val, "r_torque")
    assert f"(r = {max(r_speed):.2f} to {min(r_speed):.2f} against the bit speed)".replace("-", "−") in flat
    assert f"(r = {min(r_torque):.2f} to {max(r_torque):.2f};" in flat
    short, long = (_load(n)["data"]["replaced_samples"] for n in ("calibrate-16s-record", "calibrate-rig-calibrated"))
    assert all(r[c] == 0 for r in (short, long) for c in ("bit_speed", "bit_torque", "wob"))  # "nothing in the other"
    assert "top_speed_dither" not in short
    assert (
        f"On the 16 s record {short['top_speed']} top-speed samples (short spikes far below zero) are replaced, on "
        f"the 36 s record {long['top_speed']}, and nothing in the other channels" in flat
    )
    rate = _load("calibrate-rig-calibrated")["data"]["sample_rate_hz"]
    dither = long["top_speed_dither"]
    assert f"during its long stick ({dither} samples, {dither / rate:.1f} s, averaged" in flat


def test_the_calibration_results_validate_figures_are_the_files():
    """calibration_results.md: the preset's replay, closed loop and median-WOB runs, its fold, its long stick."""
    import math

    from drill_env.dynamics import bit
    from drill_env.params import preset

    flat = _flat("docs/calibration_results.md").replace("−", "-")
    val, loop = _load("validate-rig-calibrated"), _load("validate-rig-calibrated-closed-loop")
    (m0, _), (p0, p1) = (
        val["whole_record"]["long_sticks"]["measured"][0],
        val["whole_record"]["long_sticks"]["predicted"][0],
    )
    assert f"(the whole-record replay of the preset: {p1 - p0:.2f} s, {p0:.2f} against {m0:.2f} s)" in flat
    first, last = loop["windows"][0], loop["windows"][-1]
    assert f"measured period {first['measured']['period_s']:.2f} s; and 32–36 s)" in flat
    met = [w for w in loop["windows"] if w["closed_loop_ok"]]
    assert [(w["t0"], w["t1"]) for w in met] == [(4.0, 8.0), (8.0, 12.0), (12.0, 16.0), (20.0, 24.0), (24.0, 28.0),
                                                (28.0, 32.0)]  # fmt: skip
    assert f"the shipped preset meets them in {len(met)} of 9 windows (4–16 s and 20–32 s)" in flat
    whole = loop["whole_record"]
    assert (
        f"The preset's whole-record free run sticks {whole['predicted']['stick_fraction']:.3f} of the time against "
        f"{whole['measured']['stick_fraction']:.3f}, with a period of {whole['predicted']['period_s']:.3f} against "
        f"{whole['measured']['period_s']:.3f} s" in flat
    )
    p5 = _windows("validate-rig-calibrated", "measured", "tob_p5")
    assert f"The measured minimum moves between {min(p5):.2f} and {max(p5):.2f} N m" in flat
    stall = next(w for w in loop["windows"] if w["t0"] == 16.0)
    assert (
        f"0–4 s: the rig sticks once a second ({first['measured']['stick_fraction']:.2f} of the time, period "
        f"{first['measured']['period_s']:.2f} s), the model every {first['predicted']['period_s']:.2f} s "
        f"({first['predicted']['stick_fraction']:.2f})" in flat
    )
    assert (
        f"({stall['predicted']['stick_fraction']:.2f} against {stall['measured']['stick_fraction']:.2f}). 32–36 s: "
        f"{last['predicted']['stick_fraction']:.3f} against {last['measured']['stick_fraction']:.3f}, with a period "
        f"{100 * (1 - last['predicted']['period_s'] / last['measured']['period_s']):.0f} % short" in flat
    )
    swing = [whole[s]["top_speed_swing"] for s in ("predicted", "measured")]
    assert (
        f"swings the top speed by {swing[0]:.1f} rad/s against {swing[1]:.1f} "
        f"({100 * whole['top_speed_swing_error']:.1f} %)" in flat
    )
    p99 = [[w[s]["bit_speed_p99"] for w in loop["windows"]] for s in ("predicted", "measured")]
    assert f"bit-speed p99 reads {_span(p99[0], '.0f')} against {_span(p99[1], '.0f')} rad/s" in flat
    # held at each window's median WOB, it never sticks; its continuation's fold lies above every median
    median = _load("validate-rig-calibrated-closed-loop-median")
    assert median["wob"] == "median" and all(w["predicted"]["stick_fraction"] == 0 for w in median["windows"])
    sticks = _windows("validate-rig-calibrated-closed-loop-median", "measured", "stick_fraction")
    assert f"(stick fraction 0 in all nine, against {_span(sticks, '.2f')} measured)" in flat
    f2 = next(s["wob"] for s in _load("continuation-rig-calibrated")["special_points"] if s["label"] == "F2")
    assert max(_wob_windows("validate-rig-calibrated", "wob_median_N")) < f2
    assert f"stick–slips only from its fold F2 = {f2:.1f} N up" in flat and f"rotates below F2 = {f2:.1f} N" in flat
    r_speed = _wob_windows("validate-rig-calibrated", "r_bit_speed")
    assert f"r = {max(r_speed):.2f} to {min(r_speed):.2f} against the bit speed" in flat
    # the long stick: its load, the regular break-aways, the preset's and the memory's thresholds at that load
    (load,) = val["whole_record"]["long_stick_loads"]["measured"]
    torque, wob = load["torque_Nm"], load["wob_N"]
    p95 = _windows("validate-rig-calibrated", "measured", "tob_p95", skip=(16.0,))
    assert (
        f"the rig's shaft holds {torque:.2f} N m at a WOB of {wob:.0f} N (`validate`'s long-stick line above): the "
        f"motor's stall torque, with its top at a standstill, and {torque - max(p95):.1f}–{torque - min(p95):.1f} N m "
        f"above the regular break-aways (torque p95 {_span(p95, '.2f')} N m in the other windows)" in flat
    )
    q = preset("rig-calibrated")  # the expressions the page prints, with its rounded load
    fresh = q.R_b * bit.bit_load(q, 647) * bit.static_friction_coefficient(q, 0)
    m = preset("rig-calibrated-memory")
    age = m.ageing_time * math.expm1((3.74 / (m.R_b * bit.bit_load(m, 647)) - m.mu_sb) / m.contact_ageing)
    assert f"The fitted law breaks away at {fresh:.2f} N m at that load" in flat
    assert age > max(_windows("validate-rig-calibrated", "measured", "longest_stick_s", skip=(16.0,)))
    assert f"holds {torque:.2f} N m only after {age:.2f} s of contact, longer than any regular stick" in flat
    fit = val["wob_answer"]["record"]["on_torque"]
    r_torque = _wob_windows("validate-rig-calibrated", "r_torque")
    assert (
        f"`W = {fit['intercept_N']:.1f} N + {fit['slope_N_per_Nm']:.1f} N/(N m) × torque` (`r^2` {fit['r2']:.2f}; "
        f"`validate`'s last line), r = {_span(r_torque, '.2f')} per window" in flat
    )


def test_the_memory_pages_validate_continuation_and_map_figures_are_the_files():
    """calibration_memory.md: the memory fit's replay and closed loop, its branch's end and periods, its map, and
    the memoryless continuation's periods and rigid-top check."""
    flat = _flat("docs/calibration_memory.md")
    mem, plain = _load("validate-rig-calibrated-memory"), _load("validate-rig-calibrated")
    whole = mem["whole_record"]
    (m0, m1), (p0, p1) = whole["long_sticks"]["measured"][0], whole["long_sticks"]["predicted"][0]
    assert abs(p0 - m0) <= 0.01  # "onset within 0.01 s"
    nrmse = [max(w["bit_speed_nrmse"] for w in r["windows"]) for r in (mem, plain)]
    p5 = [[w["predicted"]["tob_p5"] for w in r["windows"]] for r in (mem, plain)]
    measured_p5 = _windows("validate-rig-calibrated-memory", "measured", "tob_p5")
    assert (
        f"The whole record's stick fraction is {whole['predicted']['stick_fraction']:.3f} against "
        f"{whole['measured']['stick_fraction']:.3f} measured, and the long stick {p0:.2f}–{p1:.2f} s against "
        f"{m0:.2f}–{m1:.2f} s (onset within 0.01 s). Every window's NRMSE is at most {nrmse[0]:.3f} (the memoryless "
        f"fit: {nrmse[1]:.3f}), and the lower end of the torque band reads {_span(p5[0], '.2f')} N m (memoryless "
        f"{_span(p5[1], '.2f')}; measured {_span(measured_p5, '.2f')})" in flat
    )
    loop = _load("validate-rig-calibrated-memory-closed-loop")["windows"]
    met = [(w["t0"], w["t1"]) for w in loop if w["closed_loop_ok"]]
    plain_met = sum(w["closed_loop_ok"] for w in _load("validate-rig-calibrated-closed-loop")["windows"])
    assert met == [(4.0, 8.0), (12.0, 16.0), (20.0, 24.0), (24.0, 28.0), (28.0, 32.0)] and plain_met == len(met) + 1
    assert f"meets the closed-loop targets in {len(met)} windows of 9, one fewer than the memoryless fit" in flat

    def sticks(ws: list[dict], side: str) -> str:
        return _span([w[side]["stick_fraction"] for w in ws], ".2f")

    assert all(w["predicted"]["stick_fraction"] > w["measured"]["stick_fraction"] for w in loop[:4])
    assert all(w["predicted"]["stick_fraction"] < w["measured"]["stick_fraction"] for w in loop[-3:])
    assert (
        f"first four windows ({sticks(loop[:4], 'predicted')} against {sticks(loop[:4], 'measured')}) and less in "
        f"the last three ({sticks(loop[-3:], 'predicted')} against {sticks(loop[-3:], 'measured')})" in flat
    )
    swing = _load("validate-rig-calibrated-memory-closed-loop")["whole_record"]["top_speed_swing_error"]
    assert f"Its top-speed swing reads {100 * swing:.0f} % low" in flat
    # the continuation with memory: its stick-slip branch's end, its periods, F2 just below GR-SL
    cont = _load("continuation-rig-calibrated-memory")
    (ss,) = [b for b in cont["branches"] if b["kind"] == "periodic-stick-slip"]
    end = ss["points"][-1]["wob"]
    assert "break-away turned tangential" in ss["stop_reason"] and end == max(p["wob"] for p in ss["points"])
    assert f"run to {end:.0f} N" in flat and f"The end at {end:.0f} N is where" in flat
    assert f"turning tangential, {end:.0f} N at 6 V)" in flat

    def period(wob: float) -> float:
        return min(ss["points"], key=lambda p: abs(p["wob"] - wob))["period_s"]

    assert (f"{period(700):.4f}", f"{period(759):.4f}") == ("0.2287", "0.2684")
    assert "(0.2287 s at 700 N, 0.2684 s at 759 N;" in flat
    points = {s["label"]: s["wob"] for s in cont["special_points"]}
    assert 0 < points["GR-SL"] - points["F2"] < 1  # "F2 a fraction of a newton below it"
    grid = _load("stability-map-rig-calibrated-memory")["grid_check"]
    assert grid["disagreements"] == grid["disagreements_near_curve"]  # "lie along a boundary"
    assert f"The {grid['disagreements']} cells that still disagree" in flat
    # the memoryless continuation: its stable branch's periods, against the rig's regular windows
    plain_cont = _load("continuation-rig-calibrated")
    (ss,) = [b for b in plain_cont["branches"] if b["kind"] == "periodic-stick-slip"]
    stable = [p["period_s"] for p in ss["points"] if p["stable"] and p["wob"] <= 831.2]
    rig = _regular("validate-rig-calibrated", "measured", "period_s")
    assert f"period is {_span(stable, '.2f')} s from F2 to 830 N, against the rig's {_span(rig, '.2f')} s" in flat
    from drill_env.params import preset

    assert f"The record's median WOB, {preset('rig-calibrated').wob:.0f} N, lies below F2" in flat
    rows = _bench("rigid-top")["rigid-top"]["rows"]
    rigid, stiff = rows["rigid top (preset)"]["special_points"], rows["stiff springs"]["special_points"]
    gap = max(abs(rigid[k] - stiff[k]) for k in rigid)
    assert (
        f"the points lie within {gap:.1f} N of the rigid top assembly's: F2 {stiff['F2']:.1f}, GR-SL "
        f"{stiff['GR-SL']:.1f} and H {stiff['H']:.1f} N" in flat
    )


def test_the_16s_pages_long_stick_and_stall_are_the_file():
    """calibration_16s.md: the 36 s record's long stick and the stall inside it, as validate measures them."""
    flat = _flat("docs/calibration_16s.md")
    whole = _load("validate-rig-calibrated-16s-long")["whole_record"]
    (a, b), (sa, _) = whole["long_sticks"]["measured"][0], whole["stalls"]["measured"][0]
    assert f"holds one stick of {b - a:.2f} s (t = {a:.2f}–{b:.2f} s)" in flat
    assert f"a stall that starts {sa - a:.2f} s after the bit sticks" in flat


CALIBRATION_PAGES = ("calibration.md", "calibration_results.md", "calibration_memory.md", "calibration_16s.md")


@pytest.mark.parametrize("page", CALIBRATION_PAGES)
def test_the_calibration_pages_commands_made_their_files(page):
    """Every command of the page that names a result file (``--json results/...``) is the command that made it.

    A file a generated block reads is one of them, so each block's table is its printed command's.
    """

    text = (ROOT / "docs" / page).read_text()
    inline = re.findall(r"`(python -m drill_env [^`]*)`", text)
    commands = [c for c in _page_commands(page) + [" ".join(c.split()) for c in inline] if "--json results/" in c]
    made = {re.search(r"--json (results/[\w.-]+\.json)", c)[1]: c for c in commands}
    for path, command in made.items():
        assert _origin(json.loads((ROOT / path).read_text()))["command"] == command, path
    read = re.findall(r"<!-- generated: [\w-]+ from (.*?) -->", text)
    files = {f for block in read for f in block.split(", ")}
    assert files <= set(made), f"{page}: generated from files no command of the page makes: {files - set(made)}"


def test_the_error_integrals_section_quotes_its_files():
    """agents_benchmark.md's error integrals: every seed at 95 % or more on every tier; the randomised PPO's losses."""
    flat = _flat("docs/agents_benchmark.md")
    assert "every seed holds at least 95 % on every tier, with a network without memory" in flat
    runs = _runs(_load("field-ppo-integral"))
    assert len(runs) == 15 and {r["tier"] for r in runs} == {"window", "mismatch", "drift"}  # 5 seeds x 3 tiers
    assert all(r["success_rate"] >= 0.95 for r in runs)
    robust = _load("field-robust")["summary"]
    randomised = {s["tier"]: s["success_iqm"] for s in robust if "LSTM" not in s["variant"] and s["seeds"] == 5}
    lstm = {s["tier"]: s["success_iqm"] for s in robust if "LSTM" in s["variant"]}
    # "loses episodes on every tier, most on drift, where the recurrent PPO trained the same way keeps them"
    assert len(randomised) == 3 and all(v < 1 for v in randomised.values())
    assert randomised["drift"] == min(randomised.values())
    assert len(lstm) == 3 and all(v == 1 for v in lstm.values())


def test_the_jax_default_route_quotes_each_librarys_lowest_seed():
    """agents_benchmark.md's "PPO on JAX": each library's lowest cell (seed, tier) of the error-integral runs."""

    flat = _flat("docs/agents_benchmark.md")
    lowest = {}
    for name in ("field-ppo-integral", "field-ppo-integral-sbx"):
        low = min(_runs(_load(name)), key=lambda r: r["success_rate"])
        seed = re.search(r"seed (\d+)", low["method"]).group(1)
        if low["success_rate"] == 1.0:
            lowest[name] = "every cell is 100 %"
        else:
            lowest[name] = (
                f"lowest cell is {low['success_rate']:.0%}".replace("%", " %") + f" (seed {seed}, {low['tier']})"
            )
    sb3, jax = lowest["field-ppo-integral"], lowest["field-ppo-integral-sbx"]
    assert f"SB3's {sb3} and {jax.replace('every cell', 'every JAX cell').replace('lowest cell', 'JAX')}" in flat
    sticks = {name: [s for s in _load(name)["summary"] if s["seeds"] == 5] for name in lowest}
    higher = all(
        a["stick_iqm"] > b["stick_iqm"] for a, b in zip(sticks["field-ppo-integral-sbx"], sticks["field-ppo-integral"])
    )
    assert ("The JAX runs' stick time is higher" in flat) is higher


def test_the_off_policy_integrals_sentences_are_their_files():
    """agents_surface.md: SAC with the integrals, its seeds at 95 % or more and at 80 %; their failed episodes."""
    flat = _flat("docs/agents_surface.md")
    window = [r for r in _runs(_load("field-sac-integral")) if r["tier"] == "window"]
    assert len(window) == 5
    held = [i for i, r in enumerate(window) if r["success_rate"] >= 0.95]
    low = [i for i, r in enumerate(window) if r["success_rate"] < 0.95]
    assert all(f"seed {i} " in window[i]["method"] for i in range(5))
    assert held == [0, 2, 3] and low == [1, 4] and {window[i]["success_rate"] for i in low} == {0.8}
    assert "seeds 0, 2 and 3 hold the window at 95 % or more, seeds 1 and 4 at 80 %" in flat
    nominal = {s["tier"]: s for s in _load("field-sac-sbx")["summary"] if s["seeds"] == 5}
    integral = {s["tier"]: s for s in _load("field-sac-integral")["summary"] if s["seeds"] == 5}
    quoted = [_pct(integral[t]["success_iqm"]) for t in ("mismatch", "drift")]
    quoted += [_pct(nominal[t]["success_iqm"]) for t in ("mismatch", "drift")]
    assert "changed tiers (IQM {} and {}, from {} and {} on the nominal model)".format(*quoted) in flat
    errors, top = [], []
    for seed in low:
        episodes = _load(f"evaluate-sac-integral-{seed}-window")
        assert episodes["policy"] == f"runs/sac-integral-{seed}/best_model.zip" and episodes["tier"] == "window"
        assert round(episodes["aggregate"]["success_rate"], 2) == window[seed]["success_rate"]
        failed = [e for e in episodes["per_episode"] if not e["success"]]
        assert all(e["tail_speed_error"] >= 0.0495 and e["stick_time_fraction"] < 0.01 for e in failed)
        errors += [e["tail_speed_error"] for e in failed]
        highest = sorted(e["wob"] for e in episodes["per_episode"])[-3:]
        assert sum(e["wob"] in highest for e in failed) == 3
        top += highest
    lo, hi = round(100 * min(errors)), round(100 * max(errors))
    assert f"faster than the target over the judged tail, {lo}–{hi} % (the tolerance is 5 %), without" in flat
    assert f"three highest WOBs ({min(top) / 1000:.1f}–{max(top) / 1000:.1f} kN)" in flat


def test_the_tqc_and_crossq_integrals_sentences_are_their_files():
    """agents_surface.md: TQC and CrossQ with the integrals against their nominal runs, IQM and worst seeds."""
    flat = _flat("docs/agents_surface.md")

    def iqm(name: str, algo: str) -> dict[str, str]:
        rows = [s for s in _load(name)["summary"] if s["seeds"] == 5 and s["variant"].startswith(algo)]
        return {s["tier"]: _pct(s["success_iqm"]) for s in rows}

    nominal = {a: iqm("field-offpolicy", a) for a in ("TQC", "CROSSQ")}
    integral = {a: iqm("field-offpolicy-integral", a) for a in ("TQC", "CROSSQ")}
    assert (
        f"rise from {nominal['TQC']['mismatch']} and {nominal['TQC']['drift']} (TQC) and "
        f"{nominal['CROSSQ']['mismatch']} and {nominal['CROSSQ']['drift']} (CrossQ) on the nominal model to "
        f"{integral['TQC']['mismatch']} and {integral['TQC']['drift']} (TQC) and "
        f"{integral['CROSSQ']['mismatch']} and {integral['CROSSQ']['drift']} (CrossQ)" in flat
    )
    window: dict[str, dict[int, float]] = {}
    for r in _runs(_load("field-offpolicy-integral")):
        if r["tier"] == "window":
            seed = int(re.search(r"seed (\d+)", r["method"]).group(1))
            window.setdefault(r["method"].split()[0], {})[seed] = r["success_rate"]
    assert min(window["TQC"].values()) >= 0.95 and "TQC holds 95 % or more of the window on every seed" in flat
    (s1, r1), (s2, r2) = sorted(window["CROSSQ"].items(), key=lambda kv: kv[1])[:2]
    assert max(r1, r2) < 0.95  # the two seeds the page names are all that miss 95 %
    assert sorted(window["CROSSQ"].values())[2] >= 0.95
    assert f"CrossQ's window falls to {r1:.0%} on seed {s1} and {r2:.0%} on seed {s2}".replace("%", " %") in flat
    assert f"below its nominal runs' {nominal['CROSSQ']['window']}" in flat
    sac = [r["success_rate"] for r in _runs(_load("field-sac-integral")) if r["tier"] == "window"]
    assert min(sac) < 0.95  # "the one of the three": SAC misses too


def test_the_presets_cross_validation_sentence_is_its_file():
    """free_run_results.md: each fold of the held drive+bit misses one window (0-4, 16-20, 28-32 s); 28-32 s period."""
    flat = _flat("docs/free_run_results.md")
    entry = _load("free-run-saturating-held")["structures"]["drive+bit"]
    missed = [[w["t0"] for w in f["windows"] if not w["ok"]] for f in entry["folds"]]
    assert missed == [[0.0], [16.0], [28.0]]
    (late,) = [w for w in entry["folds"][2]["windows"] if w["t0"] == 28.0]
    assert round(100 * (late["predicted"]["period_s"] / late["measured"]["period_s"] - 1)) == 10
    assert "(the rig's shortest period, which the fit predicts 10 % long)" in flat
    periods = [w["measured"]["period_s"] for f in entry["folds"] for w in f["windows"] if w["t0"] not in (0.0, 16.0)]
    assert late["measured"]["period_s"] == min(periods)


def test_the_setpoint_fed_fold_sentence_is_its_file():
    """free_run_results.md: fed the setpoint and fitted on 12-36 s, drive+bit's stick fractions for 0-12 s."""
    flat = _flat("docs/free_run_results.md")
    first = _load("free-run-saturating-setpoint")["structures"]["drive+bit"]["folds"][0]
    assert first["predict_s"] == [0.0, 12.0]
    predicted = [w["predicted"]["stick_fraction"] for w in first["windows"]]
    measured = [w["measured"]["stick_fraction"] for w in first["windows"]]
    assert (
        f"fitted on 12–36 s it predicts {min(predicted):.2f}–{max(predicted):.2f} for 0–12 s, against the rig's "
        f"{min(measured):.2f}–{max(measured):.2f}" in flat
    )


def test_the_sac_sentence_is_its_file():
    """agents_surface.md: one SAC seed at 95 % or more on the window tier; none holds mismatch or drift."""
    flat = _flat("docs/agents_surface.md")
    runs = _runs(_load("field-sac-sbx"))
    window = [r["success_rate"] for r in runs if r["tier"] == "window"]
    others = [r["success_rate"] for r in runs if r["tier"] != "window"]
    assert len(window) == 5 and sum(x >= 0.95 for x in window) == 1
    assert "One seed reaches the 95 % target on the window tier; the others do not" in flat
    assert len(others) == 10 and max(others) < 0.95
    assert "no seed holds the mismatch or drift tiers" in flat


def test_the_decaying_rate_sac_sentences_are_their_files():
    """agents_surface.md: SAC with the decaying rate, every seed at 95 % or more, IQMs against the constant rate's."""
    flat = _flat("docs/agents_surface.md")
    decay, constant = _load("field-sac-integral-decay"), _load("field-sac-integral")
    window = {int(re.search(r"seed (\d+)", r["method"]).group(1)): r for r in _runs(decay) if r["tier"] == "window"}
    assert sorted(window) == [0, 1, 2, 3, 4] and min(r["success_rate"] for r in window.values()) >= 0.95
    assert all(r["method"].endswith(", final model kept") for r in _runs(decay))
    assert "Every seed holds the window at 95 % or more" in flat
    tiers = ("window", "mismatch", "drift")
    new = {s["tier"]: s["success_iqm"] for s in decay["summary"] if s["seeds"] == 5}
    old = {s["tier"]: _pct(s["success_iqm"]) for s in constant["summary"] if s["seeds"] == 5}
    assert {new[t] for t in tiers} == {1.0} and "the interquartile means are 100 % on all" in flat
    assert "against {}, {} and {} at the constant rate".format(*(old[t] for t in tiers)) in flat
    tqc = _load("field-offpolicy-integral")
    tqc_window = [r["success_rate"] for r in _runs(tqc) if r["tier"] == "window" and r["method"].startswith("TQC")]
    tqc_iqm = {
        s["tier"]: s["success_iqm"] for s in tqc["summary"] if s["seeds"] == 5 and s["variant"].startswith("TQC")
    }
    assert len(tqc_window) == 5 and min(tqc_window) >= 0.95 and min(tqc_iqm["mismatch"], tqc_iqm["drift"]) >= 0.9
    assert min(new["mismatch"], new["drift"]) >= 0.9
    assert "SAC now meets the benchmark's off-policy target (95 % on every seed, 90 % on both changed" in flat
    (seed,) = [s for s, r in window.items() if r["success_rate"] < 1.0]
    assert f"(seed {seed}'s one)" in flat
    episodes = _load(f"evaluate-sac-integral-decay-{seed}-window")
    assert episodes["policy"] == f"runs/sac-integral-decay-{seed}/best_model.zip"
    assert episodes["aggregate"]["success_rate"] == window[seed]["success_rate"]
    (failed,) = [e for e in episodes["per_episode"] if not e["success"]]
    assert failed["wob"] == max(e["wob"] for e in episodes["per_episode"]) and failed["tail_speed_error"] > 0.05
    assert "is the tier's highest WOB again, turned too fast" in flat
