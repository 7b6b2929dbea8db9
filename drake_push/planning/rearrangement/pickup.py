"""PickUp (thesis 4.2.4): grasp an object, lift it, carry it to a stable pose elsewhere and put it down.

The thesis implements PickUp as a push-grasp followed by a GoTo; the pick-and-place planner uses it
with a static grasp instead. Here the grasp is a callable (``plan_push_grasp_action`` or
``plan_static_grasp_action``) returning an in-hand :class:`ActionPlan` whose last segment closes the
hand; then

* ``lift``: the hand straight up until the held object clears the other objects on its support
  (:func:`carry_height`), the object held;
* ``transfer``: GoTo with the object in the hand (:class:`~drake_push.planning.goto.HeldObject`) to
  the hand pose above the placement, through movable objects if blocked (they are reported);
* ``place``: straight down until the object's base is :data:`PLACE_DROP` above the support (the
  held object may not touch the support in the collision checks);
* ``open``: the hand opens back to the grasp's preshape (not wide open: the straight fingers would
  reach 15 cm further, into the neighbours), the object is released;
* ``retreat``: the open hand straight up until it is above the object's top
  (:func:`~drake_push.planning.rearrangement.action.retreat_height`).

Placements come from :func:`~drake_push.planning.rearrangement.placement.stable_placements`, tried
in their order (at most ``max_placements``). The hand at a placement: X_WH = X_WO * X_HO^-1 with
X_HO the grasp's (the palm stays vertical, the object upright). Round objects may turn in place, so
their yaw at the placement is chosen to point the palm radially from the robot's base (the easiest
hand pose for IK); for other objects the hand's yaw follows the placement's yaw.

Uncertainty: the hand holds the object rigidly from the grasp's close, X_HO being where the close
draws the first final sample (against the palm, centred between the fingers:
:func:`~drake_push.capture.grasp.held_poses`). Each final sample, and the other end of what the
close may do with it (centring stopped short, a flat face jammed short of the palm:
:func:`~drake_push.capture.grasp.held_extremes`), keeps its planar offset from that hold in the
hand's frame, so the placed samples are the placement pose (the hold's) with that spread.

Volume: the grasp's volume, Volume(robot + held object, tau) of lift, transfer and place (with the
hand at the grasp's closed preshape), Volume(robot) of the retreat (open hand) and Volume(o, nu[-1])
on the placement's support. It must miss avoidVol; FindPenetrated reports the others. (The transfer's
collision checks use the GoTo planner's model, whose hand is open: the BarrettHand's open fingers lie
in the palm plane; the volumes use the closed hand.)

Measured cost (2 shared cores, after the grasp planners are built): with the static grasp action,
0.25-0.7 s per PickUp on a table and in ``clutter_shelf.yaml`` (grasp 0.1-0.35 s, lift/place/retreat
IK 0.04-0.23 s, transfer GoTo 3-60 ms, volumes 0.03-0.2 s per placement tried, placements ~10 ms).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix

from drake_push.core import se2
from drake_push.core.errors import InputError
from drake_push.core.objects import is_round
from drake_push.core.robot_facts import PUSH_PRESHAPE, Preshape
from drake_push.planning.goto import HeldObject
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
from drake_push.planning.rearrangement.context import GOTO_CHECKS, IK_RESTARTS, RearrangementContext
from drake_push.planning.rearrangement.grasp import finger_sweep_in_world
from drake_push.planning.rearrangement.placement import Placement, stable_placements
from drake_push.planning.volumes import Volume, object_volume

#: The least height (m) the hand lifts the object before the transfer (and lowers it onto the
#: placement), and the clearance (m) it keeps over the other objects on the support and under a
#: shelf above.
LIFT_HEIGHT = 0.10
CARRY_CLEARANCE = 0.04


def carry_height(ctx: RearrangementContext, obj: str, support: str) -> float:
    """How high (m) to lift ``obj`` off ``support`` (or lower it onto it) so that it passes over the
    other objects standing there, as far as the support's clearance allows."""
    o = ctx.world.object(obj)
    others = [m.type.height for n, m in ctx.world.objects.items() if n != obj and m.support.name == support]
    want = max(LIFT_HEIGHT, max(others, default=0.0) + CARRY_CLEARANCE)
    room = ctx.world.supports[support].clearance - o.type.height - CARRY_CLEARANCE
    return max(0.0, min(want, room))

