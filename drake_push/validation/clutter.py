"""Clutter-grasps executed in Drake's contact simulation with every object free (``validate clutter``)."""

from __future__ import annotations

import dataclasses as dc
import math
import time
from pathlib import Path

import numpy as np
from pydrake.math import RollPitchYaw
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from drake_push.core import se2
from drake_push.core.errors import InputError
from drake_push.core.robot_facts import Preshape
from drake_push.planning.clutter_grasp import ARM_APPROACH, ClutterScene, plan
from drake_push.plant.motion import Motion
from drake_push.plant.robot import set_hand
from drake_push.runner import run_cases
from drake_push.scenario.resolve import load_world
from drake_push.station import add_station, connect_robot_trajectory
from drake_push.validation.scenes import N_VALIDATION, write_scene
from drake_push.viz.meshcat_replay import Caption, recording

#: Hand speed along the push (m/s): slow, so that Drake's dynamics stay near quasi-static.
SPEED = 0.08

#: Seconds to let the PD-tracked arm settle at the end of the push, to close the fingers, and to
#: hold still afterwards.
SETTLE_S = 0.4

CLOSE_S = 0.6

HOLD_S = 0.3

#: Proximal flex of the closed hand (rad).
CLOSED_PROXIMAL = 1.35




@dc.dataclass
class Execution:
    """A grasp turned into a timed robot motion, with the predicted object poses over time."""

    motion: Motion  # the robot's waypoints, preshapes and times
    push_end_s: float  # time at which the hand has stopped pushing and settled (before closing)
    object_times: np.ndarray  # (K,) s
    object_poses: dict[str, np.ndarray]  # name -> (K, 3) X_WO predicted (nominal, first pressure variant)
    hand_end: np.ndarray  # planned planar hand pose at the end of the push

    @property
    def times(self) -> np.ndarray:
        return np.asarray(self.motion.times)

    @property
    def q_arm(self) -> np.ndarray:
        return np.array(self.motion.q_arm)


def execution_of(scene, grasp, speed: float = SPEED) -> Execution:
    """The timed motion of an accepted :class:`~drake_push.planning.clutter_grasp.ClutterGrasp`:
    from ``ARM_APPROACH`` behind the start pose through the push, along its IK waypoints."""
    ev = grasp.evaluation
    q, back = grasp.q_arm, ARM_APPROACH  # the planner's checked path: the approach, then the push
    motion = Motion.start(q[0], scene.preshape, label="approach")
    motion.joints(q[1:], distance=ARM_APPROACH + ev.push_distance, speed=speed, label="push")
    motion.hold(SETTLE_S, label="settle")
    push_end = motion.t_end
    motion.hold(CLOSE_S, Preshape(scene.preshape.spread, CLOSED_PROXIMAL), label="close").hold(HOLD_S)
    # predicted object motion: hand travel since the start pose = s - back
    poses = {name: ev.predicted[name][0] for name in scene.names  # first pressure variant, nominal
             if name in ev.predicted}
    T = len(next(reversed(poses.values()))) if poses else 2
    travel = np.linspace(0.0, ev.push_distance, T)
    obj_t = np.concatenate([[0.0], (back + travel) / speed, [motion.t_end]])
    out = {}
    for name, obj in zip(scene.names, scene.objects, strict=True):
        if not obj.movable:
            continue
        traj = poses.get(name, np.repeat(obj.pose[None], T, axis=0))
        out[name] = np.vstack([traj[:1], traj, traj[-1:]])
    return Execution(motion, push_end, obj_t, out, ev.X_Wh_end)


def hand_planar(plant, context, robot) -> np.ndarray:
    """The planar hand frame h (x, y, push direction) of the simulated hand."""
    X = robot.hand_frame.CalcPoseInWorld(context)
    zH = X.rotation().matrix()[:, 2]
    p = X.translation()
    return np.array([p[0], p[1], math.atan2(zH[1], zH[0])])


def object_planar(plant, context, name: str) -> np.ndarray:
    X = plant.GetBodyByName(name).EvalPoseInWorld(context)
    return np.array([*X.translation()[:2], RollPitchYaw(X.rotation()).yaw_angle()])


def simulate_execution(scene, execution: Execution, meshcat=None, html: str | Path | None = None,
                       mode: str = "physics", time_step: float | None = None,
                       caption: Caption | None = None) -> dict:
    """Run ``execution`` in the station (``physics``: Drake's contact simulation; ``kinematic``: the
    predicted object motion), optionally recording Meshcat. In physics mode, returns the target's
    grasp criterion at the end of the push and each obstacle's distance from its predicted final pose."""
    world = scene.world
    if time_step is not None:
        world.scenario.simulation.plant.time_step = time_step
    builder = DiagramBuilder()
    station = add_station(builder, world, meshcat, mode=mode)
    connect_robot_trajectory(builder, station, execution.motion.trajectory(station.plant, station.robot))
    if mode == "kinematic":
        cols = np.hstack([execution.object_poses[n] for n in station.object_names]).T \
            if station.object_names else np.zeros((0, len(execution.object_times)))
        src = builder.AddNamedSystem("predicted_object_poses", TrajectorySource(
            PiecewisePolynomial.FirstOrderHold(execution.object_times, cols)))
        builder.Connect(src.get_output_port(), station.object_poses_input)
    diagram = builder.Build()
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    plant, robot = station.plant, station.robot
    if mode == "physics":
        pc = plant.GetMyMutableContextFromRoot(context)
        plant.SetPositions(pc, robot.arm, execution.q_arm[0])
        set_hand(plant, pc, robot, scene.preshape.spread, scene.preshape.proximal)
    out: dict = {}
    with recording(meshcat, html, caption) as replay:
        start = time.perf_counter()
        simulator.AdvanceTo(execution.push_end_s)
        if mode == "physics":
            out.update(grasp_outcome(scene, execution, station, context))
        simulator.AdvanceTo(execution.motion.t_end)
        out["sim_wall_s"] = time.perf_counter() - start
    out["moved_mm"] = _moved_mm(world, station, context, execution)
    if replay.path is not None:
        out["html"] = str(replay.path)
    return out


