"""task.rearrange (thesis ch. 4): the figure scenes load into the planning layer's goals, and every
bad rearrangement task is one InputError line naming its field."""

import math
from pathlib import Path

import pytest

from drake_push import DIAGRAMS_DIR
from drake_push.core.errors import InputError
from drake_push.planning.rearrangement.action import InHand, PoseGoal
from drake_push.scenario.rearrangement import goal_world_check, rearrangement_task
from drake_push.scenario.resolve import build_world, load_world
from drake_push.scenario.schema import RANGES, loads_scenario

FIG_4_1 = (DIAGRAMS_DIR / "rearrange_fig4_1.yaml").read_text()
FIG_4_7 = (DIAGRAMS_DIR / "rearrange_fig4_7.yaml").read_text()
TASK = "  rearrange: {goal_object: can, goal: in_hand, planner: pushing, goto: rrt}\n"


def with_task(text: str, task: str) -> str:
    assert TASK in text
    return text.replace(TASK, f"  rearrange: {task}\n")


def world_of(text: str):
    return build_world(loads_scenario(text, "s.yaml"), "s.yaml")


def error_of(text: str) -> str:
    with pytest.raises(InputError) as info:
        world_of(text)
    message = str(info.value)
    assert message.startswith("s.yaml: "), message
    assert "\n" not in message and len(message) < 240, message
    return message


@pytest.mark.parametrize(("name", "n_objects", "heavy"), [
    ("rearrange_fig4_1", 3, {"box", "dumbbell"}),
    ("rearrange_fig4_6", 6, {"box"}),
    ("rearrange_fig4_7", 2, {"box"}),
    ("rearrange_fig4_8", 5, set()),
])
def test_figure_scenes_load_with_the_can_to_grasp(name, n_objects, heavy):
    path = DIAGRAMS_DIR / f"{name}.yaml"
    assert Path(path).read_text().startswith("# ")  # the header says what the scene shows
    world = load_world(path)
    obj, goal, planner, goto = rearrangement_task(world)
    assert (obj, planner, goto) == ("can", "pushing", "rrt")
    assert isinstance(goal, InHand)
    assert len(world.objects) == n_objects
    assert {o.name for o in world.objects.values() if not o.type.liftable} == heavy
    assert world.objects["can"].type.graspable


def test_fig4_8_has_the_thesis_high_uncertainty_on_every_object():
    world = load_world(DIAGRAMS_DIR / "rearrange_fig4_8.yaml")
    for o in world.objects.values():
        assert (o.sigma_xy, o.sigma_theta) == (0.02, 0.05) and o.samples >= 10


def test_objects_of_the_figures_keep_5_cm_inside_their_support():
    for path in sorted(DIAGRAMS_DIR.glob("rearrange_fig4_*.yaml")):
        world = load_world(path)
        for o in world.objects.values():
            assert o.support.region_W.buffer(-0.05 + 1e-6).covers(o.footprint_W()), (path.name, o.name)


def test_pose_goal_becomes_a_pose_goal_in_radians_on_its_support():
    text = with_task(FIG_4_1, "{goal_object: can, goal: pose, goal_pose: {x: 0.75, y: -0.25, theta_deg: 90},"
                              " goal_tolerance: 0.05, planner: pick_and_place, goto: mcr}")
    obj, goal, planner, goto = rearrangement_task(world_of(text))
    assert (obj, planner, goto) == ("can", "pick_and_place", "mcr")
    assert isinstance(goal, PoseGoal)
    assert goal.pose == pytest.approx((0.75, -0.25, math.pi / 2))
    assert (goal.support, goal.tol_xy) == ("table/top", 0.05)
    assert goal.contains([[0.76, -0.22, 0.0]]) and not goal.contains([[0.75, -0.18, 0.0]])


def test_a_goal_pose_on_movable_objects_is_allowed():
    # the box stands there now: moving it away is the planner's job
    text = with_task(FIG_4_1, "{goal_object: can, goal: pose, goal_pose: {x: 0.70, y: 0.0}}")
    assert isinstance(rearrangement_task(world_of(text))[1], PoseGoal)


CAN_AT = "{goal_object: can, goal: pose, goal_pose: {x: %s, y: %s}%s}"
TOL = "task.rearrange.goal_tolerance: must be in (0, 0.5] m"
POSE = "task.rearrange.goal_pose:"