#: IK step (m) of the vertical moves (the joints change little along them).
VERTICAL_STEP = 0.05

#: Height (m) of the object's base above the support where the hand lets it go.
PLACE_DROP = 0.005


#: Object poses drawn along the transfer in nu (besides its ends).
TRANSFER_STEPS = 4

GraspFn = Callable[[RearrangementContext, str, Sequence[str]], ActionPlan]


def plan_pickup(ctx: RearrangementContext, obj: str, goal: Goal, avoid: Sequence[str], *,
                grasp: GraspFn, seed: int = 0, max_placements: int = 8, skip: int = 0) -> ActionPlan:
    """PickUp(o, G, avoidVol): ``grasp`` ``obj``, carry it to a placement satisfying ``goal`` (an
    :class:`AwayGoal` or a :class:`PoseGoal`) and put it down, missing the ``avoid`` objects' volumes
    (see the module docstring). A failure says why (the deepest failure over the placements tried).
    ``timings``: "grasp", "placements", "place" (IK of lift, place and retreat), "goto", "volume",
    "total" (s). ``info``: "placement" (x, y, theta), "support", "grasp" (its kind), "X_HO" (the
    hold during lift, transfer and place), "grasp_info", "transfer_through_movable"."""
    t0 = time.perf_counter()
    timings: dict[str, float] = {}
    o = ctx.world.object(obj)
    avoid = [a for a in avoid if a != obj]
    if isinstance(goal, InHand):
        raise InputError("PickUp: the goal must be a placement (PoseGoal or AwayGoal), not the hand")
    if not o.movable:
        return _fail(obj, f"{obj} is immovable", timings, t0)
    if not o.type.liftable:
        return _fail(obj, f"{obj} ({o.type.name}) is not liftable", timings, t0)

    ts = time.perf_counter()
    g = grasp(ctx, obj, avoid)
    timings["grasp"] = time.perf_counter() - ts
    if not g.success:
        return _fail(obj, f"grasp: {g.reason}", timings, t0)
    if not (g.in_hand and g.X_HO is not None and g.segments and g.segments[-1].label == "close"):
        raise InputError("PickUp: the grasp must end with the object in the hand (a 'close' segment, X_HO)")

    ts = time.perf_counter()
    placements = stable_placements(ctx, obj, goal, avoid, seed=seed)
    timings["placements"] = time.perf_counter() - ts
    if not placements:
        return _fail(obj, f"no stable placement of {obj} {goal.describe()}", timings, t0)

    closed = g.segments[-1].preshape
    held = HeldObject(obj, g.X_HO)
    q_grasp = g.q_end
    model = ctx.model(PUSH_PRESHAPE)  # IK and the furniture's check: the fingers do not matter here
    X_WH_grasp = model.hand_pose(q_grasp)
    offsets = _in_hand_offsets(g)

    ts = time.perf_counter()
    lift = _straight(ctx, model, X_WH_grasp, +1.0, carry_height(ctx, obj, o.support.name), q_grasp, held,
                     avoid, skip_first=True)
    timings["place"] = time.perf_counter() - ts
    if isinstance(lift, str):
        return _fail(obj, f"lift: {lift}", timings, t0)
    lift[0] = q_grasp

    best = (-1, "")
    shoving = None  # the first plan whose opening hand disturbs a neighbour: the last resort
    for k, pl in enumerate(placements[:max_placements]):
        plan, depth, reason = _try_placement(ctx, obj, goal, avoid, g, pl, model, held, lift, offsets,
                                             closed, seed + k, timings)
        if plan is not None and plan.info["shoves"]:
            shoving = shoving or plan
            reason = f"the hand opening there would shove {', '.join(plan.info['shoves'])}"
            plan, depth = None, 4
        if plan is not None and skip:  # Reconfigure's alternatives: another placement
            skip -= 1
            continue
        if plan is not None:
            timings["total"] = time.perf_counter() - t0
            plan.timings = timings
            return plan
        if depth > best[0]:
            best = (depth, f"placement {k} at ({pl.pose[0]:.2f}, {pl.pose[1]:.2f}) on {pl.support}: {reason}")
    if shoving is not None and not skip:  # its neighbours are moved first
        timings["total"] = time.perf_counter() - t0
        shoving.timings = timings
        return shoving
    tried = min(len(placements), max_placements)
    return _fail(obj, f"no placement of {tried} worked; deepest failure: {best[1]}", timings, t0)


