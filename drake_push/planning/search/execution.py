"""Carrying out a search: where removed objects go (thesis 5.6) and replanning when a
hidden object comes into view (thesis 5.7). Pure: the world model is updated as
data, the camera is the ray caster of :mod:`.geometry`; no Drake systems.

Placement. A removed object is set down, if ``reuse_explored``, in space of its
own support that is already explored, at the free pose nearest to where it
stood, subject to the four constraints of thesis 5.6:

1. it does not penetrate unexplored volume (a still-hidden target pose);
2. it does not occlude unexplored volume (its shadow from the camera, cast
   onto the support, a conservative superset of what it hides, misses every
   still-hidden target pose);
3. it does not block an object still to be moved (it stays out of their
   straight reach lanes, see :mod:`.geometry`);
4. it does not collide with the objects in the scene, moved or not.

Otherwise it goes to the next free slot of a fixed placement surface (a
nearby free table), out of the search scene. Set-down objects are fixed
(``movable=False``) from then on. By 1-4 the rest of the plan stays valid, so
the plan is replanned only when a removal reveals an object that no one knew
was there (one the camera could not see at all at the start).
"""

from __future__ import annotations

import dataclasses as dc
from collections.abc import Iterable

import numpy as np
import shapely
import trimesh

from drake_push.core.errors import InputError
from drake_push.core.objects import ObjectType
from drake_push.core.world import Camera, WorldModel, WorldObject
from drake_push.planning.search.geometry import (
    CandidateGrid,
    ReachModel,
    SceneSearch,
    _pose_matrix,
    _target_outline,
    _target_points,
    _transform_planar,
    camera_frame,
    in_view,
    object_mesh,
    search_problem,
    segment_hits,
)
from drake_push.planning.search.planners import solve


@dc.dataclass(frozen=True)
class PlacementSurface:
    """Slots for removed objects on a free surface away from the search (world plane)."""

    region: tuple[float, float, float, float]  # x_min, y_min, x_max, y_max (m)
    spacing: float = 0.32  # m between slot centres (fits a large box)

    def slots(self) -> np.ndarray:
        x0, y0, x1, y1 = self.region
        xs = np.arange(x0 + self.spacing / 2, x1 - self.spacing / 2 + 1e-9, self.spacing)
        ys = np.arange(y0 + self.spacing / 2, y1 - self.spacing / 2 + 1e-9, self.spacing)
        X, Y = np.meshgrid(xs, ys, indexing="ij")
        return np.column_stack([X.ravel(), Y.ravel()])


@dc.dataclass(frozen=True)
class SearchStep:
    removed: str
    placement: str  # "explored", "surface" or "away" (no surface given)
    placed_at: tuple[float, float, float] | None  # planar pose where it was set down
    revealed: tuple[str, ...]  # objects that came into view
    elapsed: float  # s since the start, after this removal
    found: bool


@dc.dataclass(frozen=True)
class SearchRun:
    """The outcome of :func:`run_search`."""

    found: bool
    time: float  # s until the target was seen (or until the search gave up)
    steps: list[SearchStep]
    replans: int
    initially_hidden: tuple[str, ...]
    failure: str | None = None


# ------------------------------------------------------------- visibility
def _world_mesh(world: WorldModel, skip: str | None = None):
    """Mesh of every object (but ``skip``) and furniture; owners index list(world.objects)."""
    names = list(world.objects)
    meshes, owners = [], []
    for i, name in enumerate(names):
        if name == skip:
            continue
        m = object_mesh(world.objects[name])
        meshes.append(m)
        owners.append(np.full(len(m.faces), i))
    for box in world.boxes:
        m = trimesh.creation.box(extents=box.size)
        m.apply_transform(_pose_matrix(box.center_W[0], box.center_W[1], box.yaw, box.center_W[2]))
        meshes.append(m)
        owners.append(np.full(len(m.faces), -1))
    return trimesh.util.concatenate(meshes), np.concatenate(owners), len(names)


def _points_W(otype: ObjectType, pose: np.ndarray, z: float) -> np.ndarray:
    pts = _transform_planar(_target_points(otype), pose[None])[0]
    pts[:, 2] += z
    return pts


