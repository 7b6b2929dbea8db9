"""SE(2) planar poses: group identities, batching, the RigidTransform round trip, angle wrapping."""

import math

import numpy as np
import pytest
from pydrake.math import RigidTransform, RollPitchYaw

from drake_push.core import se2


def _poses(n: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.column_stack([rng.uniform(-1, 1, (n, 2)), rng.uniform(-np.pi, np.pi, n)])


def _close(A: np.ndarray, B: np.ndarray) -> None:
    """Poses equal, angles compared modulo 2 pi."""
    np.testing.assert_allclose(A[..., :2], B[..., :2], atol=1e-12)
    np.testing.assert_allclose(se2.wrap(A[..., 2] - B[..., 2]), 0.0, atol=1e-12)


def test_inverse_composes_to_identity():
    X = _poses(20)
    _close(se2.compose(X, se2.inverse(X)), np.zeros((20, 3)))
    _close(se2.compose(se2.inverse(X), X), np.zeros((20, 3)))
    _close(se2.inverse(se2.inverse(X)), X)


def test_compose_is_associative_and_relative_inverts_it():
    A, B, C = _poses(10, 1), _poses(10, 2), _poses(10, 3)
    _close(se2.compose(se2.compose(A, B), C), se2.compose(A, se2.compose(B, C)))
    _close(se2.relative(A, se2.compose(A, B)), B)
    _close(se2.relative(A, B), se2.compose(se2.inverse(A), B))


def test_one_against_many_fast_path_matches_the_general_one():
    X_WA, X_WB = _poses(1, 4)[0], _poses(30, 5)
    general = se2.compose(np.broadcast_to(X_WA, X_WB.shape), X_WB)
    np.testing.assert_allclose(se2.compose(X_WA, X_WB), general, atol=1e-15)
    np.testing.assert_allclose(se2.relative(X_WA, X_WB),
                               se2.relative(np.broadcast_to(X_WA, X_WB.shape), X_WB), atol=1e-15)


def test_batched_shapes_broadcast():
    A, B = _poses(6).reshape(2, 3, 3), _poses(3, 7)
    assert se2.compose(A, B).shape == (2, 3, 3)
    assert se2.relative(A[:, :1], B).shape == (2, 3, 3)
    assert se2.inverse(A).shape == (2, 3, 3)
    p = np.random.default_rng(0).normal(size=(5, 2))
    assert se2.transform_points(A, p).shape == (2, 3, 5, 2)
    assert se2.rotate(np.zeros((4, 1)), p).shape == (4, 5, 2)


def test_transform_points_and_rotate_match_the_rotation_matrix():
    X, p = np.array([0.3, -0.2, 0.7]), np.array([[1.0, 2.0], [-0.5, 0.25]])
    c, s = math.cos(0.7), math.sin(0.7)
    expected = p @ np.array([[c, s], [-s, c]]) + X[:2]
    np.testing.assert_allclose(se2.transform_points(X, p), expected, atol=1e-15)
    np.testing.assert_allclose(se2.rotate(0.7, p), expected - X[:2], atol=1e-15)


def test_unwrapped_forms_keep_the_angle_sum():
    A, B = np.array([0.1, 0.2, 3.0]), np.array([0.0, 0.0, 3.0])
    assert se2.compose_unwrapped(A, B)[2] == 6.0
    assert se2.inverse_unwrapped(A)[2] == -3.0
    _close(se2.compose_unwrapped(A, B), se2.compose(A, B))
    _close(se2.inverse_unwrapped(_poses(8)), se2.inverse(_poses(8)))


@pytest.mark.parametrize("theta", [0.0, 1.0, -3.0, 3.1])
def test_rigid_transform_round_trip(theta):
    X_WO = np.array([0.4, -0.3, theta])
    X = se2.to_transform(X_WO, z=0.8)
    assert X.translation()[2] == 0.8
    np.testing.assert_allclose(se2.from_transform(X), X_WO, atol=1e-15)
    # The composition of planar poses is the composition of their transforms.
    X_OB = np.array([0.1, 0.2, 0.5])
    np.testing.assert_allclose(se2.from_transform(X @ se2.to_transform(X_OB)),
                               se2.compose(X_WO, X_OB), atol=1e-12)


def test_from_transform_axis_two_reads_the_heading_of_the_z_axis():
    # The hand frame H: its +z (the palm normal) is the planar frame h's +x.
    X_WH = RigidTransform(RollPitchYaw(0.0, math.pi / 2, 0.6), [0.5, 0.1, 0.9])
    np.testing.assert_allclose(se2.from_transform(X_WH, axis=2), [0.5, 0.1, 0.6], atol=1e-12)


def test_wrap_range():
    th = np.linspace(-20, 20, 4001)
    w = se2.wrap(th)
    assert ((w >= -np.pi) & (w < np.pi)).all()
    np.testing.assert_allclose(np.cos(w), np.cos(th), atol=1e-12)
    np.testing.assert_allclose(np.sin(w), np.sin(th), atol=1e-12)
    assert se2.wrap(2 * np.pi + 0.1) == pytest.approx(0.1)
    assert se2.wrap(np.pi) == pytest.approx(-np.pi)
