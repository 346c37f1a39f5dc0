"""The docs site builds strictly (a broken link or anchor fails), its reference is current, no page too long."""

from __future__ import annotations

import importlib.util
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PAGE_LIMIT = 25_000  # bytes: a page longer than this is split by what it is about


def _generator():
    spec = importlib.util.spec_from_file_location("gen_reference", ROOT / "docs" / "gen_reference.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_command_line_reference_is_what_the_parsers_print():
    """docs/reference/cli.md and cli_agents.md are generated: a flag added, renamed or reworded must be regenerated."""
    generated = _generator().pages()
    assert {p.name for p in generated} == {"cli.md", "cli_agents.md"}
    for path, text in generated.items():
        assert path.read_text() == text, f"{path.relative_to(ROOT)} is stale: run python docs/gen_reference.py"


def test_no_docs_page_is_longer_than_the_limit():
    long = {str(p.relative_to(ROOT)): p.stat().st_size for p in (ROOT / "docs").rglob("*.md")}
    assert not {p: n for p, n in long.items() if n > PAGE_LIMIT}


def test_the_docs_site_builds_strictly(tmp_path):
    """``mkdocs build --strict``: every page in the nav, every link and anchor resolved, the API read from the code."""
    done = subprocess.run(
        [str(Path(sys.executable).parent / "mkdocs"), "build", "--strict", "--site-dir", str(tmp_path / "site")],
        cwd=ROOT,
        capture_output=True,
        text=True,
        env={"PATH": "/usr/bin:/bin", "NO_MKDOCS_2_WARNING": "1", "HOME": str(tmp_path)},
        timeout=300,
    )
    problems = [line for line in done.stderr.splitlines() if line.startswith(("WARNING", "ERROR"))]
    assert done.returncode == 0 and not problems, "\n".join(problems) or done.stderr[-2000:]
    assert (tmp_path / "site" / "reference" / "api" / "index.html").read_text().count("doc-heading") > 20
