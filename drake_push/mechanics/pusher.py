"""Rigid planar pushers: unions of convex polygons and circles.

A pusher lives in its planar frame H: origin at the palm face centre (the
centre for a probe), +x the push direction (palm normal), +y to the left.
Its pose in the world plane is X_WH = (x, y, theta).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import shapely
from shapely.geometry import Point
from shapely.geometry import Polygon as ShapelyPolygon
from shapely.geometry.base import BaseGeometry

from drake_push.core.errors import InputError
from drake_push.core.robot_facts import PUSH_PRESHAPE
from drake_push.plant.hand import hand_footprint


def _convex_ccw(vertices: np.ndarray, name: str) -> np.ndarray:
    try:
        v = np.array(vertices, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name}: vertices must be a (k, 2) array: {exc}") from exc
    if v.ndim != 2 or v.shape[1] != 2 or len(v) < 3:
        raise InputError(f"{name}: need a (k >= 3, 2) vertex array, got shape {v.shape}")
    if not np.isfinite(v).all():
        raise InputError(f"{name}: vertices contain NaN or infinity")
    poly = ShapelyPolygon(v)
    hull = poly.convex_hull
    if hull.area <= 0 or not poly.is_valid or abs(hull.area - poly.area) > 1e-9 * hull.area:
        raise InputError(f"{name}: must be a convex polygon with positive area")
    ring = np.asarray(shapely.orient_polygons(hull).exterior.coords)[:-1]
    return ring


@dataclass(frozen=True, eq=False)  # identity semantics: arrays do not compare or hash
class Pusher:
    """A rigid pusher: ``circles`` (m, 3) rows (x, y, radius) and convex
    ``polygons`` (each (k, 2), counter-clockwise), all in frame H, metres."""

    circles: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)), compare=False)
    polygons: tuple[np.ndarray, ...] = field(default=(), compare=False)
    name: str = "pusher"

    def __post_init__(self) -> None:
        circles = np.array(self.circles, dtype=float).reshape(-1, 3)
        if not np.isfinite(circles).all() or (circles[:, 2] <= 0).any():
            raise InputError(f"{self.name}: circle radii must be positive and finite")
        polys = tuple(_convex_ccw(p, f"{self.name} polygon {i}")
                      for i, p in enumerate(self.polygons))
        # Identical parts (e.g. two BarrettHand fingers side by side at spread 0)
        # would only duplicate every contact.
        unique: list[np.ndarray] = []
        for p in polys:
            if not any(q.shape == p.shape and np.allclose(q, p, atol=1e-9) for q in unique):
                unique.append(p)
        polys = tuple(unique)
        if len(circles) == 0 and not polys:
            raise InputError(f"{self.name}: a pusher needs at least one circle or polygon")
        circles.setflags(write=False)
        for p in polys:
            p.setflags(write=False)
        object.__setattr__(self, "circles", circles)
        object.__setattr__(self, "polygons", polys)
        # Padded (P, K, 2) vertex array for vectorised queries; the padding
        # repeats the last vertex, giving zero-length edges that never win.
        k = max((len(p) for p in polys), default=0)
        padded = np.zeros((len(polys), k, 2))
        for i, p in enumerate(polys):
            padded[i, : len(p)] = p
            padded[i, len(p):] = p[-1]
        object.__setattr__(self, "_padded", padded)

    @classmethod
    def probe(cls, radius: float, name: str = "probe") -> Pusher:
        """A round probe of ``radius`` centred on H's origin."""
        return cls(circles=np.array([[0.0, 0.0, radius]]), name=name)

    @classmethod
    def palm(cls, width: float, thickness: float = 0.01, name: str = "palm") -> Pusher:
        """A flat palm: its face x = 0 spans y in [-width/2, width/2]; it extends to -thickness."""
        if not (width > 0 and thickness > 0):
            raise InputError(f"{name}: width and thickness must be positive")
        h = width / 2
        return cls(polygons=(np.array([[-thickness, -h], [0, -h], [0, h], [-thickness, h]]),),
                   name=name)

    @classmethod
    def from_parts(
        cls,
        polygons: Sequence[np.ndarray] = (),
        circles: np.ndarray | Sequence[Sequence[float]] = (),
        name: str = "pusher",
    ) -> Pusher:
        return cls(circles=np.array(circles, dtype=float).reshape(-1, 3),
                   polygons=tuple(polygons), name=name)

    @classmethod
    def two_finger_hand(
        cls,
        palm_width: float = 0.12,
        finger_length: float = 0.08,
        finger_width: float = 0.02,
        aperture: float = 0.10,
        palm_thickness: float = 0.02,
        name: str = "two_finger_hand",
    ) -> Pusher:
        """A palm with two straight finger boxes pointing along +x, inner faces
        ``aperture`` apart: a stand-in for the BarrettHand footprint in tests."""
        if aperture <= 0 or finger_length <= 0 or finger_width <= 0:
            raise InputError(f"{name}: aperture and finger sizes must be positive")
        palm = cls.palm(max(palm_width, aperture + 2 * finger_width), palm_thickness).polygons[0]
        a = aperture / 2
        left = np.array([[0, a], [finger_length, a], [finger_length, a + finger_width],
                         [0, a + finger_width]])
        right = left * np.array([1, -1])
        return cls(polygons=(palm, left, right), name=name)

    @classmethod
    def barrett_hand(cls, preshape=None, band: tuple[float, float] | None = None) -> Pusher:
        """The BarrettHand footprint at ``preshape`` (default: the pushing preshape)
        from :func:`drake_push.plant.hand.hand_footprint`, derived from the hand model's
        collision geometry, so that planner and plant share one hand description."""
        shape = PUSH_PRESHAPE if preshape is None else preshape
        parts = hand_footprint(shape, band).polygons
        return cls(polygons=tuple(np.asarray(p, dtype=float) for p in parts), name="barrett_hand")

    @property
    def geometry(self) -> BaseGeometry:
        """The union of all parts as shapely geometry (circles as 64-gons)."""
        parts = [ShapelyPolygon(p) for p in self.polygons]
        parts += [Point(x, y).buffer(r, quad_segs=16) for x, y, r in self.circles]
        return shapely.union_all(parts)

    @property
    def bounding_radius(self) -> float:
        """Largest distance of a pusher point from H's origin (m)."""
        r = [np.linalg.norm(p, axis=1).max() for p in self.polygons]
        r += list(np.hypot(self.circles[:, 0], self.circles[:, 1]) + self.circles[:, 2])
        return float(max(r))

    @property
    def padded_polygons(self) -> np.ndarray:
        """(P, K, 2) polygon vertices, padded by repeating the last vertex."""
        return self._padded  # type: ignore[attr-defined]

    @property
    def vertices(self) -> np.ndarray:
        """All polygon vertices (V, 2)."""
        return np.vstack(self.polygons) if self.polygons else np.zeros((0, 2))

    def mirrored(self) -> Pusher:
        """The pusher reflected about its x axis (y -> -y)."""
        return Pusher(circles=self.circles * np.array([1, -1, 1]),
                      polygons=tuple(p[::-1] * np.array([1, -1]) for p in self.polygons),
                      name=f"{self.name}_mirrored")
