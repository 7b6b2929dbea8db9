"""The rearrangement playback: the pure timeline of a plan, and the kinematic diagram playing it
(a pushed object moves, a grasped object follows the hand, a released one stays)."""

from __future__ import annotations

import dataclasses as dc
from functools import cache

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from drake_push import DIAGRAMS_DIR
from drake_push.core.errors import InputError
from drake_push.core.robot_facts import WAM_HOME, Preshape
from drake_push.planning.rearrangement.action import ActionPlan, RearrangementPlan, Segment
from drake_push.planning.rearrangement.playback import rearrangement_motion
from drake_push.plant.kinematics import RobotPlanningModel, push_hand_pose
from drake_push.scenario.resolve import load_world
from drake_push.station import add_station, connect_robot_trajectory
from drake_push.systems.rearrangement_source import RearrangedObjects, RearrangementPlanSource

OPEN = Preshape(0.0, 0.3)
CLOSED = Preshape(0.0, 1.2)
#: Fast speeds so a test plays its plan in a few seconds.
#: Hand travel of the synthetic push (m): the palm meets the bottle after 14.5 cm.
PUSH_M = 0.18
FAST = dict(joint_speed=2.0, hand_speed=0.3, push_speed=0.1, grip_s=0.3)


@cache
def table_world():
    return load_world(DIAGRAMS_DIR / "table_push.yaml")


@cache
def synthetic_plan() -> RearrangementPlan:
    """A hand-made plan on ``table_push``: a GoTo to behind the juice bottle ``target``, a
    push-grasp of it (the hand 18 cm along +x, the bottle 3.5 cm, close), then lift, carry 12 cm
    to +y, set down, open, retreat. Hand poses by IK; nothing is collision-checked (it is only played)."""
    world = table_world()
    model = RobotPlanningModel(world, OPEN, include_objects=False)
    bottle = world.object("target")
    z = bottle.z + 0.06
    x0, y0 = bottle.pose[0] - 0.18, bottle.pose[1]

    def ik(x, y, zz, seed):
        r = model.solve_ik(push_hand_pose([x, y, zz], 0.0), q_seed=seed)
        assert r.success, r.reason
        return r.q

    q_above = ik(x0, y0, z + 0.10, WAM_HOME)
    q_start = ik(x0, y0, z, q_above)
    push = [q_start]
    for x in np.linspace(x0, x0 + PUSH_M, 8)[1:]:
        push.append(ik(x, y0, z, push[-1]))
    x1 = x0 + PUSH_M
    q_lift = ik(x1, y0, z + 0.08, push[-1])
    q_carry = ik(x1, y0 + 0.12, z + 0.08, q_lift)
    q_down = ik(x1, y0 + 0.12, z + 0.002, q_carry)
    q_back = ik(x1 - 0.12, y0 + 0.12, z + 0.002, q_down)
    goto = ActionPlan(success=True, action="goto", segments=[
        Segment(np.vstack([WAM_HOME, q_above]), OPEN, "transit"),
        Segment(np.vstack([q_above, q_start]), OPEN, "approach")])
    grasp = ActionPlan(success=True, action="push_grasp", object="target", in_hand=True, segments=[
        Segment(np.array(push), OPEN, "push", pushed="target"),
        Segment(push[-1][None], CLOSED, "close", held="target")],
        nu=np.repeat(bottle.pose[None, None], 2, axis=0) + np.array([[[0, 0, 0]], [[PUSH_M - 0.14, 0, 0]]]))
    place = ActionPlan(success=True, action="pickup", object="target", segments=[
        Segment(np.vstack([push[-1], q_lift]), CLOSED, "lift", held="target"),
        Segment(np.vstack([q_lift, q_carry]), CLOSED, "transfer", held="target"),
        Segment(np.vstack([q_carry, q_down]), CLOSED, "place", held="target"),
        Segment(q_down[None], OPEN, "open"),
        Segment(np.vstack([q_down, q_back]), OPEN, "retreat")])
    return RearrangementPlan(success=True, planner="pushing", goal_object="target",
                             steps=[goto, grasp, place], moved=["target"])


