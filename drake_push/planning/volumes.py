"""Swept volumes for rearrangement planning (thesis ch. 4): Volume(robot, tau), Volume(o, U), their
union, and FindPenetrated.

Representation: a dense boolean voxel occupancy grid over an axis-aligned box of the world
(:class:`Grid`, cubic voxels of edge ``h``). Every volume is **conservative**: each point of the
solid it stands for lies in an occupied voxel. Each shape (in its own frame) is covered by a
lattice of points with spacing at most ``s`` along each axis, keeping the lattice points within
``rho = s sqrt(3) / 2`` of the shape (exact distance functions for boxes, cylinders, spheres and
capsules), so every point of the shape lies within ``rho`` of a kept point. The kept points, moved
to the world, are rasterised in one of two ways:

* fine (:meth:`Grid.rasterise`): ``s = h / sqrt(3)``, so ``rho = h / 2``, and each point marks every
  voxel its axis-aligned cube of half side ``rho`` touches (at most 2 per axis): the voxel of any
  point within ``rho`` of it is among them. Over-approximation at most ``rho + h = 1.5 h`` per axis.
  The robot's hand, which comes closest to objects, is rasterised this way;
* coarse with dilation (the arm's links, ~40 times fewer writes, since it runs for every
  configuration of a path): ``s`` just under ``h``, so ``rho < h``; each point marks its own voxel
  and the result is dilated once by one voxel (a 3 x 3 x 3 cube): a point within ``rho < h`` of a
  kept point lies in a voxel at most one index away along each axis. Over-approximation at most
  ``rho + 2 h`` (about 2.9 h) per axis.

Objects are vertical prisms, so they are covered in 2-D and extruded (:func:`object_columns`, at
most ``1.5 h`` over sideways): a sparse :class:`ColumnCover` that :meth:`Volume.hits` tests against
a volume without building a full grid, or rasterised by :func:`object_volume`.

With the default ``h = 1 cm``, FindPenetrated may so report an object whose samples pass within
a few cm of the arm; the rearrangement actions therefore find the objects they disturb exactly in
plan view for the hand and the pushed object, and use these volumes for the arm's links and the NGR.

Volume(robot, tau) samples the joint path at the collision checker's edge resolution (the
configurations ``SceneGraphCollisionChecker.CheckEdgeCollisionFree`` checks: each segment cut into
``ceil(distance / edge_step)`` equal steps, ends included) and rasterises the robot's collision
geometry (shapes and poses queried from SceneGraph's inspector; arm and hand) at each of them.
Motion *between* those samples is covered only with ``padding`` > 0 (extra metres added to every
shape), as in the checker itself.

Volume(o, U) rasterises an object's parts (vertical prisms) at each planar pose sample, on its
support; Volume(o, nu) is the same over the concatenated samples of a region trajectory.

Points outside the grid are counted in :attr:`Volume.outside` (their voxels cannot be stored);
:meth:`Volume.intersects` answers True when both volumes spill outside, so the test stays
conservative. :meth:`Grid.for_world` sizes the grid to the arm's reach, so the robot never spills;
rearrangement uses a grid over the scene's supports only (objects never spill from it), and skips
robot bodies far from it (:meth:`RobotShapes.world_points`).

Measured cost (2-core dev machine shared with other jobs, ``table_push.yaml``, grid from
:meth:`Grid.for_world`, before the hand was rasterised finely and objects in 2-D): at
``h = 1 cm`` (260 x 260 x 225 voxels, 15 M), Volume(robot, tau) costs
about 0.7 ms per configuration sample (30 k covering points each): a 4.4 rad GoTo path, 222 samples
at the checker's 0.02 step, in 0.15 s; the six objects' uncertainty volumes (the bottle with 30
samples) 0.09 s together, once per arrangement; FindPenetrated against six objects 35 ms; a union
of seven volumes 25 ms. At ``h = 5 mm`` (122 M voxels): 3.9 ms per configuration, 0.56 s for the
six objects, 145 ms for FindPenetrated. Now, on rearrangement's grid over a table (100 x 160 x 46
voxels): a push-grasp's Volume(robot, tau) ~20 ms, an object over 150 poses ~1 ms.
"""

from __future__ import annotations

import copy
import dataclasses as dc
import itertools
import math
from collections.abc import Iterable, Mapping, Sequence

import numpy as np
from pydrake.geometry import Box, Capsule, Cylinder, Shape, Sphere

from drake_push.core.errors import InputError
from drake_push.core.objects import ObjectType
from drake_push.core.robot_facts import Preshape
from drake_push.core.uncertainty import object_samples
from drake_push.core.world import WorldModel, WorldObject
from drake_push.plant.kinematics import RobotPlanningModel
from drake_push.plant.robot import set_hand

#: Default voxel edge (m).
DEFAULT_VOXEL = 0.01

#: Reach (m) of the WAM + BarrettHand from the shoulder that :meth:`Grid.for_world` covers
#: (0.55 + 0.3 m of links, wrist, hand and fingers: about 1.15 m; rounded up).
ARM_REACH = 1.3

#: Height (m) of the WAM's shoulder (joints 1-2 axes' crossing) above its base mounting face.
SHOULDER_HEIGHT = 0.346


# ---------------------------------------------------------------------------------------------
# the grid and the volume


