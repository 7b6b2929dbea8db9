"""The Sweep action (thesis 4.2.2): push an object with the outside of the hand to move it out of
a negative goal region; for objects too large or too heavy to grasp (the large box, the dumbbell).

Frames. A sweep along world angle phi holds the palm vertical with its normal (frame h's +x) at
phi - side pi/2, so the hand moves along side * y_h: one outer side of the hand leads; ``side``
(:func:`palm_side`) turns the palm away from the robot, the way the WAM reaches. The sweep frame
s (x_s along the motion, y_s = -side x_h) is the planar frame at angle phi whose origin is
the palm centre at the sweep's start; the hand's planar footprint (cut to the heights the object
spans) is turned into s, and the object's samples are expressed in it.

Parameters: the direction (:data:`N_DIRECTIONS`, the two perpendicular to the robot-to-object
line first, the one moving the object away from the robot before the one moving it closer, then
the others by how far they turn from those), the object's lateral place along the hand's leading
side (:data:`OFFSETS` from its middle), and the distance (:data:`DISTANCES`, the shortest that
meets the goal, then shortened to the shortest that meets it at :data:`REFINE` steps). The hand
is modelled by its collision geometry's footprint with each finger's two links as one convex piece
(:func:`~drake_push.plant.hand.rounded_fingers`: the box links' notch on the fingers' outer side
would hold an object's corner that in Drake slides along the finger). The hand starts with its
leading side :data:`START_GAP` behind the nearest sample's outline, so it comes down beside the
object without touching it.

nu, conservative under the same samples and parameters as push-grasp: every pose sample is swept
by the batched quasi-static simulator (:func:`~drake_push.mechanics.simulate.simulate_push`) for
every (pressure, mu_c) case of the object's declared ranges (``push_models(otype, "grid")``; a
calibrated object: the corners of its calibrated centre, c and mu_c intervals, the capture
regions' cases), so nu holds the object's simulated poses at every :data:`NU_STEP` m of the
sweep, for each sample and case, each also shifted by :data:`MODEL_MARGIN` along and across the
sweep (the model's error against Drake's contact simulation): the initial samples until the
hand reaches them, then wherever the pushing carries them (the band along the sweeping side).
The goal is met when every simulated final pose stands on the object's support (its outline
:data:`SUPPORT_MARGIN` inside) and, for StablePoses - NGR, Volume(o, nu[-1]) misses the NGR
(for a pose goal: every final pose within it).

tau: "approach" (straight down from above the support's other objects), "sweep" (``pushed`` = the object), and
"retreat" (:data:`BACK_OFF` back against the sweep, then up above the object's top). IK with
the arm model at
:data:`~drake_push.planning.rearrangement.context.SWEEP_PRESHAPE` (the fingers flexed to make a
long flat side), collision checks against the fixed world. Volume(robot, tau) + Volume(o, nu) joins
the NGR; the objects the sweep disturbs (never an avoided one) are found more tightly than by those
voxels: the hand's planar sweep and the object's outlines over nu against every sample outline,
exactly, and the arm's links (no hand) by their voxel volume.

Cost (2-core dev machine): one direction and offset costs one batched simulation of n samples x
6 cases over :data:`MAX_DISTANCE` (~10-20 ms for 10 samples); IK ~50 ms per try, at most
:data:`MAX_IK_TRIES`, each only where the sweep's first and last hand poses pass the exact
necessary test of the wrist's reach.
"""

from __future__ import annotations

import collections
import math
import time
from collections.abc import Sequence
from typing import ClassVar

import numpy as np
import shapely
from pydrake.math import RigidTransform

from drake_push.capture.region import PUSH_HEIGHT, push_models
from drake_push.core import se2
from drake_push.core.world import place_many
from drake_push.mechanics.pusher import Pusher
from drake_push.mechanics.simulate import simulate_push, straight_path
from drake_push.planning.arm_check import MAX_REACH_XY
from drake_push.planning.rearrangement.action import (
    ActionPlan,
    AwayGoal,
    Goal,
    InHand,
    PoseGoal,
    Segment,
    failed,
    retreat_height,
)
from drake_push.planning.rearrangement.context import IK_RESTARTS, SWEEP_PRESHAPE, RearrangementContext
from drake_push.planning.rearrangement.leave import leave_probability
from drake_push.planning.swept_hand import stack_polygons, swept_hand
from drake_push.planning.volumes import union
from drake_push.plant.hand import hand_footprint, rounded_fingers
from drake_push.plant.kinematics import push_hand_pose

