"""Grasping through clutter with environmental contact (thesis ch. 3, 3.1.2).

A candidate grasp is a side grasp: the hand moves horizontally along an
approach direction ``a`` with its palm centre on a line ``l`` to the side of
the target's centre (the lateral offset), at a fixed push height and preshape.
Evaluating a candidate (steps 1-5 of thesis 3.1.2):

1. the hand starts on the line level with the target and backs off along -a
   until it is behind every object it would overlap (conservatively, over the
   object's trajectory-database grid cell and every uncertainty sample);
2. the push distance D is the hand travel after which the target is grasped
   for every target sample and both pressure variants. Grasp criterion
   (:mod:`drake_push.capture.grasp`): the target's centre of mass inside the
   hand's grasp zone, i.e. at least ``margin`` past the fingertip line and
   inside the fingers. A target already in the zone before the hand touches it
   is grasped statically (no push) when that also passes the checks below;
3. reject if the hand's sweep penetrates an immovable obstacle (a furniture
   board or a fixed box) or touches an object that may not move;
4. predict the motion of every movable object the hand touches, the target
   included, from its precomputed trajectory database (:mod:`drake_push.capture.trajectory_db`);
5. reject if any predicted trajectory, for either pressure variant and any
   uncertainty sample, hits another object or an immovable obstacle, leaves
   its support, jams the hand or runs past the database, or if an object the
   hand moves starts in contact with another one (chains of pushed objects are
   not predicted).

Uncertainty: each object has S pose samples (default sigma 1 cm, 0.1 rad; the
nominal pose first); sample world k puts every object at its k-th sample, and
all objects' predicted trajectories are checked against each other at the
same hand travel, in every sample world and pressure variant.

Three planners share this search space and these checks: ``clutter``
(Clutter-Grasp: may push any movable object), ``push`` (Push-Grasp: may move
only the target) and ``static`` (Static-Grasp: moves nothing; the hand stops
before touching anything). Per candidate the accepted sets nest:
static within push within clutter. An accepted planar grasp then goes through
arm IK along the straight hand path and arm collision checks in Drake
(objects the hand moves are excluded from the arm's collision check).

Every rejection carries a stage and a reason (:data:`STAGES`).
"""

from __future__ import annotations

import dataclasses as dc
import math
import time

import numpy as np
import shapely

from drake_push.capture.grasp import GraspZone
from drake_push.capture.region import PUSH_HEIGHT
from drake_push.capture.trajectory_db import TrajectoryDB, TrajectorySpec, trajectory_db
from drake_push.core import se2
from drake_push.core.errors import InputError
from drake_push.core.geometry import convex_overlap
from drake_push.core.robot_facts import Preshape
from drake_push.core.uncertainty import Gaussian
from drake_push.core.world import WorldModel
from drake_push.planning.arm_check import ArmCheck, first_collision, push_path
from drake_push.planning.clutter_shapes import Shape2D, ShapeTable
from drake_push.planning.clutter_tables import StackedDatabases
from drake_push.planning.result import PlanResult
from drake_push.planning.static_grasp import DEPTH_BACKOFFS, STATIC_CLEARANCE
from drake_push.plant.hand import hand_footprint
from drake_push.plant.kinematics import RobotPlanningModel

