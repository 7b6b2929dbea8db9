"""GoTo (thesis ch. 4): collision-free arm motion between two configurations.

A bidirectional RRT (OMPL's ``RRTConnect``, from the ``ompl`` package on PyPI: the maintained
reference implementation of sampling-based planners, with Python bindings and wheels for
Python 3.12) in the 7-D joint space of the WAM within its joint limits, the hand held at the
planning model's preshape. Validity comes from Drake's ``SceneGraphCollisionChecker`` of a
:class:`~drake_push.plant.kinematics.RobotPlanningModel` (every object welded at its mean pose):
states with ``CheckConfigCollisionFree``, motions with ``CheckEdgeCollisionFree`` at the checker's
edge step (0.02 rad, Euclidean in joint space: :data:`EDGE_STEP`). The raw path is shortcut
(random pairs of waypoints joined where the straight joint segment is free, a seeded generator and a
fixed number of tries), so a seed gives the same path every time.

When no free path exists (``penetrate="if_blocked"``) or always (``"always"``), GoTo plans again with
the robot's collisions against the *movable* objects filtered out (only the furniture, the
obstacles, the immovable objects and the objects in ``avoid`` block it), then reports the movable
objects that the path penetrates: those whose uncertainty volume (Volume(o, U)) the path's swept
volume (Volume(robot, tau)) overlaps, both from :mod:`drake_push.planning.volumes`. Those are the
objects a rearrangement planner must move first. Every result, free or not, carries the penetrated
set (a free path may still sweep through pose samples away from an object's mean pose).

Budget: wall-clock seconds (``time_limit``) and state checks (``max_checks``, deterministic); the
first reached stops the RRT with a failure reason.

Measured cost (2-core dev machine shared with other jobs, ``table_push.yaml``, seeds 0-4): the
planner (model, checker) 0.12-0.19 s once; HOME to the hand behind the juice bottle (4.4 rad, no
straight path): RRT-Connect 0.01-0.03 s, shortcutting 0.07-0.08 s, the path's volume and
FindPenetrated 0.17 s, 0.26 s in all; HOME into the soda can through movable objects 0.12 s (0.11 s
of it the volume). A state check costs ~65 us, an edge check ~45 us per 0.02 rad step. Pass
``compute_volume=False`` where the penetrated set is not needed.

A held object (:class:`HeldObject`) moves with the hand: its parts are added to the hand's body in
the checker (``AddCollisionShapeToBody``) and to the robot's volume, and its welded copy at its old
pose is ignored.
"""

from __future__ import annotations

import dataclasses as dc
import itertools
import math
import time
from collections.abc import Callable, Iterable, Mapping

import numpy as np
import shapely
from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou
from pydrake.geometry import Box, Convex
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.planning import SceneGraphCollisionChecker

from drake_push.core.errors import InputError
from drake_push.core.robot_facts import OPEN_HAND, WAM_POSITION_LOWER, WAM_POSITION_UPPER, Preshape
from drake_push.core.world import WorldModel, place_many
from drake_push.planning.result import PlanResult
from drake_push.planning.volumes import (
    DEFAULT_VOXEL,
    Grid,
    RobotShapes,
    Volume,
    VolumeIndex,
    object_part_shapes,
    object_volumes,
)
from drake_push.plant.kinematics import RobotPlanningModel

#: The collision checker's edge step (rad, Euclidean in the arm's joint space) GoTo builds on.
EDGE_STEP = 0.02

#: The checker's geometry group of a held object's shapes.
_HELD_GROUP = "goto_held_object"

#: The checker's geometry group of the objects moved by the action a GoTo follows.
_MOVED_GROUP = "goto_moved_objects"

#: Penetration modes: ``"never"`` (a free path or a failure), ``"if_blocked"`` (free first, else
#: through movable objects), ``"always"`` (straight away through movable objects).
PENETRATE_MODES = ("never", "if_blocked", "always")

ou.setLogLevel(ou.LOG_NONE)  # OMPL's own log: the results say what went wrong


def _hull_body(name: str) -> str:
    """The name of the body holding object ``name``'s samples prism in a GoTo planner's model."""
    return f"{name}__reach_hull"


