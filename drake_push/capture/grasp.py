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
