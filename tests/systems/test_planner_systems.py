"""Planner systems driven with FixValue: they plan at initialisation, hold the arm with a reason
when they cannot, replan when an estimate breaks the plan, and (push-grasp with feedback) stop
the push once the belief is captured or back off and replan when it leaves the capture region."""

import numpy as np
import pytest
from pydrake.common.value import AbstractValue
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from drake_push.core import se2
from drake_push.core.robot_facts import WAM_HOME
from drake_push.estimation.filters import Belief
from drake_push.scenario.resolve import build_world
from drake_push.scenario.schema import loads_scenario
from drake_push.station import add_station
from drake_push.systems.planner_io import ObjectEstimates

SCENE = """
robot: {base: {xyz: [0.0, 0.0, 0.60]}}
furniture: [{name: table, type: table, pose: {x: 0.85, y: 0.0}}]
objects:
  - {name: target, type: soda_can, pose: {x: 0.72, y: 0.05}}
  - {name: box, type: poptart_box, pose: {x: 0.80, y: -0.25, theta_deg: 30}}
task: {grasp_target: target, push: {target: target, approach_deg: 0, distance: 0.15, standoff: 0.08}}
"""


@pytest.fixture(scope="module")
def world():
    return build_world(loads_scenario(SCENE))


@pytest.fixture(scope="module")
def station(world):
    return add_station(DiagramBuilder(), world, mode="physics")


@pytest.fixture(scope="module")
def planner(world):
    from drake_push.planning.push_grasp import GraspPlanner

    return GraspPlanner(world, "target", proximals=(0.5,))


def _start(system, estimates: ObjectEstimates, q=WAM_HOME):
    simulator = Simulator(system)
    context = simulator.get_mutable_context()
    system.GetInputPort("object_estimates").FixValue(context, AbstractValue.Make(estimates))
    system.GetInputPort("measured_arm_positions").FixValue(context, np.asarray(q, dtype=float))
    simulator.Initialize()
    return simulator, context


def _status(system, context):
    return system.GetOutputPort("plan_status").Eval(context)


def _spread(pose: np.ndarray, n: int = 30) -> Belief:
    """A belief 2 cm / 0.17 rad wide around ``pose`` (its push is long enough to interrupt)."""
    X = pose + np.random.default_rng(0).normal(size=(n, 3)) * [0.02, 0.02, 0.17]
    return _belief(X)


def _belief(X: np.ndarray) -> Belief:
    X = np.atleast_2d(X)
    return Belief(X, np.full(len(X), 1.0 / len(X)))


def test_no_estimate_holds_the_arm_with_the_reason(planner, station):
    from drake_push.systems.planner_systems import PushGraspPlannerSystem

    system = PushGraspPlannerSystem(planner, station.plant, station.robot)
    q = np.array(WAM_HOME) + 0.1
    simulator, context = _start(system, ObjectEstimates(), q)
    status = _status(system, context)
    assert not status.ok and status.reason == "no estimate of target" and status.action == "hold"
    assert status.finished and len(status.plan_s) == 1 and status.replans == 0
    simulator.AdvanceTo(0.5)
    np.testing.assert_allclose(system.GetOutputPort("robot_positions").Eval(context)[:7], q)
    arm = system.GetOutputPort("arm_desired_state").Eval(context)
    np.testing.assert_allclose(arm[:7], q)
    np.testing.assert_allclose(arm[7:], 0.0)


def test_bad_estimates_fail_without_raising(planner, station):
    from drake_push.systems.planner_systems import PushGraspPlannerSystem

    system = PushGraspPlannerSystem(planner, station.plant, station.robot)
    nan = ObjectEstimates({"target": _belief(np.full(3, np.nan))})
    simulator, context = _start(system, nan)
    status = _status(system, context)
    assert not status.ok and status.reason == "target's estimate is not finite" and status.action == "hold"
    simulator.AdvanceTo(0.2)  # and the simulation goes on
    np.testing.assert_allclose(system.GetOutputPort("robot_positions").Eval(context)[:7], WAM_HOME)


