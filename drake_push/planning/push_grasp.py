"""Push-grasp planning under object pose uncertainty (thesis ch. 2, Algorithm 1).

The search space is the pushing direction (in [0, 2 pi)), the hand aperture
(preshape) and the lateral offset of the hand's line from the goal object's
mean pose. For each candidate:

1. frame h: the hand starts on the line, backed off until it is START_CLEARANCE
   clear of every goal sample (exact first contact for round objects, the grid
   cell's worst case otherwise);
2. every goal sample must be in the capture region; the push distance is the
   largest minimum push distance over the samples;
3. the hand's sweep (start to end of the push) must miss every obstacle
   sample and the immovable geometry; so must the pushed object's sweep
   (conservative envelope tabulated with the capture region) of every sample
   the hand touches (an untouched sample does not move);
4. reach: both ends of the hand path within MAX_REACH_XY of the base and the
   wrist centre within the arm's reach of the shoulder (:class:`WristReach`,
   exact for the WAM and a microsecond test, where a failing IK costs ~0.3 s);
5. the arm: IK along the straight hand path (Drake InverseKinematics + SNOPT)
   and collision checks of the arm configurations (SceneGraphCollisionChecker)
   in a plant without the goal object.

Stages 1-4 run vectorised over every candidate of DIRECTION_CHUNK directions
at once (array sweeps of the hand's convex parts, overlap by bounding boxes then
exact circle / separating-axis tests); the arm stage then takes the survivors
in order of preference (directions nearest the radial direction from the robot
first, then the widest aperture, then the smallest offset), at most
ARM_CHECKS_PER_DIRECTION failing per direction. The first candidate that
passes is the plan. A failure says why: the failures of all candidates are
counted per stage and the deepest stage reached is reported.

The static-grasp baseline (uncertainty TSR) in :mod:`drake_push.planning.static_grasp`
shares this module's scene, candidates, sweeps and arm checks.
"""

from __future__ import annotations

import collections
import dataclasses as dc
import math
import time

import numpy as np
import shapely
from shapely.geometry.base import BaseGeometry

from drake_push.capture.geometry import object_convex_parts, x_contact
from drake_push.capture.grasp import GraspZone
from drake_push.capture.region import (
    START_GAP,
    CaptureRegion,
    RegionSpec,
    _grasp_criterion,
    capture_region,
    signed_area,
    simulate_captures,
)
from drake_push.core.errors import InputError
from drake_push.core.robot_facts import WAM_HOME, Preshape
from drake_push.core.uncertainty import object_samples
from drake_push.core.world import WorldModel, place
from drake_push.mechanics.limit_surface import limit_surface
from drake_push.mechanics.pusher import Pusher
from drake_push.mechanics.simulate import simulate_push, straight_path
from drake_push.plant.hand import aperture, hand_footprint
from drake_push.plant.kinematics import RobotPlanningModel, push_hand_pose

#: Palm-centre height above the support while pushing (m).
PUSH_HEIGHT = 0.06
#: Proximal flex of the candidate preshapes (apertures about 0.29, 0.24, 0.17 m).
PRESHAPE_PROXIMALS = (0.2, 0.5, 0.8, 1.0)
#: Lateral offsets of the hand's line from the goal mean (m).
OFFSETS = (0.0, 0.02, -0.02, 0.04, -0.04, 0.06, -0.06)
N_DIRECTIONS = 16
#: Clearance between the hand and the nearest goal sample at the start (m).
START_CLEARANCE = 0.01
#: IK waypoint spacing along the push (m).
IK_STEP = 0.05
#: Failed arm IKs before giving up (a failing IK is slow: SNOPT restarts) ...
MAX_ARM_TRIES = 4
#: ... and arm checks in all (an arm in collision is found fast).
MAX_ARM_CHECKS = 12
#: Planar distance (m) from the robot base's axis beyond which a palm-vertical push pose at
#: table height is not tried by IK: on the Table 2.1 scenes every push end reached by IK lay
#: within 0.94 m, every one beyond 0.95 m failed (and failing IK is the planner's slowest path).
MAX_REACH_XY = 0.96
#: Directions whose planar stages are evaluated together (in order of preference).
DIRECTION_CHUNK = 8
#: Arm checks (IK or collision) that may fail per direction before its other candidates are skipped.
ARM_CHECKS_PER_DIRECTION = 2
#: Stages of a candidate, in order; a failure reports the deepest one reached.
STAGES = ("capture", "hand_sweep", "object_sweep", "ik", "arm_collision")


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
        """Each obstacle as a primitive for :func:`convex_hits`: a circle (a cylinder's outline:
        many vertices, all equidistant from the centre; its circumscribed circle, the true
        cylinder), a convex polygon of few vertices (boxes), or neither (GEOS)."""
        n = len(self.obstacle_geoms)
        self.obstacle_kind = np.zeros(n, dtype=int)
        self.obstacle_circle = np.zeros((n, 3))
        self.obstacle_slot = np.zeros(n, dtype=int)
        polys: dict[int, list[np.ndarray]] = collections.defaultdict(list)
        groups: dict[int, list[int]] = collections.defaultdict(list)
        for k, g in enumerate(self.obstacle_geoms):
            if g.geom_type != "Polygon" or len(g.interiors):
                continue
            V = np.asarray(g.exterior.coords)[:-1]
            if signed_area(V) < 0:
                V = V[::-1]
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


# --- candidates and frames ---------------------------------------------------------------------------

