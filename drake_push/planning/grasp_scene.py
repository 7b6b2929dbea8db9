"""The planar scene a push-grasp or static-grasp planner sees: goal and obstacle samples in W.

Obstacles are footprints (every sample of every other object, and every immovable box
reaching into the hand's height band), each classified once as a circle, a small convex
polygon or neither, so that the swept-hand tests (:mod:`drake_push.planning.swept_hand`)
run as array arithmetic.
"""

from __future__ import annotations

import collections
import dataclasses as dc

import numpy as np
import shapely
from shapely.geometry.base import BaseGeometry

from drake_push.capture.region import PUSH_HEIGHT
from drake_push.core.geometry import ccw
from drake_push.core.uncertainty import object_samples
from drake_push.core.world import WorldModel, place


@dc.dataclass
class GraspScene:
    """The planar scene a grasp planner sees: goal samples and obstacle samples in W."""

    world: WorldModel
    target: str
    goal_samples: np.ndarray  # (n, 3) X_WO samples of the goal object
    obstacle_names: list[str]  # one per obstacle geometry
    obstacle_geoms: list[BaseGeometry]  # footprints of obstacle samples and immovable boxes in W
    support_z: float
    push_height: float = PUSH_HEIGHT

    def __post_init__(self) -> None:
        self._tree = shapely.STRtree(self.obstacle_geoms) if self.obstacle_geoms else None
        self.obstacle_array = np.array(self.obstacle_geoms, dtype=object)
        shapely.prepare(self.obstacle_array)
        self.obstacle_bounds = shapely.bounds(self.obstacle_array).reshape(-1, 4)
        self._classify_obstacles()

    def _classify_obstacles(self) -> None:
        """Each obstacle as a primitive for :func:`~drake_push.planning.swept_hand.convex_hits`:
        a circle (a cylinder's outline: many vertices, all equidistant from the centre; its
        circumscribed circle, the true cylinder), a convex polygon of few vertices (boxes), or
        neither (GEOS)."""
        n = len(self.obstacle_geoms)
        self.obstacle_kind = np.zeros(n, dtype=int)
        self.obstacle_circle = np.zeros((n, 3))
        self.obstacle_slot = np.zeros(n, dtype=int)
        polys: dict[int, list[np.ndarray]] = collections.defaultdict(list)
        groups: dict[int, list[int]] = collections.defaultdict(list)
        for k, g in enumerate(self.obstacle_geoms):
            if g.geom_type != "Polygon" or len(g.interiors):
                continue
            V = ccw(np.asarray(g.exterior.coords)[:-1])
            c = V.mean(axis=0)
            r = np.hypot(*(V - c).T)
            if len(V) >= 16 and np.ptp(r) < 1e-9 * max(r.max(), 1e-9):
                self.obstacle_kind[k], self.obstacle_circle[k] = 1, (*c, r.max())
            elif len(V) <= 8 and g.convex_hull.area - g.area <= 1e-12:
                self.obstacle_kind[k], self.obstacle_slot[k] = 2, len(polys[len(V)])
                polys[len(V)].append(V)
                groups[len(V)].append(k)
        self.obstacle_polygon = {V: np.array(p) for V, p in polys.items()}
        self.obstacle_polygon_groups = {V: np.array(idx) for V, idx in groups.items()}
        # A circle's box, not its polygon's: the broad phase must not cut off what the
        # circle test would hit (up to r (1 - cos(pi / n)) beyond the polygon's bounds).
        circ = self.obstacle_kind == 1
        if circ.any():
            c, r = self.obstacle_circle[circ, :2], self.obstacle_circle[circ, 2:]
            self.obstacle_bounds[circ] = np.hstack([c - r, c + r])

    @property
    def target_type(self):
        return self.world.object(self.target).type

    def hits(self, geom) -> list[str]:
        """Names of the obstacles that ``geom`` (a geometry or an array of them) overlaps."""
        if self._tree is None:
            return []
        idx = self._tree.query(geom, predicate="intersects")
        if idx.ndim == 2:
            idx = idx[1]
        return sorted({self.obstacle_names[int(i)] for i in idx})


def make_scene(world: WorldModel, target: str, goal_samples: np.ndarray | None = None,
               obstacle_samples: dict[str, np.ndarray] | None = None, seed: int = 0,
               push_height: float = PUSH_HEIGHT) -> GraspScene:
    """The planar scene of ``world`` for grasping ``target``; samples from the scenario's
    uncertainty unless given. Obstacles: every other object (each sample) and every
    immovable box that reaches into the hand's height band above the support."""
    obj = world.object(target)
    rng = np.random.default_rng(seed)
    if goal_samples is None:
        goal = object_samples(obj, rng)
    else:
        goal = np.asarray(goal_samples, dtype=float).reshape(-1, 3)
    names, geoms = [], []
    for other in world.objects.values():
        if other.name == target:
            continue
        samples = (obstacle_samples or {}).get(other.name)
        if samples is None:
            samples = object_samples(other, rng)
        outline = other.type.section()
        for pose in np.asarray(samples).reshape(-1, 3):
            names.append(other.name)
            geoms.append(place(outline, pose))
    z0 = obj.z
    z_band = (z0 + 1e-3, z0 + push_height + 0.12)
    for box in world.boxes:
        lo, hi = box.z_range
        if hi > z_band[0] and lo < z_band[1]:
            names.append(box.name)
            geoms.append(box.footprint_W)
    return GraspScene(world, target, goal, names, geoms, z0, push_height)
