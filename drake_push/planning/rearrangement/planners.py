"""The two rearrangement planners of thesis ch. 4, from the same search (:mod:`.reconfigure`):

* **pushing**: PushGrasp for the goal object; Sweep, then PickUp (push-grasp, lift, GoTo,
  place) to clear the others; GoTo between actions. Where no push-grasp serves, the static grasp
  (a push-grasp of no push) is its last resort, for the goal and in PickUp: a robot that can
  push can still do all that pick-and-place does, so the pushing planner's actions include the
  other's and it solves every problem that one solves, given the time;
* **pick-and-place**: the static (uncertainty-TSR) grasp for the goal object; PickUp with the
  static grasp for the others; GoTo.

``goto``: "rrt" (the go-through-anything RRT-Connect of the thesis) or "mcr" (minimum constraint
removal, beyond the thesis: paths through the fewest movable objects).
"""

from __future__ import annotations

import functools
import time

from drake_push.core.errors import InputError
from drake_push.core.world import WorldModel
from drake_push.planning.rearrangement.action import Goal, InHand, PoseGoal, RearrangementPlan
from drake_push.planning.rearrangement.context import Budget, RearrangementContext
from drake_push.planning.rearrangement.grasp import plan_push_grasp_action, plan_static_grasp_action
from drake_push.planning.rearrangement.leave import check_probability
from drake_push.planning.rearrangement.pickup import plan_pickup
from drake_push.planning.rearrangement.reconfigure import ActionLibrary, Reconfigure
from drake_push.planning.rearrangement.sweep import plan_sweep

#: Planner names.
PLANNERS = ("pushing", "pick_and_place")

#: GoTo variants.
GOTO_VARIANTS = ("rrt", "mcr")

#: Default planning budget: seconds and Reconfigure calls.
BUDGET_S = 20.0
BUDGET_NODES = 60


def _push_grasp(ctx, obj, goal, avoid, skip=0):
    return plan_push_grasp_action(ctx, obj, avoid, skip=skip)


def _static_grasp(ctx, obj, goal, avoid, skip=0):
    return plan_static_grasp_action(ctx, obj, avoid, skip=skip)


def _sweep(ctx, obj, goal, avoid, skip=0):
    return plan_sweep(ctx, obj, goal, avoid, seed=ctx.seed, skip=skip)


def _pickup(grasp, ctx, obj, goal, avoid, skip=0):
    return plan_pickup(ctx, obj, goal, avoid, grasp=grasp, seed=ctx.seed, skip=skip)


#: PickUp's grasps: square to a non-round object's faces (its placement assumes the hold X_HO).
_SQUARE_PUSH_GRASP = functools.partial(plan_push_grasp_action, square=True)
_SQUARE_STATIC_GRASP = functools.partial(plan_static_grasp_action, square=True)


def library(planner: str) -> ActionLibrary:
    """The action library of ``planner`` (one of :data:`PLANNERS`)."""
    if planner == "pushing":
        return ActionLibrary("pushing", grasp=(("push_grasp", _push_grasp), ("static_grasp", _static_grasp)),
                             movers=(("sweep", _sweep),
                                     ("pickup", functools.partial(_pickup, _SQUARE_PUSH_GRASP)),
                                     ("pickup", functools.partial(_pickup, _SQUARE_STATIC_GRASP))))
    if planner == "pick_and_place":
        return ActionLibrary("pick_and_place", grasp=(("static_grasp", _static_grasp),),
                             movers=(("pickup", functools.partial(_pickup, _SQUARE_STATIC_GRASP)),))
    raise InputError(f"rearrangement: planner must be one of {', '.join(PLANNERS)}, not {planner!r}")


def check_problem(world: WorldModel, goal_object: str, goal: Goal) -> None:
    """Bad input (an object that does not exist or cannot move, a goal on no support) raises
    InputError; "no plan" is the planner's failure, not an error."""
    obj = world.object(goal_object)
    if not obj.movable:
        raise InputError(f"rearrangement: the goal object {goal_object!r} is immovable")
    if isinstance(goal, PoseGoal) and goal.support not in world.supports:
        raise InputError(f"rearrangement: goal support {goal.support!r} is not in the scene "
                         f"(supports: {', '.join(world.supports)})")
    if not isinstance(goal, InHand | PoseGoal):
        raise InputError("rearrangement: the goal must be InHand() or a PoseGoal")


def plan_rearrangement(world: WorldModel, goal_object: str, goal: Goal | None = None, *,
                       planner: str = "pushing", goto: str = "rrt", seed: int = 0,
                       budget_s: float = BUDGET_S, budget_nodes: int = BUDGET_NODES,
                       ctx: RearrangementContext | None = None, p_leave: float = 1.0) -> RearrangementPlan:
    """A rearrangement plan bringing ``goal_object`` to ``goal`` (default: in the hand), or a
    failure naming the object that could not be moved and why. ``ctx`` may be passed to share one
    scene's precomputation between planners (its GoTo variant is set to ``goto``). ``p_leave``:
    the probability a pushing action must take an object out of the NGR (thesis ch. 7, Attempt 3;
    1.0: the conservative planner, every sample and case)."""
    goal = InHand() if goal is None else goal
    try:
        p_leave = check_probability(p_leave)
    except ValueError as e:
        raise InputError(f"rearrangement: {e}") from None
    check_problem(world, goal_object, goal)
    lib = library(planner)
    if goto not in GOTO_VARIANTS:
        raise InputError(f"rearrangement: goto must be one of {', '.join(GOTO_VARIANTS)}, not {goto!r}")
    if ctx is None:
        ctx = RearrangementContext(world, seed=seed, goto_variant=goto)
    else:
        ctx.goto_variant = goto
    ctx.p_leave = p_leave
    ctx.timings.clear()
    ctx.memo.clear()  # each plan plans from scratch (benchmarks time whole plans)
    t0 = time.perf_counter()
    search = Reconfigure(ctx, lib, Budget(budget_s, budget_nodes))
    found = search.run(goal_object, goal)
    timings = {f"{k}_s": v for k, v in ctx.timings.items()}
    timings["total"] = time.perf_counter() - t0
    name = planner if goto == "rrt" else f"{planner}_mcr"
    if found.steps is None:
        reason = found.failure.text()
        if found.stopped:
            reason = f"{reason} ({found.stopped})"
        return RearrangementPlan(success=False, reason=reason, planner=name, goal_object=goal_object,
                                 goal=goal, nodes=search.budget.used_nodes, setup_s=ctx.setup_s,
                                 failed_object=found.failure.object, timings=timings)
    for s in found.steps:  # volumes never needed stay unbuilt; the plan must pickle (workers)
        s.volume_fn = None
    moved = list(dict.fromkeys(s.object for s in found.steps if s.action != "goto"))
    return RearrangementPlan(success=True, planner=name, goal_object=goal_object, goal=goal,
                             steps=found.steps, moved=moved, planning_steps=found.planning_steps,
                             nodes=search.budget.used_nodes, setup_s=ctx.setup_s, timings=timings)
