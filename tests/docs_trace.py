"""Helpers the docs-trace tests share: a result file, a page's text, and the page's ways of writing figures.

The tests in ``tests/test_docs_traced_*.py`` and ``tests/test_docs_results.py`` check that each figure a
page quotes is what its committed result file (``results/NAME.json``) gives; these are the pieces every
one of them needs.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

__all__ = [
    "ROOT",
    "check",
    "docs_page",
    "given",
    "load_result",
    "pct",
    "root_page",
    "sci",
    "trained_runs",
    "window_label",
]

ROOT = Path(__file__).resolve().parents[1]


def load_result(name: str) -> dict:
    """``results/NAME.json``."""
    return json.loads((ROOT / "results" / f"{name}.json").read_text())


def root_page(path: str) -> str:
    """A page's text (``path`` from the repository's root) with its line breaks and runs of spaces as one space.

    A sentence may wrap anywhere, so the tests look for their text in this form.
    """
    return " ".join((ROOT / path).read_text().split())


def docs_page(page: str) -> str:
    """:func:`root_page` of ``docs/PAGE``."""
    return root_page(f"docs/{page}")


def check(ok: bool, value: Any) -> Any:
    """``value``, if the claim the page's words make of it holds."""
    assert ok, value
    return value


def given(condition: bool, text: str) -> str:
    """``text``, once the claim it makes holds on the file."""
    assert condition, f"the file no longer bears out: {text}"
    return text


def pct(x: float) -> str:
    """A share as the pages write it: ``95 %``."""
    return f"{100 * x:.0f} %"


def sci(x: float, digits: int) -> str:
    """``9.1e-5``, as the pages write it (Python writes ``9.1e-05``)."""
    mantissa, exponent = f"{x:.{digits}e}".split("e")
    return f"{mantissa}e{int(exponent)}"


def window_label(w: dict) -> str:
    """A record window as the pages name it: ``4–8 s``."""
    return f"{w['t0']:.0f}–{w['t1']:.0f} s"


def trained_runs(result: dict, tier: str, prefix: str = "") -> list[dict]:
    """A compare file's trained runs on one tier (their methods starting with ``prefix``), in seed order."""
    return [r for r in result["rows"] if r["tier"] == tier and r["run"] is not None and r["method"].startswith(prefix)]
