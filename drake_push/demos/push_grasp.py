"""The push-grasp demo: plan a push-grasp under pose uncertainty in clutter, replay it in Meshcat."""

from __future__ import annotations

import dataclasses as dc
import math
import time
from pathlib import Path

import numpy as np
from pydrake.geometry import Box, Cylinder, Rgba
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.trajectories import PiecewisePolynomial

from drake_push.core.errors import InputError
from drake_push.core.robot_facts import WAM_HOME
from drake_push.planning.grasp_scene import make_scene
from drake_push.planning.push_grasp import GraspPlanner, plan_push_grasp
from drake_push.planning.static_grasp import plan_static_grasp
from drake_push.plant.hand import preshape_for_aperture
from drake_push.scenario.resolve import load_world
from drake_push.station import add_station
from drake_push.systems.plan_source import GraspPlanSource, PlanarPoseSource
from drake_push.viz.meshcat_replay import get_meshcat, write_replay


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


#: Seconds of the replay's phases.
APPROACH_S, DESCEND_S, CLOSE_S, HOLD_S = 2.0, 1.0, 0.8, 0.7


PUSH_SPEED = 0.1


LIFT = 0.15


def run_push_grasp_demo(scenario: str | Path, html: str | Path, meshcat=None, seed: int = 0
                        ) -> PushGraspDemoResult:
    """Plan a push-grasp of the scenario's ``task.grasp_target`` under its pose
    uncertainty, run the kinematic diagram (plan source + predicted object motion)
    while recording Meshcat, draw the uncertainty samples as translucent copies,
    and write a standalone replay to ``html``."""
    start = time.perf_counter()
    world = load_world(scenario)
    target = world.scenario.task.grasp_target
    if target is None:
        raise InputError(f"{Path(scenario).name}: task.grasp_target: this scenario names no object to grasp")
    planner = GraspPlanner(world, target)
    scene = make_scene(world, target, seed=seed)
    plan = plan_push_grasp(planner, scene, predict=True)
    if not plan.success:
        raise InputError(f"{Path(scenario).name}: no push-grasp: {plan.reason}")
    static = plan_static_grasp(planner, scene)
    model = planner.models[plan.preshape]
    # approach: home -> above the start (joint space) -> straight down -> the push;
    # lower lifts, then a plain joint-space move, where the arm cannot reach high enough
    descent = plan.q_arm[:1]
    for lift in (LIFT, 0.10, 0.05):
        X0 = plan.X_WH[0]
        X_above = RigidTransform(X0.rotation(), X0.translation() + np.array([0.0, 0.0, lift]))
        down = model.straight_path(X_above, [0.0, 0.0, -1.0], lift, step=0.025, q_seed=plan.q_arm[0],
                                   max_joint_step=0.3)
        if down.success:
            descent = np.vstack([down.q[:-1], plan.q_arm[:1]])
            break
    push_s = np.linspace(0.0, plan.push_distance, len(plan.q_arm)) / PUSH_SPEED
    t_push0 = APPROACH_S + DESCEND_S
    times = np.concatenate([[0.0], APPROACH_S + np.linspace(0, DESCEND_S, len(descent)),
                            t_push0 + push_s[1:]])
    q_arm = np.vstack([WAM_HOME, descent, plan.q_arm[1:]])
    t_end = times[-1] + CLOSE_S + HOLD_S
    times = np.append(times, t_end)
    q_arm = np.vstack([q_arm, q_arm[-1]])
    arm_traj = PiecewisePolynomial.FirstOrderHold(times, q_arm.T)

    meshcat = meshcat or get_meshcat()
    meshcat.Delete()
    builder = DiagramBuilder()
    station = add_station(builder, world, meshcat, mode="kinematic")
    width = 2 * float(world.object(target).type.footprint().bounding_radius)
    try:
        closed = preshape_for_aperture(max(width, 0.06), plan.preshape.spread).proximal
    except InputError:
        closed = plan.preshape.proximal
    source = builder.AddNamedSystem("plan_source", GraspPlanSource(
        station.plant, station.robot, arm_traj, plan.preshape, times[-1] - CLOSE_S - HOLD_S,
        times[-1] - HOLD_S, closed))
    builder.Connect(source.GetOutputPort("robot_positions"), station.robot_positions_input)
    # objects: the target follows the predicted push of its nominal pose; the rest stay
    motion = plan.predicted_motion[0]  # sample 0 is the nominal pose
    k = len(motion)
    t_obj = np.concatenate([[0.0], t_push0 + np.linspace(0, plan.push_distance / PUSH_SPEED, k)])
    base = station.initial_object_poses().reshape(-1, 3)
    cols = np.repeat(base[None], k + 1, axis=0)
    i = station.object_names.index(target)
    cols[1:, i] = motion
    cols[0, i] = motion[0]
    poses = PlanarPoseSource(PiecewisePolynomial.FirstOrderHold(t_obj, cols.reshape(k + 1, -1).T))
    pose_source = builder.AddNamedSystem("object_motion", poses)
    builder.Connect(pose_source.get_output_port(), station.object_poses_input)
    diagram = builder.Build()

    otype = world.object(target).type
    z = world.object(target).z
    for n, X in enumerate(scene.goal_samples):
        for j, part in enumerate(otype.parts):
            shape = Cylinder(part.size[0], part.height) if part.kind == "cylinder" else \
                Box(part.size[0], part.size[1], part.height)
            path = f"uncertainty_samples/{n}/{j}"
            meshcat.SetObject(path, shape, Rgba(*otype.rgba[:3], 0.15))
            p_O = [part.xy[0], part.xy[1], 0.5 * (part.z[0] + part.z[1])]
            X_WO = RigidTransform(RotationMatrix.MakeZRotation(X[2]), [X[0], X[1], z])
            meshcat.SetTransform(path, X_WO @ RigidTransform(p_O))

    simulator = Simulator(diagram)
    meshcat.StartRecording(set_visualizations_while_recording=False)
    simulator.AdvanceTo(t_end)
    meshcat.StopRecording()
    out = write_replay(meshcat, html)
    return PushGraspDemoResult(str(scenario), str(out), True, "", plan.planning_s, planner.setup_s,
                               plan.push_distance, plan.aperture, math.degrees(plan.direction),
                               len(scene.goal_samples), float(t_end), time.perf_counter() - start,
                               static.success)
