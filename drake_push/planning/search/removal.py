"""The removals of an object search (thesis ch. 5) as robot motion: per removal the hand comes
down in front of the object's support, reaches straight in along +x (the reach the accessibility
model assumes), closes, lifts, backs out the way it came, rises clear of the furniture, sets the
object down from above on the placement support (or back in along its lane into explored space,
thesis 5.6), opens, retreats and returns to a look pose out of the camera's view.

Straight hand motions are IK paths (:meth:`RobotPlanningModel.straight_path`); joint-space moves
between them are checked against the furniture and routed through a via configuration when
needed; :func:`furniture_contacts` checks every waypoint afterwards (contacts are reported, not
hidden). Used by the search demo (``demos/search.py``) and by
:class:`~drake_push.systems.search_planner.SearchPlannerSystem`, which plans each removal inside
the diagram from the measured arm.
"""

from __future__ import annotations

import contextlib
import copy
import dataclasses as dc
import math

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.tree import BodyIndex

from drake_push.core.errors import InputError
from drake_push.core.robot_facts import (
    PUSH_PRESHAPE,
    WAM_HOME,
    WAM_POSITION_LOWER,
    WAM_POSITION_UPPER,
    Preshape,
)
from drake_push.core.world import Support, WorldModel, WorldObject
from drake_push.planning.search.execution import PlacementSurface
from drake_push.planning.search.geometry import ReachModel
from drake_push.plant.hand import preshape_for_aperture
from drake_push.plant.kinematics import RobotPlanningModel, push_hand_pose
from drake_push.plant.motion import Motion
from drake_push.plant.robot import set_hand

#: Arm configuration for looking (unless the scenario gives ``robot.initial_arm_q``): the
#: arm swung to the robot's left and folded, out of the camera's view of the furniture.
LOOK_Q = np.array([1.9, -0.8, 0.0, 2.9, 0.0, 0.0, 0.0])

#: Via configurations for transits that would hit furniture in a straight joint-space line:
#: home, and the arm folded up over the base facing the front and the right.
VIA_Q = (WAM_HOME, np.array([0.0, -1.2, 0.0, 2.9, 0.0, 0.6, 0.0]),
         np.array([-1.0, -1.2, 0.0, 2.9, 0.0, 0.6, 0.0]))

#: Palm-centre height above the support while grasping (m), capped by the object.
GRASP_HEIGHT = 0.07

#: Gap between palm and object at the grasp (m).
PALM_GAP = 0.01

#: Palm x before a reach: this far in front of the support's front edge (m), so
#: that the fingertips (8 cm ahead of the palm at the open preshape) stay outside.
FRONT_CLEARANCE = 0.10

#: Step (m) between the lane starts tried over a support open from above, when the one in
#: front of its edge is out of reach.
LANE_START_STEP = 0.05

#: Free height above a support (m) from which on it counts as open from above.
OPEN_TOP = 1.0

#: Lift before backing out with the object (m).
LIFT = 0.03

#: Height above the grasp at which the hand comes to and leaves the front of a
#: support, so that transits pass over furniture rather than through it (m).
RAISE = 0.25

#: Height from which the hand descends onto the placement surface (m).
DROP_HEIGHT = 0.10

#: Joint-space speed of transit moves (rad/s, largest joint), seconds to close or open the hand.
TRANSIT_SPEED = 1.0

CLOSE_S, OPEN_S, HOLD_S, LOOK_S = 1.0, 0.5, 0.2, 0.5

#: Waypoint spacing along straight hand motions (m).
PATH_STEP = 0.02

#: The hand opens this much wider than the object it reaches for (m).
OPEN_MARGIN = 0.07


