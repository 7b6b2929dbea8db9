"""Object search in the Drake diagram (thesis ch. 5, Table 5.1): the WAM removes
clutter in the planned order until the camera sees the hidden target.

Planning is the pure pipeline of this package: :func:`.execution.run_search`
plans with the chosen planner (CC by default) on the abstract problem that
:mod:`.geometry` builds by ray casting, places each removed object on the
placement surface (or in explored space, thesis 5.6) and replans when a removal
reveals an object the camera could not see (thesis 5.7). The planner is not
told where the target is; it reasons only about where it may be.

Execution is kinematic, in the station's diagram: per removal the hand comes
down in front of the object's support, reaches straight in along +x (the reach
the accessibility model assumes), closes, lifts, backs out the way it came,
rises clear of the furniture, sets the object down from above on the placement
support (by default the first empty support open from above that is not part of
the searched furniture, e.g. a side table), opens, retreats and returns to a look
pose out of the camera's view. Straight hand motions are IK paths
(:meth:`RobotPlanningModel.straight_path`); joint-space moves between them are
checked against the furniture and routed through a via configuration when
needed; every waypoint is checked afterwards and contacts are reported, not
hidden. :class:`drake_push.systems.held_objects.HeldObjects` makes the held
object follow the hand; because the station's ``object_poses`` input is planar
at the start heights, the demo routes the plant positions through
:class:`~drake_push.systems.held_objects.ObjectPositionsOverride` so that lifted
and set-down objects are drawn (and rendered) where they are. The diagram is
played back by stepping time and publishing, not by a Simulator: nothing is
integrated, and stepping the station's discrete plant would run contact on
geometry that the plan moves kinematically. At the look pose after each removal
the station's ``RgbdSensor`` renders the scene.

Visibility in the diagram is decided from the label image: the target counts as
fully visible when its pixels cover its unoccluded silhouette (the same camera
rendering the furniture, the robot at the look pose and the target alone),
within :data:`VISIBLE_FRACTION`. The label image, not the ray caster, decides
because it is what the simulated sensor reports, covers the whole silhouette
instead of 17 sampled points, and so checks the planner's geometric model
independently; each step reports both, and the run stops at the first look
where the image shows the target whole.
"""

from __future__ import annotations

import contextlib
import copy
import dataclasses as dc
import io
import math
import time
from pathlib import Path

import numpy as np
from pydrake.geometry import Role
from pydrake.math import RigidTransform
from pydrake.multibody.tree import BodyIndex
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from drake_push.core import se2
from drake_push.core.errors import InputError
from drake_push.core.paths import camera_image_dir, output_dir, write_bytes_atomically
from drake_push.core.robot_facts import (
    PUSH_PRESHAPE,
    WAM_HOME,
    WAM_POSITION_LOWER,
    WAM_POSITION_UPPER,
    Preshape,
)
from drake_push.core.world import Support, WorldModel, WorldObject
from drake_push.demos import scenario_name
from drake_push.demos.common import route_object_positions
from drake_push.planning.search.execution import PlacementSurface, SearchRun, run_search
from drake_push.planning.search.geometry import CandidateGrid, ReachModel
from drake_push.plant.hand import preshape_for_aperture
from drake_push.plant.kinematics import RobotPlanningModel, push_hand_pose
from drake_push.plant.motion import Motion
from drake_push.plant.robot import set_hand
from drake_push.station import add_station, connect_robot_trajectory, make_station
from drake_push.systems.held_objects import HeldObjects
from drake_push.viz.meshcat_replay import WORLD_FRAME, Caption, fresh_meshcat, recording

#: A target whose label pixels cover at least this fraction of its unoccluded
#: silhouette counts as fully visible (a few boundary pixels may go to an
#: object whose edge touches the silhouette's edge).
VISIBLE_FRACTION = 0.99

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


