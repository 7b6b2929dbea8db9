"""Planar geometry for capture regions: where a straight push first touches an object.

Frame h is the pusher's planar frame (x the push direction). An object at pose
(x, y, theta) in h, far ahead, is first touched when the hand has advanced
until x = ``x_contact(y, theta)``: the largest x for which the object's outline
and the hand's outline meet. For convex hand part P and convex object part Q
that is the largest x on the horizontal line through y of the Minkowski sum
P + (-R(theta) Q), so it is computed exactly from convex hulls, vectorised over y.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.spatial import ConvexHull

from drake_push.core import se2
from drake_push.core.objects import ObjectType

#: Free gap (m) between hand and object at the start of every simulated push (capture regions and
#: trajectory databases both tabulate pushes that start at ``x_contact + START_GAP``).
START_GAP = 1e-3


def theta_period(otype: ObjectType) -> float:
    """The period of the object's outline under rotation, so of everything tabulated over theta:
    0 for a single centred cylinder (round: theta does not matter), pi for a single centred box,
    else 2 pi."""
    if len(otype.parts) == 1 and otype.parts[0].xy == [0.0, 0.0]:
        return 0.0 if otype.parts[0].kind == "cylinder" else math.pi
    return 2 * math.pi


def object_convex_parts(otype: ObjectType, z: tuple[float, float] | None = None) -> list[np.ndarray]:
    """The object's parts (those overlapping the height band ``z`` above the support,
    all if None) as convex polygons (k, 2) in O."""
    out = []
    for part in otype.parts:
        if z is not None and (part.z[1] <= z[0] or part.z[0] >= z[1]):
            continue
        out.append(np.asarray(part.section().exterior.coords)[:-1])
    return out


def minkowski_hull(P: np.ndarray, Q: np.ndarray) -> np.ndarray:
    """Convex hull (ccw) of P + Q for convex vertex arrays P, Q."""
    pts = (P[:, None, :] + Q[None, :, :]).reshape(-1, 2)
    return pts[ConvexHull(pts).vertices]


def max_x_on_lines(hull: np.ndarray, y: np.ndarray) -> np.ndarray:
    """For each y, the largest x of the convex polygon ``hull`` on the line at that y (-inf if none)."""
    a, b = hull, np.roll(hull, -1, axis=0)
    ya, yb = a[:, 1][None, :], b[:, 1][None, :]
    yy = y[:, None]
    lo, hi = np.minimum(ya, yb), np.maximum(ya, yb)
    hit = (yy >= lo) & (yy <= hi)
    dy = yb - ya
    flat = np.abs(dy) < 1e-15
    t = np.where(flat, 0.0, (yy - ya) / np.where(flat, 1.0, dy))
    x = a[:, 0][None, :] + t * (b[:, 0] - a[:, 0])[None, :]
    x = np.where(flat, np.maximum(a[:, 0], b[:, 0])[None, :], x)
    return np.where(hit, x, -np.inf).max(axis=1)


def x_contact(hand_polygons, object_parts, y: np.ndarray, theta: float) -> np.ndarray:
    """x at which an object at (x, y, theta) in h first touches the hand as it advances along +x.

    ``hand_polygons``: convex (k, 2) arrays in h; ``object_parts``: convex
    (k, 2) arrays in O. Returns (len(y),); -inf where the object passes beside the hand.
    """
    y = np.asarray(y, dtype=float).reshape(-1)
    out = np.full(y.shape, -np.inf)
    for Q in object_parts:
        negQ = -se2.rotate(theta, np.asarray(Q, dtype=float))
        for P in hand_polygons:
            out = np.maximum(out, max_x_on_lines(minkowski_hull(np.asarray(P, dtype=float), negQ), y))
    return out


def point_in_convex(poly: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Whether points p (..., 2) lie in the ccw convex polygon ``poly`` (boundary included)."""
    a, b = poly, np.roll(poly, -1, axis=0)
    e = b - a
    d = p[..., None, :] - a
    cross = e[:, 0] * d[..., 1] - e[:, 1] * d[..., 0]
    return np.all(cross >= -1e-12, axis=-1)
