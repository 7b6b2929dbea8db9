"""PushGrasp and the static grasp as rearrangement actions (thesis 4.2.1): the ch. 2 planners
inside the action interface ``(tau, nu) <- a(o, InHand, avoidVol)``.

Differences from the stand-alone planners: only the objects in ``avoid`` (and the immovable
geometry) are obstacles of the hand's and the object's planar sweeps; every other movable object
may be swept through (the volumes then report it penetrated, and Reconfigure moves it first).
The arm is IK'd and checked in models without the movable objects. PushGrasp ranks
:data:`N_DIRECTIONS` pushing directions by how many movable objects the hand's corridor to the
goal object crosses (fewest first; the planner's radial preference breaks ties), so the first plan
found disturbs as few objects as it can.

tau: "approach" (straight down onto the push's start from above the support's other objects,
:meth:`~drake_push.planning.rearrangement.context.RearrangementContext.approach_lifts`; where the
GoTo's preshape would not clear the object there, down behind the start and horizontally in,
:func:`_way_in`; the hand takes the grasp's preshape at the approach's top), "push" (the
hand's straight push, ``pushed`` = the object; absent for a static grasp, whose approach is
the straight move in), "close" (the fingers close on the object, which is held from then on).
nu: the object's samples pushed along the plan by the batched quasi-static simulator under the
capture region's worst-case parameters (:func:`~drake_push.planning.prediction.predict_motion`),
every :data:`NU_STEP` m; a static grasp's nu is its samples (the hand does not touch them before
closing). X_HO: the mean sample's final pose in the hand frame.

The volume (what joins the NGR): Volume(robot, tau) (at the push preshape; the closed hand at the
last configuration) plus Volume(o, nu). The objects the grasp disturbs (``penetrated``; it may not
disturb an avoided one) are found more tightly than by the voxels, which over-approximate by a few
cm: the hand's and the pushed object's planar sweeps against every sample outline, exactly, and the
arm's links (no hand) by their voxel volume.
"""

from __future__ import annotations

import copy
import dataclasses as dc
import functools
import math
import time
from collections.abc import Sequence

import numpy as np
import shapely
import shapely.affinity
from pydrake.math import RigidTransform, RotationMatrix
from shapely.geometry.base import BaseGeometry

from drake_push.capture.grasp import held_in_world
from drake_push.core.errors import InputError
from drake_push.core.robot_facts import BH_PROXIMAL_LIMITS, Preshape
from drake_push.core.world import place_many
from drake_push.planning.grasp_candidates import candidate_directions
from drake_push.planning.grasp_plan import GraspPlan
from drake_push.planning.grasp_scene import GraspScene, make_scene
from drake_push.planning.prediction import predict_motion
from drake_push.planning.push_grasp import plan_push_grasp
from drake_push.planning.rearrangement.action import MIN_RETREAT, ActionPlan, Segment, failed
from drake_push.planning.rearrangement.context import IK_RESTARTS, RearrangementContext
from drake_push.planning.static_grasp import plan_static_grasp
from drake_push.planning.swept_hand import stack_polygons, swept_hand
from drake_push.planning.volumes import union
from drake_push.plant.hand import hand_footprint, preshape_for_aperture
from drake_push.plant.kinematics import push_hand_pose

#: How far (rad of proximal flex) past the fingertips' touch on the object's width the hand is
#: commanded to close (``validate rearrangement``: 0.7 rad made every executed grasp hold).
GRIP_SQUEEZE = 0.7

#: Pushing directions PushGrasp ranks (the thesis' 36).
N_DIRECTIONS = 36

#: Length (m) of the hand's corridor behind the goal object counted by the direction ranking.
CORRIDOR = 0.35

#: Half width (m) of that corridor: half the widest preshape's span.
CORRIDOR_HALF_WIDTH = 0.16

#: Spacing (m of push) of nu's steps.
NU_STEP = 0.02

#: Straight-line IK step (m) of the approach.
APPROACH_STEP = 0.03