@dc.dataclass(frozen=True)
class Grid:
    """An axis-aligned voxel grid: ``shape`` voxels of edge ``h`` from the corner ``origin`` (W)."""

    origin: np.ndarray  # (3,) the minimum corner in W (m)
    h: float  # voxel edge (m)
    shape: tuple[int, int, int]

    @classmethod
    def around(cls, lo: Sequence[float], hi: Sequence[float], h: float = DEFAULT_VOXEL) -> Grid:
        """The grid covering the box [lo, hi] (W, m) with voxels of edge ``h``."""
        lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
        if not (h > 0 and np.all(np.isfinite(lo)) and np.all(hi > lo)):
            raise InputError("voxel grid: need h > 0 and a box with hi > lo")
        n = np.ceil((hi - lo) / h - 1e-9).astype(int)
        return cls(lo, float(h), (int(n[0]), int(n[1]), int(n[2])))

    @classmethod
    def for_world(cls, world: WorldModel, h: float = DEFAULT_VOXEL, reach: float = ARM_REACH) -> Grid:
        """The grid covering the arm's reach (a cube of half side ``reach`` around the shoulder, cut at
        the floor z = 0): every robot volume fits in it."""
        p_shoulder = world.X_WB.multiply(np.array([0.0, 0.0, SHOULDER_HEIGHT]))
        lo = p_shoulder - reach
        lo[2] = max(lo[2], 0.0)
        return cls.around(lo, p_shoulder + reach, h)

    @property
    def size(self) -> int:
        return int(np.prod(self.shape))

    def empty(self) -> Volume:
        return Volume(self, np.zeros(self.shape, dtype=bool))

    def centres(self, occupancy: np.ndarray) -> np.ndarray:
        """World positions (k, 3) of the centres of the voxels set in ``occupancy``."""
        return self.origin + (np.argwhere(occupancy) + 0.5) * self.h

    def index(self, p_W: np.ndarray) -> np.ndarray:
        """Voxel indices (k, 3) of points (k, 3); may be outside [0, shape)."""
        return np.floor((np.asarray(p_W, dtype=float) - self.origin) / self.h).astype(np.int64)

    def rasterise_dilated(self, p_W: np.ndarray) -> Volume:
        """The voxels containing the points ``p_W`` (k, 3) and their 26 neighbours: covers every
        point within less than ``h`` of one of them along each axis (one index write per point,
        then one dilation of the occupied box, instead of :meth:`rasterise`'s eight writes)."""
        p = np.asarray(p_W, dtype=float).reshape(-1, 3)
        vol = self.empty()
        vol.outside = self._mark_columns(vol.occupancy, p.T)
        vol._bounds = _dilate(vol.occupancy)
        return vol

    def _mark_columns(self, occ: np.ndarray, p: np.ndarray) -> int:
        """Sets the voxels containing the points ``p`` (3, k) (W); returns how many points lie in
        the grid's outer layer of voxels or beyond (their dilation may leave the grid)."""
        n = self.shape
        ix, iy, iz = (np.floor((p[a] - self.origin[a]) * (1.0 / self.h)).astype(np.int64) for a in range(3))
        # unsigned views: negative indices become huge, one comparison per bound
        ux, uy, uz = ix.view(np.uint64), iy.view(np.uint64), iz.view(np.uint64)
        inside = (ux < n[0]) & (uy < n[1]) & (uz < n[2])
        core = ((ux - 1) < n[0] - 2) & ((uy - 1) < n[1] - 2) & ((uz - 1) < n[2] - 2)
        outside = int(len(ix) - np.count_nonzero(core))
        if outside:
            ix, iy, iz = ix[inside], iy[inside], iz[inside]
        occ.reshape(-1)[(ix * n[1] + iy) * n[2] + iz] = True
        return outside

    def rasterise(self, p_W: np.ndarray, rho: float, into: np.ndarray | None = None) -> Volume:
        """The voxels touched by the axis-aligned cubes of half side ``rho`` (<= h / 2) around the
        points ``p_W`` (k, 3) (``into``: an occupancy array of this grid to mark them in, returned
        in the volume; default a new one)."""
        if rho > self.h / 2 + 1e-12:
            raise InputError(f"rasterise: rho {rho} above half the voxel edge {self.h / 2}")
        occ = np.zeros(self.size, dtype=bool) if into is None else into.reshape(-1)
        p = np.asarray(p_W, dtype=float).reshape(-1, 3)
        f = (p - self.origin) / self.h
        lo = np.floor(f - rho / self.h).astype(np.int64)
        n = np.asarray(self.shape)
        if abs(rho - self.h / 2) < 1e-12:  # every cube spans exactly the voxels lo and lo + 1 per axis
            outside = self._mark_blocks(occ.reshape(self.shape), lo)
            return Volume(self, occ.reshape(self.shape), outside)
        hi = np.floor(f + rho / self.h).astype(np.int64)
        inside = np.all(lo >= 0, axis=1) & np.all(hi < n, axis=1)
        outside = int(np.count_nonzero(~inside))
        if outside:  # keep the in-grid voxels of the spilling cubes too
            lo_c, hi_c = np.clip(lo, 0, n - 1), np.clip(hi, 0, n - 1)
            partial = ~inside & np.all(hi >= 0, axis=1) & np.all(lo < n, axis=1)
            lo = np.concatenate([lo[inside], lo_c[partial]])
            hi = np.concatenate([hi[inside], hi_c[partial]])
        strides = np.array([n[1] * n[2], n[2], 1], dtype=np.int64)
        base = lo @ strides
        step = (hi - lo) * strides  # (k, 3): 0 or the stride, per axis
        for a in (0, 1):
            for b in (0, 1):
                for c in (0, 1):
                    occ[base + a * step[:, 0] + b * step[:, 1] + c * step[:, 2]] = True
        return Volume(self, occ.reshape(self.shape), outside)

    def _mark_blocks(self, occ: np.ndarray, lo: np.ndarray) -> int:
        """Sets the 2 x 2 x 2 voxel blocks from the corners ``lo`` (k, 3) in ``occ`` (their in-grid
        voxels): one write per block corner into a padded scratch grid, then one forward dilation of
        the written box (eight writes per block, as :meth:`rasterise` makes them, cost ~10 times
        more). Returns how many blocks are not wholly in the grid."""
        n = np.asarray(self.shape)
        inside = np.all(lo >= 0, axis=1) & np.all(lo < n - 1, axis=1)
        outside = int(len(lo) - np.count_nonzero(inside))
        keep = np.all(lo >= -1, axis=1) & np.all(lo < n, axis=1) if outside else slice(None)
        s = lo[keep] + 1  # scratch index: voxel g is scratch g + 1
        if not len(s):
            return outside
        a, b = s.min(axis=0), s.max(axis=0) + 2  # the blocks' box in scratch indices [a, b)
        m = b - a
        box = np.zeros(tuple(int(v) for v in m), dtype=bool)
        r = s - a
        box.reshape(-1)[(r[:, 0] * m[1] + r[:, 1]) * m[2] + r[:, 2]] = True
        box = _grow(box, (-1,))  # corner lo marks lo and lo + 1 per axis
        # back to grid indices, cut at the grid
        g0, g1 = np.maximum(a - 1, 0), np.minimum(b - 1, n)
        if np.all(g1 > g0):
            src = tuple(slice(int(g0[i] + 1 - a[i]), int(g1[i] + 1 - a[i])) for i in range(3))
            dst = tuple(slice(int(g0[i]), int(g1[i])) for i in range(3))
            occ[dst] |= box[src]
        return outside


