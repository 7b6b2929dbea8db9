"""PlanarPoseSource: stacked planar object poses along a trajectory, held after its end."""

import numpy as np
from pydrake.trajectories import PiecewisePolynomial

from drake_push.systems.plan_source import PlanarPoseSource


def test_planar_pose_source_follows_and_holds_its_trajectory():
    traj = PiecewisePolynomial.FirstOrderHold([0.0, 1.0], np.array([[0.0, 1.0], [0.0, 2.0], [0.0, -1.0]]))
    source = PlanarPoseSource(traj)
    context = source.CreateDefaultContext()
    for t, expected in ((0.5, [0.5, 1.0, -0.5]), (5.0, [1.0, 2.0, -1.0]), (-1.0, [0.0, 0.0, 0.0])):
        context.SetTime(t)
        np.testing.assert_allclose(source.GetOutputPort("object_poses").Eval(context), expected)
