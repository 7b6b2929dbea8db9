"""The rearrangement demo on a hand-made plan: the replay shows the reasoning (NGR voxels and
samples per action, their visibility animated, captions), and the summary says what moved."""

from __future__ import annotations

import base64
import dataclasses as dc
import re

import numpy as np
import pytest

from drake_push.core.errors import InputError
from drake_push.demos.rearrangement import run_rearrangement
from drake_push.planning.rearrangement.action import InHand, PlanningStep, PoseGoal
from drake_push.planning.volumes import Grid, Volume
from tests.systems.test_rearrangement_source import FAST, synthetic_plan, table_world

#: Where the synthetic plan sets the bottle down (the kinematic replay's prediction).
PLACED = (0.835, 0.14)


def _plan_with_reasoning(goal=None):
    plan = dc.replace(synthetic_plan())
    grid = Grid.around([0.6, -0.2, 0.7], [1.0, 0.2, 0.9], h=0.02)
    occ = np.zeros(grid.shape, bool)
    occ[5:15, 5:15, 2:8] = True
    plan.planning_steps = [PlanningStep(object="target", goal=InHand(), ngr=Volume(grid, occ),
                                        action=plan.steps[1], goto=None, depth=0)]
    plan.goal = goal
    return plan


def _commands(path) -> bytes:
    """Every Meshcat command the standalone replay inlines (msgpack, base64 data URIs), joined."""
    text = path.read_text()
    return b"".join(base64.b64decode(b) for b in
                    re.findall(r"data:application/octet-binary;base64,([A-Za-z0-9+/=]+)", text))


@pytest.fixture(scope="module")
def replay(tmp_path_factory):
    path = tmp_path_factory.mktemp("rearrangement") / "r.html"
    goal = PoseGoal(pose=(*PLACED, 0.0), support="table/top", tol_xy=0.03)
    return run_rearrangement(table_world(), mode="kinematic", html=path, plan=_plan_with_reasoning(goal),
                             speeds=FAST), path


def test_kinematic_replay_shows_the_reasoning(replay):
    r, path = replay
    assert r.html == str(path)
    assert r.steps == ["step 1/3: goto", "step 2/3: push_grasp target", "step 3/3: pickup target"]
    assert r.moved == ["target"] and r.moved_unplanned == [] and r.planned_to_move == ["target"]
    row = next(o for o in r.objects if o["object"] == "target")
    assert row["final"][:2] == pytest.approx(PLACED, abs=0.015)
    assert r.goal_reached is True
    cmds = _commands(path)
    folder = b"/drake/reasoning/01 step 2 of 3: push_grasp target"
    for part in (b"/ngr", b"/nu_start/0/0", b"/nu_end/0/0"):
        assert folder + part in cmds
    assert b"/drake/reasoning/00 step 1 of 3: goto" in cmds  # its visibility is animated
    html = path.read_text()
    assert "rearrangement-captions" in html and "step 2/3: push_grasp target" in html


def test_goal_missed_and_bad_mode(tmp_path):
    goal = PoseGoal(pose=(0.5, -0.3, 0.0), support="table/top", tol_xy=0.03)
    r = run_rearrangement(table_world(), mode="kinematic", plan=_plan_with_reasoning(goal), speeds=FAST)
    assert r.goal_reached is False and r.html is None
    with pytest.raises(InputError, match="mode"):
        run_rearrangement(table_world(), mode="dynamic", plan=_plan_with_reasoning())


def test_physics_mode_grasps_and_carries(tmp_path):
    """Every object a free body, the hand closing by its preshape: the bottle is carried too."""
    r = run_rearrangement(table_world(), mode="physics", plan=_plan_with_reasoning(), speeds=FAST)
    row = next(o for o in r.objects if o["object"] == "target")
    assert row["final"][:2] == pytest.approx(PLACED, abs=0.04)
    assert "target" in r.moved


def test_each_action_folder_is_visible_during_its_action(replay):
    msgpack = pytest.importorskip("msgpack")
    _, path = replay
    text = path.read_text()
    keys = {}
    for blob in re.findall(r"data:application/octet-binary;base64,([A-Za-z0-9+/=]+)", text):
        cmd = msgpack.unpackb(base64.b64decode(blob), strict_map_key=False)
        if cmd.get("type") == "set_animation":
            fps = cmd["animations"][0]["clip"]["fps"]
            for a in cmd["animations"]:
                if a["path"].startswith("/drake/reasoning/"):
                    track = a["clip"]["tracks"][0]
                    assert track["name"] == ".visible"
                    keys[a["path"].split("/")[3][:2]] = [(k["time"] / fps, k["value"]) for k in track["keys"]]
    assert sorted(keys) == ["00", "01", "02"]
    assert keys["00"][0] == (0.0, True) and keys["00"][-1][1] is False
    assert keys["01"][0] == (0.0, False) and [v for _, v in keys["01"]] == [False, True, False]
    assert keys["02"][-1][1] is True  # the last action's drawings stay at the end
    assert keys["01"][1][0] == pytest.approx(keys["00"][1][0])  # one shows as the other hides
    assert keys["02"][1][0] == pytest.approx(keys["01"][2][0])


def test_the_scenario_demo_plans_inside_the_diagram(tmp_path):
    """A rearrangement scenario's kinematic demo plans with its RearrangementPlannerSystem at
    initialisation and plays that plan: Fig. 4.7's sweep of the box, then the can in the hand,
    nothing moved that the plan did not allow; a scenario it cannot plan for is a one-line error."""
    from drake_push import DIAGRAMS_DIR
    from drake_push.demos.rearrangement import run_rearrangement_demo
    from drake_push.scenario.resolve import load_world

    path = DIAGRAMS_DIR / "rearrange_fig4_7.yaml"
    r = run_rearrangement_demo(load_world(path), tmp_path / "r.html", source=path)
    assert r.goal_reached is True and r.moved_unplanned == [] and r.planning_s > 0, r
    assert any("sweep box" in s for s in r.steps) and "box" in r.moved, r.steps
    assert (tmp_path / "r.html").exists()
    text = path.read_text().replace("planner: pushing", "planner: pick_and_place")
    assert text != path.read_text()
    bad = tmp_path / "pnp.yaml"
    bad.write_text(text)
    with pytest.raises(InputError, match=r"^pnp\.yaml: no rearrangement plan: "):
        run_rearrangement_demo(load_world(bad), tmp_path / "x.html", source=bad)
