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
    block = next(b for b in gen_tables.BLOCK.finditer(page) if b["file"] == "results/field-offpolicy.json")
    edited = page.replace(block["body"], block["body"].replace("100%", "99%", 1))
    assert edited != page
    rewritten, changed = gen_tables.regenerate(edited, "agents_surface.md")
    assert changed == ["agents_surface.md: compare-seeds from results/field-offpolicy.json"]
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
    tqc, crossq = figures["offpolicy_configs"]["tqc"], figures["offpolicy_configs"]["crossq"]  # the configs timed
    # both configs train 1M steps: 2000 s and 1000 s
    assert f"| TQC, sbx (JAX), configs/{tqc} | 500 | 125 | {500.0 / sb3:.2f}x | 33.3 min (target 15 min) |" in text
    assert f"| CrossQ, sbx (JAX), configs/{crossq} | 1,000 | 250 | {1000.0 / sb3:.2f}x | 16.7 min" in text


def test_a_benchs_lines_get_the_blank_lines_markdown_needs_and_nothing_else():
    printed = ["control period", "| a |", "|---|", "| 1 |", "", "ratio line", "  H: one", "  F2: two", "last"]
    shown = gen_tables._markdown(printed)
    assert shown == [
        "control period",
        "",
        "| a |",
        "|---|",
        "| 1 |",
        "",
        "ratio line",
        "",
        "* H: one",
        "* F2: two",
        "",
        "last",
    ]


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


# The bench suites' formatters, which the suites print and docs/gen_tables.py writes into the
# pages: checked on figures dicts of the shape each suite returns (no timing runs here).


def test_the_simulator_table_leaves_out_the_cold_rows_of_a_quick_run():
    from drill_env.bench import simulator_report_lines

    figures = {
        "first_call_s": {"cold_cache": None, "warm_cache": 0.9, "env_cold_cache": None, "env_warm_cache": 1.3},
        "machine": {"cpus": 2, "python": "3.12.0", "numba_threads": 2},
        "t_end_s": 200.0,
        "period_reference_s": 7.06401,
        "scipy": {"rtol": 1e-4, "period_rel_error": 5.9e-6, "wall_s": 0.09},
        "ours": {"time_step_s": 0.25, "period_rel_error": 4.5e-5, "wall_s": 0.0003},
        "speedup_vs_scipy": 300.0,
        "throughput_substeps_per_s": {"1": 25e6, "64": 100e6, "1024": 100e6},
        "plain_rk4_substeps_per_s": 12.5e6,
        "call_overhead_us": {"kernel": 3.6, "simulate_batch": 22.1},
    }
    lines = simulator_report_lines(figures)
    assert len({len(line) for line in lines[: lines.index("")]}) == 1  # padded to one width
    text = "\n".join(lines)
    assert "empty JIT cache" not in text and "scalar kernel" not in text and "stick-slip" not in text
    assert "| batched, 64 strings" in text and "| 4.0x one string " in text
    assert "| ours 2.0x it on one string (target >= 6x) |" in text
    assert lines[-1] == "2 CPUs, numba threads 2, Python 3.12.0"


def test_the_continuation_table_says_none_without_a_window():
    from drill_env.continuation.bench import continuation_report_lines

    figures = {
        "continuation_s": 7.04,
        "special_points": {"BEB": 26666.67, "H": 29931.281},
        "window": None,
        "brute_force": {
            "window": [27310.0, 29960.0],
            "n_wob": 4001,
            "simulations": 8002,
            "spacing_N": 10.0,
            "wall_s": 8.4,
        },
        "speedup": 1.19,
    }
    lines = continuation_report_lines(figures)
    assert lines[2] == "| continuation | 7.0 s | none | - |"
    assert lines[3] == (
        "| brute-force sweep, 8002 batched 600 s simulations | 8.4 s (1.2x the continuation) | 27310 .. 29960 | 10 N |"
    )
    assert lines[-1] == "special points: BEB 26666.67 N, H 29931.28 N"
    figures["window"] = [27301.886, 29931.281]
    assert "| 27301.89 .. 29931.28 | Newton tolerance |" in continuation_report_lines(figures)[2]