#: Sweep directions tried.
N_DIRECTIONS = 12
#: The object's mean across the leading side: offsets (m) from the side's middle, in order.
OFFSETS = (0.0, 0.03, -0.03)
#: Sweep distances tried (m), shortest first; the first that meets the goal is then shortened in
#: :data:`REFINE` steps (the shortest that meets it, to 1 cm: a sweep near the arm's reach may fit
#: only there).
DISTANCES = tuple(np.round(np.arange(0.10, 0.451, 0.05), 3))
REFINE = 0.01
MAX_DISTANCE = DISTANCES[-1]
#: Gap (m) between the hand's leading side and the nearest sample outline at the start.
START_GAP = 0.01
#: Simulation step (m) and nu's spacing (m).
SIM_STEP = 0.005
NU_STEP = 0.025
#: How far (m) a swept object may end from where the quasi-static model puts it (measured by
#: ``validate rearrangement``: Drake's contact simulation left swept objects up to ~4.5 cm beyond
#: the simulated outlines, 2 cm of which the check tolerates).
MODEL_MARGIN = 0.03
#: The final outlines keep this far (m) inside the support's edges.
SUPPORT_MARGIN = 0.01
#: The retreat: back (m) against the sweep direction, away from the object the side leaves, then up.
BACK_OFF = 0.06

#: Safety factor of the tipping test (:func:`tips`): an object is swept only where its support
#: friction times the height it is pushed at is at most this fraction of its base's reach along
#: the sweep (``validate rearrangement``: pop-tart boxes and battery packs swept across their thin
#: side tipped over).
TIP_SAFETY = 0.8

#: Height (m) above the palm centre up to which the hand's footprint is taken for the planar tests.
HAND_TOP = 0.3

#: IK tries per call (each ~50 ms).
MAX_IK_TRIES = 4
#: Straight-line IK step (m).
IK_STEP = 0.03


def sweep_directions(p_WB: np.ndarray, p_WO: np.ndarray, n: int = N_DIRECTIONS) -> np.ndarray:
    """Sweep directions (rad), preferred first (see the module docstring)."""
    r = math.atan2(p_WO[1] - p_WB[1], p_WO[0] - p_WB[0])
    delta = np.arange(n) * 2 * np.pi / n
    # lateral first (|sin| = 1), away from the robot (cos > 0) before towards it
    key = -np.abs(np.sin(delta)) * 10 - np.cos(delta)
    return se2.wrap(r + delta[np.argsort(np.round(key, 9), kind="stable")])


def _sweep_polygons(obj_type, side: int) -> tuple[np.ndarray, ...]:
    """The hand's footprint at the sweep preshape, cut to the object's heights, in frame s, for
    the hand moving along ``side`` * y_h (x_s = side y_h, y_s = -side x_h), each finger one convex
    piece (:func:`~drake_push.plant.hand.rounded_fingers`)."""
    band = (-PUSH_HEIGHT, obj_type.height - PUSH_HEIGHT)
    polys = rounded_fingers(hand_footprint(SWEEP_PRESHAPE, band)).polygons
    return tuple(np.column_stack([side * p[:, 1], -side * p[:, 0]]) for p in polys)


def palm_side(p_WB: np.ndarray, p_WO: np.ndarray, phi: float) -> int:
    """The side (+1: the hand moves along +y_h, -1: along -y_h) that, for a sweep along ``phi``,
    turns the palm normal (at phi - side pi / 2) away from the robot: the WAM reaches a palm
    facing away, rarely one facing it."""
    r = math.atan2(p_WO[1] - p_WB[1], p_WO[0] - p_WB[0])
    return 1 if math.cos(phi - math.pi / 2 - r) >= math.cos(phi + math.pi / 2 - r) else -1


