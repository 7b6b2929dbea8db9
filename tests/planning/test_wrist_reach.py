"""WristReach: the exact necessary condition of IK (the wrist centre within the elbow's range of the
shoulder), for push poses and for any hand pose."""

import numpy as np
import pytest
from pydrake.math import RigidTransform, RollPitchYaw

from drake_push import DIAGRAMS_DIR
from drake_push.core.robot_facts import PUSH_PRESHAPE
from drake_push.planning.arm_check import WristReach
from drake_push.plant.kinematics import RobotPlanningModel, push_hand_pose
from drake_push.scenario.resolve import load_world


@pytest.fixture(scope="module")
def model():
    return RobotPlanningModel(load_world(DIAGRAMS_DIR / "table_push.yaml"), PUSH_PRESHAPE)


def test_every_pose_ik_reaches_passes_and_far_ones_fail(model):
    wrist = WristReach.of(model)
    rng = np.random.default_rng(0)
    for _ in range(12):  # hand poses of random configurations: IK's own answers must pass
        q = rng.uniform(model.plant.GetPositionLowerLimits()[:7], model.plant.GetPositionUpperLimits()[:7])
        assert wrist.reaches(model.hand_pose(q))
    X = push_hand_pose([0.66, 0.02, 0.79], 0.3)
    assert wrist.reaches(X) == bool(wrist.reachable(np.array([0.66, 0.02]), np.array(0.3), 0.79))
    p_far = model.hand_pose(np.zeros(7)).translation() + np.array([2.0, 0.0, 0.0])
    far = RigidTransform(RollPitchYaw(0.3, -0.2, 1.0), p_far)
    assert not wrist.reaches(far)
    assert not model.solve_ik(far, restarts=1).success
