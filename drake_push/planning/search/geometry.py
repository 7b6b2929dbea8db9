"""From a real scene to the abstract search problem (thesis 5.2): visibility by ray
casting from a pinhole camera, accessibility by straight reaches.

Input is the world model (:class:`drake_push.core.world.WorldModel`: objects of the
library on named supports, furniture boards as immovable boxes) and a camera
(:class:`drake_push.core.world.Camera`, Drake's camera frame convention:
+z out of the lens, +y down).

Objects with ``movable=False`` (and objects already set down during a
search) are fixed: like furniture they hide and exclude target poses, but
they are not in the problem and do not block reaches.

* **Target C-space.** Each support's rectangle is discretised into target
  poses (x, y, theta) on a grid; a pose is a candidate if the target's
  footprint lies inside the support and does not intersect any object or
  furniture board at the target's heights.
* **Visibility.** Points are sampled on the target at each candidate pose (rim
  or corners at two heights, and the top centre) and a segment is cast from the
  camera centre to each, all at once (trimesh, with Embree when ``embreex`` is
  installed). A candidate counts as visible only if every segment is clear
  (conservative); its occluder set is every object any of its segments passes
  through. Candidates seen now cannot hold the target; those outside the field
  of view or behind furniture can never be revealed by removing objects, so
  they are dropped too (and counted). Candidates with the same occluder set
  form one jointly occluded volume (cell count x cell size).
* **Accessibility.** Object o is reached by a straight hand motion parallel to
  the support, along +x of the world from the support's front edge (its
  smallest x) to the object's centre, hand width ``hand_width`` and height band
  ``hand_z`` above the support. Objects that meet that swept box and start in
  front of o (smaller nearest x) block o; so does still-occluded target volume
  in front of o in it (the hand must not sweep through space where the target
  may be), which adds the occluders of those candidates to ``blocked_by(o)``.
  "In front" makes blocking by objects acyclic; blocking through hidden volume
  can still, rarely, be cyclic (two objects at almost the same depth, each
  hiding space in the other's lane): then no straight reach can start and
  :func:`search_problem` says so.
* **Time.** ``T(o) = 2 * reach length / speed + grasp_time + place_time``
  (reach in and back out at ``speed``, default 0.1 m/s).
"""

from __future__ import annotations

import dataclasses as dc
import math
from collections.abc import Sequence

import numpy as np
import shapely
import trimesh

from drake_push.core import se2
from drake_push.core.errors import InputError
from drake_push.core.objects import ObjectType
from drake_push.core.world import Box, Camera, WorldModel, look_at_transform
from drake_push.planning.search.problem import SearchProblem

#: Gap between the support and the lowest sampled target points (m): points on
#: the support itself would graze the support's own board.
POINT_LIFT = 0.01


def ray_backend(requested: str | None = None) -> str:
    """The ray caster: "embree" (embreex's BVH in C++, used when installed) or
    "trimesh" (trimesh's numpy ray-triangle code over an rtree of triangles,
    about 35x slower here)."""
    if requested is None:
        return "embree" if trimesh.ray.has_embree else "trimesh"
    if requested not in ("embree", "trimesh"):
        raise InputError(f"unknown ray backend {requested!r} (embree, trimesh)")
    if requested == "embree" and not trimesh.ray.has_embree:
        raise InputError("ray backend 'embree' needs the embreex package (pip install embreex)")
    return requested


def _intersector(mesh: trimesh.Trimesh, backend: str):
    if backend == "embree":
        from trimesh.ray.ray_pyembree import RayMeshIntersector  # the Embree backend is optional
    else:
        from trimesh.ray.ray_triangle import RayMeshIntersector  # the other backend of the same name
    return RayMeshIntersector(mesh)


@dc.dataclass(frozen=True)
class ReachModel:
    """Straight reaching motions and the removal time they give."""

    speed: float = 0.1  # m/s, hand speed along the reach
    grasp_time: float = 2.0  # s, close the hand and lift
    place_time: float = 4.0  # s, carry to the placement surface and release
    hand_width: float = 0.16  # m, width of the swept hand box (BarrettHand, fingers spread)
    hand_z: tuple[float, float] = (0.02, 0.14)  # m above the support: swept height band


@dc.dataclass(frozen=True)
class CandidateGrid:
    """Discretisation of the target's C-space."""

    resolution: float = 0.02  # m, grid step in x and y
    n_theta: int = 1  # orientations in [0, pi); 1 suits a cylindrical target


