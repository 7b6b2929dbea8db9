"""What rearrangement planning in one scene precomputes and shares: the scene's fixed facts.

Plans are monotone and every action is planned in the *initial* arrangement: an object moved by an
action executed earlier ends outside the NGR, which holds the volume of every action executed
later, and the objects of those later actions stay put until then (they are in ``avoid``). So one
arrangement serves the whole search: one voxel grid, one uncertainty volume per movable object
(from samples fixed by the seed), one GoTo planner (its checker has every object welded at its
mean pose and filters the movable ones when a path may go through them; and the prism over each
movable object's samples, switched on where a GoTo ends at that object), and arm models without
the movable objects for the actions' IK (an action may sweep through movable objects; the volumes
then say which).

The grid covers the region of interest, not the arm's reach: every support of the scene (the
objects stand on them and only there can they be placed) up to its clearance, plus a margin. Object
volumes never leave it; the robot's volume does, and its points outside are only counted
(:attr:`Volume.outside`), which is conservative for every test made here (FindPenetrated and the
NGR test of a placement intersect a robot or NGR volume with an object volume, inside the grid).
"""

from __future__ import annotations

import collections
import dataclasses as dc
import time
from collections.abc import Iterable

import numpy as np
import shapely
from shapely.geometry.base import BaseGeometry

from drake_push.capture.region import PUSH_HEIGHT
from drake_push.core.errors import InputError
from drake_push.core.robot_facts import PUSH_PRESHAPE, WAM_HOME, Preshape
from drake_push.core.uncertainty import object_samples
from drake_push.core.world import WorldModel, place_many
from drake_push.mechanics.pusher import Pusher
from drake_push.mechanics.simulate import simulate_push, straight_path
from drake_push.planning.arm_check import WristReach
from drake_push.planning.goto import GoToPlanner
from drake_push.planning.goto_mcr import MinConstraintGoTo
from drake_push.planning.push_grasp import PRESHAPE_PROXIMALS, GraspPlanner
from drake_push.planning.rearrangement.action import MIN_RETREAT, headroom, retreat_height
from drake_push.planning.volumes import (
    DEFAULT_VOXEL,
    ColumnCover,
    Grid,
    RobotShapes,
    Volume,
    VolumeIndex,
    object_columns,
    object_volume,
    union,
)
from drake_push.plant.hand import hand_footprint
from drake_push.plant.kinematics import IK_MAJOR_ITERATIONS, RobotPlanningModel

#: The hand's preshape while sweeping: the fingers flexed so their outer side is one long flat side.
SWEEP_PRESHAPE = Preshape(0.0, 1.0)

#: The hand's preshape during GoTos: the same compact one (open fingers reach 15 cm further and
#: hit what an action's start stands beside).
GOTO_PRESHAPE = SWEEP_PRESHAPE

#: A GoTo's deterministic budget (state and motion checks; the same plan on a loaded machine) and a
#: wall-clock guard (s) far above what that budget takes.
GOTO_CHECKS = 8000
GOTO_TIME_GUARD = 10.0

#: IK restarts per waypoint of the actions' straight hand paths (a path that needs more is rarely
#: continuous; failing fast keeps the search's time for other candidates).
IK_RESTARTS = 2

#: The shortest straight descent (m) onto an action's start.
MIN_APPROACH_LIFT = 0.12

#: Margin (m) of the region of interest around the supports.
ROI_MARGIN = 0.10

#: Height (m) above a support the region of interest covers at most (above that no object stands
#: and none is placed; the arm's volume there is only counted).
ROI_HEIGHT = 0.45


@dc.dataclass
class Budget:
    """A planning budget: wall-clock seconds and Reconfigure nodes; the first reached stops the search."""

    seconds: float = 10.0
    nodes: int = 200
    t0: float = dc.field(default_factory=time.perf_counter)
    used_nodes: int = 0

    def exhausted(self) -> str | None:
        if time.perf_counter() - self.t0 > self.seconds:
            return f"time budget of {self.seconds:g} s exhausted"
        if self.used_nodes >= self.nodes:
            return f"node budget of {self.nodes} Reconfigure calls exhausted"
        return None

    @property
    def remaining_s(self) -> float:
        return max(0.0, self.seconds - (time.perf_counter() - self.t0))