#: How far (m) behind the grasp's start the hand may come down, to move in horizontally, where
#: it cannot come down onto the start itself clear of the object (under a shelf).
BACK_OFFS = (0.05, 0.10, 0.15)

#: Plans tried when the first one's volume overlaps avoidVol (each such direction is dropped).
MAX_PLANS = 3

#: Largest proximal step (rad) between the footprints of :func:`finger_sweep`: the fingertips
#: (~0.15 m from the knuckles) move under 1 cm between two, less than a finger is wide.
FINGER_SWEEP_STEP = 0.06
#: :func:`finger_sweep` takes its band's bottom down to a multiple of this (m): the hand below
#: the support touches nothing, and shared bands and proximal grid values let the footprints be
#: cached across placements and grasps.
FINGER_SWEEP_BAND_STEP = 0.01


def _floored_band(band: tuple[float, float]) -> tuple[float, float]:
    """``band`` with its bottom down to a multiple of :data:`FINGER_SWEEP_BAND_STEP`."""
    lo, hi = band
    return round(math.floor(lo / FINGER_SWEEP_BAND_STEP + 1e-9) * FINGER_SWEEP_BAND_STEP, 9), hi


def finger_sweep(a: Preshape, b: Preshape, band: tuple[float, float], step: float = FINGER_SWEEP_STEP
                 ) -> list[np.ndarray]:
    """The hand's planar footprint polygons (frame h, :func:`~drake_push.plant.hand.hand_footprint`)
    at every preshape from ``a`` to ``b``: both ends and the multiples of ``step`` rad of proximal
    between them (spread linear in proximal): the plan-view space the fingers sweep while closing
    or opening. The two ends alone miss it: from the open preshape (fingers in the palm plane) to
    the closed one, the fingertips pass through the quarter-discs between (``validate
    rearrangement``: a static grasp's closing fingers shoved a battery pack that neither end's
    footprint touched). The band's bottom goes down to a multiple of
    :data:`FINGER_SWEEP_BAND_STEP` (``bench rearrangement``, Table 4.1, back to back on a loaded
    machine: footprints at arbitrary proximals and bands, each computed afresh, took the pushing
    planner's mean from 1.80 s to 2.75 s, pick-and-place's from 0.91 s to 1.73 s)."""
    band = _floored_band(band)
    p0, p1 = sorted((a.proximal, b.proximal))
    grid = np.arange(math.floor(p0 / step) + 1, math.ceil(p1 / step)) * step
    proximals = [p0, *grid[(grid > p0 + 1e-9) & (grid < p1 - 1e-9)], p1] if p1 > p0 else [p0]
    out: list[np.ndarray] = []
    for q in proximals:
        s = 0.0 if b.proximal == a.proximal else (q - a.proximal) / (b.proximal - a.proximal)
        pre = Preshape(a.spread + s * (b.spread - a.spread), q)
        out += [np.asarray(P) for P in hand_footprint(pre, band).polygons]
    return out


@functools.lru_cache(maxsize=512)
def _finger_sweep_outline(a: Preshape, b: Preshape, band: tuple[float, float]) -> BaseGeometry:
    return shapely.unary_union([shapely.Polygon(P) for P in finger_sweep(a, b, band)])


def finger_sweep_in_world(X_Wh: np.ndarray, a: Preshape, b: Preshape, band: tuple[float, float]
                          ) -> BaseGeometry:
    """The union of :func:`finger_sweep`'s footprints placed at the planar hand pose X_Wh (x, y,
    theta): one geometry, cached in frame h per (a, b, band) and moved by one affine map (the
    polygons one by one cost ~0.6 ms a grasp, ~250 of them, and as many STR-tree entries)."""
    lo, hi = _floored_band(band)
    c, s = math.cos(float(X_Wh[2])), math.sin(float(X_Wh[2]))
    return shapely.affinity.affine_transform(_finger_sweep_outline(a, b, (lo, round(hi, 9))),
                                             [c, -s, s, c, float(X_Wh[0]), float(X_Wh[1])])