def to_frame(X_Wh: np.ndarray, X_WO: np.ndarray) -> np.ndarray:
    """X_hO (N, 3) of world poses X_WO (N, 3) in the planar frame X_Wh (3,)."""
    c, s = math.cos(X_Wh[2]), math.sin(X_Wh[2])
    d = np.asarray(X_WO, dtype=float).reshape(-1, 3) - X_Wh
    return np.column_stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1],
                            (d[:, 2] + np.pi) % (2 * np.pi) - np.pi])


def from_frame(X_Wh: np.ndarray, pts_h: np.ndarray) -> np.ndarray:
    """Points (k, 2) in frame h -> W."""
    c, s = math.cos(X_Wh[2]), math.sin(X_Wh[2])
    p = np.asarray(pts_h, dtype=float)
    return np.column_stack([X_Wh[0] + c * p[:, 0] - s * p[:, 1], X_Wh[1] + s * p[:, 0] + c * p[:, 1]])


def candidate_directions(world: WorldModel, p_WO: np.ndarray, n: int = N_DIRECTIONS) -> np.ndarray:
    """n directions over [0, 2 pi), nearest the radial direction from the robot base first."""
    base = np.asarray(world.X_WB.translation()[:2], dtype=float)
    radial = math.atan2(p_WO[1] - base[1], p_WO[0] - base[0])
    k = np.arange(n)
    offsets = np.where(k % 2 == 1, (k + 1) // 2, -(k // 2)) * (2 * math.pi / n)
    return (radial + offsets + np.pi) % (2 * np.pi) - np.pi


@dc.dataclass(frozen=True)
class HandCandidate:
    direction: float
    preshape: Preshape
    offset: float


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
    c, s = np.cos(X_Wh0[:, 2])[:, None], np.sin(X_Wh0[:, 2])[:, None]
    wx = X_Wh0[:, 0:1] + c * x - s * y
    wy = X_Wh0[:, 1:2] + s * x + c * y
    pts = np.stack([wx, wy], -1).reshape(-1, 2)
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
            P = np.asarray(P, dtype=float)
            if signed_area(P) < 0:
                P = P[::-1]
            V = len(P)
            top, bot = int(np.argmax(P[:, 1])), int(np.argmin(P[:, 1]))
            back = [(top + k) % V for k in range((bot - top) % V + 1)]
            front = [(bot + k) % V for k in range((top - bot) % V + 1)]
            self.local.append(P[back + front])
            self.shift.append(np.r_[np.zeros(len(back)), np.ones(len(front))])

    def world(self, X_Wh0: np.ndarray, D: np.ndarray) -> list[np.ndarray]:
        """Per part, the swept polygons (M, V, 2) in W of M start poses (M, 3) and distances (M,)."""
        c, s = np.cos(X_Wh0[:, 2])[:, None], np.sin(X_Wh0[:, 2])[:, None]
        out = []
        for local, shift in zip(self.local, self.shift, strict=True):
            x = local[None, :, 0] + shift[None, :] * np.asarray(D, dtype=float)[:, None]
            y = local[None, :, 1]
            out.append(np.stack([X_Wh0[:, 0:1] + c * x - s * y, X_Wh0[:, 1:2] + s * x + c * y], -1))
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
            out[k] = _sat_hits(C[i[k]], scene.obstacle_polygon[V][scene.obstacle_slot[j[k]]])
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


def _sat_hits(P: np.ndarray, Q: np.ndarray) -> np.ndarray:
    """Convex ccw polygons P (k, V, 2) against convex ccw polygons Q (k, W, 2): overlap
    (touching counts) unless an edge normal of either separates them."""
    def separated(A, B):
        a, n = _edges(A)
        # (k, V_A, V_B): B's vertices along A's outward edge normals, relative to the edge
        proj = np.einsum("kvi,kwi->kvw", n, B) - np.einsum("kvi,kvi->kv", n, a)[..., None]
        return np.any(proj.min(axis=2) > 0.0, axis=1)
    return ~(separated(P, Q) | separated(Q, P))


def hand_at(polygons, X_Wh: np.ndarray) -> BaseGeometry:
    return shapely.union_all([shapely.Polygon(from_frame(X_Wh, P)) for P in polygons])


# --- plans ---------------------------------------------------------------------------------------------

@dc.dataclass
class GraspPlan:
    """A grasp plan (push-grasp or static) or a failure that says why.

    Poses: ``X_Wh_start`` / ``X_Wh_end`` are planar hand poses (x, y, theta) of
    frame h (palm centre, x = push direction) in W; ``X_WH`` the 3-D hand poses
    at the IK waypoints, ``q_arm`` the arm configurations there (rad).
    """

    planner: str  # "pg" or "tsr"
    success: bool
    reason: str = ""
    direction: float = 0.0
    preshape: Preshape | None = None
    aperture: float = 0.0
    offset: float = 0.0
    push_distance: float = 0.0
    X_Wh_start: np.ndarray = dc.field(default_factory=lambda: np.zeros(3))
    X_Wh_end: np.ndarray = dc.field(default_factory=lambda: np.zeros(3))
    X_WH: list = dc.field(default_factory=list)
    q_arm: np.ndarray = dc.field(default_factory=lambda: np.zeros((0, 7)))
    planning_s: float = 0.0  # wall-clock
    #: CPU time of this process while planning: the wall time on an unloaded core
    planning_cpu_s: float = 0.0
    candidates: int = 0
    arm_tries: int = 0
    failures: dict[str, int] = dc.field(default_factory=dict)
    #: predicted motion of the goal object's samples: (n, k, 3) X_WO along the push
    predicted_motion: np.ndarray | None = None


class GraspPlanner:
    """Holds what planning a grasp in one world needs: capture regions per preshape,
    hand footprints, and one :class:`RobotPlanningModel` per preshape (built once;
    their construction is setup, not planning time)."""

    def __init__(self, world: WorldModel, target: str, proximals=PRESHAPE_PROXIMALS,
                 push_height: float = PUSH_HEIGHT, use_cache: bool = True, with_arm: bool = True,
                 region_d_max: float = 1.0, n_directions: int | None = None,
                 offsets: tuple[float, ...] | None = None) -> None:
        start = time.perf_counter()
        self.n_directions = N_DIRECTIONS if n_directions is None else int(n_directions)
        self.offsets = tuple(OFFSETS if offsets is None else offsets)
        self.world = world
        self.target = target
        obj = world.object(target)
        if not obj.type.graspable:
            raise InputError(f"{target}: object type {obj.type.name!r} is not graspable")
        self.push_height = push_height
        self.preshapes = [Preshape(0.0, p) for p in proximals]
        band = (-push_height, obj.type.height - push_height)
        self.band = band
        params = "appendix_a" if _is_cylinder(obj.type) else "grid"
        self.regions: dict[Preshape, CaptureRegion] = {
            p: capture_region(RegionSpec(obj.type.name, p.spread, p.proximal, band, d_max=region_d_max,
                                         params=params), use_cache=use_cache)
            for p in self.preshapes}
        # Contact with the object happens in its band; obstacles may meet any part of the hand.
        self.object_polygons = {p: hand_footprint(p, band).polygons for p in self.preshapes}
        self.full_polygons = {p: hand_footprint(p, (-push_height, 0.3)).polygons for p in self.preshapes}
        self.swept = {p: SweptHand(polys) for p, polys in self.full_polygons.items()}

        self.apertures = {p: aperture(p) for p in self.preshapes}
        self.models: dict[Preshape, RobotPlanningModel] = {}
        if with_arm:
            others = {k: v for k, v in world.objects.items() if k != target}
            arm_world = dc.replace(world, objects=others)
            self.models = {p: RobotPlanningModel(arm_world, p) for p in self.preshapes}
        self.wrist = WristReach.of(next(iter(self.models.values()))) if self.models else None
        self.setup_s = time.perf_counter() - start

    def candidates(self, scene: GraspScene):
        """The search space in order of preference: direction (nearest the radial direction
        first), preshape (widest first), lateral offset (smallest first)."""
        mean = scene.goal_samples[0]
        offsets = sorted(self.offsets, key=abs)
        for direction in candidate_directions(self.world, mean, self.n_directions):
            for p in self.preshapes:
                for off in offsets:
                    yield HandCandidate(float(direction), p, off)

    def candidate(self, lines, di: int, pi: int, oi: int) -> HandCandidate:
        """The candidate at indices (direction, preshape, offset) of ``lines`` (its directions, offsets)."""
        return HandCandidate(float(lines.directions[di]), self.preshapes[pi], float(lines.offsets[oi]))

    # ----------------------------------------------------------------------------------------------
    def within_reach(self, X_Wh0: np.ndarray, distance: float, z: float | None = None) -> bool:
        """Whether both ends of the hand path are within MAX_REACH_XY of the robot base and,
        given the palm height z, within the wrist's reach (:class:`WristReach`)."""
        X0 = np.asarray(X_Wh0, dtype=float)
        return bool(self.reachable(X0[None, :2], np.array([X0[2]]), np.array([distance]), z)[0])

    def reachable(self, p_W: np.ndarray, direction: np.ndarray, distance: np.ndarray, z: float | None
                  ) -> np.ndarray:
        """:meth:`within_reach` of many hand paths: starts (..., 2), directions (...), distances (...)."""
        base = np.asarray(self.world.X_WB.translation()[:2], dtype=float)
        u = np.stack([np.cos(direction), np.sin(direction)], -1)
        end = p_W + np.asarray(distance)[..., None] * u
        far = np.maximum(np.linalg.norm(p_W - base, axis=-1), np.linalg.norm(end - base, axis=-1))
        ok = far <= MAX_REACH_XY
        if self.wrist is not None and z is not None:
            ok &= self.wrist.reachable(p_W, direction, z) & self.wrist.reachable(end, direction, z)
        return ok

    def arm_seeds(self, X_Wh0: np.ndarray) -> list[np.ndarray]:
        """IK seeds: the shoulder turned toward the hand's start with the elbow above the
        table (what a push over a table top needs), the home pose, then the upper arm
        rolled with the elbow bent high (pushes close to the table's edge)."""
        base = np.asarray(self.world.X_WB.translation()[:2], dtype=float)
        yaw = math.atan2(X_Wh0[1] - base[1], X_Wh0[0] - base[0])
        return [np.array([yaw, 0.3, 0.0, 1.6, 0.0, -0.3, 0.0]), WAM_HOME,
                np.array([yaw, -0.2, 1.8, 2.3, 0.0, 0.75, 0.0])]

    def arm_check(self, cand: HandCandidate, X_Wh0: np.ndarray, distance: float, scene: GraspScene,
                  step: float = IK_STEP):
        """IK along the straight hand path and arm collision checks, from each seed of
        :meth:`arm_seeds` until one passes: (ok, stage, reason, X_WH, q)."""
        model = self.models.get(cand.preshape)
        if model is None:
            return True, "", "", [], np.zeros((0, 7))
        z = scene.support_z + scene.push_height
        X0 = push_hand_pose([X_Wh0[0], X_Wh0[1], z], X_Wh0[2])
        u = [math.cos(X_Wh0[2]), math.sin(X_Wh0[2]), 0.0]
        failure = ("ik", "IK: no seed")
        X1 = push_hand_pose([X_Wh0[0] + distance * u[0], X_Wh0[1] + distance * u[1], z], X_Wh0[2])
        for seed in self.arm_seeds(X_Wh0):
            # Reachability of the end first: unreachable ends are common at the workspace's
            # edge, and walking the whole path to find out is slow.
            end = model.solve_ik(X1, seed, restarts=4)
            if not end.success:
                failure = ("ik", f"IK: end pose unreachable: {end.reason}")
                continue
            # A joint may legitimately turn ~0.5 rad over a 5 cm step near the workspace edge.
            path = model.straight_path(X0, u, distance, step=step, q_seed=seed,
                                       max_joint_step=0.12 * step / 0.01)
            if not path.success:
                failure = ("ik", f"IK: {path.reason}")
                continue
            free, seg = model.path_collision_free(path.q)
            if free:
                return True, "", "", path.X_WH, path.q
            bodies = model.colliding_bodies(path.q[min(seg + 1, len(path.q) - 1)]) or \
                model.colliding_bodies(path.q[seg])
            what = ", ".join(f"{a}-{b}" for a, b in bodies[:3]) or "swept edge"
            failure = ("arm_collision", f"arm collision ({what})")
        return False, failure[0], failure[1], [], np.zeros((0, 7))


@dc.dataclass(frozen=True)
class WristReach:
    """A necessary condition for IK of a palm-vertical push pose, exact for the WAM: joints
    1-3 meet at the shoulder centre p_WS and joints 5-7 at the wrist centre, fixed in H
    (p_HC); the shoulder-wrist distance depends on the elbow joint alone, so a hand pose
    whose wrist centre lies outside [r_min, r_max] of the shoulder has no IK solution
    (checked in microseconds instead of a failing SNOPT search with restarts)."""

    p_WS: np.ndarray
    p_HC: np.ndarray
    r_min: float
    r_max: float
    #: slack for the IK's position tolerance (m)
    tol: float = 2e-3

    @classmethod
    def of(cls, model: RobotPlanningModel, shoulder: str = "wam_link_1", wrist: str = "wam_link_5"
           ) -> WristReach:
        plant, ctx = model.plant, model._plant_context
        S, C = (plant.GetBodyByName(n, model.robot.arm) for n in (shoulder, wrist))
        lo, hi = plant.GetPositionLowerLimits(), plant.GetPositionUpperLimits()
        elbow = model._arm_indices()[3]
        r = []
        for q4 in np.linspace(lo[elbow], hi[elbow], 400):
            q = np.zeros(7)
            q[3] = q4
            plant.SetPositions(ctx, model.full_q(q))
            p_SC = C.EvalPoseInWorld(ctx).translation() - S.EvalPoseInWorld(ctx).translation()
            r.append(np.linalg.norm(p_SC))
        X_WH = model.robot.hand_frame.CalcPoseInWorld(ctx)
        p_HC = X_WH.inverse() @ C.EvalPoseInWorld(ctx).translation()
        return cls(S.EvalPoseInWorld(ctx).translation().copy(), np.asarray(p_HC), min(r), max(r))

    def reachable(self, p_W: np.ndarray, direction: np.ndarray, z: float) -> np.ndarray:
        """Whether palm-vertical push poses (:func:`push_hand_pose`) at planar positions
        p_W (..., 2), directions (...) and height z pass the test."""
        c, s = np.cos(direction), np.sin(direction)
        a, b, w = self.p_HC  # H: x left, y up, z along the push
        cx = p_W[..., 0] - s * a + c * w - self.p_WS[0]
        cy = p_W[..., 1] + c * a + s * w - self.p_WS[1]
        cz = z + b - self.p_WS[2]
        r = np.sqrt(cx ** 2 + cy ** 2 + cz ** 2)
        return (r <= self.r_max + self.tol) & (r >= self.r_min - self.tol)


def _is_cylinder(otype) -> bool:
    return len(otype.parts) == 1 and otype.parts[0].kind == "cylinder" and otype.parts[0].xy == [0.0, 0.0]


class _Failures:
    """Failed candidates counted per stage; the reason of the best one of the deepest stage."""

    def __init__(self) -> None:
        self.counts: collections.Counter[str] = collections.Counter()
        self.deepest = -1
        self.score = math.inf
        self.example = ""

    def add(self, stage: str, reason, score: float = 0.0) -> None:
        """Count a failure; ``reason`` is a string or a callable giving it (built only when
        this failure becomes the reported example)."""
        self.counts[stage] += 1
        depth = STAGES.index(stage)
        if depth > self.deepest or (depth == self.deepest and score < self.score):
            self.deepest, self.score = depth, score
            self.example = reason() if callable(reason) else reason

    def summary(self, what: str) -> str:
        if self.deepest < 0:
            return f"no {what} candidates"
        return f"no {what} plan; deepest failure: {self.example}"


class _ArmChecks:
    """The arm-check stage shared by the push-grasp and static-grasp planners: a reach
    prefilter, then IK and collision checks within a budget (failed IKs and checks in all)."""

    def __init__(self, planner: GraspPlanner, max_ik_failures: int) -> None:
        self.planner, self.max_ik_failures = planner, max_ik_failures
        self.tries = self.ik_failures = 0

    def check(self, cand, X_Wh0, distance: float, scene, fails: _Failures, what: str):
        """(X_WH, q) when the arm can carry out the hand motion, else None (failure recorded)."""
        if not self.planner.within_reach(X_Wh0, distance, scene.support_z + scene.push_height):
            fails.add("ik", f"{what} beyond the arm's reach")
            return None
        if self.ik_failures >= self.max_ik_failures or self.tries >= MAX_ARM_CHECKS:
            fails.add("ik", f"arm checks stopped after {self.tries} tries ({self.ik_failures} IK failures)")
            return None
        self.tries += 1
        ok, stage, reason, X_WH, q = self.planner.arm_check(cand, X_Wh0, distance, scene)
        if not ok:
            self.ik_failures += stage == "ik"
            fails.add(stage, reason)
            return None
        return X_WH, q


def _found_plan(kind: str, planner: GraspPlanner, cand, distance: float, X_Wh0, arm_plan,
                n: int, arm: _ArmChecks, fails: _Failures, start: float, cpu: float) -> GraspPlan:
    """The successful plan of a candidate: the hand moves ``distance`` along its direction."""
    X_WH, q = arm_plan
    X_end = X_Wh0.copy()
    X_end[:2] += distance * np.array([math.cos(cand.direction), math.sin(cand.direction)])
    plan = GraspPlan(kind, True, "", cand.direction, cand.preshape, planner.apertures[cand.preshape],
                     cand.offset, distance, X_Wh0, X_end, X_WH, q, candidates=n, arm_tries=arm.tries,
                     failures=dict(fails.counts))
    plan.planning_s, plan.planning_cpu_s = time.perf_counter() - start, time.process_time() - cpu
    return plan


# --- Algorithm 1 -----------------------------------------------------------------------------------------

def plan_push_grasp(planner: GraspPlanner, scene: GraspScene, max_arm_tries: int = MAX_ARM_TRIES,
                    predict: bool = False) -> GraspPlan:
    """Thesis Algorithm 1 over ``planner``'s search space; see the module docstring.

    The planar stages (back-off, capture, hand and object sweeps, reach) are evaluated for
    DIRECTION_CHUNK directions at a time, all their candidates at once (:func:`planar_stages`);
    the arm stage then walks the candidates that passed them in order of preference, at
    most ARM_CHECKS_PER_DIRECTION failing per direction (neighbouring offsets and apertures
    of one direction fail the arm for the same reason)."""
    start, cpu = time.perf_counter(), time.process_time()
    fails = _Failures()
    arm = _ArmChecks(planner, max_arm_tries)
    per_direction: collections.Counter[float] = collections.Counter()
    n = 0
    directions = candidate_directions(planner.world, scene.goal_samples[0], planner.n_directions)
    # Directions in chunks: a plan found among the preferred directions skips the rest.
    for chunk in np.array_split(directions, max(1, math.ceil(len(directions) / DIRECTION_CHUNK))):
        stages = planar_stages(planner, scene, chunk)
        for di, pi, oi in stages.order:
            n += 1
            stage = stages.stage[pi][di, oi]
            if stage < PLANAR_OK:
                fails.add(*stages.reason(pi, di, oi))
                continue
            if per_direction[chunk[di]] >= ARM_CHECKS_PER_DIRECTION:
                fails.add("ik", "arm checks of this direction already failed")
                continue
            cand = stages.candidate(di, pi, oi)
            X_Wh0, D = stages.X_Wh0[pi][di, oi], float(stages.D[pi][di, oi])
            arm_plan = arm.check(cand, X_Wh0, D, scene, fails, "push ends")
            if arm_plan is None:
                per_direction[chunk[di]] += 1
                continue
            plan = _found_plan("pg", planner, cand, D, X_Wh0, arm_plan, n, arm, fails, start, cpu)
            if predict:
                plan.predicted_motion = predict_motion(planner, scene, plan)
            return plan
    return GraspPlan("pg", False, fails.summary("push-grasp"), planning_s=time.perf_counter() - start,
                     planning_cpu_s=time.process_time() - cpu,
                     candidates=n, arm_tries=arm.tries, failures=dict(fails.counts))


#: Stage codes of :class:`PlanarStages` (the arm comes after PLANAR_OK).
BESIDE, OUTSIDE, HAND_HIT, OBJECT_HIT, UNREACHABLE, PLANAR_OK = range(6)


@dc.dataclass
class PlanarStages:
    """The planar stages of every candidate, per preshape index ``pi`` as arrays over
    (direction index, offset index): the start pose X_Wh0 (N, K, 3), the goal samples
    in it X_h0O (N, K, n, 3), the push distance D (N, K) (nan where not captured), the
    stage code reached, and the obstacles hit (by candidate, for the failure reasons)."""

    planner: GraspPlanner
    directions: np.ndarray
    offsets: np.ndarray
    X_Wh0: list[np.ndarray]
    X_h0O: list[np.ndarray]
    d: list[np.ndarray]
    D: list[np.ndarray]
    stage: list[np.ndarray]
    hits: list[HitLog]
    order: list[tuple[int, int, int]]

    def candidate(self, di: int, pi: int, oi: int) -> HandCandidate:
        return self.planner.candidate(self, di, pi, oi)

    def reason(self, pi: int, di: int, oi: int) -> tuple[str, object, float]:
        """(stage, reason (a callable giving the text), score) of a candidate that failed a
        planar stage."""
        code = self.stage[pi][di, oi]
        if code == BESIDE:
            n = self.X_h0O[pi].shape[2]
            return "capture", "goal samples beside the hand (outside the capture region)", n
        if code == OUTSIDE:
            out = int(np.sum(~np.isfinite(self.d[pi][di, oi])))
            n = self.d[pi].shape[2]
            return "capture", lambda: f"{out} of {n} goal samples outside the capture region", out
        names = lambda: ", ".join(self.hits[pi].get((di, oi)))  # noqa: E731
        if code == HAND_HIT:
            return "hand_sweep", lambda: f"hand sweep hits {names()}", 0.0
        if code == OBJECT_HIT:
            return "object_sweep", lambda: f"pushed object's sweep hits {names()}", 0.0
        return "ik", "push ends beyond the arm's reach", 0.0


@dc.dataclass
class CandidateLines:
    """Every candidate's hand line, per preshape index as arrays over (direction, offset):
    the start pose X_Wh0 (N, K, 3) backed off until clear of every goal sample, the goal
    samples in it X_h0O (N, K, n, 3), their conservative first-contact x (N, K, n) and
    whether every sample is ahead of the hand (N, K) (else some pass beside it)."""

    directions: np.ndarray
    offsets: np.ndarray
    X_Wh0: list[np.ndarray]
    X_h0O: list[np.ndarray]
    xc: list[np.ndarray]
    clear: list[np.ndarray]

    def order(self, n_preshapes: int) -> list[tuple[int, int, int]]:
        """(direction, preshape, offset) indices in order of preference."""
        offs = np.argsort(np.abs(self.offsets), kind="stable")
        return [(di, pi, int(oi)) for di in range(len(self.directions)) for pi in range(n_preshapes)
                for oi in offs]


def candidate_lines(planner: GraspPlanner, scene: GraspScene, directions: np.ndarray | None = None
                    ) -> CandidateLines:
    """Step 1 of every candidate (the hand backs off along its line until clear of every
    goal sample), vectorised over directions (default all, in order of preference),
    offsets and samples."""
    m = scene.goal_samples[0]
    dirs = candidate_directions(planner.world, m, planner.n_directions) if directions is None \
        else np.asarray(directions, dtype=float)
    offs = np.asarray(planner.offsets, dtype=float)
    G = scene.goal_samples
    N, K, n = len(dirs), len(offs), len(G)
    c, s = np.cos(dirs)[:, None], np.sin(dirs)[:, None]
    dxy = G[None, :, :2] - m[:2]
    X = np.empty((N, K, n, 3))
    X[..., 0] = (c * dxy[..., 0] + s * dxy[..., 1])[:, None, :]
    X[..., 1] = (-s * dxy[..., 0] + c * dxy[..., 1])[:, None, :] - offs[None, :, None]
    X[..., 2] = ((G[None, :, 2] - dirs[:, None] + np.pi) % (2 * np.pi) - np.pi)[:, None, :]
    u = np.stack([np.cos(dirs), np.sin(dirs)], -1)  # (N, 2)
    v = np.stack([-u[:, 1], u[:, 0]], -1)
    out = CandidateLines(dirs, offs, [], [], [], [])
    for p in planner.preshapes:
        xc = _x_contact_max(planner.regions[p], X.reshape(-1, 3)).reshape(N, K, n)
        clear = np.isfinite(xc).all(axis=2)
        back = np.where(clear, np.max(np.where(np.isfinite(xc), xc, 0.0) - X[..., 0], axis=2), 0.0)
        back = back + START_CLEARANCE
        X0 = X.copy()
        X0[..., 0] += back[..., None]
        p_W = m[:2] + offs[None, :, None] * v[:, None, :] - back[..., None] * u[:, None, :]
        out.X_Wh0.append(np.concatenate([p_W, np.broadcast_to(dirs[:, None, None], (N, K, 1))], -1))
        out.X_h0O.append(X0)
        out.xc.append(xc)
        out.clear.append(clear)
    return out


def planar_stages(planner: GraspPlanner, scene: GraspScene, directions: np.ndarray | None = None
                  ) -> PlanarStages:
    """Back-off, capture, hand sweep, object sweep and reach of every candidate of
    ``planner``'s search space (or of its ``directions`` only), vectorised over directions,
    offsets and goal samples (per preshape one capture-region query, one batch of swept-hand
    and one of swept-object overlap tests)."""
    lines = candidate_lines(planner, scene, directions)
    dirs = lines.directions
    N, K = len(dirs), len(lines.offsets)
    n = len(scene.goal_samples)
    R = scene.target_type.footprint().bounding_radius
    z = scene.support_z + scene.push_height
    out: dict[str, list] = {k: [] for k in ("d", "D", "stage", "hits")}
    for pi, p in enumerate(planner.preshapes):
        region = planner.regions[p]
        X_Wh0, X0, clear = lines.X_Wh0[pi], lines.X_h0O[pi], lines.clear[pi]
        d = region.min_push_distance(X0.reshape(-1, 3)).reshape(N, K, n)
        captured = clear & np.isfinite(d).all(axis=2)
        D = np.where(captured, np.where(np.isfinite(d), d, 0.0).max(axis=2), np.nan)
        stage = np.where(clear, np.where(captured, PLANAR_OK, OUTSIDE), BESIDE)
        hits = HitLog(scene.obstacle_names)
        # hand sweeps of the captured candidates
        sel = np.argwhere(stage == PLANAR_OK)
        if len(sel) and scene._tree is not None:
            groups = planner.swept[p].world(X_Wh0[sel[:, 0], sel[:, 1]], D[sel[:, 0], sel[:, 1]])
            hit = _record_hits(scene, polygon_hits(scene, groups), len(sel), hits, sel)
            stage[sel[hit, 0], sel[hit, 1]] = HAND_HIT
        # object sweeps of those the hand's sweep missed
        sel = np.argwhere(stage == PLANAR_OK)
        if len(sel) and scene._tree is not None:
            Xs = X0[sel[:, 0], sel[:, 1]]  # (M, n, 3)
            Ds = D[sel[:, 0], sel[:, 1]]
            env = region.envelope_of(Xs.reshape(-1, 3)).reshape(len(sel), n, 3)
            boxes = object_sweep_boxes(X_Wh0[sel[:, 0], sel[:, 1]], Xs, env, Ds, R).reshape(-1, 4, 2)
            moved = pushed(Xs, lines.xc[pi][sel[:, 0], sel[:, 1]], Ds).ravel()
            owner = np.repeat(np.arange(len(sel)), n)[moved]
            pairs = polygon_hits(scene, [boxes[moved]], [owner])
            hit = _record_hits(scene, pairs, len(sel), hits, sel)
            stage[sel[hit, 0], sel[hit, 1]] = OBJECT_HIT
        # reach of both ends of the hand path
        reach = planner.reachable(X_Wh0[..., :2], X_Wh0[..., 2], np.where(np.isfinite(D), D, 0.0), z)
        stage = np.where((stage == PLANAR_OK) & ~reach, UNREACHABLE, stage)
        for key, val in zip(out, (d, D, stage, hits), strict=True):
            out[key].append(val)
    return PlanarStages(planner, dirs, lines.offsets, lines.X_Wh0, lines.X_h0O,
                        order=lines.order(len(planner.preshapes)), **out)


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


def _record_hits(scene: GraspScene, pairs: tuple[np.ndarray, np.ndarray], M: int, hits: HitLog,
                 sel: np.ndarray) -> np.ndarray:
    """(M,) whether each of M candidates hit an obstacle, from :func:`polygon_hits`'s pairs
    (logged in ``hits`` against ``sel``'s rows, the candidates' (direction, offset) indices)."""
    who, what = pairs
    hit = np.zeros(M, dtype=bool)
    hit[who] = True
    hits.add(sel, who, what)
    return hit


def _x_contact_max(region: CaptureRegion, X_hO: np.ndarray) -> np.ndarray:
    """First-contact x of each sample for the back-off: exact for round objects, else the
    largest tabulated one over the sample's grid cell (conservative clearance); -inf
    where the sample lies beside the region's grid."""
    X = region.to_region_frame(X_hO)
    fy = (X[:, 1] - region.y[0]) / region.spec.dy
    inside = (fy >= 0) & (fy < len(region.y) - 1)
    exact = region.exact_contact(X)
    if exact is not None:
        return np.where(inside, exact[0], -np.inf)
    out = np.full(len(X), -np.inf)
    for i, j in region._nodes(X):
        out = np.maximum(out, region.x_contact[i, j])
    return np.where(inside, out, -np.inf)


def object_sweep(X_Wh0: np.ndarray, X_h0O: np.ndarray, env: np.ndarray, D: float, R: float) -> np.ndarray:
    """Conservative outline of where the pushed object's samples go during the push, in W:
    per sample the box from its start to the hand's end, over its tabulated lateral envelope
    (an array of polygons)."""
    return object_sweeps(np.asarray(X_Wh0, dtype=float)[None], np.asarray(X_h0O)[None], np.asarray(env)[None],
                         np.array([D]), R)


def object_sweeps(X_Wh0: np.ndarray, X_h0O: np.ndarray, env: np.ndarray, D: np.ndarray, R: float
                  ) -> np.ndarray:
    """:func:`object_sweep` of M candidates at once: start poses (M, 3), samples (M, n, 3),
    envelopes (M, n, 3), push distances (M,) -> (M * n,) polygons, candidate-major."""
    return shapely.polygons(object_sweep_boxes(X_Wh0, X_h0O, env, D, R).reshape(-1, 4, 2))


def object_sweep_boxes(X_Wh0: np.ndarray, X_h0O: np.ndarray, env: np.ndarray, D: np.ndarray, R: float
                       ) -> np.ndarray:
    """The corners (M, n, 4, 2) in W of :func:`object_sweeps`' boxes."""
    x0 = X_h0O[..., 0] - R
    x1 = D[:, None] + np.where(np.isfinite(env[..., 2]), env[..., 2], X_h0O[..., 0]) + R
    ylo, yhi = env[..., 0] - R, env[..., 1] + R
    cx = np.stack([x0, x1, x1, x0], -1)  # (M, n, 4)
    cy = np.stack([ylo, ylo, yhi, yhi], -1)
    c, s = np.cos(X_Wh0[:, 2])[:, None, None], np.sin(X_Wh0[:, 2])[:, None, None]
    wx = X_Wh0[:, 0, None, None] + c * cx - s * cy
    wy = X_Wh0[:, 1, None, None] + s * cx + c * cy
    return np.stack([wx, wy], -1)


def pushed(X_h0O: np.ndarray, xc: np.ndarray, D: np.ndarray) -> np.ndarray:
    """Whether a push of D (M,) touches each sample (M, n) at all: its free gap, from its pose
    X_h0O (M, n, 3) and its conservative (largest) first-contact x ``xc`` (M, n), is below D.
    An untouched sample does not move, so it sweeps nothing."""
    return X_h0O[..., 0] - xc < D[:, None] + 1e-9


def predict_motion(planner: GraspPlanner, scene: GraspScene, plan: GraspPlan, step: float = 2e-3,
                   every: float = 0.01, samples: int | None = None) -> np.ndarray:
    """The goal samples pushed along the plan by the batched quasi-static simulator
    (worst-case parameters of the capture region): (n, k, 3) X_WO every ``every`` m of push."""
    region = planner.regions[plan.preshape]
    pressure, mu = region.params[-1]
    goal = scene.goal_samples if samples is None else scene.goal_samples[:samples]
    X_h0O = to_frame(plan.X_Wh_start, goal)
    pusher = Pusher(polygons=planner.object_polygons[plan.preshape])
    path = straight_path(np.zeros(3), max(plan.push_distance, 1e-3), step)
    r = simulate_push(scene.target_type.footprint(), pusher, path, X_h0O, mu_c=mu, pressure=pressure,
                      max_step=step)
    keep = np.unique(np.append(np.arange(0, len(path), max(1, round(every / step))), len(path) - 1))
    P = r.poses[:, keep]
    c, s = math.cos(plan.X_Wh_start[2]), math.sin(plan.X_Wh_start[2])
    out = np.empty_like(P)
    out[..., 0] = plan.X_Wh_start[0] + c * P[..., 0] - s * P[..., 1]
    out[..., 1] = plan.X_Wh_start[1] + s * P[..., 0] + c * P[..., 1]
    out[..., 2] = P[..., 2] + plan.X_Wh_start[2]
    return out


# --- execution in the quasi-static model ------------------------------------------------------------------

@dc.dataclass
class Execution:
    """Outcome of executing plans from fresh pose and parameter samples."""

    grasped: np.ndarray  # (m,) bool per fresh sample
    reasons: list[str]  # per sample: "" or why it failed

    @property
    def success_rate(self) -> float:
        return float(np.mean(self.grasped)) if len(self.grasped) else float("nan")


def execute_plans(planner: GraspPlanner, scene: GraspScene, plans: list[GraspPlan],
                  fresh: list[np.ndarray], rng: np.random.Generator, step: float = 2e-3) -> list[Execution]:
    """Run each successful plan's hand motion in the batched quasi-static simulator against
    fresh goal poses ``fresh[i]`` (m_i, 3) in W, each with its own hand-object friction
    (uniform in the object's mu_c range) and pressure kind (one of its kinds). A sample
    succeeds when the grasp criterion holds at the end of the hand's motion, the hand
    did not start on it, and its conservative sweep misses every obstacle.
    Plans of the same preshape are simulated in one batch."""
    otype = scene.target_type
    footprint = otype.footprint()
    parts = object_convex_parts(otype)
    R = footprint.bounding_radius
    c_of = {k: limit_surface(footprint, k).c for k in otype.pressure}
    results: list[Execution | None] = [None] * len(plans)
    by_preshape: dict[Preshape, list[int]] = collections.defaultdict(list)
    for i, plan in enumerate(plans):
        if plan.success:
            by_preshape[plan.preshape].append(i)
        else:
            results[i] = Execution(np.zeros(0, dtype=bool), [])
    for preshape, idx in by_preshape.items():
        polys = planner.object_polygons[preshape]
        X0, mu, c, owner, free, start_bad = [], [], [], [], [], []
        for i in idx:
            plan = plans[i]
            X_hO = to_frame(plan.X_Wh_start, fresh[i])
            xc = np.array([x_contact(polys, parts, [y], t)[0] for _, y, t in X_hO])
            gap = X_hO[:, 0] - xc - START_GAP
            m = len(X_hO)
            start_bad.append(X_hO[:, 0] < xc)
            X0.append(np.column_stack([np.where(np.isfinite(xc), xc + START_GAP, X_hO[:, 0]), X_hO[:, 1:]]))
            free.append(np.where(np.isfinite(xc), gap, np.inf))
            kinds = rng.choice(otype.pressure, size=m)
            c.append(np.array([c_of[k] for k in kinds]))
            mu.append(rng.uniform(otype.mu_c[0], otype.mu_c[1], size=m))
            owner.append(np.full(m, i))
        X0, mu, c, owner = np.vstack(X0), np.concatenate(mu), np.concatenate(c), np.concatenate(owner)
        free, start_bad = np.concatenate(free), np.concatenate(start_bad)
        d_max = max(plans[i].push_distance for i in idx)
        spec = RegionSpec(otype.name, preshape.spread, preshape.proximal, planner.band,
                          d_max=max(d_max, 2 * step), step=step, chunk=0.05)
        zone = GraspZone.from_hand(polys)
        s_star, _, env = simulate_captures(footprint, Pusher(polygons=polys), X0, mu, "uniform",
                                           _grasp_criterion(zone, otype), spec, R, _is_cylinder(otype), c=c)
        for i in idx:
            sel = owner == i
            plan = plans[i]
            remaining = plan.push_distance - free[sel]
            # not touched at all: grasped iff already in the zone where the hand stops
            untouched = remaining < 0
            X_end = to_frame(plan.X_Wh_end, fresh[i])
            static_ok = zone.grasped(X_end, otype.center_of_mass[:2])
            ok = np.where(untouched, static_ok, s_star[sel] <= remaining + 1e-9) & ~start_bad[sel]
            reasons = np.where(start_bad[sel], "hand starts on the object",
                               np.where(ok, "", "not grasped"))
            X_h0O = X0[sel].copy()
            X_h0O[:, 0] += np.where(np.isfinite(free[sel]), free[sel], 0.0)
            for k in np.flatnonzero(ok & ~untouched):  # an untouched sample does not move
                sweep = object_sweep(plan.X_Wh_start, X_h0O[k:k + 1], env[sel][k:k + 1],
                                     plan.push_distance, R)
                hit = scene.hits(sweep)
                if hit:
                    ok[k] = False
                    reasons[k] = f"object sweep hits {', '.join(hit)}"
            results[i] = Execution(ok, [str(r) for r in reasons])
    return results  # type: ignore[return-value]
