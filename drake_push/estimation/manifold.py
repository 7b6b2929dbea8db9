"""Contact manifold precomputation: hand-relative object poses that touch the hand.

The contact manifold is the set of object poses X_HO where the object
touches the hand without penetrating it: for each orientation theta, the
boundary of the configuration-space obstacle (the union over hand polygons of
the Minkowski sums P_i + (-R(theta) O)). We sample it once, on an orientation
grid and at a fixed arclength spacing along each boundary, inside a region of
interest in front of the hand, and record which sensor patches each sample
touches. The manifold particle filter then draws contact states from the
observation model by picking samples in proportion to p(z | pattern).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
import shapely
from scipy.spatial import cKDTree

from drake_push.core.errors import InputError
from drake_push.estimation.observation import ContactObservationModel


@dataclass(frozen=True)
class ContactManifold:
    """M contact poses X_HO (M, 3), grouped by their noise-free sensor pattern.

    patterns: (U, S) bool, the distinct patterns; counts: (U,) samples per
    pattern; order/starts: sample indices sorted by pattern, and where each
    pattern's block starts, so drawing within a pattern is one index lookup.
    """

    poses: np.ndarray
    pattern_index: np.ndarray  # (M,) into patterns
    patterns: np.ndarray
    counts: np.ndarray
    order: np.ndarray
    starts: np.ndarray
    theta_step: float
    spacing: float
    _tree_cache: dict = field(default_factory=dict, compare=False, repr=False)

    @cached_property
    def scale(self) -> np.ndarray:
        """Per-axis scale (m, m, rad) of the search tree: the sampling resolution."""
        return np.array([self.spacing, self.spacing, self.theta_step])

    @cached_property
    def tree(self):
        """A k-d tree of the poses divided by :attr:`scale`, with copies shifted by
        +-2 pi near the angle seam, so that neighbourhoods wrap in theta."""
        X = self.poses / self.scale
        seam = 8.0  # tree units: any query radius used below
        lo = self.poses[:, 2] < -np.pi + seam * self.theta_step
        hi = self.poses[:, 2] > np.pi - seam * self.theta_step
        shift = np.array([0.0, 0.0, 2 * np.pi / self.theta_step])
        pts = np.vstack([X, X[lo] + shift, X[hi] - shift])
        self._tree_cache["ids"] = np.concatenate([np.arange(len(X)), np.flatnonzero(lo), np.flatnonzero(hi)])
        return cKDTree(pts)

    def tree_ids(self) -> np.ndarray:
        """Manifold index of each point of :attr:`tree`."""
        _ = self.tree
        return self._tree_cache["ids"]

    def __len__(self) -> int:
        return len(self.poses)

    @cached_property
    def grid(self) -> ManifoldGrid:
        """The samples binned by orientation and a square cell in (x, y), for the compiled
        kernel density estimate."""
        return ManifoldGrid.of(self)

    @cached_property
    def pattern_sizes(self) -> np.ndarray:
        """(U,) patches in contact per pattern."""
        return self.patterns.sum(axis=1)

    @cached_property
    def _pattern_matrix(self) -> np.ndarray:
        return self.patterns.astype(float)

    def pattern_log_likelihoods(self, z: np.ndarray, observation: ContactObservationModel) -> np.ndarray:
        """(U,) log p(z | pattern_u), as observation.log_likelihood_of_contacts, by one product."""
        z = np.asarray(z, dtype=bool)
        n_tp = self._pattern_matrix @ z.astype(float)
        n_fn = self.pattern_sizes - n_tp
        n_fp = float(np.count_nonzero(z)) - n_tp
        n_tn = z.size - self.pattern_sizes - n_fp
        return observation.log_likelihood_of_counts(n_tp, n_fn, n_fp, n_tn)

    def pattern_log_weights(self, z: np.ndarray, observation: ContactObservationModel) -> np.ndarray:
        """log of count_u * p(z | pattern_u): the probability of drawing pattern u given z."""
        return np.log(self.counts) + observation.log_likelihood_of_contacts(z, self.patterns)

    def sample(self, z: np.ndarray, n: int, observation: ContactObservationModel,
               rng: np.random.Generator) -> np.ndarray | None:
        """n poses X_HO (n, 3) drawn from p(z | x) restricted to the manifold; None where no
        manifold sample can explain z (perfect sensors and a reading no single contact makes)."""
        logw = self.pattern_log_weights(z, observation)
        if not np.isfinite(logw).any():
            return None
        p = np.exp(logw - logw.max())
        p /= p.sum()
        u = rng.choice(len(p), size=n, p=p)
        k = self.starts[u] + np.floor(rng.random(n) * self.counts[u]).astype(int)
        return self.poses[self.order[k]]


@dataclass(frozen=True)
class ManifoldGrid:
    """Manifold samples sorted into cells (orientation index, x cell, y cell) in CSR form.

    The manifold's orientations lie on a grid, so a cell is one orientation and
    a ``cell`` x ``cell`` square; a kernel's neighbourhood is a box of cells.
    ``dens`` is the kernel's zeroed work array (one per manifold, not thread-safe).
    """

    theta_index: np.ndarray  # (M,) int64
    n_theta: int
    theta_step: float
    x0: float
    y0: float
    cell: float
    nx: int
    ny: int
    cell_starts: np.ndarray  # (n_theta * nx * ny + 1,) int64
    cell_x: np.ndarray  # (M,) sample x, in cell order
    cell_y: np.ndarray  # (M,) sample y, in cell order
    cell_order: np.ndarray  # (M,) int64 sample indices sorted by cell
    dens: np.ndarray  # (M,) float, zero between calls

    @classmethod
    def of(cls, manifold: ContactManifold, cell: float = 0.004) -> ManifoldGrid:
        P = manifold.poses
        n_theta = round(2 * np.pi / manifold.theta_step)
        ti = np.rint((P[:, 2] + np.pi) / manifold.theta_step).astype(np.int64) % n_theta
        x0, y0 = float(P[:, 0].min()), float(P[:, 1].min())
        ix = np.floor((P[:, 0] - x0) / cell).astype(np.int64)
        iy = np.floor((P[:, 1] - y0) / cell).astype(np.int64)
        nx, ny = int(ix.max()) + 1, int(iy.max()) + 1
        key = (ti * nx + ix) * ny + iy
        order = np.argsort(key, kind="stable").astype(np.int64)
        starts = np.searchsorted(key[order], np.arange(n_theta * nx * ny + 1)).astype(np.int64)
        xs, ys = np.ascontiguousarray(P[order, 0]), np.ascontiguousarray(P[order, 1])
        return cls(ti, n_theta, float(manifold.theta_step), x0, y0, float(cell), nx, ny, starts, xs, ys,
                   order, np.zeros(len(P)))


def _cspace_obstacle(hand_polygons: list[np.ndarray], outline, theta: float):
    if outline.is_disk:
        return shapely.union_all([shapely.Polygon(p).buffer(outline.radius, quad_segs=32)
                                  for p in hand_polygons])
    c, s = np.cos(theta), np.sin(theta)
    neg = -(outline.vertices @ np.array([[c, s], [-s, c]]))  # -R(theta) v for each vertex
    parts = [shapely.MultiPoint((p[:, None, :] + neg[None, :, :]).reshape(-1, 2)).convex_hull
             for p in hand_polygons]
    return shapely.union_all(parts)


def build_contact_manifold(
    observation: ContactObservationModel,
    n_theta: int = 180,
    spacing: float = 0.001,
    bounds: tuple[float, float, float, float] | None = None,
) -> ContactManifold:
    """Sample the contact manifold of ``observation``'s object and hand.

    n_theta: orientations over [-pi, pi). spacing: arclength between samples
    along each boundary (m). bounds: (x_min, x_max, y_min, y_max) of the
    object origin in h; default: in front of the palm face (x_h >= 0) and
    within the hand's reach plus the object's radius.
    """
    if n_theta < 1 or not spacing > 0:
        raise InputError(f"contact manifold: need n_theta >= 1 and spacing > 0, got {n_theta}, {spacing}")
    hand = [observation.hand.polygon(i) for i in range(len(observation.hand))]
    allv = np.vstack(hand)
    r = observation.outline.bounding_radius
    if bounds is None:
        bounds = (0.0, allv[:, 0].max() + r, allv[:, 1].min() - r, allv[:, 1].max() + r)
    x0, x1, y0, y1 = bounds
    thetas = -np.pi + 2 * np.pi * np.arange(n_theta) / n_theta
    poses = []
    disk_boundary = None
    for theta in thetas:
        if observation.outline.is_disk and disk_boundary is not None:
            points = disk_boundary
        else:
            obstacle = _cspace_obstacle(hand, observation.outline, theta)
            points = _boundary_points(obstacle, spacing)
            keep = (points[:, 0] >= x0) & (points[:, 0] <= x1) & (points[:, 1] >= y0) & (points[:, 1] <= y1)
            points = points[keep]
            if observation.outline.is_disk:
                disk_boundary = points
        poses.append(np.column_stack([points, np.full(len(points), theta)]))
    X = np.vstack(poses)
    if len(X) == 0:
        raise InputError("contact manifold: no contact poses inside the bounds")
    contacts = observation.contacts(X)
    patterns, index, counts = np.unique(contacts, axis=0, return_inverse=True, return_counts=True)
    index = index.reshape(-1)
    order = np.argsort(index, kind="stable")
    starts = np.concatenate([[0], np.cumsum(counts)[:-1]])
    return ContactManifold(X, index, patterns, counts, order, starts, 2 * np.pi / n_theta, spacing)


def _boundary_points(geometry, spacing: float) -> np.ndarray:
    polys = geometry.geoms if geometry.geom_type == "MultiPolygon" else [geometry]
    out = []
    for poly in polys:
        for ring in [poly.exterior, *poly.interiors]:
            length = ring.length
            n = max(1, int(length / spacing))
            d = (np.arange(n) + 0.5) * (length / n)
            pts = shapely.line_interpolate_point(ring, d)
            out.append(shapely.get_coordinates(pts))
    return np.vstack(out) if out else np.zeros((0, 2))