def test_timeline_of_a_synthetic_plan():
    plan = synthetic_plan()
    motion, tl = rearrangement_motion(plan, t0=0.5, **FAST)
    assert motion.times[0] == 0.5
    assert np.all(np.diff(motion.times) > 0)
    assert [s[0] for s in tl.steps] == sorted(s[0] for s in tl.steps)
    assert tl.steps[0][0] == 0.5 and np.isclose(tl.steps[-1][1], tl.t_end)
    segs = {s.label: s for s in tl.segments}
    # held: from the end of the close to the start of the open
    assert len(tl.holds) == 1
    hold = tl.holds[0]
    assert hold.object == "target"
    assert np.isclose(hold.t0, segs["close"].t1) and np.isclose(hold.t1, segs["open"].t0)
    assert np.isclose(segs["close"].t1 - segs["close"].t0, FAST["grip_s"])
    assert tl.held_at(segs["close"].t0) is None and tl.held_at(segs["transfer"].t0) == "target"
    assert tl.held_at(segs["retreat"].t0) is None
    # pushed: exactly the push segment
    assert [(i.object, i.t0, i.t1) for i in tl.pushes] == [("target", segs["push"].t0, segs["push"].t1)]
    assert tl.pushed_at(segs["push"].t0 + 1e-3) == "target" and tl.pushed_at(segs["close"].t0) is None
    assert tl.step_at(segs["push"].t0) == 1 and tl.step_at(tl.t_end + 1) == 2
    assert tl.captions == ["step 1/3: goto", "step 2/3: push_grasp target", "step 3/3: pickup target"]
    assert tl.preshape_at(segs["transfer"].t0) == CLOSED


def test_the_hand_takes_the_approachs_preshape_before_moving_down():
    """The GoTo's preshape is checked only along the GoTo: the hand changes to the action's
    preshape where the GoTo left it, and only then moves down."""
    plan = synthetic_plan()
    curled = Preshape(0.0, 1.0)
    goto = plan.steps[0]
    transit = Segment(goto.segments[0].q, curled, "transit")
    steps = [ActionPlan(success=True, action="goto", segments=[transit, goto.segments[1]]), *plan.steps[1:]]
    motion, _ = rearrangement_motion(RearrangementPlan(success=True, planner="pushing", goal_object="target",
                                                       steps=steps, moved=["target"]), **FAST)
    k = motion.labels.index("preshape")
    assert motion.preshapes[k - 1] == curled and motion.preshapes[k] == OPEN
    np.testing.assert_array_equal(motion.q_arm[k], motion.q_arm[k - 1])  # the arm waits
    np.testing.assert_array_equal(motion.q_arm[k], goto.segments[1].q[0])  # at the approach's top
    assert np.isclose(motion.times[k] - motion.times[k - 1], FAST["grip_s"])
    assert motion.labels[k + 1] == "approach"
    # with the same preshape throughout, nothing is added
    assert "preshape" not in rearrangement_motion(plan, **FAST)[0].labels


def test_hand_speed_times_the_push():
    plan = synthetic_plan()
    model = RobotPlanningModel(table_world(), OPEN, include_objects=False)
    _, slow = rearrangement_motion(plan, push_speed=0.05, hand_pose=model.hand_pose)
    push = next(s for s in slow.segments if s.label == "push")
    assert push.t1 - push.t0 == pytest.approx(PUSH_M / 0.05, rel=0.05)  # at 5 cm/s


def _kinematic_run(plan, times, draw_in=False, dy=0.0):
    world = table_world()
    if dy:  # the bottle stands dy off the line the plan pushes along
        target = world.object("target")
        world.objects["target"] = dc.replace(target, pose=target.pose + np.array([0.0, dy, 0.0]))
    motion, tl = rearrangement_motion(plan, **FAST)
    builder = DiagramBuilder()
    station = add_station(builder, world, mode="kinematic")
    plant, robot = station.plant, station.robot
    connect_robot_trajectory(builder, station, motion.trajectory(plant, robot))
    source = builder.AddNamedSystem("plan", RearrangementPlanSource(tl, station.object_names))
    objects = builder.AddNamedSystem("objects", RearrangedObjects(plant, robot, world, station.object_names,
                                                                  period=0.02, draw_in=draw_in))
    builder.Connect(builder.GetSubsystemByName("plan_source").get_output_port(),
                    objects.GetInputPort("robot_positions"))
    for port in ("held", "pushed", "preshape"):
        builder.Connect(source.GetOutputPort(port), objects.GetInputPort(port))
    builder.Connect(objects.GetOutputPort("object_poses"), station.object_poses_input)
    diagram = builder.Build()
    traj_source = diagram.GetSubsystemByName("plan_source")
    sim = Simulator(diagram)
    out = []
    ctx = sim.get_mutable_context()
    for t in times(tl):
        sim.AdvanceTo(t)
        oc = objects.GetMyContextFromRoot(ctx)
        poses = objects.GetOutputPort("object_positions").Eval(oc).reshape(-1, 7)
        q = traj_source.get_output_port().Eval(traj_source.GetMyContextFromRoot(ctx))
        pc = plant.CreateDefaultContext()  # the plant is a model here, not in the diagram: FK
        plant.SetPositions(pc, robot.arm, q[:7])
        X_WH = robot.hand_frame.CalcPoseInWorld(pc)
        out.append((poses[station.object_names.index("target")].copy(), X_WH))
    return tl, out