def _warm_simulator(world: WorldModel) -> None:
    """One tiny batched push: loads the simulator's compiled kernels (~0.8 s in a fresh process,
    once), which is setup, not the first plan's planning time."""
    movable = [o for o in world.objects.values() if o.movable]
    if not movable:
        return
    pusher = Pusher(polygons=hand_footprint(PUSH_PRESHAPE, (-PUSH_HEIGHT, 0.1)).polygons, name="warm-up")
    simulate_push(movable[0].type.footprint(), pusher, straight_path(np.zeros(3), 0.01, 0.005),
                  np.array([[0.3, 0.0, 0.0]]), max_step=0.005)


def roi_grid(world: WorldModel, h: float = DEFAULT_VOXEL) -> Grid:
    """The voxel grid over the scene's supports (see the module docstring)."""
    if not world.supports:
        raise InputError("rearrangement: the scene has no support surface to stand objects on")
    lo, hi = np.full(3, np.inf), np.full(3, -np.inf)
    for s in world.supports.values():
        x0, y0, x1, y1 = s.region_W.bounds
        top = s.z + min(s.clearance, ROI_HEIGHT)
        lo = np.minimum(lo, [x0 - ROI_MARGIN, y0 - ROI_MARGIN, s.z - 0.01])
        hi = np.maximum(hi, [x1 + ROI_MARGIN, y1 + ROI_MARGIN, top])
    for o in world.objects.values():  # objects taller than the clearance (never, in valid scenes)
        hi[2] = max(hi[2], o.z + o.type.height + 0.02)
    return Grid.around(lo, hi, h)


