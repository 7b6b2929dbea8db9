"""IK for hand poses and straight hand paths, arm collision checks."""

import math

import numpy as np
import pytest

from drake_push import DIAGRAMS_DIR
from drake_push.core.errors import InputError
from drake_push.core.robot_facts import PUSH_PRESHAPE
from drake_push.plant.kinematics import RobotPlanningModel, push_hand_pose
from drake_push.scenario.resolve import load_world


@pytest.fixture(scope="module")
def model():
    return RobotPlanningModel(load_world(DIAGRAMS_DIR / "table_push.yaml"), PUSH_PRESHAPE)


def test_push_hand_pose_axes():
    X = push_hand_pose([0.5, 0.1, 0.8], math.pi / 2)
    R = X.rotation().matrix()
    np.testing.assert_allclose(R[:, 2], [0, 1, 0], atol=1e-12)  # palm normal along the push
    np.testing.assert_allclose(R[:, 1], [0, 0, 1], atol=1e-12)  # H's y up
    np.testing.assert_allclose(R[:, 0], [-1, 0, 0], atol=1e-12)  # fingers 1/2 to the left


def test_ik_reaches_a_push_pose(model):
    X_WH = push_hand_pose([0.68, -0.05, 0.79], 0.2)
    result = model.solve_ik(X_WH)
    assert result.success, result.reason
    X = model.hand_pose(result.q)
    assert np.abs(X.translation() - X_WH.translation()).max() < 1.01e-3  # a 1 mm box
    angle = (X.rotation().inverse() @ X_WH.rotation()).ToAngleAxis().angle()
    assert angle < 1.1e-2
    lower = model.plant.GetPositionLowerLimits()[:7]
    upper = model.plant.GetPositionUpperLimits()[:7]
    assert np.all(result.q >= lower - 1e-6) and np.all(result.q <= upper + 1e-6)


def test_ik_reports_unreachable_pose(model):
    result = model.solve_ik(push_hand_pose([2.5, 0.0, 0.8], 0.0), restarts=2)
    assert not result.success
    assert "IK failed" in result.reason


def test_straight_path_is_continuous_and_on_the_line(model):
    X0 = push_hand_pose([0.66, 0.02, 0.79], 0.0)
    path = model.straight_path(X0, [1.0, 0.0, 0.0], 0.08, step=0.01)
    assert path.success, path.reason
    assert len(path.q) == 9
    assert np.max(np.abs(np.diff(path.q, axis=0))) < 0.25
    for q, X in zip(path.q, path.X_WH, strict=True):
        assert np.abs(model.hand_pose(q).translation() - X.translation()).max() < 1.01e-3
    with pytest.raises(InputError):
        model.straight_path(X0, [0.0, 0.0, 0.0], 0.1)


def test_collision_checks_find_the_table(model):
    free = model.solve_ik(push_hand_pose([0.66, 0.02, 0.85], 0.0))
    assert free.success
    assert model.collision_free(free.q)
    sunk = model.solve_ik(push_hand_pose([0.66, 0.02, 0.70], 0.0))  # palm centre below the table top
    assert sunk.success, sunk.reason
    assert not model.collision_free(sunk.q)
    bodies = {name for pair in model.colliding_bodies(sunk.q) for name in pair}
    assert "table" in bodies
    ok, bad = model.path_collision_free(np.array([free.q, sunk.q]))
    assert not ok and bad == 0


def test_track_reaches_the_pose_near_the_seed_within_the_limits(model):
    X0 = push_hand_pose([0.66, 0.02, 0.79], 0.0)
    q0 = model.solve_ik(X0).q
    X1 = push_hand_pose([0.69, 0.04, 0.78], 0.05)
    tracked = model.track(X1, q0)
    assert tracked is not None and tracked.success
    X = model.hand_pose(tracked.q)
    assert np.linalg.norm(X.translation() - X1.translation()) < 1e-4
    assert (X.rotation().inverse() @ X1.rotation()).ToAngleAxis().angle() < 1e-3
    solved = model.solve_ik(X1, q0, stay_close=10.0)
    # the minimum-norm change is no farther from the seed than SNOPT's stay-close answer (+ its tolerance)
    assert np.linalg.norm(tracked.q - q0) <= np.linalg.norm(solved.q - q0) + 0.02
    lower, upper = model.plant.GetPositionLowerLimits()[:7], model.plant.GetPositionUpperLimits()[:7]
    assert np.all(tracked.q >= lower) and np.all(tracked.q <= upper)
    assert model.track(push_hand_pose([2.5, 0.0, 0.8], 0.0), q0) is None  # out of reach: no answer


def test_track_holds_a_joint_at_its_limit(model):
    lower, upper = model.plant.GetPositionLowerLimits()[:7], model.plant.GetPositionUpperLimits()[:7]
    X0 = push_hand_pose([0.66, 0.02, 0.79], 0.0)
    path = model.straight_path(X0, [0.0, -1.0, 0.0], 0.25, step=0.01)
    assert path.success, path.reason
    assert np.all(path.q >= lower - 1e-12) and np.all(path.q <= upper + 1e-12)
    assert np.any(np.isclose(path.q, lower) | np.isclose(path.q, upper))  # the path meets a limit
    for q, X in zip(path.q, path.X_WH, strict=True):
        assert np.abs(model.hand_pose(q).translation() - X.translation()).max() < 1.01e-3
