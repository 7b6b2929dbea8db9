"""Rearrangement at the command line: bad tasks and plans that do not exist are one-line errors
with exit code 2; a scene that plans replays."""

import json

import pytest

from drake_push import DIAGRAMS_DIR
from drake_push.cli import main

FIG_4_7 = (DIAGRAMS_DIR / "rearrange_fig4_7.yaml").read_text()


def _one_line(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("drake-push: error:"), err
    return err[0]


@pytest.mark.parametrize(("task", "expected"), [
    ("{goal_object: cup}", "task.rearrange.goal_object: no object named 'cup'"),
    ("{goal_object: can, goal: pose, goal_pose: {x: 3.0, y: 0.0}}", "is off every support"),
    ("{goal_object: can, goal: pose}", "goal_pose"),
    ("{goal_object: can, planner: teleport}", "task.rearrange.planner"),
])
def test_bad_rearrangement_tasks_are_one_line_errors(tmp_path, capsys, task, expected):
    path = tmp_path / "bad.yaml"
    path.write_text(FIG_4_7.replace("{goal_object: can, goal: in_hand, planner: pushing, goto: rrt}", task))
    assert main(["scenario", "check", str(path)]) == 2
    assert expected in _one_line(capsys)


def test_a_scene_without_a_plan_is_a_one_line_error_naming_the_object(tmp_path, capsys):
    # pick-and-place cannot lift the box that hides the can
    path = tmp_path / "pnp.yaml"
    path.write_text(FIG_4_7.replace("planner: pushing", "planner: pick_and_place"))
    assert main(["demo", str(path), "--html", str(tmp_path / "x.html")]) == 2
    line = _one_line(capsys)
    assert "no rearrangement plan" in line and "could not move box" in line and "not liftable" in line


def test_the_shelf_scene_plans_and_replays(tmp_path, capsys):
    html = tmp_path / "fig4_7.html"
    assert main(["demo", str(DIAGRAMS_DIR / "rearrange_fig4_7.yaml"), "--html", str(html), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["goal_reached"] and out["moved_unplanned"] == []
    assert html.stat().st_size > 10_000