#: The largest angle (rad) between the hand's closing and the nearest face normal of a non-round
#: object's outline, over the grasp's final samples (``validate rearrangement``, Fig. 4.6: a
#: push-grasp of no push distance closed on the pop-tart box 46 deg from square; the fingers
#: wedged it by two corners, it turned 44 deg in the hand during the transfer and was placed 24-35
#: mm beyond its planned outline).
MAX_FACE_MISALIGNMENT = math.radians(20.0)


def face_misalignment(obj_type, theta_rel: np.ndarray) -> float:
    """The largest, over the object's yaws ``theta_rel`` (rad) relative to the hand's push
    direction, of the angle to the nearest outward normal of its outline's convex hull; 0 for a
    round object (one cylinder about its axis), whose yaw the fingers do not see."""
    parts = obj_type.parts
    if len(parts) == 1 and parts[0].kind == "cylinder" and list(parts[0].xy) == [0.0, 0.0]:
        return 0.0
    v = np.asarray(obj_type.section().convex_hull.exterior.coords)
    e = np.diff(v, axis=0)
    normals = np.arctan2(-e[:, 0], e[:, 1])  # either orientation: the faces come in both senses
    d = np.asarray(theta_rel, dtype=float).reshape(-1, 1) + normals[None, :]
    gap = np.abs(np.angle(np.exp(1j * d)))
    gap = np.minimum(gap, np.pi - gap)  # a face and the one opposite it hold alike
    return float(gap.min(axis=1).max()) if gap.size else 0.0


def closed_preshape(ctx: RearrangementContext, obj: str, preshape: Preshape) -> Preshape:
    """The preshape the hand is commanded to on ``obj``: :data:`GRIP_SQUEEZE` past the one whose
    fingertips span the object's width (or ``preshape`` when the hand cannot close that far). The
    BarrettHand closes under a torque limit until its fingers stall on the object; commanding only
    the width's preshape leaves the PD-driven fingers short of the object, which sits near the palm
    (measured by ``validate rearrangement``: no grasp held)."""
    width = 2 * float(ctx.world.object(obj).type.footprint().bounding_radius)
    try:
        touch = preshape_for_aperture(max(width, 0.06), preshape.spread)
    except InputError:
        return preshape
    return Preshape(touch.spread, min(touch.proximal + GRIP_SQUEEZE, BH_PROXIMAL_LIMITS[1]))


def grasp_scene(ctx: RearrangementContext, obj: str, avoid: Sequence[str]) -> GraspScene:
    """The planar scene of the grasp: ``obj``'s samples; obstacles the ``avoid`` objects' samples,
    the immovable objects and boxes."""
    keep = {n: o for n, o in ctx.world.objects.items() if n == obj or n in avoid or not o.movable}
    world = dc.replace(ctx.world, objects=keep)
    return make_scene(world, obj, goal_samples=ctx.samples[obj], obstacle_samples=ctx.samples)


def corridor_hits(ctx: RearrangementContext, obj: str, avoid: Sequence[str], direction: float) -> int:
    """How many movable objects (not ``obj``, not avoided) have a sample outline in the hand's
    corridor for pushing ``obj`` along ``direction``: a strip as wide as the open hand from the
    object back along -direction :data:`CORRIDOR` m."""
    x, y = ctx.world.object(obj).pose[:2]
    c, s = math.cos(direction), math.sin(direction)
    back = np.array([x - CORRIDOR * c, y - CORRIDOR * s])
    n = np.array([-s, c]) * CORRIDOR_HALF_WIDTH
    strip = shapely.Polygon([back + n, back - n, np.array([x, y]) - n, np.array([x, y]) + n])
    return sum(strip.intersects(ctx.footprint(m)) for m in ctx.movable if m != obj and m not in avoid)


