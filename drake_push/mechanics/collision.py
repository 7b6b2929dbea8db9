"""Vectorised contact detection between a pusher and an object footprint.

For M relative poses X_OH (pusher frame H in object frame O) at once, returns
the contact candidates closer than a margin as a sparse list (sample index,
point, normal, gap). Candidates are feature pairs with their closest points:
pusher circles and pusher polygon vertices against the object outline, and
object outline vertices (or the centre of a round object) against each convex
pusher polygon. A cheap lower bound on the distance (largest half-plane
distance to a convex polygon, bounding circles) discards far pairs before the
exact closest-point computation, which is what keeps hand pushes fast.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from drake_push.core.footprint import Circle, Footprint
from drake_push.mechanics.pusher import Pusher

_TINY = 1e-12


@dataclass(frozen=True)
class ObjectShape:
    """An object outline prepared for queries: a disk of ``radius`` centred on O,
    or segments ``a -> b`` (material on their left) whose starts are the vertices."""

    radius: float | None
    a: np.ndarray
    b: np.ndarray
    bounding_radius: float

    @classmethod
    def from_footprint(cls, footprint: Footprint) -> ObjectShape:
        if isinstance(footprint, Circle):
            z = np.zeros((0, 2))
            return cls(footprint.radius, z, z, footprint.radius)
        rings = footprint.rings()
        a = np.vstack(rings)
        b = np.vstack([np.roll(r, -1, axis=0) for r in rings])
        return cls(None, a, b, float(np.hypot(a[:, 0], a[:, 1]).max()))

    @property
    def is_circle(self) -> bool:
        return self.radius is not None


@dataclass
class Contacts:
    """L contact candidates: ``sample`` (L,) index into the queried poses; ``p``
    (L, 2) point on the object (O); ``n`` (L, 2) unit normal of the force the
    pusher would apply (into the object); ``gap`` (L,) signed distance, m
    (negative = overlap); ``src`` (L, 2) the matching pusher point (O)."""

    sample: np.ndarray
    p: np.ndarray
    n: np.ndarray
    gap: np.ndarray
    src: np.ndarray


@dataclass(frozen=True)
class PusherShape:
    """A pusher's polygons as padded edge arrays (P, K) for vectorised queries."""

    circles: np.ndarray
    vertices: np.ndarray
    ax: np.ndarray
    ay: np.ndarray
    ex: np.ndarray
    ey: np.ndarray
    L2: np.ndarray
    nx: np.ndarray
    ny: np.ndarray
    valid: np.ndarray
    cx: np.ndarray  # (P,) bounding circle of each polygon: centre and radius
    cy: np.ndarray
    cr: np.ndarray

    @classmethod
    def from_pusher(cls, pusher: Pusher) -> PusherShape:
        P = pusher.padded_polygons  # (P, K, 2)
        if len(P) == 0:
            z = np.zeros((0, 1))
            e0 = np.zeros(0)
            return cls(pusher.circles, pusher.vertices, z, z, z, z, z, z, z, z.astype(bool),
                       e0, e0, e0)
        e = np.roll(P, -1, axis=1) - P
        L2 = np.sum(e * e, -1)
        valid = L2 > _TINY
        L = np.sqrt(np.where(valid, L2, 1.0))
        # Outward normals of counter-clockwise polygons; padding edges get a
        # harmless copy that never decides (their half-plane value is -inf).
        nx, ny = e[..., 1] / L, -e[..., 0] / L
        centre = np.array([p.mean(axis=0) for p in pusher.polygons])
        radius = np.array([np.linalg.norm(p - m, axis=1).max()
                           for p, m in zip(pusher.polygons, centre, strict=True)])
        return cls(pusher.circles, pusher.vertices, P[..., 0], P[..., 1], e[..., 0], e[..., 1],
                   np.where(valid, L2, 1.0), nx, ny, valid, centre[:, 0], centre[:, 1], radius)


def _rot(th: np.ndarray):
    return np.cos(th), np.sin(th)


def _point_vs_segments(qx, qy, a, b):
    """Points (L,) against segments (S,): closest point, distance, inward normal
    of the closest segment, inside flag (even-odd rule)."""
    ex, ey = (b - a)[:, 0], (b - a)[:, 1]
    L2 = np.maximum(ex * ex + ey * ey, _TINY)
    dx = qx[:, None] - a[:, 0]
    dy = qy[:, None] - a[:, 1]
    t = np.clip((dx * ex + dy * ey) / L2, 0.0, 1.0)
    rx, ry = dx - t * ex, dy - t * ey
    d2 = rx * rx + ry * ry
    k = np.argmin(d2, axis=1)
    rows = np.arange(len(qx))
    tk = t[rows, k]
    cx, cy = a[k, 0] + tk * ex[k], a[k, 1] + tk * ey[k]
    d = np.sqrt(d2[rows, k])
    Lk = np.sqrt(L2[k])
    inx, iny = -ey[k] / Lk, ex[k] / Lk
    ay, by = a[:, 1], b[:, 1]
    straddle = (ay > qy[:, None]) != (by > qy[:, None])
    with np.errstate(divide="ignore", invalid="ignore"):
        xint = a[:, 0] + (qy[:, None] - ay) * (b[:, 0] - a[:, 0]) / (by - ay)
    inside = (np.sum(straddle & (qx[:, None] < xint), axis=1) % 2) == 1
    return cx, cy, d, inx, iny, inside


def _normal(cx, cy, qx, qy, d, fx, fy, flip):
    """Unit direction from q to c (times -1 where ``flip``), falling back to the
    feature normal (fx, fy) where the points coincide."""
    s = np.where(flip, -1.0, 1.0)
    ok = d > 1e-9
    dd = np.where(ok, d, 1.0)
    return np.where(ok, s * (cx - qx) / dd, fx), np.where(ok, s * (cy - qy) / dd, fy)