PLANNERS = ("clutter", "push", "static")
#: Default pose uncertainty of every object (thesis ch. 3: 1 cm, 0.1 rad) and samples per object.
SIGMA_XY = 0.01
SIGMA_THETA = 0.1
N_SAMPLES = 10
#: Proximal flex 0.8 rad: aperture 0.175 m, fingertip line about 0.10 m ahead of the palm.
PRESHAPE = Preshape(0.0, 0.8)
#: Side-grasp search space: approach directions relative to the robot-to-target bearing, offsets.
DIRECTIONS_DEG = tuple(range(-60, 61, 10))
OFFSETS = tuple(np.round(np.arange(-0.06, 0.0601, 0.01), 3))
#: Hand clearance to the nearest object at the start (m).
START_CLEARANCE = 0.005
#: The hand reaches its start pose along its line from this far behind it (m): that approach
#: must miss the immovable geometry too (objects in the lane are all ahead of the start).
APPROACH = 0.15
#: Hand travel between trajectory collision checks (m).
CHECK_STEP = 0.01
#: Padding of object-object and object-obstacle checks (m): grid lookups are within
#: half a cell (2.5 mm, 5 deg) of the true start.
COLLISION_PAD = 0.002
#: Two objects closer than this at the start are in contact (m).
CONTACT_TOL = 0.003
#: Arm checks tried per planner and scene before giving up.
MAX_ARM_TRIES = 8
IK_STEP = 0.08
#: The arm's path starts this far behind the hand's start pose (m).
ARM_APPROACH = 0.05
#: Horizontal distance (m) from the WAM's base at which it reaches a palm-forward pose at the push
#: height without its elbow meeting the table (measured on the benchmark: IK succeeds from about 0.58
#: to 1.0 m, but below 0.62 m the elbow often hits the table and beyond 0.97 m waypoints fail).
REACH = (0.62, 0.97)
STAGES = ("target", "hand_immovable", "touch", "start_contact", "database", "collision", "support",
          "reach", "ik", "arm_collision")


# --- the scene ------------------------------------------------------------------------------------

@dc.dataclass(kw_only=True)
class Evaluation(PlanResult):
    """One candidate evaluated by one planner: accepted (``success``) or rejected with a stage
    and a reason."""

    direction: float  # rad, world
    offset: float  # m
    stage: str = ""
    push_distance: float = 0.0
    static: bool = False  # grasped without pushing
    X_Wh_start: np.ndarray = dc.field(default_factory=lambda: np.zeros(3))
    moved: tuple[str, ...] = ()  # objects the hand moves (target first when pushed)
    #: predicted motion of the nominal sample: name -> (pressure variants, T, 3) X_WO at T hand
    #: travels evenly spaced over [0, push_distance]
    predicted: dict[str, np.ndarray] = dc.field(default_factory=dict)

    @property
    def X_Wh_end(self) -> np.ndarray:
        u = np.array([math.cos(self.X_Wh_start[2]), math.sin(self.X_Wh_start[2]), 0.0])
        return self.X_Wh_start + self.push_distance * u


@dc.dataclass(kw_only=True)
class ClutterGrasp(PlanResult):
    """An accepted grasp with its arm motion, or a failure that says why (``timings["total"]``:
    the planning call's wall-clock seconds)."""

    evaluation: Evaluation | None = None
    X_WH: list = dc.field(default_factory=list)
    q_arm: np.ndarray = dc.field(default_factory=lambda: np.zeros((0, 7)))
    evaluations: int = 0
    arm_tries: int = 0


#: Databases loaded in this process (a benchmark loads each once, not once per scene).
_LOADED: dict[TrajectorySpec, TrajectoryDB] = {}


def _database(spec: TrajectorySpec, use_cache: bool) -> TrajectoryDB:
    if not use_cache:
        return trajectory_db(spec, use_cache=False)
    if spec not in _LOADED:
        _LOADED[spec] = trajectory_db(spec)
    return _LOADED[spec]


def _db_name(otype) -> str:
    """The key of an object type's database in ``ClutterScene.dbs``: its name, and its
    calibration file where it has one (two calibrations of one type are two databases)."""
    return otype.name if otype.calibration is None else f"{otype.name}@{otype.calibration}"