class RearrangementContext:
    """The shared, precomputed facts of one rearrangement problem (see the module docstring).

    ``seed`` fixes every object's uncertainty samples (the same ones for volumes, grasps and
    placements) and seeds the GoTo planners. Construction is setup (models, checker with the
    samples' prisms, volumes and their index, the robot's covering points),
    reported in :attr:`setup_s`; per-action planning time accumulates in :attr:`timings`.
    ``reuse``: a context of the same scene before objects moved (a replan after feedback): its
    robot models and covering shapes, which depend only on the fixed world, are taken over.
    ``p_leave``: the probability with which an action must take an object out of the NGR
    (thesis ch. 7, Attempt 3; 1.0, the conservative planner of ch. 4: every sample and case).
    """

    p_leave: float = 1.0

    def __init__(self, world: WorldModel, *, seed: int = 0, h: float = DEFAULT_VOXEL,
                 grasp_proximals: Iterable[float] = PRESHAPE_PROXIMALS,
                 goto_time_limit: float = GOTO_TIME_GUARD, goto_variant: str = "rrt",
                 reuse: RearrangementContext | None = None) -> None:
        t0 = time.perf_counter()
        if goto_variant not in ("rrt", "mcr"):
            raise InputError(f"rearrangement: GoTo variant must be 'rrt' or 'mcr', not {goto_variant!r}")
        self.world = world
        self.seed = int(seed)
        self.goto_variant = goto_variant
        self.goto_time_limit = float(goto_time_limit)
        self.grid = roi_grid(world, h)
        rng = np.random.default_rng(self.seed)
        self.samples: dict[str, np.ndarray] = {n: object_samples(o, rng) for n, o in world.objects.items()}
        self.movable = [n for n, o in world.objects.items() if o.movable]
        self.volumes: dict[str, Volume] = {
            n: object_volume(world.objects[n].type, self.samples[n], world.objects[n].z, self.grid)
            for n in self.movable}
        q0 = WAM_HOME if world.initial_arm_q is None else world.initial_arm_q
        self.q_home = np.asarray(q0, dtype=float)
        self.goto = GoToPlanner(world, GOTO_PRESHAPE, grid=self.grid,
                                reach_samples={n: self.samples[n] for n in self.movable})
        self.goto._object_volumes = self.volumes  # the same samples as everything else here
        self._mcr = None
        # Arm models without the movable objects (an action may go through them; volumes tell).
        fixed = {n: o for n, o in world.objects.items() if not o.movable}
        self.fixed_world = dc.replace(world, objects=fixed)
        self._models: dict[Preshape, RobotPlanningModel] = {}
        if reuse is not None:  # a replan in the same scene (thesis ch. 7): the fixed world is the same
            self._models.update(reuse._models)
        self.grasp_proximals = tuple(grasp_proximals)
        for p in (*self.grasp_preshapes, PUSH_PRESHAPE, SWEEP_PRESHAPE):
            self.model(p)
        self._shapes: dict[Preshape, RobotShapes] = {GOTO_PRESHAPE: self.goto.shapes}
        if reuse is not None and reuse.grid.shape == self.grid.shape:
            self._shapes.update({p: v for p, v in reuse._shapes.items() if p != GOTO_PRESHAPE})
        self._grasp_planners: dict[str, GraspPlanner] = {}
        self._footprints: dict[str, object] = {}
        self._fixed: list | None = None
        self._wrist: WristReach | None = None
        #: Results the search reuses across its branches (actions that do not depend on the NGR),
        #: by the action's own key.
        self.memo: dict = {}
        for n in self.movable:  # capture regions are precomputation (cached on disk), not planning
            if world.objects[n].type.graspable:
                self.grasp_planner(n)
        _warm_simulator(world)
        self._precompute()
        self.timings: collections.Counter[str] = collections.Counter()
        self.setup_s = time.perf_counter() - t0

    def _precompute(self) -> None:
        """Builds now what every plan in the scene uses and would otherwise build on first use
        (FindPenetrated's index of the object volumes, the robot's covering points at the actions'
        preshapes, the wrist-reach test, the samples' footprints): scene setup, not the first
        plan's planning time."""
        self.index  # noqa: B018
        self.wrist  # noqa: B018
        for p in (*self.grasp_preshapes, PUSH_PRESHAPE, SWEEP_PRESHAPE):
            self.shapes(p)
        self._arm_shapes: RobotShapes = self.shapes(GOTO_PRESHAPE).arm_only()
        for n in self.movable:
            self.footprint(n)

    # shared models --------------------------------------------------------------------------
    def model(self, preshape: Preshape) -> RobotPlanningModel:
        """The arm model at ``preshape`` in the scene without its movable objects (built once; IK
        does not depend on the fingers, so any built model serves IK at any preshape).
        """
        if preshape not in self._models:
            self._models[preshape] = RobotPlanningModel(self.fixed_world, preshape,
                                                        ik_iterations=IK_MAJOR_ITERATIONS, newton_first=True)
        return self._models[preshape]

    @property
    def wrist(self) -> WristReach:
        """The exact necessary test of IK for a hand pose (the wrist centre within the elbow's
        range of the shoulder), built once."""
        if self._wrist is None:
            self._wrist = WristReach.of(self.model(PUSH_PRESHAPE))
        return self._wrist

    @property
    def grasp_preshapes(self) -> list[Preshape]:
        return [Preshape(0.0, p) for p in self.grasp_proximals]

    def shapes(self, preshape: Preshape) -> RobotShapes:
        """The robot's covering points at ``preshape`` (for Volume(robot, tau)), built once."""
        if preshape not in self._shapes:  # on the push preshape's model, its hand set to ``preshape``
            self._shapes[preshape] = RobotShapes(self.model(PUSH_PRESHAPE), self.grid.h, preshape=preshape)
        return self._shapes[preshape]

    def arm_penetrated(self, qs: np.ndarray, exclude: Iterable[str] = ()) -> list[str]:
        """FindPenetrated(Volume(arm, tau)): the movable objects (less ``exclude``) that the arm's
        links (no hand) may overlap along the joint path ``qs``."""
        return self.index.penetrated(self._arm_shapes, qs, exclude=exclude)

    @property
    def index(self) -> VolumeIndex:
        """FindPenetrated against the objects' uncertainty volumes, without building a path's volume."""
        return self.goto.index

    def planar_hits(self, shapes, z_range: tuple[float, float], exclude: Iterable[str] = ()) -> list[str]:
        """The movable objects (less ``exclude``) whose sample outlines overlap any of the planar
        ``shapes`` (shapely geometries in W, standing from ``z_range[0]`` to ``z_range[1]``): the
        exact test of the hand's and the pushed object's planar sweeps (an STR-tree query per
        object, no unions)."""
        shapes = list(shapes) if not isinstance(shapes, BaseGeometry) else [shapes]
        if not shapes:
            return []
        tree = shapely.STRtree(shapes)
        skip = set(exclude)
        out = []
        for n in self.movable:
            o = self.world.objects[n]
            if n in skip or o.z + o.type.height <= z_range[0] or o.z >= z_range[1]:
                continue
            if len(tree.query(self.footprint(n), predicate="intersects")):
                out.append(n)
        return out

    def robot_volume(self, preshape: Preshape, qs: np.ndarray) -> Volume:
        """Volume(robot, tau) of the joint path ``qs`` with the hand at ``preshape``."""
        return self.shapes(preshape).volume(qs, self.grid)

    def grasp_planner(self, obj: str) -> GraspPlanner:
        """The ch. 2 grasp planner of ``obj`` (capture regions per preshape, the shared arm models
        without the movable objects), built once."""
        if obj not in self._grasp_planners:
            self._grasp_planners[obj] = GraspPlanner(
                self.world, obj, self.grasp_proximals,
                models={p: self.model(p) for p in self.grasp_preshapes})
        return self._grasp_planners[obj]

    def footprint(self, name: str):
        """The union of the object's outline over its samples (shapely, W), built once."""
        if name not in self._footprints:
            outline = self.world.object(name).type.section()
            self._footprints[name] = shapely.union_all(place_many(outline, self.samples[name]))
        return self._footprints[name]

    @property
    def mcr(self) -> MinConstraintGoTo:
        """The minimum-constraint-removal GoTo on the shared GoTo planner (built on first use)."""
        if self._mcr is None:
            self._mcr = MinConstraintGoTo(self.goto)
        return self._mcr

    # volumes --------------------------------------------------------------------------------
    def avoid_volume(self, avoid: Iterable[str]) -> Volume:
        """avoidVol: the union of the uncertainty volumes of the ``avoid`` objects (empty if none)."""
        vols = [self.volumes[n] for n in avoid if n in self.volumes]
        return union(vols) if vols else self.grid.empty()

    def object_volume(self, name: str, samples: np.ndarray) -> Volume:
        """Volume(o, samples) of the object ``name`` on its support at the planar poses ``samples``."""
        o = self.world.object(name)
        return object_volume(o.type, np.asarray(samples, dtype=float).reshape(-1, 3), o.z, self.grid)

    def object_cover(self, name: str, samples: np.ndarray) -> ColumnCover:
        """The column cover of ``name`` at ``samples`` (what :meth:`object_volume` rasterises), for a
        test against one volume (``vol.hits(cover)``) without building a full-grid volume."""
        o = self.world.object(name)
        return object_columns(o.type, np.asarray(samples, dtype=float).reshape(-1, 3), o.z, self.grid)

    def penetrated(self, vol: Volume, exclude: Iterable[str] = ()) -> list[str]:
        """FindPenetrated(vol, obj): the movable objects (less ``exclude``) whose uncertainty volume
        ``vol`` may overlap."""
        skip = set(exclude)
        return [n for n in self.movable if n not in skip and vol.intersects(self.volumes[n])]

    def hits_fixed(self, name: str, poses: np.ndarray) -> list[str]:
        """The immovable boxes and objects (furniture boards, obstacles, ``movable: false`` objects)
        that the object ``name`` at any of the planar ``poses`` (k, 3) would overlap (footprints
        over more than touching, heights overlapping by more than a millimetre)."""
        o = self.world.object(name)
        lo, hi = o.z + 1e-3, o.z + o.type.height
        if self._fixed is None:
            shapes = [(b.name, b.footprint_W, b.z_range) for b in self.world.boxes]
            shapes += [(f.name, f.footprint_W(), f.z_range) for f in self.world.objects.values()
                       if not f.movable]
            self._fixed = shapes
        near = [(n, g) for n, g, (zl, zh) in self._fixed if zh > lo and zl < hi]
        if not near:
            return []
        outline = o.type.section()
        tree = shapely.STRtree(place_many(outline, poses))
        return [n for n, g in near if any(tree.geometries[i].intersection(g).area > 1e-6
                                          for i in tree.query(g, predicate="intersects"))]

    def approach_lifts(self, obj: str) -> tuple[float, ...]:
        """How far above its working height (the palm at the push height) the hand comes straight
        down to work on ``obj`` (and GoTos end), in the order to try: above the tallest object on
        ``obj``'s support by the retreat clearance, so that the GoTos run over the clutter (at least
        :data:`MIN_APPROACH_LIFT`, and no higher than the support's clearance allows); then, where
        the arm cannot come down that far (under a shelf), :data:`MIN_RETREAT`, the GoTo then
        reaching the start around the objects rather than over them."""
        o = self.world.object(obj)
        tallest = max(m.type.height for m in self.world.objects.values() if m.support.name == o.support.name)
        over = retreat_height(tallest, PUSH_HEIGHT)
        full = max(0.0, min(max(MIN_APPROACH_LIFT, over), headroom(PUSH_HEIGHT, o.support.clearance)))
        return (full, MIN_RETREAT) if full > MIN_RETREAT + 1e-9 else (full,)

    def memoised(self, key, fn, *args):
        """``fn(*args)``, kept in :attr:`memo` under ``key``: what does not depend on the NGR or the
        avoided objects is computed once per plan, however often the search comes back to it."""
        if key not in self.memo:
            self.memo[key] = fn(*args)
        return self.memo[key]

    def timed(self, kind: str, seconds: float) -> None:
        """Adds ``seconds`` of planning to the action kind ``kind``."""
        self.timings[kind] += float(seconds)