def _moved_mm(world, station, context, execution: Execution) -> dict[str, float]:
    """How far each movable object ended from its start (mm): as simulated in physics mode, as
    predicted (the replayed poses) in kinematic mode."""
    pc = station.plant.GetMyContextFromRoot(context)
    out = {}
    for name in station.object_names:
        end = (object_planar(station.plant, pc, name) if station.mode == "physics"
               else execution.object_poses[name][-1])
        out[name] = round(1000 * float(np.hypot(*(end[:2] - world.objects[name].pose[:2]))), 1)
    return out


def grasp_outcome(scene, execution: Execution, station, context) -> dict:
    """The simulated grasp at the end of the push: the target in the hand frame, the hand's error
    from its planned pose, the grasp criterion, and each obstacle's error from its prediction."""
    plant, robot = station.plant, station.robot
    out: dict = {}
    pc = plant.GetMyContextFromRoot(context)
    X_h = hand_planar(plant, pc, robot)
    target = object_planar(plant, pc, scene.target)
    out["target_in_hand"] = se2.relative(X_h, target[None])[0]
    out["hand_err_mm"] = 1000 * float(np.hypot(*(X_h[:2] - execution.hand_end[:2])))
    out["target_grasped"] = bool(scene.zone.grasped(out["target_in_hand"][None], scene.com)[0])
    errs = {}
    for name in station.object_names:
        if name == scene.target:
            continue
        predicted = execution.object_poses[name][-1]
        errs[name] = 1000 * float(np.hypot(*(object_planar(plant, pc, name)[:2] - predicted[:2])))
    out["obstacle_err_mm"] = errs
    return out


@dc.dataclass(frozen=True)
class _ValidationCase:
    index: int
    path: str
    seed: int
    pushing_only: bool = True


def _validate_scene(case: _ValidationCase) -> dict | None:
    world = load_world(case.path)
    scene = ClutterScene(world, "target", seed=case.seed)
    grasp = plan(scene, "clutter")
    if not grasp.success:
        return None
    moved = [n for n in grasp.evaluation.moved if n != "target"]
    if case.pushing_only and not moved:
        return None
    ex = execution_of(scene, grasp)
    res = simulate_execution(scene, ex, mode="physics")
    return {"scene": case.index, "target_grasped": res["target_grasped"],
            "obstacle_err_mm": res["obstacle_err_mm"], "moved": moved,
            "push_distance": grasp.evaluation.push_distance, "sim_wall_s": res["sim_wall_s"]}


def validate_clutter(n: int = N_VALIDATION, seed: int = 0, scenes_dir: str | Path = "out/clutter_scenes",
                     workers: int = 1, dask: str | None = None, max_scenes: int = 100,
                     pushing_only: bool = True) -> dict:
    """Thesis 3.2's real-robot check, in Drake physics: the first ``n`` benchmark scenes (in index
    order) whose clutter-grasp plan (arm included) shoves at least one obstacle (any accepted plan
    with ``pushing_only=False``) are executed with every object free and contact between all bodies.
    ``target_grasped``: the grasp criterion on the simulated target and hand at the end of the push;
    obstacle errors: distance (mm) of every obstacle's simulated final position from its predicted one
    (rim-pressure prediction of the nominal pose)."""
    if n < 1:
        raise InputError(f"--scenes must be >= 1, got {n}")
    rows: list[dict] = []
    index = 0
    directory = Path(scenes_dir)
    while len(rows) < n and index < max_scenes:
        batch = [_ValidationCase(i, str(write_scene(i, directory, seed)), seed, pushing_only)
                 for i in range(index, index + max(workers, n - len(rows)))]
        index += len(batch)
        for r in run_cases(_validate_scene, batch, workers=workers, dask_address=dask, desc="physics"):
            if r is not None and len(rows) < n:
                rows.append(r)
    errs = [e for r in rows for e in r["obstacle_err_mm"].values()]
    moved = [r["obstacle_err_mm"][m] for r in rows for m in r["moved"]]
    return {"scenes": len(rows), "target_grasped": sum(r["target_grasped"] for r in rows),
            "obstacle_err_mm_mean": float(np.mean(errs)) if errs else None,
            "obstacle_err_mm_max": float(np.max(errs)) if errs else None,
            "_moved_err_mm_mean": float(np.mean(moved)) if moved else None, "_rows": rows}
