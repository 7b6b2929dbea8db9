"""The rearrangement demo: plan a rearrangement (thesis ch. 4), play the whole plan in the
station (kinematic: pushed objects as the quasi-static model predicts, held ones with the hand;
physics: every object a free body, the hand closing by its preshape) and replay it in Meshcat
with the planner's reasoning: per action its caption, the NGR it was planned against and the
object's uncertainty samples at its start and end.

The summary says what actually moved: each object's final pose against its initial one, which
objects the plan allowed to move, which others moved, and whether the goal was reached.
"""

from __future__ import annotations

import dataclasses as dc
import math
import time
from pathlib import Path

import numpy as np
from pydrake.geometry import Meshcat
from pydrake.math import RollPitchYaw
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from drake_push.core.errors import InputError
from drake_push.core.robot_facts import OPEN_HAND
from drake_push.core.world import WorldModel
from drake_push.demos import scenario_name
from drake_push.demos.common import feed_estimates, route_object_positions
from drake_push.planning.rearrangement.action import AwayGoal, InHand, PoseGoal, RearrangementPlan
from drake_push.planning.rearrangement.playback import Timeline, rearrangement_motion
from drake_push.plant.kinematics import RobotPlanningModel
from drake_push.plant.robot import set_hand
from drake_push.station import Station, add_station, connect_robot_trajectory
from drake_push.systems.planner_io import ObjectEstimates
from drake_push.systems.rearrangement_planner import RearrangementPlannerSystem
from drake_push.systems.rearrangement_source import RearrangedObjects, RearrangementPlanSource
from drake_push.viz.meshcat_replay import WORLD_FRAME, Caption, fresh_meshcat, recording, write_replay
from drake_push.viz.rearrangement_replay import add_caption_overlay, animate_visibility, draw_reasoning

#: An object counts as moved beyond these (m, rad).
MOVED_XY, MOVED_THETA = 0.01, 0.1

#: Seconds the station runs on after the plan ends (physics: objects settle).
SETTLE_S = 0.5

#: Planning budget of the demo (s).
BUDGET_S = 120.0


@dc.dataclass
class RearrangementDemoResult:
    scenario: str
    html: str | None
    mode: str
    planner: str
    goal_object: str
    goal: str
    goal_reached: bool | None
    steps: list[str]
    planned_to_move: list[str]
    moved: list[str]
    moved_unplanned: list[str]
    #: Per movable object: name, initial and final planar pose (x m, y m, theta rad), displacement mm.
    objects: list[dict]
    planning_s: float
    sim_seconds: float
    wall_s: float


def _diagram(world: WorldModel, plan: RearrangementPlan, mode: str, meshcat: Meshcat | None,
             speeds: dict) -> tuple:
    """The station playing ``plan``; returns (diagram, station, timeline, motion, objects system)."""
    model = RobotPlanningModel(world, OPEN_HAND, include_objects=False)  # FK, to time hand moves
    motion, timeline = rearrangement_motion(plan, hand_pose=model.hand_pose, **speeds)
    builder = DiagramBuilder()
    station = add_station(builder, world, meshcat, mode=mode)
    plant, robot = station.plant, station.robot
    connect_robot_trajectory(builder, station, motion.trajectory(plant, robot))
    source = builder.AddNamedSystem("rearrangement_plan",
                                    RearrangementPlanSource(timeline, station.object_names))
    objects = None
    if mode == "kinematic":
        period = world.scenario.simulation.publish_period
        objects = builder.AddNamedSystem("rearranged_objects", RearrangedObjects(
            plant, robot, world, station.object_names, period=min(period, 0.01), draw_in=True))
        builder.Connect(builder.GetSubsystemByName("plan_source").get_output_port(),
                        objects.GetInputPort("robot_positions"))
        for port in ("held", "pushed", "preshape"):
            builder.Connect(source.GetOutputPort(port), objects.GetInputPort(port))
        builder.Connect(objects.GetOutputPort("object_poses"), station.object_poses_input)
        route_object_positions(builder, station, objects.GetOutputPort("object_positions"))
    return builder.Build(), station, timeline, motion, objects


def _planner_diagram(world: WorldModel, meshcat: Meshcat | None, seed: int, budget_s: float) -> tuple:
    """The kinematic station driven by a :class:`RearrangementPlannerSystem` that plans the
    scenario's task inside the diagram from the scenario's own poses and uncertainty (it reads no
    estimates); returns (diagram, station, planner system, objects system)."""
    from drake_push.scenario.rearrangement import rearrangement_task  # reason: on use

    goal_object, goal, planner, goto = rearrangement_task(world)
    builder = DiagramBuilder()
    station = add_station(builder, world, meshcat, mode="kinematic")
    system = builder.AddNamedSystem("rearrangement_planner", RearrangementPlannerSystem(
        world, station.plant, station.robot, station.object_names, goal_object, goal, planner=planner,
        goto=goto, seed=seed, budget_s=budget_s))
    feed_estimates(builder, system, ObjectEstimates())
    objects = connect_rearrangement_planner(builder, station, system, world)
    return builder.Build(), station, system, objects


