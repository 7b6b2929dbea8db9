"""The closed loop composed by hand, as a user would: the physics station, the hand's contact
sensors, the MPF and the push-grasp planner system connected by port name in a DiagramBuilder and
run with a Simulator; the push stops early and the bottle ends in the hand."""

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from drake_push.core.robot_facts import WAM_HOME
from drake_push.estimation.trial import build_models
from drake_push.planning.push_grasp import GraspPlanner
from drake_push.scenario.resolve import build_world
from drake_push.scenario.schema import loads_scenario
from drake_push.station import add_station, connect_planner
from drake_push.systems import ContactPoseEstimator, ContactSensors, PushGraspPlannerSystem
from drake_push.validation.feedback_grasp import SENSOR_NOISE, estimation_config, grasped, prior_belief

SCENE = """
robot: {base: {xyz: [0.0, 0.0, 0.60]}}
furniture: [{name: table, type: table, pose: {x: 0.85, y: 0.0}}]
objects: [{name: bottle, type: juice_bottle, pose: {x: 0.74, y: 0.0}}]
simulation: {object_mode: physics, plant: {time_step: 0.002}}
"""


def test_closed_loop_stops_the_push_early_and_grasps():
    world = build_world(loads_scenario(SCENE))
    # The belief: 2 cm / 0.2 rad around a mean 1 cm off the true bottle.
    prior = prior_belief(world.object("bottle").pose + np.array([0.01, -0.01, 0.0]), 0.02, 0.2, 80,
                         np.random.default_rng(3))
    planner = GraspPlanner(world, "bottle", proximals=(0.5,))
    models = build_models(estimation_config(world, "bottle", planner.preshapes[0]))

    builder = DiagramBuilder()
    station = add_station(builder, world)
    sensors = builder.AddNamedSystem("sensors", ContactSensors(
        station.plant, models.layout, {"bottle": models.outline}, 25.0, 0.002, SENSOR_NOISE))
    estimator = builder.AddNamedSystem("estimator", ContactPoseEstimator(
        models.filter("mpf", 80), prior, 25.0, start_time=2.8, object_name="bottle"))
    system = builder.AddNamedSystem("planner", PushGraspPlannerSystem(
        planner, station.plant, station.robot, capture_fraction=0.7, feedback=True))
    builder.Connect(station.query_object_output, sensors.GetInputPort("query_object"))
    builder.Connect(sensors.GetOutputPort("hand_pose"), estimator.GetInputPort("hand_pose"))
    builder.Connect(sensors.GetOutputPort("contacts"), estimator.GetInputPort("contacts"))
    builder.Connect(estimator.GetOutputPort("object_estimates"), system.GetInputPort("object_estimates"))
    connect_planner(builder, station, system)  # commands in, measured arm positions back
    diagram = builder.Build()

    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    plant = station.plant
    plant.SetPositions(plant.GetMyMutableContextFromRoot(context), station.robot.arm, WAM_HOME)
    simulator.Initialize()
    own = system.GetMyContextFromRoot(context)
    planned = system.execution(own).push.distance
    while not system.execution(own).status.finished and context.get_time() < 30.0:  # replans go on
        simulator.AdvanceTo(context.get_time() + 0.5)
    status = system.GetOutputPort("plan_status").Eval(own)
    assert status.ok and status.finished and status.action == "done", status
    assert estimator.state(estimator.GetMyContextFromRoot(context)).updates > 20
    assert system.pushed(own) < planned - 0.02  # Fig. 6.1: d' < d
    loop = type("Loop", (), {"station": station, "planner": system})
    assert grasped(loop, context, "bottle")
