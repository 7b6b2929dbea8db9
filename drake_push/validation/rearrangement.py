"""Rearrangement plans (thesis ch. 4) executed in Drake physics with every object free
(``validate rearrangement``).

Each benchmark plan (the figure scenes where the scenario's planner finds one, and Table 4.1's
random table scenes for both planners) is planned once with seed 0 and executed ``draws`` times
in the station's physics mode, each time with a fresh draw of the truth:

* every object's true pose from its scenario Gaussian ``N(pose, sigma_xy, sigma_theta)``, not
  truncated (the planners' samples are not truncated either); a draw whose outlines overlap each
  other is drawn again (physics would shove interpenetrating bodies apart);
* every object's hand-object friction ``mu_c`` uniformly in its type's range. Drake combines
  per-geometry friction as ``2 mu_1 mu_2 / (mu_1 + mu_2)``; the objects keep their support
  friction and the hand's geometries get, during each action, the coefficient that combines with
  the manipulated object's into its drawn ``mu_c`` (set in the SceneGraph context between actions).

An execution succeeds when the goal is met and nothing ended where the plan did not allow:

* goal in the hand: after the plan the hand rises :data:`LIFT_M` straight up (IK); the object must
  rise at least :data:`LIFT_FRACTION` of that and its centre stay between the fingers (in the hand
  frame H: within :data:`FINGER_HALF_WIDTH` of the palm's axis, 0 to :data:`FINGER_REACH` in front
  of the palm); a pose goal: the object's final planar pose inside the goal region;
* every object the plan does not move: within :data:`STILL_XY` / :data:`STILL_THETA` of its true
  initial pose (a round one's yaw not counted);
* every object the plan moves (not the goal in the hand): its final outline inside the union of
  its outlines at the last moving action's ``nu[-1]`` samples grown by :data:`REGION_TOL`, and
  upright (tilt under :data:`UPRIGHT_TILT`).
"""

from __future__ import annotations

import dataclasses as dc
import math
import time
import zlib

import numpy as np
import shapely
from pydrake.geometry import ProximityProperties, RoleAssign
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.plant import CoulombFriction
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from drake_push import DIAGRAMS_DIR
from drake_push.core import se2
from drake_push.core.errors import InputError
from drake_push.core.objects import is_round
from drake_push.core.robot_facts import OPEN_HAND
from drake_push.core.world import WorldModel, place
from drake_push.planning.rearrangement.action import InHand, PoseGoal, RearrangementPlan
from drake_push.planning.rearrangement.planners import plan_rearrangement
from drake_push.planning.rearrangement.playback import caption, rearrangement_motion
from drake_push.plant.kinematics import RobotPlanningModel
from drake_push.plant.robot import set_hand
from drake_push.runner import run_cases
from drake_push.scenario.rearrangement import rearrangement_task
from drake_push.scenario.resolve import load_world
from drake_push.station import add_station, connect_robot_trajectory
from drake_push.validation.capture import hand_friction_for
from drake_push.validation.rearrangement_scenes import random_rearrangement_world, table_4_1_seeds

#: The figure scenes (``diagrams/rearrange_<key>.yaml``), planned with their scenario's planner.
FIGURE_SCENES = ("fig4_1", "fig4_6", "fig4_7", "fig4_8")
#: Table 4.1's scenes are planned with both planners.
PLANNERS = ("pushing", "pick_and_place")
#: Executions per plan (default), and the planning budget per plan (s).
DRAWS = 3
BUDGET_S = 60.0

