"""Where an object may be put down: candidate stable poses ``StablePoses(o) - NGR`` (thesis 4.2, the goal
of an object moved out of the negative goal region) and the poses of a :class:`PoseGoal`.

A candidate is a planar pose X_WO = (x, y, theta) of the object standing upright on one support of
the scene (any support: the table top, a side table, another shelf board). It passes when

* the object's outline (``type.section()`` at the pose) lies inside the support's rectangle shrunk
  by :data:`SUPPORT_MARGIN` (the rectangles are convex, so testing the outline's vertices suffices);
* the object fits under the support's clearance;
* it overlaps no immovable box (furniture boards, obstacles) and no immovable object (footprint
  overlap above :data:`~drake_push.core.world.OVERLAP_AREA_TOL` and z-ranges overlapping by more than
  :data:`~drake_push.core.world.TOUCH_TOL`, as the scenario's start-state check);
* its volume Volume(o, {pose}) misses the blocked voxels: the NGR (for an :class:`AwayGoal`), the
  uncertainty volumes of every other movable object and avoidVol.

The volume test is the exact voxel test of :func:`~drake_push.planning.volumes.object_volume`
intersected with the blocked volume, done in 2-D: an object's parts are vertical prisms, so its
rasterised volume is, for each part, a set of full voxel columns over one z-index range. The
blocked voxels are collapsed over each part's z-range once per support, and each candidate's
column indices are looked up in that map (all candidates at once, with numpy). Measured on
``push_grasp_clutter.yaml`` (2 shared cores): 64 soda-can candidates in about 3-5 ms.

Order of preference (the returned order): small cost
``|p - p_0| + REACH_WEIGHT * (distance outside the comfortable reach band [REACH_MIN, REACH_MAX] of
the robot's base) + |z - z_0|``, with p_0, z_0 the object's initial position and support height:
near where the object is (short transfers, its own support first), within easy reach of the arm.
For a :class:`PoseGoal` the goal pose itself comes first, then samples of the goal region by
distance to it.
"""

from __future__ import annotations

import dataclasses as dc
import math
from collections.abc import Sequence

import numpy as np
import shapely

from drake_push.core.errors import InputError
from drake_push.core.objects import ObjectType, is_round
from drake_push.core.world import OVERLAP_AREA_TOL, TOUCH_TOL, Support
from drake_push.planning.rearrangement.action import AwayGoal, Goal, InHand, PoseGoal
from drake_push.planning.rearrangement.context import RearrangementContext
from drake_push.planning.volumes import Volume, box_points, cylinder_points, union

#: Margin (m) between the object's outline and the edge of its support.
SUPPORT_MARGIN = 0.03

#: Planar distances (m) from the robot's base within which placements are easy to reach.
REACH_MIN, REACH_MAX = 0.40, 0.85

#: Cost per metre outside the reach band (relative to metres moved).
REACH_WEIGHT = 3.0

#: Raw samples drawn per support for each candidate asked for (most are filtered out in clutter).
OVERSAMPLE = 4


@dc.dataclass(frozen=True)
class Placement:
    """A stable pose: X_WO = ``pose`` (x, y, theta; m, m, rad) on ``support`` ("FURNITURE/SUPPORT"),
    whose surface is at height ``z`` (m); ``cost`` its rank (lower first, see the module)."""

    pose: np.ndarray
    support: str
    z: float
    cost: float = 0.0


