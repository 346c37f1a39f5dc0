"""Write the docs' generated tables from the committed result files; ``--check`` lists the blocks that differ.

Run from anywhere (``python docs/gen_tables.py``). A generated block in a page of docs/ or
the README is marked

    <!-- generated: NAME from results/FILE.json -->
    ...
    <!-- /generated -->

and everything between the markers is rewritten from that result file by the generator
``NAME`` (:data:`GENERATORS`), in the format the command that made the file prints where it
prints one. The test command runs ``--check``: a table edited by hand, or a result file
rerun without regenerating its tables, fails it. Pages are written whole through a
temporary file, so an interrupted run leaves every page as it was.
"""

from __future__ import annotations

import argparse
import importlib
import json
import os
import re
import sys
import tempfile
from functools import partial
from pathlib import Path
from typing import Any, Callable

ROOT = Path(__file__).resolve().parents[1]
BLOCK = re.compile(
    r"(?P<open>(?P<indent>[ ]*)<!-- generated: (?P<name>[\w-]+) from "
    r"(?P<file>results/[\w.-]+\.json(?:, results/[\w.-]+\.json)*) -->\n)"
    r"(?P<body>.*?)(?P<close>[ ]*<!-- /generated -->)",
    re.S,
)
"""A generated block, from one result file or several (comma-separated); a block indented (inside a
list item) has its lines indented alike."""


def _this_checkout() -> None:
    """Import the packages of this checkout (not another one an editable install points to)."""
    if str(ROOT) not in sys.path:
        sys.path.insert(0, str(ROOT))


def bench_training(result: dict[str, Any]) -> list[str]:
    """``bench --suite training``'s tables (:func:`agents.bench.training_report_lines`)."""
    _this_checkout()
    from agents.bench import training_report_lines

    return training_report_lines(result["training"])


def rig_tests(result: dict[str, Any]) -> list[str]:
    """``rig-tests``' table of the paper's twelve rig tests on the model (``rig_test_lines``)."""
    _this_checkout()
    from drill_env.dynamics.rig import rig_test_lines

    return rig_test_lines(result["tests"])


def _markdown(lines: list[str]) -> list[str]:
    """A bench's printed lines as a page shows them: the same text, with the blank lines markdown needs.

    A line of text next to a table, or next to another line of text, would run into it
    (a table needs a blank line before it); an indented line (a detail of the line above)
    becomes a list item.
    """
    out: list[str] = []
    for line in lines:
        item = line.startswith("  ") and bool(line.strip())
        if item:
            line = "* " + line.strip()
        if out and out[-1] and line:
            table, before = line.startswith("|"), out[-1].startswith("|")
            if table != before or (not table and not (item and out[-1].startswith("* "))):
                out.append("")
        out.append(line)
    return out


def _suite(module: str, formatter: str, key: str) -> Callable[[dict[str, Any]], list[str]]:
    """The generator of one ``bench`` suite's tables: its file's ``key`` figures through the suite's own formatter.

    The suite prints those same lines (``module.formatter``), so page and command cannot part.
    """

    def generate(result: dict[str, Any]) -> list[str]:
        _this_checkout()
        return _markdown(getattr(importlib.import_module(module), formatter)(result[key]))

    generate.__doc__ = f"``bench``'s ``{key}`` tables (:func:`{module}.{formatter}`)."
    return generate


def bench_map(result: dict[str, Any]) -> list[str]:
    """The field map against its grid check (:func:`drill_env.continuation.bench.map_report_lines`).

    From ``bench --suite map``'s file, or ``--suite continuation``'s, which runs the map too.
    """
    _this_checkout()
    from drill_env.continuation.bench import map_report_lines

    return _markdown(map_report_lines(result["map"] if "map" in result else result["continuation"]["stability_map"]))


def compare_seeds(result: dict[str, Any]) -> list[str]:
    """Every trained run of an ``agents.compare`` file, a row a seed: algorithm, seed, success per tier, stick time."""
    by_run: dict[str, dict[str, dict[str, Any]]] = {}
    for r in result["rows"]:
        if r["run"] is not None:
            by_run.setdefault(r["method"], {})[r["tier"]] = r
    tiers = result["tiers"]
    lines = [
        "| algorithm | seed | " + " | ".join(tiers) + " | stick time (window) |",
        "|---|---|" + "---|" * len(tiers) + "---|",
    ]
    for method, rows in by_run.items():
        algo = "CrossQ" if method.startswith("CROSSQ") else "TQC" if method.startswith("TQC") else method.split()[0]
        seed = re.search(r"seed (\d+)", method)
        cells = " | ".join(f"{rows[t]['success_rate']:.0%}" for t in tiers)
        lines.append(
            f"| {algo} | {seed.group(1) if seed else '-'} | {cells} | {rows['window']['stick_time_fraction']:.4f} |"
        )
    return lines


