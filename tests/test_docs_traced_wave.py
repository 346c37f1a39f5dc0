"""The figures and findings of wave.md, wave_control.md, continuation.md and stability_map.md, from results/.

One row a figure (or one clause's figures from the same files): the page, the result files it
comes from, a function of those files that gives the values, and the text the values make.
Where a sentence states a finding without a number (which controllers remove the cycle, which
way the sticks change), the function picks the words from the files, so a changed file or a
reworded page fails.
"""

from __future__ import annotations

import importlib.util
import math
from collections.abc import Callable
from dataclasses import dataclass

import pytest

from tests.docs_trace import ROOT
from tests.docs_trace import docs_page as _flat
from tests.docs_trace import load_result as _load

_spec = importlib.util.spec_from_file_location("gen_tables", ROOT / "docs" / "gen_tables.py")
gen_tables = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(gen_tables)

TIERS = ("window", "mismatch", "drift")


@dataclass(frozen=True)
class Figure:
    page: str
    files: tuple[str, ...]  # results/NAME.json, passed to `values` in this order
    values: Callable[..., dict]
    text: str  # formatted with `values`' dict

    @property
    def id(self) -> str:
        return f"{self.page}:{self.text[:40]}"


# --- wave.md: the simulate runs (results/wave-sim-WELL-RPM-CONTROLLER[-wob].json) ---

WELLS = ("well-a", "well-c")


def _sim(well: str, rpm: int, controller: str, on_bottom: bool = False) -> str:
    return f"wave-sim-{well}-{rpm}-{controller}" + ("-wob" if on_bottom else "")


def _stiff_pi(*runs: dict) -> dict:
    """Which wells the stiff PI keeps sticking at 40 rpm, their character there, and whether both run steady at 60."""
    at40, at60 = runs[:2], runs[2:]
    cycling = [r for r in at40 if r["stick_fraction"] > 0]
    steady = [r for r in at60 if r["stick_fraction"] == 0 and r["ssi"] < gen_tables.STEADY_SSI]
    return {
        "cycling": "on both wells" if len(cycling) == 2 else "on one well",
        "character": "both are" if {r["character"] for r in at40} == {"stick-dominated"} else "not both are",
        "steady": "holds both steady" if len(steady) == 2 else "does not hold both steady",
    }


def _removers(stiff: dict, *others: dict) -> list[str]:
    """The drives (as the files name them) that take the stiff PI's stick-slip away: no stick where it sticks."""
    assert stiff["controller"] == "stiff PI" and stiff["stick_fraction"] > 0
    return [r["controller"] for r in others if r["stick_fraction"] == 0]


def _which(names: list[str], plural: str, singular: str) -> str:
    """'SoftTorque and Z-Torque both remove', 'only Z-Torque removes', 'neither removes'."""
    if len(names) == 2:
        return " and ".join(names) + f" both {plural}"
    return f"only {names[0]} {singular}" if names else f"neither {singular}"


def _well_a(stiff_off: dict, soft_off: dict, z_off: dict, stiff_on: dict, soft_on: dict, z_on: dict) -> dict:
    """Well A at 40 rpm: the drives that remove the stiff PI's stick-slip off bottom, and on bottom."""
    off, on = _removers(stiff_off, soft_off, z_off), _removers(stiff_on, soft_on, z_on)
    return {"off": _which(off, "remove", "removes"), "on": _which(on, "do", "does")}


def _well_c(stiff_off: dict, soft_off: dict, z_off: dict, stiff_on: dict, soft_on: dict, z_on: dict) -> dict:
    """Well C at 40 rpm, off and on bottom: neither drive removes the sticks; which way each changes them."""
    pairs = ((stiff_off, soft_off, z_off), (stiff_on, soft_on, z_on))
    removed = [r for _, *others in pairs for r in others if r["stick_fraction"] == 0]
    soft = {"shortens" if s["stick_fraction"] < st["stick_fraction"] else "lengthens" for st, s, _ in pairs}
    z = {"longer" if zt["stick_fraction"] > st["stick_fraction"] else "shorter" for st, _, zt in pairs}
    return {
        "neither": "neither is enough" if not removed else "one is enough",
        "soft": " or ".join(sorted(soft)),
        "z": " or ".join(sorted(z)),
    }


WELL_A_40 = tuple(_sim("well-a", 40, c, b) for b in (False, True) for c in ("stiff", "soft-torque", "z-torque"))
WELL_C_40 = tuple(_sim("well-c", 40, c, b) for b in (False, True) for c in ("stiff", "soft-torque", "z-torque"))


# --- the compare runs (results/wave-compare*.json) ---


