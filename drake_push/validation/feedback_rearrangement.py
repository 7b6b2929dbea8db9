"""Rearrangement with feedback (thesis ch. 7, Attempt 3) executed in Drake physics, looking with
the scenario's camera after each action.

One run: draw the truth as ``validate rearrangement`` does (poses from each object's Gaussian,
hand-object friction from its range), plan with ``p_leave``, and hand
:func:`~drake_push.planning.rearrangement.feedback.run_with_feedback` two functions:

* execute: the chunk of the plan up to the next action (its GoTos included) run by
  :func:`~drake_push.validation.rearrangement.execute` in the physics station from the current
  truth (every object a free body; the chunk's checks: objects it does not move stay still, moved
  ones end upright, the goal in the last chunk); the truth then becomes where the objects ended
  (planar poses; each chunk starts them at rest). Where a moved object ended is not checked
  against its planned region, as the open-loop validation does: the robot looks, and an object
  still in its NGR makes the plan replan (Attempt 3);
* observe: the scene rendered by the station's RgbdSensor (kinematic station, objects at the
  truth, the arm at its home configuration: the robot looks with its arm out of the view, a move
  not simulated), label and depth images -> :func:`~drake_push.estimation.camera.estimate_poses`
  -> the stated noise (:class:`~drake_push.estimation.camera.CameraNoise`) -> belief samples.

A world without a camera gets :func:`with_camera`'s, above the robot looking at the supports.
"""

from __future__ import annotations

import dataclasses as dc
import time
import zlib

import numpy as np
from pydrake.systems.sensors import CameraConfig

from drake_push import DIAGRAMS_DIR
from drake_push.core.errors import InputError
from drake_push.core.robot_facts import WAM_HOME
from drake_push.core.world import WorldModel
from drake_push.estimation.camera import CameraNoise, estimate_poses
from drake_push.planning.rearrangement.feedback import (
    FeedbackRun,
    Observation,
    plan_feedback,
    run_with_feedback,
)
from drake_push.plant.robot import set_hand
from drake_push.scenario.rearrangement import rearrangement_task
from drake_push.scenario.resolve import build_world, load_world
from drake_push.scenario.schema import SceneCamera
from drake_push.station import make_station
from drake_push.systems.camera_estimator import depth_camera_of, render_labels
from drake_push.validation.rearrangement import Truth, draw_truth, execute
from drake_push.validation.rearrangement_scenes import random_rearrangement_world, random_set

#: The feedback scene (``diagrams/feedback_fig7_1.yaml``), its goal's A and B.
FIG7_1 = "fig7_1"
FIG7_1_A, FIG7_1_B = "A", "B"
#: Planning budget (s) per planning call.
BUDGET_S = 60.0


def with_camera(world: WorldModel) -> WorldModel:
    """``world`` itself if its scenario has a camera, else the same scene resolved again with a
    camera 2 m above the floor, 25 cm in front of the robot's base, looking at the supports'
    centre (where the random scenes' objects stand)."""
    if world.scenario.camera is not None:
        return world
    lo = np.min([s.region_W.bounds[:2] for s in world.supports.values()], axis=0)
    hi = np.max([s.region_W.bounds[2:] for s in world.supports.values()], axis=0)
    z = max(s.z for s in world.supports.values())
    centre = [float(lo[0] + hi[0]) / 2, float(lo[1] + hi[1]) / 2, float(z)]
    p_WB = world.X_WB.translation()
    config = CameraConfig()
    config.X_PB.translation = [float(p_WB[0]) + 0.25, float(p_WB[1]), 2.0]
    scenario = dc.replace(world.scenario, camera=SceneCamera(config=config, look_at=centre))
    return build_world(scenario, f"{scenario.name or 'scene'}.yaml")


def random_scene(index: int) -> tuple[int, dict]:
    """(seed, parameters) of the rearrangement benchmark's random scene number ``index``."""
    return random_set(index + 1)[index]


def scene_world(scene: str) -> WorldModel:
    """The world of a scene key, with a camera: "fig7_1" or "random/K" (the rearrangement
    benchmark's K-th random scene, :func:`~drake_push.validation.rearrangement_scenes.random_set`)."""
    if scene == FIG7_1:
        return with_camera(load_world(DIAGRAMS_DIR / "feedback_fig7_1.yaml"))
    if scene.startswith("random/") and scene.split("/", 1)[1].isdigit():
        seed, params = random_scene(int(scene.split("/", 1)[1]))
        return with_camera(random_rearrangement_world(seed, **params))
    raise InputError(f"unknown feedback scene {scene!r} (fig7_1 or random/K)")