#: Tolerances: an object the plan does not move (m, rad); how far (m) a moved object's outline may
#: leave its planned final region; the largest tilt (rad) of an upright object.
STILL_XY, STILL_THETA = 0.02, 0.15
REGION_TOL = 0.02
UPRIGHT_TILT = 0.3
#: The final lift (m) of a goal in the hand, the part of it the object must rise, and where its
#: centre must stay in the hand frame H (m: |x_H| lateral, z_H in front of the palm).
LIFT_M = 0.10
LIFT_FRACTION = 0.7
FINGER_HALF_WIDTH = 0.06
FINGER_REACH = 0.16
#: Seconds: the objects settle after the plan; the lift's duration; the hold after it.
SETTLE_S = 0.5
LIFT_S = 2.0
HOLD_S = 0.5
#: Redraws of a truth whose objects overlap.
DRAW_TRIES = 200


def scene_world(scene: str) -> WorldModel:
    """The world of a scene key: a figure scene ("fig4_7") or a Table 4.1 scene ("table_4_1/SEED")."""
    if scene in FIGURE_SCENES:
        return load_world(DIAGRAMS_DIR / f"rearrange_{scene}.yaml")
    if scene.startswith("table_4_1/"):
        return random_rearrangement_world(int(scene.split("/", 1)[1]))
    raise InputError(f"unknown rearrangement scene {scene!r} (figure scenes: {', '.join(FIGURE_SCENES)}, "
                     "or table_4_1/SEED)")


def benchmark_plans() -> list[tuple[str, str]]:
    """(scene, planner) of every benchmark plan: the figure scenes with their scenario's planner,
    then Table 4.1's scenes with both planners."""
    out = [(s, rearrangement_task(scene_world(s))[2]) for s in FIGURE_SCENES]
    return out + [(f"table_4_1/{seed}", p) for seed in table_4_1_seeds() for p in PLANNERS]


@dc.dataclass(frozen=True)
class Truth:
    """One draw of what the planner was uncertain about: true planar poses X_WO (x, y m, theta rad)
    and hand-object friction per movable object."""

    poses: dict[str, np.ndarray]
    mu_c: dict[str, float]


def draw_truth(world: WorldModel, rng: np.random.Generator) -> Truth:
    """Poses from each movable object's scenario Gaussian (untruncated; redrawn while two outlines
    overlap) and ``mu_c`` uniform in each type's range."""
    movable = [o for o in world.objects.values() if o.movable]
    mu = {o.name: float(rng.uniform(*o.type.mu_c)) for o in movable}
    for _ in range(DRAW_TRIES):
        poses = {}
        for o in movable:
            noise = rng.standard_normal(3) * np.array([o.sigma_xy, o.sigma_xy, o.sigma_theta])
            p = np.asarray(o.pose, dtype=float) + noise
            p[2] = float(se2.wrap(p[2]))
            poses[o.name] = p
        shapes = [place(o.type.section(), poses[o.name]) for o in movable]
        if not any(a.intersection(b).area > 1e-6 for i, a in enumerate(shapes) for b in shapes[i + 1:]):
            return Truth(poses, mu)
    raise InputError(f"could not draw non-overlapping object poses in {DRAW_TRIES} tries")


def _planar(X: RigidTransform) -> np.ndarray:
    return np.array([*X.translation()[:2], RollPitchYaw(X.rotation()).yaw_angle()])


def _manipulated(plan: RearrangementPlan) -> list[str | None]:
    """Per step, the object whose mu_c the hand's friction is set to: the step's own object, or for
    a GoTo the next action's (else the previous one's)."""
    objs = [a.object for a in plan.steps]
    out: list[str | None] = []
    for k, o in enumerate(objs):
        nxt = next((x for x in objs[k:] if x is not None), None)
        out.append(o if o is not None else nxt if nxt is not None else (out[-1] if out else None))
    return out


def _final_regions(plan: RearrangementPlan, world: WorldModel
                   ) -> dict[str, tuple[int, shapely.Geometry | None]]:
    """Per object the plan moves: (index of its last action in ``plan.steps``, the union of its
    outlines at that action's nu[-1] grown by REGION_TOL; None where it ends in the hand)."""
    out = {}
    for k, a in enumerate(plan.steps):
        if a.object is None:
            continue
        if a.in_hand or not len(a.final_samples):
            out[a.object] = (k, None)
            continue
        section = world.object(a.object).type.section()
        union = shapely.union_all([place(section, p) for p in a.final_samples])
        out[a.object] = (k, union.buffer(REGION_TOL))
    return out