def _fail(obj: str, reason: str, timings: dict[str, float], t0: float) -> ActionPlan:
    timings["total"] = time.perf_counter() - t0
    return failed("pickup", obj, reason, timings)


def _add(timings: dict[str, float], key: str, t: float) -> None:
    timings[key] = timings.get(key, 0.0) + time.perf_counter() - t


def _try_placement(ctx, obj, goal, avoid, g: ActionPlan, pl: Placement, model, held: HeldObject,
                   lift: np.ndarray, offsets: np.ndarray, closed: Preshape, seed: int, timings
                   ) -> tuple[ActionPlan | None, int, str]:
    """The plan through one placement, or (None, how far it got, why not)."""
    o = ctx.world.object(obj)
    ts = time.perf_counter()
    free_yaw = not (isinstance(goal, PoseGoal) and goal.tol_theta < math.pi)
    X_WO = _placement_pose(ctx, o, pl, g.X_HO, free_yaw)
    X_WH = X_WO @ g.X_HO.inverse()
    down = carry_height(ctx, obj, pl.support)
    X_WH_above = RigidTransform(X_WH.rotation(), X_WH.translation() + np.array([0.0, 0.0, down]))
    if not (ctx.wrist.reaches(X_WH_above) and ctx.wrist.reaches(X_WH)):
        _add(timings, "place", ts)
        return None, 1, "place: the hand pose is beyond the arm's reach"
    q_seed = lift[-1].copy()
    # seed: the lift's end turned about the base towards the placement
    q_seed[0] += _wrap(_bearing(ctx, X_WH.translation())
                       - _bearing(ctx, model.hand_pose(lift[-1]).translation()))
    place = _straight(ctx, model, X_WH_above, -1.0, down, q_seed, held, avoid)
    _add(timings, "place", ts)
    if isinstance(place, str):
        return None, 1, f"place: {place}"

    ts = time.perf_counter()
    tr = ctx.goto.plan(lift[-1], place[0], penetrate="if_blocked", avoid=avoid, held=held, seed=seed,
                       time_limit=ctx.goto_time_limit, max_checks=GOTO_CHECKS, compute_volume=False)
    _add(timings, "goto", ts)
    if not tr.success:
        return None, 2, f"transfer: {tr.reason}"

    ts = time.perf_counter()
    opened = model
    # the hand opens to the grasp's preshape, not wide: open fingers reach 15 cm further, into neighbours
    opened_preshape = g.info.get("preshape", PUSH_PRESHAPE)
    X_WH_open = opened.hand_pose(place[-1])
    clearance = ctx.world.supports[pl.support].clearance
    up = retreat_height(o.type.height, X_WH_open.translation()[2] - pl.z, clearance)
    retreat = _straight(ctx, opened, X_WH_open, +1.0, up, place[-1], None, avoid)
    _add(timings, "place", ts)
    if isinstance(retreat, str):
        return None, 3, f"retreat: {retreat}"
    retreat[0] = place[-1]

    ts = time.perf_counter()
    p_final = np.array([X_WO.translation()[0], X_WO.translation()[1], _yaw(X_WO.rotation())])
    final = se2.compose(p_final, offsets)
    held_shapes = ctx.shapes(closed).with_held(o.type, _X_PO(model, g.X_HO))
    placed = object_volume(o.type, final, pl.z, ctx.grid)

    def volume() -> Volume:  # the whole action's, for the NGR: built only when needed
        vols: list[Volume] = [] if g.full_volume() is None else [g.full_volume()]
        vols.append(held_shapes.volume(np.vstack([lift, place, tr.path]), ctx.grid))
        vols.append(ctx.shapes(opened_preshape).volume(retreat, ctx.grid))
        return vols[0].union(*vols[1:], placed)

    # What the action may disturb: what its grasp disturbs (found exactly there), what the transfer
    # (hand and held object) comes near, and what stands where it is placed. The vertical lift,
    # place and retreat stay over the grasp's and the placement's outlines (clear of others in plan
    # view), so their voxels, which reach a few cm around the hand, are left out of this test.
    near = {*ctx.index.penetrated(held_shapes, tr.path, exclude=[obj]),
            *ctx.index.hit_by_volume(placed, exclude=[obj])}
    opening = _opening_hits(ctx, obj, closed, opened_preshape, X_WH_open, pl.z)
    near |= set(opening)
    hit = sorted({*(set(g.penetrated) & set(avoid)), *(a for a in avoid if a in near)})
    penetrated = list(dict.fromkeys([*(n for n in g.penetrated if n not in avoid),
                                     *(n for n in ctx.movable if n in near and n not in avoid)]))
    _add(timings, "volume", ts)
    if hit:
        return None, 4, f"the action's volume overlaps avoided object(s) {', '.join(hit)}"
    if isinstance(goal, AwayGoal) and placed.intersects(goal.ngr):
        return None, 4, "the placed object's volume overlaps the negative goal region"
    if isinstance(goal, PoseGoal) and not goal.contains(final):
        return None, 4, f"the placed samples are not {goal.describe()}"

    # the grasp's steps repeat their samples to the carried count (each final sample and its
    # other end in the hand, :func:`_in_hand_offsets`): nu's steps share one sample count
    nu = [np.resize(r, (len(offsets), 3)) for r in g.nu]
    idx = np.unique(np.linspace(0, len(tr.path) - 1, TRANSFER_STEPS + 2).round().astype(int))
    for q in [lift[-1], *tr.path[idx[1:-1]], place[0]]:
        nu.append(se2.compose(_planar(model.hand_pose(q) @ g.X_HO), offsets))
    nu.append(final)
    segments = [*g.segments,
                Segment(lift, closed, "lift", held=obj),
                Segment(tr.path, closed, "transfer", held=obj),
                Segment(place, closed, "place", held=obj),
                Segment(place[-1:], opened_preshape, "open"),
                Segment(retreat, opened_preshape, "retreat")]
    plan = ActionPlan(success=True, planner="pickup", action="pickup", object=obj, segments=segments,
                      nu=np.stack(nu), in_hand=False, X_HO=None, volume_fn=volume, penetrated=penetrated,
                      info={"placement": p_final, "support": pl.support, "grasp": g.action, "X_HO": g.X_HO,
                            "grasp_info": dict(g.info), "transfer_through_movable": tr.through_movable,
                            "shoves": opening})
    return plan, 5, ""