@dc.dataclass(kw_only=True)
class GoToResult(PlanResult):
    """A GoTo plan: ``path`` (n, 7) joint waypoints from start to goal (piecewise linear; empty on
    failure), ``penetrated`` the movable objects whose uncertainty volume its swept volume may
    overlap, ``through_movable`` whether it was planned with the movable objects ignored, ``volume``
    Volume(robot, tau) (None when not computed), ``raw_waypoints`` before shortcutting, ``checks``
    the state and motion checks of the RRT."""

    path: np.ndarray = dc.field(default_factory=lambda: np.zeros((0, 7)))
    penetrated: list[str] = dc.field(default_factory=list)
    through_movable: bool = False
    volume: Volume | None = None
    #: Builds ``volume`` on first use (:meth:`full_volume`): the penetrated objects are found
    #: without it (:class:`~drake_push.planning.volumes.VolumeIndex`).
    volume_fn: Callable[[], Volume] | None = dc.field(default=None, repr=False, compare=False)
    raw_waypoints: int = 0
    checks: int = 0
    #: The movable objects the path collides with at their mean poses, where the planner knows them
    #: (the minimum-constraint GoTo's search minimises this set); empty otherwise.
    collided: list[str] = dc.field(default_factory=list)

    def full_volume(self) -> Volume | None:
        """Volume(robot, tau), built now if it was left to :attr:`volume_fn`."""
        if self.volume is None and self.volume_fn is not None:
            self.volume, self.volume_fn = self.volume_fn(), None
        return self.volume

    @property
    def length(self) -> float:
        """Joint-space length of the path (rad)."""
        return float(np.sum(np.linalg.norm(np.diff(self.path, axis=0), axis=1))) if len(self.path) else 0.0


@dc.dataclass(frozen=True)
class HeldObject:
    """An object in the hand: the world object ``name`` (its type gives the shape), at ``X_HO`` (O
    the object's frame, z up from its base) in the hand frame H. While held, its welded copy at its
    old pose is ignored and its parts move with the hand: in the collision checks (shapes added to
    the hand's body in the checker) and in the path's volume."""

    name: str
    X_HO: RigidTransform


class _EdgeValidator(ob.MotionValidator):
    """OMPL motion checks through the Drake checker's edge check (its edge step)."""

    def __init__(self, si, check_edge) -> None:
        super().__init__(si)
        self._check_edge = check_edge

    def checkMotion(self, s1, s2, *last_valid) -> bool:
        return self._check_edge(_q(s1), _q(s2))


def _q(state) -> np.ndarray:
    return np.array([state[i] for i in range(7)])