def tips(obj_type, theta_s: np.ndarray) -> bool:
    """Whether the object, swept along x_s while turned ``theta_s`` (rad, any shape) in the sweep
    frame, may tip over its leading base edge instead of sliding. The sweeping side (the flexed
    fingers) meets it at the palm centre's height (:data:`PUSH_HEIGHT`, or its top if lower); pushed
    at height h, an object slides (quasi-statically) while mu_support * h < b, b the horizontal
    distance from its centre to the base edge it would tip over (the support function of its
    outline along x_s); :data:`TIP_SAFETY` of b is allowed."""
    h = min(PUSH_HEIGHT, obj_type.height)
    verts = _outline_vertices(obj_type)
    th = np.asarray(theta_s, dtype=float).ravel()
    b = np.max(np.cos(th)[:, None] * verts[None, :, 0] - np.sin(th)[:, None] * verts[None, :, 1], axis=1)
    return bool(obj_type.mu_support * h > TIP_SAFETY * float(b.min()))


def _outline_vertices(obj_type) -> np.ndarray:
    """The vertices (k, 2) of the object's outline's convex hull in O."""
    hull = obj_type.section().convex_hull
    return np.asarray(hull.exterior.coords)[:-1]


class _Fails:
    """Failures counted per stage; the reason names the deepest stage reached."""

    ORDER = ("support", "goal", "tip", "avoid", "fixed", "reach", "ik", "arm_collision", "arm_avoid")
    TEXT: ClassVar[dict[str, str]] = {
        "support": "the object would leave its support",
        "goal": "the object would stay in the NGR or miss the goal",
        "tip": "the object would tip over (too thin along the sweep for the fingers' height)",
        "avoid": "the swept object would hit an avoided object",
        "fixed": "the swept object would hit the furniture or an obstacle",
        "reach": "the sweep is beyond the arm's reach", "ik": "IK failed along the sweep",
        "arm_collision": "the arm would hit the furniture",
        "arm_avoid": "the arm would come near an avoided object"}

    def __init__(self) -> None:
        self.n: collections.Counter[str] = collections.Counter()

    def add(self, stage: str) -> None:
        self.n[stage] += 1

    def reason(self) -> str:
        if not self.n:
            return "no sweep candidate"
        deepest = max(self.n, key=self.ORDER.index)
        counts = ", ".join(f"{k} {self.n[k]}" for k in self.ORDER if k in self.n)
        return f"{self.TEXT[deepest]} (failed candidates by stage: {counts})"