def _dilate(occ: np.ndarray) -> tuple[np.ndarray, np.ndarray] | bool:
    """Grows the occupancy in place by one voxel along each axis (a 3 x 3 x 3 cube), within the
    bounding box of the occupied voxels grown by one; returns that box [lo, hi) (False if empty)."""
    nz = [np.flatnonzero(occ.any(axis=tuple(b for b in range(3) if b != a))) for a in range(3)]
    if any(len(v) == 0 for v in nz):
        return False
    sl = tuple(slice(max(v[0] - 1, 0), min(v[-1] + 2, occ.shape[a])) for a, v in enumerate(nz))
    occ[sl] = _grow(occ[sl], (+1, -1))
    return np.array([x.start for x in sl]), np.array([x.stop for x in sl])


def _grow(a: np.ndarray, steps: tuple[int, ...]) -> np.ndarray:
    """``a`` (bool, or bit masks with trailing axes) grown along each of its first three axes: each
    element ORed with its neighbours at the offsets ``steps`` (+1 / -1) along that axis, in turn, so
    the result is ORed over the box of offsets. A new array."""
    for axis in range(3):
        grown = a.copy()
        for step in steps:
            _shift_or(grown, a, axis, step)
        a = grown
    return a


def _shift_or(out: np.ndarray, src: np.ndarray, axis: int, step: int) -> None:
    """``out[i] |= src[i + step]`` along ``axis`` where both are in range (step = +1 or -1)."""
    a = [slice(None)] * src.ndim
    b = [slice(None)] * src.ndim
    if step > 0:
        a[axis], b[axis] = slice(None, -1), slice(1, None)
    else:
        a[axis], b[axis] = slice(1, None), slice(None, -1)
    out[tuple(a)] |= src[tuple(b)]


@dc.dataclass
class Volume:
    """A conservative voxel volume on a :class:`Grid` (see the module docstring).

    ``occupancy``: (nx, ny, nz) booleans; ``outside``: how many rasterised points fell outside the
    grid (their voxels are not stored).
    """

    grid: Grid
    occupancy: np.ndarray
    outside: int = 0
    _bounds: tuple | bool | None = dc.field(default=None, repr=False, compare=False)

    def union(self, *others: Volume) -> Volume:
        occ = self.occupancy.copy()
        outside = self.outside
        for o in others:
            self._same_grid(o)
            occ |= o.occupancy
            outside += o.outside
        return Volume(self.grid, occ, outside)

    __or__ = union

    def intersects(self, other: Volume) -> bool:
        """Whether the volumes may overlap (True also when both spill outside the grid)."""
        self._same_grid(other)
        if self.outside and other.outside:
            return True
        a, b = self.bounds(), other.bounds()
        if a is None or b is None:
            return False
        lo, hi = np.maximum(a[0], b[0]), np.minimum(a[1], b[1])
        if np.any(hi <= lo):
            return False
        sl = tuple(slice(int(lo[i]), int(hi[i])) for i in range(3))
        return bool(np.any(self.occupancy[sl] & other.occupancy[sl]))

    def hits(self, cover: ColumnCover) -> bool:
        """Whether an object's column cover (:func:`object_columns`) may overlap this volume: the
        test of ``self.intersects(object_volume(...))`` without building the object's volume."""
        if self.outside and cover.outside:
            return True
        return any(bool(self.occupancy[ix, iy, za:zb + 1].any()) for ix, iy, za, zb in cover.parts)

    def bounds(self) -> tuple[np.ndarray, np.ndarray] | None:
        """Index box [lo, hi) of the occupied voxels (None if none); cached (volumes are not
        modified after they are built)."""
        if self._bounds is None:
            nz = [np.flatnonzero(self.occupancy.any(axis=tuple(b for b in range(3) if b != a)))
                  for a in range(3)]
            self._bounds = (False if any(len(v) == 0 for v in nz) else
                            (np.array([v[0] for v in nz]), np.array([v[-1] + 1 for v in nz])))
        return None if self._bounds is False else self._bounds

    def contains(self, p_W: np.ndarray) -> np.ndarray:
        """Booleans (k,): the points lie in occupied voxels (False outside the grid)."""
        idx = self.grid.index(np.asarray(p_W, dtype=float).reshape(-1, 3))
        ok = np.all((idx >= 0) & (idx < np.asarray(self.grid.shape)), axis=1)
        out = np.zeros(len(idx), dtype=bool)
        out[ok] = self.occupancy[idx[ok, 0], idx[ok, 1], idx[ok, 2]]
        return out

    @property
    def count(self) -> int:
        """Occupied voxels."""
        return int(np.count_nonzero(self.occupancy))

    @property
    def cubic_metres(self) -> float:
        return self.count * self.grid.h**3

    def is_empty(self) -> bool:
        return self.outside == 0 and not self.occupancy.any()

    def _same_grid(self, other: Volume) -> None:
        g, o = self.grid, other.grid
        if g is not o and (g.shape != o.shape or g.h != o.h or not np.array_equal(g.origin, o.origin)):
            raise InputError("volumes on different grids")


def union(volumes: Iterable[Volume]) -> Volume:
    """The union of one or more volumes on one grid."""
    vols = list(volumes)
    if not vols:
        raise InputError("union of no volumes (give at least one, or use Grid.empty())")
    return vols[0].union(*vols[1:])


# ---------------------------------------------------------------------------------------------
# covering shapes by points


def _lattice(half: np.ndarray, s: float) -> np.ndarray:
    """Points (k, 3) of a lattice over the box [-half, half] with spacing <= s per axis, the box's
    faces included: every point of the box is within s / 2 of a lattice point along each axis."""
    axes = [np.linspace(-a, a, max(2, math.ceil(2 * a / s) + 1)) for a in half]
    return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)


