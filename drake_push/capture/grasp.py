"""The grasp criterion: when does closing the fingers after a push give a grasp?

Criterion (stated once, used by capture regions, planners and the validation):
an object is grasped when, at the end of the push, its centre of mass lies
inside the *grasp zone*: the convex hull of the hand's planar footprint (palm
face, knuckles, proximal and distal links at the preshape), shrunk by
``margin`` on every side. The hull's front edge is the fingertip line, so the
centre of mass must be at least ``margin`` past it (the closing fingers wrap
around the object rather than flick it out), and at least ``margin`` inside
the fingers laterally. Penetration of the hand is excluded by the mechanics,
so an object whose centre of mass is in the zone lies between the fingers.

For a sweep (pushing with the outer side of the hand, thesis 4.2.2) an object
is *carried* when it is still within ``contact_tol`` of the hand's leading side
at the end of the sweep, with its centre of mass within the hand's extent
along that side: it moved with the hand the whole remaining way.
"""

from __future__ import annotations

import dataclasses as dc

import numpy as np
import shapely
from shapely.geometry import Polygon as ShapelyPolygon

from drake_push.capture.geometry import point_in_convex
from drake_push.core import se2
from drake_push.core.objects import ObjectType, is_round
from drake_push.core.robot_facts import Preshape
from drake_push.plant.hand import hand_footprint

#: Default grasp-zone margin (m).
GRASP_MARGIN = 0.01


@dc.dataclass(frozen=True)
class GraspZone:
    """The grasp zone in frame h: a ccw convex polygon (k, 2)."""

    polygon: np.ndarray
    margin: float

    @classmethod
    def from_hand(cls, hand_polygons, margin: float = GRASP_MARGIN) -> GraspZone:
        hull = shapely.union_all([ShapelyPolygon(p) for p in hand_polygons]).convex_hull
        # Only what lies in front of the palm face can hold an object.
        front = shapely.box(0.0, -10.0, 10.0, 10.0)
        zone = hull.intersection(front).buffer(-margin, join_style="mitre")
        if zone.is_empty or zone.area <= 0:
            return cls(np.zeros((0, 2)), margin)
        ring = np.asarray(shapely.orient_polygons(zone.convex_hull).exterior.coords)[:-1]
        return cls(ring, margin)

    @property
    def empty(self) -> bool:
        return len(self.polygon) < 3

    def contains(self, p_h: np.ndarray) -> np.ndarray:
        """Whether points (..., 2) in h are in the zone."""
        p = np.asarray(p_h, dtype=float)
        if self.empty:
            return np.zeros(p.shape[:-1], dtype=bool)
        return point_in_convex(self.polygon, p)

    def grasped(self, X_hO: np.ndarray, p_OCm: np.ndarray) -> np.ndarray:
        """The grasp criterion for object poses X_hO (..., 3) with centre of mass p_OCm (2,) in O."""
        return self.contains(
            se2.transform_points(np.asarray(X_hO, dtype=float), np.asarray(p_OCm)[None, :2])[..., 0, :])


#: Names of the hand parts (collision geometries) an object drawn in by the closing fingers comes
#: to rest against: the palm and the knuckle housings standing on it.
PALM_PARTS = ("palm", "knuckle")


def palm_polygons(hand_polygons, names) -> list[np.ndarray]:
    """The :data:`PALM_PARTS` among a hand footprint's polygons (frame h)."""
    return [p for p, n in zip(hand_polygons, names, strict=True) if any(k in n for k in PALM_PARTS)]


def held_poses(outline_O: np.ndarray, X_hO: np.ndarray, palm: list[np.ndarray], square: bool = True
               ) -> np.ndarray:
    """Where closing the hand draws a grasped object: poses X_hO (n, 3) in h at the end of the push
    -> the poses (n, 3) it is drawn to.

    The enveloping close, as Drake's contact simulation of the BarrettHand shows it for an object
    whose centre starts well behind the fingertips (``tests/capture/test_held_pose.py``): the
    curling distal links push the object back against the palm, turning a flat face square to it,
    and the opposed fingers (3 against 1 and 2) centre it between them. So the outline
    (``outline_O``, (k, 2) convex, ccw, in O) turns (``square``; not for a round object) until its
    edge whose normal is nearest -x_h faces the palm, its lateral extent is centred on y_h = 0, and
    it slides along -x_h until it touches the ``palm`` polygons (convex, frame h: the palm and
    knuckle outlines in the grasp's height band). An object the palm parts do not face laterally
    keeps its depth. The simulation also shows what this leaves out (the caller's spread,
    :func:`held_extremes`): the centring stops short (up to 15 mm of a 30 mm offset), a box may
    stay turned, and a flat face across the hand can jam on the proximal links short of the palm
    (a battery pack, 18 mm)."""
    X = np.atleast_2d(np.asarray(X_hO, dtype=float))
    th = X[:, 2].copy()
    if square:
        e = np.roll(outline_O, -1, axis=0) - outline_O
        phi = np.arctan2(-e[:, 0], e[:, 1])  # outward normals of a ccw outline, in O
        off = se2.wrap(np.pi - (phi[None, :] + th[:, None]))  # turn that makes each face the palm
        th = th + off[np.arange(len(th)), np.argmin(np.abs(off), axis=1)]
    c, s = np.cos(th)[:, None], np.sin(th)[:, None]
    ox, oy = outline_O[None, :, 0], outline_O[None, :, 1]
    px, py = c * ox - s * oy, s * ox + c * oy  # (n, k): the outline about O's origin, in h axes
    y0 = -(py.max(axis=1) + py.min(axis=1)) / 2  # the origin's lateral position once centred
    py = py + y0[:, None]
    x = np.full(len(X), -np.inf)
    for poly in palm:
        x = np.maximum(x, _slide_interval(px, py, np.asarray(poly, dtype=float))[1])
    return np.column_stack([np.where(np.isfinite(x), x, X[:, 0]), y0, se2.wrap(th)])