# ------------------------------------------------------------------ the scene
def placement_support(world: WorldModel, target: WorldObject, name: str | None = None) -> Support:
    """The support removed objects go to: ``name``, else the first support (in
    scenario order) that is open from above (a table, a cabinet's top: the hand
    sets objects down from above), holds no object at the start and is not part
    of the furniture holding the target."""
    if name is not None:
        if name not in world.supports:
            raise InputError(f"placement support {name!r} unknown (supports: {', '.join(world.supports)})")
        return world.supports[name]
    used = {o.support.name for o in world.objects.values()}
    searched = target.support.name.split("/")[0]
    for sup in world.supports.values():
        if sup.name not in used and sup.name.split("/")[0] != searched and sup.clearance >= OPEN_TOP:
            return sup
    raise InputError(f"{world.scenario.name}: no free support open from above for removed objects:"
                     " add furniture with an empty top (e.g. a side table)")


def placement_surface(support: Support, model: RobotPlanningModel, spacing: float = 0.10
                      ) -> PlacementSurface:
    """Slots on ``support`` that the hand reaches palm-forward from above: the
    largest rectangle of grid slots whose placing poses (above the slot and on
    it) all have collision-free IK (the arm against the furniture)."""
    x0, y0, x1, y1 = support.region_W.bounds
    margin = 0.06
    xs = np.arange(x0 + margin + spacing / 2, x1 - margin - spacing / 2 + 1e-9, spacing)
    ys = np.arange(y0 + margin + spacing / 2, y1 - margin - spacing / 2 + 1e-9, spacing)
    p_B = np.asarray(model.world.scenario.robot.base.xyz[:2], float)
    z = support.z + GRASP_HEIGHT

    def reachable(x: float, y: float) -> bool:
        # in front of the robot, within its palm-forward reach, then IK and collisions
        r = math.hypot(x - p_B[0], y - p_B[1])
        if not (0.3 < r < 0.85 and x - p_B[0] > 0.15):
            return False
        for dz in (DROP_HEIGHT, 0.0):
            ik = model.solve_ik(push_hand_pose([x - 0.05, y, z + dz], 0.0), WAM_HOME, restarts=2)
            if not (ik.success and model.collision_free(ik.q)):
                return False
        return True

    ok = np.array([[reachable(x, y) for y in ys] for x in xs], dtype=bool).reshape(len(xs), len(ys))
    best, box = 0, None
    for i0 in range(len(xs)):  # largest all-reachable sub-rectangle (the grid is small)
        for i1 in range(i0, len(xs)):
            rows = ok[i0:i1 + 1].all(axis=0)
            run = 0
            for j, good in enumerate(rows):
                run = run + 1 if good else 0
                if run and run * (i1 - i0 + 1) > best:
                    best, box = run * (i1 - i0 + 1), (i0, i1, j - run + 1, j)
    if box is None:
        raise InputError(f"placement support {support.name}: the arm reaches none of its slots")
    i0, i1, j0, j1 = box
    h = spacing / 2
    return PlacementSurface((float(xs[i0] - h), float(ys[j0] - h), float(xs[i1] + h), float(ys[j1] + h)),
                            spacing)


# ------------------------------------------------------------------ motion
@dc.dataclass
class RemovalMotion:
    """The removals' robot motion (:class:`~drake_push.plant.motion.Motion`, each waypoint
    labelled with what it is for, for the collision report) and the index of the object the
    hand holds at each waypoint (-1: none); ``label`` names the waypoints being added."""

    robot: Motion | None = None
    held: list[int] = dc.field(default_factory=list)
    label: str = "look"

    @property
    def t(self) -> list[float]:
        return self.robot.times if self.robot else []

    @property
    def q(self) -> list[np.ndarray]:
        return self.robot.q_arm if self.robot else []

    @property
    def pre(self) -> list[Preshape]:
        return self.robot.preshapes if self.robot else []

    @property
    def phase(self) -> list[str]:
        return self.robot.labels if self.robot else []

    def add(self, dt: float, q: np.ndarray, pre: Preshape, held: int) -> None:
        if self.robot is None:
            self.robot = Motion.start(q, pre, label=self.label)
        else:
            self.robot.step(dt, q, pre, self.label)
        self.held.append(held)

    def transit(self, q: np.ndarray, pre: Preshape, held: int) -> None:
        q0, q = self.q[-1], np.asarray(q, float)
        dq = float(np.max(np.abs(q - q0)))
        n = max(2, math.ceil(dq / 0.1))
        for s in np.linspace(0, 1, n)[1:]:
            self.add(max(0.5, dq / TRANSIT_SPEED) / (n - 1), (1 - s) * q0 + s * q, pre, held)


