"""``drake-push demo [SCENARIO] --html FILE``: run a scenario's diagram and write a Meshcat replay.

The WAM moves from its home pose to the start of a straight push
(``task.push``) and pushes its hand toward the target, driven by a
:class:`~drake_push.systems.planner_systems.StraightPushPlannerSystem` that plans
inside the diagram from the objects' poses. With ``simulation.object_mode:
kinematic`` (the foundation's default) the target moves as the quasi-static model
predicts from the hand's motion and the other objects stay; with ``physics`` the
arm's PD-controlled joints track the plan in Drake's contact simulation and the
objects move as Drake predicts.
"""

import dataclasses as dc
import time
from pathlib import Path

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from drake_push.core.errors import InputError
from drake_push.core.robot_facts import WAM_HOME
from drake_push.core.world import WorldModel
from drake_push.demos import scenario_name
from drake_push.demos.common import feed_estimates, first_plan, known_poses, pushed_objects, start_arm
from drake_push.station import add_station, connect_planner
from drake_push.systems.planner_systems import StraightPushPlannerSystem
from drake_push.viz.meshcat_replay import WORLD_FRAME, Caption, fresh_meshcat, recording, write_replay


@dc.dataclass
class DemoResult:
    scenario: str
    html: str
    success: bool
    reason: str
    sim_seconds: float
    planning_s: float
    wall_s: float
    path_steps: int
    contacts_at_end: list[str]
    objects: int
    mode: str
    #: How far each movable object ended from where it started (mm), as simulated.
    object_displacement_mm: dict[str, float]
    #: The pushed object, and how far the plan pushes it (mm): the hand's travel past first contact.
    target: str = ""
    target_planned_mm: float = 0.0


def run_demo(world: WorldModel, html_path: str | Path, meshcat=None, *, source: str | Path | None = None
             ) -> DemoResult:
    """Build the station with the straight-push planner system (it plans at initialisation from
    the objects' scenario poses), run it while recording Meshcat, write the replay. ``source``:
    the scenario file, for naming in the summary and errors."""
    start = time.perf_counter()
    where = scenario_name(world, source)
    push = world.scenario.task.push
    if push is None:
        raise InputError(f"{where}: task.push: this scenario has no push to demonstrate")
    meshcat = fresh_meshcat(meshcat)
    builder = DiagramBuilder()
    mode = world.scenario.simulation.object_mode
    station = add_station(builder, world, meshcat, mode=mode)
    system = builder.AddNamedSystem("straight_push_planner", StraightPushPlannerSystem(
        world, push, station.plant, station.robot))
    connect_planner(builder, station, system)
    feed_estimates(builder, system, known_poses(world))
    objects = None
    if mode == "kinematic":
        commands = system.GetOutputPort("robot_positions")
        objects = pushed_objects(builder, station, commands, pushed=push.target)
    simulator = Simulator(builder.Build())
    start_arm(simulator, station, WAM_HOME)
    with recording(meshcat) as _:
        ex = first_plan(simulator, system, where, "feasible push")
        simulator.AdvanceTo(ex.t_end)
    caption = Caption(
        f"Straight push of {push.target} ({mode} mode)",
        ("The WAM moves from home to behind the object, palm facing the push, then pushes along "
         "the planned straight line" + (f": in kinematic mode {push.target} moves as the quasi-static "
                                        "model predicts and the other objects stay where they are."
                                        if mode == "kinematic" else
                                        ", the objects moved by Drake's contact simulation."),),
        (WORLD_FRAME,))
    out = write_replay(meshcat, html_path, caption)
    plan = ex.result
    moved = _displacements_mm(station, simulator.get_context(), objects)
    planned_mm = round(max(push.distance - push.standoff, 0.0) * 1000, 2)
    success, reason = push_outcome(moved.get(push.target, 0.0), planned_mm, mode)
    return DemoResult(
        scenario=str(source if source is not None else where), html=str(out), success=success, reason=reason,
        sim_seconds=float(ex.t_end), planning_s=ex.status.plan_s[0], wall_s=time.perf_counter() - start,
        path_steps=len(plan.q_arm),
        contacts_at_end=sorted({f"{a}-{b}" for a, b in plan.contacts_at_end}),
        objects=len(world.objects), mode=mode, object_displacement_mm=moved, target=push.target,
        target_planned_mm=planned_mm,
    )


#: Fraction of the planned push the target must travel in physics mode for the push to count as done.
MOVED_FRACTION = 0.5


def push_outcome(moved_mm: float, planned_mm: float, mode: str) -> tuple[bool, str]:
    """Whether the simulated push did what was planned, and why not: in physics mode the target
    must travel at least :data:`MOVED_FRACTION` of the hand's travel past first contact, so that
    "success" cannot mean that nothing happened. Kinematic mode simulates no object motion: the
    plan's replay is the outcome."""
    if mode != "physics" or planned_mm <= 0.0:
        return True, ""
    if moved_mm >= MOVED_FRACTION * planned_mm:
        return True, ""
    return False, (f"the target moved {moved_mm:.0f} mm of the {planned_mm:.0f} mm the hand pushes it"
                   f" (less than {MOVED_FRACTION:.0%}): the push did not move it as planned")


def _displacements_mm(station, root_context, objects=None) -> dict[str, float]:
    """Final minus initial position of each movable object in the simulated diagram (mm): the
    plant's bodies in physics mode, ``objects``' poses (the kinematic pusher) otherwise."""
    plant = station.plant
    context = plant.GetMyContextFromRoot(root_context)
    ends = None if objects is None else objects.GetOutputPort("object_poses").Eval(
        objects.GetMyContextFromRoot(root_context)).reshape(-1, 3)
    moved = {}
    starts = station.initial_object_poses().reshape(-1, 3)
    for k, (name, start) in enumerate(zip(station.object_names, starts, strict=True)):
        if station.mode == "physics":
            end = plant.GetBodyByName(name).EvalPoseInWorld(context).translation()[:2]
        else:
            end = start[:2] if ends is None else ends[k, :2]
        moved[name] = round(float(np.linalg.norm(end - start[:2])) * 1000, 2)
    return moved
