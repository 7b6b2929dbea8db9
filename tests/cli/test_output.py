"""Human command output: rounded numbers, goals that say n/a where they do not apply, demo
summaries that say what happened (issue 17, item 5). JSON keeps full precision and its keys."""

from __future__ import annotations

import json
import re

from drake_push.cli import bench, demo, plot, validate
from drake_push.cli.common import emit
from drake_push.validation.physics import COLUMNS_HELP
from drake_push.viz.tables import format_fields, format_goals, format_table, format_value

LONG = re.compile(r"\.0*[1-9]\d{5,}")  # a float printed with 6 or more significant decimals


def test_format_value_rounds_inside_containers():
    assert format_value(0.123456789012) == "0.1235"
    assert format_value({"a": 1.23456789, "b": [2.0000001, None]}) == "a 1.235, b [2, -]"
    assert format_value(True) == "yes" and format_value(None) == "-"


def test_format_fields_nests_and_rounds():
    text = format_fields({"region_build_s": 0.123456789, "cache": {"hits": 3, "seconds": 1.0 / 3}})
    assert not LONG.search(text)
    assert "region_build_s  0.1235" in text and "cache:" in text and "  seconds  0.3333" in text


def test_goals_print_na_with_the_need():
    line = format_goals({"a": True, "b": False, "c": False}, {"c": ">= 500 particles"})
    assert line == "a=yes  b=NO  c=n/a (needs >= 500 particles)"


def test_mpf_goals_na_where_the_run_is_too_small():
    quick = {"config": {"particles": 100}, "pf_growth": {"from_patches": 8, "finest_patches": 8}}
    assert set(bench.mpf_not_applicable(quick)) == {"mpf_at_least_1000_hz", "pf_rmse_grows_with_resolution"}
    full = {"config": {"particles": 500}, "pf_growth": {"from_patches": 8, "finest_patches": 32}}
    assert bench.mpf_not_applicable(full) == {}


def test_push_grasp_thesis_checks_na_on_a_small_run():
    cells = [{"clutter": "low", "sigma": 0.01, "planner": p, "scenes": 2, "planned": 1,
              "executed_success_rate": None} for p in ("tsr", "pg")]
    na = bench.push_grasp_not_applicable({"cells": cells})
    assert set(na) == {"full_scene_counts", "tsr_within_2_of_thesis", "pg_at_least_thesis_pg",
                       "pg_executed_success_ge_0.95"}
    full = [{**c, "scenes": bench.SCENES_PER_CATEGORY, "executed_success_rate": 1.0} for c in cells]
    assert bench.push_grasp_not_applicable({"cells": full}) == {}


def test_validate_capture_table_is_rounded_and_json_full(capsys):
    out = {"object": "juice_bottle", "distance": 0.1, "agreement": 0.912345678901,
           "counts": {"inside": 12, "rate": 0.3333333333333333}}
    emit(out, False, validate.format_fields)
    text = capsys.readouterr().out
    assert not LONG.search(text) and "0.9123" in text and "inside" in text and "{" not in text
    emit(out, True)
    assert json.loads(capsys.readouterr().out) == out


def test_validate_clutter_table_rounds_and_defines_max_err():
    out = {"scenes": 1, "target_grasped": 1, "obstacle_err_mm_mean": 3.14159265358979,
           "obstacle_err_mm_max": 9.87654321, "_moved_err_mm_mean": 2.718281828,
           "_rows": [{"scene": 0, "target_grasped": True, "moved": ["can"],
                      "obstacle_err_mm": {"can": 9.87654321}}]}
    text = validate._clutter_table(out)
    assert not LONG.search(text)
    assert "mean 3.142 mm" in text and "max 9.877 mm" in text and "max_err_mm:" in text


def test_plot_capture_summary_is_readable():
    text = plot._plot_capture_table({"figure": "out/c.png", "region_build_s": [0.123456789, 1.987654321],
                                     "cache": {"hits": 2, "misses": 0}})
    assert text.startswith("wrote out/c.png") and not LONG.search(text) and "{" not in text


def test_bench_clutter_extras_are_readable():
    out = {"scenes": 2, "planners": {"clutter": {"eval_ms_mean": 1.23456789}},
           "extras": {"clutter": {"eval_ms_max": 12.3456789, "rejections": {"arm": 3}},
                      "setup_s_mean": 0.98765432123}}
    text = bench._clutter_bench_table(out)
    assert not LONG.search(text) and "{" not in text and "setup_s_mean" in text


def _demo_result(mode: str, contacts: list[str], moved: dict[str, float]) -> dict:
    return {"scenario": "table_push", "html": "out/demo.html", "success": True, "reason": "",
            "sim_seconds": 6.0, "planning_s": 0.5, "wall_s": 3.0, "path_steps": 40,
            "contacts_at_end": contacts, "objects": 6, "mode": mode, "object_displacement_mm": moved}


def test_table_push_says_pushed_until_contact():
    text = demo._table(_demo_result("kinematic", ["bh_palm-target", "bh_finger_1_knuckle-target"],
                                    {"target": 0.0}))
    assert "pushed until contact with target; the hand stops there" in text
    assert "kinematic mode: objects stay" in text and "nothing" not in text
    text = demo._table(_demo_result("physics", ["bh_palm-target"], {"target": 12.0, "can": 0.1}))
    assert "target 12 mm" in text and "can" not in text.split("moved")[1]


def test_clutter_demo_says_what_target_grasped_none_means():
    text = demo._table({"scenario": "clutter_shelf", "mode": "kinematic", "target_grasped": None,
                        "offset_m": 0.0123456789})
    assert "not checked (kinematic mode" in text and "None" not in text
    assert "yes: the target ended" in demo._table({"mode": "physics", "target_grasped": True})


def test_table_rounds_floats():
    assert "0.1235" in format_table([{"x": 0.123456789}])


def test_other_demo_summaries_round_nested_values():
    text = demo._table({"scenario": "mpf_push", "final_true_pose": [0.860019443, 0.00923220421, -8.5e-08],
                        "timings": {"plan_s": 0.123456789}})
    assert not LONG.search(text) and "{" not in text and "plan_s 0.1235" in text


def test_columns_are_defined_under_the_tables():
    for column in ("pos_diff_centre_mm", "ori_diff_centre_deg", "drake_disp_mm", "ours_s"):
        assert column in COLUMNS_HELP
    out = {"scenes": 2, "planners": {"clutter": {"scenes_with_grasp_top60": 1}}}
    assert "scenes_with_grasp_top60: the same among the 60" in bench._clutter_bench_table(out)