def test_push_grasp_plans_at_initialisation_and_follows_its_plan(world, planner, station):
    from drake_push.systems.planner_systems import PushGraspPlannerSystem

    system = PushGraspPlannerSystem(planner, station.plant, station.robot)
    simulator, context = _start(system, ObjectEstimates({"target": _spread(world.object("target").pose)}))
    status = _status(system, context)
    assert status.ok and status.action == "approach" and status.replans == 0 and len(status.plan_s) == 1
    ex = system.execution(system.GetMyContextFromRoot(context))
    np.testing.assert_allclose(system.GetOutputPort("robot_positions").Eval(context)[:7], WAM_HOME, atol=1e-9)
    simulator.AdvanceTo(ex.t_push + 0.02)
    assert _status(system, context).action == "push"
    q = system.GetOutputPort("robot_positions").Eval(context)
    arm = system.GetOutputPort("arm_desired_state").Eval(context)
    np.testing.assert_allclose(arm[:7], q[:7])
    assert np.linalg.norm(arm[7:]) > 0  # moving: the desired velocities are the plan's
    simulator.AdvanceTo(ex.t_end + 0.1)
    assert _status(system, context).action == "done" and _status(system, context).finished


def _pushing(world, planner, station, **kw):
    from drake_push.systems.planner_systems import PushGraspPlannerSystem

    system = PushGraspPlannerSystem(planner, station.plant, station.robot, feedback=True, **kw)
    prior = ObjectEstimates({"target": _spread(world.object("target").pose)}, stamp=0)
    simulator, context = _start(system, prior)
    own = system.GetMyContextFromRoot(context)
    ex = system.execution(own)
    simulator.AdvanceTo(ex.t_push + 0.1)
    # the arm where it is commanded (what a kinematic station measures)
    q = system.GetOutputPort("robot_positions").Eval(context)[:7]
    system.GetInputPort("measured_arm_positions").FixValue(context, q)
    assert system.measured_progress(ex, q) == pytest.approx(system.pushed(own), abs=1e-3)
    return system, simulator, context, own, ex


def test_feedback_stops_the_push_once_every_particle_is_captured(world, planner, station):
    system, simulator, context, own, ex = _pushing(world, planner, station)
    assert ex.push.distance > 0.02
    s = system.pushed(own)
    region = planner.regions[ex.preshape]
    # a pose already so deep in the hand that no more push is needed
    xs = np.linspace(0.0, 0.3, 301)
    d = region.min_push_distance(np.column_stack([xs, np.zeros_like(xs), np.zeros_like(xs)]))
    x_in = xs[np.flatnonzero(d == 0.0)[-1]]  # the hand moves on a little before the check
    X_WO = se2.compose(ex.push.hand_pose(s), np.array([x_in, 0.0, 0.0]))
    system.GetInputPort("object_estimates").FixValue(context, AbstractValue.Make(
        ObjectEstimates({"target": _belief(X_WO)}, stamp=1)))
    t = context.get_time()
    simulator.AdvanceTo(t + 0.1)
    after = system.execution(own)
    assert _status(system, context).action == "close"
    assert after.t_push_end <= t + 0.1 and after.push is None
    assert system.pushed(own) < ex.push.distance  # stopped early
    q0 = system.GetOutputPort("robot_positions").Eval(context)[:7].copy()
    simulator.AdvanceTo(t + 0.5)
    np.testing.assert_allclose(system.GetOutputPort("robot_positions").Eval(context)[:7], q0)  # the arm stays


def _leave(system, simulator, context, own, ex, lateral: float, near: np.ndarray | None = None,
           n_near: int = 0):
    """The belief jumps to ``lateral`` m beside the hand, 0.1 m ahead (and ``n_near`` of its 10
    particles to ``near``); 0.05 s later: (time of the jump, push done before it, status, execution)."""
    s = system.pushed(own)
    beside = se2.compose(ex.push.hand_pose(s), np.array([0.1, lateral, 0.0]))
    X = np.vstack([np.repeat(np.asarray(near if n_near else beside)[None], n_near, axis=0),
                   np.repeat(beside[None], 10 - n_near, axis=0)])
    system.GetInputPort("object_estimates").FixValue(context, AbstractValue.Make(
        ObjectEstimates({"target": _belief(X)}, stamp=1)))
    t = context.get_time()
    simulator.AdvanceTo(t + 0.05)
    return t, s, _status(system, context), system.execution(own)


