"""Convex polygons as vertex arrays: orientation, edge normals and the one overlap test.

Polygons are (..., k, 2) arrays of vertices, counter-clockwise (ccw) unless
said otherwise, batched over leading dimensions so that the planners test many
hand sweeps, object poses and obstacles in one call. Shapely (GEOS) remains
the tool for general geometry; these are the planners' inner loops.
"""

from __future__ import annotations

import numpy as np


def signed_area(P: np.ndarray) -> float:
    """Signed area of polygon P (k, 2): positive when counter-clockwise."""
    return 0.5 * float(np.sum(P[:, 0] * np.roll(P[:, 1], -1) - np.roll(P[:, 0], -1) * P[:, 1]))


def ccw(P: np.ndarray) -> np.ndarray:
    """The polygon P (k, 2) with its vertices in counter-clockwise order."""
    return P[::-1] if signed_area(P) < 0 else P


def edge_normals(V: np.ndarray) -> np.ndarray:
    """Unit outward normals (..., k, 2) of the edges V[i] -> V[i + 1] of ccw polygons V (..., k, 2)."""
    e = np.roll(V, -1, axis=-2) - V
    n = np.stack([e[..., 1], -e[..., 0]], -1)
    return n / np.maximum(np.linalg.norm(n, axis=-1, keepdims=True), 1e-15)


def convex_overlap(A: np.ndarray, B: np.ndarray, pad: float = 0.0, axes: np.ndarray | None = None,
                   sweep: np.ndarray | None = None) -> np.ndarray:
    """(M,) whether convex ccw polygons A (M, ka, 2) and B (M, kb, 2) overlap or are closer than
    ``pad`` (touching counts), by separating axes.

    ``axes`` (M, ka + kb, 2): the unit edge normals of A and B when the caller has them
    already (e.g. rotated once from a table), else computed. ``sweep`` (2,): A is swept along
    this vector (its sweep's extra axis, the normal to the sweep, is added)."""
    if axes is None:
        axes = np.concatenate([edge_normals(A), edge_normals(B)], axis=1)
    if sweep is not None:
        d = np.asarray(sweep, dtype=float)
        n = np.array([-d[1], d[0]]) / max(np.hypot(*d), 1e-15)
        axes = np.concatenate([axes, np.broadcast_to(n, (len(A), 1, 2))], axis=1)
    pa = np.einsum("mad,mkd->mak", axes, A)
    pb = np.einsum("mad,mkd->mak", axes, B)
    a_lo, a_hi = pa.min(-1), pa.max(-1)
    if sweep is not None:
        t = axes @ np.asarray(sweep, dtype=float)
        a_lo, a_hi = a_lo + np.minimum(t, 0.0), a_hi + np.maximum(t, 0.0)
    sep = (pb.min(-1) - a_hi > pad) | (a_lo - pb.max(-1) > pad)
    return ~sep.any(axis=1)
