"""The station diagram, in Drake's unit-test style: fix inputs, evaluate outputs."""

import textwrap

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from drake_push import DIAGRAMS_DIR
from drake_push.core.robot_facts import WAM_HOME
from drake_push.scenario.resolve import build_world, load_world
from drake_push.scenario.schema import loads_scenario
from drake_push.station import make_station
from drake_push.systems.plant_positions import PlantPositionsAssembler


@pytest.fixture(scope="module")
def world():
    return load_world(DIAGRAMS_DIR / "table_push.yaml")


def _robot_q(station, q_arm):
    plant = station.plant
    context = plant.CreateDefaultContext()
    return np.concatenate([q_arm, plant.GetPositions(context, station.robot.hand)])


def test_kinematic_station_places_robot_and_objects(world):
    diagram, station = make_station(world)
    context = diagram.CreateDefaultContext()
    poses = station.initial_object_poses().reshape(-1, 3)
    poses[0] += [0.01, -0.02, 0.3]  # move the first object
    diagram.GetInputPort("robot_positions").FixValue(context, _robot_q(station, WAM_HOME))
    diagram.GetInputPort("object_poses").FixValue(context, poses.ravel())
    query = diagram.GetOutputPort("query_object").Eval(context)
    inspector = query.inspector()
    plant = station.plant
    # SceneGraph sees the object where the input put it, at its support height.
    name = station.object_names[0]
    body = plant.GetBodyByName(name)
    frame_id = plant.GetBodyFrameIdOrThrow(body.index())
    X_WO = query.GetPoseInWorld(frame_id)
    np.testing.assert_allclose(X_WO.translation(), [*poses[0, :2], world.objects[name].z], atol=1e-12)
    assert X_WO.rotation().ToRollPitchYaw().yaw_angle() == pytest.approx(poses[0, 2])
    # ... and the hand where the arm's forward kinematics put it.
    palm = plant.GetBodyByName("bh_palm")
    X_WPalm = query.GetPoseInWorld(plant.GetBodyFrameIdOrThrow(palm.index()))
    plant_context = plant.CreateDefaultContext()
    plant.SetPositions(plant_context, station.robot.arm, WAM_HOME)
    np.testing.assert_allclose(X_WPalm.GetAsMatrix4(), palm.EvalPoseInWorld(plant_context).GetAsMatrix4(),
                               atol=1e-9)
    # The body-poses output agrees, and nothing in the kinematic diagram has state to integrate.
    X_WO_body = diagram.GetOutputPort("body_poses").Eval(context)[int(body.index())]
    np.testing.assert_allclose(X_WO_body.GetAsMatrix4(), X_WO.GetAsMatrix4(), atol=1e-12)
    assert context.num_continuous_states() == 0 and context.num_discrete_state_groups() == 0
    # Objects start clear of each other (signed distances >= 0 up to contact tolerance).
    object_ids = {plant.GetBodyFrameIdOrThrow(plant.GetBodyByName(n).index()) for n in station.object_names}
    for pair in query.ComputeSignedDistancePairwiseClosestPoints(0.005):
        frames = {inspector.GetFrameId(pair.id_A), inspector.GetFrameId(pair.id_B)}
        if frames <= object_ids:
            assert pair.distance > -1e-6


def test_plant_positions_assembler_fix_value(world):
    _, station = make_station(world)
    plant = station.plant
    system = PlantPositionsAssembler(plant, [station.robot.arm, station.robot.hand],
                                     station.object_names, station.object_heights())
    context = system.CreateDefaultContext()
    q_robot = _robot_q(station, np.full(7, 0.1))
    system.GetInputPort("robot_positions").FixValue(context, q_robot)
    system.GetInputPort("object_poses").FixValue(context, station.initial_object_poses())
    q = system.GetOutputPort("plant_positions").Eval(context)
    assert q.shape == (plant.num_positions(),)
    plant_context = plant.CreateDefaultContext()
    plant.SetPositions(plant_context, q)
    np.testing.assert_allclose(plant.GetPositions(plant_context, station.robot.arm), 0.1)
    target = plant.GetBodyByName("target").EvalPoseInWorld(plant_context)
    np.testing.assert_allclose(target.translation()[:2], world.objects["target"].pose[:2])


