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

The stages live in their own modules, shared with the static-grasp baseline
(uncertainty TSR, :mod:`drake_push.planning.static_grasp`): the scene
(:mod:`~drake_push.planning.grasp_scene`), candidates and back-off
(:mod:`~drake_push.planning.grasp_candidates`), sweeps and obstacle tests
(:mod:`~drake_push.planning.swept_hand`, :mod:`~drake_push.planning.object_sweep`), the
arm (:mod:`~drake_push.planning.arm_check`), the result (:mod:`~drake_push.planning.grasp_plan`);
the goal's predicted motion and the plans' execution in the quasi-static model in
:mod:`~drake_push.planning.prediction` and :mod:`~drake_push.planning.execution`.
"""

from __future__ import annotations

import collections
import dataclasses as dc
import math
import time

import numpy as np

from drake_push.capture.region import PUSH_HEIGHT, CaptureRegion, capture_region, grasp_region_spec
from drake_push.core.errors import InputError
from drake_push.core.robot_facts import Preshape
from drake_push.core.world import WorldModel
from drake_push.planning.arm_check import (
    ARM_CHECKS_PER_DIRECTION,
    IK_STEP,
    MAX_ARM_TRIES,
    ArmCheck,
    ArmChecks,
    WristReach,
    arm_seeds,
    check_push_arm,
    reachable,
)
from drake_push.planning.grasp_candidates import (
    N_DIRECTIONS,
    HandCandidate,
    candidate_directions,
    candidate_lines,
)
from drake_push.planning.grasp_plan import Failures, GraspPlan, found_plan
from drake_push.planning.grasp_scene import GraspScene
from drake_push.planning.object_sweep import object_sweep_boxes, pushed
from drake_push.planning.prediction import predict_motion
from drake_push.planning.swept_hand import HitLog, SweptHand, polygon_hits, record_hits
from drake_push.plant.hand import aperture, hand_footprint
from drake_push.plant.kinematics import RobotPlanningModel
from drake_push.plant.motion import checked_approach

#: Proximal flex of the candidate preshapes (apertures about 0.29, 0.24, 0.17 m).
PRESHAPE_PROXIMALS = (0.2, 0.5, 0.8, 1.0)
#: Lateral offsets of the hand's line from the goal mean (m).
OFFSETS = (0.0, 0.02, -0.02, 0.04, -0.04, 0.06, -0.06)
#: Directions whose planar stages are evaluated together (in order of preference).
DIRECTION_CHUNK = 8


class GraspPlanner:
    """Holds what planning a grasp in one world needs: capture regions per preshape,
    hand footprints, and one :class:`RobotPlanningModel` per preshape (built once;
    their construction is setup, not planning time)."""

    def __init__(self, world: WorldModel, target: str, proximals=PRESHAPE_PROXIMALS,
                 push_height: float = PUSH_HEIGHT, use_cache: bool = True, with_arm: bool = True,
                 region_d_max: float = 1.0, n_directions: int | None = None,
                 offsets: tuple[float, ...] | None = None,
                 models: dict[Preshape, RobotPlanningModel] | None = None) -> None:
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
        specs = {p: grasp_region_spec(obj.type, p, push_height, region_d_max) for p in self.preshapes}
        band = self.band = next(iter(specs.values())).band
        self.regions: dict[Preshape, CaptureRegion] = {
            p: capture_region(spec, use_cache=use_cache) for p, spec in specs.items()}
        # Contact with the object happens in its band; obstacles may meet any part of the hand.
        self.object_polygons = {p: hand_footprint(p, band).polygons for p in self.preshapes}
        self.full_polygons = {p: hand_footprint(p, (-push_height, 0.3)).polygons for p in self.preshapes}
        self.swept = {p: SweptHand(polys) for p, polys in self.full_polygons.items()}

        self.apertures = {p: aperture(p) for p in self.preshapes}
        self.models: dict[Preshape, RobotPlanningModel] = {}
        if models is not None:  # shared (e.g. rearrangement's, without the movable objects)
            missing = [p for p in self.preshapes if p not in models]
            if missing:
                raise InputError(f"grasp planner: no arm model for preshape(s) {missing}")
            self.models = {p: models[p] for p in self.preshapes}
        elif with_arm:
            others = {k: v for k, v in world.objects.items() if k != target}
            arm_world = dc.replace(world, objects=others)  # the world less the target, which the hand touches
            self.models = {p: RobotPlanningModel(arm_world, p) for p in self.preshapes}
        self.wrist = WristReach.of(next(iter(self.models.values()))) if self.models else None
        self.setup_s = time.perf_counter() - start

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
        return reachable(self.world.X_WB.translation()[:2], self.wrist, p_W, direction, distance, z)

    def arm_check(self, cand: HandCandidate, X_Wh0: np.ndarray, distance: float, scene: GraspScene,
                  step: float = IK_STEP, approach_from: np.ndarray | None = None) -> ArmCheck:
        """IK along the straight hand path and arm collision checks (:func:`check_push_arm`),
        from each of :func:`arm_seeds` until one passes; with ``approach_from`` (the arm's
        configuration now, 7 rad), also a collision-free approach from it to the push's start
        (:func:`~drake_push.plant.motion.checked_approach`; feedback bench, high clutter sigma1
        scene 6: the only arm posture at the start could not rise over a 20 cm bottle beside it, and
        the unchecked joint move there knocked the bottle over in every draw)."""
        model = self.models.get(cand.preshape)
        if model is None:
            return ArmCheck(success=True)
        z = scene.support_z + scene.push_height
        arm = check_push_arm(model, X_Wh0, distance, z, arm_seeds(self.world.X_WB.translation()[:2], X_Wh0),
                             step)
        if arm.success and approach_from is not None and checked_approach(
                model, np.asarray(approach_from, dtype=float), arm.X_WH[0], arm.q[0]) is None:
            return ArmCheck.failed("approach", "no collision-free approach from the arm's configuration "
                                               "to the push's start")
        return arm


# --- Algorithm 1 -----------------------------------------------------------------------------------------

def plan_push_grasp(planner: GraspPlanner, scene: GraspScene, max_arm_tries: int = MAX_ARM_TRIES,
                    predict: bool = False, directions: np.ndarray | None = None,
                    capture_fraction: float = 1.0, approach_from: np.ndarray | None = None) -> GraspPlan:
    """Thesis Algorithm 1 over ``planner``'s search space; see the module docstring.

    The planar stages (back-off, capture, hand and object sweeps, reach) are evaluated for
    DIRECTION_CHUNK directions at a time, all their candidates at once (:func:`planar_stages`);
    the arm stage then walks the candidates that passed them in order of preference, at
    most ARM_CHECKS_PER_DIRECTION failing per direction (neighbouring offsets and apertures
    of one direction fail the arm for the same reason). ``directions`` (rad, in order of
    preference) replaces the planner's own candidate directions. ``capture_fraction`` P in (0, 1]:
    a candidate passes the capture stage when its region holds at least P of the goal samples
    (thesis ch. 6.1: start a push that feedback will finish; 1 is the conservative Algorithm 1),
    its push distance is the longest that captures every capturable sample where its sweeps and
    reach allow it, else the shortest that captures that many (:func:`planar_stages`,
    :func:`push_distance`), and only the samples it captures count as pushed. ``approach_from``:
    the arm's configuration (7, rad) from which the hand will come; a candidate then also needs a
    collision-free approach from it (:meth:`GraspPlanner.arm_check`)."""
    if not 0.0 < capture_fraction <= 1.0:
        raise InputError(f"capture fraction must be in (0, 1], got {capture_fraction}")
    start, cpu = time.perf_counter(), time.process_time()
    fails = Failures()
    arm = ArmChecks(planner, max_arm_tries, approach_from)
    per_direction: collections.Counter[float] = collections.Counter()
    n = 0
    if directions is None:
        directions = candidate_directions(planner.world, scene.goal_samples[0], planner.n_directions)
    # Directions in chunks: a plan found among the preferred directions skips the rest.
    for chunk in np.array_split(directions, max(1, math.ceil(len(directions) / DIRECTION_CHUNK))):
        stages = planar_stages(planner, scene, chunk, capture_fraction)
        reach: dict[int, np.ndarray] = {}  # preshape -> the reach prefilter of its candidates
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
            if pi not in reach:
                reach[pi] = arm.reach(stages.X_Wh0[pi], stages.D[pi], scene)
            arm_plan = arm.check(cand, X_Wh0, D, scene, fails, "push ends", bool(reach[pi][di, oi]))
            if arm_plan is None:
                per_direction[chunk[di]] += 1
                continue
            plan = found_plan("pg", planner.apertures, cand, D, X_Wh0, arm_plan, n, arm, fails, start, cpu)
            plan.capture_fraction = float(capture_fraction)
            if predict:
                plan.predicted_motion = predict_motion(planner, scene, plan)
            return plan
    return fails.failed_plan("pg", "push-grasp", n, arm, start, cpu)


#: The capture fractions :func:`plan_relaxed` tries, most conservative first, down to its floor.
RELAXED_FRACTIONS = (1.0, 0.85, 0.7, 0.5, 0.3)


def relaxed_fractions(floor: float) -> tuple[float, ...]:
    """RELAXED_FRACTIONS at or above ``floor``, then ``floor`` itself: the capture fractions
    :func:`plan_relaxed` tries, in order."""
    if not 0.0 < floor <= 1.0:
        raise InputError(f"capture fraction must be in (0, 1], got {floor}")
    return tuple(dict.fromkeys([*(f for f in RELAXED_FRACTIONS if f >= floor - 1e-9), float(floor)]))


def plan_relaxed(planner: GraspPlanner, scene: GraspScene, capture_fraction: float = 1.0, **kwargs
                 ) -> GraspPlan:
    """:func:`plan_push_grasp` at the largest capture fraction of :func:`relaxed_fractions`
    (``capture_fraction``: the floor) that finds a plan (thesis ch. 6.1: relax the constraint that
    the capture region hold all the uncertainty only as far as a plan needs, and let feedback
    finish the push). The conservative plan (every sample captured) wins wherever there is one;
    a push for fewer of the samples is started only where none captures more. The plan's
    ``capture_fraction`` says which fraction found it; its timings are those of every call."""
    plans = []
    for fraction in relaxed_fractions(capture_fraction):
        plans.append(plan_push_grasp(planner, scene, capture_fraction=fraction, **kwargs))
        if plans[-1].success:
            break
    plan = plans[-1]
    plan.timings = {k: sum(p.timings.get(k, 0.0) for p in plans) for k in ("total", "cpu")}
    return plan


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


def push_distance(d: np.ndarray, capture_fraction: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """The push distance of candidates from their samples' minimum push distances ``d``
    (..., n) (inf: not captured), and which samples (..., n) that push captures.

    P = 1 (Algorithm 1): the largest over the samples, inf unless every one is captured. P < 1
    (thesis ch. 6.1): the shortest push that captures ceil(P n) of them (the P-quantile of d),
    not the largest over every capturable one: the feedback stops the push once the belief is
    captured and backs off when it leaves what the push captures, so the plan need not sweep,
    nor push the object, any farther."""
    n = d.shape[-1]
    if capture_fraction >= 1.0:
        D = np.where(np.isfinite(d).all(axis=-1), d.max(axis=-1, initial=-np.inf), np.inf)
        return D, np.isfinite(d)
    need = max(1, math.ceil(capture_fraction * n - 1e-9))
    D = np.partition(d, need - 1, axis=-1)[..., need - 1]
    return D, d <= np.where(np.isfinite(D), D, -np.inf)[..., None]


def planar_stages(planner: GraspPlanner, scene: GraspScene, directions: np.ndarray | None = None,
                  capture_fraction: float = 1.0) -> PlanarStages:
    """Back-off, capture, hand sweep, object sweep and reach of every candidate of
    ``planner``'s search space (or of its ``directions`` only), vectorised over directions,
    offsets and goal samples (per preshape one capture-region query, one batch of swept-hand
    and one of swept-object overlap tests). ``capture_fraction``: see :func:`plan_push_grasp`;
    below 1, a candidate takes the longest push that captures every capturable sample where its
    sweeps and reach allow it (the most the plan itself captures), else the P-quantile push
    (:func:`push_distance`: what the feedback needs to start with)."""
    lines = candidate_lines(planner, scene, directions, allow_beside=capture_fraction < 1.0)
    dirs = lines.directions
    N, K = len(dirs), len(lines.offsets)
    n = len(scene.goal_samples)
    out: dict[str, list] = {k: [] for k in ("d", "D", "stage", "hits")}
    for pi, p in enumerate(planner.preshapes):
        X0, clear = lines.X_h0O[pi], lines.clear[pi]
        d = planner.regions[p].min_push_distance(X0.reshape(-1, 3)).reshape(N, K, n)
        D, inside = push_distance(d, capture_fraction)
        captured = clear & np.isfinite(D)
        D = np.where(captured, D, np.nan)
        stage = np.where(clear, np.where(captured, PLANAR_OK, OUTSIDE), BESIDE)
        hits = HitLog(scene.obstacle_names)
        if capture_fraction < 1.0:
            finite = np.isfinite(d)
            longest = np.where(captured, np.where(finite, d, -np.inf).max(axis=2), np.nan)
            long_stage = _sweep_stages(planner, scene, lines, pi, longest, finite, stage.copy(),
                                       HitLog(scene.obstacle_names))
            ok = long_stage == PLANAR_OK
            stage = np.where(ok, BESIDE, stage)  # settled: kept out of the quantile's tests
            stage = _sweep_stages(planner, scene, lines, pi, D, inside, stage, hits)
            stage = np.where(ok, PLANAR_OK, stage)
            D = np.where(ok, longest, D)
        else:
            stage = _sweep_stages(planner, scene, lines, pi, D, inside, stage, hits)
        for key, val in zip(out, (d, D, stage, hits), strict=True):
            out[key].append(val)
    return PlanarStages(planner, dirs, lines.offsets, lines.X_Wh0, lines.X_h0O,
                        order=lines.order(len(planner.preshapes)), **out)


def _sweep_stages(planner: GraspPlanner, scene: GraspScene, lines, pi: int, D: np.ndarray, inside: np.ndarray,
                  stage: np.ndarray, hits: HitLog) -> np.ndarray:
    """The hand sweep, object sweep and reach stages of preshape ``pi``'s candidates still at
    PLANAR_OK in ``stage`` (N, K), for push distances D (N, K) that capture the samples
    ``inside`` (N, K, n); returns the updated stage codes (hits logged in ``hits``)."""
    p = planner.preshapes[pi]
    X_Wh0, X0 = lines.X_Wh0[pi], lines.X_h0O[pi]
    n = X0.shape[2]
    R = scene.target_type.footprint().bounding_radius
    z = scene.support_z + scene.push_height
    stage = stage.copy()
    # hand sweeps of the captured candidates
    sel = np.argwhere(stage == PLANAR_OK)
    if len(sel) and scene._tree is not None:
        groups = planner.swept[p].world(X_Wh0[sel[:, 0], sel[:, 1]], D[sel[:, 0], sel[:, 1]])
        hit = record_hits(scene, polygon_hits(scene, groups), len(sel), hits, sel)
        stage[sel[hit, 0], sel[hit, 1]] = HAND_HIT
    # object sweeps of those the hand's sweep missed
    sel = np.argwhere(stage == PLANAR_OK)
    if len(sel) and scene._tree is not None:
        Xs = X0[sel[:, 0], sel[:, 1]]  # (M, n, 3)
        Ds = D[sel[:, 0], sel[:, 1]]
        env = planner.regions[p].envelope_of(Xs.reshape(-1, 3)).reshape(len(sel), n, 3)
        boxes = object_sweep_boxes(X_Wh0[sel[:, 0], sel[:, 1]], Xs, env, Ds, R).reshape(-1, 4, 2)
        # a sample the planned push does not capture (P < 1) is the feedback's to handle
        # (it backs off and replans when the belief goes there), not the sweep's
        moved = (pushed(Xs, lines.xc[pi][sel[:, 0], sel[:, 1]], Ds)
                 & inside[sel[:, 0], sel[:, 1]]).ravel()
        owner = np.repeat(np.arange(len(sel)), n)[moved]
        pairs = polygon_hits(scene, [boxes[moved]], [owner])
        hit = record_hits(scene, pairs, len(sel), hits, sel)
        stage[sel[hit, 0], sel[hit, 1]] = OBJECT_HIT
    # reach of both ends of the hand path
    reach = planner.reachable(X_Wh0[..., :2], X_Wh0[..., 2], np.where(np.isfinite(D), D, 0.0), z)
    return np.where((stage == PLANAR_OK) & ~reach, UNREACHABLE, stage)