def _cover(dist, half: np.ndarray, h: float, coarse: bool = False) -> np.ndarray:
    """The lattice points within ``rho`` of a shape with distance function ``dist`` (points in,
    distances out) and bounding half extents ``half``: spacing ``s = h / sqrt(3)``, ``rho = h / 2``
    (for :meth:`Grid.rasterise`), or with ``coarse`` spacing ``s`` just under ``h``,
    ``rho = s sqrt(3) / 2`` (for :meth:`Grid.rasterise_dilated`)."""
    s = (h if coarse else h / math.sqrt(3.0)) * (1 - 1e-9)
    pts = _lattice(np.asarray(half, dtype=float), s)
    return pts[dist(pts) <= s * math.sqrt(3.0) / 2]


def box_points(size: Sequence[float], h: float, padding: float = 0.0, coarse: bool = False) -> np.ndarray:
    """Points covering a box of ``size`` (x, y, z) centred at the origin, grown by ``padding``."""
    half = np.asarray(size, dtype=float) / 2

    def dist(p):
        return np.linalg.norm(np.maximum(np.abs(p) - half, 0.0), axis=1) - padding

    return _cover(dist, half + padding, h, coarse)


def cylinder_points(radius: float, length: float, h: float, padding: float = 0.0,
                    coarse: bool = False) -> np.ndarray:
    """Points covering a cylinder about z centred at the origin, grown by ``padding``."""

    def dist(p):
        radial = np.maximum(np.hypot(p[:, 0], p[:, 1]) - radius, 0.0)
        axial = np.maximum(np.abs(p[:, 2]) - length / 2, 0.0)
        return np.hypot(radial, axial) - padding

    r = radius + padding
    return _cover(dist, np.array([r, r, length / 2 + padding]), h, coarse)


def sphere_points(radius: float, h: float, padding: float = 0.0, coarse: bool = False) -> np.ndarray:
    r = radius + padding
    return _cover(lambda p: np.linalg.norm(p, axis=1) - r, np.full(3, r), h, coarse)


def capsule_points(radius: float, length: float, h: float, padding: float = 0.0,
                   coarse: bool = False) -> np.ndarray:
    """Points covering a capsule about z (``length`` between the cap centres), grown by ``padding``."""
    r = radius + padding

    def dist(p):
        axis = np.zeros_like(p)
        axis[:, 2] = np.clip(p[:, 2], -length / 2, length / 2)
        return np.linalg.norm(p - axis, axis=1) - r

    return _cover(dist, np.array([r, r, length / 2 + r]), h, coarse)


def shape_points(shape: Shape, h: float, padding: float = 0.0, coarse: bool = False) -> np.ndarray:
    """Points (k, 3) in the shape's frame covering a Drake shape (Box, Cylinder, Sphere, Capsule)."""
    if isinstance(shape, Box):
        return box_points([shape.width(), shape.depth(), shape.height()], h, padding, coarse)
    if isinstance(shape, Cylinder):
        return cylinder_points(shape.radius(), shape.length(), h, padding, coarse)
    if isinstance(shape, Sphere):
        return sphere_points(shape.radius(), h, padding, coarse)
    if isinstance(shape, Capsule):
        return capsule_points(shape.radius(), shape.length(), h, padding, coarse)
    raise InputError(f"volumes: no rasterisation for a {type(shape).__name__} collision shape")


def _transform(X: np.ndarray, p: np.ndarray) -> np.ndarray:
    return p @ X[:3, :3].T + X[:3, 3]


# ---------------------------------------------------------------------------------------------
# the robot


#: Configurations whose body poses :meth:`RobotShapes.body_poses` keeps (about 2 KB each).
FK_CACHE_SIZE = 20_000