def test_the_map_tables_come_from_their_figures():
    from drill_env.continuation.bench import map_report_lines, rig_map_report_lines

    field = {
        "map_s": 79.1,
        "curves": {"H": 100, "F1": 50, "BEB": 20, "GR-SL": 80, "F2": 60},
        "n_curves": 5,
        "grid_n": 30,
        "grid_settle_s": 2070.0,
        "grid_s": 47.8,
        "grid_agreement": 1.0,
        "grid_disagreements_near_curves": True,
        "line_check_max_difference_N": 9.5e-9,
    }
    lines = map_report_lines(field)
    assert "| two-parameter continuation, 5 curves (H, F1, BEB, GR-SL, F2) and regions | 79.1 s" in lines[2]
    assert "(2700 batched runs of 2070 s) | 47.8 s (0.60x the map) | agrees on 100.00 % of cells" in lines[3]
    row = {"map_s": 24.7, "diagram_s": 12.9, "curves": {"H": 152}, "curve_s": {"H": 1.62}, "stops": {"H": ["a", "b"]}}
    rig = {"rows": {"without the stall rule": {**row, "map_s": 32.3}, "stall rule (default)": row}}
    lines = rig_map_report_lines({**rig, "speedup": 32.3 / 24.7, "region_difference": 0.0})
    assert lines[2:4] == [
        "| without the stall rule | 32.3 s | 12.9 s | H 152 (1.6 s) |",
        "| stall rule (default) | 24.7 s | 12.9 s | H 152 (1.6 s) |",
    ]
    assert lines[5].startswith("stall rule: 1.31x faster") and lines[6:] == ["  H: a; b"]


def test_the_env_table_puts_each_vector_size_beside_its_sync_env():
    from drill_env.envs.bench import env_report_lines

    figures = {
        "single_env_steps_per_s": 50_000.0,
        "cartpole_steps_per_s": 100_000.0,
        "bare_kernel_steps_per_s": 250_000.0,
        "vector": {"64": {"native_env_steps_per_s": 400_000.0, "sync_env_steps_per_s": 20_000.0}},
        "control_period_s": 0.25,
        "substeps": 10,
        "time_step_s": 0.025,
        "throughput_256": 500_000.0,
        "loaded_256": 250_000.0,
    }
    lines = env_report_lines(figures)
    assert lines[0] == "control period 0.25 s = 10 integrator steps of 0.025 s"
    assert "| single env via gym.make (default wrappers) | 50,000 | target >= 60,000; the API costs 5.0x" in lines[3]
    assert lines[6:8] == [
        "| native vector env, 64 envs | 400,000 | 20x SyncVectorEnv |",
        "| SyncVectorEnv, 64 envs | 20,000 |  |",
    ]
    assert lines[8].endswith("| 250,000 | 2.0x slower than idle (target <= 3x) |")


def test_the_wave_table_compares_every_row_with_one_well_on_one_core():
    from drill_env.bench import PUBLISHED_WAVE_SOLVER, WAVE_SINGLE_ROW, wave_report_lines

    rows = {
        "lumped": {"real_time_factor": 80_000.0},
        WAVE_SINGLE_ROW: {"real_time_factor": 2_000.0, "ns_per_cell_update": 6.0},
        "64 wells batched (3 threads), aggregate": {"real_time_factor": 4_000.0, "ns_per_cell_update": 3.0},
        PUBLISHED_WAVE_SOLVER["name"]: {"real_time_factor": 200.0, "ns_per_cell_update": 27.0},
        "DrillStringWave-v0": {"steps_per_s": 5_000.0, "reset_ms": 30.2, "resets": 5},
    }
    lines = wave_report_lines({"rows": rows, "simulated_s": 120.0})
    assert lines[0].startswith("| 120 s simulated |") and len(lines) == 2 + 4 + 3
    assert lines[4] == "| 64 wells batched (3 threads), aggregate | 4,000 | 3.00 | 2.00 |"
    assert "5,000 steps/s (target 3,000); 5 resets, 30 ms each" in lines[-2]
    assert "(2,000x); 64 wells >= 4x that in aggregate (2.0x); cost per cell update 4.5x below" in lines[-1]


