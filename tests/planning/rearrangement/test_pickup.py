"""PickUp: grasp, lift, held transfer, place, open, retreat; the object held where it should be, the
final samples in the goal and off the NGR, unliftable objects refused, avoided objects respected.

Until the lead's grasp actions land, the grasp is a simple one written here: the palm vertical at
push height just behind the object, facing it radially from the robot, approached from above."""

import math

import numpy as np
import pytest
from pydrake.math import RigidTransform, RotationMatrix

from drake_push.capture.region import PUSH_HEIGHT
from drake_push.core.errors import InputError
from drake_push.core.robot_facts import Preshape
from drake_push.planning.goto import HeldObject
from drake_push.planning.rearrangement.action import (
    SEGMENT_LABELS,
    ActionPlan,
    AwayGoal,
    InHand,
    PoseGoal,
    Segment,
    failed,
)
from drake_push.planning.rearrangement.context import RearrangementContext
from drake_push.planning.rearrangement.grasp import plan_static_grasp_action
from drake_push.planning.rearrangement.pickup import PLACE_DROP, plan_pickup
from drake_push.planning.volumes import object_volume
from drake_push.plant.kinematics import push_hand_pose
from drake_push.scenario.resolve import build_world
from drake_push.scenario.schema import loads_scenario

SCENE = """
name: pickup_table
robot:
  base: {xyz: [0.0, 0.0, 0.60], rpy_deg: [0, 0, 0]}
furniture:
  - {name: table, type: table, pose: {x: 0.85, y: 0.0, theta_deg: 0}}
objects:
  - {name: can, type: soda_can, pose: {x: 0.75, y: -0.20, theta_deg: 0}}
  - {name: bottle, type: juice_bottle, pose: {x: 0.80, y: 0.02, theta_deg: 0}}
  - {name: box, type: poptart_box, pose: {x: 0.95, y: -0.20, theta_deg: 10}}
  - {name: big_box, type: large_box, pose: {x: 1.05, y: 0.30, theta_deg: 0}}
"""

PUSH = Preshape(0.0, 0.5)
CLOSED = Preshape(0.0, 1.0)
#: Palm centre to the object's axis in the test grasp (m).
REACH = 0.08


def simple_grasp(ctx: RearrangementContext, obj: str, avoid) -> ActionPlan:
    """The hand palm-vertical at push height REACH behind the object, facing it radially from the
    robot's base, lowered 0.12 m onto that pose, then closed."""
    o = ctx.world.object(obj)
    x, y, th = o.pose
    b = ctx.world.X_WB.translation()
    d = math.atan2(y - b[1], x - b[0])
    X_WO = RigidTransform(RotationMatrix.MakeZRotation(th), [x, y, o.z])
    X_WH = push_hand_pose([x - REACH * math.cos(d), y - REACH * math.sin(d), o.z + PUSH_HEIGHT], d)
    above = RigidTransform(X_WH.rotation(), X_WH.translation() + np.array([0.0, 0.0, 0.12]))
    path = ctx.model(PUSH).straight_path(above, np.array([0.0, 0.0, -1.0]), 0.12, step=0.03)
    if not path.success:
        return failed("static_grasp", obj, path.reason)
    s = ctx.samples[obj]
    return ActionPlan(success=True, planner="test", action="static_grasp", object=obj,
                      segments=[Segment(path.q, PUSH, "approach"),
                                Segment(path.q[-1:], CLOSED, "close", held=obj)],
                      nu=np.stack([s, s]), in_hand=True, X_HO=X_WH.inverse() @ X_WO,
                      volume=ctx.goto.path_volume(path.q) | ctx.object_volume(obj, s))


@pytest.fixture(scope="module")
def ctx():
    return RearrangementContext(build_world(loads_scenario(SCENE)))