def ranked_directions(ctx: RearrangementContext, obj: str, avoid: Sequence[str], preferred: np.ndarray
                      ) -> np.ndarray:
    """The ``preferred`` directions ordered by :func:`corridor_hits` (fewest first; ties keep the
    order of ``preferred``)."""
    hits = [corridor_hits(ctx, obj, avoid, float(d)) for d in preferred]
    return np.asarray(preferred, dtype=float)[np.argsort(hits, kind="stable")]


def _approach(model, X_WH0: RigidTransform, q0: np.ndarray, lift: float) -> np.ndarray | None:
    """Joint waypoints from up to ``lift`` above X_WH0 straight down to ``q0`` (at X_WH0), free of
    the fixed world, or None. Solved upwards from ``q0`` (each waypoint tracked from the one below),
    so the path ends in the grasp's own configuration without a jump into it; where the arm cannot
    rise the whole lift (out of reach, or a shelf above), as high as it can if that is at least
    :data:`MIN_RETREAT`."""
    up = model.straight_path(X_WH0, [0.0, 0.0, 1.0], lift, step=APPROACH_STEP, q_seed=q0,
                             max_joint_step=0.3, restarts=IK_RESTARTS, first_restarts=IK_RESTARTS)
    if len(up.q) < 2 or np.max(np.abs(up.q[0] - q0)) > 0.3:
        return None
    q = np.vstack([q0[None], up.q[1:]])
    free, bad = model.path_collision_free(q)
    if not free:
        q = q[:bad + 1]
    if (len(q) - 1) * APPROACH_STEP < min(lift, MIN_RETREAT) - 1e-9:
        return None
    return q[::-1]


def _way_in(ctx: RearrangementContext, obj: str, model, plan: GraspPlan
            ) -> tuple[np.ndarray, np.ndarray, float] | str:
    """How the hand comes to the grasp's start: (descent, move-in, back). The GoTo ends at the
    descent's first configuration with the GoTo's preshape, whose fingers must be clear of every
    place the object's samples put it there; straight down onto the start where that holds, else
    down onto a pose ``back`` m (:data:`BACK_OFFS`) behind it and horizontally in (under a shelf,
    where the hand cannot rise above the object). The move-in is (1, 7) without a back-off."""
    lift = ctx.approach_lifts(obj)[0]
    reached = {obj: ctx.samples[obj]}
    X0, q0 = plan.X_WH[0], plan.q_arm[0]
    descent = _approach(model, X0, q0, lift)
    if descent is not None and ctx.goto.config_free(descent[0], reached):
        return descent, q0[None], 0.0
    theta = float(plan.X_Wh_start[2])
    u = np.array([math.cos(theta), math.sin(theta), 0.0])
    why = ("no collision-free straight approach from above to the grasp's start" if descent is None
           else "no approach whose start is clear of the object for the hand's GoTo preshape")
    for back in BACK_OFFS:
        out = model.straight_path(X0, -u, back, step=APPROACH_STEP, q_seed=q0, max_joint_step=0.3,
                                  restarts=IK_RESTARTS, first_restarts=IK_RESTARTS)
        if not out.success or np.max(np.abs(out.q[0] - q0)) > 0.3:
            continue
        move_in = np.vstack([out.q[:0:-1], q0[None]])
        if not model.path_collision_free(move_in)[0]:
            continue
        X_back = RigidTransform(X0.rotation(), X0.translation() - back * u)
        descent = _approach(model, X_back, move_in[0], lift)
        if descent is not None and ctx.goto.config_free(descent[0], reached):
            return descent, move_in, back
    return why


def _in_hand(plan: GraspPlan, X_WO_end: np.ndarray, z_hand: float, z_obj: float) -> RigidTransform:
    """X_HO: the object at planar pose X_WO_end (on its support at z_obj) in the hand frame at the
    plan's end (palm centre at z_hand)."""
    X_WH = push_hand_pose([plan.X_Wh_end[0], plan.X_Wh_end[1], z_hand], plan.X_Wh_end[2])
    X_WO = RigidTransform(RotationMatrix.MakeZRotation(float(X_WO_end[2])),
                          [float(X_WO_end[0]), float(X_WO_end[1]), z_obj])
    return X_WH.inverse() @ X_WO