def test_the_rigid_top_table_of_a_quick_run_has_no_stiff_continuation():
    from drill_env.bench import rigid_top_report_lines

    row = {"bodies": 2, "time_step_s": 1e-3, "closed_loop_s": 0.1, "stick_fraction": 0.217, "period_s": 0.226}
    row |= {"simulate_s": 0.028, "env_steps_per_s": 72824.4, "continuation_s": 3.1, "special_points": {"F2": 621.1}}
    stiff = {**row, "bodies": 4, "time_step_s": 1e-4, "period_s": None}
    del stiff["continuation_s"], stiff["special_points"]
    figures = {"rows": {"rigid top (preset)": row, "stiff springs": stiff}, "speedup": {"simulate": 7.2}}
    lines = rigid_top_report_lines({**figures, "closed_loop_simulated_s": 200.0, "closed_loop_wob_N": 700.0})
    assert "| simulate 200 s | closed loop 200 s at 700 N, sampled at 1 kHz |" in lines[0]
    assert (
        lines[2]
        == "| rigid top (preset) | 2, 1 ms | 3.1 s | 621.1 / - / - / - | 0.028 s | 0.100 s | 0.217, 0.226 s | 72824 |"
    )
    assert "| (not run: --quick) | - / - / - / - |" in lines[3] and "| 0.217, - |" in lines[3]
    assert lines[-1] == "rigid over stiff: simulate 7.2x faster (target: continuation <= 20 s)"


def test_the_calibration_table_gives_each_whole_calibration_its_steps():
    from drill_env.calibration.bench import calibration_report_lines

    figures = {
        "replay_ms": 6.1,
        "scipy_replay_ms": 3600.0,
        "batch24_ms": 111.2,
        "replay_record_s": 16.0,
        "replay_max_bit_speed_gap_rad_s": 0.0012,
    }
    quick = calibration_report_lines(figures)
    assert len(quick) == 2 + 3 and "| 590x faster (max bit-speed gap 0.001 rad/s)" in quick[3]
    steps = {"replay_fits_s": 21.4, "cross_validation_s": 23.5, "posterior_s": 151.0, "closed_loop_s": 6.9}
    run = {"record_s": 16.0, "laws": 5, "blocks": 3, "preset_laws": False, "total_s": 204.0, "timings_s": steps}
    runs = {"short": run, "preset": {**run, "record_s": 36.2, "laws": 4, "preset_laws": True, "total_s": 102.0}}
    lines = calibration_report_lines({**figures, "runs": runs, "continuation_s": 9.1})
    assert len(lines) == 2 + 3 + 2 * 5 + 1 and len({len(line) for line in lines}) == 1
    cells = {tuple(c.strip() for c in line.split("|")[1:-1]) for line in lines}
    assert ("calibrate, 36 s record, preset's laws: cross-validation (4 laws x 3 blocks)", "23.5 s", "") in cells
    total = "whole calibration with posterior, 36 s record, preset's laws"
    assert (total, "102.0 s", "0.85x the 120 s target; 0.50x the 16 s record") in cells
    assert ("whole calibration with posterior, 16 s record", "204.0 s", "1.70x the 120 s target") in cells
    assert lines[-1].startswith("| continuation of the calibrated rig in WOB ")


def test_the_validate_blocks_are_validates_own_lines_fenced_in_the_files_order():
    from drill_env.calibration.validation_report import validation_lines

    files = [json.loads((ROOT / "results" / f"validate-free-{n}.json").read_text()) for n in ("limit-measured", "held")]
    printed = [validation_lines(r) for r in files]
    summary = gen_tables.validate_summary(*files)
    stalls = gen_tables.validate_stalls(*files)
    assert summary[0] == stalls[0] == "```text" and summary[-1] == stalls[-1] == "```"
    assert summary[1:-1] == [x for lines in printed for x in lines if x.startswith(("stall margin (", "closed loop ("))]
    # each file's stalls come first, then its summary, file after file
    assert [x.split(",")[0].split(" (")[0] for x in stalls[1:5]] == [
        "stalls of 0.5 s or longer",
        "stalls of 0.5 s or longer",
        "stall margin",
        "closed loop",
    ]
    assert stalls[5].startswith("stalls of") and stalls[-2].startswith("closed loop (held WOB)")


def test_the_replay_table_says_which_inertia_was_fitted():
    fitted = json.loads((ROOT / "results" / "calibrate-saturating-replay.json").read_text())
    held = json.loads((ROOT / "results" / "calibrate-hold-jb-3.1e-4.json").read_text())
    lines = gen_tables.calibrate_held(fitted, held)
    assert lines[2].split(" | ")[0].endswith("(fitted)")
    assert lines[3].startswith("| 3.1e-4 | ") and lines[3].endswith(" | 5e-4 |")