def test_feedback_backs_off_and_replans_when_the_belief_leaves_the_region(world, planner, station):
    # a plan for P < 1 of the samples (a plan for all of them is never abandoned: the next test)
    system, simulator, context, own, ex = _pushing(world, planner, station, capture_fraction=0.7, relax=False)
    assert ex.may_replan
    t, s, status, after = _leave(system, simulator, context, own, ex, 0.12)
    assert status.ok and status.replans == 1 and len(status.plan_s) == 2
    # the new trajectory starts where the push was, with the back-off, then the new plan's approach
    assert after.trajectory.start_time() == pytest.approx(t, abs=0.05)
    assert after.t_push > t + 1.0
    assert after.pushed == pytest.approx(s, abs=0.005)


def test_a_replan_that_finds_nothing_or_a_plan_for_every_sample_finishes_the_push(world, planner, station):
    """Where the replan finds no plan and the push still captures part of the belief (4 of 10
    particles where the plan was made for), the push goes on to its planned end (holding is a sure
    failure), with no more replans; a plan that captures every sample never backs off (its push is
    the open-loop promise); with nothing of the belief left to the push, it backs off and holds."""
    pose = world.object("target").pose
    for kw, replans in (({"capture_fraction": 0.7, "relax": False}, 1), ({}, 0)):
        system, simulator, context, own, ex = _pushing(world, planner, station, **kw)
        assert ex.may_replan == (replans == 1)
        _, _, status, after = _leave(system, simulator, context, own, ex, 1.5, pose, 4)  # far: beyond reach
        assert status.ok and status.replans == replans and len(status.plan_s) == 1 + replans
        assert after.replan_failed == (replans == 1) and after.may_replan == (replans == 1)
        assert ("replan found no plan" in status.reason) == (replans == 1), status.reason  # says why
        assert after.trajectory is ex.trajectory and after.t_push == ex.t_push
        simulator.AdvanceTo(ex.t_end + 0.1)
        status = _status(system, context)
        assert status.ok and status.finished and status.replans == replans
        assert system.pushed(own) == pytest.approx(ex.push.distance)
    system, simulator, context, own, ex = _pushing(world, planner, station, capture_fraction=0.7, relax=False)
    _, _, status, after = _leave(system, simulator, context, own, ex, 1.5)
    assert not status.ok and status.action == "hold" and status.reason and status.replans == 1
    assert after.trajectory is not ex.trajectory


def test_straight_push_replans_when_the_target_moves_before_the_push(world, station):
    from drake_push.systems.planner_systems import StraightPushPlannerSystem

    task = world.scenario.task.push
    system = StraightPushPlannerSystem(world, task, station.plant, station.robot)
    pose = world.object("target").pose
    simulator, context = _start(system, ObjectEstimates.exact({"target": pose}))
    assert _status(system, context).ok and _status(system, context).replans == 0
    first = system.execution(system.GetMyContextFromRoot(context))
    simulator.AdvanceTo(0.3)
    assert _status(system, context).replans == 0  # the same estimate: no replan
    system.GetInputPort("object_estimates").FixValue(context, AbstractValue.Make(
        ObjectEstimates.exact({"target": pose + np.array([0.0, 0.04, 0.0])}, stamp=1)))
    simulator.AdvanceTo(0.5)
    status = _status(system, context)
    assert status.ok and status.replans == 1
    moved = system.execution(system.GetMyContextFromRoot(context)).planned["target"]
    assert moved[1] == pytest.approx(pose[1] + 0.04) and first.planned["target"][1] == pytest.approx(pose[1])