def _check_plan(ctx, plan: ActionPlan, obj: str):
    labels = [s.label for s in plan.segments]
    assert labels[-6:] == ["close", "lift", "transfer", "place", "open", "retreat"]
    order = [SEGMENT_LABELS.index(lb) for lb in labels]
    assert order == sorted(order)
    for s in plan.segments:
        assert s.held == (obj if s.label in ("close", "lift", "transfer", "place") else None)
    for a, b in zip(plan.segments, plan.segments[1:], strict=False):  # one continuous joint path
        np.testing.assert_allclose(a.q[-1], b.q[0], atol=1e-9)
    # the hand opens back to the grasp's preshape, not wide open (straight fingers reach into neighbours)
    opened = plan.info["grasp_info"].get("preshape", plan.segments[-1].preshape)
    assert plan.segments[-1].preshape == opened == plan.segments[-2].preshape
    lift = next(s for s in plan.segments if s.label == "lift")
    assert plan.segments[-2].preshape.proximal < lift.preshape.proximal
    assert plan.action == "pickup" and plan.object == obj and not plan.in_hand
    # each sample where the close draws it, and the other end of what the close may do with it
    # (the same pose once)
    n = len(ctx.samples[obj]) * (2 if "held_extremes" in plan.info["grasp_info"] else 1)
    assert plan.nu.ndim == 3 and plan.nu.shape[2] == 3 and 1 <= plan.nu.shape[1] <= n
    # the held object under the hand at the place segment's end, PLACE_DROP above the support
    closed = ctx.model(plan.segments[-3].preshape)
    X_WO = closed.hand_pose(plan.segments[-3].q[-1]) @ plan.info["X_HO"]
    sup = ctx.world.supports[plan.info["support"]]
    assert abs(X_WO.translation()[2] - (sup.z + PLACE_DROP)) < 2e-3
    np.testing.assert_allclose(X_WO.translation()[:2], plan.final_samples[0, :2], atol=2e-3)
    # volume: the placed object in it; timings by part
    placed = object_volume(ctx.world.object(obj).type, plan.final_samples, sup.z, ctx.grid)
    assert plan.full_volume() is not None and plan.full_volume().intersects(placed)
    assert not (placed.occupancy & ~plan.full_volume().occupancy).any()
    assert obj not in plan.penetrated
    assert {"grasp", "placements", "place", "goto", "volume", "total"} <= set(plan.timings)
    assert plan.timings["total"] >= plan.timings["grasp"] + plan.timings["goto"]


def test_pickup_of_a_can_out_of_the_ngr(ctx):
    ngr = ctx.volumes["can"].union(ctx.volumes["bottle"])
    plan = plan_pickup(ctx, "can", AwayGoal(ngr), [], grasp=simple_grasp)
    assert plan.success, plan.reason
    _check_plan(ctx, plan, "can")
    placed = object_volume(ctx.world.object("can").type, plan.final_samples, ctx.world.objects["can"].z,
                           ctx.grid)
    assert not placed.intersects(ngr)
    assert plan.info["support"] == "table/top" and plan.info["grasp"] == "static_grasp"
    np.testing.assert_allclose(plan.info["placement"], plan.final_samples.mean(axis=0), atol=1e-12)
    # a round object: the palm at the placement points radially from the robot
    assert next(s for s in plan.segments if s.label == "close").preshape == CLOSED
    X_WH = ctx.model(CLOSED).hand_pose(plan.segments[-3].q[-1])
    z = X_WH.rotation().matrix()[:, 2]
    p = X_WH.translation()
    assert abs(z[2]) < 1e-2
    assert abs(math.remainder(math.atan2(z[1], z[0]) - math.atan2(p[1], p[0]), 2 * math.pi)) < 0.05
    # lift, transfer and place are free of the furniture with the can in the hand
    held = HeldObject("can", plan.info["X_HO"])
    for seg in plan.segments:
        if seg.label in ("transfer", "place"):
            assert ctx.goto.path_free(seg.q, ignored=ctx.movable, held=held)


