"""The docs' generated tables: each is its result file's, as docs/gen_tables.py writes it."""

import importlib.util
import json
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("gen_tables", ROOT / "docs" / "gen_tables.py")
gen_tables = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(gen_tables)


def test_every_generated_block_is_its_result_file(capsys):
    # a hand edit of a generated table, or a result rerun without regenerating, fails here:
    # run `python docs/gen_tables.py` to write the tables from the result files
    assert gen_tables.main(["--check"]) == 0, capsys.readouterr().out


def test_every_generator_writes_a_block_somewhere():
    used = {m["name"] for page in gen_tables.pages() for m in gen_tables.BLOCK.finditer(page.read_text())}
    assert used == set(gen_tables.GENERATORS)


def test_a_changed_number_is_caught_and_rewritten():
    page = (ROOT / "docs" / "agents_surface.md").read_text()
    block = next(gen_tables.BLOCK.finditer(page))
    edited = page.replace(block["body"], block["body"].replace("100%", "99%", 1))
    assert edited != page
    rewritten, changed = gen_tables.regenerate(edited, "agents_surface.md")
    assert changed == ["agents_surface.md: offpolicy-seeds from results/field-offpolicy.json"]
    assert rewritten == page


def test_the_training_table_is_what_bench_prints():
    from agents.bench import training_report_lines

    figures = json.loads((ROOT / "results" / "bench-training.json").read_text())["training"]
    lines = training_report_lines(figures)
    rate = figures["sbx_ppo_steps_per_s"]
    assert any(f"| 1 (XLA) | 1 | {rate:,.0f} |" in line for line in lines)
    assert f"{figures['sac_steps_per_s']['sbx']['env'] / figures['sac_steps_per_s']['sb3']['env']:.2f}x" in "\n".join(
        lines
    )


def test_the_training_table_gives_tqc_and_crossq_their_own_configs_length():
    from agents.bench import training_report_lines

    figures = json.loads((ROOT / "results" / "bench-training.json").read_text())["training"]
    figures["offpolicy_sbx_steps_per_s"] = {
        "tqc": {"env": 500.0, "gradient": 125.0},
        "crossq": {"env": 1000.0, "gradient": 250.0},
    }
    text = "\n".join(training_report_lines(figures))
    sb3 = figures["sac_steps_per_s"]["sb3"]["env"]
    # both configs train 1M steps: 2000 s and 1000 s
    assert (
        f"| TQC, sbx (JAX), configs/tqc_sbx.yml | 500 | 125 | {500.0 / sb3:.2f}x | 33.3 min (target 15 min) |" in text
    )
    assert f"| CrossQ, sbx (JAX), configs/crossq_sbx.yml | 1,000 | 250 | {1000.0 / sb3:.2f}x | 16.7 min" in text


@pytest.mark.parametrize(
    ("marker", "message"),
    [
        ("<!-- generated: nosuch from results/bench-training.json -->", "'nosuch' is not known"),
        ("<!-- generated: bench-training from results/missing.json -->", "results/missing.json, which does not exist"),
    ],
)
def test_bad_blocks_are_refused_by_name(marker, message):
    with pytest.raises(ValueError, match=message):
        gen_tables.regenerate(f"{marker}\n<!-- /generated -->\n", "page.md")


def _compare_file(name: str) -> dict:
    return json.loads((ROOT / "results" / f"{name}.json").read_text())


def test_the_compare_layouts_keep_the_best_baselines_and_every_run():
    ppo = _compare_file("rig-free-ppo")
    lines = gen_tables.compare_table(ppo, best=True)
    # the LQR and the oracle share the best success: both stay, beside the five seeds
    assert [line.split(" | ")[0] for line in lines[2:4]] == ["| lqr-observer", "| oracle"] and len(lines) == 2 + 7
    assert len(gen_tables.compare_table(ppo)) == 2 + 9 + 5
    field = gen_tables.compare_summary(_compare_file("field-ppo"), _compare_file("field-offpolicy"), best=True)
    # soft-torque is best on mismatch and drift, steer on window; then PPO, CrossQ, TQC
    assert [line.split(" | ")[0] for line in field[2:]] == ["| soft-torque", "| steer", "| PPO [64, 64] (1M steps)",
                                                           "| CROSSQ (sbx) [64, 64] (1M steps)",
                                                           "| TQC (sbx) [64, 64] (1M steps)"]  # fmt: skip


def test_a_baseline_that_differs_between_files_is_refused():
    ppo, lstm = _compare_file("rig-free-ppo"), _compare_file("rig-free-lstm")
    lstm["rows"][0] = {**lstm["rows"][0], "success_rate": 0.5}
    with pytest.raises(ValueError, match="baseline 'constant' .* differs between the files"):
        gen_tables.compare_summary(ppo, lstm)


def test_the_held_out_table_bolds_what_misses_the_issues_targets():
    """A miss is bold by the issue's targets (the p99's 5 %, tighter than calibrate's 10 %); no period, a bold dash."""

    def err(e: float | None, kind: str = "relative", ok: bool = False) -> dict:
        return {"error": e, "kind": kind, "limit": 0.1, "ok": ok}

    window = {
        "t0": 4.0,
        "t1": 8.0,
        "errors": {
            "period_s": err(None),
            "stick_fraction": err(0.02, "absolute", True),
            "bit_speed_p99": err(0.06, ok=True),
            "tob_p5": err(0.05, ok=True),
            "tob_p95": err(0.2),
        },
        "bit_speed_nrmse": 0.15,
        "measured": {"longest_stick_s": 1.426},
        "predicted": {"longest_stick_s": None},
    }
    lines = gen_tables.calibrate_heldout({"cross_validation": [{"predict_s": [0.0, 12.0], "windows": [window]}]})
    assert lines[2] == "| 0–12 s | 4–8 s | **–** | 0.020 | **6.0 %** | 5.0 % | **20.0 %** | 0.150 | 1.43 / – |"


def test_a_steady_wave_run_says_where_it_settles():
    base = {"well": "well-a", "rpm": 40.0, "stick_fraction": 0.0, "bit_speed_min": 4.18, "bit_speed_max": 4.2}
    steady = {**base, "controller": "stiff PI", "ssi": 0.002}
    cycling = {**base, "controller": "Z-Torque", "ssi": 1.5, "stick_fraction": 0.4712, "bit_speed_min": 0.0}
    lines = gen_tables.wave_controllers(steady, cycling)
    assert lines[0] == "| well, setpoint | stiff PI | Z-Torque |"
    assert lines[2] == "| Well A, 40 rpm | stick 0, steady at 4.19 | stick 0.47, bit 0.0 to 4.2 |"
