"""Checking capture regions in Drake's contact simulation (thesis Fig. 2.5).

Each trial is a small MultibodyPlant, independent of our quasi-static model: a
table top, the object as a free body (its collision geometry from the object
library), and the BarrettHand's collision geometry at the preshape as one rigid
body on a prismatic joint along the push, PD-driven at constant speed inside
the discrete SAP solver. Hand-object friction mu_c is drawn per trial inside the
object's declared range (Drake combines per-geometry friction as
2 mu_1 mu_2 / (mu_1 + mu_2), so the hand's coefficient is set to give mu_c with
the object's); the support friction is the object's ``mu_support``; the
pressure distribution is whatever Drake's contact produces. A trial succeeds
when, at the end of the push, the grasp criterion holds (centre of mass in the
grasp zone) and the object is still upright.

A calibrated object (``calibration``: a ``drake-push calibrate pushes`` file, e.g.
from Drake probe pushes, ``validation.probe_pushes``) is checked with its
calibrated region and mu_c drawn inside its calibrated interval; the result
also gives the region's area next to the uncalibrated one's.
"""

from __future__ import annotations

import dataclasses as dc
import math
import time

import numpy as np
from pydrake.geometry import AddContactMaterial, Box, ProximityProperties, SceneGraph
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlant, CoulombFriction, MultibodyPlant, MultibodyPlantConfig
from pydrake.multibody.tree import (
    FixedOffsetFrame,
    PdControllerGains,
    PrismaticJoint,
    SpatialInertia,
    UnitInertia,
)
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from drake_push.capture.grasp import GraspZone
from drake_push.capture.region import DEFAULT_PROXIMAL, PUSH_HEIGHT, push_needed, region_area, region_for
from drake_push.core.errors import InputError
from drake_push.core.objects import ObjectType, object_sdf, object_type
from drake_push.core.robot_facts import BH_URL, HAND_FRAME_NAME, Preshape, hand_positions
from drake_push.core.uncertainty import Gaussian, sigma_level
from drake_push.plant.hand import hand_footprint
from drake_push.plant.kinematics import push_hand_pose
from drake_push.plant.robot import make_parser
from drake_push.runner import run_cases
from drake_push.viz.capture_plot import plot_validation

#: Push speed (m/s): slow enough to be quasi-static for these masses and frictions.
PUSH_SPEED = 0.1

#: Simulated time after the push (s), for the object to come to rest.
SETTLE_S = 0.2


@dc.dataclass(frozen=True)
class Trial:
    object_name: str
    spread: float
    proximal: float
    push_height: float
    x: float  # object position in h at the start (m)
    y: float
    theta: float
    distance: float  # push distance (m)
    mu_c: float
    time_step: float = 2e-3


def hand_shapes(spread: float, proximal: float):
    """(shape, X_HG, name) of every collision geometry of the hand at the preshape, in frame H."""
    plant = MultibodyPlant(0.0)
    scene_graph = SceneGraph()
    plant.RegisterAsSourceForSceneGraph(scene_graph)
    (hand,) = make_parser(plant).AddModels(url=BH_URL)
    plant.WeldFrames(plant.world_frame(), plant.GetBodyByName("bh_palm", hand).body_frame())
    plant.Finalize()
    context = plant.CreateDefaultContext()
    for name, q in hand_positions(spread, proximal).items():
        plant.GetJointByName(name, hand).set_angle(context, q)
    inspector = scene_graph.model_inspector()
    X_WH = plant.GetFrameByName(HAND_FRAME_NAME, hand).CalcPoseInWorld(context)
    out = []
    for body_index in plant.GetBodyIndices(hand):
        body = plant.get_body(body_index)
        X_HB = X_WH.inverse() @ body.EvalPoseInWorld(context)
        for gid in plant.GetCollisionGeometriesForBody(body):
            X_HG = X_HB @ inspector.GetPoseInFrame(gid)
            out.append((inspector.GetShape(gid), X_HG, inspector.GetName(gid)))
    return out


