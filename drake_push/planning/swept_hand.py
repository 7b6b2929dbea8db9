"""The hand's sweep along a push and which obstacles it meets.

The hand's planar footprint is a few convex parts; swept along +x of frame h by D each
part sweeps a convex polygon (:class:`SweptHand`: fixed vertex patterns, so the sweeps of
many candidates are array arithmetic). Overlap with the scene's obstacles
(:class:`~drake_push.planning.grasp_scene.GraspScene`): bounding boxes first, then exact
tests by obstacle kind (circle, convex polygon by separating axes, else GEOS).
:class:`HitLog` keeps which candidate hit what, named only when a failure reason needs it.
"""

from __future__ import annotations

import numpy as np
import shapely

from drake_push.core import se2
from drake_push.core.geometry import ccw, convex_overlap
from drake_push.planning.grasp_scene import GraspScene


def stack_polygons(polygons) -> tuple[np.ndarray, np.ndarray]:
    """All vertices (K, 2) of a list of polygons and the polygon index of each."""
    return np.vstack(polygons), np.repeat(np.arange(len(polygons)), [len(p) for p in polygons])


def swept_hand(stacked: tuple[np.ndarray, np.ndarray], X_Wh0: np.ndarray, distance: float) -> np.ndarray:
    """The hand's planar footprint (``stack_polygons`` of its convex parts) swept along
    its +x by ``distance`` from X_Wh0, in W: an array of convex polygons, one per part."""
    return swept_hands(stacked, np.asarray(X_Wh0, dtype=float).reshape(1, 3), np.array([distance]))


def swept_hands(stacked: tuple[np.ndarray, np.ndarray], X_Wh0: np.ndarray, distances: np.ndarray
                ) -> np.ndarray:
    """:func:`swept_hand` for M start poses (M, 3) and distances (M,) in one vectorised
    construction: (M * parts,) convex polygons, pose-major."""
    V, idx = stacked
    P = int(idx.max()) + 1
    order = np.argsort(np.concatenate([idx, idx]), kind="stable")
    local = np.vstack([V, V])[order]  # (2K, 2): both copies of each part, grouped by part
    shift = np.concatenate([np.zeros(len(V)), np.ones(len(V))])[order]
    parts = np.concatenate([idx, idx])[order]
    M = len(X_Wh0)
    x = local[None, :, 0] + shift[None, :] * np.asarray(distances)[:, None]  # (M, 2K)
    y = np.broadcast_to(local[None, :, 1], x.shape)
    pts = se2.transform_points(X_Wh0, np.stack([x, y], -1)).reshape(-1, 2)
    ids = (np.arange(M)[:, None] * P + parts[None, :]).ravel()
    return shapely.convex_hull(shapely.multipoints(pts, indices=ids))


class SweptHand:
    """The hand's convex parts swept along +x, as fixed vertex patterns: a convex polygon P
    translated by D > 0 sweeps the polygon made of P's back chain (top vertex to bottom,
    counter-clockwise) and the front chain of P + D (bottom to top), so the sweeps of
    many poses and distances are plain array arithmetic (no convex hulls)."""

    def __init__(self, polygons) -> None:
        self.local: list[np.ndarray] = []  # per part (V, 2) in h
        self.shift: list[np.ndarray] = []  # per part (V,) 1 where the vertex moves with D
        for P in polygons:
            P = ccw(np.asarray(P, dtype=float))
            V = len(P)
            top, bot = int(np.argmax(P[:, 1])), int(np.argmin(P[:, 1]))
            back = [(top + k) % V for k in range((bot - top) % V + 1)]
            front = [(bot + k) % V for k in range((top - bot) % V + 1)]
            self.local.append(P[back + front])
            self.shift.append(np.r_[np.zeros(len(back)), np.ones(len(front))])

    def world(self, X_Wh0: np.ndarray, D: np.ndarray) -> list[np.ndarray]:
        """Per part, the swept polygons (M, V, 2) in W of M start poses (M, 3) and distances (M,)."""
        out = []
        for local, shift in zip(self.local, self.shift, strict=True):
            x = local[None, :, 0] + shift[None, :] * np.asarray(D, dtype=float)[:, None]
            y = np.broadcast_to(local[None, :, 1], x.shape)
            out.append(se2.transform_points(X_Wh0, np.stack([x, y], -1)))
        return out


