"""The push-grasp demo: plan a push-grasp under pose uncertainty in clutter, replay it in Meshcat."""

from __future__ import annotations

import dataclasses as dc
import math
import time
from pathlib import Path

import numpy as np
from pydrake.geometry import Rgba
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.trajectories import PiecewisePolynomial

from drake_push.capture.region import region_outline
from drake_push.core import se2
from drake_push.core.errors import InputError
from drake_push.core.robot_facts import WAM_HOME
from drake_push.core.world import WorldModel
from drake_push.demos import scenario_name
from drake_push.demos.common import grasp_target
from drake_push.planning.grasp_motion import (
    APPROACH_S,
    DESCEND_S,
    PUSH_SPEED,
    closed_preshape,
    push_grasp_motion,
)
from drake_push.planning.grasp_scene import make_scene
from drake_push.planning.push_grasp import GraspPlanner, plan_push_grasp
from drake_push.planning.static_grasp import plan_static_grasp
from drake_push.plant.kinematics import RobotPlanningModel
from drake_push.plant.motion import Motion
from drake_push.station import add_station, connect_robot_trajectory
from drake_push.systems.plan_source import PlanarPoseSource
from drake_push.viz.meshcat_replay import (
    WORLD_FRAME,
    Caption,
    animate_pose_samples,
    draw_pose_samples,
    fresh_meshcat,
    recording,
)


@dc.dataclass
class PushGraspDemoResult:
    scenario: str
    html: str
    success: bool
    reason: str
    planning_s: float
    setup_s: float
    push_distance: float
    aperture: float
    direction_deg: float
    samples: int
    sim_seconds: float
    wall_s: float
    static_grasp_possible: bool




#: The colour of the uncertainty samples' translucent copies (unlike any object's).
SAMPLE_RGB = (0.55, 0.25, 0.85)

#: The capture region's outline on the table, and the hand's start-to-end path.
REGION_RGBA = (0.1, 0.65, 0.2, 1.0)
PATH_RGBA = (0.1, 0.1, 0.1, 1.0)


def run_push_grasp_demo(world: WorldModel, html: str | Path, meshcat=None, seed: int = 0, *,
                        source: str | Path | None = None) -> PushGraspDemoResult:
    """Plan a push-grasp of the scenario's ``task.grasp_target`` under its pose
    uncertainty, run the kinematic diagram (plan source + predicted object motion)
    while recording Meshcat, draw every uncertainty sample as a translucent copy that
    moves along its own predicted push (the funnel into the hand is the chapter's point),
    and write a standalone replay to ``html``. ``source``: the scenario file, for naming."""
    start = time.perf_counter()
    where = scenario_name(world, source)
    target = grasp_target(world, where)
    planner = GraspPlanner(world, target)
    scene = make_scene(world, target, seed=seed)
    plan = plan_push_grasp(planner, scene, predict=True)
    if not plan.success:
        raise InputError(f"{where}: no push-grasp: {plan.reason}")
    static = plan_static_grasp(planner, scene)
    motion = _grasp_motion(world, target, plan, planner.models[plan.preshape])
    t_push0 = APPROACH_S + DESCEND_S

    meshcat = fresh_meshcat(meshcat)
    builder = DiagramBuilder()
    station = add_station(builder, world, meshcat, mode="kinematic")
    connect_robot_trajectory(builder, station, motion.trajectory(station.plant, station.robot))
    # objects: the target follows the predicted push of its nominal pose; the rest stay
    path = plan.predicted_motion[0]  # sample 0 is the nominal pose
    k = len(path)
    t_obj = np.concatenate([[0.0], t_push0 + np.linspace(0, plan.push_distance / PUSH_SPEED, k)])
    base = station.initial_object_poses().reshape(-1, 3)
    cols = np.repeat(base[None], k + 1, axis=0)
    i = station.object_names.index(target)
    cols[1:, i] = path
    cols[0, i] = path[0]
    poses = PlanarPoseSource(PiecewisePolynomial.FirstOrderHold(t_obj, cols.reshape(k + 1, -1).T))
    pose_source = builder.AddNamedSystem("object_motion", poses)
    builder.Connect(pose_source.get_output_port(), station.object_poses_input)
    diagram = builder.Build()
    obj = world.object(target)
    folders = draw_pose_samples(meshcat, obj.type, obj.z, plan.predicted_motion[:, 0], alpha=0.2,
                                rgb=SAMPLE_RGB)
    _draw_capture_region(meshcat, planner.regions[plan.preshape], plan, obj.z)
    caption = _caption(target, tuple(obj.type.rgba), plan, len(folders), static.success)
    simulator = Simulator(diagram)
    with recording(meshcat, html, caption) as replay:
        simulator.AdvanceTo(motion.t_end)
        animate_pose_samples(meshcat, folders, t_obj[1:], plan.predicted_motion, obj.z)
    out = replay.path
    return PushGraspDemoResult(str(source if source is not None else where), str(out), True, "",
                               plan.planning_s, planner.setup_s, plan.push_distance, plan.aperture,
                               math.degrees(plan.direction), len(scene.goal_samples), float(motion.t_end),
                               time.perf_counter() - start, static.success)


