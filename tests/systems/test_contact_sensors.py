"""ContactSensors on the kinematic station: readings from the scene's geometry, in Drake's
FixValue style (the hand held by IK in a push pose, the box placed relative to the palm)."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from drake_push import DIAGRAMS_DIR
from drake_push.core import se2
from drake_push.core.robot_facts import PUSH_PRESHAPE
from drake_push.estimation.observation import SensorNoise
from drake_push.estimation.trial import EstimationConfig, build_models, touching_pose
from drake_push.plant.kinematics import RobotPlanningModel, push_hand_pose
from drake_push.plant.trajectory import robot_trajectory
from drake_push.scenario.resolve import load_world
from drake_push.station import add_station
from drake_push.systems.contact_sensors import ContactSensors


def _build(world, models, noise=None, seed=0):
    builder = DiagramBuilder()
    station = add_station(builder, world, mode="kinematic")
    sensors = builder.AddNamedSystem("sensors", ContactSensors(
        station.plant, models.layout, {"box": models.outline}, rate_hz=10.0,
        contact_distance=models.config.contact_distance, noise=noise, seed=seed))
    builder.Connect(station.query_object_output, sensors.GetInputPort("query_object"))
    builder.ExportInput(station.robot_positions_input, "robot_positions")
    builder.ExportInput(station.object_poses_input, "object_poses")
    builder.ExportOutput(sensors.GetOutputPort("contacts"), "contacts")
    builder.ExportOutput(sensors.GetOutputPort("hand_pose"), "hand_pose")
    return builder.Build(), station, sensors


@pytest.fixture(scope="module")
def scene():
    world = load_world(DIAGRAMS_DIR / "mpf_push.yaml")
    models = build_models(EstimationConfig(patches=3, contact_distance=0.002, n_theta=36, spacing=0.002))
    box = world.object("box")
    X_WH = push_hand_pose([box.pose[0] - 0.15, box.pose[1], box.z + 0.06], 0.0)
    ik = RobotPlanningModel(world, PUSH_PRESHAPE, include_objects=False).solve_ik(X_WH)
    assert ik.success, ik.reason
    diagram, station, sensors = _build(world, models)
    q = robot_trajectory(station.plant, station.robot, [0.0], ik.q[None], [PUSH_PRESHAPE]).value(0.0)
    return world, models, q.ravel(), diagram, sensors


def _context(diagram, q, X_WO):
    context = diagram.CreateDefaultContext()
    diagram.GetInputPort("robot_positions").FixValue(context, q)
    diagram.GetInputPort("object_poses").FixValue(context, X_WO)
    return context


def test_hand_pose_is_the_planar_palm_pose(scene):
    world, _, q, diagram, _ = scene
    box = world.object("box")
    context = _context(diagram, q, box.pose)
    X_Wh = diagram.GetOutputPort("hand_pose").Eval(context)
    np.testing.assert_allclose(X_Wh[:2], [box.pose[0] - 0.15, box.pose[1]], atol=2e-3)
    assert abs(X_Wh[2]) < 2e-2


@pytest.mark.parametrize("y, theta, gap", [(0.0, 0.0, 0.0005), (0.025, 0.35, 0.0005), (-0.02, -0.2, 0.001),
                                           (0.0, 0.0, 0.006)])
def test_readings_match_the_planar_model(scene, y, theta, gap):
    _, models, q, diagram, sensors = scene
    context = _context(diagram, q, np.zeros(3))
    X_Wh = diagram.GetOutputPort("hand_pose").Eval(context)
    X_HO = touching_pose(models, y, theta, gap)
    diagram.GetInputPort("object_poses").FixValue(context, se2.compose(X_Wh, X_HO))
    query = sensors.GetInputPort("query_object").Eval(sensors.GetMyContextFromRoot(context))
    got = sensors.read(query)
    expected = models.observation.contacts(X_HO[None])[0]
    assert got.tolist() == expected.tolist()
    assert got.any() == (gap < models.config.contact_distance)


def test_periodic_readings_with_noise_are_reproducible(scene):
    world, models, q, _, _ = scene
    noise = SensorNoise(0.3, 0.3)
    runs = []
    for seed in (1, 1, 2):
        diagram, _, _ = _build(world, models, noise, seed)
        simulator = Simulator(diagram)
        context = simulator.get_mutable_context()
        diagram.GetInputPort("robot_positions").FixValue(context, q)
        diagram.GetInputPort("object_poses").FixValue(context, world.object("box").pose)
        readings = []
        for k in range(5):
            simulator.AdvanceTo(0.1 * k + 0.05)
            readings.append(diagram.GetOutputPort("contacts").Eval(context).copy())
        runs.append(np.array(readings))
    assert set(np.unique(runs[0])) <= {0.0, 1.0}
    np.testing.assert_array_equal(runs[0], runs[1])
    assert not np.array_equal(runs[0], runs[2])
    # The box is far from the hand: every 1 is a false positive, at about the given rate.
    assert 0.15 < runs[0].mean() < 0.45