def _clear(world: WorldModel, camera: Camera, pts: np.ndarray, skip: str | None) -> np.ndarray:
    """Which points the camera sees (in view, no object but ``skip`` nor furniture in between)."""
    mesh, owner, n = _world_mesh(world, skip)
    _, p_WC = camera_frame(camera)
    hits, furniture = segment_hits(mesh, owner, p_WC, pts, n)
    return in_view(camera, pts) & ~hits.any(axis=1) & ~furniture


def target_visible(world: WorldModel, camera: Camera, target: ObjectType,
                   target_pose: np.ndarray, z: float) -> bool:
    """Is the target fully visible (every sampled point seen, as for the candidates)?"""
    return bool(_clear(world, camera, _points_W(target, np.asarray(target_pose), z), None).all())


def seen_objects(world: WorldModel, camera: Camera, names: Iterable[str]) -> set[str]:
    """The objects of ``names`` of which the camera sees at least one sampled point."""
    out = set()
    for name in names:
        obj = world.objects[name]
        if _clear(world, camera, _points_W(obj.type, obj.pose, obj.z), name).any():
            out.add(name)
    return out


# -------------------------------------------------------------- placement
def _shadows(outline: np.ndarray, height: float, poses: np.ndarray, z: float,
             p_WC: np.ndarray) -> np.ndarray | None:
    """Convex shadows on the support plane of prisms ``outline`` x [z, z + height]
    at ``poses``, cast from the camera centre (None if the camera is not above them)."""
    top = z + height
    if p_WC[2] <= top + 1e-6:
        return None
    base = _transform_planar(outline, poses)  # (P, V, 2)
    t = (p_WC[2] - z) / (p_WC[2] - top)
    far = p_WC[:2] + t * (base - p_WC[:2])
    return shapely.convex_hull(shapely.multipoints(np.concatenate([base, far], axis=1)))


def explored_placement(world: WorldModel, obj: WorldObject, scene: SceneSearch,
                       camera: Camera, target: ObjectType, remaining: list[WorldObject],
                       reach: ReachModel = ReachModel(),  # noqa: B008
                       step: float = 0.03) -> np.ndarray | None:
    """The free pose in explored space nearest to ``obj`` that meets the four
    constraints of thesis 5.6 (same support and yaw), or None."""
    region = obj.support.region_W
    x0, y0, x1, y1 = region.bounds
    xs, ys = np.arange(x0 + step / 2, x1, step), np.arange(y0 + step / 2, y1, step)
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    poses = np.column_stack([X.ravel(), Y.ravel(), np.full(X.size, obj.pose[2])])
    outline = _target_outline(obj.type)
    prints = shapely.polygons(_transform_planar(outline, poses))
    ok = shapely.contains(region, prints)
    # 4. no collision with anything else in the scene at the object's heights
    others = [o.footprint_W() for o in world.objects.values()
              if o is not obj and o.z_range[1] > obj.z + 1e-6 and o.z_range[0] < obj.z_range[1] - 1e-6]
    others += [b.footprint_W for b in world.boxes
               if b.z_range[1] > obj.z + 1e-6 and b.z_range[0] < obj.z_range[1] - 1e-6]
    if others:
        ok &= ~shapely.intersects(prints, shapely.union_all(others))
    # 1. no penetration of unexplored volume on this support
    same = np.abs(scene.support_z - obj.z) < 1e-6
    if same.any():
        hidden = shapely.union_all(shapely.polygons(
            _transform_planar(_target_outline(target), scene.poses[same])))
    else:
        hidden = None
    if hidden is not None:
        ok &= ~shapely.intersects(prints, hidden)
    # 3. out of the reach lanes of the objects still to be moved
    lanes = []
    for r in remaining:
        if r is obj or r.support is not obj.support:
            continue
        xf = r.support.region_W.bounds[0]
        lanes.append(shapely.box(xf, r.pose[1] - reach.hand_width / 2, max(r.pose[0], xf),
                                 r.pose[1] + reach.hand_width / 2))
    if lanes:
        ok &= ~shapely.intersects(prints, shapely.union_all(lanes))
    if not ok.any():
        return None
    # 2. its shadow from the camera misses the unexplored volume
    cand = np.flatnonzero(ok)
    if hidden is not None:
        _, p_WC = camera_frame(camera)
        shadows = _shadows(outline, obj.type.height, poses[cand], obj.z, p_WC)
        if shadows is None:
            return None
        cand = cand[~shapely.intersects(shadows, hidden)]
    if len(cand) == 0:
        return None
    best = cand[np.argmin(np.linalg.norm(poses[cand, :2] - obj.pose[:2], axis=1))]
    return poses[best]