@dc.dataclass(frozen=True)
class SceneSearch:
    """The abstract problem of a scene, and what it was computed from.

    Attributes:
        problem: objects of the scene (in world-model order), times, blocked_by, volumes.
        poses: (C, 3) candidate target poses (x, y, theta) still occluded (m, m, rad).
        support_z: (C,) height of the support of each candidate (m).
        occluded_by: (C, n) bool, the occluders of each candidate.
        cell_volume: C-space volume of one candidate (m^2 rad).
        counts: candidates per fate (total, colliding, visible, out_of_view, behind_furniture, occluded).
        reach_length: (n,) straight reach length to each object (m).
        backend: the ray caster used ("embree" or "trimesh").
    """

    problem: SearchProblem
    poses: np.ndarray
    support_z: np.ndarray
    occluded_by: np.ndarray
    cell_volume: float
    counts: dict[str, int]
    reach_length: np.ndarray
    backend: str


# ------------------------------------------------------------------ camera
def look_at_camera(p_WC: Sequence[float], p_WT: Sequence[float], width: int = 640,
                   height: int = 480, fov_y_deg: float = 60.0) -> Camera:
    """A camera at p_WC aimed at p_WT (as the scenario's ``look_at``; the station
    renders the same view)."""
    return Camera(look_at_transform(p_WC, p_WT), width, height, math.radians(fov_y_deg))


def camera_frame(camera: Camera) -> tuple[np.ndarray, np.ndarray]:
    """(R_WC, p_WC) of a camera."""
    return camera.X_WC.rotation().matrix(), camera.X_WC.translation()


