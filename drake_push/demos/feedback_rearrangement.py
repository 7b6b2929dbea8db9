"""The closed-loop rearrangement demo (thesis ch. 7, Attempt 3; ``task.demo:
feedback_rearrangement``): station + camera estimator + rearrangement planner system in one
diagram, connected by port name, run by a Simulator (kinematic mode: pushed objects move as the
quasi-static model predicts, held ones with the hand).

The planner believes the scenario (poses and uncertainty: the estimator reports the prior until
:data:`PRIOR_S`, so the first plan is made under it); the truth it acts on is drawn from that
uncertainty (``seed``), so a P < 1 sweep may leave its object in the NGR; the planner then sees it
through the camera (:class:`~drake_push.systems.camera_estimator.CameraPoseEstimator`)
and replans inside the simulation. The replay (``html``) shows the whole run.
"""

from __future__ import annotations

import dataclasses as dc
import time
from pathlib import Path

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from drake_push.core import se2
from drake_push.core.errors import InputError
from drake_push.core.world import WorldModel
from drake_push.demos import scenario_name
from drake_push.demos.rearrangement import connect_rearrangement_planner
from drake_push.scenario.rearrangement import rearrangement_task
from drake_push.station import add_station
from drake_push.systems.camera_estimator import CameraPoseEstimator, depth_camera_of, render_labels
from drake_push.systems.rearrangement_planner import RearrangementPlannerSystem
from drake_push.viz.meshcat_replay import WORLD_FRAME, Caption, fresh_meshcat, recording

#: The demo's acceptance probability (thesis ch. 7: below 1 the robot pushes and looks).
P_LEAVE = 0.5
#: Simulated seconds at most, and the step between status checks (s).
MAX_SIM_S = 200.0
CHECK_S = 1.0
#: Planning budget per planning call (s).
BUDGET_S = 60.0
#: Until this time (s) the estimator reports the scenario's prior: the first plan is made under
#: the scenario's uncertainty, the camera is looked through after each action.
PRIOR_S = 0.05


@dc.dataclass
class FeedbackDemoResult:
    """What the demo reports: the status at the end (``ok``, ``reason``, replans, planning
    seconds per call), the actions played, the objects moved beyond 1 cm, the truth drawn."""

    scenario: str
    html: str | None
    p_leave: float
    ok: bool
    finished: bool
    reason: str
    replans: int
    plan_s: list[float]
    actions: list[str]
    moved: list[str]
    truth: dict
    sim_seconds: float
    wall_s: float


def truth_world(world: WorldModel, seed: int) -> WorldModel:
    """``world`` with each uncertain movable object moved to a pose drawn from its Gaussian."""
    rng = np.random.default_rng(seed)
    objects = {}
    for n, o in world.objects.items():
        if o.movable and (o.sigma_xy > 0 or o.sigma_theta > 0):
            d = rng.standard_normal(3) * [o.sigma_xy, o.sigma_xy, o.sigma_theta]
            pose = np.asarray(o.pose, dtype=float) + d
            pose[2] = float(se2.wrap(pose[2]))
            o = dc.replace(o, pose=pose)
        objects[n] = o
    return dc.replace(world, objects=objects)


def build_feedback_diagram(world: WorldModel, truth: WorldModel, meshcat=None, *,
                           p_leave: float = P_LEAVE, seed: int = 0, budget_s: float = BUDGET_S):
    """(diagram, station, planner): the kinematic station of ``truth`` (what is), the camera
    estimator and the rearrangement planner system that believes ``world``."""
    if world.scenario.camera is None:
        raise InputError("feedback rearrangement demo: the scenario needs a camera (camera.config)")
    goal_object, goal, planner_name, goto = rearrangement_task(world)
    builder = DiagramBuilder()
    station = add_station(builder, truth, meshcat, mode="kinematic")
    plant, robot, names = station.plant, station.robot, station.object_names
    planner = builder.AddNamedSystem("planner", RearrangementPlannerSystem(
        world, plant, robot, names, goal_object, goal, planner=planner_name, goto=goto, p_leave=p_leave,
        seed=seed, budget_s=budget_s))
    connect_rearrangement_planner(builder, station, planner, truth)
    estimator = builder.AddNamedSystem("camera_estimator", CameraPoseEstimator(
        world, depth_camera_of(station.camera), render_labels(plant, station.scene_graph, names), seed=seed,
        prior_until=PRIOR_S))
    builder.Connect(station.camera.label_image_output_port(), estimator.GetInputPort("label_image"))
    builder.Connect(station.camera.depth_image_32F_output_port(), estimator.GetInputPort("depth_image"))
    builder.Connect(estimator.GetOutputPort("object_estimates"), planner.GetInputPort("object_estimates"))
    return builder.Build(), station, planner


def run_feedback_demo(world: WorldModel, html: str | Path | None, meshcat=None, *,
                      source: str | Path | None = None, p_leave: float = P_LEAVE, seed: int = 0,
                      max_sim_s: float = MAX_SIM_S) -> FeedbackDemoResult:
    """Run the closed loop until the planner finishes (or ``max_sim_s``); see the module docstring."""
    start = time.perf_counter()
    where = scenario_name(world, source)
    truth = truth_world(world, seed)
    if html is not None:
        meshcat = fresh_meshcat(meshcat)
    diagram, station, planner = build_feedback_diagram(world, truth, meshcat, p_leave=p_leave, seed=seed)
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    pc = planner.GetMyContextFromRoot(context)
    caption = Caption(f"rearrangement with feedback (P = {p_leave:g}) in {where}",
                      ("the planner looks through the camera after each action and replans when the "
                       "object it pushed is still in the way",), (WORLD_FRAME,))
    actions: list[str] = []
    with recording(meshcat, html, caption) as replay:
        simulator.Initialize()
        t = 0.0
        while t < max_sim_s:
            status = planner.GetOutputPort("plan_status").Eval(pc)
            if status.action not in ("", "hold", "done") and (not actions or actions[-1] != status.action):
                actions.append(status.action)
            if status.finished:
                break
            t += CHECK_S
            simulator.AdvanceTo(t)
    status = planner.GetOutputPort("plan_status").Eval(pc)
    objects = diagram.GetSubsystemByName("rearranged_objects")
    final = np.asarray(objects.GetOutputPort("object_poses").Eval(objects.GetMyContextFromRoot(context)))
    moved = [n for n, X in zip(station.object_names, final.reshape(-1, 3), strict=True)
             if np.hypot(*(X[:2] - truth.objects[n].pose[:2])) > 0.01]
    return FeedbackDemoResult(
        scenario=str(source if source is not None else where),
        html=str(replay.path) if replay.path is not None else None, p_leave=p_leave, ok=status.ok,
        finished=status.finished, reason=status.reason, replans=status.replans,
        plan_s=[round(s, 2) for s in status.plan_s], actions=actions, moved=moved,
        truth={n: np.round(o.pose, 4).tolist() for n, o in truth.objects.items() if o.movable},
        sim_seconds=round(context.get_time(), 2), wall_s=round(time.perf_counter() - start, 2))


def run_feedback_rearrangement_demo(world: WorldModel, html: str | Path, meshcat=None, *,
                                    source: str | Path | None = None) -> FeedbackDemoResult:
    """The demo registry's entry point (``task.demo: feedback_rearrangement``)."""
    return run_feedback_demo(world, html, meshcat, source=source)
