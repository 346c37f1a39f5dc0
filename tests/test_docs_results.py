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