def plan_sweep(ctx: RearrangementContext, obj: str, goal: Goal, avoid: Sequence[str], *, seed: int = 0,
               skip: int = 0) -> ActionPlan:
    """Sweep ``obj`` so that it ends in ``goal`` with the ``avoid`` objects untouched (see the
    module docstring); an :class:`ActionPlan` or a failure with the deepest stage's reason.
    ``skip``: how many valid sweeps to pass over (in other directions; Reconfigure's alternatives)."""
    t0 = time.perf_counter()
    if isinstance(goal, InHand):
        return _fail(obj, "a sweep cannot grasp", t0)
    o = ctx.world.object(obj)
    otype = o.type
    footprint = otype.footprint()
    cal = otype.calibrated()
    cases = push_models(otype, "grid", cal)
    who = obj if cal is None else (obj, cal)  # memo keys of what the cases change
    samples = ctx.samples[obj]
    verts = _outline_vertices(otype)
    region = o.support.region_W.buffer(-SUPPORT_MARGIN)
    p_WB = ctx.world.X_WB.translation()[:2]
    path = straight_path(np.zeros(3), MAX_DISTANCE, SIM_STEP)
    fails = _Fails()
    ik_tries = 0
    sides, cands, beyond = ctx.memoised(("sweep_candidates", obj), _candidates, ctx, obj, p_WB)
    for _ in range(beyond):
        fails.add("reach")
    # the mean first, every candidate of a side in one batched simulation: most fail on it
    passed = set(range(len(cands)))
    if len(samples) > 1 and ctx.p_leave >= 1.0:  # (under P < 1 the mean may stay while most leave)
        passed = set()
        for side, (pusher, _, _) in sides.items():
            mine = [i for i, c in enumerate(cands) if c[1] == side]
            if not mine:
                continue

            # (cases * len(mine), S + 1, 3)
            sims = ctx.memoised(("sweep_means", who, side), _simulate_means, footprint, pusher, path,
                                [cands[i][3] for i in mine], samples[0], cases)
            for j, i in enumerate(mine):
                rows = sims[j::len(mine)]  # candidate i's mean under every case
                key = ("mean", i)
                if _shortest(ctx, obj, goal, cands[i][3], rows, verts, region, fails, key=key,
                             who=who) is not None:
                    passed.add(i)
    done_phi = None
    for i, (phi, side, off, X_Ws0) in enumerate(cands):
        if i not in passed or phi == done_phi:
            continue
        pusher = sides[side][0]
        poses = ctx.memoised(("sweep_poses", who, i), _simulate, footprint, pusher, path,
                      se2.relative(X_Ws0, samples), cases)  # (M, S + 1, 3) in s
        found = _shortest(ctx, obj, goal, X_Ws0, poses, verts, region, fails, key=("all", i), who=who)
        if found is None:
            continue
        idx, nu = found
        if tips(otype, poses[:, :idx + 1, 2]):
            fails.add("tip")
            continue
        simulated = se2.compose(X_Ws0, poses[:, idx])  # nu[-1] without the model margin
        distance = idx * SIM_STEP
        disturbed, fixed = ctx.memoised(("sweep_hits", who, i, idx), _hits,
                                        ctx, obj, side, X_Ws0, distance, nu)
        disturbed = list(disturbed)
        if set(disturbed) & set(avoid):
            fails.add("avoid")
            continue
        if fixed:
            fails.add("fixed")
            continue
        if not _reachable(p_WB, X_Ws0, phi, distance):
            fails.add("reach")
            continue
        if not _wrist_reaches(ctx, obj, X_Ws0, phi, distance, side):
            fails.add("reach")  # no IK exists: not worth one of the MAX_IK_TRIES
            continue
        if ik_tries >= MAX_IK_TRIES:
            fails.add("ik")
            continue
        ik_tries += 1
        arm = ctx.memoised(("sweep_arm", obj, i, idx), _arm_and_hits, ctx, obj, X_Ws0, phi, distance, side)
        if isinstance(arm, str):
            fails.add(arm)
            continue
        segments, q_all, arm_hits = arm
        segments = list(segments)
        disturbed += [n for n in arm_hits if n not in disturbed]
        if set(disturbed) & set(avoid):
            fails.add("arm_avoid")
            continue
        if skip:
            skip -= 1
            if ctx.p_leave >= 1.0:  # today's conservative planner: no alternative sweep (kept as is)
                break
            done_phi = phi  # the next direction
            continue

        def volume(q_all=q_all, nu=nu):
            return union([ctx.robot_volume(SWEEP_PRESHAPE, q_all),
                          ctx.object_volume(obj, nu.reshape(-1, 3))])

        action = ActionPlan(success=True, planner="sweep", action="sweep", object=obj, segments=segments,
                            nu=nu, volume_fn=volume, penetrated=disturbed,
                            info={"direction": float(phi), "distance": float(distance), "offset": off,
                                  "side": side, "final_simulated": simulated,
                                  "X_Ws0": X_Ws0, "preshape": SWEEP_PRESHAPE, "cases": len(cases)})
        action.timings["total"] = time.perf_counter() - t0
        return action
    return _fail(obj, f"sweep: {fails.reason()}", t0)


def _planar_sweep(otype, side: int, X_Ws0: np.ndarray, distance: float, nu: np.ndarray):
    """The planar shape the sweep may touch: the hand's footprint at every height of the hand (it
    comes down at the start, backs off and rises inside what it swept) swept along x_s by
    ``distance``, and the object's outline at every pose of nu (W, shapely)."""
    band = (-PUSH_HEIGHT, HAND_TOP)
    polys = [np.column_stack([side * p[:, 1], -side * p[:, 0]])
             for p in rounded_fingers(hand_footprint(SWEEP_PRESHAPE, band)).polygons]
    hand = list(swept_hand(stack_polygons(polys), X_Ws0, distance))
    outline = otype.section()
    poses = np.unique(nu.reshape(-1, 3).round(6), axis=0)  # the steps' repeated copies once
    return [*hand, *place_many(outline, poses)]


def _fail(obj: str, reason: str, t0: float) -> ActionPlan:
    return failed("sweep", obj, reason, {"total": time.perf_counter() - t0})