def plan_grasp_action(ctx: RearrangementContext, obj: str, avoid: Sequence[str], *, push: bool = True,
                      skip: int = 0, square: bool = False) -> ActionPlan:
    """PushGrasp (``push``) or the static grasp of ``obj`` (goal: in the hand) with ``avoid``'s
    objects untouchable; an :class:`ActionPlan` or a failure with the planner's reason. ``skip``:
    how many valid grasps to pass over (each in another direction; Reconfigure's alternatives).
    ``square``: only grasps within :data:`MAX_FACE_MISALIGNMENT` of square to a non-round object's
    faces (PickUp's, whose placement assumes the hold X_HO; a goal in the hand only needs holding)."""
    kind = "push_grasp" if push else "static_grasp"
    # a grasp does not depend on the NGR: branches of the search share it
    return ctx.memoised((kind, obj, tuple(sorted(avoid)), skip, square), _plan_grasp,
                        ctx, obj, avoid, push, skip, kind, square)


def _plan_grasp(ctx: RearrangementContext, obj: str, avoid: Sequence[str], push: bool, skip: int, kind: str,
                square: bool = False) -> ActionPlan:
    t0 = time.perf_counter()
    o = ctx.world.object(obj)
    if not o.type.graspable:
        return _done(ctx, kind, failed(kind, obj, f"{obj} ({o.type.name}) is not graspable"), t0)
    planner = ctx.grasp_planner(obj)
    scene = grasp_scene(ctx, obj, avoid)
    # the planner's radial preference, then the thesis' ranking by objects in the way (the static
    # grasp searches the same directions in the same order)
    preferred = candidate_directions(ctx.world, scene.goal_samples[0], N_DIRECTIONS)
    directions = ranked_directions(ctx, obj, avoid, preferred)
    if square and not push:  # a static grasp holds the samples as they stand: drop the others first
        yaws = ctx.samples[obj][:, 2]
        directions = np.array([d for d in directions
                               if face_misalignment(o.type, yaws - d) <= MAX_FACE_MISALIGNMENT])
        if not len(directions):
            return _done(ctx, kind, failed(kind, obj, f"no direction holds {obj} within "
                                           f"{math.degrees(MAX_FACE_MISALIGNMENT):.0f} deg of square"), t0)
    reason = ""
    tries = 0
    while tries < MAX_PLANS + skip:
        plan = (plan_push_grasp(planner, scene, directions=directions) if push
                else plan_static_grasp(planner, scene, directions=directions))
        if not plan.success:
            reason = plan.reason if not reason else f"{reason}; then {plan.reason}"
            break
        turn, motion = 0.0, None
        if square and push:  # where the push leaves the samples (before the arm's IK, the costly part)
            motion = predict_motion(planner, scene, plan, every=NU_STEP)
            turn = face_misalignment(o.type, motion[:, -1, 2] - plan.X_Wh_end[2])
        if turn > MAX_FACE_MISALIGNMENT:
            # not a try: the next direction (the ranking's next) may hold the object squarely
            reason = (f"the hand would close on {obj} {math.degrees(turn):.0f} deg from square to its faces "
                      f"(at most {math.degrees(MAX_FACE_MISALIGNMENT):.0f})")
            directions = _without(directions, plan.direction)
            if not len(directions):
                break
            continue
        tries += 1
        action = _action(ctx, obj, kind, planner, scene, plan, motion)
        if not isinstance(action, str) and action.penetrated:
            action = _narrower(ctx, obj, kind, planner, scene, plan, action, push)
        if isinstance(action, str):
            reason = action
        elif set(action.penetrated) & set(avoid):
            hit = sorted(set(action.penetrated) & set(avoid))
            reason = f"the grasp would disturb avoided object(s) {', '.join(hit)}"
        elif skip == 0:
            return _done(ctx, kind, action, t0)
        else:
            skip -= 1
            reason = "no other grasp"
        directions = _without(directions, plan.direction)
        if not len(directions):
            break
    return _done(ctx, kind, failed(kind, obj, reason or "no grasp"), t0)


