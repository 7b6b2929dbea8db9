"""Object search in the diagram: held objects follow the hand; the WAM removes clutter
in the planned order until the camera's label image shows the target whole."""

import dataclasses as dc
import re

import numpy as np
import pytest
import shapely
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.plant import MultibodyPlant

from drake_push import DIAGRAMS_DIR
from drake_push.core import se2
from drake_push.core.errors import InputError
from drake_push.core.robot_facts import WAM_HOME
from drake_push.demos.search import (
    LOOK_Q,
    VISIBLE_FRACTION,
    placement_support,
    run_search_demo,
    target_silhouette,
)
from drake_push.planning.search.execution import run_search
from drake_push.plant.contents import add_plant_contents
from drake_push.scenario.resolve import load_world
from drake_push.systems.held_objects import HeldObjects, ObjectPositionsOverride

FRIDGE = DIAGRAMS_DIR / "search_fridge.yaml"


@pytest.fixture(scope="module")
def world():
    return load_world(FRIDGE)


@pytest.fixture(scope="module")
def plant_and_robot(world):
    plant = MultibodyPlant(0.0)
    robot = add_plant_contents(plant, world)
    plant.Finalize()
    return plant, robot


def _robot_q(plant, robot, q_arm):
    q = np.zeros(plant.num_positions(robot.arm) + plant.num_positions(robot.hand))
    q[:7] = q_arm
    return q


def _X_WH(plant, robot, q):
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, robot.arm, q[:7])
    return robot.hand_frame.CalcPoseInWorld(context)


def test_held_object_follows_the_hand_and_stays_where_released(world, plant_and_robot):
    plant, robot = plant_and_robot
    names = list(world.objects)
    X0 = [se2.to_transform(world.objects[n].pose, world.objects[n].z) for n in names]
    dut = HeldObjects(plant, robot, names, X0)
    context = dut.CreateDefaultContext()
    values = dut.AllocateDiscreteVariables()

    def update():
        dut.CalcForcedDiscreteVariableUpdate(context, values)
        context.SetDiscreteState(values)

    def pose(i):
        v = dut.GetOutputPort("object_positions").Eval(context)[7 * i:7 * i + 7]
        return v[4:], v[:4]

    q1, q2 = _robot_q(plant, robot, WAM_HOME), _robot_q(plant, robot, WAM_HOME + 0.2)
    k = names.index("bottle_a")
    dut.GetInputPort("robot_positions").FixValue(context, q1)
    dut.GetInputPort("grasped").FixValue(context, [-1.0])
    update()
    np.testing.assert_allclose(dut.GetOutputPort("object_poses").Eval(context).reshape(-1, 3),
                               np.array([world.objects[n].pose for n in names]), atol=1e-12)
    dut.GetInputPort("grasped").FixValue(context, [float(k)])
    update()  # grasp: X_HO frozen
    X_HO = _X_WH(plant, robot, q1).inverse() @ X0[k]
    dut.GetInputPort("robot_positions").FixValue(context, q2)
    expected = _X_WH(plant, robot, q2) @ X_HO
    p, quat = pose(k)
    np.testing.assert_allclose(p, expected.translation(), atol=1e-9)
    assert abs(abs(np.dot(quat, expected.rotation().ToQuaternion().wxyz())) - 1) < 1e-9
    assert np.linalg.norm(p - X0[k].translation()) > 0.05  # it really moved with the hand
    p_other, _ = pose(0)
    np.testing.assert_allclose(p_other, X0[0].translation())  # the others stay
    dut.GetInputPort("grasped").FixValue(context, [-1.0])
    update()  # release where the hand is now
    dut.GetInputPort("robot_positions").FixValue(context, q1)
    np.testing.assert_allclose(pose(k)[0], expected.translation(), atol=1e-9)
    dut.GetInputPort("grasped").FixValue(context, [len(names) + 3.0])
    with pytest.raises(InputError, match="not an object index"):
        update()


def test_override_writes_the_free_body_positions(world, plant_and_robot):
    plant, _ = plant_and_robot
    names = ["bottle_b", "shaker"]
    dut = ObjectPositionsOverride(plant, names)
    context = dut.CreateDefaultContext()
    q = np.arange(plant.num_positions(), dtype=float)
    X = RigidTransform(RotationMatrix.MakeZRotation(0.3), [0.1, 0.2, 1.3])
    v = np.concatenate([X.rotation().ToQuaternion().wxyz(), X.translation()])
    dut.GetInputPort("plant_positions").FixValue(context, q)
    dut.GetInputPort("object_positions").FixValue(context, np.concatenate([v, v]))
    out = dut.get_output_port().Eval(context)
    scratch = plant.CreateDefaultContext()
    plant.SetPositions(scratch, out)
    for name in names:
        X_got = plant.GetFreeBodyPose(scratch, plant.GetBodyByName(name))
        assert X_got.IsNearlyEqualTo(X, 1e-12)
    changed = np.flatnonzero(out != q)
    assert len(changed) <= 14  # nothing else is touched


def test_placement_support_is_other_furniture(world):
    assert placement_support(world, world.objects["shaker"]).name == "side_table/top"
    with pytest.raises(InputError, match="unknown"):
        placement_support(world, world.objects["shaker"], "nowhere/top")
    crowded = dc.replace(world, supports={k: v for k, v in world.supports.items()
                                          if not k.startswith("side_table")})
    with pytest.raises(InputError, match="no free support"):
        placement_support(crowded, crowded.objects["shaker"])