class GoToPlanner:
    """GoTo for one arrangement of ``world`` (objects at their mean poses).

    Builds (once) the planning model, its collision checker, the voxel grid, the robot's covering
    points and the movable objects' uncertainty volumes; :meth:`plan` then answers GoTo queries.
    ``model`` may be passed to share one (its checker's edge step must be :data:`EDGE_STEP`).
    """

    def __init__(self, world: WorldModel, preshape: Preshape = OPEN_HAND, *, h: float = DEFAULT_VOXEL,
                 model: RobotPlanningModel | None = None, grid: Grid | None = None,
                 reach_samples: Mapping[str, np.ndarray] | None = None) -> None:
        self.world = world
        # The prism over each object's samples that a GoTo's end must clear (``reached``), built into
        # the model as a body of its own when the samples are known now: switching it on is then a
        # filter change, not a shape added to (and removed from) every checker context (~14 ms).
        self._reach_samples = {n: np.atleast_2d(np.asarray(p, dtype=float))
                               for n, p in (reach_samples or {}).items()}
        for name in self._reach_samples:
            if name not in world.objects or not world.objects[name].movable:
                raise InputError(f"GoTo: no movable object named {name!r} to reach")
        if model is None:
            hulls = {_hull_body(n): self._samples_hull(n, p) for n, p in self._reach_samples.items()}
            model = RobotPlanningModel(world, preshape, extra_shapes=hulls)
        elif self._reach_samples:
            raise InputError("GoTo: reach_samples need the planner's own model")
        self._model = model
        self._checker = model.checker
        if abs(self._checker.edge_step_size() - EDGE_STEP) > 1e-12:
            raise InputError(f"GoTo: the checker's edge step is {self._checker.edge_step_size()}, "
                             f"expected {EDGE_STEP}")
        self.grid = grid or Grid.for_world(world, h)
        self._shapes: RobotShapes | None = None
        self._object_volumes: dict[str, Volume] | None = None
        self._index: VolumeIndex | None = None
        plant = self._model.plant
        self._robot_bodies = [plant.get_body(i) for inst in (self._model.robot.arm, self._model.robot.hand)
                              for i in plant.GetBodyIndices(inst)]
        self._robot_rows = [int(b.index()) for b in self._robot_bodies]
        self._object_bodies = {name: plant.GetBodyByName(name) for name, o in world.objects.items()
                               if o.movable}
        self._hull_bodies = {n: plant.GetBodyByName(_hull_body(n)) for n in self._reach_samples}
        nominal = self._checker.GetFilteredCollisionMatrix().copy()
        for body in self._hull_bodies.values():  # off until a query reaches its object
            nominal[self._robot_rows, int(body.index())] = 1
            nominal[int(body.index()), self._robot_rows] = 1
        self._nominal_filter = nominal
        self._checks = 0
        self.last_shortcut_s = 0.0
        self._always_ignored: tuple[str, ...] = ()  # the held object's welded copy
        self._reached_hulls: tuple[str, ...] = ()  # prebuilt prisms switched on
        self._added_shapes = False  # shapes added to the checker since the last _detach
        self._current_ignored: tuple[frozenset[str], frozenset[str]] | None = None
        self._set_ignored(())

    # the model and its checker, as others see them: with the nominal filters (the planner's own
    # queries leave the filters as they last set them, and set what they need first: in a burst of
    # queries about one reached object, one update instead of two per query, ~2.5 ms each)
    @property
    def model(self) -> RobotPlanningModel:
        """The planning model (its checker with the nominal filters)."""
        self._set_ignored(())
        return self._model

    @property
    def checker(self) -> SceneGraphCollisionChecker:
        """The model's ``SceneGraphCollisionChecker``, with the nominal filters."""
        self._set_ignored(())
        return self._checker

    # volumes, built on first use
    @property
    def shapes(self) -> RobotShapes:
        if self._shapes is None:
            self._shapes = RobotShapes(self._model, self.grid.h)
        return self._shapes

    @property
    def object_volumes(self) -> dict[str, Volume]:
        """Movable object name -> its uncertainty volume Volume(o, U)."""
        if self._object_volumes is None:
            self._object_volumes = object_volumes(self.world, self.grid)
        return self._object_volumes

    @property
    def index(self) -> VolumeIndex:
        """FindPenetrated against :attr:`object_volumes`, without building a path's volume."""
        if self._index is None:
            self._index = VolumeIndex(self.grid, self.object_volumes)
        return self._index

    def held_shapes(self, held: HeldObject | None = None) -> RobotShapes:
        """The robot's covering points, with the held object (if any) moving with the hand."""
        if held is None:
            return self.shapes
        return self.shapes.with_held(self.world.object(held.name).type, self._X_PO(held))

    def path_volume(self, path: np.ndarray, held: HeldObject | None = None) -> Volume:
        """Volume(robot, tau) of a joint path, at the checker's edge resolution (with the held
        object, if any, moving with the hand)."""
        return self.held_shapes(held).volume(path, self.grid)

    def _X_PO(self, held: HeldObject) -> np.ndarray:
        """X_PO (4 x 4): the held object's frame in the body P of the hand frame."""
        X_PH = self._model.robot.hand_frame.GetFixedPoseInBodyFrame()
        return (X_PH @ held.X_HO).GetAsMatrix4()

    def _attach(self, held: HeldObject | None) -> None:
        """Adds the held object's parts to the hand's body in the checker; its welded copy is
        ignored from now until :meth:`_detach`."""
        if held is None:
            return
        if held.name not in self._object_bodies:
            raise InputError(f"GoTo: no movable object named {held.name!r} to hold")
        body = self._model.robot.hand_frame.body()
        X_PO = self._X_PO(held)
        for shape, X_OG in object_part_shapes(self.world.object(held.name).type):
            self._checker.AddCollisionShapeToBody(_HELD_GROUP, body, shape, RigidTransform(X_PO @ X_OG))
        self._added_shapes = True
        self._always_ignored = (held.name,)

    def _place_moved(self, moved: Mapping[str, np.ndarray] | None) -> None:
        """Objects an action has just moved: each welded copy at its old pose is ignored and a box
        covering the object at every one of its new planar poses (n, 3) (the bounding box of its
        outline over them, in the frame of their mean yaw; its height) is added to the world in the
        checker."""
        if not moved:
            return
        world_body = self._model.plant.world_body()
        for name, poses in moved.items():
            if name not in self._object_bodies:
                raise InputError(f"GoTo: no movable object named {name!r} moved")
            o = self.world.object(name)
            outline = np.asarray(o.type.section().convex_hull.exterior.coords)[:-1]
            poses = np.atleast_2d(np.asarray(poses, dtype=float))
            # the outline at every pose, boxed in the frame of the poses' mean yaw (tighter than W's)
            mean_yaw = float(np.arctan2(np.sin(poses[:, 2]).mean(), np.cos(poses[:, 2]).mean()))
            rel = poses[:, 2] - mean_yaw
            c, s = np.cos(rel), np.sin(rel)
            cm, sm = np.cos(-mean_yaw), np.sin(-mean_yaw)
            px = cm * poses[:, 0] - sm * poses[:, 1]
            py = sm * poses[:, 0] + cm * poses[:, 1]
            x = c[:, None] * outline[:, 0] - s[:, None] * outline[:, 1] + px[:, None]
            y = s[:, None] * outline[:, 0] + c[:, None] * outline[:, 1] + py[:, None]
            lo, hi = np.array([x.min(), y.min()]), np.array([x.max(), y.max()])
            mid = 0.5 * (lo + hi)
            centre = [math.cos(mean_yaw) * mid[0] - math.sin(mean_yaw) * mid[1],
                      math.sin(mean_yaw) * mid[0] + math.cos(mean_yaw) * mid[1], o.z + 0.5 * o.type.height]
            X_WG = RigidTransform(RotationMatrix.MakeZRotation(mean_yaw), centre)
            box = Box(*(hi - lo), o.type.height)
            self._checker.AddCollisionShapeToBody(_MOVED_GROUP, world_body, box, X_WG)
            self._added_shapes = True
        self._always_ignored = (*self._always_ignored, *moved)

    def _place_reached(self, reached: Mapping[str, np.ndarray] | None) -> None:
        """Objects the path's end reaches (the next action works on them): each welded copy at its
        mean pose is ignored and the prism over the convex hull of its outline at every one of its
        planar pose samples (n, 3) becomes an obstacle, so that the path comes to the action's start
        around wherever the object may be, not only around its mean pose (the hand that descends
        beside a bottle's mean pose may land on the bottle where it really is). The prism of the
        samples given at construction (``reach_samples``) is prebuilt; others are added now."""
        if not reached:
            return
        world_body = self._model.plant.world_body()
        for name, poses in reached.items():
            if name not in self._object_bodies:
                raise InputError(f"GoTo: no movable object named {name!r} to reach")
            poses = np.atleast_2d(np.asarray(poses, dtype=float))
            known = self._reach_samples.get(name)
            if known is not None and known.shape == poses.shape and np.array_equal(known, poses):
                self._reached_hulls = (*self._reached_hulls, name)
            else:
                shape = self._samples_hull(name, poses)
                self._checker.AddCollisionShapeToBody(_MOVED_GROUP, world_body, shape, RigidTransform())
                self._added_shapes = True
        self._always_ignored = (*self._always_ignored, *reached)

    def _samples_hull(self, name: str, poses: np.ndarray) -> Convex:
        """The prism (in W) over the convex hull of object ``name``'s outline at the planar poses."""
        o = self.world.object(name)
        hull = shapely.MultiPoint(np.vstack([np.asarray(p.exterior.coords) for p in
                                             place_many(o.type.section(), np.atleast_2d(poses))])
                                  ).convex_hull
        xy = np.asarray(hull.exterior.coords)[:-1]
        points = np.vstack([np.column_stack([xy, np.full(len(xy), z)]) for z in (o.z, o.z + o.type.height)])
        return Convex(np.asfortranarray(points.T), f"{name}_samples_hull")

    def _detach(self) -> None:
        """Ends a query's held, moved and reached objects (the filters stay until the next query or
        a look at :attr:`model` or :attr:`checker`)."""
        if self._added_shapes:
            self._checker.RemoveAllAddedCollisionShapes(_HELD_GROUP)
            self._checker.RemoveAllAddedCollisionShapes(_MOVED_GROUP)
            self._added_shapes = False
        self._always_ignored = ()
        self._reached_hulls = ()

    # validity
    def _set_ignored(self, ignored: Iterable[str]) -> None:
        """Filters the robot's collisions with the named movable objects and the held, moved and
        reached ones (and no others), and switches on the prebuilt prisms of the reached objects.
        The planner owns its checker's filters: it remembers the state it last applied."""
        names = frozenset({*ignored, *self._always_ignored})
        key = (names, frozenset(self._reached_hulls))
        if key == self._current_ignored:
            return
        matrix = self._nominal_filter.copy()
        robot = self._robot_rows
        for name in names:
            j = int(self._object_bodies[name].index())
            matrix[robot, j] = 1
            matrix[j, robot] = 1
        for name in self._reached_hulls:
            j = int(self._hull_bodies[name].index())
            matrix[robot, j] = 0
            matrix[j, robot] = 0
        self._checker.SetCollisionFilterMatrix(matrix)  # one update (not one per body pair)
        self._current_ignored = key

    def _state_free(self, q: np.ndarray) -> bool:
        self._checks += 1
        return bool(self._checker.CheckConfigCollisionFree(self._model.full_q(q)))

    def _edge_free(self, qa: np.ndarray, qb: np.ndarray) -> bool:
        self._checks += 1
        return bool(self._checker.CheckEdgeCollisionFree(self._model.full_q(qa), self._model.full_q(qb)))

    def path_free(self, path: np.ndarray, ignored: Iterable[str] = (),
                  held: HeldObject | None = None) -> bool:
        """Whether the piecewise-linear joint path is free at the checker's edge step, the robot's
        collisions with the ``ignored`` movable objects filtered (and ``held`` in the hand)."""
        self._attach(held)
        self._set_ignored(ignored)
        try:
            path = np.atleast_2d(path)
            if len(path) == 1:
                return self._state_free(path[0])
            return all(self._edge_free(a, b) for a, b in itertools.pairwise(path))
        finally:
            self._detach()

    def config_free(self, q: np.ndarray, reached: Mapping[str, np.ndarray] | None = None) -> bool:
        """Whether configuration ``q`` (7) in the GoTo's preshape is free of the immovable world
        and of the ``reached`` objects wherever their samples may put them (as in :meth:`plan`):
        where a GoTo may end next to them. The other movable objects are not checked (a GoTo may
        go through them; they are then moved first)."""
        self._place_reached(reached)
        try:
            self._set_ignored(self._object_bodies)
            return self._state_free(np.asarray(q, dtype=float))
        finally:
            self._detach()

    # planning
    def checked_query(self, q_start, q_goal, avoid, who: str) -> tuple[np.ndarray, np.ndarray, list[str]]:
        """A query's start and goal as 7-vectors and its avoid list, or an InputError naming ``who``."""
        avoid = list(avoid)
        for name in avoid:
            if name not in self._object_bodies:
                raise InputError(f"{who}: no movable object named {name!r} to avoid")
        q_start, q_goal = (np.asarray(q, dtype=float).reshape(-1) for q in (q_start, q_goal))
        if q_start.shape != (7,) or q_goal.shape != (7,) or not np.all(np.isfinite([*q_start, *q_goal])):
            raise InputError(f"{who}: start and goal must be 7 finite joint angles")
        return q_start, q_goal, avoid

    def plan(self, q_start, q_goal, *, seed: int = 0, time_limit: float = 2.0,
             max_checks: int = 20_000, penetrate: str = "if_blocked", avoid: Iterable[str] = (),
             shortcut_tries: int = 30, rrt_range: float = 1.0, compute_volume: bool = True,
             held: HeldObject | None = None, near: Iterable[str] = (),
             moved: Mapping[str, np.ndarray] | None = None,
             reached: Mapping[str, np.ndarray] | None = None) -> GoToResult:
        """A joint path from ``q_start`` to ``q_goal`` (7 each).

        ``penetrate``: one of :data:`PENETRATE_MODES`. ``avoid``: movable objects that stay obstacles
        even when penetrating, and whose uncertainty volume the path may not overlap. ``seed`` seeds
        OMPL's generator and the shortcutting. ``time_limit`` (s) and ``max_checks`` bound each RRT
        run (with ``"if_blocked"``, the free attempt and the penetrating one each).
        ``rrt_range``: RRT-Connect's extension step (rad). ``held``: an object in the hand (it moves
        with the hand, is never reported penetrated, and may not be in ``avoid``). ``near``: avoided
        objects whose uncertainty volume the path's volume may overlap (they stay obstacles of the
        collision checks): the start of the next action, which this path reaches, is beside its object.
        ``moved``: objects an action has just moved, name -> their new planar pose samples (n, 3):
        obstacles there (a bounding box), not at their old poses. ``reached``: objects the next
        action works on, name -> their planar pose samples (n, 3): obstacles wherever they may be
        (the convex hull of their outlines at the samples), and ``near`` (their volumes may touch
        the path's, which ends beside them).
        """
        t0 = time.perf_counter()
        if penetrate not in PENETRATE_MODES:
            raise InputError(f"GoTo: penetrate must be one of {PENETRATE_MODES}, not {penetrate!r}")
        q_start, q_goal, avoid = self.checked_query(q_start, q_goal, avoid, "GoTo")
        for label, q in (("start", q_start), ("goal", q_goal)):
            if np.any(q < WAM_POSITION_LOWER - 1e-9) or np.any(q > WAM_POSITION_UPPER + 1e-9):
                return self._failure(t0, f"{label} configuration outside the joint limits")

        if held is not None and held.name in avoid:
            raise InputError(f"GoTo: the held object {held.name!r} cannot be avoided")
        self._attach(held)
        try:
            self._place_moved(moved)
            self._place_reached(reached)
            return self._plan(t0, q_start, q_goal, seed, time_limit, max_checks, penetrate, avoid,
                              shortcut_tries, rrt_range, compute_volume, held,
                              frozenset({*near, *(reached or {})}))
        finally:
            self._detach()

    def _plan(self, t0, q_start, q_goal, seed, time_limit, max_checks, penetrate, avoid, shortcut_tries,
              rrt_range, compute_volume, held, near=frozenset()) -> GoToResult:
        timings: dict[str, float] = {}
        attempts = [()] if penetrate == "never" else []
        if penetrate == "if_blocked":
            attempts.append(())
        if penetrate != "never":
            attempts.append(tuple(n for n in self._object_bodies if n not in avoid and n not in
                                  self._always_ignored))
        reasons = []
        for ignored in attempts:
            label = "through movable" if ignored else "free"
            ts = time.perf_counter()
            path, raw, checks, reason = self._rrt(q_start, q_goal, ignored, seed, time_limit, max_checks,
                                                  shortcut_tries, rrt_range)
            timings[f"rrt {label}"] = time.perf_counter() - ts
            if path is not None and raw > 2:  # shortcutting ran: its own entry
                timings[f"rrt {label}"] -= self.last_shortcut_s
                timings["shortcut"] = self.last_shortcut_s
            if path is None:
                reasons.append(f"{label}: {reason}")
                continue
            result = GoToResult(success=True, planner="goto", path=path, through_movable=bool(ignored),
                                raw_waypoints=raw, checks=checks, timings=timings)
            if compute_volume:
                self.add_volume(result, avoid, near, held)
            timings["total"] = time.perf_counter() - t0
            return result
        return self._failure(t0, "; ".join(reasons), timings)

    def add_volume(self, result: GoToResult, avoid: Iterable[str], near: Iterable[str] = (),
                   held: HeldObject | None = None) -> None:
        """Sets ``result``'s Volume(robot, tau) and penetrated objects (its ``timings["volume"]``);
        fails it when the volume overlaps an avoided object that is not ``near``."""
        tv = time.perf_counter()
        shapes, path = self.held_shapes(held), result.path
        result.volume_fn = lambda: shapes.volume(path, self.grid)
        result.penetrated = self.index.penetrated(shapes, path, exclude=[held.name] if held else [])
        result.timings["volume"] = time.perf_counter() - tv
        avoid, near = set(avoid), set(near)
        hit = [n for n in result.penetrated if n in avoid and n not in near]
        if hit:
            result.success = False
            result.reason = f"the path's volume overlaps avoided object(s) {', '.join(hit)}"

    def _failure(self, t0: float, reason: str, timings: dict[str, float] | None = None) -> GoToResult:
        timings = dict(timings or {})
        timings["total"] = time.perf_counter() - t0
        return GoToResult(success=False, reason=reason, planner="goto", timings=timings)

    def _rrt(self, q_start, q_goal, ignored, seed, time_limit, max_checks, shortcut_tries, rrt_range):
        """(path, raw waypoints, checks, None) or (None, 0, checks, reason)."""
        self._set_ignored(ignored)
        self._checks = 0
        for label, q in (("start", q_start), ("goal", q_goal)):
            if not self._state_free(q):
                bodies = self._model.colliding_bodies(q) or "a held, moved or reached object"
                return None, 0, self._checks, f"{label} configuration in collision ({bodies})"
        if self._edge_free(q_start, q_goal):
            return np.array([q_start, q_goal]), 2, self._checks, None
        ou.RNG.setSeed(int(seed) + 1)  # OMPL's seed (0 is not allowed); its samplers draw from it
        space = ob.RealVectorStateSpace(7)
        bounds = ob.RealVectorBounds(7)
        for i in range(7):
            bounds.setLow(i, float(WAM_POSITION_LOWER[i]))
            bounds.setHigh(i, float(WAM_POSITION_UPPER[i]))
        space.setBounds(bounds)
        setup = og.SimpleSetup(space)
        setup.setStateValidityChecker(lambda s: self._state_free(_q(s)))
        si = setup.getSpaceInformation()
        validator = _EdgeValidator(si, self._edge_free)
        si.setMotionValidator(validator)
        start, goal = space.allocState(), space.allocState()
        for i in range(7):
            start[i], goal[i] = float(q_start[i]), float(q_goal[i])
        setup.setStartAndGoalStates(start, goal)
        planner = og.RRTConnect(si)
        planner.setRange(float(rrt_range))
        setup.setPlanner(planner)
        t_end = time.perf_counter() + time_limit
        ptc = ob.PlannerTerminationCondition(
            lambda: self._checks >= max_checks or time.perf_counter() >= t_end)
        status = setup.solve(ptc)
        if status.getStatus() != ob.PlannerStatus.EXACT_SOLUTION:
            why = (f"RRT-Connect budget exhausted ({self._checks} checks, limit {max_checks})"
                   if self._checks >= max_checks else
                   f"RRT-Connect found no path in {time_limit:.2f} s ({self._checks} checks)")
            return None, 0, self._checks, why
        sol = setup.getSolutionPath()
        raw = np.array([_q(sol.getState(k)) for k in range(sol.getStateCount())])
        raw[0], raw[-1] = q_start, q_goal
        checks = self._checks
        ts = time.perf_counter()
        path = shortcut(raw, self._edge_free, np.random.default_rng(seed), shortcut_tries)
        self.last_shortcut_s = time.perf_counter() - ts
        return path, len(raw), checks, None


