"""A push-grasp plan as a robot motion, and the motions a feedback push-grasp adds: closing
early where the push stops, and backing off along the executed path before a replan.

Shared by the push-grasp demo and the planner systems, so that a replay and a closed loop move
the arm the same way: from where the arm is, a joint move to above the push's start, straight
down, the push at PUSH_SPEED, the hand closes and holds.
"""

from __future__ import annotations

import dataclasses as dc

import numpy as np

from drake_push.core.errors import InputError
from drake_push.core.robot_facts import Preshape
from drake_push.planning.grasp_plan import GraspPlan
from drake_push.plant.hand import preshape_for_aperture
from drake_push.plant.kinematics import RobotPlanningModel
from drake_push.plant.motion import Motion, approach_from_above, checked_approach, plan_motion

#: Seconds of a push-grasp's phases: the joint move to above the start, the descent, closing, holding.
APPROACH_S, DESCEND_S, CLOSE_S, HOLD_S = 2.0, 1.0, 0.8, 0.7

#: Hand speed along the push (m/s) and backing off it.
PUSH_SPEED = 0.1
BACK_OFF_SPEED = 0.15


def closed_preshape(width: float, preshape: Preshape) -> Preshape:
    """The preshape that closes on an object ``width`` m wide (at least 6 cm), or ``preshape``
    where the hand cannot close that far."""
    try:
        return preshape_for_aperture(max(width, 0.06), preshape.spread)
    except InputError:
        return preshape


@dc.dataclass
class GraspMotion:
    """A push-grasp's motion and what a feedback execution needs of it: when the push starts
    (s), the descent (k, 7) from above the start to the push's first configuration, and the
    push's configurations (m, 7) evenly over its distance."""

    motion: Motion
    t_push: float
    descent: np.ndarray
    push_q: np.ndarray


def push_grasp_motion(plan: GraspPlan, model: RobotPlanningModel, q_from: np.ndarray, closed: Preshape,
                      t0: float = 0.0, speed: float = PUSH_SPEED) -> GraspMotion:
    """From ``q_from`` at ``t0`` s: above the push's start (joint space), straight down (a plain
    joint move where the arm cannot reach high enough), the push, close to ``closed``, hold."""
    # The first collision-free approach, else (as before) the first descent that exists or the
    # joint move unchecked (a planner given ``approach_from`` has already required a free one).
    approach = checked_approach(model, q_from, plan.X_WH[0], plan.q_arm[0])
    if approach is None:
        approach = approach_from_above(model, q_from, plan.X_WH[0], plan.q_arm[0], step=0.025,
                                       max_joint_step=0.3, fallback=True)
    motion = plan_motion(approach, plan.preshape, APPROACH_S, DESCEND_S)
    motion.times = [t0 + t for t in motion.times]
    t_push = motion.t_end
    # (a static grasp, D = 0, still takes the plan's waypoints: a millimetre's time)
    motion.joints(plan.q_arm[1:], distance=max(plan.push_distance, 1e-3), speed=speed, label="push")
    motion.hold(CLOSE_S, closed, label="close").hold(HOLD_S, label="hold")
    return GraspMotion(motion, t_push, approach.descent, np.asarray(plan.q_arm, dtype=float))


def close_now(q_arm: np.ndarray, preshape: Preshape, closed: Preshape, t: float) -> Motion:
    """Stop where the arm is (``q_arm`` at ``t`` s), close the hand and hold."""
    return Motion.start(q_arm, preshape, t, "stop").hold(CLOSE_S, closed, label="close").hold(
        HOLD_S, label="hold")


def back_off_motion(grasp: GraspMotion, q_arm: np.ndarray, s: float, distance: float, preshape: Preshape,
                    t: float) -> Motion:
    """From ``q_arm`` at ``t`` s, ``s`` m into a push of ``distance`` m: back along the executed
    push (its own configurations, no IK) to its start, then up the descent to above it."""
    k = len(grasp.push_q)
    travelled = np.linspace(0.0, distance, k)
    back = grasp.push_q[::-1][travelled[::-1] < s - 1e-9]  # the push's waypoints behind the hand
    motion = Motion.start(q_arm, preshape, t, "back_off")
    if len(back):
        motion.joints(back, distance=max(s, 1e-3), speed=BACK_OFF_SPEED, label="back_off")
    if len(grasp.descent) > 1:
        motion.joints(grasp.descent[::-1][1:], duration=DESCEND_S, label="lift")
    return motion


def joined(first: Motion, then: Motion) -> Motion:
    """``first`` followed by ``then`` (which starts where and when ``first`` ends)."""
    out = Motion(list(first.times), list(first.q_arm), list(first.preshapes), list(first.labels))
    for field in ("times", "q_arm", "preshapes", "labels"):
        getattr(out, field).extend(getattr(then, field)[1:])
    return out