def squeezed(plan: RearrangementPlan, extra: float) -> RearrangementPlan:
    """``plan`` with its closed hand flexed ``extra`` rad further (from each ``close`` to the next
    ``open``): the planners close to the object's width, where a PD-driven finger only touches;
    a real BarrettHand closes on until its fingers stall."""
    if extra == 0.0:
        return plan
    steps, closed = [], False
    for a in plan.steps:
        segs = []
        for seg in a.segments:
            closed = (closed or seg.label == "close") and seg.label != "open"
            if closed:
                pre = seg.preshape
                seg = dc.replace(seg, preshape=dc.replace(pre, proximal=pre.proximal + extra))
            segs.append(seg)
        steps.append(dc.replace(a, segments=segs))
    return dc.replace(plan, steps=steps)


def execute(world: WorldModel, plan: RearrangementPlan, truth: Truth, speeds: dict | None = None,
            squeeze: float = 0.0, check_regions: bool = True) -> dict:
    """Run ``plan`` (its closed hand flexed ``squeeze`` rad further, :func:`squeezed`) in the
    physics station from ``truth``; returns ``{"ok", "failures": [(action,
    why)], "sim_s", "wall_s", "final": {name: pose}}`` (``action``: the caption of the step whose
    object ended wrong, or "goal"). ``check_regions`` False: a moved object need only end upright,
    not inside its planned region (execution with feedback looks where it ended and replans)."""
    start = time.perf_counter()
    model = RobotPlanningModel(world, OPEN_HAND, include_objects=False)  # FK and the lift's IK
    motion, timeline = rearrangement_motion(squeezed(plan, squeeze), hand_pose=model.hand_pose,
                                            **dict(speeds or {}))
    motion.hold(SETTLE_S, label="settle")
    t_plan = motion.t_end
    in_hand = isinstance(plan.goal, InHand)
    lift_failure = None
    if in_hand:
        X0 = model.hand_pose(motion.q_end)
        path = model.straight_path(X0, np.array([0.0, 0.0, 1.0]), LIFT_M, q_seed=motion.q_end)
        if path.success:
            qs = np.asarray(path.q)[1:]
            motion.joints(qs, times=np.linspace(LIFT_S / len(qs), LIFT_S, len(qs)), label="lift")
            motion.hold(HOLD_S, label="hold")
        else:
            lift_failure = f"no IK for the final lift: {path.reason}"
    builder = DiagramBuilder()
    station = add_station(builder, world, None, mode="physics")
    plant, robot, sg = station.plant, station.robot, station.scene_graph
    connect_robot_trajectory(builder, station, motion.trajectory(plant, robot))
    diagram = builder.Build()
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    pc = plant.GetMyMutableContextFromRoot(context)
    plant.SetPositions(pc, robot.arm, motion.q_arm[0])
    p0 = motion.preshapes[0]
    set_hand(plant, pc, robot, p0.spread, p0.proximal)
    for name, pose in truth.poses.items():
        plant.SetFreeBodyPose(pc, plant.GetBodyByName(name), se2.to_transform(pose, world.object(name).z))

    sg_context = sg.GetMyMutableContextFromRoot(context)
    inspector = sg.model_inspector()
    hand_geoms = [g for b in plant.GetBodyIndices(robot.hand)
                  for g in plant.GetCollisionGeometriesForBody(plant.get_body(b))]

    def hand_mu(obj: str | None) -> None:
        if obj is None or obj not in truth.mu_c:
            return
        mu = hand_friction_for(truth.mu_c[obj], world.object(obj).type.mu_support)
        for g in hand_geoms:
            props = ProximityProperties(inspector.GetProximityProperties(g))
            friction = CoulombFriction(mu, mu)
            if props.HasProperty("material", "coulomb_friction"):
                props.UpdateProperty("material", "coulomb_friction", friction)
            else:
                props.AddProperty("material", "coulomb_friction", friction)
            sg.AssignRole(sg_context, plant.get_source_id(), g, props, RoleAssign.kReplace)

    objs = _manipulated(plan)
    for k, (_, t1) in enumerate(timeline.steps):
        hand_mu(objs[k])
        simulator.AdvanceTo(t1)
    simulator.AdvanceTo(t_plan)
    names = station.object_names
    X_end = {n: plant.GetBodyByName(n).EvalPoseInWorld(pc) for n in names}
    X_WH_end = robot.hand_frame.CalcPoseInWorld(pc)
    failures: list[tuple[str, str]] = []
    captions = [caption(k, len(plan.steps), a) for k, a in enumerate(plan.steps)]
    regions = _final_regions(plan, world)
    for n in names:
        X = X_end[n]
        pose = _planar(X)
        if n not in regions:
            a = truth.poses[n]
            d = float(np.hypot(*(pose[:2] - a[:2])))
            dth = abs(float(se2.wrap(pose[2] - a[2])))
            if is_round(world.object(n).type):
                dth = 0.0  # a cylinder's yaw is neither seen nor used
            if d > STILL_XY or dth > STILL_THETA:
                failures.append(("unplanned", f"{n} moved {1e3 * d:.0f} mm, {math.degrees(dth):.0f} deg "
                                 "though no action moves it"))
            continue
        k, region = regions[n]
        if region is None:
            continue
        tilt = math.acos(min(1.0, max(-1.0, float(X.rotation().matrix()[2, 2]))))
        if tilt > UPRIGHT_TILT:
            failures.append((captions[k], f"{n} ended tilted {math.degrees(tilt):.0f} deg"))
            continue
        outline = place(world.object(n).type.section(), pose)
        if check_regions and not region.covers(outline):
            far = max(region.distance(shapely.Point(c)) for c in outline.exterior.coords) + REGION_TOL
            failures.append((captions[k], f"{n} ended outside its planned region: its outline reaches "
                             f"{1e3 * far:.0f} mm beyond the planned final outlines (tolerance "
                             f"{1e3 * REGION_TOL:.0f} mm)"))
    goal_name = plan.goal_object
    if isinstance(plan.goal, PoseGoal):
        if not plan.goal.contains(_planar(X_end[goal_name])[None]):
            failures.append(("goal", f"{goal_name} not in the goal region ({plan.goal.describe()})"))
    elif in_hand:
        if lift_failure is not None:
            failures.append(("goal", lift_failure))
        else:
            simulator.AdvanceTo(motion.t_end)
            X_WH = robot.hand_frame.CalcPoseInWorld(pc)
            X_WO = plant.GetBodyByName(goal_name).EvalPoseInWorld(pc)
            rise = float(X_WO.translation()[2] - X_end[goal_name].translation()[2])
            p_HO = X_WH.inverse().multiply(X_WO.translation())
            hand_rise = float(X_WH.translation()[2] - X_WH_end.translation()[2])
            if rise < LIFT_FRACTION * LIFT_M:
                failures.append(("goal", f"{goal_name} rose {1e3 * rise:.0f} mm of the hand's "
                                 f"{1e3 * LIFT_M:.0f} mm lift (the hand rose {1e3 * hand_rise:.0f} mm)"))
            elif not (abs(p_HO[0]) <= FINGER_HALF_WIDTH and 0.0 <= p_HO[2] <= FINGER_REACH):
                failures.append(("goal", f"{goal_name} not between the fingers (in H: x {1e3 * p_HO[0]:.0f} "
                                 f"mm, z {1e3 * p_HO[2]:.0f} mm)"))
    final = {n: _planar(X_end[n]).round(4).tolist() for n in names}
    return {"ok": not failures, "failures": failures, "sim_s": round(float(motion.t_end), 2),
            "wall_s": round(time.perf_counter() - start, 2), "final": final}