def free_run_cv(*results: dict[str, Any]) -> list[str]:
    """``free-run``'s cross-validations side by side: one row per structure and file, as its summary lines say.

    Each row names the structure, the replay fit it started from (``--model``) and the WOB
    it was fed; held-out windows met per fold (in the order of the file's blocks) and in
    all, the mean held-out ``log(1 + cost)``, the in-sample windows met, AIC and BIC.
    """
    lines = [
        "| structure | from | WOB | held-out met (per fold) | held-out | mean log(1 + cost) | in sample | AIC | BIC |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for result in results:
        command = result["provenance"]["command"].split()
        start = Path(command[command.index("--model") + 1]).name if "--model" in command else "-"
        for name, e in result["structures"].items():
            ins = e["in_sample"]
            if e["folds"]:
                per_fold = " / ".join(str(f["met"]) for f in e["folds"])
                heldout = f"{e['heldout_met']} of {e['heldout_windows']} | {e['heldout_cost']:.3f}"
            else:  # the whole-record fit alone (--folds 0)
                per_fold, heldout = "– (whole record only)", "– | –"
            lines.append(
                f"| `{name}` | `{start}` | {result['wob']} | {per_fold} | {heldout} "
                f"| {ins['met']} of {len(ins['windows'])} | {ins['aic']:.1f} | {ins['bic']:.1f} |"
            )
    return lines


def _compare_parts(results: tuple[dict[str, Any], ...]) -> tuple[list[str], list[dict], list[dict], set[str]]:
    """Several ``agents.compare`` files as one: their tiers, rows and summary, and the baselines' variant names.

    The baselines appear once, from the first file; the trained runs of every file follow in the
    files' order. A baseline that differs between two files in a metric both hold (other
    episodes, another version) stops the table: its row could be either file's.
    """
    tiers = list(dict.fromkeys(t for r in results for t in r["tiers"]))
    baselines = {r["variant"] for res in results for r in res["rows"] if r["run"] is None}
    first: dict[tuple[str, str], dict] = {}
    rows: list[dict] = []
    summary: list[dict] = []
    for res in results:
        for r in res["rows"]:
            if r["run"] is None:
                key = (r["tier"], r["method"])
                if key in first:
                    # the metrics both files hold (a later version may add some): a row the same in all
                    shared = first[key].keys() & r.keys()
                    if any(first[key][k] != r[k] for k in shared):
                        raise ValueError(f"baseline {r['method']!r} ({r['tier']}) differs between the files")
                    continue
                first[key] = r
            rows.append(r)
        seen = {(s["tier"], s["variant"]) for s in summary}
        summary += [s for s in res["summary"] if (s["tier"], s["variant"]) not in seen]
    # agents.compare lists the baselines before the runs; so does the merged table
    rows = [r for r in rows if r["run"] is None] + [r for r in rows if r["run"] is not None]
    summary = [s for s in summary if s["variant"] in baselines] + [s for s in summary if s["variant"] not in baselines]
    return tiers, rows, summary, baselines


def _best_baselines(rows: list[dict], baselines: set[str], tier: str) -> set[str]:
    """The baselines with the tier's highest success rate (every one of them, where several share it)."""
    scores = {r["variant"]: r["success_rate"] for r in rows if r["tier"] == tier and r["variant"] in baselines}
    top = max(scores.values(), default=None)
    return {v for v, s in scores.items() if s == top}


def compare_table(*results: dict[str, Any], best: bool = False) -> list[str]:
    """``agents.compare``'s table of each tier (:func:`agents.compare.table`), from one file or several.

    Every row, as the command prints it; with ``best``, the trained runs beside only the
    baselines with the tier's best success. A file of several tiers gets the command's
    ``### tier:`` heading before each tier's table.
    """
    _this_checkout()
    from agents.compare import table

    tiers, rows, _, baselines = _compare_parts(results)
    lines: list[str] = []
    for tier in tiers:
        keep = _best_baselines(rows, baselines, tier) if best else baselines
        shown = [r for r in rows if r["tier"] == tier and (r["variant"] in keep or r["run"] is not None)]
        if len(tiers) > 1:
            lines += [*([""] if lines else []), f"### tier: {tier}", ""]
        lines += table(shown).splitlines()
    return lines


def compare_summary(*results: dict[str, Any], best: bool = False) -> list[str]:
    """``agents.compare``'s seed statistics (:func:`agents.compare.summary_table`), from one file or several.

    One row per variant: IQM [95 % interval] of success and stick time on every tier; a
    baseline's row is its one run. With ``best``, every trained variant beside only the
    baselines with the best success on some tier.
    """
    _this_checkout()
    from agents.compare import summary_table

    tiers, rows, summary, baselines = _compare_parts(results)
    keep = set().union(*(_best_baselines(rows, baselines, t) for t in tiers)) if best else baselines
    return summary_table([s for s in summary if s["variant"] in keep or s["variant"] not in baselines]).splitlines()


def calibrate_report(result: dict[str, Any]) -> list[str]:
    """``calibrate``'s printed report (its progress lines left out), fenced: :func:`calibration_lines`."""
    _this_checkout()
    from drill_env.calibration.calibrate import calibration_lines

    return ["```", *calibration_lines(result), "```"]


VALIDATE_SUMMARY = ("stall margin (", "closed loop (")
"""The lines of ``validate``'s report that sum a closed-loop run up: its stall margin and its windows met."""
VALIDATE_STALLS = ("stalls of ",)
"""The lines of ``validate``'s report that list the stalls, measured and predicted."""


def _picked(
    results: tuple[dict[str, Any], ...],
    report: Callable[[dict[str, Any]], list[str]],
    keep: Callable[[str], bool],
    fence: str = "```",
) -> list[str]:
    """The lines of each file's ``report`` (its command's own formatter) that ``keep`` takes, fenced, in file order.

    A page shows what its command printed, each file's lines in the report's order.
    """
    return [fence, *(line for result in results for line in report(result) if keep(line)), "```"]


def _validate_lines(results: tuple[dict[str, Any], ...], prefixes: tuple[str, ...]) -> list[str]:
    """Each ``validate --json`` file's report lines that start with one of ``prefixes`` (:func:`_picked`)."""
    _this_checkout()
    from drill_env.calibration.validation_report import validation_lines

    return _picked(results, validation_lines, lambda line: line.startswith(prefixes), "```text")


def validate_summary(*results: dict[str, Any]) -> list[str]:
    """``validate``'s summary of each closed-loop run: its stall margin and windows met (:data:`VALIDATE_SUMMARY`)."""
    return _validate_lines(results, VALIDATE_SUMMARY)


def validate_stalls(*results: dict[str, Any]) -> list[str]:
    """As :func:`validate_summary`, each file's stalls measured and predicted first (:data:`VALIDATE_STALLS`)."""
    return _validate_lines(results, VALIDATE_STALLS + VALIDATE_SUMMARY)


def _validate_windows(result: dict[str, Any], wob: bool) -> list[str]:
    """One ``validate --json``'s window table, its long sticks and stalls, (``wob``) its WOB table, its closed loop.

    The lines are :func:`~drill_env.calibration.validation_report.validation_lines`', in the report's
    order; the break-away, stall-margin and drive-line reports are left out.
    """
    _this_checkout()
    from drill_env.calibration.validation_report import validation_lines

    lines = validation_lines(result)
    end = next(i for i, line in enumerate(lines) if line.startswith("(measured/predicted"))
    keep = lines[: end + 1] + [line for line in lines[end + 1 :] if line.startswith(("sticks of ", "stalls of "))]
    if wob:  # from its heading to its fit of the WOB on the torque
        a = next(i for i, line in enumerate(lines) if line.startswith("the record's WOB"))
        b = next(i for i, line in enumerate(lines) if line.startswith("WOB on torque"))
        keep += lines[a : b + 1]
    return keep + [line for line in lines if line.startswith("closed loop (")]


def validate_windows(*results: dict[str, Any], wob: bool = False) -> list[str]:
    """``validate``'s per-window report of each file, fenced, the files in order (:func:`_validate_windows`)."""
    return ["```", *(line for result in results for line in _validate_windows(result, wob)), "```"]


MAP_SUMMARY = ("region ", "grid check ")
"""The lines of ``stability-map``'s report that give its regions and its grid check (beside its line checks)."""


def stability_map_summary(*results: dict[str, Any]) -> list[str]:
    """``stability-map``'s regions, line checks and grid check of each file, fenced (:func:`map_lines`).

    The curves' lengths, the special points in the plane, the warnings and the time are left out.
    """
    _this_checkout()
    from drill_env.continuation.stability_map import map_lines

    return _picked(results, map_lines, lambda line: line.startswith(MAP_SUMMARY) or " crosses " in line)


def calibrate_held(*results: dict[str, Any]) -> list[str]:
    """``calibrate --json`` replay fits side by side, one row a file: the bit's inertia, the replay cost, the step.

    The inertia is the one held (``--hold J_b=...``) or, where the fit moved it, the fitted value;
    the cost is the selected law's, the step the saved model's (the one its fastest mode needs).
    """
    lines = ["| `J_b` (kg m^2) | replay cost | simulator step (s) |", "|---|---|---|"]
    for result in results:
        (law,) = [law for law in result["laws"] if law["selected"]]
        model = result["model"]
        held = "J_b" in model["held"]
        jb = model["held"]["J_b"] if held else model["parameters"]["J_b"]
        step = model["parameters"]["time_step"]
        lines.append(f"| {_sci(jb)}{'' if held else ' (fitted)'} | {law['cost']:.4f} | {_sci(step)} |")
    return lines


def _sci(x: float) -> str:
    """A small positive number as the commands take it: two digits, ``3.1e-4``, ``1e-3``."""
    mantissa, exponent = f"{x:.1e}".split("e")
    return f"{float(mantissa):g}e{int(exponent)}"


def free_run_posterior(result: dict[str, Any]) -> list[str]:
    """``free-run --samples ... --json``'s posterior: each field's median and 90 % interval, the sampler's figures."""
    post = result["posterior"]
    lines = ["| field | median | 90 % interval | unit |", "|---|---|---|---|"]
    for name, q in post["parameters"].items():
        lines.append(f"| `{name}` | {q['median']:.3g} | {q['q05']:.3g}–{q['q95']:.3g} | {q['unit']} |")
    tau = post["autocorrelation_steps"]
    lines += [
        "",
        f"{post['walkers']} walkers by {post['steps']} steps, {post['n_draws']} draws kept; acceptance "
        f"{post['acceptance_fraction']:.2f}, autocorrelation {min(tau):.0f}–{max(tau):.0f} steps, about "
        f"{post['effective_draws']:.0f} independent draws; at their bounds: "
        + (", ".join(f"`{n}`" for n in post["at_bound"]) or "none")
        + f"; the draws' shared step {post['time_step_s']:g} s.",
    ]
    return lines


HELD_OUT_TARGETS = {"period_s": 0.05, "stick_fraction": 0.03, "bit_speed_p99": 0.05, "tob_p5": 0.10, "tob_p95": 0.10}
"""The issue's targets the held-out table bolds against: tighter than ``calibrate``'s own on the bit-speed p99
(10 %) and, below, the NRMSE (0.2), so the table shows how far the fit is from what was asked."""
HELD_OUT_NRMSE = 0.15


def calibrate_heldout(result: dict[str, Any]) -> list[str]:
    """A ``calibrate --json`` file's held-out windows: each block predicted by the fit on the rest of the record.

    One row per window of each block of ``cross_validation``: the error of each target measure
    (relative in %, the stick fraction absolute), the bit-speed NRMSE and the longest stick measured /
    predicted (s); bold where :data:`HELD_OUT_TARGETS` / :data:`HELD_OUT_NRMSE` are missed, and a
    bold dash where one side has no value (a window the prediction sticks too little in to have a period).
    """
    keys = ("period_s", "stick_fraction", "bit_speed_p99", "tob_p5", "tob_p95")
    lines = [
        "| block | window | period (5 %) | stick fraction (0.03) | bit-speed p99 (5 %) | torque p5 (10 %) "
        "| torque p95 (10 %) | NRMSE | longest stick |",
        "|---|---|---|---|---|---|---|---|---|",
    ]

    def bold(text: str, missed: bool) -> str:
        return f"**{text}**" if missed else text

    for fold in result["cross_validation"]:
        a, b = fold["predict_s"]
        for w in fold["windows"]:
            cells = []
            for key in keys:
                e = w["errors"][key]
                if e["error"] is None:  # measured or predicted has no value: missed unless both lack one
                    cells.append(bold("–", not e["ok"]))
                else:
                    text = f"{e['error']:.3f}" if e["kind"] == "absolute" else f"{100 * e['error']:.1f} %"
                    cells.append(bold(text, e["error"] > HELD_OUT_TARGETS[key]))
            n = w["bit_speed_nrmse"]
            cells.append("–" if n is None else bold(f"{n:.3f}", n > HELD_OUT_NRMSE))
            sticks = [w[side]["longest_stick_s"] for side in ("measured", "predicted")]
            cells.append(" / ".join("–" if s is None else f"{s:.2f}" for s in sticks))
            lines.append(f"| {a:g}–{b:g} s | {w['t0']:g}–{w['t1']:g} s | " + " | ".join(cells) + " |")
    return lines


def continuation_report(result: dict[str, Any]) -> list[str]:
    """``continuation``'s printed report, fenced: :func:`drill_env.continuation.diagram.diagram_lines`."""
    _this_checkout()
    from drill_env.continuation.diagram import diagram_lines

    return ["```", *diagram_lines(result), "```"]


SPECIAL_POINTS = {
    "BEB": "the slip equilibria reach bit speed 0 and meet the permanent-sticking branch; the unstable stick–slip "
    "cycles are born here",
    "GR-SL": "grazing–sliding: the stable stick–slip cycles lose their stick phase and meet the unstable cycles "
    "without sticking (period {period:.2f} s)",
    "H": "{kind} Hopf (first Lyapunov coefficient {sign} 0): constant rotation loses stability",
    "F1": "fold of the equilibria",
    "F2": "fold of the stick–slip cycles (stable meets unstable)",
}
"""What happens at each special point of the field diagram (the period: the first file's)."""


DRIVES = {"torque": "torque drive", "dc_motor": "DC drive"}
"""A model's drive as the tables name it."""


def continuation_points(*results: dict[str, Any]) -> list[str]:
    """The special points of ``continuation`` files side by side, one column a file (the first file's order).

    Each file's drive names its column (``torque drive``, ``DC drive``).
    """
    par = results[0]["parameter"]
    heads = " | ".join(f"{par.upper()} (N), {DRIVES[r['model']['drive']]}" for r in results)
    lines = [f"| point | {heads} | what happens |", "|---" * (len(results) + 2) + "|"]
    for s in results[0]["special_points"]:
        cells = []
        for r in results:
            (value,) = [t[par] for t in r["special_points"] if t["label"] == s["label"]]
            cells.append(f"{value:,.2f}".replace(",", " "))
        sub = s.get("subcritical", True)
        what = SPECIAL_POINTS[s["label"]].format(
            period=s["period_s"] or 0.0, kind="subcritical" if sub else "supercritical", sign=">" if sub else "<"
        )
        lines.append(f"| {s['label']} | " + " | ".join(cells) + f" | {what} |")
    return lines


def stability_map_check(*results: dict[str, Any]) -> list[str]:
    """The grid checks of ``stability-map --check`` files: one row a map, named by its model, drive and axes."""
    lines = ["| map | grid | agreement |", "|---|---|---|"]
    for r in results:
        g = r["grid_check"]
        label = f"`{r['model']['name']}`, {DRIVES[r['model']['drive']]}: {r['y']['name']} against {r['x']['name']}"
        agree = (
            f"{100 * g['agreement']:.2f} % of cells ({g['disagreements']} disagree, "
            f"{g['disagreements_near_curve']} of them within one cell of a curve)"
        )
        lines.append(f"| {label} | {g['n']} x {g['n']} | {agree} |")
    return lines


STEADY_SSI = 0.01
"""A run whose bit speed swings less than this stick-slip index (swing over twice the mean) is steady."""


def wave_controllers(*results: dict[str, Any]) -> list[str]:
    """``simulate --well ... --json`` runs as a table: one row a well and setpoint, one column a controller.

    Each cell: the stick fraction over the measured window and the bit speed's range, or the
    speed it settles at when the run is steady (SSI below :data:`STEADY_SSI`). Rows and
    columns come in the order of the files.
    """
    rows: dict[str, dict[str, dict[str, Any]]] = {}
    controllers: list[str] = []
    for r in results:
        label = f"Well {r['well'].split('-', 1)[1].upper()}, {r['rpm']:g} rpm"
        rows.setdefault(label, {})[r["controller"]] = r
        if r["controller"] not in controllers:
            controllers.append(r["controller"])
    lines = ["| well, setpoint | " + " | ".join(controllers) + " |", "|---" * (len(controllers) + 1) + "|"]
    for label, runs in rows.items():
        cells = []
        for c in controllers:
            r = runs[c]
            stick = "0" if r["stick_fraction"] == 0 else f"{r['stick_fraction']:.2f}"
            lo, hi = r["bit_speed_min"], r["bit_speed_max"]
            motion = f"steady at {0.5 * (lo + hi):.2f}" if r["ssi"] < STEADY_SSI else f"bit {lo:.1f} to {hi:.1f}"
            cells.append(f"stick {stick}, {motion}")
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    return lines


GENERATORS: dict[str, Callable[..., list[str]]] = {
    "bench-training": bench_training,
    "bench-simulator": _suite("drill_env.bench", "simulator_report_lines", "simulator"),
    "bench-continuation": _suite("drill_env.continuation.bench", "continuation_report_lines", "continuation"),
    "bench-map": bench_map,
    "bench-rig-map": _suite("drill_env.continuation.bench", "rig_map_report_lines", "rig_map"),
    "bench-envs": _suite("drill_env.envs.bench", "env_report_lines", "envs"),
    "bench-wave": _suite("drill_env.bench", "wave_report_lines", "wave"),
    "bench-rigid-top": _suite("drill_env.bench", "rigid_top_report_lines", "rigid-top"),
    "bench-calibration": _suite("drill_env.calibration.bench", "calibration_report_lines", "calibration"),
    "compare-seeds": compare_seeds,
    "free-run-cv": free_run_cv,
    "free-run-posterior": free_run_posterior,
    "rig-tests": rig_tests,
    "compare-table": compare_table,
    "compare-table-best": partial(compare_table, best=True),
    "compare-summary": compare_summary,
    "compare-summary-best": partial(compare_summary, best=True),
    "calibrate-report": calibrate_report,
    "calibrate-heldout": calibrate_heldout,
    "calibrate-held": calibrate_held,
    "validate-summary": validate_summary,
    "validate-stalls": validate_stalls,
    "validate-windows": validate_windows,
    "validate-windows-wob": partial(validate_windows, wob=True),
    "continuation-report": continuation_report,
    "continuation-points": continuation_points,
    "stability-map-check": stability_map_check,
    "stability-map-summary": stability_map_summary,
    "wave-controllers": wave_controllers,
}
"""Each generator: the block's result files' JSON, in the marker's order, to the block's lines. The
``compare-*`` names are one layout each of ``agents.compare``'s two tables: ``-table`` its per-tier
rows, ``-summary`` its seed statistics; ``-best`` keeps of the baselines only the best on success."""


def pages() -> list[Path]:
    """The pages that may hold generated blocks: the README and every page of docs/."""
    return [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]


def regenerate(text: str, where: str = "page") -> tuple[str, list[str]]:
    """``text`` with every generated block rewritten, and the names of the blocks that changed."""
    changed: list[str] = []

    def write(m: re.Match[str]) -> str:
        name, file = m["name"], m["file"]
        if name not in GENERATORS:
            raise ValueError(f"{where}: generated block {name!r} is not known: one of {', '.join(GENERATORS)}")
        results = []
        for one in file.split(", "):
            path = ROOT / one
            if not path.is_file():
                raise ValueError(f"{where}: generated block {name!r} reads {one}, which does not exist")
            results.append(json.loads(path.read_text()))
        lines = GENERATORS[name](*results)
        body = "".join((m["indent"] + line if line else "") + "\n" for line in lines)
        if body != m["body"]:
            changed.append(f"{where}: {name} from {file}")
        return m["open"] + body + m["close"]

    return BLOCK.sub(write, text), changed


def _write_atomic(path: Path, text: str) -> None:
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w") as f:
            f.write(text)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def main(argv: list[str] | None = None) -> int:
    """Rewrite every page's generated blocks (or, with ``--check``, list the ones that differ and return 1)."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="change nothing; exit 1 if a block differs from its result")
    args = ap.parse_args(argv)
    stale: list[str] = []
    for page in pages():
        text = page.read_text()
        new, changed = regenerate(text, str(page.relative_to(ROOT)))
        stale += changed
        if changed and not args.check:
            _write_atomic(page, new)
    for line in stale:
        print(("differs: " if args.check else "rewrote: ") + line)
    return 1 if args.check and stale else 0


if __name__ == "__main__":
    raise SystemExit(main())