def shortcut(path: np.ndarray, edge_free, rng: np.random.Generator, tries: int = 30) -> np.ndarray:
    """Shortens a joint path: first drops every waypoint that the straight segment between its
    neighbours makes redundant (greedy, from the start), then ``tries`` times joins two random
    points on the path (on segments, not only waypoints) where ``edge_free(qa, qb)`` holds, then
    drops the waypoints made redundant. Each new segment is checked, so a free path stays free."""
    path = np.asarray(path, dtype=float)
    out = [path[0]]
    i = 0
    while i < len(path) - 1:
        j = len(path) - 1
        while j > i + 1 and not edge_free(path[i], path[j]):
            j -= 1
        out.append(path[j])
        i = j
    path = np.array(out)
    for _ in range(tries):
        if len(path) < 3:
            break
        seg = np.sort(rng.choice(len(path) - 1, size=2, replace=True))
        if seg[1] - seg[0] < 1:
            continue
        ta, tb = rng.uniform(size=2)
        qa = path[seg[0]] + ta * (path[seg[0] + 1] - path[seg[0]])
        qb = path[seg[1]] + tb * (path[seg[1] + 1] - path[seg[1]])
        if edge_free(qa, qb):
            path = np.concatenate([path[:seg[0] + 1], [qa, qb], path[seg[1] + 1:]])
    return _reduce_vertices(_drop_duplicates(path), edge_free)


def _reduce_vertices(path: np.ndarray, edge_free) -> np.ndarray:
    """Drops each interior waypoint whose neighbours see each other (one pass)."""
    out = [path[0]]
    for i in range(1, len(path) - 1):
        if not edge_free(out[-1], path[i + 1]):
            out.append(path[i])
    out.append(path[-1])
    return np.array(out)


def _drop_duplicates(path: np.ndarray, tol: float = 1e-9) -> np.ndarray:
    keep = np.concatenate([[True], np.linalg.norm(np.diff(path, axis=0), axis=1) > tol])
    return path[keep]
