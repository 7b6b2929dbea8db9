"""SE(2): planar poses (x, y, theta) as arrays (..., 3), the one module for planar pose math.

X_AB composes as X_AC = X_AB * X_BC, like Drake's RigidTransform, but batched
over leading dimensions so that particle sets, uncertainty samples and grids
need no Python loops. Angles are wrapped to [-pi, pi). Planar poses are named
like Drake's (``X_WO``: object frame O in the world plane W; ``X_Wh``: the
planar hand frame h); 3-D poses are :class:`pydrake.math.RigidTransform`, and
:func:`to_transform` / :func:`from_transform` convert between the two (a
planar frame at height z, rotated about the world's z axis).
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix


def wrap(theta: np.ndarray | float) -> np.ndarray:
    """Angles wrapped to [-pi, pi)."""
    return (np.asarray(theta) + np.pi) % (2 * np.pi) - np.pi


def _wrap_inplace(theta: np.ndarray) -> np.ndarray:
    theta += np.pi
    np.mod(theta, 2 * np.pi, out=theta)
    theta -= np.pi
    return theta


def _one_many(X_A: np.ndarray, X_B: np.ndarray) -> bool:
    """One pose against a stack of poses (N, 3): the filters' case, done with scalars."""
    return X_A.shape == (3,) and X_B.ndim == 2 and X_B.shape[1] == 3


def compose(X_AB: np.ndarray, X_BC: np.ndarray) -> np.ndarray:
    """X_AC = X_AB * X_BC (broadcast over leading dimensions)."""
    X_AB, X_BC = np.asarray(X_AB, dtype=float), np.asarray(X_BC, dtype=float)
    if _one_many(X_AB, X_BC):
        c, s = math.cos(X_AB[2]), math.sin(X_AB[2])
        out = np.empty(X_BC.shape)
        x, y = X_BC[:, 0], X_BC[:, 1]
        out[:, 0] = c * x - s * y + X_AB[0]
        out[:, 1] = s * x + c * y + X_AB[1]
        np.add(X_BC[:, 2], X_AB[2], out=out[:, 2])
        _wrap_inplace(out[:, 2])
        return out
    shape = np.broadcast_shapes(X_AB.shape, X_BC.shape)
    out = np.empty(shape)
    c, s = np.cos(X_AB[..., 2]), np.sin(X_AB[..., 2])
    x, y = X_BC[..., 0], X_BC[..., 1]
    out[..., 0] = X_AB[..., 0] + c * x - s * y
    out[..., 1] = X_AB[..., 1] + s * x + c * y
    out[..., 2] = X_AB[..., 2] + X_BC[..., 2]
    _wrap_inplace(out[..., 2])
    return out


def inverse(X_AB: np.ndarray) -> np.ndarray:
    """X_BA."""
    X = np.asarray(X_AB, dtype=float)
    out = np.empty(X.shape)
    c, s = np.cos(X[..., 2]), np.sin(X[..., 2])
    out[..., 0] = -(c * X[..., 0] + s * X[..., 1])
    out[..., 1] = s * X[..., 0] - c * X[..., 1]
    out[..., 2] = -X[..., 2]
    _wrap_inplace(out[..., 2])
    return out


def relative(X_WA: np.ndarray, X_WB: np.ndarray) -> np.ndarray:
    """X_AB = X_WA^-1 * X_WB."""
    X_WA, X_WB = np.asarray(X_WA, dtype=float), np.asarray(X_WB, dtype=float)
    if _one_many(X_WA, X_WB):
        c, s = math.cos(X_WA[2]), math.sin(X_WA[2])
        out = np.empty(X_WB.shape)
        dx, dy = X_WB[:, 0] - X_WA[0], X_WB[:, 1] - X_WA[1]
        out[:, 0] = c * dx + s * dy
        out[:, 1] = c * dy - s * dx
        np.subtract(X_WB[:, 2], X_WA[2], out=out[:, 2])
        _wrap_inplace(out[:, 2])
        return out
    shape = np.broadcast_shapes(X_WA.shape, X_WB.shape)
    out = np.empty(shape)
    c, s = np.cos(X_WA[..., 2]), np.sin(X_WA[..., 2])
    dx, dy = X_WB[..., 0] - X_WA[..., 0], X_WB[..., 1] - X_WA[..., 1]
    out[..., 0] = c * dx + s * dy
    out[..., 1] = c * dy - s * dx
    out[..., 2] = X_WB[..., 2] - X_WA[..., 2]
    _wrap_inplace(out[..., 2])
    return out


def compose_unwrapped(X_AB: np.ndarray, X_BC: np.ndarray) -> np.ndarray:
    """X_AC = X_AB * X_BC with theta_AC = theta_AB + theta_BC, not wrapped: for angles that
    accumulate (the simulator's poses), where a wrap would add a rounding at every step."""
    X_AB, X_BC = np.asarray(X_AB, dtype=float), np.asarray(X_BC, dtype=float)
    X_BC = np.broadcast_to(X_BC, np.broadcast_shapes(X_AB.shape, X_BC.shape))
    c, s = np.cos(X_AB[..., 2]), np.sin(X_AB[..., 2])
    return np.stack([X_AB[..., 0] + c * X_BC[..., 0] - s * X_BC[..., 1],
                     X_AB[..., 1] + s * X_BC[..., 0] + c * X_BC[..., 1], X_AB[..., 2] + X_BC[..., 2]], -1)


def inverse_unwrapped(X_AB: np.ndarray) -> np.ndarray:
    """X_BA with theta_BA = -theta_AB, not wrapped (see :func:`compose_unwrapped`)."""
    X = np.asarray(X_AB, dtype=float)
    c, s = np.cos(X[..., 2]), np.sin(X[..., 2])
    return np.stack([-(c * X[..., 0] + s * X[..., 1]), s * X[..., 0] - c * X[..., 1], -X[..., 2]], -1)


def transform_points(X_AB: np.ndarray, p_B: np.ndarray) -> np.ndarray:
    """p_A for points p_B (..., K, 2) under poses X_AB (..., 3)."""
    X = np.asarray(X_AB, dtype=float)[..., None, :]
    c, s = np.cos(X[..., 2]), np.sin(X[..., 2])
    x, y = p_B[..., 0], p_B[..., 1]
    return np.stack([c * x - s * y + X[..., 0], s * x + c * y + X[..., 1]], -1)


def rotate(theta: np.ndarray | float, v: np.ndarray) -> np.ndarray:
    """Vectors v (..., 2) rotated by theta (broadcast over leading dimensions)."""
    v = np.asarray(v, dtype=float)
    c, s = np.cos(theta), np.sin(theta)
    return np.stack([c * v[..., 0] - s * v[..., 1], s * v[..., 0] + c * v[..., 1]], -1)


def to_transform(X_AB: np.ndarray, z: float = 0.0) -> RigidTransform:
    """The RigidTransform of the planar pose X_AB = (x, y, theta) at height z (a rotation about z)."""
    X = np.asarray(X_AB, dtype=float)
    return RigidTransform(RotationMatrix.MakeZRotation(float(X[2])), [float(X[0]), float(X[1]), float(z)])


def from_transform(X_AB: RigidTransform, axis: int = 0) -> np.ndarray:
    """The planar pose (x, y, theta) of a 3-D pose: its position's x, y and the heading, in the
    plane, of the frame's axis ``axis`` (0: x; 2: z, e.g. the palm normal of the hand frame H)."""
    R = X_AB.rotation().matrix()
    p = X_AB.translation()
    return np.array([p[0], p[1], math.atan2(R[1, axis], R[0, axis])])
