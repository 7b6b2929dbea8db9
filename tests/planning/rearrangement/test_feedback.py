"""Rearrangement with feedback (thesis ch. 7, Attempt 3): the per-pose NGR test, the leave
probability, the preconditions after an action and the execute-observe-replan loop."""

import dataclasses as dc
import types

import numpy as np
import pytest

from drake_push import DIAGRAMS_DIR
from drake_push.core.robot_facts import PUSH_PRESHAPE
from drake_push.planning import volumes as vm
from drake_push.planning.rearrangement import feedback as fb
from drake_push.planning.rearrangement.action import (
    ActionPlan,
    AwayGoal,
    PlanningStep,
    RearrangementPlan,
    Segment,
)
from drake_push.planning.rearrangement.context import roi_grid
from drake_push.planning.rearrangement.leave import check_probability, leave_probability
from drake_push.scenario.resolve import load_world


@pytest.fixture(scope="module")
def world():
    return load_world(DIAGRAMS_DIR / "feedback_fig7_1.yaml")


@pytest.fixture(scope="module")
def ngr(world):
    """A stand-in NGR: the large box's outline over a few poses around A's."""
    A = world.object("A")
    poses = np.array([[0.80, -0.20, 0.0], [0.85, -0.18, 0.3]])
    return vm.object_volume(A.type, poses, A.z, roi_grid(world))


def test_poses_hit_is_the_per_pose_cover_test(world, ngr):
    rng = np.random.default_rng(1)
    for name in ("A", "B", "can"):
        o = world.object(name)
        poses = np.column_stack([rng.uniform(0.5, 1.2, 60), rng.uniform(-0.7, 0.6, 60),
                                 rng.uniform(-3, 3, 60)])
        want = [ngr.hits(vm.object_columns(o.type, p[None], o.z, ngr.grid)) for p in poses]
        got = vm.poses_hit(ngr, o.type, poses, o.z)
        assert got.tolist() == want
        assert 0 < got.sum() < len(poses)  # both kinds occur
    spilled = dc.replace(ngr, outside=3)
    far = np.array([[5.0, 5.0, 0.0]])  # beyond the grid: counts as a hit when the volume spills too
    assert vm.poses_hit(spilled, world.object("B").type, far, world.object("B").z).tolist() == [True]
    assert vm.poses_hit(ngr, world.object("B").type, far, world.object("B").z).tolist() == [False]


def test_leave_probability_counts_draws_whose_every_pose_misses(world, ngr):
    ctx = types.SimpleNamespace(world=world)
    inside, outside = [0.80, -0.20, 0.0], [0.80, 0.45, 0.0]
    # 4 draws, 2 poses each (draw-minor): draw 0 inside, 1 outside, 2 one pose inside, 3 outside
    final = np.array([inside, outside, outside, outside,
                      inside, outside, inside, outside])
    assert leave_probability(ctx, "B", final, 4, ngr) == pytest.approx(0.5)
    with pytest.raises(ValueError):
        leave_probability(ctx, "B", final[:7], 4, ngr)
    assert check_probability(1) == 1.0
    for bad in (0.0, 1.5, -0.2):
        with pytest.raises(ValueError):
            check_probability(bad)


def _action(kind, obj, q=0.0):
    return ActionPlan(success=True, action=kind, object=obj,
                      segments=[Segment(np.full((2, 7), q), PUSH_PRESHAPE, "push")])


def _plan(ngr, tag=0):
    sweep, grasp = _action("sweep", "A", 0.1 * tag), _action("push_grasp", "can", 0.2)
    steps = [_action("goto", None), sweep, _action("goto", None), grasp]
    planning = [PlanningStep(object="can", goal=None, ngr=None, action=grasp, goto=None, depth=0),
                PlanningStep(object="A", goal=AwayGoal(ngr), ngr=ngr, action=sweep, goto=None, depth=1)]
    return RearrangementPlan(success=True, goal_object="can", steps=steps, planning_steps=planning,
                             moved=["A", "can"])


def _seen(world, **poses):
    beliefs = {n: np.asarray(o.pose, dtype=float)[None] for n, o in world.objects.items()}
    beliefs.update({n: np.asarray(p, dtype=float)[None] for n, p in poses.items()})
    return fb.Observation(beliefs, 0.01, 0.02, 1)


def test_broken_precondition_names_what_breaks_the_rest_of_the_plan(world, ngr):
    plan = _plan(ngr)
    assert fb.manipulation_indices(plan) == [1, 3]
    assert fb.broken_precondition(plan, world, 1, _seen(world, A=[0.80, -0.55, 0.0])) is None
    why = fb.broken_precondition(plan, world, 1, _seen(world, A=[0.82, -0.21, 0.1]))
    assert "A is still in the negative goal region" in why
    why = fb.broken_precondition(plan, world, 1, _seen(world, A=[0.80, -0.55, 0.0], B=[0.80, 0.42, 0.0]))
    assert why.startswith("B is 12.0 cm from where the plan assumed it")
    # before A's action nothing is checked against A's NGR
    assert fb.broken_precondition(plan, world, 0, _seen(world, A=[0.8, -0.2, 0.0])) is None


def test_observed_world_puts_the_seen_objects_at_their_estimates(world):
    seen = _seen(world, A=[0.81, -0.5, 0.2])
    w = fb.observed_world(world, seen, np.arange(7.0))
    assert np.allclose(w.object("A").pose, [0.81, -0.5, 0.2]) and w.object("A").sigma_xy == 0.01
    assert w.object("A").samples == 1 and w.initial_arm_q == list(np.arange(7.0))
    assert world.object("A").sigma_xy == 0.02  # the original is untouched