def polygon_hits(scene: GraspScene, groups: list[np.ndarray], owners: list[np.ndarray] | None = None
                 ) -> tuple[np.ndarray, np.ndarray]:
    """Which convex polygons overlap which obstacles: ``groups`` of counter-clockwise convex
    polygons (M_g, V_g, 2) in W, each polygon owned by a candidate (``owners[g]`` (M_g,),
    default its row). Bounding boxes first, then an exact test per pair whose boxes meet
    (:func:`convex_hits`). Returns the (candidate, obstacle index) pairs that overlap."""
    bb = scene.obstacle_bounds
    who, what = [], []
    for g, C in enumerate(groups):
        if not len(C):
            continue
        lo, hi = C.min(axis=1), C.max(axis=1)  # (M, 2)
        near = ((lo[:, None, 0] <= bb[None, :, 2]) & (hi[:, None, 0] >= bb[None, :, 0])
                & (lo[:, None, 1] <= bb[None, :, 3]) & (hi[:, None, 1] >= bb[None, :, 1]))
        i, j = np.nonzero(near)
        if not len(i):
            continue
        hit = convex_hits(scene, C, i, j)
        owner = np.arange(len(C)) if owners is None else owners[g]
        who.append(owner[i[hit]])
        what.append(j[hit])
    if not who:
        return np.zeros(0, dtype=int), np.zeros(0, dtype=int)
    return np.concatenate(who), np.concatenate(what)


def convex_hits(scene: GraspScene, C: np.ndarray, i: np.ndarray, j: np.ndarray) -> np.ndarray:
    """Whether polygon C[i[k]] (convex, ccw) overlaps obstacle j[k], for every k: circles by
    the distance of their centre from the polygon, convex polygons by separating axes,
    anything else by GEOS."""
    out = np.zeros(len(i), dtype=bool)
    kinds = scene.obstacle_kind[j]
    k = np.flatnonzero(kinds == 1)
    if len(k):
        out[k] = _circle_hits(C[i[k]], scene.obstacle_circle[j[k]])
    for V, idx in scene.obstacle_polygon_groups.items():
        k = np.flatnonzero((kinds == 2) & np.isin(j, idx))
        if len(k):
            out[k] = convex_overlap(C[i[k]], scene.obstacle_polygon[V][scene.obstacle_slot[j[k]]])
    k = np.flatnonzero(kinds == 0)
    if len(k):
        out[k] = shapely.intersects(shapely.polygons(C[i[k]]), scene.obstacle_array[j[k]])
    return out


def _edges(P: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Start points and outward normals (not unit) of the edges of ccw polygons P (k, V, 2)."""
    e = np.roll(P, -1, axis=1) - P
    return P, np.stack([e[..., 1], -e[..., 0]], -1)


def _circle_hits(P: np.ndarray, circles: np.ndarray) -> np.ndarray:
    """Convex ccw polygons P (k, V, 2) against circles (k, 3) (x, y, r): overlap (touching counts)."""
    c, r = circles[:, None, :2], circles[:, 2]
    a, n = _edges(P)
    e = np.roll(P, -1, axis=1) - a
    inside = np.all(np.einsum("kvi,kvi->kv", n, c - a) <= 0.0, axis=1)
    t = np.clip(np.einsum("kvi,kvi->kv", c - a, e) / np.maximum(np.einsum("kvi,kvi->kv", e, e), 1e-300), 0, 1)
    d2 = np.sum((a + t[..., None] * e - c) ** 2, axis=-1).min(axis=1)
    return inside | (d2 <= r ** 2)


class HitLog:
    """Which obstacles each candidate (direction, offset) of one preshape hit, kept as index
    arrays and named only when a failure reason needs them."""

    def __init__(self, names: list[str]) -> None:
        self.names = names
        self._parts: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []

    def get(self, key: tuple[int, int], default=None) -> list[str]:
        out = set()
        for sel, who, what in self._parts:
            rows = np.flatnonzero((sel[who, 0] == key[0]) & (sel[who, 1] == key[1]))
            out.update(self.names[int(j)] for j in what[rows])
        return sorted(out) if out else (default if default is not None else [])

    def add(self, sel: np.ndarray, who: np.ndarray, what: np.ndarray) -> None:
        self._parts.append((sel, who, what))


def record_hits(scene: GraspScene, pairs: tuple[np.ndarray, np.ndarray], M: int, hits: HitLog,
                 sel: np.ndarray) -> np.ndarray:
    """(M,) whether each of M candidates hit an obstacle, from :func:`polygon_hits`'s pairs
    (logged in ``hits`` against ``sel``'s rows, the candidates' (direction, offset) indices)."""
    who, what = pairs
    hit = np.zeros(M, dtype=bool)
    hit[who] = True
    hits.add(sel, who, what)
    return hit