def stable_placements(ctx: RearrangementContext, obj: str, goal: Goal, avoid: Sequence[str], *,
                      n: int = 64, seed: int = 0) -> list[Placement]:
    """Up to ``n`` stable poses of ``obj`` that satisfy ``goal``, best first (see the module
    docstring for the tests and the order). ``AwayGoal``: on any support, off its NGR;
    ``PoseGoal``: inside the goal region on ``goal.support``. Deterministic for a ``seed``; an
    empty list when none passes."""
    if isinstance(goal, InHand):
        raise InputError("placements: an in-hand goal has no placement")
    if n < 1:
        raise InputError(f"placements: n must be at least 1, not {n}")
    world = ctx.world
    o = world.object(obj)
    rng = np.random.default_rng(seed)
    if isinstance(goal, PoseGoal):
        if goal.support not in world.supports:
            raise InputError(f"placements: no support named {goal.support!r} "
                             f"(supports: {', '.join(world.supports)})")
        supports = [world.supports[goal.support]]
    else:
        supports = list(world.supports.values())

    blocked_vols = [ctx.volumes[m] for m in ctx.movable if m != obj]
    blocked_vols.append(ctx.avoid_volume(avoid))
    if isinstance(goal, AwayGoal):
        blocked_vols.append(goal.ngr)
    blocked = union(blocked_vols)
    obstacles = _obstacles(ctx, obj)
    xy_base = world.X_WB.translation()[:2]
    out: list[Placement] = []
    for s in supports:
        if o.type.height > s.clearance + 1e-9:
            continue
        poses = (_goal_samples(goal, o, xy_base, n * OVERSAMPLE, rng) if isinstance(goal, PoseGoal)
                 else _support_samples(s, o, xy_base, n * OVERSAMPLE, rng))
        if not len(poses):
            continue
        ok = _inside_support(o.type, poses, s)
        ok[ok] = _misses_obstacles(o.type, poses[ok], s.z, obstacles)
        ok[ok] = _misses_volume(o.type, poses[ok], s.z, blocked)
        kept = poses[ok]
        if isinstance(goal, PoseGoal):
            cost = np.hypot(kept[:, 0] - goal.pose[0], kept[:, 1] - goal.pose[1])
        else:
            r = np.hypot(kept[:, 0] - xy_base[0], kept[:, 1] - xy_base[1])
            cost = (np.hypot(kept[:, 0] - o.pose[0], kept[:, 1] - o.pose[1])
                    + REACH_WEIGHT * (np.maximum(REACH_MIN - r, 0.0) + np.maximum(r - REACH_MAX, 0.0))
                    + abs(s.z - o.z))
        out.extend(Placement(p, s.name, s.z, float(c)) for p, c in zip(kept, cost, strict=True))
    out.sort(key=lambda p: p.cost)
    return out[:n]


# ---------------------------------------------------------------------------------------------
# candidates


def _yaw_following_bearing(o, xy: np.ndarray, xy_base: np.ndarray) -> np.ndarray:
    """Yaws keeping the object's orientation relative to the direction from the robot's base (a hand
    that held it there holds it the same way here; for round objects any yaw is the same)."""
    b0 = math.atan2(o.pose[1] - xy_base[1], o.pose[0] - xy_base[0])
    b = np.arctan2(xy[:, 1] - xy_base[1], xy[:, 0] - xy_base[0])
    return np.full(len(xy), o.pose[2]) if is_round(o.type) else o.pose[2] + (b - b0)


def _support_samples(s: Support, o, xy_base: np.ndarray, k: int, rng: np.random.Generator) -> np.ndarray:
    """Uniform positions on the support's bounding box (the region test follows), the object's
    current pose first when it stands on this support."""
    x0, y0, x1, y1 = s.region_W.bounds
    xy = rng.uniform([x0, y0], [x1, y1], size=(k, 2))
    if o.support.name == s.name:
        xy = np.vstack([o.pose[:2], xy])
    return np.column_stack([xy, _yaw_following_bearing(o, xy, xy_base)])


def _goal_samples(goal: PoseGoal, o, xy_base: np.ndarray, k: int, rng: np.random.Generator) -> np.ndarray:
    """The goal pose, then uniform samples of its disc of radius ``tol_xy`` (and yaw band)."""
    r = goal.tol_xy * np.sqrt(rng.uniform(size=k))
    a = rng.uniform(0, 2 * np.pi, size=k)
    xy = np.vstack([goal.pose[:2], np.column_stack([goal.pose[0] + r * np.cos(a),
                                                    goal.pose[1] + r * np.sin(a)])])
    if goal.tol_theta >= math.pi:
        th = _yaw_following_bearing(o, xy, xy_base)
        th[0] = goal.pose[2]
    else:
        th = np.concatenate([[goal.pose[2]], goal.pose[2] + rng.uniform(-goal.tol_theta, goal.tol_theta, k)])
    return np.column_stack([xy, th])


# ---------------------------------------------------------------------------------------------
# tests, vectorised over candidates


def _outline(obj_type: ObjectType) -> np.ndarray:
    """The vertices (m, 2) of the object's outline in O."""
    return shapely.get_coordinates(shapely.get_exterior_ring(shapely.get_parts(obj_type.section())))


def _place_points(p_O: np.ndarray, poses: np.ndarray) -> np.ndarray:
    """Planar points p_O (m, 2) at each pose (n, 3): (n, m, 2) in W."""
    c, s = np.cos(poses[:, 2])[:, None], np.sin(poses[:, 2])[:, None]
    x = c * p_O[:, 0] - s * p_O[:, 1] + poses[:, 0:1]
    y = s * p_O[:, 0] + c * p_O[:, 1] + poses[:, 1:2]
    return np.stack([x, y], axis=-1)