def _by_variant(result: dict) -> tuple[dict[str, dict], dict[str, dict]]:
    """PPO's (the five-seed variant's) and Z-Torque's summaries, per tier."""
    ppo = {s["tier"]: s for s in result["summary"] if s["seeds"] == 5}
    z = {s["tier"]: s for s in result["summary"] if s["variant"] == "z-torque"}
    assert set(ppo) == set(z) == set(TIERS)
    return ppo, z


def _pcts(by_tier: dict[str, dict], key: str = "success_iqm") -> str:
    return " / ".join(f"{100 * by_tier[t][key]:.0f}" for t in TIERS)


def _well_c_against_z(result: dict) -> dict:
    ppo, z = _by_variant(result)
    beats = all(ppo[t]["success_iqm"] > z[t]["success_iqm"] for t in TIERS)
    return {"does": "does" if beats else "does not", "ppo": _pcts(ppo), "z": _pcts(z)}


def _worst_seed(result: dict) -> dict:
    """The seed with the lowest window success, the tiers where it is below Z-Torque, and its stick time."""
    ppo, z = _by_variant(result)
    worst = min(range(5), key=lambda i: ppo["window"]["per_seed_success"][i])
    below = [t for t in TIERS if ppo[t]["per_seed_success"][worst] < z[t]["success_iqm"]]
    sticks_less = all(ppo[t]["per_seed_stick"][worst] < z[t]["stick_iqm"] for t in TIERS)
    return {
        "seed": worst,
        "every": "on every tier" if below == list(TIERS) else "on " + ", ".join(below),
        "rest": "on mismatch and drift" if below == list(TIERS) else "not on " + ", ".join(set(TIERS) - set(below)),
        "ppo": f"{100 * ppo['window']['per_seed_success'][worst]:.0f}",
        "z": f"{100 * z['window']['success_iqm']:.0f}",
        "sticks": "though it still sticks less" if sticks_less else "and it sticks more",
    }


def _above_z(result: dict) -> dict:
    ppo, z = _by_variant(result)
    iqm = all(ppo[t]["success_iqm"] > z[t]["success_iqm"] for t in TIERS)
    stick = all(max(ppo[t]["per_seed_stick"]) < z[t]["stick_iqm"] for t in TIERS)
    lower = all(ppo[t]["success_ci"][0] < z[t]["success_iqm"] for t in TIERS)
    return {
        "iqm": "above" if iqm else "not above",
        "stick": "lower on every tier and on every seed" if stick else "not lower everywhere",
        "reach": "reach below" if lower else "do not all reach below",
    }


def _well_c_sticks(result: dict) -> dict:
    """Well C: PPO's stick time against Z-Torque's and the two PIs'; how often the two PIs succeed."""
    ppo, z = _by_variant(result)
    pis = [s for s in result["summary"] if s["variant"] in ("stiff-pi", "soft-torque")]
    less_than_z = all(ppo[t]["stick_iqm"] < z[t]["stick_iqm"] for t in TIERS)
    more_than_pis = all(ppo[s["tier"]]["stick_iqm"] > s["stick_iqm"] for s in pis)
    return {
        "z": "less" if less_than_z else "more",
        "pis": "more" if more_than_pis else "less",
        "hardly": "hardly ever succeed" if max(s["success_iqm"] for s in pis) <= 0.05 else "succeed",
    }


# --- the bench runs ---


def _batch(result: dict) -> dict:
    rows = result["wave"]["rows"]
    one = rows["Well A, 10 m cells, stick-slip (one core)"]["real_time_factor"]
    (batch,) = (v["real_time_factor"] for k, v in rows.items() if k.startswith("64 wells"))
    return {"met": "met" if batch / one >= 4 else "not met", "ratio": f"{batch / one:.1f}", "one": f"{one:,.0f}"}


def _stall_rule(result: dict) -> dict:
    rig = result["rig_map"]
    rows = rig["rows"]
    assert rig["speedup"] == pytest.approx(
        rows["without the stall rule"]["map_s"] / rows["stall rule (default)"]["map_s"]
    )
    return {"speedup": f"{rig['speedup']:.2f}", "regions": "the same" if rig["region_difference"] == 0 else "other"}


# --- the field stability map (results/stability-map-field.json) ---


def _subcritical(result: dict) -> dict:
    (hopf,) = (c for c in result["curves"] if c["label"] == "H")
    l1 = [p["lyapunov_coefficient"] for p in hopf["points"]]
    assert len(l1) == hopf["n_points"] > 0
    sub = all(x > 0 for x in l1) and all(p["subcritical"] for p in hopf["points"])
    return {"sign": "> 0" if sub else "changes sign", "all": "subcritical all along" if sub else "not subcritical"}