def test_clutter_grasp_plans_from_the_estimates(world, station):
    from drake_push.systems.planner_systems import ClutterGraspPlannerSystem

    system = ClutterGraspPlannerSystem(world, "target", station.plant, station.robot)
    simulator, context = _start(system, ObjectEstimates.exact({"target": world.object("target").pose}))
    status = _status(system, context)
    assert status.ok, status.reason
    assert status.action == "approach" and len(status.plan_s) == 1
    # an unreachable estimate: the replan fails with a reason and the arm holds where measured
    system.GetInputPort("object_estimates").FixValue(context, AbstractValue.Make(
        ObjectEstimates.exact({"target": np.array([2.5, 0.0, 0.0])}, stamp=1)))
    simulator.AdvanceTo(0.15)
    status = _status(system, context)
    assert not status.ok and status.reason and status.replans == 1 and status.action == "hold"



def test_particles_needing_a_little_more_push_than_planned_make_no_replan(world, planner, station):
    """Particles that need 3 mm more push than the plan's (as a plan from one sample, the mean at
    sigma1, sees the filter's particles a millimetre around it): within the regions' margin, so
    neither the precondition before the push nor the push's end makes it back off and replan."""
    from drake_push.systems.planner_systems import PushGraspPlannerSystem

    system = PushGraspPlannerSystem(planner, station.plant, station.robot, feedback=True)
    simulator, context = _start(system, ObjectEstimates({"target": _spread(world.object("target").pose)},
                                                        stamp=0))
    own = system.GetMyContextFromRoot(context)
    ex = system.execution(own)
    D = ex.push.distance
    xs = np.linspace(0.0, 0.5, 5001)  # along the push line from the hand's start
    d = ex.push.needed(0.0, se2.compose(ex.push.X_Wh0, np.column_stack([xs, 0 * xs, 0 * xs])))
    x = xs[np.flatnonzero(np.isfinite(d) & (d > D + 0.003))[0]]
    X = se2.compose(ex.push.X_Wh0, np.column_stack([np.full(10, x), np.linspace(-5e-4, 5e-4, 10),
                                                   np.zeros(10)]))
    need = ex.push.needed(0.0, X)
    assert np.all((need > D) & (need < D + 0.006))  # not captured by the planned push, nearly
    for stamp, t in ((1, 0.5), (2, ex.t_push + 0.05)):  # before the push, then during it
        simulator.AdvanceTo(t)
        system.GetInputPort("object_estimates").FixValue(context, AbstractValue.Make(
            ObjectEstimates({"target": _belief(X)}, stamp=stamp)))
    simulator.AdvanceTo(ex.t_push_end + 0.2)
    status = _status(system, context)
    assert status.ok and status.replans == 0 and status.action in ("close", "done"), status


def test_a_plan_for_a_fraction_below_the_replan_fraction_keeps_its_own_precondition(
        world, planner, station):
    """P = 0.3 of a belief in three clusters 0.3 m apart (8, 6 and 6 of 20 particles) plans a push
    that captures one of them (0.3 or 0.4, below the default replan fraction 0.5): the same
    belief, estimated again before the push, must not make it replan."""
    from drake_push.systems.planner_systems import PushGraspPlannerSystem

    pose = world.object("target").pose
    X = np.vstack([np.repeat(pose[None], 8, axis=0), np.repeat(pose[None] + [0.0, 0.3, 0.0], 6, axis=0),
                   np.repeat(pose[None] - [0.0, 0.3, 0.0], 6, axis=0)])
    system = PushGraspPlannerSystem(planner, station.plant, station.robot, feedback=True,
                                    capture_fraction=0.3, relax=False)  # P = 0.3 exactly
    simulator, context = _start(system, ObjectEstimates({"target": _belief(X)}, stamp=0))
    own = system.GetMyContextFromRoot(context)
    ex = system.execution(own)
    assert _status(system, context).ok
    check, _ = ex.push.check(0.0, X)
    assert 0.3 <= check.captured < 0.5
    simulator.AdvanceTo(0.5)
    system.GetInputPort("object_estimates").FixValue(context, AbstractValue.Make(
        ObjectEstimates({"target": _belief(X)}, stamp=1)))
    simulator.AdvanceTo(1.0)
    assert _status(system, context).replans == 0
