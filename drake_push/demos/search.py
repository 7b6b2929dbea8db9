"""Object search in the Drake diagram (thesis ch. 5, Table 5.1): the WAM removes
clutter in the planned order until the camera sees the hidden target.

Planning is the pure pipeline of this package: :func:`.execution.run_search`
plans with the chosen planner (CC by default) on the abstract problem that
:mod:`.geometry` builds by ray casting, places each removed object on the
placement surface (or in explored space, thesis 5.6) and replans when a removal
reveals an object the camera could not see (thesis 5.7). The planner is not
told where the target is; it reasons only about where it may be.

Execution is kinematic, in the station's diagram: each removal's robot motion is
:func:`drake_push.planning.search.removal.removal_motion` (reach in along the lane, grasp, lift,
back out, set down on the placement support, by default the first empty support open from above
that is not part of the searched furniture, e.g. a side table; retreat to a look pose out of the
camera's view); every waypoint is checked against the furniture afterwards and contacts are reported, not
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

import dataclasses as dc
import io
import time
from pathlib import Path

import numpy as np
from pydrake.geometry import Role
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from drake_push.core import se2
from drake_push.core.errors import InputError
from drake_push.core.paths import camera_image_dir, output_dir, write_bytes_atomically
from drake_push.core.robot_facts import (
    PUSH_PRESHAPE,
    Preshape,
)
from drake_push.core.world import WorldModel
from drake_push.demos import scenario_name
from drake_push.demos.common import route_object_positions
from drake_push.planning.search.execution import SearchRun, run_search
from drake_push.planning.search.geometry import CandidateGrid, ReachModel
from drake_push.planning.search.removal import (
    LOOK_Q,
    LOOK_S,
    RemovalError,
    RemovalMotion,
    furniture_contacts,
    placement_support,
    placement_surface,
    removal_motion,
)
from drake_push.plant.kinematics import RobotPlanningModel
from drake_push.plant.robot import set_hand
from drake_push.station import add_station, connect_robot_trajectory, make_station
from drake_push.systems.held_objects import HeldObjects
from drake_push.viz.meshcat_replay import WORLD_FRAME, Caption, fresh_meshcat, recording

#: A target whose label pixels cover at least this fraction of its unoccluded
#: silhouette counts as fully visible (a few boundary pixels may go to an
#: object whose edge touches the silhouette's edge).
VISIBLE_FRACTION = 0.99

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
    motion = RemovalMotion()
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
            removal_motion(model, motion, obj, index[obj.name], placed, sup, explored, reach, look_q)
        except RemovalError as exc:
            failure = f"no arm motion for removal {len(done) + 1}: {exc}"
            break
        looks.append(motion.t[-1])
        done.append(step)
    arm_contacts = furniture_contacts(model, motion)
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