class RobotShapes:
    """The robot's collision geometry (arm and hand) as covering points per body, for one voxel edge.

    Built once per planning model and voxel size; :meth:`volume` rasterises a joint path.
    """

    def __init__(self, model: RobotPlanningModel, h: float = DEFAULT_VOXEL, padding: float = 0.0,
                 preshape: Preshape | None = None) -> None:
        self.model = model
        self.h = float(h)
        self.padding = float(padding)
        plant = model.plant
        # the hand's joints at ``preshape`` (default the model's): one model serves every preshape
        self._q_hand = model._q_hand.copy()
        if preshape is not None:
            saved = plant.GetPositions(model._plant_context, model.robot.hand).copy()
            set_hand(plant, model._plant_context, model.robot, preshape.spread, preshape.proximal)
            self._q_hand = plant.GetPositions(model._plant_context, model.robot.hand).copy()
            plant.SetPositions(model._plant_context, model.robot.hand, saved)
        inspector = plant.get_geometry_query_input_port().Eval(model._plant_context).inspector()
        self.bodies = []
        self.points: list[np.ndarray] = []  # per body, in the body frame
        self.shapes: list[list[tuple[Shape, np.ndarray]]] = []  # per body: (shape, X_BG)
        self.is_arm: list[bool] = []  # per body: an arm link (else the hand)
        for instance in (model.robot.arm, model.robot.hand):
            for index in plant.GetBodyIndices(instance):
                body = plant.get_body(index)
                geoms = plant.GetCollisionGeometriesForBody(body)
                if not geoms:
                    continue
                pts, shapes = [], []
                for g in geoms:
                    X_BG = inspector.GetPoseInFrame(g).GetAsMatrix4()
                    shape = inspector.GetShape(g)
                    shapes.append((shape, X_BG))
                    # the hand, which comes closest to objects, finely (no dilation); the arm coarsely
                    coarse = instance != model.robot.hand
                    pts.append(_transform(X_BG, shape_points(shape, self.h, self.padding, coarse=coarse)))
                self.bodies.append(body)
                self.points.append(np.concatenate(pts))
                self.shapes.append(shapes)
                self.is_arm.append(instance == model.robot.arm)

    def arm_only(self) -> RobotShapes:
        """A copy with the arm's links only (no hand): for tests where the hand is checked exactly
        by planar geometry and only the arm needs a volume."""
        out = copy.copy(self)
        out._centre_cache = None
        keep = [i for i, a in enumerate(self.is_arm) if a]
        out.bodies = [self.bodies[i] for i in keep]
        out.points = [self.points[i] for i in keep]
        out.shapes = [self.shapes[i] for i in keep]
        out.is_arm = [True] * len(keep)
        return out

    def with_held(self, obj_type: ObjectType, X_BO: np.ndarray, body=None) -> RobotShapes:
        """A copy with an object rigidly attached to ``body`` (default: the body of the hand frame
        H) at X_BO (4 x 4; O the object's frame, z up from its base): its parts join that body's
        covering points and shapes."""
        body = self.model.robot.hand_frame.body() if body is None else body
        j = next((i for i, b in enumerate(self.bodies) if b.index() == body.index()), None)
        if j is None:
            raise InputError(f"volumes: {body.name()} has no collision geometry to attach to")
        out = copy.copy(self)
        out._centre_cache = None  # the bounding spheres change with the held object's points
        out.points = list(self.points)
        out.shapes = list(self.shapes)
        out.points[j] = np.concatenate([self.points[j],
                                        _transform(X_BO, object_part_points(obj_type, self.h, self.padding,
                                                                            coarse=self.is_arm[j]))])
        held = [(shape, X_BO @ X_OG) for shape, X_OG in object_part_shapes(obj_type)]
        out.shapes[j] = [*self.shapes[j], *held]
        return out

    def body_poses(self, qs: np.ndarray) -> np.ndarray:
        """X_WB (n, bodies, 4, 4) of the bodies at arm configurations ``qs`` (n, 7). Kept per
        configuration (:data:`FK_CACHE_SIZE`): a search tests the same paths' configurations for
        penetration and rasterises them again for the NGR, about 2.5 times each."""
        m = self.model
        cache = self._fk_cache()
        out = np.empty((len(qs), len(self.bodies), 4, 4))
        for i, q in enumerate(qs):
            key = np.asarray(q, dtype=float).tobytes()
            known = cache.get(key)
            if known is None:
                full = m.full_q(q)
                m.plant.SetPositionsInArray(m.robot.hand, self._q_hand, full)
                m.plant.SetPositions(m._plant_context, full)
                known = np.stack([b.EvalPoseInWorld(m._plant_context).GetAsMatrix4() for b in self.bodies])
                if len(cache) >= FK_CACHE_SIZE:
                    cache.clear()
                cache[key] = known
            out[i] = known
        return out

    def _fk_cache(self) -> dict[bytes, np.ndarray]:
        # one per body list and hand posture: copies with a held object share it, arm_only does not
        key = (tuple(b.index() for b in self.bodies), self._q_hand.tobytes())
        if getattr(self, "_fk_key", None) != key:
            self._fk_key, self._fk = key, {}
        return self._fk

    def world_points(self, qs: np.ndarray, grid: Grid | None = None, arm: bool | None = None,
                     box: tuple[np.ndarray, np.ndarray] | None = None, poses: np.ndarray | None = None
                     ) -> tuple[np.ndarray, int]:
        """The covering points (3, k) in W over the configurations ``qs`` (n, 7), as columns, and how
        many were left out: with a ``grid``, a body whose points' bounding sphere misses the grid's
        box (or ``box``, (lo, hi) in W) at a configuration is skipped (none of its points could be
        stored), its points counted as left out. ``arm``: True for the arm's links only, False for
        the hand's only. ``poses``: :meth:`body_poses` of ``qs``, if known."""
        X = self.body_poses(np.atleast_2d(qs)) if poses is None else poses
        chunks, skipped = [], 0
        if box is None and grid is not None:
            box = (grid.origin, grid.origin + np.asarray(grid.shape) * grid.h)
        if box is not None:
            lo, hi = (np.asarray(b, dtype=float) for b in box)
            centres, radii = self._centres, self._radii  # once, not per body
        for j, pts in enumerate(self.points):
            if arm is not None and self.is_arm[j] != arm:
                continue
            Xj = X[:, j]
            if box is not None:
                c = np.matmul(Xj[:, :3, :3], centres[j]) + Xj[:, :3, 3]
                near = np.all((c + radii[j] >= lo) & (c - radii[j] <= hi), axis=1)
                skipped += int(np.count_nonzero(~near)) * len(pts)
                Xj = Xj[near]
                if not len(Xj):
                    continue
            moved = np.matmul(Xj[:, :3, :3], pts.T) + Xj[:, :3, 3:4]
            chunks.append(moved.transpose(1, 0, 2).reshape(3, -1))
        return (np.concatenate(chunks, axis=1) if chunks else np.zeros((3, 0))), skipped

    @property
    def _centres(self) -> list[np.ndarray]:
        if getattr(self, "_centre_cache", None) is None or len(self._centre_cache) != len(self.points):
            self._centre_cache = [0.5 * (p.min(axis=0) + p.max(axis=0)) for p in self.points]
            self._radius_cache = [float(np.linalg.norm(p - c, axis=1).max()) + self.h
                                  for p, c in zip(self.points, self._centre_cache, strict=True)]
        return self._centre_cache

    @property
    def _radii(self) -> list[float]:
        self._centres  # noqa: B018 (fills both caches)
        return self._radius_cache

    def volume(self, qs: np.ndarray, grid: Grid, densify: bool = True) -> Volume:
        """Volume(robot, tau) of the joint path ``qs`` (n, 7): at the checker's edge resolution when
        ``densify`` (the default), else at the given configurations only. Bodies far from the grid
        are skipped (:meth:`world_points`), their points counted in ``outside``."""
        if abs(grid.h - self.h) > 1e-12:
            raise InputError(f"robot shapes built for voxels of {self.h} m, grid has {grid.h} m")
        qs = densify_path(self.model, qs) if densify else np.atleast_2d(np.asarray(qs, dtype=float))
        vol = grid.empty()
        chunk = max(1, 400_000 // max(1, sum(len(p) for p in self.points)))
        for i in range(0, len(qs), chunk):
            pts, skipped = self.world_points(qs[i:i + chunk], grid, arm=True)
            vol.outside += skipped + grid._mark_columns(vol.occupancy, pts)
        _dilate(vol.occupancy)
        if not all(self.is_arm):  # the hand's fine points: each marks the voxels its cube touches
            for i in range(0, len(qs), chunk):
                pts, skipped = self.world_points(qs[i:i + chunk], grid, arm=False)
                hand = grid.rasterise(pts.T, grid.h / 2, into=vol.occupancy)
                vol.outside += skipped + hand.outside
        vol._bounds = None
        return vol


def densify_path(model: RobotPlanningModel, qs: np.ndarray, step: float | None = None) -> np.ndarray:
    """The configurations (m, 7) that the checker's edge checks visit along the piecewise-linear
    path ``qs`` (n, 7): each segment cut into ``ceil(|q_b - q_a| / step)`` equal steps (``step``:
    the checker's ``edge_step_size``), ends included, shared ends once."""
    qs = np.atleast_2d(np.asarray(qs, dtype=float))
    step = model.checker.edge_step_size() if step is None else float(step)
    out = [qs[:1]]
    for a, b in itertools.pairwise(qs):
        n = max(1, math.ceil(np.linalg.norm(b - a) / step))
        t = np.arange(1, n + 1)[:, None] / n
        out.append(a + t * (b - a))
    return np.concatenate(out)


# ---------------------------------------------------------------------------------------------
# objects


def object_part_points(obj_type: ObjectType, h: float, padding: float = 0.0,
                       coarse: bool = False) -> np.ndarray:
    """Points (k, 3) in O (z from the support surface up) covering the object's parts (``coarse``:
    the lattice for :meth:`Grid.rasterise_dilated`)."""
    pts = []
    for part in obj_type.parts:
        centre = np.array([part.xy[0], part.xy[1], (part.z[0] + part.z[1]) / 2])
        if part.kind == "cylinder":
            p = cylinder_points(part.size[0], part.height, h, padding, coarse)
        else:
            p = box_points([part.size[0], part.size[1], part.height], h, padding, coarse)
        pts.append(p + centre)
    return np.concatenate(pts)


def object_part_shapes(obj_type: ObjectType) -> list[tuple[Shape, np.ndarray]]:
    """The object's parts as Drake shapes with their poses X_OG (4 x 4) in O."""
    out = []
    for part in obj_type.parts:
        X = np.eye(4)
        X[:3, 3] = [part.xy[0], part.xy[1], (part.z[0] + part.z[1]) / 2]
        shape = (Cylinder(part.size[0], part.height) if part.kind == "cylinder"
                 else Box(part.size[0], part.size[1], part.height))
        out.append((shape, X))
    return out


def _section_points(part, s: float, padding: float) -> np.ndarray:
    """Points (k, 2) in O of a 2-D lattice of spacing <= ``s`` kept within ``s / sqrt(2)`` of the
    part's horizontal section grown by ``padding``: every point of it lies within ``s / sqrt(2)``
    (along each axis within ``s / 2``) of a kept point."""
    if part.kind == "cylinder":
        r = part.size[0] + padding
        half = np.array([r, r])
    else:
        half = np.array([part.size[0] / 2 + padding, part.size[1] / 2 + padding])
    axes = [np.linspace(-a, a, max(2, math.ceil(2 * a / s) + 1)) for a in half]
    pts = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 2)
    rho = s / math.sqrt(2.0)
    if part.kind == "cylinder":
        d = np.hypot(pts[:, 0], pts[:, 1]) - r
    else:
        d = np.linalg.norm(np.maximum(np.abs(pts) - half, 0.0), axis=1)
    return pts[d <= rho] + np.asarray(part.xy, dtype=float)