def hand_friction_for(mu_c: float, mu_object: float) -> float:
    """The hand's friction coefficient that Drake combines with ``mu_object`` into ``mu_c``."""
    if mu_c >= 2 * mu_object:
        raise ValueError(f"mu_c {mu_c} cannot be reached with an object friction of {mu_object}")
    return mu_c * mu_object / (2 * mu_object - mu_c)


def friction(mu: float) -> ProximityProperties:
    """Proximity properties with Coulomb friction ``mu`` (static and dynamic)."""
    props = ProximityProperties()
    AddContactMaterial(friction=CoulombFriction(mu, mu), properties=props)
    return props


def run_trial(trial: Trial) -> dict:
    """Simulate one push in Drake; returns the final pose in h and whether it was grasped."""
    otype = object_type(trial.object_name)
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(MultibodyPlantConfig(time_step=trial.time_step,
                                                      discrete_contact_approximation="sap"), builder)

    table = plant.world_body()
    plant.RegisterCollisionGeometry(table, RigidTransform([0.3, 0.0, -0.02]), Box(2.0, 1.0, 0.04), "table",
                                    friction(otype.mu_support))
    (model,) = Parser(plant).AddModelsFromString(object_sdf(otype, "object"), "sdf")
    body = plant.GetBodyByName("object", model)
    X_WO = RigidTransform(RotationMatrix.MakeZRotation(trial.theta), [trial.x, trial.y, 0.0])
    plant.SetDefaultFloatingBaseBodyPose(body, X_WO)
    hand_model = plant.AddModelInstance("pusher_hand")
    hand = plant.AddRigidBody("hand", hand_model, SpatialInertia(5.0, np.zeros(3),
                                                                 UnitInertia.SolidSphere(0.05)))
    mu_h = hand_friction_for(trial.mu_c, otype.mu_support)
    for shape, X_HG, name in hand_shapes(trial.spread, trial.proximal):
        plant.RegisterCollisionGeometry(hand, X_HG, shape, name, friction(mu_h))
    X_WH0 = push_hand_pose([0.0, 0.0, trial.push_height], 0.0)
    parent = plant.AddFrame(_fixed_frame(plant, X_WH0))
    joint = plant.AddJoint(PrismaticJoint("push", parent, hand.body_frame(), [0.0, 0.0, 1.0]))
    actuator = plant.AddJointActuator("push", joint)
    actuator.set_controller_gains(PdControllerGains(p=4e4, d=2e3))
    plant.Finalize()
    T = trial.distance / PUSH_SPEED
    traj = PiecewisePolynomial.FirstOrderHold([0.0, T, T + SETTLE_S],
                                              np.array([[0.0, trial.distance, trial.distance],
                                                        [PUSH_SPEED, PUSH_SPEED, 0.0]]))
    source = builder.AddSystem(TrajectorySource(traj))
    builder.Connect(source.get_output_port(), plant.get_desired_state_input_port(hand_model))
    diagram = builder.Build()
    sim = Simulator(diagram)
    sim.AdvanceTo(T + SETTLE_S)
    ctx = plant.GetMyContextFromRoot(sim.get_context())
    X = body.EvalPoseInWorld(ctx)
    s = float(joint.get_translation(ctx))
    p = X.translation()
    yaw = float(math.atan2(X.rotation().matrix()[1, 0], X.rotation().matrix()[0, 0]))
    upright = float(X.rotation().matrix()[2, 2]) > math.cos(math.radians(20))
    X_hO = np.array([p[0] - s, p[1], yaw])
    band = (-trial.push_height, otype.height - trial.push_height)
    zone = GraspZone.from_hand(hand_footprint(Preshape(trial.spread, trial.proximal), band).polygons)
    grasped = bool(zone.grasped(X_hO, otype.center_of_mass[:2])) and upright
    return {"x": trial.x, "y": trial.y, "mu_c": trial.mu_c, "final_hO": X_hO.tolist(), "upright": upright,
            "pushed": s, "grasped": grasped}


def _fixed_frame(plant, X_WF):
    return FixedOffsetFrame("push_start", plant.world_frame(), X_WF)


