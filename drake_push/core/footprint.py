"""Planar support footprints of objects, in the object frame O (metres).

A footprint is the region of the support plane an object presses on. The
mechanics need three things from it: its outline (contact with the pusher),
an area quadrature (pressure integrals for the limit surface) and a rim
quadrature (the "pressure at the rim" distribution). Every constructor
validates its input and raises :class:`~drake_push.core.errors.InputError`.

Shapes: :class:`Circle`, :class:`Ellipse`, :class:`Rectangle` (all centred on
O), :class:`Polygon` (any simple polygon, convex or not) and
:class:`MeshSection` (the section of a trimesh model at a height above its
base).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property, reduce

import numpy as np
import shapely
from shapely.geometry import MultiPolygon
from shapely.geometry import Polygon as ShapelyPolygon
from shapely.geometry.base import BaseGeometry

from drake_push.core.errors import InputError

#: Vertices used when a curved outline must be represented as a polygon.
CURVE_VERTICES = 128


def _positive(name: str, value: float) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name} must be a number, got {value!r}") from exc
    if not math.isfinite(v) or v <= 0.0:
        raise InputError(f"{name} must be a positive finite length in metres, got {value!r}")
    return v


class Footprint:
    """Base class: a bounded planar region in the object frame O."""

    @property
    def polygon(self) -> BaseGeometry:
        """The region as a shapely (Multi)Polygon; curves are 128-gons."""
        raise NotImplementedError

    @property
    def area(self) -> float:
        """Area in m^2 (exact for circles, ellipses and polygons)."""
        return float(self.polygon.area)

    @property
    def bounding_radius(self) -> float:
        """Largest distance of a footprint point from the origin of O (m)."""
        return float(max(np.linalg.norm(r, axis=1).max() for r in self.rings()))

    @property
    def centroid(self) -> np.ndarray:
        """Area centroid p_OC (2,), m."""
        c = self.polygon.centroid
        return np.array([c.x, c.y])

    def rings(self) -> list[np.ndarray]:
        """Boundary rings as (k, 2) vertex arrays without the repeated closing vertex;
        exterior rings counter-clockwise, holes clockwise."""
        geom = shapely.orient_polygons(self.polygon)
        polys = geom.geoms if isinstance(geom, MultiPolygon) else [geom]
        out = []
        for p in polys:
            out.append(np.asarray(p.exterior.coords)[:-1])
            out.extend(np.asarray(h.coords)[:-1] for h in p.interiors)
        return out

    def contains(self, p_OQ: np.ndarray) -> np.ndarray:
        """Whether points (..., 2) lie in the footprint (boundary included)."""
        p = np.asarray(p_OQ, dtype=float)
        flat = p.reshape(-1, 2)
        inside = shapely.intersects_xy(self.polygon, flat[:, 0], flat[:, 1])
        return inside.reshape(p.shape[:-1])

    def area_quadrature(self, n: int = 400) -> tuple[np.ndarray, np.ndarray]:
        """About ``n`` points (m, 2) and weights (m,) summing to the area, so that
        sum(w * f(p)) approximates the integral of f over the footprint."""
        return _triangle_quadrature(self.polygon, n)

    def rim_quadrature(self, n: int = 256) -> tuple[np.ndarray, np.ndarray]:
        """About ``n`` points on the boundary and weights (lengths) summing to the perimeter."""
        return _ring_quadrature(self.rings(), n)


@dataclass(frozen=True)
class Circle(Footprint):
    """A disk of ``radius`` centred on O."""

    radius: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "radius", _positive("Circle radius", self.radius))

    @cached_property
    def polygon(self) -> BaseGeometry:
        return ShapelyPolygon(_ellipse_vertices(self.radius, self.radius))

    @property
    def area(self) -> float:
        return math.pi * self.radius**2

    @property
    def bounding_radius(self) -> float:
        return self.radius

    @property
    def centroid(self) -> np.ndarray:
        return np.zeros(2)

    def contains(self, p_OQ: np.ndarray) -> np.ndarray:
        return np.linalg.norm(np.asarray(p_OQ, dtype=float), axis=-1) <= self.radius

    def area_quadrature(self, n: int = 400) -> tuple[np.ndarray, np.ndarray]:
        return _polar_quadrature(self.radius, self.radius, n)

    def rim_quadrature(self, n: int = 256) -> tuple[np.ndarray, np.ndarray]:
        t = 2 * np.pi * (np.arange(n) + 0.5) / n
        p = self.radius * np.column_stack([np.cos(t), np.sin(t)])
        return p, np.full(n, 2 * np.pi * self.radius / n)


@dataclass(frozen=True)
class Ellipse(Footprint):
    """An ellipse with semi-axes ``semi_x`` (along x of O) and ``semi_y``, centred on O."""

    semi_x: float
    semi_y: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "semi_x", _positive("Ellipse semi_x", self.semi_x))
        object.__setattr__(self, "semi_y", _positive("Ellipse semi_y", self.semi_y))

    @cached_property
    def polygon(self) -> BaseGeometry:
        return ShapelyPolygon(_ellipse_vertices(self.semi_x, self.semi_y))

    @property
    def area(self) -> float:
        return math.pi * self.semi_x * self.semi_y

    @property
    def bounding_radius(self) -> float:
        return max(self.semi_x, self.semi_y)

    @property
    def centroid(self) -> np.ndarray:
        return np.zeros(2)

    def contains(self, p_OQ: np.ndarray) -> np.ndarray:
        p = np.asarray(p_OQ, dtype=float)
        return (p[..., 0] / self.semi_x) ** 2 + (p[..., 1] / self.semi_y) ** 2 <= 1.0

    def area_quadrature(self, n: int = 400) -> tuple[np.ndarray, np.ndarray]:
        return _polar_quadrature(self.semi_x, self.semi_y, n)


@dataclass(frozen=True)
class Rectangle(Footprint):
    """An axis-aligned ``size_x`` by ``size_y`` rectangle centred on O."""

    size_x: float
    size_y: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "size_x", _positive("Rectangle size_x", self.size_x))
        object.__setattr__(self, "size_y", _positive("Rectangle size_y", self.size_y))

    @cached_property
    def polygon(self) -> BaseGeometry:
        hx, hy = self.size_x / 2, self.size_y / 2
        return ShapelyPolygon([(-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy)])

    @property
    def area(self) -> float:
        return self.size_x * self.size_y

    @property
    def bounding_radius(self) -> float:
        return 0.5 * math.hypot(self.size_x, self.size_y)

    @property
    def centroid(self) -> np.ndarray:
        return np.zeros(2)

    def area_quadrature(self, n: int = 400) -> tuple[np.ndarray, np.ndarray]:
        # Tensor Gauss-Legendre: exact for polynomial integrands, fast to converge otherwise.
        k = max(2, round(math.sqrt(n)))
        x, wx = np.polynomial.legendre.leggauss(k)
        px, py = np.meshgrid(x * self.size_x / 2, x * self.size_y / 2, indexing="ij")
        w = np.outer(wx, wx) * (self.size_x * self.size_y / 4)
        return np.column_stack([px.ravel(), py.ravel()]), w.ravel()


@dataclass(frozen=True, eq=False)  # identity semantics: arrays do not compare or hash
class Polygon(Footprint):
    """A simple polygon (convex or not) with (k, 2) ``vertices`` in O, any orientation."""

    vertices: np.ndarray = field(compare=False)

    def __post_init__(self) -> None:
        try:
            v = np.array(self.vertices, dtype=float)
        except (TypeError, ValueError) as exc:
            raise InputError(f"Polygon vertices must be a (k, 2) array of numbers: {exc}") from exc
        if v.ndim != 2 or v.shape[1] != 2:
            raise InputError(f"Polygon vertices must have shape (k, 2), got {v.shape}")
        if len(v) > 1 and np.allclose(v[0], v[-1]):
            v = v[:-1]  # accept a closed ring
        if len(v) < 3:
            raise InputError(f"Polygon needs at least 3 vertices, got {len(v)}")
        if not np.isfinite(v).all():
            raise InputError("Polygon vertices contain NaN or infinity")
        poly = ShapelyPolygon(v)
        if not poly.is_valid:
            raise InputError(f"Polygon is not simple: {shapely.is_valid_reason(poly)}")
        scale = float(np.ptp(v, axis=0).max())
        if poly.area <= 1e-12 * max(scale, 1e-300) ** 2 or poly.area <= 0:
            raise InputError("Polygon is degenerate (zero area)")
        poly = shapely.orient_polygons(poly)
        v.setflags(write=False)
        object.__setattr__(self, "vertices", np.asarray(poly.exterior.coords)[:-1])
        object.__setattr__(self, "_poly", poly)

    @property
    def polygon(self) -> BaseGeometry:
        return self._poly  # type: ignore[attr-defined]

    @property
    def is_convex(self) -> bool:
        return bool(abs(self.polygon.convex_hull.area - self.polygon.area) <= 1e-12 * self.area)


@dataclass(frozen=True, eq=False)
class MeshSection(Footprint):
    """The section of a mesh by a horizontal plane: a (Multi)Polygon in O's xy."""

    geometry: BaseGeometry = field(compare=False)

    def __post_init__(self) -> None:
        g = self.geometry
        if not isinstance(g, ShapelyPolygon | MultiPolygon) or g.is_empty or g.area <= 0:
            raise InputError("MeshSection needs a non-empty polygonal region")
        if not g.is_valid:
            raise InputError(f"MeshSection region is invalid: {shapely.is_valid_reason(g)}")

    @property
    def polygon(self) -> BaseGeometry:
        return self.geometry

    @classmethod
    def from_trimesh(cls, mesh, height: float) -> MeshSection:
        """Section of ``mesh`` (a ``trimesh.Trimesh`` in frame O, z up) at ``height``
        metres above its lowest point; holes and several parts are kept."""
        from trimesh.intersections import mesh_plane  # trimesh loads only for mesh outlines (CLI start-up)

        h = float(height)
        if not math.isfinite(h) or h < 0:
            raise InputError(f"MeshSection height must be >= 0 m, got {height!r}")
        z0, z1 = float(mesh.bounds[0, 2]), float(mesh.bounds[1, 2])
        if h > z1 - z0:
            raise InputError(f"MeshSection height {h} m is above the mesh (height {z1 - z0:.4g} m)")
        # A cut exactly at a horizontal face is ill-posed; nudge it inside.
        eps = 1e-7 * max(z1 - z0, 1e-9)
        z = min(max(z0 + h, z0 + eps), z1 - eps)

        segments = mesh_plane(mesh, plane_normal=[0, 0, 1], plane_origin=[0, 0, z])
        if len(segments) == 0:
            raise InputError(f"the mesh has no section at height {h} m")
        # Snap to a 1 nm grid so that the segments' shared endpoints coincide exactly.
        lines = shapely.set_precision(shapely.linestrings(np.asarray(segments)[:, :, :2]), 1e-9)
        noded = shapely.get_parts(shapely.union_all(lines))
        faces = list(shapely.get_parts(shapely.polygonize(noded)))
        shells = [ShapelyPolygon(f.exterior) for f in faces if f.area > 0]
        if not shells:
            raise InputError(f"the section at height {h} m encloses no area")
        # Even-odd rule over the closed loops: a loop inside another is a hole.
        region = reduce(lambda a, b: a.symmetric_difference(b), shells)
        return cls(shapely.make_valid(region) if not region.is_valid else region)