def _inside_support(obj_type: ObjectType, poses: np.ndarray, s: Support) -> np.ndarray:
    inner = s.region_W.buffer(-SUPPORT_MARGIN, join_style="mitre")
    if inner.is_empty:
        return np.zeros(len(poses), dtype=bool)
    v = _place_points(_outline(obj_type), poses)
    return shapely.contains_xy(inner, v[..., 0], v[..., 1]).all(axis=1)


def _obstacles(ctx: RearrangementContext, obj: str) -> list[tuple[shapely.Geometry, tuple[float, float]]]:
    """The immovable boxes and objects: (footprint in W, z-range)."""
    out = [(b.footprint_W, b.z_range) for b in ctx.world.boxes]
    out += [(w.footprint_W(), w.z_range) for n, w in ctx.world.objects.items() if not w.movable and n != obj]
    return out


def _misses_obstacles(obj_type: ObjectType, poses: np.ndarray, z: float, obstacles) -> np.ndarray:
    ok = np.ones(len(poses), dtype=bool)
    zo = (z, z + obj_type.height)
    near = [g for g, zr in obstacles if min(zo[1], zr[1]) - max(zo[0], zr[0]) > TOUCH_TOL]
    if not near or not len(poses):
        return ok
    section = obj_type.section()
    parts = shapely.get_parts(section)
    rings = shapely.get_exterior_ring(parts)
    coords = [shapely.get_coordinates(r) for r in rings]
    prints = []  # the outline at every pose: the same rings with moved coordinates
    for c in coords:
        moved = _place_points(c, poses)
        prints.append(shapely.polygons(moved))
    prints = shapely.union_all(np.stack(prints, axis=1), axis=1) if len(prints) > 1 else prints[0]
    tree = shapely.STRtree(near)
    i_cand, i_obs = tree.query(prints, predicate="intersects")
    if len(i_cand):
        area = shapely.area(shapely.intersection(prints[i_cand], np.asarray(near, dtype=object)[i_obs]))
        ok[np.unique(i_cand[area > OVERLAP_AREA_TOL])] = False
    return ok


_COLUMNS: dict[tuple[str, float], list[tuple[np.ndarray, float, float]]] = {}


def _part_columns(obj_type: ObjectType, h: float) -> list[tuple[np.ndarray, float, float]]:
    """Per part: the distinct planar positions (m, 2) in O of the points covering it for
    :func:`~drake_push.planning.volumes.object_volume` and its z-range above the support (cached
    per object shape and voxel edge)."""
    key = (repr(obj_type.parts), h)
    if key in _COLUMNS:
        return _COLUMNS[key]
    out = []
    for part in obj_type.parts:
        if part.kind == "cylinder":
            p = cylinder_points(part.size[0], part.height, h)
        else:
            p = box_points([part.size[0], part.size[1], part.height], h)
        out.append((np.unique(p[:, :2], axis=0) + np.asarray(part.xy, dtype=float), part.z[0], part.z[1]))
    _COLUMNS[key] = out
    return out


def _misses_volume(obj_type: ObjectType, poses: np.ndarray, z: float, blocked: Volume) -> np.ndarray:
    """Whether object_volume(obj_type, pose, z) misses ``blocked``, per pose (False where the object
    would leave the grid)."""
    g = blocked.grid
    ok = np.ones(len(poses), dtype=bool)
    if not len(poses):
        return ok
    n = np.asarray(g.shape)
    for xy, z0, z1 in _part_columns(obj_type, g.h):
        # the z-index range object_volume's cubes of half side h / 2 touch for this part
        iz0 = math.floor((z + z0 - g.origin[2]) / g.h - 0.5)
        iz1 = math.floor((z + z1 - g.origin[2]) / g.h + 0.5)
        if iz0 < 0 or iz1 >= n[2]:
            return np.zeros(len(poses), dtype=bool)
        column = blocked.occupancy[:, :, iz0:iz1 + 1].any(axis=2)
        f = (_place_points(xy, poses) - g.origin[:2]) / g.h  # (k, m, 2)
        lo = np.floor(f - 0.5).astype(np.int64)
        hi = np.floor(f + 0.5).astype(np.int64)
        inside = ((lo >= 0) & (hi < n[:2])).all(axis=(1, 2))
        ok &= inside
        lo, hi = np.clip(lo, 0, n[:2] - 1), np.clip(hi, 0, n[:2] - 1)
        hit = (column[lo[..., 0], lo[..., 1]] | column[hi[..., 0], lo[..., 1]]
               | column[lo[..., 0], hi[..., 1]] | column[hi[..., 0], hi[..., 1]])
        ok &= ~hit.any(axis=1)
    return ok