def test_pickup_to_a_pose_goal(ctx):
    goal = PoseGoal((0.72, 0.22, 0.0), "table/top", tol_xy=0.03)
    plan = plan_pickup(ctx, "can", goal, [], grasp=simple_grasp)
    assert plan.success, plan.reason
    _check_plan(ctx, plan, "can")
    assert goal.contains(plan.final_samples)


def test_pickup_with_the_static_grasp_action(ctx):
    """The lead's static (uncertainty-TSR) grasp, as the pick-and-place planner uses it."""
    plan = plan_pickup(ctx, "box", AwayGoal(ctx.volumes["box"]), [], grasp=plan_static_grasp_action)
    assert plan.success, plan.reason
    _check_plan(ctx, plan, "box")
    assert plan.info["grasp"] == "static_grasp"
    placed = object_volume(ctx.world.object("box").type, plan.final_samples, ctx.world.objects["box"].z,
                           ctx.grid)
    assert not placed.intersects(ctx.volumes["box"])


def test_residual_uncertainty_in_the_hand_is_carried_to_the_placement(ctx):
    rng = np.random.default_rng(3)

    def spread_grasp(c, obj, avoid):
        g = simple_grasp(c, obj, avoid)
        mean = g.nu[-1][0]
        s = mean + np.column_stack([rng.normal(0, 0.005, (8, 2)), rng.normal(0, 0.05, 8)])
        g.nu = np.stack([s, s])
        return g

    plan = plan_pickup(ctx, "can", AwayGoal(ctx.volumes["can"]), [], grasp=spread_grasp)
    assert plan.success, plan.reason
    start, end = plan.nu[1], plan.final_samples

    def pairwise(a):
        return np.linalg.norm(a[:, None, :2] - a[None, :, :2], axis=-1)

    np.testing.assert_allclose(pairwise(start), pairwise(end), atol=1e-9)
    assert np.ptp(end[:, 0]) > 0.005  # spread, not collapsed onto one pose


def test_an_unliftable_object_fails_with_a_reason(ctx):
    plan = plan_pickup(ctx, "big_box", AwayGoal(ctx.volumes["big_box"]), [], grasp=simple_grasp)
    assert not plan.success and "not liftable" in plan.reason
    assert plan.action == "pickup" and plan.object == "big_box"


def test_failures_carry_their_reasons(ctx):
    def no_grasp(c, obj, avoid):
        return failed("static_grasp", obj, "no capture")

    plan = plan_pickup(ctx, "can", AwayGoal(ctx.volumes["can"]), [], grasp=no_grasp)
    assert not plan.success and plan.reason == "grasp: no capture"
    everywhere = ctx.grid.empty()
    everywhere.occupancy[...] = True
    plan = plan_pickup(ctx, "can", AwayGoal(everywhere), [], grasp=simple_grasp)
    assert not plan.success and "no stable placement" in plan.reason
    with pytest.raises(InputError):
        plan_pickup(ctx, "can", InHand(), [], grasp=simple_grasp)


def test_an_avoided_object_in_the_only_corridor(ctx):
    """The can goes across the bottle (0.20 m tall): with the bottle avoided, the plan lifts it over,
    goes around or fails; it never touches the bottle."""
    goal = PoseGoal((0.75, 0.22, 0.0), "table/top", tol_xy=0.03)
    free = plan_pickup(ctx, "can", goal, [], grasp=simple_grasp)
    assert free.success, free.reason
    plan = plan_pickup(ctx, "can", goal, ["bottle"], grasp=simple_grasp, max_placements=3)
    if plan.success:
        _check_plan(ctx, plan, "can")
        assert "bottle" not in plan.penetrated
        # independently: the transfer, can in hand, is free of the bottle in the exact checker
        transfer = next(seg for seg in plan.segments if seg.label == "transfer")
        others = [n for n in ctx.movable if n not in ("bottle", "can")]
        assert ctx.goto.path_free(transfer.q, ignored=others, held=HeldObject("can", plan.info["X_HO"]))
    else:
        assert "bottle" in plan.reason