def _ellipse_vertices(a: float, b: float, n: int = CURVE_VERTICES) -> np.ndarray:
    # Vertices on the curve; the polygon area is within 0.04 % of the ellipse's at n = 128.
    t = 2 * np.pi * np.arange(n) / n
    return np.column_stack([a * np.cos(t), b * np.sin(t)])


def _polar_quadrature(a: float, b: float, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Gauss-Legendre in the radius (weight r dr) times uniform angles, mapped to the ellipse."""
    nr = max(2, round(math.sqrt(n / 4)))
    nt = max(8, round(n / nr))
    x, wx = np.polynomial.legendre.leggauss(nr)
    r = 0.5 * (x + 1.0)  # on [0, 1]
    wr = 0.5 * wx * r
    t = 2 * np.pi * (np.arange(nt) + 0.5) / nt
    R, T = np.meshgrid(r, t, indexing="ij")
    p = np.column_stack([(a * R * np.cos(T)).ravel(), (b * R * np.sin(T)).ravel()])
    w = np.repeat(wr, nt) * (2 * np.pi / nt) * a * b
    return p, w


def _triangle_quadrature(geom: BaseGeometry, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Constrained Delaunay triangles, each split uniformly into k^2 sub-triangles
    (centroid rule), with k chosen so that the sub-triangles have similar areas."""
    tris = shapely.get_parts(shapely.constrained_delaunay_triangles(geom))
    T = np.stack([np.asarray(t.exterior.coords)[:3] for t in tris])  # (t, 3, 2)
    e1, e2 = T[:, 1] - T[:, 0], T[:, 2] - T[:, 0]
    areas = 0.5 * np.abs(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0])
    target = areas.sum() / max(n, 1)
    ks = np.maximum(1, np.ceil(np.sqrt(areas / target))).astype(int)
    pts, wts = [], []
    for k in np.unique(ks):
        sel = ks == k
        # Barycentric centroids of the k^2 sub-triangles (up and down ones).
        i, j = np.meshgrid(np.arange(k), np.arange(k), indexing="ij")
        up = (i + j) <= k - 1
        bu = np.column_stack([i[up] + 1 / 3, j[up] + 1 / 3]) / k
        down = (i + j) <= k - 2
        bd = np.column_stack([i[down] + 2 / 3, j[down] + 2 / 3]) / k
        bary = np.vstack([bu, bd])  # (k^2, 2) coordinates along e1, e2
        P = T[sel, None, 0] + bary[None, :, :1] * e1[sel, None] + bary[None, :, 1:] * e2[sel, None]
        pts.append(P.reshape(-1, 2))
        wts.append(np.repeat(areas[sel] / k**2, len(bary)))
    return np.vstack(pts), np.concatenate(wts)


def _ring_quadrature(rings: list[np.ndarray], n: int) -> tuple[np.ndarray, np.ndarray]:
    """Midpoint rule along every ring edge, ~n points spread by edge length."""
    a = np.vstack(rings)
    b = np.vstack([np.roll(r, -1, axis=0) for r in rings])
    lengths = np.linalg.norm(b - a, axis=1)
    per = np.maximum(1, np.round(n * lengths / lengths.sum())).astype(int)
    idx = np.repeat(np.arange(len(a)), per)
    start = np.cumsum(per) - per
    frac = (np.arange(per.sum()) - np.repeat(start, per) + 0.5) / per[idx]
    p = a[idx] + frac[:, None] * (b[idx] - a[idx])
    return p, (lengths / per)[idx]
