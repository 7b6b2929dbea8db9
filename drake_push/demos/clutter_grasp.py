"""The clutter-grasp demo: a grasp through clutter planned and executed inside the diagram
(kinematic or physics mode)."""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from drake_push.core.robot_facts import WAM_HOME
from drake_push.core.world import WorldModel
from drake_push.demos import scenario_name
from drake_push.demos.common import (
    feed_estimates,
    first_plan,
    grasp_target,
    known_poses,
    pushed_objects,
    start_arm,
)
from drake_push.planning.clutter_grasp import ClutterScene
from drake_push.station import add_station, connect_planner
from drake_push.systems.planner_systems import ClutterGraspPlannerSystem
from drake_push.validation.clutter import execution_of, grasp_outcome, object_planar
from drake_push.viz.meshcat_replay import WORLD_FRAME, Caption, fresh_meshcat, recording, write_replay


def run_clutter_demo(world: WorldModel, html: str | Path, meshcat=None, *,
                     source: str | Path | None = None) -> dict:
    """Build the station with a :class:`ClutterGraspPlannerSystem` for the scenario's
    ``task.grasp_target`` (it plans at initialisation from the objects' scenario poses and drives
    the arm from home), run it while recording Meshcat and write the replay to ``html``. In
    kinematic mode the objects the hand meets move as the quasi-static model predicts from the
    hand's motion; with ``object_mode: physics`` by Drake's contact simulation. ``source``: the
    scenario file, for naming in the summary and errors."""
    start = time.perf_counter()
    where = scenario_name(world, source)
    target = grasp_target(world, where)
    scene = ClutterScene(world, target)  # its trajectory databases, loaded once for the system
    meshcat = fresh_meshcat(meshcat)
    mode = world.scenario.simulation.object_mode
    builder = DiagramBuilder()
    station = add_station(builder, world, meshcat, mode=mode)
    system = builder.AddNamedSystem("clutter_grasp_planner", ClutterGraspPlannerSystem(
        world, target, station.plant, station.robot, dbs=scene.dbs))
    connect_planner(builder, station, system)
    feed_estimates(builder, system, known_poses(world))
    objects = pushed_objects(builder, station, system.GetOutputPort("robot_positions")) \
        if mode == "kinematic" else None
    simulator = Simulator(builder.Build())
    start_arm(simulator, station, WAM_HOME)
    out: dict = {}
    with recording(meshcat) as _:
        ex = first_plan(simulator, system, where, "clutter-grasp")
        grasp = ex.result
        simulator.AdvanceTo(ex.t_push_end)
        if mode == "physics":
            out = grasp_outcome(scene, execution_of(scene, grasp), station, simulator.get_context())
        simulator.AdvanceTo(ex.t_end)
    ev = grasp.evaluation
    moved = ", ".join(n for n in ev.moved if n != target) or "nothing else"
    how = ("; the objects it meets move as the quasi-static model predicts." if mode == "kinematic"
           else "; objects moved by Drake's contact simulation.")
    caption = Caption(f"Clutter-grasp of {target} ({mode} mode)",
                      (f"The hand pushes through the clutter to grasp {target}, moving {moved} on the"
                       " way" + how,),
                      (WORLD_FRAME,))
    path = write_replay(meshcat, html, caption)
    return {"scenario": str(source if source is not None else where), "html": str(path), "mode": mode,
            "approach_deg": math.degrees(ev.direction), "offset_m": ev.offset,
            "push_distance_m": ev.push_distance, "moved": list(ev.moved),
            # what moved in the run (simulated in physics, by the quasi-static pusher in kinematic mode)
            "moved_mm": _moved_mm(world, station, simulator.get_context(), objects),
            "planning_s": ex.status.plan_s[0], "evaluations": grasp.evaluations,
            "target_grasped": out.get("target_grasped"), "sim_seconds": round(ex.t_end, 2),
            "wall_s": time.perf_counter() - start}


def _moved_mm(world: WorldModel, station, root_context, objects) -> dict[str, float]:
    """How far each movable object ended from its start (mm) in the diagram."""
    if objects is not None:
        ends = objects.GetOutputPort("object_poses").Eval(objects.GetMyContextFromRoot(root_context))
        ends = ends.reshape(-1, 3)
    else:
        pc = station.plant.GetMyContextFromRoot(root_context)
        ends = np.array([object_planar(station.plant, pc, n) for n in station.object_names]).reshape(-1, 3)
    return {name: round(1000 * float(np.hypot(*(end[:2] - world.objects[name].pose[:2]))), 1)
            for name, end in zip(station.object_names, ends, strict=True)}