def find_contacts(
    shape: ObjectShape, pusher: PusherShape, X_OH: np.ndarray, margin: float
) -> Contacts:
    """Contact candidates with gap < ``margin`` for pusher poses X_OH (M, 3) in O."""
    c, s = _rot(X_OH[:, 2])
    tx, ty = X_OH[:, 0], X_OH[:, 1]
    out: list[tuple[np.ndarray, ...]] = []
    # 1. Pusher circles and polygon vertices against the object outline (frame O).
    pts = [pusher.circles[:, :2]] if len(pusher.circles) else []
    rad = [pusher.circles[:, 2]] if len(pusher.circles) else []
    if len(pusher.vertices) and not shape.is_circle:
        pts.append(pusher.vertices)
        rad.append(np.zeros(len(pusher.vertices)))
    if pts:
        P = np.vstack(pts)
        r = np.concatenate(rad)
        qx = c[:, None] * P[:, 0] - s[:, None] * P[:, 1] + tx[:, None]  # (M, Q)
        qy = s[:, None] * P[:, 0] + c[:, None] * P[:, 1] + ty[:, None]
        near = np.hypot(qx, qy) < shape.bounding_radius + r + margin
        m, j = np.nonzero(near)
        qx, qy, r = qx[m, j], qy[m, j], r[j]
        if shape.is_circle:
            d = np.hypot(qx, qy)
            dd = np.where(d > _TINY, d, 1.0)
            nx = np.where(d > _TINY, -qx / dd, 1.0)
            ny = np.where(d > _TINY, -qy / dd, 0.0)
            gap = d - r - shape.radius
            px, py = -shape.radius * nx, -shape.radius * ny
        else:
            px, py, d, inx, iny, inside = _point_vs_segments(qx, qy, shape.a, shape.b)
            nx, ny = _normal(px, py, qx, qy, d, inx, iny, inside)
            gap = np.where(inside, -d, d) - r
        keep = gap < margin
        out.append((m[keep], px[keep], py[keep], nx[keep], ny[keep], gap[keep],
                    (qx + r * nx)[keep], (qy + r * ny)[keep]))
    # 2. Object vertices (or a round object's centre) against pusher polygons (frame H).
    if pusher.ax.shape[0]:
        V = np.zeros((1, 2)) if shape.is_circle else shape.a
        R0 = shape.radius if shape.is_circle else 0.0
        # Object points in H: p_H = R^T (p_O - t).
        ux = V[:, 0][None] - tx[:, None]
        uy = V[:, 1][None] - ty[:, None]
        hx = c[:, None] * ux + s[:, None] * uy  # (M, Q)
        hy = -s[:, None] * ux + c[:, None] * uy
        # Two lower bounds of the distance to each convex polygon discard far
        # pairs: the bounding circle, then the largest half-plane value.
        dc = np.hypot(hx[..., None] - pusher.cx, hy[..., None] - pusher.cy) - pusher.cr
        m, j, k = np.nonzero(dc < margin + R0)  # pairs (sample, point, polygon)
        qx, qy = hx[m, j], hy[m, j]
        hp = np.where(pusher.valid[k], (qx[:, None] - pusher.ax[k]) * pusher.nx[k]
                      + (qy[:, None] - pusher.ay[k]) * pusher.ny[k], -np.inf)  # (L, K)
        hmax = hp.max(axis=1, initial=-np.inf)
        near = hmax < margin + R0
        m, j, k, qx, qy, hmax = m[near], j[near], k[near], qx[near], qy[near], hmax[near]
        if m.size:
            ax, ay = pusher.ax[k], pusher.ay[k]  # (L, K)
            ex, ey, L2 = pusher.ex[k], pusher.ey[k], pusher.L2[k]
            dx, dy = qx[:, None] - ax, qy[:, None] - ay
            t = np.clip((dx * ex + dy * ey) / L2, 0.0, 1.0)
            rx, ry = dx - t * ex, dy - t * ey
            d2 = np.where(pusher.valid[k], rx * rx + ry * ry, np.inf)
            e = np.argmin(d2, axis=1)
            rows = np.arange(len(e))
            te = t[rows, e]
            cx = ax[rows, e] + te * ex[rows, e]
            cy = ay[rows, e] + te * ey[rows, e]
            d = np.sqrt(d2[rows, e])
            inside = hmax <= 0
            # Force on the object points from the pusher boundary to the object point.
            nhx, nhy = _normal(cx, cy, qx, qy, d, pusher.nx[k, e], pusher.ny[k, e], ~inside)
            gap = np.where(inside, -d, d) - R0
            # Back to frame O.
            cm, sm = c[m], s[m]
            nx = cm * nhx - sm * nhy
            ny = sm * nhx + cm * nhy
            sx = cm * cx - sm * cy + tx[m]
            sy = sm * cx + cm * cy + ty[m]
            qox, qoy = V[j, 0], V[j, 1]
            px, py = qox - R0 * nx, qoy - R0 * ny
            keep = gap < margin
            out.append((m[keep], px[keep], py[keep], nx[keep], ny[keep], gap[keep],
                        sx[keep], sy[keep]))
    if not out:
        z = np.zeros(0)
        return Contacts(z.astype(int), np.zeros((0, 2)), np.zeros((0, 2)), z, np.zeros((0, 2)))
    cols = [np.concatenate(col) for col in zip(*out, strict=True)]
    return Contacts(cols[0], np.column_stack(cols[1:3]), np.column_stack(cols[3:5]), cols[5],
                    np.column_stack(cols[6:8]))
