"""The outlines of a clutter scene's objects and boxes, and their vectorised overlap tests.

Disks (single cylinders) and convex polygons (everything else, by its convex hull: conservative),
each in its own frame; :class:`ShapeTable` tests many (shape, pose) pairs at once, the
clutter planners' object-object and object-obstacle checks along predicted trajectories.
"""

from __future__ import annotations

import dataclasses as dc

import numpy as np
import shapely

from drake_push.core import se2
from drake_push.core.geometry import convex_overlap, edge_normals


@dc.dataclass(frozen=True)
class Shape2D:
    """A planar outline in its own frame: a disk (``radius`` > 0 about ``centre``) or a ccw
    convex polygon. Objects with several parts use their convex hull (conservative)."""

    radius: float
    centre: np.ndarray
    polygon: np.ndarray
    bound: float  # largest distance of the outline from the frame origin

    @classmethod
    def of_type(cls, otype) -> Shape2D:
        parts = otype.parts
        if len(parts) == 1 and parts[0].kind == "cylinder":
            r = parts[0].size[0]
            c = np.asarray(parts[0].xy, dtype=float)
            return cls(r, c, np.zeros((0, 2)), float(np.hypot(*c) + r))
        return cls.of_polygon(np.asarray(otype.section().convex_hull.exterior.coords)[:-1])

    @classmethod
    def of_polygon(cls, pts: np.ndarray) -> Shape2D:
        ring = shapely.orient_polygons(shapely.Polygon(pts).convex_hull)
        poly = np.asarray(ring.exterior.coords)[:-1]
        return cls(0.0, np.zeros(2), poly, float(np.hypot(poly[:, 0], poly[:, 1]).max()))


def _circle_poly(c: np.ndarray, r, V: np.ndarray, pad: float) -> np.ndarray:
    """Disks (centres c (M, 2), radius r, scalar or (M,)) against convex ccw polygons V (M, k, 2)."""
    a, b = V, np.roll(V, -1, axis=1)
    e = b - a
    w = c[:, None, :] - a
    t = np.clip(np.einsum("mkd,mkd->mk", w, e) / np.maximum(np.einsum("mkd,mkd->mk", e, e), 1e-15), 0, 1)
    dist = np.linalg.norm(w - t[..., None] * e, axis=-1).min(axis=1)
    inside = (e[..., 0] * w[..., 1] - e[..., 1] * w[..., 0] >= 0).all(axis=1)
    return inside | (dist < r + pad)


def overlap(a: Shape2D, Xa: np.ndarray, b: Shape2D, Xb: np.ndarray, pad: float = 0.0) -> np.ndarray:
    """(M,) whether shape ``a`` at poses Xa (M, 3) and ``b`` at Xb (M, 3) overlap (or are closer
    than ``pad``). Broad phase on bounding circles, exact narrow phase on the survivors."""
    Xa, Xb = np.broadcast_arrays(np.asarray(Xa, dtype=float), np.asarray(Xb, dtype=float))
    out = np.zeros(len(Xa), dtype=bool)
    near = np.flatnonzero(np.hypot(*(Xa[:, :2] - Xb[:, :2]).T) < a.bound + b.bound + pad)
    if near.size == 0:
        return out
    Xa, Xb = Xa[near], Xb[near]
    if a.radius > 0 and b.radius > 0:
        ca = se2.transform_points(Xa, a.centre[None])[:, 0]
        cb = se2.transform_points(Xb, b.centre[None])[:, 0]
        out[near] = np.hypot(*(ca - cb).T) < a.radius + b.radius + pad
    elif a.radius > 0 or b.radius > 0:
        (ci, Xc), (pg, Xp) = ((a, Xa), (b, Xb)) if a.radius > 0 else ((b, Xb), (a, Xa))
        out[near] = _circle_poly(se2.transform_points(Xc, ci.centre[None])[:, 0], ci.radius,
                                 se2.transform_points(Xp, pg.polygon), pad)
    else:
        A, B = se2.transform_points(Xa, a.polygon), se2.transform_points(Xb, b.polygon)
        out[near] = convex_overlap(A, B, pad)
    return out


class ShapeTable:
    """Disks and convex polygons (padded to one vertex count) of a scene, for pair tests
    over many rows at once: broad phase on bounding circles, then one narrow phase per kind."""

    def __init__(self, shapes: list[Shape2D]) -> None:
        k = max([len(s.polygon) for s in shapes] + [3])
        self.radius = np.array([s.radius for s in shapes])
        self.centre = np.array([s.centre for s in shapes])
        self.bound = np.array([s.bound for s in shapes])
        V = np.zeros((len(shapes), k, 2))
        for i, s in enumerate(shapes):
            if len(s.polygon):
                V[i, :len(s.polygon)] = s.polygon
                V[i, len(s.polygon):] = s.polygon[-1]
        self.V = V
        self.N = edge_normals(V)

    @staticmethod
    def _rot(X: np.ndarray, p: np.ndarray) -> np.ndarray:
        """Rotate per-row points p (M, 2) or (M, k, 2) by the angles of X (M, 3)."""
        return se2.rotate(X[:, 2].reshape((-1,) + (1,) * (p.ndim - 2)), p)

    def hits(self, ia: np.ndarray, Xa: np.ndarray, ib: np.ndarray, Xb: np.ndarray, pad: float) -> np.ndarray:
        """(R,) whether shape ia[r] at Xa[r] and shape ib[r] at Xb[r] overlap (or are closer than pad)."""
        out = np.zeros(len(ia), dtype=bool)
        near = np.flatnonzero(np.hypot(Xa[:, 0] - Xb[:, 0], Xa[:, 1] - Xb[:, 1])
                              < self.bound[ia] + self.bound[ib] + pad)
        if near.size == 0:
            return out
        ia, ib, Xa, Xb = ia[near], ib[near], Xa[near], Xb[near]
        ca, cb = self.radius[ia] > 0, self.radius[ib] > 0
        sel = ca & cb
        if sel.any():
            pa = Xa[sel, :2] + self._rot(Xa[sel], self.centre[ia[sel]])
            pb = Xb[sel, :2] + self._rot(Xb[sel], self.centre[ib[sel]])
            out[near[sel]] = np.hypot(*(pa - pb).T) < self.radius[ia[sel]] + self.radius[ib[sel]] + pad
        sel = ca ^ cb
        if sel.any():
            ic = np.where(ca, ia, ib)[sel]
            ip = np.where(ca, ib, ia)[sel]
            Xc = np.where(ca[:, None], Xa, Xb)[sel]
            Xp = np.where(ca[:, None], Xb, Xa)[sel]
            c = Xc[:, :2] + self._rot(Xc, self.centre[ic])
            V = Xp[:, None, :2] + self._rot(Xp, self.V[ip])
            out[near[sel]] = _circle_poly(c, self.radius[ic], V, pad)
        sel = ~ca & ~cb
        if sel.any():
            A = Xa[sel, None, :2] + self._rot(Xa[sel], self.V[ia[sel]])
            B = Xb[sel, None, :2] + self._rot(Xb[sel], self.V[ib[sel]])
            axes = np.concatenate([self._rot(Xa[sel], self.N[ia[sel]]),
                                   self._rot(Xb[sel], self.N[ib[sel]])], 1)
            out[near[sel]] = convex_overlap(A, B, pad, axes=axes)
        return out