@dc.dataclass
class SearchDemoStep:
    removed: str
    placement: str  # "surface" or "explored"
    placed_at: list[float]  # planar pose where the object was set down (x, y, theta)
    revealed: list[str]  # hidden objects that came into view (ray casting, replanning)
    elapsed: float  # s of the planner's time model (eq. 5.1) after this removal
    visible_fraction: float  # target label pixels / unoccluded silhouette pixels
    ray_cast_visible: bool  # the geometry module's verdict (every sampled ray clear)
    seen_in_image: list[str]  # movable objects with any pixel in the label image
    look_time: float  # s of simulated time at which the camera looked
    image: str | None  # the camera's RGB image at that look, if written


@dc.dataclass
class SearchDemoResult:
    scenario: str
    html: str
    target: str
    algorithm: str
    found: bool  # the label image showed the target fully visible
    removals: int
    removed: list[str]
    replans: int
    initially_hidden: list[str]
    search_time: float  # s of the planner's time model until the target was seen
    initial_visible_fraction: float
    silhouette_px: int
    sim_seconds: float
    planning_s: float
    wall_s: float
    steps: list[SearchDemoStep]
    ray_cast_found: bool  # the ray caster agreed at the last step
    #: Waypoints where the robot touches furniture, "phase: body-body" (kinematic
    #: execution does not stop for them; the planner does not check the arm).
    arm_contacts: list[str] = dc.field(default_factory=list)
    #: p_WO of every object at the end, as the scene graph (Meshcat, the camera) has it (m).
    final_positions: dict[str, list[float]] = dc.field(default_factory=dict)
    failure: str | None = None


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
class _Motion:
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


def _transit(model: RobotPlanningModel, motion: _Motion, q: np.ndarray, pre: Preshape, held: int) -> None:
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


