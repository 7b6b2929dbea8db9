"""The clutter-grasp demo: plan a grasp through clutter and execute it (kinematic or physics)."""

from __future__ import annotations

import math
import time
from pathlib import Path

from drake_push.core.errors import InputError
from drake_push.planning.clutter_grasp import ClutterScene, plan
from drake_push.scenario.resolve import load_world
from drake_push.validation.clutter import execution_of, simulate_execution
from drake_push.viz.meshcat_replay import get_meshcat


def run_clutter_demo(scenario: str | Path, html: str | Path, meshcat=None) -> dict:
    """Plan a clutter-grasp for the scenario's ``task.grasp_target`` and replay it in Meshcat
    (objects as predicted in kinematic mode, or in Drake's physics with ``object_mode: physics``)."""
    start = time.perf_counter()
    world = load_world(scenario)
    target = world.scenario.task.grasp_target
    if target is None:
        raise InputError(f"{Path(scenario).name}: task.grasp_target: this scenario names no object to grasp")
    scene = ClutterScene(world, target)
    grasp = plan(scene, "clutter")
    if not grasp.success:
        raise InputError(f"{Path(scenario).name}: no clutter-grasp: {grasp.reason}")
    meshcat = meshcat or get_meshcat()
    meshcat.Delete()
    mode = world.scenario.simulation.object_mode
    ex = execution_of(scene, grasp)
    res = simulate_execution(scene, ex, meshcat, html, mode=mode)
    ev = grasp.evaluation
    return {"scenario": str(scenario), "html": res.get("html"), "mode": mode,
            "approach_deg": math.degrees(ev.direction), "offset_m": ev.offset,
            "push_distance_m": ev.push_distance, "moved": list(ev.moved),
            "planning_s": grasp.planning_s, "evaluations": grasp.evaluations,
            "target_grasped": res.get("target_grasped"), "wall_s": time.perf_counter() - start}