def connect_rearrangement_planner(builder: DiagramBuilder, station: Station, system, truth: WorldModel
                                  ) -> RearrangedObjects:
    """Kinematic mode: ``system`` (a :class:`RearrangementPlannerSystem`) drives the station (its
    arm command is the measured arm) and a :class:`RearrangedObjects` moving the objects of
    ``truth`` (pushed by the quasi-static model, held with the hand), wired into the station's
    object poses; returns that objects system."""
    plant, robot = station.plant, station.robot
    objects = builder.AddNamedSystem("rearranged_objects", RearrangedObjects(
        plant, robot, truth, station.object_names,
        period=min(truth.scenario.simulation.publish_period, 0.01), draw_in=True))
    builder.Connect(system.GetOutputPort("robot_positions"), station.robot_positions_input)
    builder.Connect(system.GetOutputPort("robot_positions"), objects.GetInputPort("robot_positions"))
    builder.Connect(system.GetOutputPort("arm_position_command"),  # kinematic: the arm is where commanded
                    system.GetInputPort("measured_arm_positions"))
    builder.Connect(system.GetOutputPort("held"), objects.GetInputPort("held"))
    builder.Connect(system.GetOutputPort("pushed"), objects.GetInputPort("pushed"))
    builder.Connect(system.GetOutputPort("hand_preshape"), objects.GetInputPort("preshape"))
    builder.Connect(objects.GetOutputPort("object_poses"), station.object_poses_input)
    route_object_positions(builder, station, objects.GetOutputPort("object_positions"))
    return objects


def _final_poses(station: Station, context, objects) -> np.ndarray:
    """(N, 3) planar poses of the movable objects at the end, in ``station.object_names`` order."""
    if objects is not None:
        port = objects.GetOutputPort("object_poses")
        return port.Eval(objects.GetMyContextFromRoot(context)).reshape(-1, 3)
    plant = station.plant
    pc = plant.GetMyContextFromRoot(context)
    out = []
    for name in station.object_names:
        X = plant.GetBodyByName(name).EvalPoseInWorld(pc)
        out.append([*X.translation()[:2], RollPitchYaw(X.rotation()).yaw_angle()])
    return np.array(out).reshape(-1, 3)


def _goal_reached(plan: RearrangementPlan, world: WorldModel, station: Station, context, final: np.ndarray,
                  timeline: Timeline, objects) -> bool | None:
    """Whether the goal object ended in its goal: a pose goal's region, out of an away goal's
    NGR (its centre at mid-height), or in the hand (kinematic: held at the end; physics: within
    15 cm of the palm)."""
    goal, name = plan.goal, plan.goal_object
    if goal is None or name not in station.object_names:
        return None
    pose = final[station.object_names.index(name)]
    if isinstance(goal, PoseGoal):
        return goal.contains(pose[None])
    if isinstance(goal, AwayGoal):
        obj = world.object(name)
        return not bool(goal.ngr.contains(np.array([[pose[0], pose[1], obj.z + 0.5 * obj.type.height]]))[0])
    if isinstance(goal, InHand):
        if objects is not None:
            return timeline.held_at(timeline.t_end) == name
        plant, robot = station.plant, station.robot
        pc = plant.GetMyContextFromRoot(context)
        p_WH = robot.hand_frame.CalcPoseInWorld(pc).translation()
        p_WO = plant.GetBodyByName(name).EvalPoseInWorld(pc).translation()
        return bool(np.linalg.norm(p_WO - p_WH) < 0.15)
    return None


