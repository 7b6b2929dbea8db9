"""bench feedback (rearrangement part): the subset, the per-P rows and Fig. 7.1's summary from
runs, and the command's one-line errors."""

import contextlib

import pytest

from drake_push.bench import feedback_rearrangement as bench
from drake_push.cli import main
from drake_push.validation.rearrangement_scenes import random_set


def _run(scene, p, ok=True, planned=True, moved=(), executed=True, replans=0):
    r = {"scene": scene, "P": p, "planned": planned, "executed": executed, "plan_s": [1.0, 0.5][:1 + replans]}
    if executed:
        r.update(ok=ok, actions=[f"sweep {m}" for m in moved] + ["push_grasp can"], moved=list(moved),
                 execution_s=10.0 * (1 + len(moved)), replans=replans)
    else:
        r.update(planned_moved=list(moved))
    return r


def test_random_subset_is_table_scenes_with_a_heavy_object():
    ks = bench.random_subset(5)
    params = random_set(100)
    assert len(ks) == 5 and ks == sorted(ks)
    for k in ks:
        p = params[k][1]
        assert p["furniture"] == "table" and p["n_heavy"] > 0


def test_rows_count_solved_scenes_and_average_the_executed_draws():
    runs = [_run("random/4", 0.5, moved=["A"]), _run("random/4", 0.5, ok=False, moved=["A", "B"], replans=1),
            _run("random/14", 0.5, planned=False, executed=False),
            _run("random/16", 0.5, moved=["C"], executed=False),
            _run("random/4", 1.0, moved=["A", "B"])]
    row = bench.summarize_p(runs, 0.5)
    assert row["scenes"] == 3 and row["solved"] == 2 and row["executed_draws"] == 2
    assert row["success_rate"] == 0.5 and row["objects_moved_mean"] == 1.5 and row["actions_mean"] == 2.5
    assert row["execution_s_mean"] == 25.0 and row["replans_mean"] == 0.5
    assert row["planned_objects_moved_mean"] == 1.0
    assert row["planning_s_mean"] == pytest.approx((1.0 + 1.5 + 1.0) / 3, abs=1e-3)
    assert bench.summarize_p(runs, 1.0)["solved"] == 1


def test_fig7_1_summary_reports_how_often_B_moved():
    runs = [_run("fig7_1", 0.5, moved=["A"]), _run("fig7_1", 0.5, moved=["A", "B"], replans=1),
            _run("fig7_1", 0.5, moved=["A"]), _run("fig7_1", 0.5, moved=["A"]),
            _run("fig7_1", 1.0, moved=["B", "A"]), _run("fig7_1", 1.0, moved=["B", "A"])]
    out = bench.fig7_1_summary(runs, (0.5, 1.0))
    assert out["feedback_moves_B_fraction"] == 0.25 and out["feedback_P"] == 0.5
    assert out["conservative_moves_B_fraction"] == 1.0
    assert out["per_P"]["0.5"]["success_rate"] == 1.0


def test_the_command_refuses_bad_counts(capsys):
    for args in (["--only", "nothing"], ["--fig-draws", "-1"], ["--random", "x"], ["--plan-only", "200"]):
        with contextlib.suppress(SystemExit):
            assert main(["bench", "feedback", *args]) == 2
        err = capsys.readouterr().err
        assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err
