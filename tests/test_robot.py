"""Robot utilities: preshapes, the hand footprint from the model, IK, collision checks."""

import math

import numpy as np
import pytest
import shapely
from pydrake.math import RigidTransform

from drake_push import DIAGRAMS_DIR
from drake_push.core.errors import InputError
from drake_push.core.robot_facts import BH_PALM_RADIUS, OPEN_HAND, PUSH_PRESHAPE, Preshape
from drake_push.plant.hand import aperture, fingertip_positions_H, hand_footprint, preshape_for_aperture
from drake_push.plant.kinematics import RobotPlanningModel, push_hand_pose
from drake_push.plant.trajectory import robot_trajectory
from drake_push.scenario.resolve import load_world


@pytest.fixture(scope="module")
def model():
    return RobotPlanningModel(load_world(DIAGRAMS_DIR / "table_push.yaml"), PUSH_PRESHAPE)


@pytest.mark.parametrize(("proximal", "span"), [(0.0, 0.32), (0.5, 0.24), (1.0, 0.13)])
def test_aperture_matches_published_finger_spans(proximal, span):
    # Barrett: 0.32 m fully open, 0.24 m at 0.5 rad and 0.13 m at 1.0 rad of proximal flex.
    assert aperture(Preshape(0.0, proximal)) == pytest.approx(span, abs=0.01)


def test_preshape_for_aperture_inverts_aperture():
    for width in (0.08, 0.15, 0.22, 0.30):
        assert aperture(preshape_for_aperture(width)) == pytest.approx(width, abs=1e-4)
    with pytest.raises(InputError, match="outside the hand's range"):
        preshape_for_aperture(0.5)


def test_footprint_comes_from_the_hand_geometry():
    fp = hand_footprint(OPEN_HAND)
    assert len(fp.polygons) == len(fp.names) >= 7
    palm = fp.polygons[next(i for i, n in enumerate(fp.names) if "palm" in n)]
    # The palm cylinder projects to a rectangle as wide as the palm, behind the palm face.
    assert np.ptp(palm[:, 1]) == pytest.approx(2 * BH_PALM_RADIUS, abs=1e-3)
    assert palm[:, 0].max() == pytest.approx(0.0, abs=1e-6)
    for poly in fp.polygons:  # convex, counter-clockwise
        assert shapely.Polygon(poly).is_valid
        assert shapely.Polygon(poly).exterior.is_ccw
    # Each fingertip (FK of the model's tip frames) lies on its distal link's outline.
    tips_H = fingertip_positions_H(OPEN_HAND)
    union = shapely.union_all([shapely.Polygon(p) for p in fp.polygons])
    for p_H in tips_H:
        assert union.buffer(1e-3).covers(shapely.Point(p_H[2], p_H[0]))  # (x_h, y_h) = (z_H, x_H)


def test_footprint_follows_the_preshape_and_the_band():
    open_print = shapely.union_all([shapely.Polygon(p) for p in hand_footprint(OPEN_HAND).polygons])
    closed = shapely.union_all([shapely.Polygon(p) for p in hand_footprint(Preshape(0, 1.0)).polygons])
    width = [np.ptp(np.asarray(g.exterior.coords)[:, 1]) for g in (open_print, closed)]
    assert width[0] > width[1]
    # Fingers 1 and 2 sit 25 mm above and below the palm centre: a thin band between them misses them.
    thin = hand_footprint(OPEN_HAND, band=(-0.005, 0.005))
    assert not any("finger_1" in n or "finger_2" in n for n in thin.names)
    assert any("finger_3" in n for n in thin.names)
    with pytest.raises(InputError):
        hand_footprint(Preshape(0.0, math.nan))
    with pytest.raises(InputError):
        hand_footprint(Preshape(0.0, 3.0))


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