def test_kinematic_push_then_hold_then_release():
    plan = synthetic_plan()
    x_start = table_world().object("target").pose.copy()

    def times(tl):
        segs = {s.label: s for s in tl.segments}
        return [segs["push"].t0, segs["close"].t0, segs["lift"].t1, segs["transfer"].t1,
                segs["retreat"].t0 + 0.05, tl.t_end]

    _, out = _kinematic_run(plan, times)
    (p0, _), (p_pushed, _), (p_lift, H_lift), (p_carry, H_carry), (p_open, _), (p_end, H_end) = out
    assert np.allclose(p0[4:6], x_start[:2], atol=1e-9)  # untouched before the push
    assert p_pushed[4] - x_start[0] > 0.01  # pushed along +x by the hand
    assert abs(p_pushed[5] - x_start[1]) < 0.03
    # held: it rides with the hand (fixed offset in H), lifted and carried
    assert p_lift[6] > p_pushed[6] + 0.05
    off_lift = H_lift.inverse().multiply(p_lift[4:7])
    off_carry = H_carry.inverse().multiply(p_carry[4:7])
    assert np.allclose(off_lift, off_carry, atol=2e-3)
    assert p_carry[5] - p_pushed[5] == pytest.approx(0.12, abs=0.01)
    # released: it stays where it was put while the hand retreats
    assert np.allclose(p_end[4:7], p_open[4:7], atol=1e-9)
    assert np.linalg.norm(H_end.translation() - H_carry.translation()) > 0.1


def test_the_closing_hand_draws_the_held_object_in():
    """With ``draw_in`` (the rearrangement demos) a bottle grasped 2.5 cm off the hand's axis is
    held centred and against the palm, as PickUp plans the hold; without, where it stood."""
    def times(tl):
        return [next(s for s in tl.segments if s.label == "lift").t1]

    (p_off, H_off), = _kinematic_run(synthetic_plan(), times, dy=0.025)[1]
    (p_in, H_in), = _kinematic_run(synthetic_plan(), times, draw_in=True, dy=0.025)[1]
    off, drawn = H_off.inverse().multiply(p_off[4:7]), H_in.inverse().multiply(p_in[4:7])
    assert abs(off[0]) > 0.015  # H's x is lateral, z the depth in front of the palm
    r = table_world().object("target").type.footprint().bounding_radius
    assert abs(drawn[0]) < 1e-3 and drawn[2] == pytest.approx(0.014 + r, abs=2e-3)


def test_plan_source_outputs_indices_per_time():
    _, tl = rearrangement_motion(synthetic_plan(), **FAST)
    names = ["can", "target"]
    source = RearrangementPlanSource(tl, names)
    ctx = source.CreateDefaultContext()
    segs = {s.label: s for s in tl.segments}

    def at(t):
        ctx.SetTime(t)
        return tuple(float(source.GetOutputPort(p).Eval(ctx)[0]) for p in ("held", "pushed", "step"))

    assert at(0.0) == (-1, -1, 0)
    assert at(segs["push"].t0 + 0.01) == (-1, 1, 1)
    assert at(segs["transfer"].t0 + 0.01) == (1, -1, 2)
    assert at(tl.t_end + 1.0) == (-1, -1, 2)
    ctx.SetTime(segs["transfer"].t0)
    assert list(source.GetOutputPort("preshape").Eval(ctx)) == [CLOSED.spread, CLOSED.proximal]
    with pytest.raises(InputError, match="unknown objects"):
        RearrangementPlanSource(tl, ["can"])


def test_the_hand_takes_the_gotos_preshape_before_the_transit():
    """A GoTo is checked at its own preshape only: after a release at the open preshape the hand
    curls to the GoTo's where it is, and the fingers do not change along the transit (closing
    along it, they reached into the object just placed)."""
    plan = synthetic_plan()
    curled = Preshape(0.0, 1.0)
    q_back = plan.steps[-1].segments[-1].q[-1]
    transit = ActionPlan(success=True, action="goto", segments=[
        Segment(np.vstack([q_back, q_back + 0.2, WAM_HOME]), curled, "transit")])
    steps = [*plan.steps, transit]
    motion, _ = rearrangement_motion(RearrangementPlan(success=True, planner="pushing", goal_object="target",
                                                       steps=steps, moved=["target"]), **FAST)
    k = len(motion.labels) - 1 - motion.labels[::-1].index("preshape")
    assert motion.preshapes[k - 1] == OPEN and motion.preshapes[k] == curled
    np.testing.assert_array_equal(motion.q_arm[k], q_back)  # the arm waits above the release
    moving = [i for i in range(k + 1, len(motion.labels)) if motion.labels[i] == "transit"]
    assert moving and all(motion.preshapes[i] == curled for i in moving)