def test_the_loop_executes_observes_and_replans(world, ngr, monkeypatch):
    calls = []

    def fake_plan(w, goal_object, goal, **kw):
        calls.append((w, kw["p_leave"]))
        return _plan(ngr, tag=len(calls))

    monkeypatch.setattr(fb, "plan_rearrangement", fake_plan)
    monkeypatch.setattr(fb, "RearrangementContext", lambda *a, **k: None)
    executed = []

    def execute(steps, plan, final):
        executed.append(([s.action for s in steps], final))
        return True, "", 2.0, steps[-1].q_end

    # the first sweep leaves A in the NGR, the second takes it out
    views = iter([_seen(world, A=[0.81, -0.22, 0.0]), _seen(world, A=[0.80, -0.56, 0.0])])
    run = fb.run_with_feedback(world, "can", None, execute, lambda q, w: next(views), p_leave=0.5)
    assert run.ok and run.replans == 1 and run.first_plan_found
    assert run.actions == ["sweep A", "sweep A", "push_grasp can"] and run.moved == ["A", "can"]
    assert executed == [(["goto", "sweep"], False), (["goto", "sweep"], False),
                        (["goto", "push_grasp"], True)]
    assert run.execution_s == 6.0 and len(run.plan_s) == 2
    assert [p for _, p in calls] == [0.5, 0.5]
    replanned_in = calls[1][0]  # the replan plans where A was seen, from where the arm stopped
    assert np.allclose(replanned_in.object("A").pose, [0.81, -0.22, 0.0])
    assert np.allclose(replanned_in.initial_arm_q, 0.1)
    assert "still in the negative goal region" in run.replan_reasons[0]


def test_the_loop_reports_a_failed_chunk_and_gives_up_after_max_replans(world, ngr, monkeypatch):
    monkeypatch.setattr(fb, "plan_rearrangement", lambda *a, **k: _plan(ngr))
    monkeypatch.setattr(fb, "RearrangementContext", lambda *a, **k: None)
    run = fb.run_with_feedback(world, "can", None, lambda s, p, f: (False, "A tipped over", 1.0, s[-1].q_end),
                               lambda q, w: _seen(world))
    assert not run.ok and run.reason == "A tipped over" and run.actions == ["sweep A"]
    stuck = fb.run_with_feedback(world, "can", None, lambda s, p, f: (True, "", 1.0, s[-1].q_end),
                                 lambda q, w: _seen(world, A=[0.81, -0.22, 0.0]), max_replans=2)
    assert not stuck.ok and stuck.replans == 2 and stuck.reason.startswith("gave up after 2 replans")


def test_sweeps_under_p_on_fig7_1(world):
    """P = 1: the only sweep of A that leaves the can's NGR for every draw runs into B, and it has
    no alternative (today's planner); P = 0.5 accepts another direction that clears B, leaving the
    NGR for at least half of the draws and not for all."""
    from drake_push.planning.rearrangement.context import RearrangementContext
    from drake_push.planning.rearrangement.grasp import plan_push_grasp_action
    from drake_push.planning.rearrangement.sweep import plan_sweep

    ctx = RearrangementContext(world, seed=0)
    grasp = plan_push_grasp_action(ctx, "can", [])
    assert grasp.success and grasp.penetrated == ["A"]
    goal = AwayGoal(grasp.full_volume())
    conservative = plan_sweep(ctx, "A", goal, ["can"])
    assert conservative.success and conservative.penetrated == ["B"]
    assert not plan_sweep(ctx, "A", goal, ["can"], skip=1).success
    ctx.p_leave, ctx.memo = 0.5, {}
    first = plan_sweep(ctx, "A", goal, ["can"])
    assert first.info["direction"] == conservative.info["direction"]  # the same first choice
    other = plan_sweep(ctx, "A", goal, ["can"], skip=1)
    assert other.success and other.penetrated == [] and other.info["direction"] < 0
    final = other.nu[-1]
    p = leave_probability(ctx, "A", final, len(final) // 5, goal.ngr)  # 5 model-margin copies per draw
    assert 0.5 <= p < 1.0


def test_a_relaxed_planner_that_finds_nothing_falls_back_to_the_conservative_plan(world, ngr, monkeypatch):
    """A P-planner may always execute the conservative plan: where its own search ends in a dead
    end, the P = 1 search runs (with its own context); where both fail, the P plan's failure."""
    asked = []

    def fake_plan(w, goal_object, goal, **kw):
        asked.append(kw["p_leave"])
        if kw["p_leave"] < 1.0:
            return dc.replace(_plan(ngr), success=False, reason="dead end under P")
        return _plan(ngr, tag=7)

    monkeypatch.setattr(fb, "plan_rearrangement", fake_plan)
    monkeypatch.setattr(fb, "RearrangementContext", lambda *a, **k: object())
    plan, _, fell_back = fb.plan_feedback(world, "can", None, p_leave=0.5)
    assert plan.success and fell_back and asked == [0.5, 1.0]
    asked.clear()
    plan, _, fell_back = fb.plan_feedback(world, "can", None, p_leave=1.0)  # conservative: no second try
    assert plan.success and not fell_back and asked == [1.0]
    def never(w, goal_object, goal, **kw):
        return dc.replace(_plan(ngr), success=False, reason=f"none at {kw['p_leave']}")

    monkeypatch.setattr(fb, "plan_rearrangement", never)
    plan, _, fell_back = fb.plan_feedback(world, "can", None, p_leave=0.7)
    assert not plan.success and not fell_back and plan.reason == "none at 0.7"