@dc.dataclass(frozen=True)
class PlanCase:
    """One benchmark plan to make and execute: scene key, planner, draws, seed of the draws."""

    scene: str
    planner: str
    draws: int = DRAWS
    seed: int = 0
    budget_s: float = BUDGET_S
    squeeze: float = 0.0


def _draw_rng(case: PlanCase, draw: int) -> np.random.Generator:
    return np.random.default_rng([case.seed, zlib.crc32(case.scene.encode()), PLANNERS.index(case.planner)
                                  if case.planner in PLANNERS else 9, draw])


def run_plan_case(case: PlanCase) -> dict:
    """Plan ``case`` (seed 0) and, where a plan is found, execute it ``case.draws`` times."""
    world = scene_world(case.scene)
    goal_object, goal, _, goto = rearrangement_task(world)
    t = time.perf_counter()
    plan = plan_rearrangement(world, goal_object, goal, planner=case.planner, goto=goto, seed=0,
                              budget_s=case.budget_s)
    row = {"scene": case.scene, "planner": case.planner, "planned": bool(plan.success),
           "planning_s": round(time.perf_counter() - t, 2)}
    if not plan.success:
        return {**row, "reason": plan.reason, "executions": []}
    row["actions"] = [f"{a.action} {a.object}" for a in plan.actions]
    runs = []
    for k in range(case.draws):
        truth = draw_truth(world, _draw_rng(case, k))
        r = execute(world, plan, truth, squeeze=case.squeeze)
        runs.append({"draw": k, "ok": r["ok"], "failures": r["failures"], "sim_s": r["sim_s"],
                     "wall_s": r["wall_s"], "mu_c": {n: round(v, 3) for n, v in truth.mu_c.items()}})
    return {**row, "executions": runs}