# -------------------------------------------------------------- the loop
def run_search(
    world: WorldModel,
    camera: Camera,
    target: ObjectType,
    target_pose: Iterable[float],
    target_z: float,
    algorithm: str = "cc",
    surface: PlacementSurface | None = None,
    reuse_explored: bool = True,
    hidden: Iterable[str] | None = None,
    grid: CandidateGrid = CandidateGrid(),  # noqa: B008
    reach: ReachModel = ReachModel(),  # noqa: B008
    seed: int = 0,
) -> SearchRun:
    """Remove objects in planned order until the target is fully visible.

    ``world`` is the true scene (the target is at ``target_pose`` on the
    support at height ``target_z``, not in ``world.objects``). Objects listed in
    ``hidden`` (default: those the camera cannot see at all at the start) are
    unknown to the planner until they come into view; then it replans.
    """
    target_pose = np.asarray(list(target_pose), float)
    names = list(world.objects)
    hidden_now = set(hidden) if hidden is not None else set(names) - seen_objects(world, camera, names)
    unknown = sorted(set(hidden_now) - set(names))
    if unknown:
        raise InputError(f"run_search: hidden names unknown objects {unknown}")
    initially_hidden = tuple(sorted(hidden_now))
    true_objects = dict(world.objects)
    steps: list[SearchStep] = []
    elapsed, replans = 0.0, 0
    slots = list(map(tuple, surface.slots())) if surface is not None else []
    plan: list[str] = []
    times: dict[str, float] = {}
    scene: SceneSearch | None = None

    def snapshot(objects: dict[str, WorldObject]) -> WorldModel:
        return dc.replace(world, objects=dict(objects))

    if target_visible(snapshot(true_objects), camera, target, target_pose, target_z):
        return SearchRun(True, 0.0, steps, 0, initially_hidden)
    while True:
        if not plan:
            known = {k: v for k, v in true_objects.items() if k not in hidden_now}
            try:
                scene = search_problem(snapshot(known), camera, target, grid, reach)
            except InputError as exc:
                return SearchRun(False, elapsed, steps, replans, initially_hidden,
                                 f"target not found: {exc}")
            result = solve(scene.problem, algorithm, seed=seed)
            if not result.success:
                return SearchRun(False, elapsed, steps, replans, initially_hidden, result.reason)
            if steps:
                replans += 1
            plan = list(result.order)
            times = dict(zip(scene.problem.names, scene.problem.times.tolist(), strict=True))
        name = plan.pop(0)
        obj = true_objects[name]
        remaining = [true_objects[k] for k in plan]
        pose = None
        if reuse_explored and scene is not None:
            pose = explored_placement(snapshot({k: v for k, v in true_objects.items()
                                                if k not in hidden_now}),
                                      obj, scene, camera, target, remaining, reach)
        if pose is not None:
            true_objects[name] = dc.replace(obj, pose=pose, movable=False)
            placement, placed_at = "explored", tuple(map(float, pose))
        else:
            del true_objects[name]
            if slots:
                slot = slots.pop(0)
                placement, placed_at = "surface", (float(slot[0]), float(slot[1]), 0.0)
            else:
                placement, placed_at = "away", None
        elapsed += times[name]
        now = snapshot(true_objects)
        found = target_visible(now, camera, target, target_pose, target_z)
        revealed = tuple(sorted(seen_objects(now, camera, hidden_now & set(true_objects))))
        hidden_now -= set(revealed)
        steps.append(SearchStep(name, placement, placed_at, revealed, elapsed, found))
        if found:
            return SearchRun(True, elapsed, steps, replans, initially_hidden)
        if revealed:
            plan = []  # thesis 5.7: a new object changes visibility and accessibility