# ---------------------------------------------------------------------------------------------
# geometry

def _opening_hits(ctx: RearrangementContext, obj: str, closed: Preshape, preshape: Preshape,
                  X_WH: RigidTransform, z_support: float) -> list[str]:
    """The movable objects (not ``obj``) that the fingers opening from ``closed`` to ``preshape``
    (:func:`~drake_push.planning.rearrangement.grasp.finger_sweep`), at the palm-vertical hand pose
    X_WH over a support at ``z_support``, sweep through in plan view: the opening fingers would
    shove them (``validate rearrangement``: a can 12 cm from a placed bottle was shoved 8 cm). They
    count as disturbed; a placement that disturbs none is preferred."""
    p, z_H = X_WH.translation(), X_WH.rotation().matrix()[:, 2]
    X_Wh = np.array([p[0], p[1], math.atan2(z_H[1], z_H[0])])
    band = (z_support - p[2], 0.3)
    prints = finger_sweep_in_world(X_Wh, closed, preshape, band)
    return ctx.planar_hits(prints, (z_support, p[2] + band[1]), exclude=[obj])



def _straight(ctx: RearrangementContext, model, X_WH: RigidTransform, up: float, distance: float,
              q_seed: np.ndarray, held: HeldObject | None, avoid: Sequence[str], skip_first: bool = False
              ) -> np.ndarray | str:
    """Joint waypoints of the hand moving ``distance`` vertically (``up`` = +1 or -1) from X_WH, free
    of the fixed world at the model's preshape and, with the held object, the held object free of it
    too (``skip_first``: the first waypoint is where the object still touches its support); or why
    not. Kept per plan: the search tries the same grasps and placements in many branches."""
    key = ("straight", id(model), X_WH.GetAsMatrix34().round(9).tobytes(), up, round(distance, 9),
           np.asarray(q_seed).round(9).tobytes(), None if held is None else
           (held.name, held.X_HO.GetAsMatrix34().round(9).tobytes()), skip_first)
    out = ctx.memoised(key, _straight_path, ctx, model, X_WH, up, distance, q_seed, held, skip_first)
    return out.copy() if isinstance(out, np.ndarray) else out