def _straight(model: RobotPlanningModel, motion: _Motion, X_start: RigidTransform, direction,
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
        raise _MotionError(f"{what}: {path.reason}")
    if transit:
        motion.label = f"move to {what}"
        _transit(model, motion, path.q[0], pre, held)
    else:
        jump = float(np.max(np.abs(path.q[0] - motion.q[-1])))
        if jump > 0.05:
            raise _MotionError(f"{what}: the path starts {jump:.2f} rad from where the arm is")
    dt = (distance / max(1, len(path.q) - 1)) / speed
    motion.label = what
    for q in path.q[1:]:
        motion.add(dt, q, pre, held)
    return path


def _retrace(model: RobotPlanningModel, motion: _Motion, path, offset, speed: float, pre: Preshape,
             held: int, what: str) -> None:
    """Back along a straight ``path`` shifted by ``offset`` (m): each waypoint's IK
    seeded from the configuration that reached it on the way in, so the way out
    stays on the way in's branch of solutions."""
    qs = []
    for q_in, X in zip(path.q[::-1], path.X_WH[::-1], strict=True):
        X_out = RigidTransform(X.rotation(), X.translation() + np.asarray(offset, float))
        res = model.solve_ik(X_out, q_in, stay_close=10.0)
        if not res.success:
            raise _MotionError(f"{what}: {res.reason}")
        qs.append(res.q)
    qs = np.array(qs)
    if float(np.max(np.abs(np.diff(np.vstack([motion.q[-1], qs]), axis=0)))) > 0.25:
        raise _MotionError(f"{what}: joint jump (path not continuous)")
    step = float(np.linalg.norm(path.X_WH[-1].translation() - path.X_WH[0].translation())) \
        / max(1, len(qs) - 1)
    motion.label = what
    for q in qs:
        motion.add(step / speed, q, pre, held)


class _MotionError(Exception):
    pass


def _reach_in(model: RobotPlanningModel, motion: _Motion, R: RigidTransform, x_pre: float, x_grasp: float,
              y: float, z: float, reach: ReachModel, open_hand: Preshape, nothing: int, name: str):
    """Come down to the lane's start at ``x_pre`` (else go straight there), reach in along +x."""
    try:
        _straight(model, motion, RigidTransform(R.rotation(), [x_pre, y, z + RAISE]), [0, 0, -1], RAISE,
                  2 * reach.speed, open_hand, nothing, f"come down to {name}'s lane", transit=True)
        came_down = True
    except _MotionError:
        came_down = False  # straight to the lane's start instead
    return _straight(model, motion, RigidTransform(R.rotation(), [x_pre, y, z]), [1, 0, 0],
                     x_grasp - x_pre, reach.speed, open_hand, nothing, f"reach to {name}",
                     transit=not came_down)


def _removal_motion(model: RobotPlanningModel, motion: _Motion, obj: WorldObject, index: int,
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
        except _MotionError:
            if k == len(starts) - 1:
                raise
            motion.robot, motion.held, motion.label = saved
    with contextlib.suppress(_MotionError):  # up, clear of the furniture, where the arm can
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


def _furniture_contacts(model: RobotPlanningModel, motion: _Motion) -> list[str]:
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


# ------------------------------------------------------------------ camera
def label_of(station, name: str) -> int:
    """The render label of object ``name`` in the station's camera images (its pixels in the label image)."""
    plant, inspector = station.plant, station.scene_graph.model_inspector()
    body = plant.GetBodyByName(name)
    for g in inspector.GetGeometries(plant.GetBodyFrameIdOrThrow(body.index()), Role.kPerception):
        return int(inspector.GetPerceptionProperties(g).GetProperty("label", "id"))
    raise InputError(f"{name}: no perception geometry to label")


def _labels(station, root_context) -> np.ndarray:
    camera = station.camera
    image = camera.label_image_output_port().Eval(camera.GetMyContextFromRoot(root_context))
    return np.asarray(image.data).squeeze(-1).copy()


def _rgb(station, root_context) -> np.ndarray:
    camera = station.camera
    image = camera.color_image_output_port().Eval(camera.GetMyContextFromRoot(root_context))
    return np.asarray(image.data)[:, :, :3].copy()


def target_silhouette(world: WorldModel, target_name: str, q_robot: np.ndarray) -> np.ndarray:
    """The target's pixels (bool image) as the scenario camera sees it with no
    other object in the scene and the robot at ``q_robot`` (arm then hand)."""
    alone = dc.replace(world, objects={target_name: world.objects[target_name]})
    diagram, station = make_station(alone, mode="kinematic")
    context = diagram.CreateDefaultContext()
    diagram.GetInputPort("robot_positions").FixValue(context, q_robot)
    diagram.GetInputPort("object_poses").FixValue(context, station.initial_object_poses())
    labels = np.asarray(diagram.GetOutputPort("camera_label_image").Eval(context).data).squeeze(-1)
    return labels == label_of(station, target_name)


def _robot_q(plant, robot, q_arm: np.ndarray, pre: Preshape) -> np.ndarray:
    context = plant.CreateDefaultContext()
    set_hand(plant, context, robot, pre.spread, pre.proximal)
    return np.concatenate([q_arm, plant.GetPositions(context, robot.hand)])


def _save_png(image: np.ndarray, path: Path) -> str:
    """Write ``image`` as a PNG atomically (nothing but a regular file is replaced)."""
    from PIL import Image  # Pillow only when an image is saved

    data = io.BytesIO()
    Image.fromarray(image).save(data, format="PNG")
    return str(write_bytes_atomically(path, data.getvalue()))


# ------------------------------------------------------------------ the demo
def run_search_demo(world: WorldModel, html: str | Path, meshcat=None, *, algorithm: str = "cc",
                    reuse_explored: bool = False, placement: str | None = None,
                    resolution: float = 0.02, max_removals: int | None = None,
                    images: bool = True, seed: int = 0, source: str | Path | None = None
                    ) -> SearchDemoResult:
    """Plan a search for ``task.search_target``, carry it out in the diagram and
    write the Meshcat replay to ``html`` (camera images beside it, ``*_camera/``).

    ``reuse_explored``: set objects down in explored space where thesis 5.6
    allows (else always on the placement support). ``placement``: the support
    removed objects go to (default: see :func:`placement_support`).
    ``max_removals`` cuts the run short (for tests). ``source``: the scenario file, for naming.
    """
    start = time.perf_counter()
    where = scenario_name(world, source)
    image_dir = output_dir(camera_image_dir(html), "--html's camera images") if images else None
    camera = world.camera
    target_name = world.scenario.task.search_target
    if camera is None:
        raise InputError(f"{where}: no camera: object search needs one")
    if target_name is None:
        raise InputError(f"{where}: task.search_target: name the hidden object")
    target = world.objects[target_name]
    others = dc.replace(world, objects={k: v for k, v in world.objects.items() if k != target_name})
    reach = ReachModel()

    # --- plan (pure): the removals, placements and replans until the ray caster sees the target
    model = RobotPlanningModel(world, PUSH_PRESHAPE, include_objects=False)
    place_support = placement_support(world, target, placement)
    surface = placement_surface(place_support, model)
    run: SearchRun = run_search(others, camera, target.type, target.pose, target.z, algorithm=algorithm,
                                surface=surface, reuse_explored=reuse_explored,
                                grid=CandidateGrid(resolution=resolution), reach=reach, seed=seed)
    steps = run.steps[:max_removals] if max_removals is not None else run.steps
    for step in steps:
        if step.placement == "away":
            raise InputError(f"{where}: the placement surface {place_support.name} has no free slot left"
                             f" for {step.removed!r} ({len(surface.slots())} slots the arm reaches)")
        kind = world.objects[step.removed].type
        if not kind.liftable:
            raise InputError(f"{where}: the plan removes {step.removed!r}, a {kind.name} the hand cannot"
                             " lift: the search demo picks objects up")

    # --- motion: one look pose per removal
    names = [o.name for o in world.objects.values() if o.movable]
    index = {n: i for i, n in enumerate(names)}
    motion = _Motion()
    look_q = np.asarray(world.initial_arm_q if world.initial_arm_q is not None else LOOK_Q, float)
    motion.add(0.0, look_q, PUSH_PRESHAPE, -1)
    motion.add(LOOK_S, look_q, PUSH_PRESHAPE, -1)
    looks = [motion.t[-1]]
    failure = None
    done = []
    for step in steps:
        obj = world.objects[step.removed]
        explored = step.placement == "explored"
        sup = obj.support if explored else place_support
        placed = np.asarray(step.placed_at, float)
        try:
            _removal_motion(model, motion, obj, index[obj.name], placed, sup, explored, reach, look_q)
        except _MotionError as exc:
            failure = f"no arm motion for removal {len(done) + 1}: {exc}"
            break
        looks.append(motion.t[-1])
        done.append(step)
    arm_contacts = _furniture_contacts(model, motion)
    planning_s = time.perf_counter() - start

    # --- the diagram: station + plan source + held objects (3-D poses into the plant's q)
    meshcat = fresh_meshcat(meshcat)
    builder = DiagramBuilder()
    station = add_station(builder, world, meshcat, mode="kinematic")
    plant, robot = station.plant, station.robot
    connect_robot_trajectory(builder, station, motion.robot.trajectory(plant, robot))
    X_WO = [se2.to_transform(world.objects[n].pose, world.objects[n].z) for n in station.object_names]
    held = builder.AddNamedSystem("held_objects", HeldObjects(plant, robot, station.object_names, X_WO))
    grasped = PiecewisePolynomial.ZeroOrderHold(
        [*motion.t, motion.t[-1] + 1.0], np.array([[*motion.held, -1]], float))

    grasp_source = builder.AddNamedSystem("grasp_source", TrajectorySource(grasped))
    builder.Connect(builder.GetSubsystemByName("plan_source").get_output_port(),
                    held.GetInputPort("robot_positions"))
    builder.Connect(grasp_source.get_output_port(), held.GetInputPort("grasped"))
    builder.Connect(held.GetOutputPort("object_poses"), station.object_poses_input)
    route_object_positions(builder, station, held.GetOutputPort("object_positions"))
    diagram = builder.Build()

    silhouette = target_silhouette(world, target_name, _robot_q(plant, robot, look_q, PUSH_PRESHAPE))
    if not silhouette.any():
        raise InputError(f"{where}: the camera cannot see {target_name!r} even with nothing in the way")
    target_label = label_of(station, target_name)
    labels_of = {label_of(station, n): n for n in station.object_names if n != target_name}

    context = diagram.CreateDefaultContext()
    held_context = held.GetMyMutableContextFromRoot(context)
    held_values = held.AllocateDiscreteVariables()
    frame_dt = world.scenario.simulation.publish_period

    def play_to(t_end: float) -> None:
        # Kinematic playback: nothing is integrated, so step time by hand; update
        # only the held objects (the station's plant would step contact on
        # geometry that the plan moves kinematically) and publish to Meshcat.
        t = context.get_time()
        for t_k in [*np.arange(t + frame_dt, t_end, frame_dt), t_end]:
            context.SetTime(float(t_k))
            held.CalcForcedDiscreteVariableUpdate(held_context, held_values)
            held_context.SetDiscreteState(held_values)
            diagram.ForcedPublish(context)

    def look(t: float, k: int) -> tuple[float, list[str], str | None]:
        play_to(t)
        labels = _labels(station, context)
        fraction = float((labels[silhouette] == target_label).sum() / silhouette.sum())
        seen = sorted(labels_of[v] for v in np.unique(labels) if int(v) in labels_of)
        path = _save_png(_rgb(station, context), image_dir / f"look_{k:02d}.png") if images else None
        return fraction, seen, path

    caption = Caption(
        f"Object search: the WAM removes objects until the camera sees {target_name} whole",
        (f"{algorithm} plan; each removed object goes to a free place; the arm returns to the look pose "
         "for the camera after every removal.",), (WORLD_FRAME,))
    with recording(meshcat, html, caption) as replay:
        initial_fraction, _, _ = look(looks[0], 0)
        out_steps: list[SearchDemoStep] = []
        found = initial_fraction >= VISIBLE_FRACTION
        for k, step in enumerate(done if not found else [], start=1):
            fraction, seen, path = look(looks[k], k)
            # the hand keeps its orientation, so the object keeps its yaw wherever it goes
            placed_at = [*map(float, step.placed_at[:2]), float(world.objects[step.removed].pose[2])]
            out_steps.append(SearchDemoStep(step.removed, step.placement, placed_at, list(step.revealed),
                                            step.elapsed, fraction, step.found, seen, float(looks[k]), path))
            if fraction >= VISIBLE_FRACTION:
                found = True
                break
    out = replay.path
    # where the scene graph (so Meshcat and the camera) has each object at the end
    query = station.query_object_output.Eval(station.scene_graph.GetMyContextFromRoot(context))
    final = {n: query.GetPoseInWorld(plant.GetBodyFrameIdOrThrow(plant.GetBodyByName(n).index()))
             .translation().round(4).tolist() for n in station.object_names}
    if failure is None and not found:
        failure = run.failure or ("the plan ran out before the camera saw the target whole"
                                  if max_removals is None or len(done) < max_removals else None)
    return SearchDemoResult(
        scenario=str(source if source is not None else where), html=str(out), target=target_name,
        algorithm=algorithm, found=found,
        removals=len(out_steps), removed=[s.removed for s in out_steps], replans=run.replans,
        initially_hidden=list(run.initially_hidden),
        search_time=out_steps[-1].elapsed if out_steps else 0.0,
        initial_visible_fraction=initial_fraction, silhouette_px=int(silhouette.sum()),
        sim_seconds=float(context.get_time()), planning_s=planning_s,
        wall_s=time.perf_counter() - start, steps=out_steps,
        ray_cast_found=out_steps[-1].ray_cast_visible if out_steps else run.found and not run.steps,
        arm_contacts=arm_contacts, final_positions=final, failure=failure,
    )
