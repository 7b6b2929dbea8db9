"""A straight push of the hand toward an object: the simplest hand path.

The hand starts ``standoff`` behind the target (palm vertical, facing the
push direction, palm centre ``height`` above the support), moves ``distance``
along the push direction at ``speed``, and the arm follows by IK. Later
planners (push-grasp, clutter-grasp) choose the direction, offset and
distance; this module only turns a chosen push into a feasible arm motion.
"""

import dataclasses as dc
import math
import time

import numpy as np
from pydrake.math import RigidTransform

from drake_push.core import se2
from drake_push.core.robot_facts import PUSH_PRESHAPE, WAM_HOME, Preshape
from drake_push.core.world import WorldModel
from drake_push.planning.push_task import PushTask
from drake_push.planning.result import PlanResult
from drake_push.plant.kinematics import RobotPlanningModel, push_hand_pose
from drake_push.plant.motion import Motion, approach_from_above


@dc.dataclass(kw_only=True)
class StraightPushPlan(PlanResult):
    """A straight push: the hand's path and the arm along it, and the approach from home."""

    preshape: Preshape
    direction: float  # world angle of the push (rad)
    times: np.ndarray  # (steps,) s, from the start of the push
    q_arm: np.ndarray  # (steps, 7) rad
    X_WH: list[RigidTransform]  # the hand frame H at each step
    X_Wh: np.ndarray  # (steps, 3): the planar hand frame h (x, y, theta) at each step
    contacts_at_end: list[tuple[str, str]] = dc.field(default_factory=list)
    #: Arm configurations from home to the start of the push: a joint-space move to
    #: a pose ``lift`` above the start, then straight down (k, 7).
    approach_q: np.ndarray = dc.field(default_factory=lambda: np.zeros((0, 7)))


def extent_along(outline, direction: np.ndarray) -> float:
    """How far ``outline`` (a shapely geometry around the origin) reaches along ``direction``."""
    points = np.asarray(outline.convex_hull.exterior.coords)
    return float(np.max(points @ direction))


def plan_straight_push(
    world: WorldModel,
    task: PushTask,
    preshape: Preshape = PUSH_PRESHAPE,
    model: RobotPlanningModel | None = None,
    step: float = 0.01,
    lift: float = 0.15,
    q_home: np.ndarray | None = None,
) -> StraightPushPlan:
    """IK along the straight push of ``task``, and a collision-free approach to its
    start from ``q_home`` (default WAM_HOME); a failed plan says why."""
    start = time.perf_counter()
    target = world.object(task.target)
    angle = math.radians(task.approach_deg)
    u = np.array([math.cos(angle), math.sin(angle)])
    # Start with the palm face `standoff` short of the target's outline.
    reach = extent_along(target.type.section(), -se2.rotate(-target.pose[2], u))
    p_start = target.pose[:2] - u * (reach + task.standoff)
    z = target.z + task.height
    X_start = push_hand_pose([*p_start, z], angle)
    model = model or RobotPlanningModel(world, preshape)
    path = model.straight_path(X_start, [*u, 0.0], task.distance, step=step)
    n = len(path.X_WH)
    s = np.linspace(0.0, task.distance, n)
    X_Wh = np.column_stack([p_start[0] + s * u[0], p_start[1] + s * u[1], np.full(n, angle)])
    times = s / task.speed
    plan = StraightPushPlan(success=path.success, reason=path.reason, planner="straight_push",
                            preshape=preshape, direction=angle, times=times, q_arm=path.q, X_WH=path.X_WH,
                            X_Wh=X_Wh)
    if path.success:
        plan.contacts_at_end = model.colliding_bodies(path.q[-1])
        _plan_approach(plan, model, X_start, lift, WAM_HOME if q_home is None else q_home, step)
    plan.timings["total"] = time.perf_counter() - start
    return plan


def _plan_approach(plan: StraightPushPlan, model: RobotPlanningModel, X_start: RigidTransform,
                   lift: float, q_home: np.ndarray, step: float) -> None:
    """Home -> above the start (joint space, checked) -> down to the start (straight line)."""
    approach = approach_from_above(model, q_home, X_start, plan.q_arm[0], lifts=(lift,), step=2 * step,
                                   transfer_step=0.05, check=True)
    if not approach.success:
        plan.success, plan.reason = False, approach.reason
        return
    plan.approach_q = approach.q


#: Seconds of a straight-push replay's phases: home to the start of the push, and still at the end.
STRAIGHT_APPROACH_S, STRAIGHT_HOLD_S = 2.0, 0.5


def straight_push_motion(plan: StraightPushPlan, approach_s: float = STRAIGHT_APPROACH_S,
                         hold_s: float = STRAIGHT_HOLD_S) -> Motion:
    """A planned straight push as a motion: home to the start of the push (the plan's approach,
    evenly over ``approach_s`` s), the push at the plan's times, then ``hold_s`` s still."""
    motion = Motion.start(plan.approach_q[0], plan.preshape, label="approach")
    motion.joints(np.vstack([plan.approach_q[1:], plan.q_arm[:1]]), duration=approach_s, label="approach")
    motion.joints(plan.q_arm[1:], times=plan.times[1:], label="push")
    return motion.hold(hold_s, label="hold")