def _line_check(result: dict) -> dict:
    worst = max(abs(c["difference"]) for c in result["line_check"])
    return {"bound": f"1e{math.ceil(math.log10(worst))}"}


def _crossing(a: str, b: str, digits: int) -> Callable[[dict], dict]:
    def values(result: dict) -> dict:
        (y,) = (c["y"] for c in result["special_points"] if c["label"] == "crossing" and c["curves"] == [a, b])
        return {"y": f"{y / 1000:.{digits}f}"}

    return values


FIGURES = [
    # wave.md
    Figure(
        "wave.md",
        ("wave-sim-well-a-60-stiff",),
        lambda r: {"hz": f"{r['first_mode_hz']:.3f}"},
        "drill_env's closed form gives {hz} Hz for this well with steel's 79.3 GPa, which is what ships.",
    ),
    Figure(
        "wave.md",
        tuple(_sim(w, r, "stiff") for r in (40, 60) for w in WELLS),
        _stiff_pi,
        "**The stiff PI** sustains the off-bottom limit cycle at 40 rpm {cycling}, where {character} "
        "stick-dominated, and {steady} at 60 rpm.",
    ),
    Figure(
        "wave.md",
        WELL_A_40,
        _well_a,
        "**On Well A,** {off} it off bottom. On bottom, where the bit's own velocity weakening also drives "
        "stick-slip, {on}.",
    ),
    Figure(
        "wave.md",
        WELL_C_40,
        _well_c,
        "**On the stick-dominated Well C,** at 40 rpm {neither}: * SoftTorque {soft} the sticks. "
        "* Z-Torque makes them {z}.",
    ),
    Figure(
        "wave.md",
        ("wave-compare-well-c",),
        _well_c_against_z,
        "PPO that beats Z-Torque on Well C (the Well A config {does}: {ppo} % against {z} %)",
    ),
    Figure("wave.md", ("wave-compare",), _worst_seed, "a worst seed above Z-Torque: seed {seed} is below it {every};"),
    Figure(
        "wave.md",
        ("bench-wave",),
        _batch,
        "the batch's 4x target, {met}: in the committed bench run 64 wells make {ratio}x one well's rate, "
        "and one well runs at {one}x real time on one core",
    ),
    # wave_control.md
    Figure(
        "wave_control.md",
        ("wave-compare",),
        _above_z,
        "**PPO's IQM is {iqm} Z-Torque's on every tier**, and its stick time is {stick}. "
        "The intervals' lower ends {reach} Z-Torque on every tier.",
    ),
    Figure(
        "wave_control.md",
        ("wave-compare",),
        _worst_seed,
        "**Seed {seed} is the worst**: below Z-Torque on the window tier ({ppo} % against {z} %) and {rest}, {sticks}.",
    ),
    Figure(
        "wave_control.md",
        ("wave-compare-well-c",),
        _well_c_against_z,
        "PPO succeeds in {ppo} % of the episodes, against Z-Torque's {z} %.",
    ),
    Figure(
        "wave_control.md",
        ("wave-compare-well-c",),
        _well_c_sticks,
        "It sticks {z} than Z-Torque, but {pis} than the stiff PI and SoftTorque, which stick least here and {hardly}.",
    ),
    # continuation.md
    Figure(
        "continuation.md",
        ("bench-continuation",),
        _stall_rule,
        "in the committed run the map is {speedup}x faster with the rule, with {regions} regions.",
    ),
    # stability_map.md
    Figure(
        "stability_map.md",
        ("stability-map-field",),
        _subcritical,
        "(on the field map `l1 {sign}` everywhere: the Hopf is {all}).",
    ),
    Figure(
        "stability_map.md",
        ("stability-map-field",),
        lambda r: {"settle": f"{r['grid_check']['settle_s']:.0f}"},
        "for a hundred of the slowest torsional periods ({settle} s on the field string)",
    ),
    Figure(
        "stability_map.md",
        ("stability-map-field",),
        _line_check,
        "(the command prints each difference; on the field map they are at most {bound} N)",
    ),
    Figure("stability_map.md", ("stability-map-field",), _crossing("BEB", "GR-SL", 1), "BEB and GR-SL near {y} kN m"),
    Figure("stability_map.md", ("stability-map-field",), _crossing("F1", "F2", 2), "F1 and F2 near {y} kN m"),
    Figure("stability_map.md", ("stability-map-field",), _crossing("H", "F2", 1), "and H and F2 near {y} kN m."),
]


@pytest.mark.parametrize("figure", FIGURES, ids=[f.id for f in FIGURES])
def test_the_pages_figure_is_its_result_files(figure):
    results = [_load(name) for name in figure.files]
    text = " ".join(figure.text.format(**figure.values(*results)).split())
    assert text in _flat(figure.page), text