def in_view(camera: Camera, p_W: np.ndarray) -> np.ndarray:
    """Which points (..., 3) project inside the image of the pinhole camera."""
    R_WC, p_WC = camera_frame(camera)
    p_C = (p_W - p_WC) @ R_WC  # R_CW p = R_WC^T p, row-wise
    tan_y = math.tan(camera.fov_y / 2)
    tan_x = tan_y * camera.width / camera.height
    zc = p_C[..., 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        ok = (zc > 1e-6) & (np.abs(p_C[..., 0] / zc) <= tan_x) & (np.abs(p_C[..., 1] / zc) <= tan_y)
    return ok


# ------------------------------------------------------------------ meshes
def _part_mesh(part) -> trimesh.Trimesh:
    h = part.z[1] - part.z[0]
    if part.kind == "cylinder":
        mesh = trimesh.creation.cylinder(radius=part.size[0], height=h, sections=24)
    else:
        mesh = trimesh.creation.box(extents=(part.size[0], part.size[1], h))
    mesh.apply_translation((part.xy[0], part.xy[1], 0.5 * (part.z[0] + part.z[1])))
    return mesh


def _pose_matrix(x: float, y: float, theta: float, z: float) -> np.ndarray:
    """The 4 x 4 matrix of the planar pose (x, y, theta) at height z, for trimesh."""
    return se2.to_transform(np.array([x, y, theta]), z).GetAsMatrix4()


def movable_objects(world: WorldModel) -> list:
    """The objects the search may remove (``movable``), in world-model order."""
    return [o for o in world.objects.values() if o.movable]


def object_mesh(obj, pose: np.ndarray | None = None) -> trimesh.Trimesh:
    """One object's parts as a mesh in W (at ``pose`` instead of its own if given)."""
    X = _pose_matrix(*(obj.pose if pose is None else pose), obj.z)
    meshes = []
    for part in obj.type.parts:
        m = _part_mesh(part)
        m.apply_transform(X)
        meshes.append(m)
    return trimesh.util.concatenate(meshes)


def scene_mesh(world: WorldModel) -> tuple[trimesh.Trimesh, np.ndarray]:
    """All objects and furniture boards as one mesh, and each face's owner: the
    index among :func:`movable_objects`, or -1 for furniture and fixed objects."""
    meshes, owners = [], []
    index = {id(o): i for i, o in enumerate(movable_objects(world))}
    for obj in world.objects.values():
        m = object_mesh(obj)
        meshes.append(m)
        owners.append(np.full(len(m.faces), index.get(id(obj), -1)))
    for box in world.boxes:
        m = trimesh.creation.box(extents=box.size)
        m.apply_transform(_pose_matrix(box.center_W[0], box.center_W[1], box.yaw, box.center_W[2]))
        meshes.append(m)
        owners.append(np.full(len(m.faces), -1))
    if not meshes:
        return trimesh.Trimesh(), np.zeros(0, dtype=int)
    return trimesh.util.concatenate(meshes), np.concatenate(owners)


def segment_hits(mesh: trimesh.Trimesh, owner: np.ndarray, origin: np.ndarray,
                 points: np.ndarray, n_owners: int, backend: str | None = None
                 ) -> tuple[np.ndarray, np.ndarray]:
    """Cast the segments origin -> points[k] (all at once).

    Returns ``(hits (K, n_owners) bool, furniture (K,) bool)``: the objects and
    whether any furniture lie strictly between the origin and each point.
    """
    K = len(points)
    hits = np.zeros((K, n_owners), dtype=bool)
    furniture = np.zeros(K, dtype=bool)
    if K == 0 or len(mesh.faces) == 0:
        return hits, furniture
    d = points - origin
    length = np.linalg.norm(d, axis=1)
    d = d / length[:, None]
    origins = np.broadcast_to(origin, points.shape)
    caster = _intersector(mesh, ray_backend(backend))
    tri, ray, loc = caster.intersects_id(origins, d, multiple_hits=True, return_locations=True)
    if len(tri) == 0:
        return hits, furniture
    t = np.einsum("ij,ij->i", loc - origin, d[ray])
    before = t < length[ray] - 1e-6
    tri, ray = tri[before], ray[before]
    who = owner[tri]
    hits[ray[who >= 0], who[who >= 0]] = True
    furniture[ray[who < 0]] = True
    return hits, furniture


# --------------------------------------------------------------- target
def _target_outline(target: ObjectType) -> np.ndarray:
    """The target's footprint as polygon vertices (V, 2) in its frame."""
    geom = target.section()
    if geom.geom_type != "Polygon":
        geom = geom.convex_hull
    return np.asarray(geom.exterior.coords)[:-1]


def _target_points(target: ObjectType, azimuths: int = 8) -> np.ndarray:
    """Points sampled on the target's surface (Q, 3) in its frame: rim or corners
    at the bottom (lifted) and the top of each part, and the top centre."""
    pts = []
    for part in target.parts:
        z0, z1 = part.z[0] + POINT_LIFT, part.z[1]
        if part.kind == "cylinder":
            a = np.linspace(0, 2 * np.pi, azimuths, endpoint=False)
            ring = part.size[0] * np.column_stack([np.cos(a), np.sin(a)]) + part.xy
        else:
            hx, hy = part.size[0] / 2, part.size[1] / 2
            ring = np.array([[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]]) + part.xy
        for z in (z0, z1):
            pts.append(np.column_stack([ring, np.full(len(ring), z)]))
        pts.append([[part.xy[0], part.xy[1], z1]])
    return np.vstack(pts)


def _transform_planar(local: np.ndarray, poses: np.ndarray) -> np.ndarray:
    """Points (Q, d>=2) in the target frame -> (C, Q, d) at planar poses (C, 3)."""
    out = se2.transform_points(poses, local[None, :, :2])
    if local.shape[1] > 2:
        out = np.concatenate([out, np.broadcast_to(local[None, :, 2:], (*out.shape[:2],
                                                                        local.shape[1] - 2))], -1)
    return out


def _boxes_at(boxes: Sequence[Box], z0: float, z1: float):
    """Footprints of the furniture boards that reach into the height band [z0, z1]."""
    return [b.footprint_W for b in boxes if b.z_range[1] > z0 + 1e-6 and b.z_range[0] < z1 - 1e-6]


def candidate_poses(world: WorldModel, target: ObjectType, grid: CandidateGrid
                    ) -> tuple[np.ndarray, np.ndarray, int]:
    """Target poses on every support that collide with nothing.

    Returns ``(poses (C, 3), support z (C,), number of grid poses before the
    collision test)``.
    """
    outline = _target_outline(target)
    all_poses, all_z, total = [], [], 0
    thetas = np.arange(grid.n_theta) * np.pi / grid.n_theta
    for sup in world.supports.values():
        if target.height > sup.clearance:
            continue
        x0, y0, x1, y1 = sup.region_W.bounds
        xs = np.arange(x0 + grid.resolution / 2, x1, grid.resolution)
        ys = np.arange(y0 + grid.resolution / 2, y1, grid.resolution)
        X, Y, TH = np.meshgrid(xs, ys, thetas, indexing="ij")
        poses = np.column_stack([X.ravel(), Y.ravel(), TH.ravel()])
        total += len(poses)
        polys = shapely.polygons(_transform_planar(outline, poses))
        ok = shapely.contains(sup.region_W, polys)
        band = (sup.z, sup.z + target.height)
        obstacles = [o.footprint_W() for o in world.objects.values()
                     if o.support is sup or (o.z_range[1] > band[0] + 1e-6 and
                                             o.z_range[0] < band[1] - 1e-6)]
        obstacles += _boxes_at(world.boxes, *band)
        if obstacles:
            ok &= ~shapely.intersects(polys, shapely.union_all(obstacles))
        all_poses.append(poses[ok])
        all_z.append(np.full(int(ok.sum()), sup.z))
    if not all_poses:
        return np.zeros((0, 3)), np.zeros(0), total
    return np.vstack(all_poses), np.concatenate(all_z), total


# --------------------------------------------------------------- problem
def search_problem(
    world: WorldModel,
    camera: Camera,
    target: ObjectType,
    grid: CandidateGrid = CandidateGrid(),
    reach: ReachModel = ReachModel(),
    backend: str | None = None,
) -> SceneSearch:
    """The abstract search problem of ``world`` seen by ``camera`` for ``target``.

    ``backend`` picks the ray caster (default: Embree when installed).
    Raises :class:`InputError` if no candidate target pose is hidden (nothing to
    search) or if accessibility is cyclic (no object could be removed first).
    """
    objects = movable_objects(world)
    n = len(objects)
    if n == 0:
        raise InputError("search scene: no objects to remove")
    poses, z_sup, total = candidate_poses(world, target, grid)
    counts = {"total": total, "colliding": total - len(poses)}

    # --- visibility: one segment per (candidate, sample point)
    local = _target_points(target)
    pts = _transform_planar(local, poses)  # (C, Q, 3), z relative to the support
    pts[..., 2] += z_sup[:, None]
    C, Q = pts.shape[:2]
    viewable = in_view(camera, pts).all(axis=1)
    mesh, owner = scene_mesh(world)
    _, p_WC = camera_frame(camera)
    backend = ray_backend(backend)
    hits, furniture = segment_hits(mesh, owner, p_WC, pts.reshape(-1, 3), n, backend)
    occ = hits.reshape(C, Q, n).any(axis=1)
    blocked_view = furniture.reshape(C, Q).any(axis=1)
    visible = viewable & ~blocked_view & ~occ.any(axis=1)
    counts["visible"] = int(visible.sum())
    counts["out_of_view"] = int((~viewable).sum())
    counts["behind_furniture"] = int((viewable & blocked_view).sum())
    hidden = viewable & ~blocked_view & occ.any(axis=1)
    counts["occluded"] = int(hidden.sum())
    if not hidden.any():
        raise InputError("search scene: every candidate target pose is visible or never visible:"
                         " the target cannot be hidden behind movable objects")
    poses, occ, z_sup = poses[hidden], occ[hidden], z_sup[hidden]
    cell = grid.resolution ** 2 * (np.pi / grid.n_theta)

    # --- accessibility and removal times: straight reach along +x from the support's front
    outline = _target_outline(target)
    cand_polys = shapely.polygons(_transform_planar(outline, poses))
    reach_len = np.zeros(n)
    blocked = [set() for _ in range(n)]
    prints = [o.footprint_W() for o in objects]
    for i, obj in enumerate(objects):
        x_front = obj.support.region_W.bounds[0]
        x, y = obj.pose[:2]
        x_near = prints[i].bounds[0]  # where the palm meets o
        reach_len[i] = max(0.0, x - x_front)
        sweep = shapely.box(x_front, y - reach.hand_width / 2, max(x, x_front),
                            y + reach.hand_width / 2)
        z0, z1 = obj.z + reach.hand_z[0], obj.z + reach.hand_z[1]
        for j, other in enumerate(objects):
            # only what starts in front of o blocks it: two objects never block each other
            if j != i and other.z_range[1] > z0 and other.z_range[0] < z1 \
                    and prints[j].bounds[0] < x_near and prints[j].intersects(sweep):
                blocked[i].add(j)
        in_sweep = (np.abs(z_sup - obj.z) < 1e-6) & (poses[:, 0] < x_near) \
            & shapely.intersects(cand_polys, sweep)
        for j in np.flatnonzero(occ[in_sweep].any(axis=0)):
            if j != i:
                blocked[i].add(int(j))
    times = 2 * reach_len / reach.speed + reach.grasp_time + reach.place_time

    names = [o.name for o in objects]
    keys, inverse = np.unique(occ, axis=0, return_inverse=True)
    vols = np.bincount(inverse.ravel(), minlength=len(keys)) * cell
    problem = SearchProblem.build(
        {names[i]: (float(times[i]), [names[j] for j in sorted(blocked[i])]) for i in range(n)},
        [([names[j] for j in np.flatnonzero(k)], float(v)) for k, v in zip(keys, vols, strict=True)],
        source="search scene",
    )
    return SceneSearch(problem, poses, z_sup, occ, cell, counts, reach_len, backend)