def _narrower(ctx: RearrangementContext, obj: str, kind: str, planner, scene: GraspScene, plan: GraspPlan,
              action: ActionPlan, push: bool) -> ActionPlan:
    """``action``, or the same direction's grasp from a narrower preshape where that disturbs fewer
    objects. The planner prefers the widest preshape that captures the samples; its fingers, from
    nearly flat in the palm plane, sweep up to 15 cm beside the object as they close
    (:func:`finger_sweep`), through neighbours a narrower hand would leave alone."""
    best = action
    for k, p in enumerate(planner.preshapes):
        if p.proximal <= plan.preshape.proximal or not best.penetrated:
            continue
        narrow = copy.copy(planner)
        narrow.preshapes = list(planner.preshapes[k:])
        alt = (plan_push_grasp(narrow, scene, directions=np.array([plan.direction])) if push
               else plan_static_grasp(narrow, scene, directions=np.array([plan.direction])))
        if not alt.success:
            break  # narrower preshapes capture less
        # the approach's IK only where the hand's planar sweep alone leaves fewer objects disturbed
        motion = predict_motion(planner, scene, alt, every=NU_STEP) if push else None
        nu = np.transpose(motion, (1, 0, 2)) if push else ctx.samples[obj][None]
        closed = closed_preshape(ctx, obj, alt.preshape)
        planar = _planar_disturbed(ctx, obj, planner, alt, closed, nu)
        if len(planar) >= len(best.penetrated):
            continue
        other = _action(ctx, obj, kind, planner, scene, alt, motion=motion, planar=planar)
        if not isinstance(other, str) and len(other.penetrated) < len(best.penetrated):
            best = other
    return best


def _without(directions: np.ndarray, direction: float) -> np.ndarray:
    """``directions`` (rad) less ``direction`` (modulo a turn)."""
    return directions[np.abs(np.angle(np.exp(1j * (directions - direction)))) > 1e-9]


def _action(ctx: RearrangementContext, obj: str, kind: str, planner, scene: GraspScene, plan: GraspPlan,
            motion: np.ndarray | None = None, planar: list[str] | None = None) -> ActionPlan | str:
    """The grasp ``plan`` as an action (or why not); ``motion``: its samples' predicted push
    (:func:`predict_motion` every NU_STEP), ``planar``: its :func:`_planar_disturbed` with no
    back-off, if already known."""
    model = planner.models[plan.preshape]
    way_in = _way_in(ctx, obj, model, plan)
    if isinstance(way_in, str):
        return way_in
    descent, move_in, back = way_in
    o = ctx.world.object(obj)
    closed = closed_preshape(ctx, obj, plan.preshape)
    segments = [Segment(descent, plan.preshape, "approach")]
    if back > 0:
        segments.append(Segment(move_in, plan.preshape, "approach"))
    if kind == "push_grasp":
        segments.append(Segment(plan.q_arm, plan.preshape, "push", pushed=obj))
        if motion is None:
            motion = predict_motion(planner, scene, plan, every=NU_STEP)  # (n, k, 3)
        nu = np.transpose(motion, (1, 0, 2))
    else:
        segments.append(Segment(plan.q_arm, plan.preshape, "approach"))
        nu = ctx.samples[obj][None]
    segments.append(Segment(plan.q_arm[-1:], closed, "close", held=obj))
    q_path = np.vstack([descent, move_in[1:], plan.q_arm[1:]])
    def volume():
        return union([ctx.robot_volume(plan.preshape, q_path), ctx.robot_volume(closed, plan.q_arm[-1:]),
                      ctx.object_volume(obj, nu.reshape(-1, 3))])

    # where the close leaves the samples (drawn in, and the other end of what it may do)
    drawn, extremes = held_in_world(o.type, plan.X_Wh_end, nu[-1], closed,
                                    (-scene.push_height, o.type.height - scene.push_height))
    nu = np.concatenate([nu, drawn[None]])  # the close draws the object in: nu's last step
    z_hand = o.z + scene.push_height
    X_HO = _in_hand(plan, drawn[0], z_hand, o.z)
    action = ActionPlan(success=True, planner=kind, action=kind, object=obj, segments=segments, nu=nu,
                        in_hand=True, X_HO=X_HO, volume_fn=volume,
                        info={"direction": plan.direction, "push_distance": plan.push_distance,
                              "aperture": plan.aperture, "preshape": plan.preshape, "closed": closed,
                              "X_Wh_start": plan.X_Wh_start, "X_Wh_end": plan.X_Wh_end,
                              "held_extremes": extremes})
    action.penetrated = _disturbed(ctx, obj, planner, plan, closed, nu, q_path, back,
                                   planar if back == 0.0 else None)
    return action