class CameraObserver:
    """Renders the truth through the scenario camera and estimates the movable objects' poses."""

    def __init__(self, world: WorldModel, noise: CameraNoise, rng: np.random.Generator) -> None:
        self.world, self.noise, self.rng = world, noise, rng
        self.diagram, self.station = make_station(world, mode="kinematic")
        self.context = self.diagram.CreateDefaultContext()
        plant = self.station.plant
        pc = plant.CreateDefaultContext()
        set_hand(plant, pc, self.station.robot, 0.0, 0.0)
        self.q_robot = np.concatenate([WAM_HOME, plant.GetPositions(pc, self.station.robot.hand)])
        self.camera = depth_camera_of(self.station.camera)
        self.labels = render_labels(plant, self.station.scene_graph, self.station.object_names)
        self.truth: dict[str, np.ndarray] = {}

    def __call__(self, q_arm: np.ndarray, believed: WorldModel) -> Observation:
        names = self.station.object_names
        d, c = self.diagram, self.context
        d.GetInputPort("robot_positions").FixValue(c, self.q_robot)
        d.GetInputPort("object_poses").FixValue(c, np.concatenate([self.truth[n] for n in names]))
        labels = np.asarray(d.GetOutputPort("camera_label_image").Eval(c).data).squeeze(-1)
        depth = np.asarray(d.GetOutputPort("camera_depth_image").Eval(c).data).squeeze(-1)
        objs = {n: (self.labels[n], believed.objects[n].type, believed.objects[n].z, believed.objects[n].pose)
                for n in names if n in self.labels}
        seen = estimate_poses(labels, depth, self.camera, objs)
        beliefs = {n: self.noise.belief(self.noise.corrupt(X, self.rng), self.rng) for n, X in seen.items()}
        return Observation(beliefs, max(self.noise.sigma_xy, self.noise.belief_sigma_xy),
                           self.noise.sigma_theta, self.noise.samples)


class PhysicsExecutor:
    """Executes plan chunks in the physics station from the current truth (see the module docstring)."""

    def __init__(self, world: WorldModel, truth: Truth, observer: CameraObserver) -> None:
        self.world, self.mu_c, self.observer = world, truth.mu_c, observer
        self.poses = {n: np.asarray(p, dtype=float) for n, p in truth.poses.items()}
        observer.truth = self.poses
        self.failures: list[tuple[str, str]] = []

    def __call__(self, steps, plan, final: bool):
        chunk = dc.replace(plan, steps=list(steps), goal=plan.goal if final else None)
        r = execute(self.world, chunk, Truth(dict(self.poses), self.mu_c), check_regions=False)
        for n, pose in r["final"].items():
            if n in self.poses:
                self.poses[n] = np.asarray(pose, dtype=float)
        self.failures += r["failures"]
        why = "; ".join(f"{a}: {w}" for a, w in r["failures"])
        return r["ok"], why, float(r["sim_s"]), steps[-1].q_end


@dc.dataclass(frozen=True)
class FeedbackCase:
    """One run: scene key, P, draw index, seed of the draws."""

    scene: str
    p_leave: float
    draw: int
    seed: int = 0
    budget_s: float = BUDGET_S
    #: False: plan only (the scene's first plan, no execution).
    execute: bool = True


def plan_only(case: FeedbackCase, world: WorldModel) -> dict:
    """The first plan of ``case`` (no execution): found, objects it moves, planning seconds."""
    goal_object, goal, planner, goto = rearrangement_task(world)
    t0 = time.perf_counter()
    plan, _, fell_back = plan_feedback(world, goal_object, goal, planner=planner, goto=goto, seed=0,
                                       budget_s=case.budget_s, p_leave=case.p_leave)
    return {"scene": case.scene, "P": case.p_leave, "draw": None, "planned": bool(plan.success),
            "executed": False, "reason": plan.reason, "conservative_fallback": fell_back,
            "planned_actions": [f"{a.action} {a.object}" for a in plan.actions],
            "planned_moved": [m for m in plan.moved if m != goal_object],
            "plan_s": [round(time.perf_counter() - t0, 2)]}


def run_feedback_case(case: FeedbackCase) -> dict:
    """Plan with ``case.p_leave`` and execute with feedback from the ``case.draw``-th truth (or,
    with ``case.execute`` False, only plan)."""
    world = scene_world(case.scene)
    if not case.execute:
        return plan_only(case, world)
    goal_object, goal, planner, goto = rearrangement_task(world)
    rng = np.random.default_rng([case.seed, zlib.crc32(case.scene.encode()), case.draw])
    truth = draw_truth(world, rng)  # the same truth for every P (the rng does not see P)
    observer = CameraObserver(world, CameraNoise(), np.random.default_rng([case.seed, case.draw, 7]))
    executor = PhysicsExecutor(world, truth, observer)
    t0 = time.perf_counter()
    run: FeedbackRun = run_with_feedback(world, goal_object, goal, executor, observer, planner=planner,
                                         goto=goto, p_leave=case.p_leave, seed=0, budget_s=case.budget_s)
    return {"scene": case.scene, "P": case.p_leave, "draw": case.draw, "planned": run.first_plan_found,
            "executed": True, "ok": run.ok, "reason": run.reason,
            "actions": run.actions, "moved": [m for m in run.moved if m != goal_object],
            "replans": run.replans, "replan_reasons": run.replan_reasons,
            "conservative_fallbacks": run.conservative_fallbacks,
            "plan_s": [round(s, 2) for s in run.plan_s], "execution_s": round(run.execution_s, 2),
            "wall_s": round(time.perf_counter() - t0, 1),
            "truth": {n: np.round(p, 4).tolist() for n, p in truth.poses.items()}}