def _start_frame(samples: np.ndarray, verts: np.ndarray, phi: float, x_lead: float, y_mid: float
                 ) -> np.ndarray:
    """X_Ws0: the sweep frame at angle ``phi`` placed so that the samples' mean lies at y_s = y_mid
    and every sample outline is :data:`START_GAP` ahead of the leading side x_s = x_lead."""
    mean = samples.mean(axis=0)
    X_Wm = np.array([mean[0], mean[1], phi])
    rel = se2.relative(X_Wm, samples)  # samples in the frame at the mean, along phi
    pts = se2.transform_points(rel, verts)  # (n, k, 2)
    back = float(pts[..., 0].min())
    x0 = x_lead + START_GAP - back  # the mean's x_s
    c, s = math.cos(phi), math.sin(phi)
    p = mean[:2] - x0 * np.array([c, s]) - y_mid * np.array([-s, c])
    return np.array([p[0], p[1], phi])


def _simulate_means(footprint, pusher, path, starts: list[np.ndarray], mean: np.ndarray, cases) -> np.ndarray:
    """The samples' ``mean`` pose swept from each of the ``starts`` (X_Ws0) under every case, in
    one batch: (cases * len(starts), S + 1, 3), case-major."""
    means = np.array([se2.relative(X_Ws0, mean[None])[0] for X_Ws0 in starts])
    return _simulate(footprint, pusher, path, means, cases)


def _simulate(footprint, pusher, path, X_sO: np.ndarray, cases) -> np.ndarray:
    """Every sample under every :func:`push_models` case (pressure, centre, c, mu_c): poses
    (n * cases, S + 1, 3) in s, case-major; one batch per pressure."""
    out = []
    for pressure in dict.fromkeys(m[0] for m in cases):
        group = [m for m in cases if m[0] == pressure]
        n = len(X_sO)
        calibrated = group[0][2] is not None
        r = simulate_push(footprint, pusher, path, np.tile(X_sO, (len(group), 1)),
                          mu_c=np.repeat([m[3] for m in group], n), pressure=pressure,
                          c=np.repeat([m[2] for m in group], n) if calibrated else None,
                          centre=np.repeat([m[1] for m in group], n, axis=0) if calibrated else None,
                          max_step=SIM_STEP)
        out.append(r.poses)
    return np.concatenate(out)


def _shortest(ctx, obj, goal, X_Ws0, poses, verts, region, fails, key, who=None
              ) -> tuple[int, np.ndarray] | None:
    """The first of :data:`DISTANCES` whose final poses meet the goal: (path index, nu (k, M, 3) in W).
    ``key``: the candidate's key, under which the goal-independent facts of each distance (on the
    support or not, the final poses and their column cover) are kept for the search's other calls;
    ``who``: the object's memo name (with its calibration, if any; default ``obj``)."""
    def meets(idx):  # (whether the final poses after idx steps meet the goal, them) or None: off the support
        on_support, final, cover = ctx.memoised(("sweep_end", obj if who is None else who, key, idx), _end,
                                                ctx, obj, X_Ws0, poses, idx, verts, region)
        if not on_support:
            return None
        if isinstance(goal, AwayGoal):
            ok = not goal.ngr.hits(cover)
            if not ok and ctx.p_leave < 1.0:  # thesis ch. 7, Attempt 3: leaves with probability >= P
                ok = leave_probability(ctx, obj, final, len(poses), goal.ngr) >= ctx.p_leave
        elif isinstance(goal, PoseGoal):
            ok = goal.contains(final)
        else:
            ok = False
        return ok, final

    previous = None  # the last distance's index that did not meet the goal
    for D in DISTANCES:
        idx = round(D / SIM_STEP)
        met = meets(idx)
        if met is None:
            fails.add("support")
            return None  # longer sweeps only go further off
        ok, final = met
        if not ok:
            previous = idx
            continue
        if previous is not None:  # the shortest between the last that did not and this one
            for short in range(previous + round(REFINE / SIM_STEP), idx, round(REFINE / SIM_STEP)):
                met = meets(short)
                if met is not None and met[0]:
                    idx, final = short, met[1]
                    break
        # the steps before the end as simulated (each repeated to nu's width), the end with the
        # model's margin: where the object ends matters to the NGR, its way there only to what
        # it passes, and the simulation's steps are 2.5 cm apart (objects are wider)
        keep = np.unique(np.arange(0, idx, round(NU_STEP / SIM_STEP)))
        width = len(final) // len(poses)
        steps = [np.tile(se2.compose(X_Ws0, poses[:, k]), (width, 1)) for k in keep]
        return idx, np.stack([*steps, final])
    fails.add("goal")
    return None


