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

from drake_push.capture.region import region_outline
from drake_push.core import se2
from drake_push.core.world import WorldModel
from drake_push.demos import scenario_name
from drake_push.demos.common import (
    feed_estimates,
    first_plan,
    grasp_target,
    pushed_objects,
    scenario_estimates,
)
from drake_push.planning.grasp_motion import PUSH_SPEED
from drake_push.planning.grasp_scene import make_scene
from drake_push.planning.push_grasp import GraspPlanner
from drake_push.planning.static_grasp import plan_static_grasp
from drake_push.station import add_station, connect_planner
from drake_push.systems.planner_systems import PushGraspPlannerSystem
from drake_push.viz.meshcat_replay import (
    WORLD_FRAME,
    Caption,
    animate_pose_samples,
    draw_pose_samples,
    fresh_meshcat,
    recording,
    write_replay,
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
    #: How far the target moved in the diagram (mm), and how far from where the plan predicts
    #: its nominal sample ends (mm): the pusher system and the planner's prediction agree.
    target_moved_mm: float = 0.0
    target_error_mm: float = 0.0
    #: The plan the planner system made (its samples' predicted motion included): not printed.
    plan: object = dc.field(default=None, repr=False, metadata={"json": False})




#: The colour of the uncertainty samples' translucent copies (unlike any object's).
SAMPLE_RGB = (0.55, 0.25, 0.85)

#: The capture region's outline on the table, and the hand's start-to-end path.
REGION_RGBA = (0.1, 0.65, 0.2, 1.0)
PATH_RGBA = (0.1, 0.1, 0.1, 1.0)


def run_push_grasp_demo(world: WorldModel, html: str | Path, meshcat=None, seed: int = 0, *,
                        source: str | Path | None = None) -> PushGraspDemoResult:
    """Plan and execute a push-grasp of the scenario's ``task.grasp_target`` under its pose
    uncertainty inside the kinematic diagram: a :class:`PushGraspPlannerSystem` plans at
    initialisation from the scenario's estimates (every object's uncertainty samples,
    :func:`~drake_push.demos.common.scenario_estimates`) and drives the station; the target moves
    as the quasi-static pusher predicts from the hand's motion (:class:`RearrangedObjects`). The
    replay draws every uncertainty sample as a translucent copy moving along its own predicted
    push (the funnel into the hand is the chapter's point) and is written to ``html``.
    ``source``: the scenario file, for naming."""
    start = time.perf_counter()
    where = scenario_name(world, source)
    target = grasp_target(world, where)
    planner = GraspPlanner(world, target)
    obj = world.object(target)
    meshcat = fresh_meshcat(meshcat)
    builder = DiagramBuilder()
    station = add_station(builder, world, meshcat, mode="kinematic")
    system = builder.AddNamedSystem("push_grasp_planner", PushGraspPlannerSystem(
        planner, station.plant, station.robot, n_samples=obj.samples, seed=seed, predict=True))
    connect_planner(builder, station, system)
    feed_estimates(builder, system, scenario_estimates(world, seed))
    objects = pushed_objects(builder, station, system.GetOutputPort("robot_positions"), pushed=target)
    simulator = Simulator(builder.Build())
    with recording(meshcat) as _:
        ex = first_plan(simulator, system, where, "push-grasp")
        plan = ex.result
        folders = draw_pose_samples(meshcat, obj.type, obj.z, plan.predicted_motion[:, 0], alpha=0.2,
                                    rgb=SAMPLE_RGB)
        _draw_capture_region(meshcat, planner.regions[plan.preshape], plan, obj.z)
        simulator.AdvanceTo(ex.t_end)
        k = plan.predicted_motion.shape[1]
        animate_pose_samples(meshcat, folders, ex.t_push + np.linspace(0, plan.push_distance / PUSH_SPEED, k),
                             plan.predicted_motion, obj.z)
    context = objects.GetMyContextFromRoot(simulator.get_context())
    X_WO = objects.GetOutputPort("object_poses").Eval(context).reshape(-1, 3)
    X_WO = X_WO[station.object_names.index(target)]
    moved, error = (1000 * float(np.hypot(*(X_WO[:2] - p[:2])))
                    for p in (obj.pose, plan.predicted_motion[0, -1]))
    static = plan_static_grasp(planner, make_scene(world, target, seed=seed))
    caption = _caption(target, tuple(obj.type.rgba), plan, len(folders), static.success)
    out = write_replay(meshcat, html, caption)
    return PushGraspDemoResult(str(source if source is not None else where), str(out), True, "",
                               ex.status.plan_s[0], planner.setup_s, plan.push_distance, plan.aperture,
                               math.degrees(plan.direction), len(plan.predicted_motion), float(ex.t_end),
                               time.perf_counter() - start, static.success, round(moved, 1), round(error, 1),
                               plan)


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