@dc.dataclass(frozen=True)
class ColumnCover:
    """An object's cover over planar poses as voxel columns, per part: the (x, y) indices of the
    columns in the grid and the z index range [za, zb] they fill; ``outside``: cover points beyond
    the grid. What :func:`object_volume` rasterises, kept sparse so that a test against one volume
    (:meth:`Volume.hits`) needs no full grid."""

    parts: tuple[tuple[np.ndarray, np.ndarray, int, int], ...]
    outside: int


def object_columns(obj_type: ObjectType, poses: np.ndarray, z: float, grid: Grid, padding: float = 0.0
                   ) -> ColumnCover:
    """The :class:`ColumnCover` of the object on a support at height ``z`` at the planar ``poses``
    (n, 3) (see :func:`object_volume`)."""
    poses = np.atleast_2d(np.asarray(poses, dtype=float))
    h, n = grid.h, np.asarray(grid.shape)
    s = h / math.sqrt(2.0) * (1 - 1e-9)
    c, sn = np.cos(poses[:, 2]), np.sin(poses[:, 2])
    parts, outside = [], 0
    for part in obj_type.parts:
        p = _section_points(part, s, padding)
        x = (c[:, None] * p[:, 0] - sn[:, None] * p[:, 1] + poses[:, 0:1]).ravel()
        y = (sn[:, None] * p[:, 0] + c[:, None] * p[:, 1] + poses[:, 1:2]).ravel()
        fx, fy = (x - grid.origin[0]) / h, (y - grid.origin[1]) / h
        lo_x, hi_x = np.floor(fx - 0.5).astype(np.int64), np.floor(fx + 0.5).astype(np.int64)
        lo_y, hi_y = np.floor(fy - 0.5).astype(np.int64), np.floor(fy + 0.5).astype(np.int64)
        z0 = math.floor((z + part.z[0] - padding - grid.origin[2]) / h)
        z1 = math.floor((z + part.z[1] + padding - grid.origin[2]) / h)
        ix = np.concatenate([lo_x, lo_x, hi_x, hi_x])
        iy = np.concatenate([lo_y, hi_y, lo_y, hi_y])
        inside = (ix >= 0) & (ix < n[0]) & (iy >= 0) & (iy < n[1])
        outside += int(np.count_nonzero(~inside)) + (len(ix) if z0 < 0 or z1 >= n[2] else 0)
        marks = np.zeros(int(n[0] * n[1]), dtype=bool)  # dedupe on the 2-D grid (cheaper than unique)
        marks[ix[inside] * n[1] + iy[inside]] = True
        flat = np.flatnonzero(marks)
        za, zb = max(z0, 0), min(z1, int(n[2]) - 1)
        if za <= zb and len(flat):
            parts.append((flat // n[1], flat % n[1], za, zb))
    return ColumnCover(tuple(parts), outside)


def poses_hit(vol: Volume, obj_type: ObjectType, poses: np.ndarray, z: float, padding: float = 0.0
              ) -> np.ndarray:
    """Booleans (n,): whether the object at each planar pose (n, 3) may overlap ``vol``, pose by
    pose: ``vol.hits(object_columns(obj_type, poses[i:i + 1], z, vol.grid, padding))`` for every
    i in one vectorised pass (what an acceptance test over many pose draws needs)."""
    poses = np.atleast_2d(np.asarray(poses, dtype=float))
    grid = vol.grid
    h, n = grid.h, np.asarray(grid.shape)
    s = h / math.sqrt(2.0) * (1 - 1e-9)
    c, sn = np.cos(poses[:, 2]), np.sin(poses[:, 2])
    hit = np.zeros(len(poses), dtype=bool)
    for part in obj_type.parts:
        p = _section_points(part, s, padding)
        fx = ((c[:, None] * p[:, 0] - sn[:, None] * p[:, 1] + poses[:, 0:1]) - grid.origin[0]) / h
        fy = ((sn[:, None] * p[:, 0] + c[:, None] * p[:, 1] + poses[:, 1:2]) - grid.origin[1]) / h
        z0 = math.floor((z + part.z[0] - padding - grid.origin[2]) / h)
        z1 = math.floor((z + part.z[1] + padding - grid.origin[2]) / h)
        za, zb = max(z0, 0), min(z1, int(n[2]) - 1)
        columns = (vol.occupancy[:, :, za:zb + 1].any(axis=2) if za <= zb
                   else np.zeros(tuple(n[:2]), dtype=bool))
        if vol.outside and (z0 < 0 or z1 >= n[2]):
            hit[:] = True
        for ix in (np.floor(fx - 0.5), np.floor(fx + 0.5)):
            for iy in (np.floor(fy - 0.5), np.floor(fy + 0.5)):
                ix_, iy_ = ix.astype(np.int64), iy.astype(np.int64)
                inside = (ix_ >= 0) & (ix_ < n[0]) & (iy_ >= 0) & (iy_ < n[1])
                got = columns[np.clip(ix_, 0, n[0] - 1), np.clip(iy_, 0, n[1] - 1)] & inside
                hit |= got.any(axis=1)
                if vol.outside:
                    hit |= (~inside).any(axis=1)
    return hit


def object_volume(obj_type: ObjectType, poses: np.ndarray, z: float, grid: Grid,
                  padding: float = 0.0) -> Volume:
    """Volume(o, U): the object on a support at height ``z`` at each planar pose (n, 3) of ``poses``
    (x, y, theta). For Volume(o, nu) pass the samples of every step of nu, stacked.

    Each part is a vertical prism: its section is covered by a 2-D lattice (spacing ``h / sqrt(2)``,
    so every section point is within ``h / 2`` of a lattice point along each axis), each moved
    lattice point marks the (at most 2 x 2) columns its square of half side ``h / 2`` touches, and
    those columns are filled over the part's height range (:func:`object_columns`).
    Over-approximation at most ``1.5 h`` sideways and ``h`` up and down: conservative, and ~50
    times cheaper than rasterising 3-D points."""
    cover = object_columns(obj_type, poses, z, grid, padding)
    vol = grid.empty()
    vol.outside = cover.outside
    lo, hi = np.full(3, np.iinfo(np.int64).max), np.full(3, -1)
    for ix, iy, za, zb in cover.parts:
        vol.occupancy[ix, iy, za:zb + 1] = True
        lo = np.minimum(lo, [ix.min(), iy.min(), za])
        hi = np.maximum(hi, [ix.max() + 1, iy.max() + 1, zb + 1])
    vol._bounds = (lo, hi) if cover.parts else False  # known here: no reductions over the grid
    return vol


def uncertainty_volume(obj: WorldObject, grid: Grid, samples: np.ndarray | None = None,
                       seed: int = 0) -> Volume:
    """Volume(o, U) of a world object over its pose uncertainty samples (``object_samples`` with
    ``seed``, the mean included; or the given ``samples`` (n, 3))."""
    U = object_samples(obj, seed) if samples is None else samples
    return object_volume(obj.type, U, obj.z, grid)


def find_penetrated(vol: Volume, objects: Mapping[str, Volume]) -> list[str]:
    """FindPenetrated(vol, objects): the names of the objects whose (uncertainty) volume ``vol``
    may overlap, in the mapping's order. ``objects``: name -> Volume, e.g. from
    :func:`object_volumes`."""
    return [name for name, v in objects.items() if vol.intersects(v)]


class VolumeIndex:
    """FindPenetrated without Volume(robot, tau): which of a fixed set of volumes (the objects'
    uncertainty volumes) the robot's covering points along a path would mark, looked up point by
    point.

    Per voxel a bit mask of the volumes occupying it, and two dilations of it that answer exactly
    what :meth:`RobotShapes.volume` then :func:`find_penetrated` would: an arm point marks its voxel
    and the 26 around it (a volume is hit iff one of those 27 holds it: the mask dilated by one
    voxel, read at the point's voxel), a hand point the 2 x 2 x 2 block from ``lo = floor(f - 1/2)``
    (the mask ORed over that block, read at ``lo``, which may be -1). Bodies far from every volume
    are skipped. Measured (28 action and GoTo paths of a Table 4.1 scene, three robot shapes):
    1.8 s against 3.0 s for building each path's volume and intersecting; and the volume itself is
    then built only where a plan recurses and needs it for the NGR.
    """

    def __init__(self, grid: Grid, volumes: Mapping[str, Volume]) -> None:
        self.grid = grid
        self.names = list(volumes)
        words = max(1, math.ceil(len(self.names) / 64))
        bits = np.zeros((*grid.shape, words), dtype=np.uint64)
        self.spill = np.zeros(words, dtype=np.uint64)  # volumes with points beyond the grid
        lo, hi = np.array(grid.shape), np.zeros(3, dtype=int)
        for i, vol in enumerate(volumes.values()):
            if vol.grid is not grid:
                grid.empty()._same_grid(vol)
            bit = np.uint64(1) << np.uint64(i % 64)
            bits[..., i // 64][vol.occupancy] |= bit
            if vol.outside:
                self.spill[i // 64] |= bit
            b = vol.bounds()
            if b is not None:
                lo, hi = np.minimum(lo, b[0]), np.maximum(hi, b[1])
        self._bits = bits
        n = np.asarray(grid.shape)
        # arm: the mask dilated by one voxel (index = the point's voxel, in the grid)
        self._near = _grow(bits, (+1, -1)).reshape(-1, words)
        # hand: the mask ORed over the block [lo, lo + 1] per axis, for lo in [-1, n - 1] (index lo + 1)
        padded = np.zeros((*(n + 2), words), dtype=np.uint64)
        padded[1:-1, 1:-1, 1:-1] = bits
        self._cube = _grow(padded, (+1,))[:-1, :-1, :-1].reshape(-1, words)
        self._cube_shape = n + 1
        # the world box within which a covering point can hit a volume (a voxel beyond, for the dilations)
        self.empty = bool(np.any(lo >= hi))
        self.box = (grid.origin + (lo - 1) * grid.h, grid.origin + (hi + 1) * grid.h)

    def _names(self, mask: np.ndarray) -> list[str]:
        return [n for i, n in enumerate(self.names) if int(mask[i // 64]) >> (i % 64) & 1]

    def hit_by_points(self, arm: np.ndarray, hand: np.ndarray, outside: int = 0) -> np.ndarray:
        """The bit mask of the volumes hit by coarse (arm) points (3, k) and fine (hand) points (3, m)
        in W, ``outside`` counting covering points left out beyond the grid."""
        n = self.grid.shape
        mask = np.zeros(self.spill.shape, dtype=np.uint64)
        if arm.shape[1]:
            ix, iy, iz = self._indices(arm, 0.0)
            # unsigned views: a negative index becomes huge, one comparison per bound
            ux, uy, uz = ix.view(np.uint64), iy.view(np.uint64), iz.view(np.uint64)
            inside = (ux < n[0]) & (uy < n[1]) & (uz < n[2])
            # as Grid._mark_columns: a point in the outer layer counts (its dilation may leave the grid)
            core = ((ux - 1) < n[0] - 2) & ((uy - 1) < n[1] - 2) & ((uz - 1) < n[2] - 2)
            outside += int(len(ix) - np.count_nonzero(core))
            if outside:
                ix, iy, iz = ix[inside], iy[inside], iz[inside]
            if len(ix):
                mask |= np.bitwise_or.reduce(self._near[(ix * n[1] + iy) * n[2] + iz], axis=0)
        if hand.shape[1]:
            ix, iy, iz = self._indices(hand, 0.5)
            m = self._cube_shape
            # the cube index is lo + 1, in [0, n] for a block with a voxel in the grid
            ux, uy, uz = ((v + 1).view(np.uint64) for v in (ix, iy, iz))
            keep = (ux < m[0]) & (uy < m[1]) & (uz < m[2])
            whole = (ux - 1 < n[0] - 1) & (uy - 1 < n[1] - 1) & (uz - 1 < n[2] - 1)
            spilt = int(len(ix) - np.count_nonzero(whole))
            outside += spilt
            if spilt:
                ix, iy, iz = ix[keep], iy[keep], iz[keep]
            if len(ix):
                mask |= np.bitwise_or.reduce(self._cube[((ix + 1) * m[1] + iy + 1) * m[2] + iz + 1], axis=0)
        if outside:
            mask |= self.spill
        return mask

    def _indices(self, p: np.ndarray, shift: float) -> tuple[np.ndarray, ...]:
        """``floor((p - origin) / h - shift)`` per axis of the points ``p`` (3, k), as int64 rows."""
        g = self.grid
        inv = 1.0 / g.h
        return tuple(np.floor((p[a] - g.origin[a]) * inv - shift).astype(np.int64) for a in range(3))

    def penetrated(self, shapes: RobotShapes, qs: np.ndarray, densify: bool = True,
                   exclude: Iterable[str] = ()) -> list[str]:
        """FindPenetrated(Volume(robot, tau), volumes) for the joint path ``qs`` (n, 7) of the robot
        ``shapes`` (what :meth:`RobotShapes.volume` with the same ``densify`` would overlap), less
        ``exclude``, in the index's order."""
        skip = set(exclude)
        if self.empty and not self.spill.any():
            return []
        if abs(self.grid.h - shapes.h) > 1e-12:
            raise InputError(f"robot shapes built for voxels of {shapes.h} m, grid has {self.grid.h} m")
        qs = densify_path(shapes.model, qs) if densify else np.atleast_2d(np.asarray(qs, dtype=float))
        # with a volume beyond the grid, every covering point counts (its "outside" decides)
        box = None if self.spill.any() else self.box
        mask = np.zeros(self.spill.shape, dtype=np.uint64)
        chunk = max(1, 400_000 // max(1, sum(len(p) for p in shapes.points)))
        for i in range(0, len(qs), chunk):
            X = shapes.body_poses(qs[i:i + chunk])
            arm, out_a = shapes.world_points(qs[i:i + chunk], self.grid, arm=True, box=box, poses=X)
            hand, out_h = shapes.world_points(qs[i:i + chunk], self.grid, arm=False, box=box, poses=X)
            mask |= self.hit_by_points(arm, hand, out_a + out_h)
        return [n for n in self._names(mask) if n not in skip]

    def hit_by_volume(self, vol: Volume, exclude: Iterable[str] = ()) -> list[str]:
        """FindPenetrated(vol, volumes), less ``exclude``."""
        skip = set(exclude)
        words = self.spill.shape[0]
        b = vol.bounds()
        mask = np.zeros(words, dtype=np.uint64)
        if b is not None:
            sl = tuple(slice(int(b[0][i]), int(b[1][i])) for i in range(3))
            sub = self._bits[sl][vol.occupancy[sl]]
            if len(sub):
                mask |= np.bitwise_or.reduce(sub, axis=0)
        if vol.outside:
            mask |= self.spill
        return [n for n in self._names(mask) if n not in skip]


def object_volumes(world: WorldModel, grid: Grid, movable_only: bool = True,
                   seed: int = 0) -> dict[str, Volume]:
    """The uncertainty volume of each (movable) object of ``world``, by name."""
    return {name: uncertainty_volume(o, grid, seed=seed) for name, o in world.objects.items()
            if o.movable or not movable_only}