def _straight_path(ctx, model, X_WH, up, distance, q_seed, held, skip_first) -> np.ndarray | str:
    path = model.straight_path(X_WH, np.array([0.0, 0.0, up]), distance, step=VERTICAL_STEP,
                               q_seed=q_seed, restarts=IK_RESTARTS, first_restarts=IK_RESTARTS)
    if not path.success:
        return path.reason
    ok, i = model.path_collision_free(path.q)
    if not ok:
        return f"the arm collides with the furniture at waypoint {i}"
    # Vertical moves keep the hand's and the held object's outlines where they are in plan view,
    # where no other object stands (the grasp and the placement made sure): only the furniture can
    # be in the way, for the held object too. (The GoTo's checker holds the hand open: testing the
    # movable objects there would let the open fingers hit the grasped object's neighbours.)
    if held is not None:
        check = path.q[1:] if skip_first else path.q
        if not ctx.goto.path_free(check, ignored=[n for n in ctx.movable if n != held.name], held=held):
            return "the held object collides with the furniture"
    return path.q.copy()


def _placement_pose(ctx: RearrangementContext, o, pl: Placement, X_HO: RigidTransform, free_yaw: bool
                    ) -> RigidTransform:
    """X_WO at the release: the placement, PLACE_DROP above its support; a round object's yaw
    turned (where the goal leaves it free) so that the palm points radially from the robot's base."""
    theta = float(pl.pose[2])
    if free_yaw and is_round(o.type):
        psi_rel = _hand_yaw(X_HO.inverse().rotation())  # the hand's yaw less the object's
        p_W = np.array([pl.pose[0], pl.pose[1], 0.0])
        theta = _bearing(ctx, p_W) - psi_rel
    return RigidTransform(RotationMatrix.MakeZRotation(theta), [pl.pose[0], pl.pose[1], pl.z + PLACE_DROP])


def _bearing(ctx: RearrangementContext, p_W: np.ndarray) -> float:
    b = ctx.world.X_WB.translation()
    return math.atan2(p_W[1] - b[1], p_W[0] - b[0])


def _wrap(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi


def _hand_yaw(R_WH: RotationMatrix) -> float:
    """The world direction (rad) of a palm-vertical hand's palm normal (H's +z)."""
    z = R_WH.matrix()[:, 2]
    return math.atan2(z[1], z[0])


def _yaw(R: RotationMatrix) -> float:
    m = R.matrix()
    return math.atan2(m[1, 0], m[0, 0])


def _planar(X_WO: RigidTransform) -> np.ndarray:
    p = X_WO.translation()
    return np.array([p[0], p[1], _yaw(X_WO.rotation())])


def _in_hand_offsets(g: ActionPlan) -> np.ndarray:
    """Where the object may be in the hand, as planar offsets (n, 3) from the hold X_HO (the first
    final sample's pose), in that pose's frame: the grasp's final samples (drawn in by the close)
    and the other end of what the close may do (``info["held_extremes"]``)."""
    s = g.final_samples
    if not len(s):
        return np.zeros((1, 3))
    extremes = g.info.get("held_extremes")
    if extremes is not None:
        s = np.vstack([s, extremes])
    offsets = se2.relative(g.final_samples[0], s)
    # the close draws the samples to nearly one pose: one of each within 1 mm and 0.01 rad is
    # enough for the placed region (and halves the carried samples' volumes)
    _, first = np.unique(np.round(offsets / [1e-3, 1e-3, 1e-2]), axis=0, return_index=True)
    return offsets[np.sort(first)]


def _X_PO(model, X_HO: RigidTransform) -> np.ndarray:
    """X_PO (4 x 4): the held object in the body P of the hand frame."""
    return (model.robot.hand_frame.GetFixedPoseInBodyFrame() @ X_HO).GetAsMatrix4()