def _end(ctx, obj, X_Ws0, poses, idx, verts, region):
    """(every simulated final outline on the support, the final poses with the model's margin,
    their column cover) after ``idx`` simulation steps."""
    simulated = se2.compose(X_Ws0, poses[:, idx])
    pts = se2.transform_points(simulated, verts).reshape(-1, 2)
    if not shapely.contains_xy(region, pts[:, 0], pts[:, 1]).all():
        return False, None, None
    final = _with_model_margin(simulated, X_Ws0[2])
    return True, final, ctx.object_cover(obj, final)


def _hits(ctx, obj: str, side: int, X_Ws0: np.ndarray, distance: float, nu: np.ndarray):
    """(the movable objects the hand's planar sweep and the object over nu overlap, whether the
    object over nu hits the furniture or an obstacle)."""
    o = ctx.world.object(obj)
    z_range = (o.z, o.z + PUSH_HEIGHT + HAND_TOP)
    planar = _planar_sweep(o.type, side, X_Ws0, distance, nu)
    return (tuple(ctx.planar_hits(planar, z_range, exclude=[obj])),
            bool(ctx.hits_fixed(obj, nu[1:].reshape(-1, 3))))


def _candidates(ctx, obj: str, p_WB: np.ndarray):
    """The object's sweep candidates (direction, side, offset, start frame X_Ws0) in order of
    preference, the hand's pusher per side, and how many were beyond the arm's reach."""
    o = ctx.world.object(obj)
    samples = ctx.samples[obj]
    verts = _outline_vertices(o.type)
    sides, cands, beyond = {}, [], 0
    for phi in sweep_directions(p_WB, o.pose[:2]):
        side = palm_side(p_WB, o.pose[:2], phi)
        if side not in sides:
            polys = _sweep_polygons(o.type, side)
            pts = np.vstack(polys)
            sides[side] = (Pusher(polygons=polys, name="hand_sweep"), float(pts[:, 0].max()),
                           0.5 * (float(pts[:, 1].min()) + float(pts[:, 1].max())))
        _, x_lead, y_mid = sides[side]
        for off in OFFSETS:
            X_Ws0 = _start_frame(samples, verts, phi, x_lead, y_mid + off)
            if max(np.hypot(*(X_Ws0[:2] - p_WB)),
                   np.hypot(*(X_Ws0[:2] + MAX_DISTANCE * np.array([math.cos(phi), math.sin(phi)]) - p_WB))
                   ) > MAX_REACH_XY + MAX_DISTANCE:
                beyond += 1
                continue
            cands.append((float(phi), side, off, X_Ws0))
    return sides, cands, beyond


def _with_model_margin(poses: np.ndarray, phi: float) -> np.ndarray:
    """The simulated poses (M, 3) and the same shifted :data:`MODEL_MARGIN` along and across the
    sweep direction ``phi`` (5 M, 3): the quasi-static model's error against Drake's contact
    simulation, so that nu covers where the object really goes."""
    c, s = math.cos(phi), math.sin(phi)
    shifts = MODEL_MARGIN * np.array([[0, 0], [c, s], [-c, -s], [-s, c], [s, -c]])
    out = np.repeat(poses[None], len(shifts), axis=0)
    out[..., :2] += shifts[:, None, :]
    return out.reshape(-1, 3)


def _reachable(p_WB, X_Ws0, phi, distance) -> bool:
    end = X_Ws0[:2] + distance * np.array([math.cos(phi), math.sin(phi)])
    return max(np.hypot(*(X_Ws0[:2] - p_WB)), np.hypot(*(end - p_WB))) <= MAX_REACH_XY


def _sweep_hand_pose(ctx, obj: str, X_Ws0: np.ndarray, phi: float, side: int):
    """X_WH at the sweep's start: the palm vertical at the push height above the object's support."""
    z = ctx.world.object(obj).z + PUSH_HEIGHT
    return push_hand_pose([X_Ws0[0], X_Ws0[1], z], phi - side * math.pi / 2)