@pytest.mark.parametrize(("base", "task", "expected"), [
    (FIG_4_1, "{goal_object: kettle}", "task.rearrange.goal_object: no object named 'kettle'"),
    (FIG_4_1, "{}", "task.rearrange.goal_object: no object named nothing"),
    (FIG_4_1, "{goal_object: box}", "task.rearrange.goal_object: 'box' (large_box) cannot be grasped"),
    (FIG_4_1, "{goal_object: can, goal: on_top}", "task.rearrange.goal: must be one of in_hand, pose"),
    (FIG_4_1, "{goal_object: can, goal: pose}", "task.rearrange.goal_pose: goal 'pose' needs a goal_pose"),
    (FIG_4_1, "{goal_object: can, goal_pose: {x: 0.7}}", "task.rearrange.goal_pose: only with goal 'pose'"),
    (FIG_4_1, "{goal_object: can, goal_support: table/top}", "task.rearrange.goal_support: only with goal"),
    (FIG_4_1, "{goal_object: can, planner: teleport}",
     "task.rearrange.planner: must be one of pushing, pick_and_place, got 'teleport'"),
    (FIG_4_1, "{goal_object: can, goto: prm}", "task.rearrange.goto: must be one of rrt, mcr, got 'prm'"),
    (FIG_4_1, "{goal_object: can, goal_tolerance: 0}", f"{TOL}, got 0"),
    (FIG_4_1, "{goal_object: can, goal_tolerance: 2.0}", f"{TOL}, got 2.0"),
    (FIG_4_1, CAN_AT % (3.0, 0.0, ""), f"{POSE} 'can' at (3.000, 0.000) is off every support"),
    # the centre is on the table, the rim is not: the whole footprint must be
    (FIG_4_1, CAN_AT % (1.235, 0.0, ""), "task.rearrange.goal_pose: 'can' at (1.235, 0.000) is off every"),
    (FIG_4_1, CAN_AT % (1e9, 0.0, ""), "task.rearrange.goal_pose.x: must be in [-100, 100] m"),
    (FIG_4_1, CAN_AT % (0.80, -0.44, ""), f"{POSE} 'can' at (0.800, -0.440) would overlap 'wall'"),
    (FIG_4_1, CAN_AT % (0.8, 0.3, ", goal_support: shelf/top"), "task.rearrange.goal_support: no support"),
    (FIG_4_1, CAN_AT % (0.8, 0.3, ", goal_support: table/top"), None),
    (FIG_4_7, CAN_AT % (1.0, 0.40, ", goal_support: cabinet/shelf"),
     "is not inside its support cabinet/shelf"),
    (FIG_4_7, CAN_AT % (1.0, 0.3, ", goal_support: cabinet/top"), None),
    (FIG_4_7, "{goal_object: box, goal: pose, goal_pose: {x: 0.83, y: 0.2}, planner: pick_and_place}",
     "task.rearrange.planner: pick_and_place cannot move 'box' (large_box)"),
])
def test_bad_rearrangement_tasks_name_the_field(base, task, expected):
    text = with_task(base, task)
    if expected is None:  # the control: the same kind of task, valid
        assert isinstance(rearrangement_task(world_of(text))[1], PoseGoal)
        return
    assert expected in error_of(text)


def test_a_goal_pose_inside_furniture_is_refused():
    # a bookshelf standing over the table's far corner: its right side wall (x 0.925-1.275 m,
    # y 0.05-0.07 m, up to 1.8 m) crosses the table's region
    shelf = "  - {name: shelf, type: bookshelf, pose: {x: 1.10, y: 0.50, theta_deg: 0}}\n"
    text = FIG_4_1.replace("theta_deg: 0}}\nobjects:", "theta_deg: 0}}\n" + shelf + "objects:")
    assert shelf in text
    message = error_of(with_task(text, CAN_AT % (1.0, 0.06, "")))
    assert "task.rearrange.goal_pose: 'can' at (1.000, 0.060) would overlap 'shelf/side_right'" in message
    world = world_of(text)
    assert goal_world_check(world, "can", (1.0, -0.1, 0.0)).name == "table/top"
    with pytest.raises(InputError, match="would overlap 'shelf/side_right'"):
        goal_world_check(world, "can", (1.0, 0.06, 1.0))


def test_a_goal_pose_on_an_immovable_object_is_refused():
    text = FIG_4_1.replace("{name: dumbbell, type: dumbbell, pose: {x: 0.68, y: 0.36, theta_deg: 90}}",
                           "{name: dumbbell, type: dumbbell, pose: {x: 0.68, y: 0.36, theta_deg: 90},"
                           " movable: false}")
    assert "movable: false" in text
    message = error_of(with_task(text, CAN_AT % (0.70, 0.36, "")))
    assert "would overlap 'dumbbell', which cannot be moved" in message
    message = error_of(with_task(text, "{goal_object: dumbbell}"))
    assert "task.rearrange.goal_object: 'dumbbell' is not movable" in message


def test_ambiguous_goal_support_must_be_named():
    # the cabinet's top region overlaps the shelf's region below it in the plane
    message = error_of(with_task(FIG_4_7, CAN_AT % (1.0, 0.0, "")))
    assert "task.rearrange.goal_support: several supports under the goal pose" in message


def test_a_scenario_without_a_rearrangement_task_has_none():
    world = load_world(DIAGRAMS_DIR / "push_grasp_clutter.yaml")
    with pytest.raises(InputError, match=r"task\.rearrange: the scenario has no rearrangement task"):
        rearrangement_task(world)


def test_the_tolerance_range_is_documented():
    assert RANGES["task.rearrange.goal_tolerance"][2] == "m"


def test_a_hand_built_scenario_is_checked_too():
    scenario = loads_scenario(FIG_4_1, "s.yaml")
    scenario.task.rearrange.goto = "teleport"  # past the loader's checks
    with pytest.raises(InputError, match=r"s\.yaml: task\.rearrange\.goto: must be one of rrt, mcr"):
        build_world(scenario, "s.yaml")
