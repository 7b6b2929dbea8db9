"""A scenario's rearrangement task (``task.rearrange``) as the planning layer's goal.

The schema checks the task's names, enums and numbers; what needs the resolved world is here: the
goal object must be movable (and graspable for a goal in the hand), and a goal pose must put the
object's whole footprint on a support with room above it, clear of the furniture's boards, the
immovable obstacles and the objects that are not movable (the planner can move nothing of these,
so a goal among them could never be reached). Movable objects at the goal pose are fine: clearing
them is the rearrangement planner's job.
"""

from __future__ import annotations

import math

import numpy as np
import shapely

from drake_push.core.errors import InputError
from drake_push.core.world import OVERLAP_AREA_TOL, TOUCH_TOL, Support, WorldModel, place
from drake_push.planning.rearrangement.action import Goal, InHand, PoseGoal
from drake_push.scenario.schema import REARRANGE_GOTOS, REARRANGE_PLANNERS

FIELD = "task.rearrange"


def goal_world_check(world: WorldModel, name: str, pose: tuple[float, float, float] | np.ndarray,
                     support: str | None = None, field: str = f"{FIELD}.goal_pose") -> Support:
    """The support on which object ``name`` at planar ``pose`` (x, y m, theta rad) would stand,
    or InputError (naming ``field``) when that pose is off every support (the whole footprint must
    lie in the support's region), ambiguous, too low under the clearance, or overlaps furniture,
    an immovable obstacle or an object that is not movable. ``support``: "FURNITURE/SUPPORT" if
    the caller names one."""
    obj = world.object(name)
    pose = np.asarray(pose, dtype=float)
    footprint = place(obj.type.section(), pose)
    at = f"({pose[0]:.3f}, {pose[1]:.3f})"
    if support is not None:
        if support not in world.supports:
            known = ", ".join(world.supports) or "none"
            raise InputError(f"{FIELD}.goal_support: no support {support!r} (supports: {known})")
        chosen = world.supports[support]
        if not chosen.region_W.buffer(1e-9).covers(footprint):
            raise InputError(f"{field}: {name!r} at {at} is not inside its support {support}"
                             " (its footprint must lie on the support)")
    else:
        under = [s for s in world.supports.values() if s.region_W.buffer(1e-9).covers(footprint)]
        if not under:
            raise InputError(f"{field}: {name!r} at {at} is off every support"
                             " (its footprint must lie inside a support's region)")
        if len(under) > 1:
            names = ", ".join(s.name for s in under)
            raise InputError(f"{FIELD}.goal_support: several supports under the goal pose ({names}):"
                             " name one")
        chosen = under[0]
    if obj.type.height > chosen.clearance + 1e-9:
        raise InputError(f"{field}: {name!r} is {obj.type.height} m tall, more than the"
                         f" {chosen.clearance} m clearance above {chosen.name}")
    z = (chosen.z, chosen.z + obj.type.height)
    fixed = [(b.name, b.footprint_W, b.z_range) for b in world.boxes]
    fixed += [(o.name, o.footprint_W(), o.z_range) for o in world.objects.values()
              if not o.movable and o.name != name]
    for other, shape, zr in fixed:
        if min(z[1], zr[1]) - max(z[0], zr[0]) <= TOUCH_TOL:
            continue
        if footprint.intersection(shape).area > OVERLAP_AREA_TOL:
            raise InputError(f"{field}: {name!r} at {at} would overlap {other!r}, which cannot be moved")
    return chosen


def check_rearrange_task(world: WorldModel, where: str | None = None) -> None:
    """InputError unless the world's ``task.rearrange`` (if any) can be turned into a goal
    (:func:`rearrangement_task`); ``where``: the file, prefixed to the message."""
    if world.scenario.task.rearrange is None:
        return
    try:
        rearrangement_task(world)
    except InputError as exc:
        message = str(exc)
        if where and not message.startswith(f"{where}: "):
            message = f"{where}: {message}"
        raise InputError(message) from None


def rearrangement_task(world: WorldModel) -> tuple[str, Goal, str, str]:
    """(goal object, goal, planner, goto) of the world's ``task.rearrange``: the goal as the
    planning layer's :class:`InHand` or :class:`PoseGoal` (pose in m, m, rad; ``tol_xy`` the
    task's goal_tolerance). InputError (one line naming the field) where the scenario has no
    rearrangement task or its goal cannot be reached by any rearrangement."""
    task = world.scenario.task.rearrange
    if task is None:
        raise InputError(f"{FIELD}: the scenario has no rearrangement task (add task: {{rearrange: ...}})")
    # a hand-built Scenario has not been through the schema's checks
    for field, value, choices in (("planner", task.planner, REARRANGE_PLANNERS),
                                  ("goto", task.goto, REARRANGE_GOTOS)):
        if value not in choices:
            raise InputError(f"{FIELD}.{field}: must be one of {', '.join(choices)}, got {value!r}"[:200])
    name = task.goal_object
    if name not in world.objects:
        known = ", ".join(world.objects) or "none"
        raise InputError(f"{FIELD}.goal_object: no object named {name!r} (objects: {known})"[:200])
    obj = world.objects[name]
    if not obj.movable:
        raise InputError(f"{FIELD}.goal_object: {name!r} is not movable (movable: false)")
    if task.goal == "in_hand":
        if not obj.type.graspable:
            raise InputError(f"{FIELD}.goal_object: {name!r} ({obj.type.name}) cannot be grasped,"
                             " so it cannot end in the hand")
        goal: Goal = InHand()
    elif task.goal == "pose":
        if task.goal_pose is None:
            raise InputError(f"{FIELD}.goal_pose: goal 'pose' needs a goal_pose {{x, y, theta_deg}}")
        if task.planner == "pick_and_place" and not (obj.type.graspable and obj.type.liftable):
            raise InputError(f"{FIELD}.planner: pick_and_place cannot move {name!r} ({obj.type.name}),"
                             " which cannot be grasped and lifted")
        p = task.goal_pose
        pose = (float(p.x), float(p.y), math.radians(p.theta_deg))
        support = goal_world_check(world, name, pose, task.goal_support)
        goal = PoseGoal(pose=pose, support=support.name, tol_xy=float(task.goal_tolerance))
    else:  # the schema checks the enum; a hand-built Scenario may not have been checked
        raise InputError(f"{FIELD}.goal: must be in_hand or pose, got {task.goal!r}")
    return name, goal, task.planner, task.goto


def footprint_on_support(footprint: shapely.Geometry, support: Support, margin: float = 0.0) -> bool:
    """Whether ``footprint`` lies inside ``support``'s region shrunk by ``margin`` (m)."""
    region = support.region_W.buffer(-margin) if margin > 0 else support.region_W.buffer(1e-9)
    return bool(region.covers(footprint))
