"""The same pushes in Drake's MultibodyPlant and in our quasi-static model.

A free object (cylinder or box) rests on a rigid table; a pusher (probe, a
palm with two fingers, or the BarrettHand's footprint at its pushing preshape,
each extruded from its planar footprint) is driven along a
straight 0.1 m path by stiff PD-controlled prismatic joints (kinematically
commanded, slow). The plant uses the discrete SAP solver and hydroelastic
contact: the object is compliant, so its base presses on the table over a
pressure patch and friction is distributed over it, which is what a limit
surface summarises. Our model is run with uniform and with centre-concentrated
pressure; both final poses and the wall-time ratio are reported.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
from pydrake.geometry import (
    AddCompliantHydroelasticProperties,
    AddContactMaterial,
    AddRigidHydroelasticProperties,
    Box,
    Convex,
    Cylinder,
    ProximityProperties,
)
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.math import SpatialVelocity
from pydrake.multibody.plant import (
    AddMultibodyPlant,
    CoulombFriction,
    MultibodyPlantConfig,
)
from pydrake.multibody.tree import PdControllerGains, PrismaticJoint, SpatialInertia, UnitInertia
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import TrajectorySource
from pydrake.trajectories import PiecewisePolynomial
from shapely import affinity

from drake_push.core import se2
from drake_push.core.footprint import Circle, Footprint, Rectangle
from drake_push.mechanics.pusher import Pusher
from drake_push.mechanics.simulate import simulate_push, straight_path
from drake_push.runner import progress
from drake_push.viz.tables import format_table

#: Pusher-object and object-table friction of every case.
MU_C, MU_S = 0.5, 0.4

HEIGHT = 0.05  # object height, m

SPEED = 0.02  # pusher speed, m/s (quasi-static: inertial forces ~1e-4 of friction)

PUSH = 0.1  # push length, m


@dataclass(frozen=True)
class Case:
    """One push: object, pusher, lateral offset of the path and its angle (rad)
    to the line from the pusher start to the object centre."""

    name: str
    footprint: Footprint
    pusher: Pusher
    offset: float
    angle: float = 0.0


def _friction_for(mu_pair: float, mu_other: float) -> float:
    # Drake combines two friction coefficients as 2 a b / (a + b); solve for b.
    return mu_pair * mu_other / (2 * mu_other - mu_pair)


def cases(quick: bool = False) -> list[Case]:
    probe = Pusher.probe(0.005)
    hand = Pusher.two_finger_hand(palm_width=0.12, finger_length=0.06, finger_width=0.015,
                                  aperture=0.11)
    cyl, box = Circle(0.04), Rectangle(0.08, 0.06)
    out = [Case("cylinder-probe-0", cyl, probe, 0.0), Case("cylinder-probe-20mm", cyl, probe, 0.02),
           Case("box-probe-15mm", box, probe, 0.015),
           Case("cylinder-hand-30mm", cyl, hand, 0.03),
           Case("box-hand-20deg", box, hand, 0.0, math.radians(20))]
    if not quick:
        # The BarrettHand's footprint at the pushing preshape, from the hand model's
        # collision geometry (drake_push.plant.hand.hand_footprint), extruded as prisms.
        barrett = Pusher.barrett_hand()
        out += [Case("cylinder-barrett-20mm", cyl, barrett, 0.02),
                Case("box-barrett-15deg", box, barrett, 0.01, math.radians(15))]
        out += [Case("cylinder-probe-35mm", cyl, probe, 0.035),
                Case("box-probe-0", box, probe, 0.0), Case("box-probe-25mm-10deg", box, probe,
                                                            0.025, math.radians(10)),
                Case("cylinder-hand-0", cyl, hand, 0.0), Case("box-hand-30mm", box, hand, 0.03)]
    return out


def _start_poses(case: Case) -> tuple[np.ndarray, np.ndarray]:
    """Pusher start X_WH0 (3,) and object pose X_WO (3,): the object at the origin
    rotated by ``angle``, the pusher on the line y = ``offset`` and 3 mm clear of it."""
    X_WO = np.array([0.0, 0.0, case.angle])
    obj = affinity.rotate(case.footprint.polygon, case.angle, origin=(0, 0), use_radians=True)
    tool = case.pusher.geometry
    lo, hi = -1.0, 0.0  # far behind: clear; at the origin: overlapping
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if affinity.translate(tool, mid, case.offset).distance(obj) > 0.003:
            lo = mid
        else:
            hi = mid
    return np.array([lo, case.offset, 0.0]), X_WO


def ours(case: Case, pressure: str = "uniform") -> tuple[np.ndarray, float]:
    """Final planar object pose and wall time of our model for ``case``."""
    X_WH0, X_WO = _start_poses(case)
    path = straight_path(X_WH0, PUSH)
    # Untimed first call: a process's first push of each pusher kind loads the compiled
    # kernel from numba's cache (about 0.5 s), which is start-up, not simulation.
    simulate_push(case.footprint, case.pusher, path[:2], X_WO, mu_c=MU_C, pressure=pressure)
    t0 = time.perf_counter()
    r = simulate_push(case.footprint, case.pusher, path, X_WO, mu_c=MU_C, pressure=pressure)
    return r.final_poses[0], time.perf_counter() - t0


def _object_shape(fp: Footprint):
    if isinstance(fp, Circle):
        return Cylinder(fp.radius, HEIGHT)
    if isinstance(fp, Rectangle):
        return Box(fp.size_x, fp.size_y, HEIGHT)
    raise NotImplementedError(f"no Drake shape for {type(fp).__name__}")


def drake(case: Case, time_step: float = 2e-3) -> tuple[np.ndarray, float]:
    """Final planar object pose and wall time of the MultibodyPlant simulation."""
    X_WH0, X_WO = _start_poses(case)
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(
        MultibodyPlantConfig(time_step=time_step, discrete_contact_approximation="sap",
                             contact_model="hydroelastic_with_fallback"), builder)
    mu_o = 1.0
    table = ProximityProperties()
    AddRigidHydroelasticProperties(0.01, table)
    AddContactMaterial(friction=CoulombFriction(_friction_for(MU_S, mu_o),
                                                _friction_for(MU_S, mu_o)), properties=table)
    plant.RegisterCollisionGeometry(plant.world_body(), RigidTransform([0, 0, -0.05]),
                                    Box(2.0, 2.0, 0.1), "table", table)
    # The object: compliant hydroelastic, so its base has a pressure patch.
    m = 0.5
    inst = plant.AddModelInstance("object")
    shape = _object_shape(case.footprint)
    G = (UnitInertia.SolidCylinder(shape.radius(), HEIGHT, [0, 0, 1]) if isinstance(shape, Cylinder)
         else UnitInertia.SolidBox(shape.width(), shape.depth(), HEIGHT))
    body = plant.AddRigidBody("object", inst, SpatialInertia(m, np.zeros(3), G))
    props = ProximityProperties()
    AddCompliantHydroelasticProperties(0.01, 1e6, props)
    AddContactMaterial(dissipation=1.0, friction=CoulombFriction(mu_o, mu_o), properties=props)
    plant.RegisterCollisionGeometry(body, RigidTransform(), shape, "object", props)
    # The pusher: extruded footprint parts on x / y prismatic joints with stiff PD.
    pinst = plant.AddModelInstance("pusher")
    carrier = plant.AddRigidBody("pusher_x", pinst, SpatialInertia(
        1.0, np.zeros(3), UnitInertia.SolidSphere(0.05)))
    pb = plant.AddRigidBody("pusher", pinst, SpatialInertia(1.0, np.zeros(3),
                                                            UnitInertia.SolidSphere(0.05)))
    jx = plant.AddJoint(PrismaticJoint("px", plant.world_frame(), carrier.body_frame(), [1, 0, 0]))
    jy = plant.AddJoint(PrismaticJoint("py", carrier.body_frame(), pb.body_frame(), [0, 1, 0]))
    pprops = ProximityProperties()
    AddRigidHydroelasticProperties(0.005, pprops)
    mu_p = _friction_for(MU_C, mu_o)
    AddContactMaterial(friction=CoulombFriction(mu_p, mu_p), properties=pprops)
    z0, z1 = 0.005, HEIGHT - 0.005
    zc = 0.5 * (z0 + z1)
    for i, (x, y, r) in enumerate(case.pusher.circles):
        plant.RegisterCollisionGeometry(pb, RigidTransform([x, y, zc]), Cylinder(r, z1 - z0),
                                        f"c{i}", pprops)
    for i, poly in enumerate(case.pusher.polygons):
        pts = np.vstack([np.column_stack([poly, np.full(len(poly), z)]) for z in (z0, z1)]).T
        plant.RegisterCollisionGeometry(pb, RigidTransform(), Convex(pts, f"p{i}"), f"p{i}",
                                        pprops)
    for j in (jx, jy):
        a = plant.AddJointActuator(f"a_{j.name()}", j)
        a.set_controller_gains(PdControllerGains(p=1e5, d=2e3))
    plant.set_gravity_enabled(pinst, False)
    plant.Finalize()
    T = PUSH / SPEED
    t = np.array([0.0, T])
    q = np.array([[X_WH0[0], X_WH0[0] + PUSH], [X_WH0[1], X_WH0[1]]])
    v = np.array([[SPEED, SPEED], [0.0, 0.0]])
    src = builder.AddSystem(TrajectorySource(PiecewisePolynomial.FirstOrderHold(
        t, np.vstack([q, v]))))
    builder.Connect(src.get_output_port(), plant.get_desired_state_input_port(pinst))
    del scene_graph
    diagram = builder.Build()
    sim = Simulator(diagram)
    ctx = plant.GetMyMutableContextFromRoot(sim.get_mutable_context())
    jx.set_translation(ctx, X_WH0[0])
    jy.set_translation(ctx, X_WH0[1])
    jx.set_translation_rate(ctx, SPEED)
    plant.SetFreeBodyPose(ctx, body, RigidTransform(RollPitchYaw(0, 0, X_WO[2]),
                                                    [X_WO[0], X_WO[1], HEIGHT / 2 - 1e-4]))
    plant.SetFreeBodySpatialVelocity(ctx, body, SpatialVelocity(np.zeros(6)))
    t0 = time.perf_counter()
    sim.AdvanceTo(T)
    wall = time.perf_counter() - t0
    X = plant.EvalBodyPoseInWorld(ctx, body)
    yaw = RollPitchYaw(X.rotation()).yaw_angle()
    return np.array([X.translation()[0], X.translation()[1], yaw]), wall


def _diff(a: np.ndarray, b: np.ndarray) -> tuple[float, float]:
    d = a - b
    return 1000 * float(np.hypot(d[0], d[1])), math.degrees(abs(float(se2.wrap(d[2]))))


def run_case(case: Case) -> dict:
    X_d, t_d = drake(case)
    X_u, t_u = ours(case, "uniform")
    X_c, _ = ours(case, "centre")
    X_WO = _start_poses(case)[1]
    pos_u, ori_u = _diff(X_u, X_d)
    pos_c, ori_c = _diff(X_c, X_d)
    return {"case": case.name, "drake_final": X_d.tolist(), "ours_final": X_u.tolist(),
            "drake_disp_mm": 1000 * float(np.hypot(*(X_d[:2] - X_WO[:2]))),
            "drake_rot_deg": math.degrees(X_d[2] - X_WO[2]),
            "ours_rot_deg": math.degrees(X_u[2] - X_WO[2]),
            "pos_diff_mm": pos_u, "ori_diff_deg": ori_u,
            "pos_diff_centre_mm": pos_c, "ori_diff_centre_deg": ori_c,
            "drake_s": t_d, "ours_s": t_u, "drake_over_ours": t_d / t_u}


def run_physics_check(quick: bool = False) -> dict:
    rows = [run_case(c) for c in progress(cases(quick), desc="physics pushes")]
    td = sum(r["drake_s"] for r in rows)
    to = sum(r["ours_s"] for r in rows)
    return {"cases": rows, "drake_s": td, "ours_s": to, "drake_over_ours": td / to,
            "mu_c": MU_C, "mu_support": MU_S, "push_m": PUSH, "speed_m_s": SPEED}


def format_result(result: dict) -> str:
    cols = ["case", "drake_disp_mm", "drake_rot_deg", "ours_rot_deg", "pos_diff_mm",
            "ori_diff_deg", "pos_diff_centre_mm", "ori_diff_centre_deg", "drake_s", "ours_s"]
    return (format_table(result["cases"], cols)
            + f"\n\nDrake / ours wall time: {result['drake_over_ours']:.0f}x\n\n" + COLUMNS_HELP)


#: What the columns of :func:`format_result` mean.
COLUMNS_HELP = """\
drake_disp_mm, drake_rot_deg: how far Drake's MultibodyPlant moved and turned the object
ours_rot_deg: how far our quasi-static model (uniform pressure) turned it
pos_diff_mm, ori_diff_deg: our final pose (uniform pressure) minus Drake's, position and yaw
pos_diff_centre_mm, ori_diff_centre_deg: the same with all pressure at the centre
drake_s, ours_s: wall time of each simulation (s)"""