def _disturbed(ctx: RearrangementContext, obj: str, planner, plan: GraspPlan, closed: Preshape,
               nu: np.ndarray, q_path: np.ndarray, back: float = 0.0, planar: list[str] | None = None
               ) -> list[str]:
    """The movable objects the grasp may disturb: :func:`_planar_disturbed`'s (``planar``, if
    known), and those the arm's links (no hand) come near along ``q_path``, from the voxel volumes."""
    hits = _planar_disturbed(ctx, obj, planner, plan, closed, nu, back) if planar is None else planar
    arm = ctx.arm_penetrated(q_path, exclude=[obj])
    return list(dict.fromkeys([*hits, *arm]))


def _planar_disturbed(ctx: RearrangementContext, obj: str, planner, plan: GraspPlan, closed: Preshape,
                      nu: np.ndarray, back: float = 0.0) -> list[str]:
    """The movable objects that the hand's planar sweep (its footprint at every height of the hand,
    swept from ``back`` m behind the push's start, where the hand comes down, to the push's end) or
    the pushed object's outlines over nu overlap, exactly, and those the closing fingers sweep
    through (:func:`finger_sweep` at the push's end). Needs no arm path: with ``back`` = 0 (the
    shortest sweep) a lower bound of :func:`_disturbed` before the approach is solved."""
    o = ctx.world.object(obj)
    distance = float(np.hypot(*(plan.X_Wh_end[:2] - plan.X_Wh_start[:2])))
    X_Wh0 = np.asarray(plan.X_Wh_start, dtype=float).copy()
    X_Wh0[:2] -= back * np.array([math.cos(X_Wh0[2]), math.sin(X_Wh0[2])])
    hand = list(swept_hand(stack_polygons(planner.full_polygons[plan.preshape]), X_Wh0, distance + back))
    band = (-planner.push_height, 0.3)
    hand.append(finger_sweep_in_world(plan.X_Wh_end, plan.preshape, closed, band))
    outline = o.type.section()
    pushed_object = list(place_many(outline, nu.reshape(-1, 3)))
    z_range = (o.z, o.z + planner.push_height + band[1])
    return ctx.planar_hits([*hand, *pushed_object], z_range, exclude=[obj])


def _done(ctx: RearrangementContext, kind: str, action: ActionPlan, t0: float) -> ActionPlan:
    action.timings["total"] = time.perf_counter() - t0
    return action


def plan_push_grasp_action(ctx: RearrangementContext, obj: str, avoid: Sequence[str], skip: int = 0,
                           square: bool = False) -> ActionPlan:
    """PushGrasp of ``obj`` into the hand (see the module docstring and :func:`plan_grasp_action`)."""
    return plan_grasp_action(ctx, obj, avoid, push=True, skip=skip, square=square)


def plan_static_grasp_action(ctx: RearrangementContext, obj: str, avoid: Sequence[str], skip: int = 0,
                             square: bool = False) -> ActionPlan:
    """The static (uncertainty-TSR) grasp of ``obj`` (see the module docstring and
    :func:`plan_grasp_action`)."""
    return plan_grasp_action(ctx, obj, avoid, push=False, skip=skip, square=square)
