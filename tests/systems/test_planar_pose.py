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
