"""The clutter-grasp demo: plan a grasp through clutter and execute it (kinematic or physics)."""

from __future__ import annotations

import math
import time
from pathlib import Path

from drake_push.core.errors import InputError
from drake_push.core.world import WorldModel
from drake_push.demos import scenario_name
from drake_push.demos.common import grasp_target
from drake_push.planning.clutter_grasp import ClutterScene, plan
from drake_push.validation.clutter import execution_of, simulate_execution
from drake_push.viz.meshcat_replay import WORLD_FRAME, Caption, fresh_meshcat


def run_clutter_demo(world: WorldModel, html: str | Path, meshcat=None, *,
                     source: str | Path | None = None) -> dict:
    """Plan a clutter-grasp for the scenario's ``task.grasp_target`` and replay it in Meshcat
    (objects as predicted in kinematic mode, or in Drake's physics with ``object_mode: physics``).
    ``source``: the scenario file, for naming in the summary and errors."""
    start = time.perf_counter()
    where = scenario_name(world, source)
    target = grasp_target(world, where)
    scene = ClutterScene(world, target)
    grasp = plan(scene, "clutter")
    if not grasp.success:
        raise InputError(f"{where}: no clutter-grasp: {grasp.reason}")
    meshcat = fresh_meshcat(meshcat)
    mode = world.scenario.simulation.object_mode
    moved = ", ".join(n for n in grasp.evaluation.moved if n != target) or "nothing else"
    caption = Caption(f"Clutter-grasp of {target} ({mode} mode)",
                      (f"The hand pushes through the clutter to grasp {target}, moving {moved} on the way"
                       + ("; objects move as the planner predicted them." if mode == "kinematic" else
                          "; objects moved by Drake's contact simulation."),), (WORLD_FRAME,))
    res = simulate_execution(scene, execution_of(scene, grasp), meshcat, html, mode=mode, caption=caption)
    ev = grasp.evaluation
    return {"scenario": str(source if source is not None else where), "html": res.get("html"), "mode": mode,
            "approach_deg": math.degrees(ev.direction), "offset_m": ev.offset,
            "push_distance_m": ev.push_distance, "moved": list(ev.moved),
            # what moved in the run (simulated in physics, predicted in kinematic mode)
            "moved_mm": res.get("moved_mm", {}),
            "planning_s": grasp.planning_s, "evaluations": grasp.evaluations,
            "target_grasped": res.get("target_grasped"), "wall_s": time.perf_counter() - start}