def _wrist_reaches(ctx, obj: str, X_Ws0: np.ndarray, phi: float, distance: float, side: int) -> bool:
    """Whether the sweep's first and last hand poses pass the exact necessary test of IK (the
    wrist within the elbow's range of the shoulder: :class:`~drake_push.planning.arm_check.WristReach`)."""
    X0 = _sweep_hand_pose(ctx, obj, X_Ws0, phi, side)
    u = np.array([math.cos(phi), math.sin(phi), 0.0])
    X1 = RigidTransform(X0.rotation(), X0.translation() + distance * u)
    return ctx.wrist.reaches(X0) and ctx.wrist.reaches(X1)


def _arm_and_hits(ctx, obj: str, X_Ws0: np.ndarray, phi: float, distance: float, side: int):
    """:func:`_arm` and the movable objects its arm links (no hand) come near, or the failed stage."""
    arm = _arm(ctx, obj, X_Ws0, phi, distance, side)
    if isinstance(arm, str):
        return arm
    segments, q_all = arm
    return tuple(segments), q_all, ctx.arm_penetrated(q_all, exclude=[obj])


def _arm(ctx, obj: str, X_Ws0: np.ndarray, phi: float, distance: float, side: int):
    """(segments, every configuration) of approach, sweep and retreat, or the failed stage (the
    approach from each of the context's lifts in turn)."""
    failure = "ik"
    for lift in ctx.approach_lifts(obj):
        found = _arm_from(ctx, obj, X_Ws0, phi, distance, side, lift)
        if not isinstance(found, str):
            return found
        failure = found
    return failure


def _arm_from(ctx, obj: str, X_Ws0: np.ndarray, phi: float, distance: float, side: int, lift: float):
    """:func:`_arm` with the approach from ``lift`` (m) above the sweep's start."""
    o = ctx.world.object(obj)
    model = ctx.model(SWEEP_PRESHAPE)
    X_WH0 = _sweep_hand_pose(ctx, obj, X_Ws0, phi, side)
    u = np.array([math.cos(phi), math.sin(phi), 0.0])
    p_WB = ctx.world.X_WB.translation()[:2]
    yaw = math.atan2(X_Ws0[1] - p_WB[1], X_Ws0[0] - p_WB[0])
    seeds = ([yaw, 0.3, 0.0, 1.6, 0.0, -0.3, 0.0], [yaw, -0.2, 1.8, 2.3, 0.0, 0.75, 0.0],
             [yaw, 0.3, -1.8, 2.3, 0.0, 0.75, 0.0])  # elbow up; upper arm rolled either way
    above = type(X_WH0)(X_WH0.rotation(), X_WH0.translation() + np.array([0.0, 0.0, lift]))
    for seed in map(np.array, seeds):
        down = model.straight_path(above, [0.0, 0.0, -1.0], lift, step=IK_STEP, q_seed=seed,
                                   max_joint_step=0.3, restarts=IK_RESTARTS)
        if not down.success:
            continue
        sweep = model.straight_path(X_WH0, u, distance, step=IK_STEP, q_seed=down.q[-1], max_joint_step=0.3,
                                    restarts=IK_RESTARTS)
        if sweep.success:
            break
    else:
        return "ik"
    back = model.straight_path(sweep.X_WH[-1], -u, BACK_OFF, step=IK_STEP, q_seed=sweep.q[-1],
                               max_joint_step=0.3, restarts=IK_RESTARTS)
    if not back.success:
        return "ik"
    rise = retreat_height(o.type.height, PUSH_HEIGHT, o.support.clearance)
    up = model.straight_path(back.X_WH[-1], [0.0, 0.0, 1.0], rise, step=IK_STEP, q_seed=back.q[-1],
                             max_joint_step=0.3, restarts=IK_RESTARTS)
    if not up.success:
        return "ik"
    retreat = np.vstack([back.q, up.q[1:]])
    q_all = np.vstack([down.q, sweep.q[1:], retreat[1:]])
    if not model.path_collision_free(q_all)[0]:
        return "arm_collision"
    segments = [Segment(down.q, SWEEP_PRESHAPE, "approach"),
                Segment(sweep.q, SWEEP_PRESHAPE, "sweep", pushed=obj),
                Segment(retreat, SWEEP_PRESHAPE, "retreat")]
    return segments, q_all
