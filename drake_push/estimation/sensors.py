"""Binary contact sensors on the BarrettHand, laid out in the planar hand frame h.

Sensor regions (thesis ch. 6): the palm, the three proximal links and the
three distal links (the strain gauges). Each region is the planar footprint
of that link's collision geometry (:func:`drake_push.plant.hand.hand_footprint`)
and is split into ``patches`` equal slabs along the link's long side (the
palm across its face): the sensor's resolution. A patch reads "contact" when
the object comes within a small distance of it.

The palm region includes the knuckle blocks: in the hand model they stand
14 mm proud of the palm face and cover most of it, so an object pushed by the
palm touches them; a palm sensor that ignored them would never fire. A patch
may therefore consist of several convex pieces (``pieces``, ``piece_patch``).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
import shapely

from drake_push.core.errors import InputError
from drake_push.core.robot_facts import hand_collision_part
from drake_push.estimation.geometry import PolygonSet

#: Sensor regions in layout order.
REGIONS: tuple[str, ...] = ("palm", "proximal_1", "distal_1", "proximal_2", "distal_2",
                            "proximal_3", "distal_3")


def region_of(geometry_name: str) -> str | None:
    """The sensor region of a hand collision geometry (None for knuckles and non-hand geometry)."""
    part = hand_collision_part(geometry_name)
    if part is None:
        return None
    finger, link = part
    if link == "palm":
        return "palm"
    if link in ("proximal", "distal"):
        return f"{link}_{finger}"
    return None


@dataclass(frozen=True)
class SensorLayout:
    """S = regions x patches sensor patches in frame h.

    ``polygons[i]`` is the convex hull of patch i (for drawing); ``pieces``
    are the convex polygons that make up the patches, ``piece_patch`` the
    patch of each piece; ``names[i]`` is ``"<region>/<patch>"``;
    ``region_polygons`` the unsplit region outlines, ``axes`` their split
    directions (unit, in h) and ``extents`` the (start, end) of each region
    along its axis, so a point on a link maps to its patch by projection.
    """

    polygons: tuple[np.ndarray, ...]
    pieces: tuple[np.ndarray, ...]
    piece_patch: np.ndarray  # (P,) sorted
    names: tuple[str, ...]
    regions: tuple[str, ...]
    patches: int
    region_polygons: tuple[np.ndarray, ...]
    axes: np.ndarray  # (R, 2)
    extents: np.ndarray  # (R, 2)

    @property
    def size(self) -> int:
        return len(self.polygons)

    @cached_property
    def piece_set(self) -> PolygonSet:
        return PolygonSet.from_polygons(self.pieces)

    @cached_property
    def _piece_starts(self) -> np.ndarray:
        return np.searchsorted(self.piece_patch, np.arange(self.size))

    def patch_minimum(self, piece_values: np.ndarray) -> np.ndarray:
        """(N, S) per-patch minimum of per-piece values (N, P)."""
        return np.minimum.reduceat(piece_values, self._piece_starts, axis=1)

    def region_index(self) -> np.ndarray:
        """(S,) index into ``regions`` of each patch."""
        return np.repeat(np.arange(len(self.regions)), self.patches)

    def patch_of_point(self, region: str, p_h: np.ndarray) -> int:
        """The patch of ``region`` that a point on that link (frame h, (2,)) falls in."""
        r = self.regions.index(region)
        lo, hi = self.extents[r]
        t = (float(np.dot(p_h, self.axes[r])) - lo) / (hi - lo)
        return r * self.patches + int(np.clip(np.floor(t * self.patches), 0, self.patches - 1))


def _split_axis(polygon: np.ndarray, region: str) -> np.ndarray:
    if region == "palm":  # the palm's sensing face spans y_h
        return np.array([0.0, 1.0])
    e = np.roll(polygon, -1, axis=0) - polygon
    k = int(np.argmax(np.hypot(e[:, 0], e[:, 1])))  # links are long rectangles: their longest edge
    u = e[k] / np.hypot(*e[k])
    # Orient the axis from the palm outwards (+x_h), so patch 0 is at the finger's base.
    return u if u[0] >= 0 else -u


def make_sensor_layout(footprint, patches: int) -> SensorLayout:
    """The sensor layout of a :class:`drake_push.plant.hand.HandFootprint` at ``patches`` per region."""
    if not (isinstance(patches, int | np.integer) and patches >= 1):
        raise InputError(f"sensor patches per region must be an integer >= 1, got {patches!r}")
    by_region: dict[str, list[np.ndarray]] = {}
    for polygon, name in zip(footprint.polygons, footprint.names, strict=True):
        region = region_of(name)
        if region is None and name.endswith("knuckle_collision"):
            region = "palm"  # see the module docstring
        if region is not None:
            by_region.setdefault(region, []).append(np.asarray(polygon, dtype=float))
    regions = tuple(r for r in REGIONS if r in by_region)
    if not regions:
        raise InputError("sensor layout: the hand footprint has no palm, proximal or distal polygons")
    polygons, pieces, piece_patch, names, outlines, axes, extents = [], [], [], [], [], [], []
    for region in regions:
        members = [shapely.Polygon(p) for p in by_region[region]]
        outline = shapely.union_all(members).convex_hull
        ring = np.asarray(shapely.orient_polygons(outline).exterior.coords)[:-1]
        u = _split_axis(ring, region)
        t = ring @ u
        lo, hi = float(t.min()), float(t.max())
        w = np.array([-u[1], u[0]])
        span = 10.0 * (np.abs(ring).max() + 1.0)
        for k in range(patches):
            a, b = lo + (hi - lo) * k / patches, lo + (hi - lo) * (k + 1) / patches
            slab = shapely.Polygon([a * u - span * w, b * u - span * w,
                                    b * u + span * w, a * u + span * w])
            hull = shapely.orient_polygons(outline.intersection(slab))
            polygons.append(np.asarray(hull.exterior.coords)[:-1])
            for member in members:
                piece = member.intersection(slab)
                if piece.geom_type == "Polygon" and piece.area > 1e-9:
                    pieces.append(np.asarray(shapely.orient_polygons(piece).exterior.coords)[:-1])
                    piece_patch.append(len(names))
            names.append(f"{region}/{k}")
        outlines.append(ring)
        axes.append(u)
        extents.append((lo, hi))
    return SensorLayout(tuple(polygons), tuple(pieces), np.array(piece_patch), tuple(names), regions,
                        int(patches), tuple(outlines), np.array(axes), np.array(extents))