def held_extremes(X_hO: np.ndarray, drawn: np.ndarray, round_: bool) -> np.ndarray:
    """The other end (n, 3) of where the close may leave each object, ``drawn`` (from
    :func:`held_poses`) being one end: its lateral offset and yaw kept (the centring and turning
    not done) and, for a non-round object, its depth too (a face jammed on the proximal links); a
    round object rolls back to the palm along the curling fingers."""
    X, D = np.atleast_2d(np.asarray(X_hO, dtype=float)), np.atleast_2d(drawn)
    return np.column_stack([D[:, 0] if round_ else X[:, 0], X[:, 1], X[:, 2]])


def held_in_world(otype: ObjectType, X_Wh: np.ndarray, X_WO: np.ndarray, closed: Preshape,
                  band: tuple[float, float]) -> tuple[np.ndarray, np.ndarray]:
    """Where the hand at planar pose ``X_Wh`` (x, y, push direction), closing to ``closed``,
    leaves objects of type ``otype`` at planar poses ``X_WO`` (n, 3): (:func:`held_poses`,
    :func:`held_extremes`) in W, (n, 3) each. ``band``: the object's heights relative to the palm
    centre (the hand's footprint is cut to them)."""
    footprint = hand_footprint(closed, band)
    hull = shapely.orient_polygons(shapely.convex_hull(otype.section()))
    X_hO = se2.relative(np.asarray(X_Wh, dtype=float), np.atleast_2d(X_WO))
    round_ = is_round(otype)
    drawn = held_poses(np.asarray(hull.exterior.coords)[:-1], X_hO,
                       palm_polygons(footprint.polygons, footprint.names), square=not round_)
    return se2.compose(X_Wh, drawn), se2.compose(X_Wh, held_extremes(X_hO, drawn, round_))


def _slide_interval(px: np.ndarray, py: np.ndarray, poly: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For outlines (px, py: (n, k) about their origin) slid along x_h, the interval (enter, leave)
    of origin x over which each overlaps the convex polygon ``poly`` (so at leave it rests on the
    polygon's +x side); (inf, -inf) where they share no y.

    Over the y both span, enter = min_y(min x of poly - max x of the outline) and leave =
    max_y(max x of poly - min x of the outline); both are piecewise linear in y (convex and
    concave), so their extremes are at a vertex's y."""
    n = len(py)
    lo = np.maximum(py.min(axis=1), poly[:, 1].min())
    hi = np.minimum(py.max(axis=1), poly[:, 1].max())
    ys = np.concatenate([py, np.broadcast_to(poly[:, 1], (n, len(poly)))], axis=1)
    ys = np.clip(ys, lo[:, None], hi[:, None])
    a_lo, a_hi = _x_extent(px, py, ys)
    b_lo, b_hi = _x_extent(np.broadcast_to(poly[:, 0], (n, len(poly))),
                           np.broadcast_to(poly[:, 1], (n, len(poly))), ys)
    ok = np.isfinite(a_lo) & np.isfinite(b_lo)
    enter = np.where(ok, b_lo - a_hi, np.inf).min(axis=1)
    leave = np.where(ok, b_hi - a_lo, -np.inf).max(axis=1)
    shared = lo <= hi
    return np.where(shared, enter, np.inf), np.where(shared, leave, -np.inf)


def _x_extent(vx: np.ndarray, vy: np.ndarray, ys: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per polygon (rows of vx, vy: (n, k) ordered vertices of a convex polygon) the least and
    greatest x on it at each ys (n, q); inf / -inf where the line y = ys misses it."""
    x0, y0 = vx[:, None, :], vy[:, None, :]
    x1, y1 = np.roll(vx, -1, axis=1)[:, None, :], np.roll(vy, -1, axis=1)[:, None, :]
    y = ys[:, :, None]
    dy = y1 - y0
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(dy != 0, (y - y0) / dy, np.where(np.abs(y - y0) <= 1e-12, 0.0, np.nan))
    tol = 1e-9
    on = (t >= -tol) & (t <= 1 + tol)
    x = x0 + np.clip(t, 0.0, 1.0) * (x1 - x0)
    flat = (dy == 0) & (np.abs(y - y0) <= 1e-12)  # a horizontal edge at y: both its ends
    xmin = np.where(on, np.where(flat, np.minimum(x0, x1), x), np.inf).min(axis=2)
    xmax = np.where(on, np.where(flat, np.maximum(x0, x1), x), -np.inf).max(axis=2)
    return xmin, xmax
