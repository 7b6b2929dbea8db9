"""The feedback push-grasp demo (thesis ch. 6.1, Fig. 6.1): a push-grasp planned for a wide
belief, executed in Drake's physics, stops early once the hand's contact sensors have shrunk the
belief; the Meshcat replay draws the particle cloud shrinking and the remaining push (red bar)
moving in.

The true object is where the scenario file puts it; the belief starts as the target's
``uncertainty`` around a mean drawn from that uncertainty (seeded), as in the MPF demo. The
closed loop (station, contact sensors, MPF, planner system) is
:func:`drake_push.validation.feedback_grasp.build_closed_loop`.
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np
from pydrake.systems.framework import DiagramBuilder

from drake_push.core import se2
from drake_push.core.errors import InputError
from drake_push.core.world import WorldModel
from drake_push.demos import scenario_name
from drake_push.demos.common import grasp_target
from drake_push.estimation.trial import build_models
from drake_push.planning.push_grasp import GraspPlanner
from drake_push.systems.estimator import ESTIMATE_RGBA, PARTICLE_RGBA, ParticleCloudVisualizer
from drake_push.systems.planner_systems import REMAINING_PUSH_RGBA, RemainingPushVisualizer
from drake_push.validation.feedback_grasp import (
    CAPTURE_FRACTION,
    PARTICLES,
    RATE_HZ,
    build_closed_loop,
    estimation_config,
    first_plan,
    grasped,
    prior_belief,
    run_closed_loop,
)
from drake_push.viz.meshcat_replay import WORLD_FRAME, Caption, fresh_meshcat, recording


def run_feedback_push_grasp_demo(world: WorldModel, html: str | Path, meshcat=None, *,
                                 source: str | Path | None = None, n_particles: int = PARTICLES,
                                 capture_fraction: float = CAPTURE_FRACTION, seed: int = 0) -> dict:
    """Plan from the prior belief, run the closed loop in physics while recording Meshcat, write
    the replay to ``html``; a summary of what the feedback did."""
    start = time.perf_counter()
    where = scenario_name(world, source)
    target = grasp_target(world, where)
    obj = world.object(target)
    if world.scenario.simulation.object_mode != "physics":
        raise InputError(f"{where}: simulation.object_mode: the feedback push-grasp runs in physics")
    if obj.sigma_xy <= 0 and obj.sigma_theta <= 0:
        raise InputError(f"{where}: {target}: give it an uncertainty (the belief feedback shrinks)")
    rng = np.random.default_rng(seed)
    mean = obj.pose + rng.normal(size=3) * np.array([obj.sigma_xy, obj.sigma_xy, obj.sigma_theta])
    mean[2] = float(se2.wrap(mean[2]))
    prior = prior_belief(mean, obj.sigma_xy, obj.sigma_theta, n_particles, rng)
    full = GraspPlanner(world, target)
    plan = first_plan(full, world, target, prior, capture_fraction, n_samples=obj.samples, seed=seed)
    if not plan.success:
        raise InputError(f"{where}: no push-grasp for {capture_fraction:g} of the belief: {plan.reason}")
    planner = GraspPlanner(world, target, proximals=(plan.preshape.proximal,),
                           models={plan.preshape: full.models[plan.preshape]})

    meshcat = fresh_meshcat(meshcat)
    builder = DiagramBuilder()
    loop = build_closed_loop(world, target, planner, prior, obj.pose, feedback=True,
                             capture_fraction=capture_fraction, meshcat=meshcat, seed=seed, builder=builder,
                             build=False, plan_seed=seed, n_samples=obj.samples)
    models = build_models(estimation_config(world, target, plan.preshape))
    cloud = builder.AddNamedSystem("particle_cloud", ParticleCloudVisualizer(
        meshcat, models.outline, n_particles, obj.z, obj.type.height, 1.0 / RATE_HZ))
    builder.Connect(loop.estimator.GetOutputPort("particles"), cloud.GetInputPort("particles"))
    builder.Connect(loop.estimator.GetOutputPort("mean_pose"), cloud.GetInputPort("mean_pose"))
    bar = builder.AddNamedSystem("remaining_push", RemainingPushVisualizer(meshcat, obj.z, 1.0 / RATE_HZ))
    builder.Connect(loop.planner.GetOutputPort("push_line"), bar.GetInputPort("push_line"))
    loop.diagram = builder.Build()
    caption = Caption(
        f"Push-grasp of {target} with contact feedback: planned {100 * plan.push_distance:.0f} cm",
        (f"The plan's capture region holds {capture_fraction:.0%} of the belief ({n_particles} "
         "particles). During the push the MPF reads the hand's contact sensors; the planner tests the "
         "belief against the capture region, moves the push's end in as the belief shrinks, and closes "
         "the hand as soon as every particle is captured (or backs off and replans when the belief "
         "leaves the region).",),
        ((f"{target}: the true object", tuple(obj.type.rgba)), ("particles of the belief", PARTICLE_RGBA),
         ("the belief's mean", ESTIMATE_RGBA), ("the push still to go", REMAINING_PUSH_RGBA), WORLD_FRAME))
    with recording(meshcat, html, caption) as replay:
        simulator, status, _ = run_closed_loop(loop, target)
    context = simulator.get_context()
    pushed = loop.planner.pushed(loop.planner.GetMyContextFromRoot(context))
    return {"scenario": str(source if source is not None else where), "html": str(replay.path),
            "mode": "physics", "target": target, "particles": n_particles,
            "capture_fraction": capture_fraction, "planned_push_m": round(plan.push_distance, 4),
            "executed_push_m": round(float(pushed), 4), "replans": status.replans,
            "plan_s": [round(t, 3) for t in status.plan_s], "status": status.action,
            "reason": status.reason, "direction_deg": round(math.degrees(plan.direction), 1),
            "target_grasped": grasped(loop, context, target), "sim_seconds": round(context.get_time(), 2),
            "wall_s": round(time.perf_counter() - start, 2)}