def _full_q(model: RobotPlanningModel, q_arm: np.ndarray, pre: Preshape) -> np.ndarray:
    """The planning model's q: arm ``q_arm`` and the hand at ``pre``."""
    plant, robot = model.plant, model.robot
    context = plant.CreateDefaultContext()
    set_hand(plant, context, robot, pre.spread, pre.proximal)
    plant.SetPositions(context, robot.arm, q_arm)
    return plant.GetPositions(context)


def _edge_free(model: RobotPlanningModel, q0: np.ndarray, q1: np.ndarray, pre: Preshape) -> bool:
    return bool(model.checker.CheckEdgeCollisionFree(_full_q(model, q0, pre), _full_q(model, q1, pre)))


def _transit(model: RobotPlanningModel, motion: RemovalMotion, q: np.ndarray, pre: Preshape, held: int
             ) -> None:
    """A joint-space move to ``q``, through a via configuration (:func:`_via`) when
    the straight joint-space line would hit furniture (objects are not checked)."""
    q0 = motion.q[-1]
    if not _edge_free(model, q0, q, pre):
        via = _via(model, q0, q, pre)
        if via is not None:
            motion.transit(via, pre, held)
    motion.transit(q, pre, held)


def _via(model: RobotPlanningModel, q0: np.ndarray, q1: np.ndarray, pre: Preshape,
         tries: int = 300) -> np.ndarray | None:
    """A configuration joining ``q0`` and ``q1`` by two collision-free joint-space
    lines: one of :data:`VIA_Q`, else one sampled around the midpoint (seeded,
    so runs repeat); None if none is found."""
    rng = np.random.default_rng(5)
    mid = 0.5 * (q0 + q1)
    candidates = [*VIA_Q, *(np.clip(mid + rng.normal(0.0, 0.7, 7), WAM_POSITION_LOWER, WAM_POSITION_UPPER)
                            for _ in range(tries))]
    for via in candidates:
        if _edge_free(model, q0, via, pre) and _edge_free(model, via, q1, pre):
            return via
    return None


def _straight(model: RobotPlanningModel, motion: RemovalMotion, X_start: RigidTransform, direction,
              distance: float, speed: float, pre: Preshape, held: int, what: str,
              transit: bool = False):
    """IK along a straight hand motion appended to ``motion`` (a transit first if asked)."""
    # After a transit the arm may come from anywhere (the look pose): seed from home.
    seed = WAM_HOME if transit else motion.q[-1]
    path = model.straight_path(X_start, direction, distance, step=PATH_STEP, q_seed=seed)
    if not path.success and transit:
        # The start is free after a transit: trace the path from its end instead.
        d = np.asarray(direction, float) / np.linalg.norm(direction)
        X_end = RigidTransform(X_start.rotation(), X_start.translation() + d * distance)
        back = model.straight_path(X_end, -d, distance, step=PATH_STEP, q_seed=seed)
        if back.success:
            path = dc.replace(back, q=back.q[::-1], X_WH=back.X_WH[::-1])
    if not path.success:
        raise RemovalError(f"{what}: {path.reason}")
    if transit:
        motion.label = f"move to {what}"
        _transit(model, motion, path.q[0], pre, held)
    else:
        jump = float(np.max(np.abs(path.q[0] - motion.q[-1])))
        if jump > 0.05:
            raise RemovalError(f"{what}: the path starts {jump:.2f} rad from where the arm is")
    dt = (distance / max(1, len(path.q) - 1)) / speed
    motion.label = what
    for q in path.q[1:]:
        motion.add(dt, q, pre, held)
    return path


