"""Which result files are older than the code they measure: for each file of results/, its commit and the commits since.

Run from the repository's root (``python docs/results_age.py``). A file that records the
commit it was made at (``provenance.commit``) is checked against the sources it measures
(``drill_env/`` and ``agents/``, ``train.py``, the configs and the shipped data): every later
commit that touched them is listed, newest first. A commit that changed no result (a
refactoring checked bit for bit) still shows: the list says where to look, not what moved.
Files made before commits were recorded say so.
"""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
MEASURED = ["drill_env", "agents", "train.py", "configs"]
"""What a result measures: the package, the agents, training and its configs (the data live in drill_env/data)."""


def commits_since(commit: str) -> list[str]:
    """One line per commit after ``commit`` that touched :data:`MEASURED`."""
    out = subprocess.run(
        ["git", "-C", str(ROOT), "log", "--format=%h %s", f"{commit}..HEAD", "--", *MEASURED],
        capture_output=True,
        text=True,
        check=True,
    )
    return [line[:110] for line in out.stdout.splitlines()]


def main() -> int:
    """Print each result file's age against the code it measures."""
    for path in sorted((ROOT / "results").glob("*.json")):
        data = json.loads(path.read_text())
        origin = data.get("provenance") or data
        commit = (origin.get("commit") or "").removesuffix("+changes")
        if not commit:
            print(f"{path.name}: version {origin.get('version')}, made before result files recorded a commit")
            continue
        later = commits_since(commit)
        print(f"{path.name}: {commit[:10]}, {len(later)} later commit(s) touched the measured code")
        for line in later:
            print(f"    {line}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
