"""Probe pushes of an object type in Drake's contact simulation: calibration data from a
world our quasi-static model did not make.

The planners' claims about a calibrated object are checked in Drake
(``validate capture --calibration``); the calibration they use must then come
from the same world, measured the way a robot would measure it: a few straight
probe pushes, each recorded as the MCube records are (object pose before and
after, probe start and end). Each push is a small MultibodyPlant (discrete SAP):
a table top, the object as a free body (``object_sdf``), and a vertical
cylindrical probe on a prismatic joint along the push, PD-driven at constant
speed, with the probe-object friction set (through Drake's friction combination)
to ``mu_c``. Where the pushes start (0.5 mm off the outline, along the inward
normal turned by up to 60 deg, 5 cm long) is :func:`synthetic_pushes`' layout.
"""

from __future__ import annotations

import dataclasses as dc
import math

import numpy as np
from pydrake.geometry import Box, Cylinder
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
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

from drake_push.core.objects import object_sdf, object_type
from drake_push.mechanics.calibration import Pushes, synthetic_pushes
from drake_push.runner import run_cases
from drake_push.validation.capture import friction, hand_friction_for

#: Probe radius (m): MCube's.
PROBE_RADIUS = 0.00475
#: Probe speed (m/s): quasi-static for these masses and frictions.
PROBE_SPEED = 0.05
#: Height of the probe's centre above the support (m).
PROBE_HEIGHT = 0.03
#: Simulated time after the push for the object to come to rest (s).
SETTLE_S = 0.2


@dc.dataclass(frozen=True)
class ProbePush:
    object_name: str
    X_WO: tuple[float, float, float]
    tip_start: tuple[float, float]
    tip_end: tuple[float, float]
    mu_c: float
    radius: float = PROBE_RADIUS
    time_step: float = 2e-3


def run_probe_push(push: ProbePush) -> list[float]:
    """The object's final planar pose X_WO (x, y, theta) after the probe push, in Drake."""
    otype = object_type(push.object_name)
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(MultibodyPlantConfig(time_step=push.time_step,
                                                      discrete_contact_approximation="sap"), builder)
    x0, y0, th0 = push.X_WO
    plant.RegisterCollisionGeometry(plant.world_body(), RigidTransform([x0, y0, -0.02]), Box(2.0, 2.0, 0.04),
                                    "table", friction(otype.mu_support))
    (model,) = Parser(plant).AddModelsFromString(object_sdf(otype, "object"), "sdf")
    body = plant.GetBodyByName("object", model)
    X_WO = RigidTransform(RotationMatrix.MakeZRotation(th0), [x0, y0, 0.0])
    plant.SetDefaultFloatingBaseBodyPose(body, X_WO)
    probe_model = plant.AddModelInstance("probe")
    probe = plant.AddRigidBody("probe", probe_model, SpatialInertia(1.0, np.zeros(3),
                                                                    UnitInertia.SolidSphere(0.01)))
    plant.RegisterCollisionGeometry(probe, RigidTransform(), Cylinder(push.radius, 0.04), "probe",
                                    friction(hand_friction_for(push.mu_c, otype.mu_support)))
    a, b = np.asarray(push.tip_start), np.asarray(push.tip_end)
    d = b - a
    length = float(np.hypot(*d))
    u = d / length
    # the joint's frame: origin at the tip start, its z axis (the joint axis) along the push
    R = RotationMatrix(np.array([[-u[1], 0.0, u[0]], [u[0], 0.0, u[1]], [0.0, 1.0, 0.0]]))
    X_WF = RigidTransform(R, [a[0], a[1], PROBE_HEIGHT])
    frame = plant.AddFrame(FixedOffsetFrame("probe_start", plant.world_frame(), X_WF))
    # the probe's body frame is rotated back so that its cylinder axis stays vertical
    child = plant.AddFrame(FixedOffsetFrame("probe_axis", probe.body_frame(), RigidTransform(R)))
    joint = plant.AddJoint(PrismaticJoint("push", frame, child, [0.0, 0.0, 1.0]))
    plant.AddJointActuator("push", joint).set_controller_gains(PdControllerGains(p=4e4, d=2e3))
    plant.Finalize()
    T = length / PROBE_SPEED
    traj = PiecewisePolynomial.FirstOrderHold([0.0, T, T + SETTLE_S], np.array(
        [[0.0, length, length], [PROBE_SPEED, PROBE_SPEED, 0.0]]))
    source = builder.AddSystem(TrajectorySource(traj))
    builder.Connect(source.get_output_port(), plant.get_desired_state_input_port(probe_model))
    sim = Simulator(builder.Build())
    sim.AdvanceTo(T + SETTLE_S)
    X = body.EvalPoseInWorld(plant.GetMyContextFromRoot(sim.get_context()))
    m = X.rotation().matrix()
    return [float(X.translation()[0]), float(X.translation()[1]), float(math.atan2(m[1, 0], m[0, 0]))]


def drake_probe_pushes(object_name: str, n: int, mu_c: float, seed: int = 0, workers: int = 1) -> Pushes:
    """``n`` probe pushes of the object type in Drake, as :class:`Pushes` (world frame, SI)."""
    otype = object_type(object_name)
    layout = synthetic_pushes(otype.footprint(), n, mu_c=mu_c, radius=PROBE_RADIUS, seed=seed)
    pushes = [ProbePush(object_name, tuple(map(float, X)), tuple(map(float, s)), tuple(map(float, e)), mu_c)
              for X, s, e in zip(layout.init_pose, layout.tip_start, layout.tip_end, strict=True)]
    final = np.array(run_cases(run_probe_push, pushes, workers=workers, desc="Drake probe pushes"))
    # the measured angle, continuous with the initial one (as the records hold it)
    final[:, 2] = layout.init_pose[:, 2] + np.angle(np.exp(1j * (final[:, 2] - layout.init_pose[:, 2])))
    return Pushes(layout.init_pose, final, layout.tip_start, layout.tip_end, PROBE_RADIUS, None)
