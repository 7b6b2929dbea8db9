"""Pose estimates from label and depth images (estimation/camera.py): the measurement on
synthetic images and the stated noise model."""

import math

import numpy as np
import pytest
import shapely

from drake_push.core.objects import object_types
from drake_push.estimation.camera import CameraNoise, DepthCamera, estimate_pose, estimate_poses

TABLE_Z = 0.73


@pytest.fixture(scope="module")
def types():
    return object_types()


def _top_points(otype, X, n=40):
    """Points of the object's top face at planar pose X (what a camera above would see)."""
    sec = otype.section()
    x0, y0, x1, y1 = sec.bounds
    gx, gy = np.meshgrid(np.linspace(x0, x1, n), np.linspace(y0, y1, n))
    p = np.column_stack([gx.ravel(), gy.ravel()])
    p = p[shapely.contains_xy(sec, p[:, 0], p[:, 1])]
    c, s = math.cos(X[2]), math.sin(X[2])
    w = np.column_stack([c * p[:, 0] - s * p[:, 1] + X[0], s * p[:, 0] + c * p[:, 1] + X[1]])
    side = np.column_stack([w[:5], np.full(5, TABLE_Z + 0.05)])  # a few side points, below the top
    return np.vstack([np.column_stack([w, np.full(len(w), TABLE_Z + otype.height)]), side])


@pytest.mark.parametrize("theta", [0.0, 0.4, -1.2, 2.9])
def test_box_pose_from_its_top_face(types, theta):
    box = types["large_box"]
    X = np.array([0.8, -0.2, theta])
    prior = X + np.array([0.03, -0.02, 0.2])  # the prior only picks theta's multiple of pi
    est = estimate_pose(_top_points(box, X), box, TABLE_Z, prior)
    assert np.hypot(*(est[:2] - X[:2])) < 2e-3
    d = (est[2] - X[2] + math.pi) % (2 * math.pi) - math.pi
    assert abs(d) < 0.02


def test_round_objects_keep_the_prior_theta_and_the_unseen_are_left_out(types):
    can = types["soda_can"]
    est = estimate_pose(_top_points(can, np.array([1.0, 0.1, 0.0])), can, TABLE_Z, np.array([0.9, 0.0, 0.7]))
    assert np.hypot(est[0] - 1.0, est[1] - 0.1) < 2e-3 and est[2] == pytest.approx(0.7)
    few = _top_points(can, np.array([1.0, 0.1, 0.0]))[:5]
    assert estimate_pose(few, can, TABLE_Z, np.zeros(3)) is None


def test_backprojection_inverts_the_pinhole_model(types):
    # a camera 1.2 m above a plane at z = TABLE_Z looking straight down (+z_D = -z_W)
    X_WD = np.eye(4)
    X_WD[:3, :3] = np.diag([1.0, -1.0, -1.0])
    X_WD[:3, 3] = [0.8, 0.0, TABLE_Z + 1.2]
    cam = DepthCamera(500.0, 500.0, 320.0, 240.0, X_WD)
    depth = np.full((480, 640), 1.2, dtype=np.float32)
    labels = np.zeros((480, 640), dtype=np.int16)
    labels[200:260, 300:360] = 5
    depth[200:260, 300:360] = 1.2 - types["soda_can"].height  # the can's top
    pts = cam.backproject(depth, labels == 5)
    assert np.allclose(pts[:, 2], TABLE_Z + types["soda_can"].height, atol=1e-5)
    centre = pts[:, :2].mean(axis=0)
    # pixel (329.5, 229.5) is 9.5 px right of and 10.5 px above the principal point
    assert centre == pytest.approx([0.8 + 9.5 * (1.2 - 0.122) / 500, 10.5 * (1.2 - 0.122) / 500], abs=1e-4)
    est = estimate_poses(labels, depth, cam, {"can": (5, types["soda_can"], TABLE_Z, np.zeros(3))})
    assert set(est) == {"can"}


def test_noise_model_draws_what_it_states():
    noise = CameraNoise(sigma_xy=0.005, sigma_theta=0.02, samples=10)
    rng = np.random.default_rng(0)
    X = np.array([0.8, 0.1, 0.3])
    draws = np.array([noise.corrupt(X, rng) for _ in range(4000)])
    assert np.std(draws[:, :2], axis=0) == pytest.approx([0.005, 0.005], rel=0.08)
    assert np.std(draws[:, 2]) == pytest.approx(0.02, rel=0.08)
    assert np.abs(draws.mean(axis=0) - X).max() < 1e-3
    b = noise.belief(X, rng)
    assert b.shape == (10, 3) and np.allclose(b[0], X) and np.std(b[1:, 0]) > 0
    with pytest.raises(ValueError):
        CameraNoise(sigma_xy=-1.0)


def test_a_partly_hidden_top_is_fitted_where_the_prior_says(types):
    """One of a dumbbell's two plates hidden (the arm, a taller neighbour): the seen plate's
    centroid alone would put the dumbbell 11 cm along its bar; the fit from the prior finds it."""
    bell = types["dumbbell"]
    X = np.array([0.73, -0.04, -0.75])
    pts = _top_points(bell, X)
    top = pts[pts[:, 2] > TABLE_Z + 0.1]
    c, s = math.cos(X[2]), math.sin(X[2])
    d = top[:, :2] - X[:2]
    p_O = np.column_stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]])
    top = top[np.abs(p_O[:, 0]) >= 0.08]  # the plates' tops (the bar is lower)
    axis = np.array([math.cos(X[2]), math.sin(X[2])])
    one_plate = top[(top[:, :2] - X[:2]) @ axis > 0]
    est = estimate_pose(one_plate, bell, TABLE_Z, X + np.array([0.01, -0.008, 0.03]))
    assert np.hypot(*(est[:2] - X[:2])) < 5e-3
    assert abs((est[2] - X[2] + math.pi) % (2 * math.pi) - math.pi) < 0.05
    # nothing hidden: the centroid estimate, whatever the prior
    full = estimate_pose(top, bell, TABLE_Z, X + np.array([0.05, 0.05, 0.1]))
    assert np.hypot(*(full[:2] - X[:2])) < 2e-3
