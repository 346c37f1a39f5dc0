"""The docs' results tables are the committed result files' (results/): a table typed by hand would drift."""

from __future__ import annotations

import json
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _cells(row: str) -> str:
    """A markdown row without its first cell (the method's label, which a page may shorten)."""
    return "|" + row.split("|", 2)[2]


def test_the_wave_tiers_tables_are_the_compare_runs():
    """docs/wave.md's summary and per-seed tables, and docs/results.md's row, from results/wave-compare.json."""
    from agents.compare import summary_table

    result = json.loads((ROOT / "results" / "wave-compare.json").read_text())
    assert result["episodes"] == 20 and result["tiers"] == ["window", "mismatch", "drift"]
    wave, results = ((ROOT / "docs" / name).read_text() for name in ("wave.md", "results.md"))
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
    assert quoted in results
