"""Rearrangement interleaved with feedback (thesis ch. 7, Attempt 3): plan with the relaxed
acceptance test (an action is accepted when the object leaves the NGR with probability >= P,
:mod:`.leave`), execute one manipulation action, look at the scene, and plan again from what was
seen when the rest of the plan no longer holds.

The rest of a plan holds after an action when (:func:`broken_precondition`):

* every object moved so far is out of the NGR its Reconfigure call was given (the volume of the
  actions that execute after it): tested on the observation's belief samples, all of which must
  miss it (a P < 1 action may leave the object inside; then the robot plans again);
* every object not moved yet is where the plan assumed: within ``3 sigma + STILL_TOL`` of its
  believed pose (an action may have nudged it).

A replan plans in the observed world (:func:`observed_world`): each seen object at its estimate with
the observation's uncertainty, the arm where the last action left it; the new context takes over
the old one's robot models and covering shapes (they depend only on the fixed world), and the
capture regions come from their disk cache. Executing and observing are the caller's
(:func:`run_with_feedback` takes them as functions: Drake physics and the camera in
``validation.feedback_rearrangement``, anything else in tests).
"""

from __future__ import annotations

import dataclasses as dc
import time
from collections.abc import Callable

import numpy as np

from drake_push.core.world import WorldModel
from drake_push.planning.rearrangement.action import ActionPlan, Goal, RearrangementPlan
from drake_push.planning.rearrangement.context import RearrangementContext
from drake_push.planning.rearrangement.planners import BUDGET_S, plan_rearrangement
from drake_push.planning.volumes import poses_hit

#: Slack (m) beyond three standard deviations before an object not moved yet counts as moved.
STILL_TOL = 0.02
#: Replans after which the run gives up.
MAX_REPLANS = 4


@dc.dataclass(frozen=True)
class Observation:
    """What the robot saw: per seen object its belief samples (n, 3) (sample 0 the estimate), and
    the noise it was told (sigma_xy m, sigma_theta rad, samples)."""

    beliefs: dict[str, np.ndarray]
    sigma_xy: float
    sigma_theta: float
    samples: int


def observed_world(world: WorldModel, seen: Observation, q_arm: np.ndarray | None) -> WorldModel:
    """``world`` with every seen movable object at its estimate and the observation's uncertainty,
    and the arm starting at ``q_arm`` (None: unchanged)."""
    objects = {}
    for n, o in world.objects.items():
        if o.movable and n in seen.beliefs:
            o = dc.replace(o, pose=np.asarray(seen.beliefs[n][0], dtype=float).copy(), sigma_xy=seen.sigma_xy,
                           sigma_theta=seen.sigma_theta, samples=seen.samples)
        objects[n] = o
    q = world.initial_arm_q if q_arm is None else [float(v) for v in q_arm]
    return dc.replace(world, objects=objects, initial_arm_q=q)


def manipulation_indices(plan: RearrangementPlan) -> list[int]:
    """Indices in ``plan.steps`` of the manipulation actions (GoTos left out)."""
    return [k for k, s in enumerate(plan.steps) if s.action != "goto"]


def broken_precondition(plan: RearrangementPlan, world: WorldModel, done: int, seen: Observation
                        ) -> str | None:
    """Why the rest of ``plan`` does not hold after its steps up to index ``done`` executed, as
    ``seen`` (None: it holds). ``world``: the world ``plan`` was planned in."""
    moved = {s.object for s in plan.steps[:done + 1] if s.object is not None}
    for ps in plan.planning_steps:
        o = ps.object
        if o not in moved or ps.ngr is None or o not in seen.beliefs or o == plan.goal_object:
            continue
        obj = world.object(o)
        if poses_hit(ps.ngr, obj.type, seen.beliefs[o], obj.z).any():
            return f"{o} is still in the negative goal region of the actions after it"
    for n, o in world.objects.items():
        if not o.movable or n in moved or n not in seen.beliefs:
            continue
        d = float(np.hypot(*(seen.beliefs[n][0][:2] - o.pose[:2])))
        if d > 3 * o.sigma_xy + STILL_TOL:
            return f"{n} is {100 * d:.1f} cm from where the plan assumed it"
    return None