def summarize(rows: list[dict]) -> dict:
    """The JSON summary of per-plan rows (see :func:`validate_rearrangement`)."""
    planned = [r for r in rows if r["planned"]]
    runs = [(r, e) for r in planned for e in r["executions"]]
    ok = sum(e["ok"] for _, e in runs)
    failures = [{"scene": r["scene"], "planner": r["planner"], "draw": e["draw"], "action": a, "why": why}
                for r, e in runs for a, why in e["failures"]]
    return {"plans": len(planned), "executions": len(runs), "succeeded": ok,
            "success_rate": round(ok / len(runs), 4) if runs else None, "failures": failures,
            "not_planned": [{"scene": r["scene"], "planner": r["planner"], "reason": r["reason"]}
                            for r in rows if not r["planned"]],
            "_rows": rows}


def validate_rearrangement(draws: int = DRAWS, seed: int = 0, workers: int = 1, dask: str | None = None,
                           cases: list[tuple[str, str]] | None = None, budget_s: float = BUDGET_S,
                           squeeze: float = 0.0) -> dict:
    """Plan every benchmark (scene, planner) of :func:`benchmark_plans` (or ``cases``) once and
    execute each found plan ``draws`` times in Drake physics from truths seeded by ``seed`` (the
    closed hand flexed ``squeeze`` rad beyond the plan's, :func:`squeezed`).
    Returns ``{"plans", "executions", "succeeded", "success_rate", "failures": [{"scene",
    "planner", "draw", "action", "why"}], "not_planned", "_rows"}``."""
    if draws < 1:
        raise InputError(f"--draws must be >= 1, got {draws}")
    keys = cases if cases is not None else benchmark_plans()
    todo = [PlanCase(s, p, draws, seed, budget_s, squeeze) for s, p in keys]
    t0 = time.perf_counter()
    rows = list(run_cases(run_plan_case, todo, workers=workers, dask_address=dask, desc="rearrangement"))
    out = summarize(rows)
    out["squeeze"] = squeeze
    out["wall_s"] = round(time.perf_counter() - t0, 1)
    return out
