"""Whole-robot joint trajectories for the plan sources."""

import numpy as np
import pytest
from pydrake.math import RigidTransform

from drake_push import DIAGRAMS_DIR
from drake_push.core.errors import InputError
from drake_push.core.robot_facts import OPEN_HAND, PUSH_PRESHAPE, Preshape
from drake_push.plant.kinematics import RobotPlanningModel
from drake_push.plant.trajectory import robot_trajectory
from drake_push.scenario.resolve import load_world


@pytest.fixture(scope="module")
def model():
    return RobotPlanningModel(load_world(DIAGRAMS_DIR / "table_push.yaml"), PUSH_PRESHAPE)


def test_robot_trajectory_holds_the_preshape(model):
    q = np.array([np.zeros(7), np.full(7, 0.1)])
    traj = robot_trajectory(model.plant, model.robot, [0.0, 1.0], q, [OPEN_HAND, Preshape(0, 0.9)])
    mid = traj.value(0.5).ravel()
    np.testing.assert_allclose(mid[:7], 0.05)
    assert mid.shape == (model.plant.num_positions(model.robot.arm)
                         + model.plant.num_positions(model.robot.hand),)
    with pytest.raises(InputError):
        robot_trajectory(model.plant, model.robot, [1.0, 0.0], q, [OPEN_HAND, OPEN_HAND])
    assert isinstance(model.hand_pose(q[0]), RigidTransform)