def plan_feedback(world: WorldModel, goal_object: str, goal: Goal | None, *, planner: str = "pushing",
                  goto: str = "rrt", p_leave: float = 1.0, seed: int = 0, budget_s: float = BUDGET_S,
                  reuse: RearrangementContext | None = None
                  ) -> tuple[RearrangementPlan, RearrangementContext, bool]:
    """A plan whose actions take their objects out of the NGR with probability >= ``p_leave``;
    where none is found under P < 1, the conservative plan (P = 1: every sample leaves), which
    a P-planner may always execute: its monotone search, taking the first action each object
    accepts under P, can end in a dead end that the conservative search's other choices avoid
    (``bench feedback``, random/42: P = 0.5 and 0.7 found no plan, P = 0.9 and 1 did). Returns
    (plan, its context, whether the conservative fallback made it). The fallback has its own
    budget and a fresh context (the memo's actions were accepted under P)."""
    ctx = RearrangementContext(world, seed=seed, goto_variant=goto, reuse=reuse)
    plan = plan_rearrangement(world, goal_object, goal, planner=planner, goto=goto, seed=seed,
                              budget_s=budget_s, ctx=ctx, p_leave=p_leave)
    if plan.success or p_leave >= 1.0:
        return plan, ctx, False
    strict = RearrangementContext(world, seed=seed, goto_variant=goto, reuse=ctx)
    fallback = plan_rearrangement(world, goal_object, goal, planner=planner, goto=goto, seed=seed,
                                  budget_s=budget_s, ctx=strict, p_leave=1.0)
    if not fallback.success:
        return plan, ctx, False
    return fallback, strict, True


@dc.dataclass
class FeedbackRun:
    """One execution with feedback: ``ok`` (the executor's verdict on the last chunk and every
    chunk before it), ``reason`` (why not), the manipulation actions executed (``"kind object"``),
    the objects they moved (execution order, each once), replans, planning seconds of each call
    (the first first), and the executor's execution seconds in all."""

    ok: bool = False
    reason: str = ""
    actions: list[str] = dc.field(default_factory=list)
    moved: list[str] = dc.field(default_factory=list)
    replans: int = 0
    plan_s: list[float] = dc.field(default_factory=list)
    execution_s: float = 0.0
    replan_reasons: list[str] = dc.field(default_factory=list)
    #: The first planning call found a plan (the scene counts as solved by the planner).
    first_plan_found: bool = False
    #: Planning calls whose plan is the conservative fallback (:func:`plan_feedback`).
    conservative_fallbacks: int = 0


#: ``execute(steps, plan, final) -> (ok, why, seconds, q_end)``: run ``steps`` (a chunk of
#: ``plan.steps``) on the robot; ``final``: the chunk ends the plan (the goal is checked).
Executor = Callable[[list[ActionPlan], RearrangementPlan, bool], tuple[bool, str, float, np.ndarray]]
#: ``observe(q_arm, world) -> Observation``: look at the scene with the arm at ``q_arm``.
Observer = Callable[[np.ndarray, WorldModel], Observation]


def run_with_feedback(world: WorldModel, goal_object: str, goal: Goal | None, execute: Executor,
                      observe: Observer, *, planner: str = "pushing", goto: str = "rrt",
                      p_leave: float = 1.0, seed: int = 0, budget_s: float = BUDGET_S,
                      max_replans: int = MAX_REPLANS) -> FeedbackRun:
    """Plan with ``p_leave``, then execute action by action, observing after each manipulation
    action that is not the goal's, and replan from the observation when the rest of the plan no
    longer holds (see the module docstring)."""
    run = FeedbackRun()
    current = world

    def plan_in(w: WorldModel, reuse: RearrangementContext | None
                ) -> tuple[RearrangementPlan, RearrangementContext]:
        t0 = time.perf_counter()  # planning seconds include the context's construction
        p, c, fell_back = plan_feedback(w, goal_object, goal, planner=planner, goto=goto, p_leave=p_leave,
                                        seed=seed, budget_s=budget_s, reuse=reuse)
        run.plan_s.append(time.perf_counter() - t0)
        run.conservative_fallbacks += fell_back
        return p, c

    plan, ctx_now = plan_in(world, None)
    run.first_plan_found = plan.success
    while True:
        if not plan.success:
            run.reason = f"no plan: {plan.reason}"
            return run
        start, replan = 0, None
        for k in manipulation_indices(plan):
            step = plan.steps[k]
            if step.object == goal_object:
                continue
            ok, why, secs, q_end = execute(plan.steps[start:k + 1], plan, False)
            run.execution_s += secs
            run.actions.append(f"{step.action} {step.object}")
            run.moved = list(dict.fromkeys([*run.moved, step.object]))
            if not ok:
                run.reason = why
                return run
            start = k + 1
            seen = observe(q_end, current)
            broken = broken_precondition(plan, current, k, seen)
            if broken is not None:
                replan = (broken, seen, q_end)
                break
        if replan is None:
            ok, why, secs, _ = execute(plan.steps[start:], plan, True)
            run.execution_s += secs
            run.actions += [f"{s.action} {s.object}" for s in plan.steps[start:] if s.action != "goto"]
            run.moved = list(dict.fromkeys([*run.moved, *(s.object for s in plan.steps[start:]
                                                          if s.action != "goto")]))
            run.ok, run.reason = ok, why
            return run
        broken, seen, q_end = replan
        run.replan_reasons.append(broken)
        if run.replans >= max_replans:
            run.reason = f"gave up after {run.replans} replans ({broken})"
            return run
        run.replans += 1
        current = observed_world(current, seen, q_end)
        plan, ctx_now = plan_in(current, ctx_now)