@pytest.fixture(scope="module")
def fridge_run(tmp_path_factory):
    html = tmp_path_factory.mktemp("search") / "fridge.html"
    return html, run_search_demo(load_world(FRIDGE), html, source=FRIDGE)


def test_fridge_search_finds_the_target_after_a_replan(fridge_run, world):
    _, result = fridge_run
    assert result.failure is None and result.found
    assert result.arm_contacts == []  # no waypoint puts the arm or hand into furniture
    # The diagram carries out exactly the pure plan (same removals, same order).
    others = dc.replace(world, objects={k: v for k, v in world.objects.items() if k != "shaker"})
    from drake_push.core.robot_facts import PUSH_PRESHAPE
    from drake_push.demos.search import placement_surface
    from drake_push.plant.kinematics import RobotPlanningModel

    model = RobotPlanningModel(world, PUSH_PRESHAPE, include_objects=False)
    surface = placement_surface(placement_support(world, world.objects["shaker"]), model)
    target = world.objects["shaker"]
    pure = run_search(others, world.camera, target.type, target.pose, target.z,
                      surface=surface)
    assert result.removed == [s.removed for s in pure.steps]
    # thesis 5.7: the can behind the bottle is unseen until the bottle goes, then the plan is redone
    assert result.initially_hidden == ["can_hidden"] and result.replans == 1
    k = result.removed.index("bottle_a")
    assert "can_hidden" in result.steps[k].revealed
    assert not any("can_hidden" in s.seen_in_image for s in result.steps[:k])
    assert "can_hidden" in result.steps[k].seen_in_image  # the camera agrees
    # The label image and the ray caster agree on every look; only the last shows the target whole.
    fractions = [s.visible_fraction for s in result.steps]
    assert result.initial_visible_fraction < VISIBLE_FRACTION
    assert all(f < VISIBLE_FRACTION for f in fractions[:-1]) and fractions[-1] >= VISIBLE_FRACTION
    assert [s.ray_cast_visible for s in result.steps] == [f >= VISIBLE_FRACTION for f in fractions]
    assert np.all(np.diff([s.look_time for s in result.steps]) > 0)
    # Removed objects went to distinct slots on the side table.
    slots = [tuple(s.placed_at[:2]) for s in result.steps]
    assert len(set(slots)) == len(slots)
    side = world.supports["side_table/top"]
    assert all(side.region_W.contains(shapely.Point(p)) for p in slots)
    # The scene graph (what Meshcat and the camera show) has each removed object standing
    # on the side table where it was set down, and the rest where they started.
    for step in result.steps:
        np.testing.assert_allclose(result.final_positions[step.removed], [*step.placed_at[:2], side.z],
                                   atol=2e-3)
    for name in set(world.objects) - set(result.removed):
        np.testing.assert_allclose(result.final_positions[name], [*world.objects[name].pose[:2],
                                                                  world.objects[name].z], atol=1e-9)


def test_fridge_search_writes_replay_and_camera_images(fridge_run):
    html, result = fridge_run
    text = html.read_text()
    assert len(text) > 100_000 and "animation" in text.lower()
    assert not re.search(r'<(script|link)[^>]+(src|href)="(https?:)?//', text)
    from PIL import Image

    for step in result.steps:
        image = np.asarray(Image.open(step.image))
        assert image.shape == (480, 640, 3) and image.std() > 5


def test_silhouette_needs_an_unblocked_view(world, plant_and_robot):
    plant, robot = plant_and_robot
    q = _robot_q(plant, robot, LOOK_Q)
    alone = target_silhouette(world, "shaker", q)
    assert 100 < alone.sum() < 5000
    # the arm reaching into the fridge covers part of where the shaker would be seen
    from drake_push.plant.kinematics import RobotPlanningModel, push_hand_pose

    model = RobotPlanningModel(world, include_objects=False)
    reach = model.solve_ik(push_hand_pose([0.85, 0.0, 0.89], 0.0), WAM_HOME)
    assert reach.success
    blocked = target_silhouette(world, "shaker", _robot_q(plant, robot, reach.q))
    assert blocked.sum() < alone.sum()


def test_errors_are_one_line(tmp_path):
    text = FRIDGE.read_text().replace("  search_target: shaker\n", "")
    bad = tmp_path / "notarget.yaml"
    bad.write_text(text)
    with pytest.raises(InputError, match="search_target"):
        run_search_demo(load_world(bad), tmp_path / "x.html", source=bad)
    heavy = tmp_path / "heavy.yaml"
    heavy.write_text(FRIDGE.read_text().replace("name: bottle_b, type: juice_bottle",
                                                "name: bottle_b, type: dumbbell"))
    with pytest.raises(InputError, match="cannot lift"):
        run_search_demo(load_world(heavy), tmp_path / "y.html", source=heavy)


def test_search_scene_html_runs_the_diagram(tmp_path, capsys):
    import json

    from drake_push.cli import main

    html = tmp_path / "cabinet.html"
    assert main(["search", "scene", str(DIAGRAMS_DIR / "search_cabinet.yaml"), "--algorithm", "cc",
                 "--html", str(html), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    demo = out["demo"]
    assert demo["found"] and demo["failure"] is None and html.exists()
    assert demo["removed"] == out["algorithms"]["cc"]["order"][:demo["removals"]]  # nothing hidden: no replan
    assert demo["steps"][-1]["visible_fraction"] >= VISIBLE_FRACTION