class ClutterScene:
    """What evaluating grasps in one world needs, prepared once (setup, not planning time):
    pose samples, outlines, trajectory databases, immovable geometry in the hand's band,
    contacts at the start, and (lazily) the arm model."""

    def __init__(self, world: WorldModel, target: str, *, n_samples: int = N_SAMPLES,
                 sigma_xy: float = SIGMA_XY, sigma_theta: float = SIGMA_THETA, seed: int = 0,
                 preshape: Preshape = PRESHAPE, push_height: float = PUSH_HEIGHT,
                 dbs: dict[str, TrajectoryDB] | None = None, use_cache: bool = True,
                 reach: tuple[float, float] | None = REACH) -> None:
        start = time.perf_counter()
        self.world = world
        obj = world.object(target)
        if not obj.type.graspable:
            raise InputError(f"{target}: object type {obj.type.name!r} is not graspable")
        self.target = target
        self.names = [target] + [n for n in world.objects if n != target]
        self.objects = [world.objects[n] for n in self.names]
        self.preshape, self.push_height = preshape, push_height
        rng = np.random.default_rng(seed)
        samples = []
        for o in self.objects:
            sx = o.sigma_xy if (o.sigma_xy or o.sigma_theta) else sigma_xy
            st = o.sigma_theta if (o.sigma_xy or o.sigma_theta) else sigma_theta
            if n_samples == 1 or (sx == 0 and st == 0):
                samples.append(np.repeat(np.asarray(o.pose, dtype=float)[None], n_samples, axis=0))
            else:
                samples.append(Gaussian(tuple(o.pose), sx, st, include_mean=True).sample(n_samples, rng))
        self.samples = np.stack(samples)  # (n, S, 3) X_WO, nominal first
        self.movable = np.array([o.movable for o in self.objects])
        self.shapes = [Shape2D.of_type(o.type) for o in self.objects]
        self.dbs: dict[str, TrajectoryDB] = dict(dbs or {})
        for o in self.objects:
            if _db_name(o.type) not in self.dbs:
                spec = TrajectorySpec(o.type.name, preshape.spread, preshape.proximal, push_height,
                                      calibration=o.type.calibrated())
                self.dbs[_db_name(o.type)] = _database(spec, use_cache)
        self.db = [self.dbs[_db_name(o.type)] for o in self.objects]
        self.table = StackedDatabases(self.db)
        self._obj = np.repeat(np.arange(len(self.objects)), n_samples)  # object of each flat sample
        # immovable boxes that reach into the hand's height band above the target's support
        z0 = obj.z
        band = (z0 + 1e-3, z0 + push_height + 0.12)
        self.box_names, boxes = [], []
        for box in world.boxes:
            lo, hi = box.z_range
            if hi > band[0] and lo < band[1]:
                self.box_names.append(box.name)
                boxes.append(np.asarray(shapely.orient_polygons(box.footprint_W).exterior.coords)[:-1])
        self.box_pose = np.array([[*b.mean(axis=0), 0.0] for b in boxes]).reshape(-1, 3)
        self.boxes = [Shape2D.of_polygon(b - b.mean(axis=0)) for b in boxes]
        self.box_vertices = np.stack(boxes) if boxes else np.zeros((0, 4, 2))
        hand_full = hand_footprint(preshape, (-push_height, 0.3)).polygons
        k = max(len(p) for p in hand_full)
        self.hand = np.stack([np.vstack([p, np.repeat(p[-1:], k - len(p), 0)]) for p in hand_full])
        target_band = (-push_height, obj.type.height - push_height)
        self.zone = GraspZone.from_hand(hand_footprint(preshape, target_band).polygons,
                                        self.db[0].spec.margin)
        self.com = obj.type.center_of_mass[:2]
        n = len(self.objects)
        self.contact = np.zeros((n, n), dtype=bool)
        prints = [o.footprint_W() for o in self.objects]
        for i in range(n):
            for j in range(i + 1, n):
                self.contact[i, j] = self.contact[j, i] = prints[i].distance(prints[j]) < CONTACT_TOL
        self.supports = [o.support.region_W for o in self.objects]
        self.geometry = ShapeTable(self.shapes + self.boxes)
        base = world.X_WB.translation()[:2]
        p = np.asarray(obj.pose[:2])
        self.bearing = math.atan2(p[1] - base[1], p[0] - base[0])
        self.base = base
        self.reach = reach
        self._arm = None
        self._moved: tuple[str, ...] = ()
        self._last_motion: dict[str, np.ndarray] = {}
        self.setup_s = time.perf_counter() - start

    @property
    def n_samples(self) -> int:
        return self.samples.shape[1]

    def candidates(self) -> list[tuple[float, float]]:
        """(direction, offset) pairs, in order of preference: nearest the robot-to-target
        bearing first, then the smallest offset."""
        dirs = sorted(DIRECTIONS_DEG, key=lambda d: (abs(d), d))
        offs = sorted(OFFSETS, key=lambda o: (abs(o), o))
        return [(self.bearing + math.radians(d), float(o)) for d in dirs for o in offs]

    # ----------------------------------------------------------------------------------------------
    def evaluate(self, planner: str, direction: float, offset: float, keep_motion: bool = False
                 ) -> Evaluation:
        """Steps 1-5 for one candidate; see the module docstring."""
        if planner not in PLANNERS:
            raise InputError(f"planner must be one of {', '.join(PLANNERS)}, got {planner!r}")
        n, S = self.samples.shape[:2]
        u = np.array([math.cos(direction), math.sin(direction)])
        v = np.array([-u[1], u[0]])
        p_line = self.samples[0, 0, :2] + offset * v
        X_line = np.array([*p_line, direction])
        X_h = se2.relative(X_line, self.samples.reshape(-1, 3)).reshape(n, S, 3)
        # 1. back off behind everything the hand would overlap or has passed in its lane
        _, front = self.table.interval(self._obj, X_h.reshape(-1, 3))
        front = front.reshape(n, S)
        lane = np.isfinite(front)
        behind = lane & (X_h[..., 0] < front)
        b = max(0.0, float(np.max(np.where(behind, front - X_h[..., 0], 0.0)))) + START_CLEARANCE
        X_h[..., 0] += b
        X_Wh0 = X_line.copy()
        X_Wh0[:2] -= b * u
        gap = np.where(lane, X_h[..., 0] - front, np.inf)  # hand travel before it may touch (n, S)
        ev = dict(planner=planner, direction=direction, offset=offset, X_Wh_start=X_Wh0)

        # 2a. a static grasp: the hand stops before touching the target, the target in the zone
        static_fail = None
        g0 = float(gap[0].min())
        for extra in DEPTH_BACKOFFS:
            D = g0 - STATIC_CLEARANCE - extra
            if D < 0:
                break
            if self.zone.grasped(X_h[0] - np.array([D, 0.0, 0.0]), self.com).all():
                res = self._check(planner, X_h, gap, X_Wh0, D, pushed=False, keep=keep_motion)
                if res is None:
                    res = self._reach(X_Wh0, D)
                if res is None:
                    out = Evaluation(success=True, push_distance=D, static=True, moved=self._moved, **ev)
                    out.predicted = self._last_motion if keep_motion else {}
                    return out
                static_fail = res
                break
        if planner == "static":
            stage, reason = static_fail or ("target", "the target does not fit in the hand without pushing")
            return Evaluation(success=False, stage=stage, reason=reason, **ev)
        # 2b. push until every target sample is grasped under both pressure variants
        G = self.table.grasp_distance(self._obj[:S], X_h[0])
        if not np.isfinite(G).all():
            k = int(np.argmax(~np.isfinite(G).all(axis=0)))
            return Evaluation(success=False, stage="target", reason=(
                f"the target is not grasped by pushing (sample {k} slides off or jams)"), **ev)
        D = float(G.max())
        res = self._check(planner, X_h, gap, X_Wh0, D, pushed=True, keep=keep_motion)
        if res is None:
            res = self._reach(X_Wh0, D)
        if res is not None:
            return Evaluation(success=False, stage=res[0], reason=res[1], push_distance=D, **ev)
        out = Evaluation(success=True, push_distance=D, moved=self._moved, **ev)
        out.predicted = self._last_motion if keep_motion else {}
        return out

    def _check(self, planner: str, X_h: np.ndarray, gap: np.ndarray, X_Wh0: np.ndarray, D: float,
               pushed: bool, keep: bool) -> tuple[str, str] | None:
        """Steps 3-5 at push distance D; None if the grasp passes, else (stage, reason)."""
        n, S = X_h.shape[:2]
        # 3. the hand's sweep against immovable geometry (in h0)
        if len(self.boxes):
            hit = self._hand_hits(X_Wh0, D)
            if hit is not None:
                u = np.array([math.cos(X_Wh0[2]), math.sin(X_Wh0[2])])
                b = self.box_names.index(hit)
                if float((self.box_pose[b, :2] - self.samples[0, 0, :2]) @ u) > 0:
                    return "hand_immovable", f"no room behind the target: the hand would penetrate {hit}"
                return "hand_immovable", f"the hand penetrates the immovable obstacle {hit}"
        touched = (gap < D).any(axis=1)
        others = [i for i in range(1, n) if touched[i]]
        moving = ([0] if pushed else []) + others
        if others and planner in ("push", "static"):
            what = "static grasp" if planner == "static" else "push-grasp may move only the target"
            return "touch", f"{what}: the hand touches {self.names[others[0]]}"
        for i in others:
            if not self.movable[i]:
                return "touch", f"the hand pushes {self.names[i]}, which may not move"
        for i in moving:
            j = np.flatnonzero(self.contact[i])
            if j.size:
                return "start_contact", (f"objects start in contact: {self.names[i]} and "
                                         f"{self.names[int(j[0])]} (chained pushes are not predicted)")
        # 4. predicted motions of the moving objects, at the same hand travel in every sample world
        T = max(2, math.ceil(D / CHECK_STEP) + 1)
        s = np.linspace(0.0, D, T)
        P = len(self.table.pressures)
        c, sn = math.cos(X_Wh0[2]), math.sin(X_Wh0[2])
        u = np.array([c, sn])
        m = len(moving)
        traj = np.zeros((m, P, S, T, 3))
        if m:
            mv = np.asarray(moving)
            pred = self.table.predict(np.repeat(mv, S), X_h[mv].reshape(-1, 3), s, D)
            if isinstance(pred, tuple):
                i = int(mv[pred[1] // S])
                if pred[0] == "beyond":
                    length = self.db[i].spec.length
                    return "database", f"the push of {self.names[i]} runs past its {length} m database"
                return "database", f"the hand jams on {self.names[i]}"
            th = pred.reshape(P, m, S, T, 3).transpose(1, 0, 2, 3, 4)
            traj[:] = se2.compose_unwrapped(X_Wh0, th)
        # 5. every moving object's trajectory against every other object and the immovable geometry:
        # the nominal sample world under the first pressure variant first (most rejections are
        # found there, at 1/(P S) of the cost), then every sample world and variant
        slot = {i: a for a, i in enumerate(moving)}
        blocks = [(i, j) for k, i in enumerate(moving) for j in range(n)
                  if j != i and j not in moving[:k]]
        blocks += [(i, n + b) for i in moving for b in range(len(self.boxes))]
        stages = [(slice(0, 1), slice(0, 1)), (slice(None), slice(None))]  # (variants, samples)
        for pv, sm in stages if (S > 1 or P > 1) else stages[1:]:
            found = self._collide(traj[:, pv, sm], self.samples[:, sm], slot, blocks, u)
            if found is not None:
                return found
        for a, i in enumerate(moving):
            end = traj[a, :, :, -1].reshape(-1, 3)
            if not shapely.contains_xy(self.supports[i], end[:, 0], end[:, 1]).all():
                return "support", f"{self.names[i]} would be pushed off its support"
        self._moved = tuple(self.names[i] for i in moving)
        if keep:
            self._last_motion = {self.names[i]: traj[a, :, 0] for a, i in enumerate(moving)}
        return None

    def _reach(self, X_Wh0: np.ndarray, D: float) -> tuple[str, str] | None:
        """The WAM's palm-forward workspace, in the plane: the arm's path (from ``ARM_APPROACH``
        behind the start to the end of the push) must stay within ``REACH`` of the base."""
        if self.reach is None:
            return None
        u = np.array([math.cos(X_Wh0[2]), math.sin(X_Wh0[2])])
        for p in (X_Wh0[:2] - ARM_APPROACH * u, X_Wh0[:2] + D * u):
            r = float(np.hypot(*(p - self.base)))
            if not self.reach[0] <= r <= self.reach[1]:
                return "reach", f"the palm would be {r:.2f} m from the robot's base, outside {self.reach} m"
        return None

    def _collide(self, traj: np.ndarray, samples: np.ndarray, slot: dict[int, int],
                 blocks: list[tuple[int, int]], u: np.ndarray) -> tuple[str, str] | None:
        """Pair tests of ``blocks`` (moving object, other object or n + box) in W: moving objects
        along traj (m, P, S, T, 3) (row slot[i]), the others at their samples (n, S, 3); the first
        hit as (stage, reason)."""
        if not blocks:
            return None
        n = len(self.objects)
        _, P, S, T, _ = traj.shape
        R0 = P * S * T

        # block-level broad phase: axis-aligned boxes of the positions over all rows, grown by the
        # bounding radii (O(1) per block), before any per-row work
        nb = len(self.boxes)
        lo = np.empty((n + nb, 2))
        hi = np.empty_like(lo)
        lo[:n], hi[:n] = samples[..., :2].min(axis=1), samples[..., :2].max(axis=1)
        for j, a in slot.items():
            xy = traj[a, ..., :2].reshape(-1, 2)
            lo[j], hi[j] = xy.min(axis=0), xy.max(axis=0)
        lo[n:] = hi[n:] = self.box_pose[:, :2]
        bound = self.geometry.bound
        blocks = [(a, b) for a, b in blocks
                  if np.maximum(lo[a] - hi[b], lo[b] - hi[a]).max() <= bound[a] + bound[b] + COLLISION_PAD]
        if not blocks:
            return None
        # every object's and box's poses on the same rows (P, S, T), then one gather per side
        rows = np.empty((n + nb, P, S, T, 3))
        rows[:n] = samples[:, None, :, None, :]
        rows[n:] = self.box_pose[:, None, None, None, :]
        for j, a in slot.items():
            rows[j] = traj[a]
        rows = rows.reshape(n + nb, R0, 3)
        ia = np.array([a for a, _ in blocks])
        ib = np.array([b for _, b in blocks])
        Xa, Xb = rows[ia].reshape(-1, 3), rows[ib].reshape(-1, 3)
        ia, ib = np.repeat(ia, R0), np.repeat(ib, R0)
        hit = self.geometry.hits(ia, Xa, ib, Xb, COLLISION_PAD).reshape(len(blocks), R0)
        if not hit.any():
            return None
        k = int(np.argmax(hit.any(axis=1)))
        i, j = blocks[k]
        other = self.names[j] if j < n else self.box_names[j - n]
        p_other = self.samples[j, 0] if j < n else self.box_pose[j - n]
        return "collision", self._collision_reason(i, other, hit[k], P, S, T, p_other, u)

    def _collision_reason(self, i: int, other: str, hit: np.ndarray, P: int, S: int, T: int,
                          p_other: np.ndarray, u: np.ndarray) -> str:
        p, k, _ = np.unravel_index(int(np.argmax(hit)), (P, S, T))
        ahead = float((np.asarray(p_other)[:2] - self.samples[0, 0, :2]) @ u) > 0
        pressure = self.db[i].pressures[min(p, len(self.db[i].pressures) - 1)]
        if i == 0 and ahead:
            return (f"no room behind the target: its predicted motion hits {other} "
                    f"({pressure} pressure, sample {k})")
        return f"predicted motion of {self.names[i]} hits {other} ({pressure} pressure, sample {k})"

    def _hand_hits(self, X_Wh0: np.ndarray, D: float) -> str | None:
        """Name of the first immovable box the hand's sweep over [-APPROACH, D] from X_Wh0 overlaps
        (the hand comes in from behind its start pose along the same line)."""
        V = self.hand - np.array([APPROACH, 0.0])
        D = D + APPROACH
        H = se2.transform_points(X_Wh0, V)
        nb, nh = len(self.box_vertices), len(H)
        A = np.repeat(H, nb, axis=0)
        B = np.tile(self.box_vertices, (nh, 1, 1))
        hit = convex_overlap(A, B, 0.0, sweep=D * np.array([math.cos(X_Wh0[2]), math.sin(X_Wh0[2])]))
        if not hit.any():
            return None
        return self.box_names[int(np.argmax(hit)) % nb]

    # --- the arm ----------------------------------------------------------------------------------
    @property
    def arm(self):
        if self._arm is None:
            self._arm = RobotPlanningModel(self.world, self.preshape)
            plant = self._arm.plant
            robot = [*plant.GetBodyIndices(self._arm.robot.arm), *plant.GetBodyIndices(self._arm.robot.hand)]
            self._robot_bodies = {plant.get_body(b).name() for b in robot}
        return self._arm

    def arm_check(self, ev: Evaluation) -> ArmCheck:
        """IK along the straight hand path, from ``ARM_APPROACH`` behind the start pose through the
        push (:func:`~drake_push.planning.arm_check.push_path`), and arm collision checks in Drake at
        the waypoints and between them (:func:`~drake_push.planning.arm_check.first_collision`). The
        objects the hand moves (and the target) are left out of the collision check: the hand is
        meant to touch them."""
        z = self.objects[0].z + self.push_height
        u = np.array([math.cos(ev.X_Wh_start[2]), math.sin(ev.X_Wh_start[2])])
        X_Wh_pre = np.array([*(ev.X_Wh_start[:2] - ARM_APPROACH * u), ev.X_Wh_start[2]])
        model = self.arm
        path = push_path(model, X_Wh_pre, ARM_APPROACH + ev.push_distance, z, IK_STEP, max_joint_step=0.6)
        if not path.success:
            return ArmCheck.failed("ik", f"IK: {path.reason}")
        hit = first_collision(model, path.q, self._robot_bodies, {self.target, *ev.moved})
        if hit is not None:
            return ArmCheck.failed("arm_collision", f"arm collision ({hit[0]}-{hit[1]})")
        return ArmCheck(success=True, X_WH=path.X_WH, q=path.q)


# --- planners -------------------------------------------------------------------------------------

def plan(scene: ClutterScene, planner: str = "clutter", with_arm: bool = True,
         max_arm_tries: int = MAX_ARM_TRIES, keep_motion: bool = True) -> ClutterGrasp:
    """The first candidate (in order of preference) that ``planner`` accepts and the arm can execute."""
    start = time.perf_counter()
    n = tries = 0
    first_reason: dict[str, int] = {}
    deepest = (-1, "")
    for direction, offset in scene.candidates():
        n += 1
        ev = scene.evaluate(planner, direction, offset, keep_motion=keep_motion)
        if not ev.success:
            first_reason[ev.stage] = first_reason.get(ev.stage, 0) + 1
            depth = STAGES.index(ev.stage)
            if depth > deepest[0]:
                deepest = (depth, ev.reason)
            continue
        if not with_arm:
            return ClutterGrasp(planner=planner, success=True, evaluation=ev, evaluations=n,
                                timings={"total": time.perf_counter() - start})
        if tries >= max_arm_tries:
            break
        tries += 1
        arm = scene.arm_check(ev)
        if arm.success:
            return ClutterGrasp(planner=planner, success=True, evaluation=ev, X_WH=arm.X_WH, q_arm=arm.q,
                                evaluations=n, arm_tries=tries,
                                timings={"total": time.perf_counter() - start})
        first_reason[arm.stage] = first_reason.get(arm.stage, 0) + 1
        if STAGES.index(arm.stage) > deepest[0]:
            deepest = (STAGES.index(arm.stage), arm.reason)
    counts = ", ".join(f"{k}: {v}" for k, v in sorted(first_reason.items()))
    why = f"no {planner} grasp; deepest failure: {deepest[1]} (rejections {counts})" if n else "no candidates"
    return ClutterGrasp(planner=planner, success=False, reason=why, evaluations=n, arm_tries=tries,
                        timings={"total": time.perf_counter() - start})
