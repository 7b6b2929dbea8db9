"""FramePlanarPose: a geometry frame's planar pose from the SceneGraph's QueryObject."""

import math

import numpy as np
import pytest
from pydrake.geometry import Box
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph, CoulombFriction
from pydrake.multibody.tree import SpatialInertia, UnitInertia
from pydrake.systems.framework import DiagramBuilder

from drake_push.systems import FramePlanarPose


@pytest.mark.parametrize("axis", [0, 2])
def test_output_is_the_planar_pose_of_the_frame(axis):
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, 0.0)
    body = plant.AddRigidBody("box", SpatialInertia(1.0, np.zeros(3), UnitInertia.SolidBox(0.1, 0.1, 0.1)))
    plant.RegisterCollisionGeometry(body, RigidTransform(), Box(0.1, 0.1, 0.1), "box", CoulombFriction())
    plant.Finalize()
    system = builder.AddSystem(FramePlanarPose(plant.GetBodyFrameIdOrThrow(body.index()), axis=axis))
    builder.Connect(scene_graph.get_query_output_port(), system.get_input_port())
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    # Yaw 0.7 about z; with axis 2 the frame's z axis is tipped into the plane first (pitch pi / 2).
    rpy = RollPitchYaw(0.0, 0.0 if axis == 0 else math.pi / 2, 0.7)
    plant.SetFreeBodyPose(plant.GetMyMutableContextFromRoot(context), body,
                          RigidTransform(rpy, [0.4, -0.2, 0.75]))
    X_WF = system.GetOutputPort("X_WF").Eval(system.GetMyContextFromRoot(context))
    np.testing.assert_allclose(X_WF, [0.4, -0.2, 0.7], atol=1e-12)


def test_hand_outputs_the_planned_hand_pose():
    """FramePlanarPose.hand in a kinematic station at a planned push's waypoints gives the plan's X_Wh."""
    from drake_push import DIAGRAMS_DIR
    from drake_push.planning.straight_push import plan_straight_push
    from drake_push.scenario.resolve import load_world
    from drake_push.station import add_station

    world = load_world(DIAGRAMS_DIR / "table_push.yaml")
    plan = plan_straight_push(world, world.scenario.task.push)
    assert plan.success, plan.reason
    builder = DiagramBuilder()
    station = add_station(builder, world, mode="kinematic")
    hand = builder.AddSystem(FramePlanarPose.hand(station.plant))
    builder.Connect(station.query_object_output, hand.get_input_port())
    builder.ExportInput(station.robot_positions_input, "q")
    builder.ExportInput(station.object_poses_input, "objects")
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    diagram.GetInputPort("objects").FixValue(context, station.initial_object_poses())
    q_hand = np.zeros(station.plant.num_positions(station.robot.hand))
    for k in (0, len(plan.q_arm) - 1):
        diagram.GetInputPort("q").FixValue(context, np.concatenate([plan.q_arm[k], q_hand]))
        X_Wh = hand.GetOutputPort("X_WF").Eval(hand.GetMyContextFromRoot(context))
        np.testing.assert_allclose(X_Wh[:2], plan.X_Wh[k][:2], atol=1e-3)
        # the IK holds the palm's heading to within its orientation tolerance (about a degree)
        assert abs(math.remainder(X_Wh[2] - plan.X_Wh[k][2], 2 * math.pi)) < 0.02
