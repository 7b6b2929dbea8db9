"""Vectorised planar distances between an object outline and convex polygons.

Everything here is in the hand's planar frame h (see :mod:`drake_push.plant.hand`).
The object is a convex polygon or a disk (its outline at the hand's height);
the hand side is a set of convex polygons (sensor patches, or the whole hand
for penetration checks). For N object poses and S polygons the signed
distance is computed exactly only for pairs whose bounding circles come
closer than a cutoff, which is what keeps particle sets fast: a particle
touches a handful of the hand's polygons, not all of them.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import shapely

from drake_push.core import se2
from drake_push.core.errors import InputError

_TINY = 1e-12


@dataclass(frozen=True)
class ObjectOutline:
    """An object's planar outline in its frame O: a convex polygon ``vertices``
    (V, 2), counter-clockwise, or a disk of ``radius`` centred on O."""

    vertices: np.ndarray | None = None
    radius: float | None = None

    def __post_init__(self) -> None:
        if (self.vertices is None) == (self.radius is None):
            raise InputError("object outline: give either vertices or a radius")
        if self.radius is not None and not (np.isfinite(self.radius) and self.radius > 0):
            raise InputError(f"object outline: radius must be > 0, got {self.radius}")
        if self.vertices is not None:
            object.__setattr__(self, "vertices", _convex_ccw(self.vertices))

    @property
    def is_disk(self) -> bool:
        return self.radius is not None

    @property
    def bounding_radius(self) -> float:
        if self.radius is not None:
            return float(self.radius)
        return float(np.hypot(*self.vertices.T).max())

    @property
    def geometry(self):
        """As shapely geometry (disks as 64-gons)."""
        if self.radius is not None:
            return shapely.Point(0.0, 0.0).buffer(self.radius, quad_segs=16)
        return shapely.Polygon(self.vertices)

    @classmethod
    def from_geometry(cls, geometry) -> ObjectOutline:
        """The convex hull of a shapely geometry (a non-convex outline is approximated by its hull)."""
        hull = geometry.convex_hull
        if hull.geom_type != "Polygon" or hull.area <= 0:
            raise InputError("object outline: the geometry has no area")
        return cls(vertices=np.asarray(hull.exterior.coords)[:-1])

    @classmethod
    def from_object_type(cls, object_type) -> ObjectOutline:
        """From a :class:`drake_push.core.objects.ObjectType`: a centred single cylinder is a disk,
        anything else the convex hull of its outline."""
        parts = object_type.parts
        if len(parts) == 1 and parts[0].kind == "cylinder" and list(parts[0].xy) == [0.0, 0.0]:
            return cls(radius=float(parts[0].size[0]))
        return cls.from_geometry(object_type.section())


def _convex_ccw(vertices) -> np.ndarray:
    v = np.asarray(vertices, dtype=float)
    if v.ndim != 2 or v.shape[1] != 2 or len(v) < 3 or not np.isfinite(v).all():
        raise InputError(f"polygon: need a finite (k >= 3, 2) vertex array, got shape {v.shape}")
    hull = shapely.Polygon(v).convex_hull
    if hull.geom_type != "Polygon" or hull.area <= 0:
        raise InputError("polygon: vertices span no area")
    ring = np.asarray(shapely.orient_polygons(hull).exterior.coords)[:-1]
    return ring


@dataclass(frozen=True)
class PolygonSet:
    """S convex polygons, padded to K vertices (the padding repeats the last vertex)."""

    vertices: np.ndarray  # (S, K, 2)
    valid: np.ndarray  # (S, K) edge k -> k + 1 has length
    normals: np.ndarray  # (S, K, 2) outward unit edge normals (zero on padding)
    centers: np.ndarray  # (S, 2) vertex centroid
    radii: np.ndarray  # (S,) bounding radius about the centre

    @classmethod
    def from_polygons(cls, polygons: Sequence[np.ndarray]) -> PolygonSet:
        polys = [_convex_ccw(p) for p in polygons]
        if not polys:
            raise InputError("polygon set: no polygons")
        K = max(len(p) for p in polys)
        V = np.array([np.vstack([p, np.repeat(p[-1:], K - len(p), axis=0)]) for p in polys])
        e = np.roll(V, -1, axis=1) - V
        L = np.hypot(e[..., 0], e[..., 1])
        valid = L > 1e-12
        Ls = np.where(valid, L, 1.0)
        normals = np.stack([e[..., 1] / Ls, -e[..., 0] / Ls], -1) * valid[..., None]
        centers = np.array([p.mean(axis=0) for p in polys])
        radii = np.array([np.hypot(*(p - c).T).max() for p, c in zip(polys, centers, strict=True)])
        return cls(V, valid, normals, centers, radii)

    def __len__(self) -> int:
        return len(self.vertices)

    def polygon(self, i: int) -> np.ndarray:
        """Polygon i without padding."""
        v = self.vertices[i]
        keep = np.ones(len(v), dtype=bool)
        keep[1:] = np.any(np.abs(np.diff(v, axis=0)) > 0, axis=1)
        return v[keep]


def _point_segment_distance(q: np.ndarray, a: np.ndarray, e: np.ndarray, valid: np.ndarray) -> np.ndarray:
    """Distance from points q (L, Q, 2) to segments a -> a + e (L, E, 2); min over segments: (L, Q)."""
    d = q[:, :, None, :] - a[:, None, :, :]  # (L, Q, E, 2)
    L2 = np.sum(e * e, -1)[:, None, :]
    t = np.clip(np.sum(d * e[:, None], -1) / np.maximum(L2, _TINY), 0.0, 1.0)
    r = d - t[..., None] * e[:, None]
    d2 = np.where(valid[:, None, :], np.sum(r * r, -1), np.inf)
    return np.sqrt(d2.min(axis=-1))


def signed_distances(outline: ObjectOutline, X_HO: np.ndarray, polygons: PolygonSet,
                     cutoff: float) -> np.ndarray:
    """Signed distance (N, S) between the object at poses X_HO (N, 3) and each polygon.

    Negative values are penetration depths (separating-axis overlap for two
    polygons, exact for a disk). Exact wherever the true value is below
    ``cutoff``; elsewhere a lower bound that is at least ``cutoff``.
    """
    X = np.asarray(X_HO, dtype=float).reshape(-1, 3)
    # Cull by bounding circles: |p_O - centre| - r_obj - r_poly is a lower bound.
    lb = (np.hypot(X[:, None, 0] - polygons.centers[:, 0], X[:, None, 1] - polygons.centers[:, 1])
          - outline.bounding_radius - polygons.radii)
    out = np.maximum(lb, cutoff)
    n, s = np.nonzero(lb < cutoff)
    if n.size:
        out[n, s] = pair_signed_distances(outline, X[n], polygons, s, cutoff)
    return out


def pair_signed_distances(outline: ObjectOutline, X: np.ndarray, polygons: PolygonSet, s: np.ndarray,
                          cutoff: float) -> np.ndarray:
    """Signed distance (L,) between the object at pose X[l] and polygon s[l], exact below
    ``cutoff`` and a lower bound of at least ``cutoff`` elsewhere."""
    n = np.arange(len(X))
    PV = polygons.vertices[s]  # (L, K, 2)
    Pn = polygons.normals[s]
    Pvalid = polygons.valid[s]
    if outline.radius is not None:
        q = X[n, None, :2]  # (L, 1, 2)
        hp = np.where(Pvalid, np.sum((q - PV) * Pn, -1), -np.inf).max(axis=1)
        d = hp.copy()
        far = hp > 0  # outside: the distance to the boundary, at least the half-plane value
        if far.any():
            Pe = np.roll(PV[far], -1, axis=1) - PV[far]
            d[far] = _point_segment_distance(q[far], PV[far], Pe, Pvalid[far])[:, 0]
        return d - outline.radius
    OV = outline.vertices
    ov = se2.transform_points(X[n], OV)  # (L, V, 2)
    # Separating axes, in two stages so that far pairs drop out early: polygon normals against
    # object vertices, then object normals against polygon vertices. The largest separation is
    # the overlap depth when negative and a lower bound of the distance otherwise.
    sep_p = np.einsum("lkvj,lkj->lkv", ov[:, None, :, :] - PV[:, :, None, :], Pn).min(axis=2)
    d = np.where(Pvalid, sep_p, -np.inf).max(axis=1)
    live = np.flatnonzero(d < cutoff)
    ov, PV, Pvalid = ov[live], PV[live], Pvalid[live]
    oe = np.roll(ov, -1, axis=1) - ov
    oL = np.hypot(oe[..., 0], oe[..., 1])
    on = np.stack([oe[..., 1], -oe[..., 0]], -1) / np.maximum(oL, _TINY)[..., None]
    sep_o = np.einsum("lvkj,lvj->lvk", PV[:, None, :, :] - ov[:, :, None, :], on).min(axis=2).max(axis=1)
    dl = np.maximum(d[live], sep_o)
    # Only separated pairs closer than the cutoff need the exact vertex-edge distance.
    near = (dl >= 0) & (dl < cutoff)
    if near.any():
        pv, pvalid, o, oe_n = PV[near], Pvalid[near], ov[near], oe[near]
        pe = np.roll(pv, -1, axis=1) - pv
        dl[near] = np.minimum(_point_segment_distance(o, pv, pe, pvalid).min(axis=1),
                              _point_segment_distance(pv, o, oe_n, oL[near] > _TINY).min(axis=1))
    d[live] = dl
    return d