def capture_outline_W(region, X_Wh: np.ndarray, theta_hO: float, distance: float) -> np.ndarray:
    """(K, 2) the outline, in the world plane, of the object positions that a push of ``distance``
    (m) from the hand pose ``X_Wh`` captures, for the object at orientation ``theta_hO`` (rad) in
    the hand frame h: the region's slice, as :func:`drake_push.capture.region.region_outline`."""
    j = 0 if region.round else int(np.floor(np.mod(theta_hO, region.period) / region.spec.dtheta)) \
        % len(region.theta)
    y, lo, hi = region_outline(region, distance, j)
    keep = hi > lo
    p_h = np.vstack([np.column_stack([lo[keep], y[keep]]), np.column_stack([hi[keep], y[keep]])[::-1]])
    return se2.transform_points(np.asarray(X_Wh, float), p_h)


def _draw_capture_region(meshcat, region, plan, z: float) -> None:
    """On the table: the capture region of the planned push (green outline) and the palm centre's
    path from the push's start to its end (black)."""
    theta_hO = float(se2.relative(plan.X_Wh_start, plan.predicted_motion[0, 0])[2])
    ring = capture_outline_W(region, plan.X_Wh_start, theta_hO, plan.push_distance)
    if len(ring) >= 3:
        ring = np.vstack([ring, ring[:1]])
        meshcat.SetLine("capture_region", np.vstack([ring.T, np.full(len(ring), z + 0.002)]), 3.0,
                        Rgba(*REGION_RGBA))
    palm = np.array([plan.X_Wh_start[:2], plan.X_Wh_end[:2]])
    meshcat.SetLine("hand_path", np.vstack([palm.T, np.full(2, z + 0.002)]), 3.0, Rgba(*PATH_RGBA))


def _caption(target: str, rgba: tuple, plan, n: int, static: bool) -> Caption:
    """What the push-grasp replay draws."""
    return Caption(
        f"Push-grasp of {target}: a {100 * plan.push_distance:.0f} cm push, aperture "
        f"{100 * plan.aperture:.0f} cm",
        (f"Each translucent copy is one of {n} samples of {target}'s uncertain pose; during the push each "
         "moves along its own predicted quasi-static motion, and all end inside the hand: the capture "
         "region funnels the uncertainty into the grasp.",
         "static grasp (close without pushing) possible: " + ("yes" if static else "no")),
        ((f"{target}: moved along the nominal sample's prediction", rgba),
         ("pose samples (predicted motion each)", (*SAMPLE_RGB, 0.2)),
         (f"capture region of this {100 * plan.push_distance:.0f} cm push: every sample starts inside it",
          REGION_RGBA),
         ("the palm centre's path during the push", PATH_RGBA), WORLD_FRAME))


def _grasp_motion(world: WorldModel, target: str, plan, model: RobotPlanningModel) -> Motion:
    """Home -> above the start (joint space) -> straight down -> the push -> the hand closes and
    holds (:func:`drake_push.planning.grasp_motion.push_grasp_motion`)."""
    width = 2 * float(world.object(target).type.footprint().bounding_radius)
    return push_grasp_motion(plan, model, WAM_HOME, closed_preshape(width, plan.preshape)).motion