def run_rearrangement(world: WorldModel, *, mode: str | None = None, html: str | Path | None = None,
                      seed: int = 0, plan: RearrangementPlan | None = None, meshcat: Meshcat | None = None,
                      budget_s: float = BUDGET_S, source: str | Path | None = None,
                      speeds: dict | None = None) -> RearrangementDemoResult:
    """Plan the scenario's rearrangement task (or take ``plan``), play it in the station in
    ``mode`` ("kinematic" or "physics"; default the scenario's ``object_mode``), record the
    replay to ``html`` (None: no Meshcat) and report what moved. Kinematic without ``plan``: a
    :class:`RearrangementPlannerSystem` plans inside the diagram at initialisation and plays its
    plan; otherwise the plan (given, or planned first) plays from a
    :class:`RearrangementPlanSource`. ``speeds``: keyword arguments of
    :func:`rearrangement_motion` (joint_speed, hand_speed, push_speed, grip_s; the planner system
    plays at the defaults)."""
    start = time.perf_counter()
    where = scenario_name(world, source)
    mode = mode or world.scenario.simulation.object_mode
    if mode not in ("kinematic", "physics"):
        raise InputError(f"{where}: mode must be 'kinematic' or 'physics', got {mode!r}")
    if html is not None:
        meshcat = fresh_meshcat(meshcat)
    elif meshcat is not None:
        meshcat.Delete()
    system = plan is None and mode == "kinematic"  # plan inside the diagram
    if plan is None and not system:  # physics: plan first, then play the plan
        # The planners and the task are loaded on use: only a run without ``plan`` needs them.
        from drake_push.planning.rearrangement.planners import plan_rearrangement  # reason: on use
        from drake_push.scenario.rearrangement import rearrangement_task  # reason: on use
        goal_object, goal, planner, goto = rearrangement_task(world)
        plan = plan_rearrangement(world, goal_object, goal, planner=planner, goto=goto, seed=seed,
                                  budget_s=budget_s)
        if not plan.success:
            raise InputError(f"{where}: no rearrangement plan: {plan.reason}")
    if system:
        diagram, station, planner_system, objects = _planner_diagram(world, meshcat, seed, budget_s)
    else:
        if not plan.steps:
            raise InputError(f"{where}: the rearrangement plan has no actions to play")
        diagram, station, timeline, motion, objects = _diagram(world, plan, mode, meshcat, dict(speeds or {}))
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    if mode == "physics":
        pc = station.plant.GetMyMutableContextFromRoot(context)
        station.plant.SetPositions(pc, station.robot.arm, motion.q_arm[0])
        p0 = motion.preshapes[0]
        set_hand(station.plant, pc, station.robot, p0.spread, p0.proximal)
    with recording(meshcat) as _:
        if system:
            simulator.Initialize()  # the planner system plans here
            state = planner_system.plan_state(planner_system.GetMyContextFromRoot(context))
            if state.played is None:
                raise InputError(f"{where}: no rearrangement plan: {state.status.reason}")
            plan, timeline, planning_s = state.played.plan, state.played.timeline, state.status.plan_s[0]
            if not plan.steps:
                raise InputError(f"{where}: the rearrangement plan has no actions to play")
            t_end = timeline.t_end + SETTLE_S
        else:
            planning_s, t_end = float(plan.timings.get("total", 0.0)), motion.t_end + SETTLE_S
        if meshcat is not None:
            draw_reasoning(meshcat, world, plan, timeline)
        simulator.AdvanceTo(t_end)
        if meshcat is not None:
            animate_visibility(meshcat, timeline)
    path = None
    if html is not None and meshcat is not None:
        caption = Caption(
            f"{plan.planner} rearrangement to reach {plan.goal_object}",
            ("During each action (listed bottom left) its planning step's reasoning is drawn:",),
            (("negative goal region (NGR) the action's object must leave", (0.85, 0.1, 0.1, 0.25)),
             ("the moved object's pose samples at the action's start (fainter) and end",
              (0.5, 0.5, 0.5, 0.3)), WORLD_FRAME))
        path = write_replay(meshcat, html, caption)
        add_caption_overlay(path, timeline, f"{plan.planner} rearrangement of {plan.goal_object}")

    initial = station.initial_object_poses().reshape(-1, 3)
    final = _final_poses(station, context, objects)
    moved, rows = [], []
    for name, a, b in zip(station.object_names, initial, final, strict=True):
        d = float(np.hypot(*(b[:2] - a[:2])))
        dth = abs(float((b[2] - a[2] + math.pi) % (2 * math.pi) - math.pi))
        if d > MOVED_XY or dth > MOVED_THETA:
            moved.append(name)
        rows.append({"object": name, "initial": a.round(3).tolist(), "final": b.round(3).tolist(),
                     "moved_mm": round(1e3 * d, 1)})
    planned = list(dict.fromkeys([*plan.moved, *(i.object for i in (*timeline.pushes, *timeline.holds))]))
    return RearrangementDemoResult(
        scenario=str(source if source is not None else where),
        html=str(path) if path is not None else None, mode=mode, planner=plan.planner,
        goal_object=plan.goal_object, goal=plan.goal.describe() if plan.goal is not None else "",
        goal_reached=_goal_reached(plan, world, station, context, final, timeline, objects),
        steps=list(timeline.captions), planned_to_move=planned, moved=moved,
        moved_unplanned=[n for n in moved if n not in planned], objects=rows,
        planning_s=round(planning_s, 3), sim_seconds=round(t_end, 2),
        wall_s=round(time.perf_counter() - start, 2))


def run_rearrangement_demo(world: WorldModel, html: str | Path, meshcat=None, *,
                           source: str | Path | None = None) -> RearrangementDemoResult:
    """The demo registry's entry point (``task.demo: rearrangement``)."""
    return run_rearrangement(world, html=html, meshcat=meshcat, source=source)