def sigma_push_needed(region, level: int = 3, seed: int = 0) -> float:
    """The push that captures the samples of the thesis' uncertainty ``level`` (sigma3: 0.02 m,
    0.175 rad, 50 samples) centred on the hand's axis (m; inf: none does)."""
    s = sigma_level(level)
    return push_needed(region, Gaussian((0.0, 0.0, 0.0), s.sigma_xy, s.sigma_theta).sample(s.samples, seed))


def mu_c_range(otype: ObjectType) -> tuple[float, float]:
    """The hand-object friction range trials draw from: the calibrated interval, else the type's."""
    cal = otype.calibrated()
    return tuple(otype.mu_c) if cal is None else cal.mu_range


def validation_trials(obj: str | ObjectType, distance: float, proximal: float, seed: int,
                      xs: np.ndarray, ys: np.ndarray, push_height: float = PUSH_HEIGHT):
    otype = object_type(obj) if isinstance(obj, str) else obj
    mu_range = mu_c_range(otype)
    rng = np.random.default_rng(seed)
    trials = []
    for x in xs:
        for y in ys:
            trials.append(Trial(otype.name, 0.0, proximal, push_height, float(x), float(y), 0.0, distance,
                                float(rng.uniform(*mu_range))))
    return trials


def validate_capture(object_name: str = "juice_bottle", distance: float = 0.1,
                     proximal: float = DEFAULT_PROXIMAL, seed: int = 0, workers: int = 1,
                     dask: str | None = None, x_range=(0.12, 0.17), y_half: float = 0.15,
                     plot: str | None = None, calibration: str | None = None) -> dict:
    """Capture-region predictions against Drake pushes on a grid of start positions in h;
    ``calibration``: a calibration file of the object (see the module docstring)."""
    t0 = time.perf_counter()
    otype = object_type(object_name)
    if calibration is not None:
        otype = otype.with_calibration(calibration, "--calibration")
    if mu_c_range(otype)[1] >= 2 * otype.mu_support:
        raise InputError(f"{object_name}: mu_c up to {mu_c_range(otype)[1]:g} cannot be simulated: Drake's "
                         f"friction combination stays below 2 x the object's mu_support {otype.mu_support:g}")
    region = region_for(otype, proximal)
    xs = np.round(np.arange(x_range[0], x_range[1] + 1e-9, 0.01), 4)
    ys = np.round(np.arange(-y_half, y_half + 1e-9, 0.01), 4)
    trials = validation_trials(otype, distance, proximal, seed, xs, ys)
    pred = region.contains(np.array([[t.x, t.y, t.theta] for t in trials]), distance)
    results = run_cases(run_trial, trials, workers=workers, dask_address=dask, desc="Drake pushes")
    ok = np.array([r["grasped"] for r in results])
    out = {"trials": len(trials), "inside": int(pred.sum()), "inside_failed": int((pred & ~ok).sum()),
           "outside": int((~pred).sum()), "outside_succeeded": int((~pred & ok).sum()),
           "object": object_name, "push_distance": distance, "aperture_proximal": proximal,
           "mu_c_range": list(mu_c_range(otype)), "region_area_cm2": 1e4 * region_area(region, distance),
           "parameter_cases": len(region.params), "sigma3_push_m": sigma_push_needed(region)}
    if calibration is not None:  # the type's own region, judged on the same Drake pushes
        plain = region_for(object_name, proximal)
        pred0 = plain.contains(np.array([[t.x, t.y, t.theta] for t in trials]), distance)
        out |= {"calibration": str(calibration),
                "uncalibrated_mu_c_range": list(object_type(object_name).mu_c),
                "uncalibrated_region_area_cm2": 1e4 * region_area(plain, distance),
                "uncalibrated_sigma3_push_m": sigma_push_needed(plain),
                "uncalibrated_inside": int(pred0.sum()),
                "uncalibrated_inside_failed": int((pred0 & ~ok).sum())}
    out["failed_inside_at"] = [[t.x, t.y, t.mu_c]
                               for t, p, g in zip(trials, pred, ok, strict=True) if p and not g]
    if plot:
        out["figure"] = plot_validation(region, trials, pred, ok, distance, plot)
    out["wall_s"] = time.perf_counter() - t0
    return out
