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
import json
import os
import re
import sys
import tempfile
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


def bench_simulator(result: dict[str, Any]) -> list[str]:
    """``bench --suite simulator``'s table (:func:`drill_env.bench.simulator_report_lines`)."""
    _this_checkout()
    from drill_env.bench import simulator_report_lines

    return _markdown(simulator_report_lines(result["simulator"]))


def bench_continuation(result: dict[str, Any]) -> list[str]:
    """``bench --suite continuation``'s diagram against the sweep (``continuation.bench.continuation_report_lines``)."""
    _this_checkout()
    from drill_env.continuation.bench import continuation_report_lines

    return _markdown(continuation_report_lines(result["continuation"]))


def bench_map(result: dict[str, Any]) -> list[str]:
    """The field map against its grid check (:func:`drill_env.continuation.bench.map_report_lines`).

    From ``bench --suite map``'s file, or ``--suite continuation``'s, which runs the map too.
    """
    _this_checkout()
    from drill_env.continuation.bench import map_report_lines

    return _markdown(map_report_lines(result["map"] if "map" in result else result["continuation"]["stability_map"]))


def bench_rig_map(result: dict[str, Any]) -> list[str]:
    """The calibrated rig's map with and without the stall rule (``continuation.bench.rig_map_report_lines``)."""
    _this_checkout()
    from drill_env.continuation.bench import rig_map_report_lines

    return _markdown(rig_map_report_lines(result["rig_map"]))


def bench_envs(result: dict[str, Any]) -> list[str]:
    """``bench --suite envs``'s table (:func:`drill_env.envs.bench.env_report_lines`)."""
    _this_checkout()
    from drill_env.envs.bench import env_report_lines

    return _markdown(env_report_lines(result["envs"]))


def bench_wave(result: dict[str, Any]) -> list[str]:
    """``bench --suite wave``'s table and lines (:func:`drill_env.bench.wave_report_lines`)."""
    _this_checkout()
    from drill_env.bench import wave_report_lines

    return _markdown(wave_report_lines(result["wave"]))


def bench_rigid_top(result: dict[str, Any]) -> list[str]:
    """``bench --suite rigid-top``'s table and ratios (:func:`drill_env.bench.rigid_top_report_lines`)."""
    _this_checkout()
    from drill_env.bench import rigid_top_report_lines

    return _markdown(rigid_top_report_lines(result["rigid-top"]))


def bench_calibration(result: dict[str, Any]) -> list[str]:
    """``bench --suite calibration``'s table (:func:`drill_env.calibration.bench.calibration_report_lines`)."""
    _this_checkout()
    from drill_env.calibration.bench import calibration_report_lines

    return _markdown(calibration_report_lines(result["calibration"]))


def offpolicy_seeds(result: dict[str, Any]) -> list[str]:
    """Every trained run of an ``agents.compare`` file: algorithm, seed, success on each tier, stick time (window)."""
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


GENERATORS: dict[str, Callable[..., list[str]]] = {
    "bench-training": bench_training,
    "bench-simulator": bench_simulator,
    "bench-continuation": bench_continuation,
    "bench-map": bench_map,
    "bench-rig-map": bench_rig_map,
    "bench-envs": bench_envs,
    "bench-wave": bench_wave,
    "bench-rigid-top": bench_rigid_top,
    "bench-calibration": bench_calibration,
    "offpolicy-seeds": offpolicy_seeds,
    "free-run-cv": free_run_cv,
}
"""Each generator: the block's result files' JSON, in the marker's order, to the block's lines."""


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