def _retrace(model: RobotPlanningModel, motion: RemovalMotion, path, offset, speed: float, pre: Preshape,
             held: int, what: str) -> None:
    """Back along a straight ``path`` shifted by ``offset`` (m): each waypoint's IK
    seeded from the configuration that reached it on the way in, so the way out
    stays on the way in's branch of solutions."""
    qs = []
    for q_in, X in zip(path.q[::-1], path.X_WH[::-1], strict=True):
        X_out = RigidTransform(X.rotation(), X.translation() + np.asarray(offset, float))
        res = model.solve_ik(X_out, q_in, stay_close=10.0)
        if not res.success:
            raise RemovalError(f"{what}: {res.reason}")
        qs.append(res.q)
    qs = np.array(qs)
    if float(np.max(np.abs(np.diff(np.vstack([motion.q[-1], qs]), axis=0)))) > 0.25:
        raise RemovalError(f"{what}: joint jump (path not continuous)")
    step = float(np.linalg.norm(path.X_WH[-1].translation() - path.X_WH[0].translation())) \
        / max(1, len(qs) - 1)
    motion.label = what
    for q in qs:
        motion.add(step / speed, q, pre, held)


class RemovalError(Exception):
    pass


def _reach_in(model: RobotPlanningModel, motion: RemovalMotion, R: RigidTransform, x_pre: float,
              x_grasp: float, y: float, z: float, reach: ReachModel, open_hand: Preshape, nothing: int,
              name: str):
    """Come down to the lane's start at ``x_pre`` (else go straight there), reach in along +x."""
    try:
        _straight(model, motion, RigidTransform(R.rotation(), [x_pre, y, z + RAISE]), [0, 0, -1], RAISE,
                  2 * reach.speed, open_hand, nothing, f"come down to {name}'s lane", transit=True)
        came_down = True
    except RemovalError:
        came_down = False  # straight to the lane's start instead
    return _straight(model, motion, RigidTransform(R.rotation(), [x_pre, y, z]), [1, 0, 0],
                     x_grasp - x_pre, reach.speed, open_hand, nothing, f"reach to {name}",
                     transit=not came_down)