def _physics_station_held_still(text: str, name: str):
    """The physics station of scenario ``text`` with the arm held at its default configuration and
    the hand's actuated joints at zero (desired states fixed): (diagram, station, context)."""
    world = build_world(loads_scenario(text, name), name)
    diagram, station = make_station(world)
    plant = station.plant
    context = diagram.CreateDefaultContext()
    q_arm = plant.GetPositions(plant.GetMyContextFromRoot(context), station.robot.arm)
    diagram.GetInputPort("arm_desired_state").FixValue(context, np.concatenate([q_arm, 0 * q_arm]))
    n_hand = plant.get_desired_state_input_port(station.robot.hand).size()
    diagram.GetInputPort("hand_desired_state").FixValue(context, np.zeros(n_hand))
    return diagram, station, context


def test_physics_station_objects_rest_under_gravity():
    text = textwrap.dedent("""\
        robot: {base: {xyz: [0, 0, 0.6]}}
        furniture:
          - {name: table, type: table, pose: {x: 0.85, y: 0.0, theta_deg: 0}}
        objects:
          - {name: can, type: soda_can, pose: {x: 0.8, y: 0.1, theta_deg: 0}}
        simulation: {object_mode: physics, plant: {time_step: 0.002}}
        """)
    diagram, station, context = _physics_station_held_still(text, "physics.yaml")
    plant = station.plant
    plant_context = plant.GetMyContextFromRoot(context)
    q_arm = plant.GetPositions(plant_context, station.robot.arm)
    simulator = Simulator(diagram, context)
    simulator.AdvanceTo(0.2)
    X_WO = plant.GetBodyByName("can").EvalPoseInWorld(plant_context)
    np.testing.assert_allclose(X_WO.translation(), [0.8, 0.1, 0.73], atol=2e-3)
    # the PD-held, gravity-compensated arm does not sag
    assert np.max(np.abs(plant.GetPositions(plant_context, station.robot.arm) - q_arm)) < 2e-3
    state = diagram.GetOutputPort("plant_state").Eval(context)
    assert state.shape == (plant.num_multibody_states(),)


def test_scenario_camera_renders_the_scene(world):
    diagram, station = make_station(world)
    context = diagram.CreateDefaultContext()
    diagram.GetInputPort("robot_positions").FixValue(context, _robot_q(station, WAM_HOME))
    diagram.GetInputPort("object_poses").FixValue(context, station.initial_object_poses())
    rgb = diagram.GetOutputPort("camera_rgb_image").Eval(context)
    camera = world.camera
    assert rgb.data.shape == (camera.height, camera.width, 4)
    assert np.asarray(rgb.data[..., :3], dtype=float).std() > 20  # not a blank frame
    depth = np.asarray(diagram.GetOutputPort("camera_depth_image").Eval(context).data).squeeze()
    finite = depth[np.isfinite(depth)]
    assert finite.size and 0.5 < np.median(finite) < 3.0  # metres to the table and objects
    # Every object on the table is seen: its body's render label appears in the label image.
    labels = set(np.unique(diagram.GetOutputPort("camera_label_image").Eval(context).data).tolist())
    for name in station.object_names:
        assert int(station.plant.GetBodyByName(name).index()) in labels, name


def test_physics_objects_rest_without_turning():
    """Objects stand on feet around their bases: on its plain base a box on the table touches at
    one point and creeps in yaw (0.6 deg in the first second here, 4 deg by the third), which the
    rearrangement validation read as disturbed neighbours."""
    text = textwrap.dedent("""\
        robot: {base: {xyz: [0, 0, 0.6]}}
        furniture:
          - {name: table, type: table, pose: {x: 0.85, y: 0.0, theta_deg: 0}}
        objects:
          - {name: box, type: large_box, pose: {x: 0.7, y: -0.25, theta_deg: 0}}
          - {name: can, type: soda_can, pose: {x: 0.8, y: 0.1, theta_deg: 0}}
        simulation: {object_mode: physics}
        """)
    diagram, station, context = _physics_station_held_still(text, "rest.yaml")
    plant = station.plant
    plant_context = plant.GetMyContextFromRoot(context)
    Simulator(diagram, context).AdvanceTo(1.0)
    for name, xy in (("box", [0.7, -0.25]), ("can", [0.8, 0.1])):
        X_WO = plant.GetBodyByName(name).EvalPoseInWorld(plant_context)
        np.testing.assert_allclose(X_WO.translation()[:2], xy, atol=1e-3)
        yaw = np.arctan2(X_WO.rotation().matrix()[1, 0], X_WO.rotation().matrix()[0, 0])
        assert abs(np.degrees(yaw)) < 0.1, (name, np.degrees(yaw))