def removal_motion(model: RobotPlanningModel, motion: RemovalMotion, obj: WorldObject, index: int,
                    placed: np.ndarray, place_support: Support, explored: bool,
                    reach: ReachModel, look_q: np.ndarray) -> None:
    """Look pose -> reach in -> grasp -> lift -> back out -> place -> look pose."""
    fp = obj.footprint_W()
    minx, miny, _, maxy = fp.bounds
    x, y, _ = obj.pose
    d = x - minx + PALM_GAP  # palm to object centre along +x
    h = min(GRASP_HEIGHT, 0.6 * obj.type.height)
    x_front = obj.support.region_W.bounds[0]
    x_grasp = x - d
    x_pre = min(x_front - FRONT_CLEARANCE, x_grasp)
    z = obj.z + h
    R = push_hand_pose([0, 0, 0], 0.0)
    width = maxy - miny
    closed = preshape_for_aperture(float(np.clip(width, 0.01, 0.23)))
    # open only as wide as needed: the accessibility lane is HAND_WIDTH wide
    open_hand = preshape_for_aperture(float(np.clip(width + OPEN_MARGIN, 0.02, 0.24)))
    nothing = -1
    # come down in front of the support (clear of the furniture), reach in along +x, close;
    # on a support open from above (a table) the hand may also come down over it, nearer the
    # object, where the lane's start in front of the edge is too close to the robot to reach
    starts = [x_pre]
    if obj.support.clearance >= OPEN_TOP:
        starts += [float(v) for v in np.arange(x_pre + LANE_START_STEP, x_grasp - 1e-9, LANE_START_STEP)]
    for k, x_start in enumerate(starts):
        saved = (copy.deepcopy(motion.robot), list(motion.held), motion.label)
        try:
            way_in = _reach_in(model, motion, R, x_start, x_grasp, y, z, reach, open_hand, nothing, obj.name)
            motion.label = f"grasp {obj.name}"
            motion.add(CLOSE_S, motion.q[-1], closed, nothing)
            motion.add(HOLD_S, motion.q[-1], closed, index)  # grasped from here (the hand is still)
            # lift and back out
            _straight(model, motion, RigidTransform(R.rotation(), [x_grasp, y, z]), [0, 0, 1], LIFT,
                      reach.speed / 2, closed, index, f"lift {obj.name}")
            _retrace(model, motion, way_in, [0, 0, LIFT], reach.speed, closed, index,
                     f"back out with {obj.name}")
            break
        except RemovalError:
            if k == len(starts) - 1:
                raise
            motion.robot, motion.held, motion.label = saved
    with contextlib.suppress(RemovalError):  # up, clear of the furniture, where the arm can
        _straight(model, motion, RigidTransform(R.rotation(), [x_pre, y, z + LIFT]), [0, 0, 1],
                  RAISE - LIFT, 2 * reach.speed, closed, index, f"raise {obj.name}")
    px, py = placed[0], placed[1]
    zp = place_support.z + h
    if explored:  # back in along the object's own lane direction at the placement's y
        xf = place_support.region_W.bounds[0] - FRONT_CLEARANCE
        xg = px - d
        carry = _straight(model, motion, RigidTransform(R.rotation(), [min(xf, xg), py, zp + LIFT]),
                          [1, 0, 0], xg - min(xf, xg), reach.speed, closed, index,
                          f"carry {obj.name} into explored space", transit=True)
        _straight(model, motion, RigidTransform(R.rotation(), [xg, py, zp + LIFT]), [0, 0, -1], LIFT,
                  reach.speed / 2, closed, index, f"set {obj.name} down")
        way_out, offset = carry, [0, 0, -LIFT]  # back out of the lane at the set-down height
    else:  # from above onto the placement surface
        xg = px - d
        way_out = _straight(model, motion, RigidTransform(R.rotation(), [xg, py, zp + DROP_HEIGHT]),
                            [0, 0, -1], DROP_HEIGHT, reach.speed, closed, index, f"set {obj.name} down",
                            transit=True)
        offset = [0, 0, 0]  # straight back up, the open fingers around the object
    motion.label = f"release {obj.name}"
    motion.add(HOLD_S, motion.q[-1], closed, nothing)  # released here
    motion.add(OPEN_S, motion.q[-1], open_hand, nothing)
    _retrace(model, motion, way_out, offset, reach.speed, open_hand, nothing, f"retreat from {obj.name}")
    motion.label = "back to the look pose"
    _transit(model, motion, look_q, open_hand, nothing)
    motion.label = "look"
    motion.add(1.0, look_q, PUSH_PRESHAPE, nothing)  # the hand back to its look preshape
    motion.add(LOOK_S, look_q, PUSH_PRESHAPE, nothing)


def furniture_contacts(model: RobotPlanningModel, motion: RemovalMotion) -> list[str]:
    """Where the robot touches furniture along the motion ("phase: robot body-furniture"),
    checked at every waypoint with the hand at its preshape there. Objects are left
    out: the reach lanes are clear by construction (accessibility), and the held
    object is not in the model."""
    found: dict[str, None] = {}
    plant = model.plant
    for q, pre, phase in zip(motion.q, motion.pre, motion.phase, strict=True):
        full = _full_q(model, q, pre)
        if model.checker.CheckConfigCollisionFree(full):
            continue
        clearance = model.checker.CalcRobotClearance(full, 0.01)
        for a, b, d in zip(clearance.robot_indices(), clearance.other_indices(), clearance.distances(),
                           strict=True):
            if d < 0:
                found[f"{phase}: {plant.get_body(BodyIndex(int(a))).name()}-"
                      f"{plant.get_body(BodyIndex(int(b))).name()}"] = None
    return list(found)
