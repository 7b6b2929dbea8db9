"""Tests of the WAM + BH-280 models against the published numbers.

The published numbers are typed in again here (not imported from
drake_push.core.robot_facts), so a typo in the library or the model files cannot
hide behind itself.
"""

from __future__ import annotations

import importlib.util
import math
import re
import sys
from pathlib import Path
from xml.etree import ElementTree

import numpy as np
import pytest
from pydrake.geometry import Role
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph, MultibodyPlant
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from drake_push import MODELS_DIR
from drake_push.core import robot_facts as rm
from drake_push.core.errors import InputError
from drake_push.plant import robot as rp

REPO = Path(__file__).resolve().parents[2]

# Spong DH table of the WAM: (a, alpha, d), joints 1..7.
PUBLISHED_DH = [
    (0.0, -np.pi / 2, 0.0),
    (0.0, np.pi / 2, 0.0),
    (0.045, -np.pi / 2, 0.55),
    (-0.045, np.pi / 2, 0.0),
    (0.0, -np.pi / 2, 0.30),
    (0.0, np.pi / 2, 0.0),
    (0.0, 0.0, 0.060),
]
PUBLISHED_LOWER = [-2.6, -2.0, -2.8, -0.9, -4.76, -1.6, -3.0]
PUBLISHED_UPPER = [2.6, 2.0, 2.8, 3.1, 1.24, 1.6, 3.0]
PUBLISHED_VELOCITY = [0.75, 0.75, 2.0, 2.0, 2.5, 2.5, 2.5]
PUBLISHED_MASSES = [10.7677, 3.8749, 1.8023, 2.4002, 0.1238, 0.4180, 0.0686]
PUBLISHED_BASE_MASS = 9.9706
PUBLISHED_COMS = [
    (-0.00443, 0.12189, -0.00066),
    (-0.00237, 0.03106, 0.01542),
    (-0.03826, 0.20751, 0.00003),
    (0.00553, 0.00007, 0.11928),
    (0.00005, 0.02886, 0.00148),
    (-0.00006, -0.01686, 0.02419),
    (0.00015, 0.00007, -0.00335),
]
PUBLISHED_INERTIAS = [
    (0.1349, 0.1133, 0.0905),
    (0.0214, 0.0138, 0.0156),
    (0.0591, 0.0032, 0.0593),
    (0.0107, 0.0106, 0.0028),
    (3.7e-4, 1.9e-4, 3.8e-4),
    (5.5e-4, 2.4e-4, 4.5e-4),
    (3.9e-5, 3.9e-5, 7.6e-5),
]
SHOULDER_HEIGHT = 0.346
PUBLISHED_HAND_MASSES = {
    "bh_palm": 0.61,
    "bh_finger_1_knuckle": 0.14,
    "bh_finger_2_knuckle": 0.14,
    **{f"bh_finger_{k}_proximal": 0.062 for k in (1, 2, 3)},
    **{f"bh_finger_{k}_distal": 0.042 for k in (1, 2, 3)},
}


def dh_flange_pose(q: np.ndarray) -> np.ndarray:
    """Independent FK: base mount face -> flange, T = Rz(q) Tz(d) Tx(a) Rx(alpha)."""

    def rot_z(t: float) -> np.ndarray:
        T = np.eye(4)
        T[:2, :2] = [[np.cos(t), -np.sin(t)], [np.sin(t), np.cos(t)]]
        return T

    def rot_x(t: float) -> np.ndarray:
        T = np.eye(4)
        T[1:3, 1:3] = [[np.cos(t), -np.sin(t)], [np.sin(t), np.cos(t)]]
        return T

    def trans(x: float, z: float) -> np.ndarray:
        T = np.eye(4)
        T[0, 3], T[2, 3] = x, z
        return T

    X = trans(0.0, SHOULDER_HEIGHT)
    for qi, (a, alpha, d) in zip(q, PUBLISHED_DH, strict=True):
        X = X @ rot_z(qi) @ trans(0.0, d) @ trans(a, 0.0) @ rot_x(alpha)
    return X


def build(time_step: float = 1e-3, X_WB: RigidTransform | None = None, prefix: str = ""):
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, time_step)
    robot = rp.add_wam_bh280(plant, X_WB, prefix)
    plant.Finalize()
    diagram = builder.Build()
    return diagram, plant, scene_graph, robot


@pytest.fixture(scope="module")
def system():
    return build()


def test_models_match_generator() -> None:
    spec = importlib.util.spec_from_file_location(
        "gen_robot_models", REPO / "tools/gen_robot_models.py"
    )
    assert spec is not None and spec.loader is not None
    generator = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = generator  # dataclasses look their module up
    try:
        spec.loader.exec_module(generator)
        rendered = generator.render_all()
    finally:
        del sys.modules[spec.name]
    for path, text in rendered.items():
        assert (REPO / path).read_text() == text, (
            f"{path} is stale: run .venv/bin/python tools/gen_robot_models.py"
        )


def test_package_and_parser() -> None:
    plant = MultibodyPlant(0.0)
    parser = rp.make_parser(plant)
    parser.SetStrictParsing()  # any parser warning (unknown tag, ignored element) fails
    assert parser.package_map().GetPath("drake_push") == str(MODELS_DIR)
    (arm,) = parser.AddModels(url="package://drake_push/wam7/wam7.sdf")
    (hand,) = parser.AddModels(url="package://drake_push/bh280/bh280.sdf")
    assert plant.GetModelInstanceName(arm) == "wam7"
    assert plant.GetModelInstanceName(hand) == "bh280"
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("wam_base", arm))
    plant.Finalize()
    assert plant.num_positions(arm) == 7
    assert plant.num_positions(hand) == 8 + 7  # free-floating hand


def test_full_robot_plant(system) -> None:
    _, plant, _, robot = system
    assert plant.time_step() > 0
    assert plant.num_positions() == 7 + 8
    assert plant.num_positions(robot.arm) == 7
    assert plant.num_positions(robot.hand) == 8
    # Three distal couplers and finger 2's mirrored spread.
    assert plant.num_constraints() == 4
    # Only the independent joints are actuated.
    actuated = {plant.get_joint_actuator(i).joint().name() for i in plant.GetJointActuatorIndices()}
    assert actuated == set(rm.WAM_JOINT_NAMES) | set(rm.HAND_ACTUATED_JOINT_NAMES)
    assert rm.HAND_JOINT_NAMES == (
        "bh_finger_1_spread_joint",
        "bh_finger_2_spread_joint",
        "bh_finger_1_proximal_joint",
        "bh_finger_2_proximal_joint",
        "bh_finger_3_proximal_joint",
        "bh_finger_1_distal_joint",
        "bh_finger_2_distal_joint",
        "bh_finger_3_distal_joint",
    )
    context = plant.CreateDefaultContext()
    q_arm = np.linspace(-0.6, 0.6, 7)
    preshape = rm.hand_positions(0.2, [0.3, 0.4, 0.5])
    q_hand = np.array([preshape[name] for name in rm.HAND_JOINT_NAMES])
    full = np.zeros(15)
    full[robot.arm_position_indices(plant)] = q_arm
    full[robot.hand_position_indices(plant)] = q_hand
    plant.SetPositions(context, full)
    np.testing.assert_array_equal(plant.GetPositions(context, robot.arm), q_arm)
    for name, value in zip(rm.HAND_JOINT_NAMES, q_hand, strict=True):
        assert plant.GetJointByName(name, robot.hand).get_angle(context) == value


@pytest.mark.parametrize(
    "X_WB", [None, RigidTransform(RollPitchYaw(0.3, -1.2, 2.0), [0.4, -0.2, 0.9])]
)
def test_flange_fk_matches_dh_table(X_WB: RigidTransform | None) -> None:
    _, plant, _, robot = build(0.0, X_WB)
    context = plant.CreateDefaultContext()
    X_WB_matrix = (X_WB or RigidTransform()).GetAsMatrix4()
    rng = np.random.default_rng(7)
    qs = rng.uniform(PUBLISHED_LOWER, PUBLISHED_UPPER, size=(50, 7))
    for q in qs:
        plant.SetPositions(context, robot.arm, q)
        X = robot.flange_frame.CalcPoseInWorld(context)
        expected = X_WB_matrix @ dh_flange_pose(q)
        assert np.linalg.norm(X.translation() - expected[:3, 3]) < 1e-3
        angle = (
            RotationMatrix(expected[:3, :3]).inverse().multiply(X.rotation()).ToAngleAxis().angle()
        )
        assert abs(angle) < 1e-3
    # The library's vectorised numpy FK agrees with the independent one.
    np.testing.assert_allclose(
        rm.wam_forward_kinematics(qs), np.stack([dh_flange_pose(q) for q in qs]), atol=1e-12
    )


def test_zero_configuration_geometry(system) -> None:
    _, plant, _, robot = system
    context = plant.CreateDefaultContext()
    # Straight up: the wrist centre is 0.346 + 0.55 + 0.30 above the mount face
    # and the hand frame 0.060 + 0.012 + 0.076 further.
    p_WF = robot.flange_frame.CalcPoseInWorld(context).translation()
    np.testing.assert_allclose(p_WF, [0, 0, 0.346 + 0.55 + 0.30 + 0.06], atol=1e-12)
    X_FH = robot.hand_frame.CalcPose(context, robot.flange_frame)
    np.testing.assert_allclose(
        X_FH.GetAsMatrix4(), RigidTransform([0, 0, 0.088]).GetAsMatrix4(), atol=1e-12
    )
    # Hand base 0.072 from the wrist centre, +90 deg about the flange axis.
    X_FB = robot.hand_base_frame.CalcPose(context, robot.flange_frame)
    np.testing.assert_allclose(X_FB.translation(), [0, 0, 0.012], atol=1e-12)
    np.testing.assert_allclose(
        RollPitchYaw(X_FB.rotation()).vector(), [0, 0, np.pi / 2], atol=1e-12
    )


def test_joint_limits_exactly_as_published(system) -> None:
    _, plant, _, robot = system
    for i, name in enumerate(rm.WAM_JOINT_NAMES):
        joint = plant.GetJointByName(name, robot.arm)
        assert joint.position_lower_limits()[0] == PUBLISHED_LOWER[i]
        assert joint.position_upper_limits()[0] == PUBLISHED_UPPER[i]
        assert joint.velocity_upper_limits()[0] == PUBLISHED_VELOCITY[i]
        assert joint.velocity_lower_limits()[0] == -PUBLISHED_VELOCITY[i]
    np.testing.assert_array_equal(rm.WAM_POSITION_LOWER, PUBLISHED_LOWER)
    np.testing.assert_array_equal(rm.WAM_POSITION_UPPER, PUBLISHED_UPPER)
    np.testing.assert_array_equal(rm.WAM_VELOCITY_LIMITS, PUBLISHED_VELOCITY)
    np.testing.assert_array_equal(plant.GetPositionLowerLimits()[:7], PUBLISHED_LOWER)
    expected_hand = {"spread": (0.0, np.pi), "proximal": (0.0, 2.443), "distal": (0.0, 0.838)}
    for name in rm.HAND_JOINT_NAMES:
        joint = plant.GetJointByName(name, robot.hand)
        lower, upper = expected_hand[name.split("_")[3]]
        assert joint.position_lower_limits()[0] == lower
        assert joint.position_upper_limits()[0] == pytest.approx(upper, abs=1e-14)


def test_arm_masses_coms_inertias_as_published(system) -> None:
    _, plant, _, robot = system
    assert plant.GetBodyByName("wam_base", robot.arm).default_mass() == PUBLISHED_BASE_MASS
    for i in range(7):
        body = plant.GetBodyByName(f"wam_link_{i + 1}", robot.arm)
        M_BBo_B = body.default_spatial_inertia()
        assert M_BBo_B.get_mass() == PUBLISHED_MASSES[i]
        np.testing.assert_allclose(M_BBo_B.get_com(), PUBLISHED_COMS[i], atol=1e-15)
        I_Bcm = M_BBo_B.Shift(M_BBo_B.get_com()).CalcRotationalInertia().CopyToFullMatrix3()
        np.testing.assert_allclose(I_Bcm, np.diag(PUBLISHED_INERTIAS[i]), atol=1e-12)
    np.testing.assert_array_equal(rm.WAM_LINK_MASSES, PUBLISHED_MASSES)


def test_hand_masses(system) -> None:
    _, plant, _, robot = system
    masses = {
        name: plant.GetBodyByName(name, robot.hand).default_mass() for name in rm.HAND_BODY_NAMES
    }
    assert masses == PUBLISHED_HAND_MASSES
    assert sum(masses.values()) == pytest.approx(1.2, abs=0.01)
    assert pytest.approx(sum(masses.values())) == rm.BH_TOTAL_MASS
    assert set(plant.GetBodyIndices(robot.hand)) == {
        plant.GetBodyByName(n, robot.hand).index() for n in rm.HAND_BODY_NAMES
    }


def tips_in_hand_frame(plant, context, robot) -> np.ndarray:
    X_WH = robot.hand_frame.CalcPoseInWorld(context)
    return np.array(
        [X_WH.inverse() @ f.CalcPoseInWorld(context).translation() for f in robot.tip_frames]
    )


def test_hand_frame_and_open_fingertips(system) -> None:
    _, plant, _, robot = system
    context = plant.CreateDefaultContext()
    rng = np.random.default_rng(3)
    plant.SetPositions(context, robot.arm, rng.uniform(PUBLISHED_LOWER, PUBLISHED_UPPER))
    rp.set_hand(plant, context, robot, spread=0.0, proximal=0.0)
    p_H = tips_in_hand_frame(plant, context, robot)
    radial = np.hypot(p_H[:, 0], p_H[:, 1])
    np.testing.assert_allclose(radial, 0.158, atol=0.003)
    # Fingers 1 and 2 on +x, finger 3 on -x, all in front of the palm face.
    assert p_H[0, 0] > 0.1 and p_H[1, 0] > 0.1 and p_H[2, 0] < -0.1
    assert np.all(p_H[:, 2] > 0)
    # y = z cross x: finger 2 on +y, finger 1 on -y, finger 3 on the x axis.
    assert p_H[1, 1] > 0 > p_H[0, 1]
    assert abs(p_H[2, 1]) < 1e-9
    assert p_H[0, 0] - p_H[2, 0] == pytest.approx(0.32, abs=0.01)
    # H's z axis is the palm axis, its origin on the knuckle plane.
    X_BH = robot.hand_frame.CalcPose(context, robot.hand_base_frame)
    np.testing.assert_allclose(X_BH.translation(), [0, 0, 0.076], atol=1e-12)
    np.testing.assert_allclose(X_BH.rotation().matrix()[:, 2], [0, 0, 1], atol=1e-12)
    # The palm cylinder is centred on H's z axis, below the palm face.
    inspector = system[2].model_inspector()
    palm = plant.GetBodyByName(rm.PALM_BODY_NAME, robot.hand)
    (palm_collision,) = [
        g
        for g in plant.GetCollisionGeometriesForBody(palm)
        if inspector.GetName(g).endswith("bh_palm_collision")
    ]
    X_BG = inspector.GetPoseInFrame(palm_collision)
    X_HG = X_BH.inverse() @ X_BG
    np.testing.assert_allclose(X_HG.translation()[:2], [0, 0], atol=1e-12)
    assert X_HG.translation()[2] < 0
    shape = inspector.GetShape(palm_collision)
    assert shape.radius() == pytest.approx(0.0445)


@pytest.mark.parametrize(("proximal", "span"), [(0.5, 0.24), (1.0, 0.13)])
def test_finger_span_when_flexed(system, proximal: float, span: float) -> None:
    _, plant, _, robot = system
    context = plant.CreateDefaultContext()
    rp.set_hand(plant, context, robot, 0.0, proximal)
    p_H = tips_in_hand_frame(plant, context, robot)
    assert p_H[0, 0] - p_H[2, 0] == pytest.approx(span, abs=0.01)


def test_spread_is_mirrored(system) -> None:
    _, plant, _, robot = system
    context = plant.CreateDefaultContext()
    rng = np.random.default_rng(5)
    for spread, flex in zip(rng.uniform(0, np.pi, 10), rng.uniform(0, 2.4, 10), strict=True):
        rp.set_hand(plant, context, robot, spread, flex)
        p1, p2, _ = tips_in_hand_frame(plant, context, robot)
        np.testing.assert_allclose(p2, p1 * [1, -1, 1], atol=1e-12)
    # At pi/2 (T shape) fingers 1/2 point along -y/+y; at pi they sit beside finger 3.
    rp.set_hand(plant, context, robot, np.pi / 2, 0.0)
    p1, p2, _ = tips_in_hand_frame(plant, context, robot)
    assert p2[1] > 0.15 and p1[1] < -0.15
    rp.set_hand(plant, context, robot, np.pi, 0.0)
    p1, p2, p3 = tips_in_hand_frame(plant, context, robot)
    assert p1[0] < -0.15 and p2[0] < -0.15 and p3[0] < -0.15


def test_hand_positions_and_set_hand(system) -> None:
    _, plant, _, robot = system
    assert pytest.approx(1 / 3) == rm.DISTAL_COUPLING_RATIO
    positions = rm.hand_positions(0.7, [0.3, 0.6, 2.443])
    assert set(positions) == set(rm.HAND_JOINT_NAMES)
    assert positions["bh_finger_1_spread_joint"] == positions["bh_finger_2_spread_joint"] == 0.7
    assert positions["bh_finger_2_proximal_joint"] == 0.6
    assert positions["bh_finger_3_distal_joint"] == pytest.approx(2.443 / 3)
    assert positions["bh_finger_3_distal_joint"] <= 0.838
    assert rm.hand_positions(0.0, 1.2)["bh_finger_2_distal_joint"] == pytest.approx(0.4)
    context = plant.CreateDefaultContext()
    rp.set_hand(plant, context, robot, 0.7, [0.3, 0.6, 2.443])
    for name, value in positions.items():
        assert plant.GetJointByName(name, robot.hand).get_angle(context) == value
    for spread, proximal in [
        (-0.1, 0.0),
        (3.2, 0.0),
        (0.0, 2.5),
        (0.0, [0.1, 0.2]),
        (math.nan, 0.0),
    ]:
        with pytest.raises(InputError):
            rm.hand_positions(spread, proximal)


def test_couplers_declared_with_published_ratio() -> None:
    root = ElementTree.parse(MODELS_DIR / "bh280" / "bh280.sdf").getroot()
    mimics = {
        joint.get("name"): (m.get("joint"), float(m.get("multiplier")), float(m.get("offset")))
        for joint in root.iter("joint")
        for m in joint.findall("{http://drake.mit.edu}mimic")
    }
    expected = {
        f"bh_finger_{k}_distal_joint": (f"bh_finger_{k}_proximal_joint", 1 / 3, 0.0)
        for k in (1, 2, 3)
    }
    expected["bh_finger_2_spread_joint"] = ("bh_finger_1_spread_joint", 1.0, 0.0)
    assert mimics.keys() == expected.keys()
    for name, (leader, ratio, offset) in expected.items():
        assert mimics[name][0] == leader
        assert mimics[name][1:] == pytest.approx((ratio, offset), abs=1e-12)


def test_coupler_drives_distal_and_mirrored_spread() -> None:
    """Simulated briefly, the couplers move the unactuated joints."""
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlantSceneGraph(builder, 1e-3)
    parser = rp.make_parser(plant)
    (hand,) = parser.AddModels(url=rm.BH_URL)
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName(rm.PALM_BODY_NAME, hand))
    plant.mutable_gravity_field().set_gravity_vector([0, 0, 0])
    plant.Finalize()
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    plant_context = plant.GetMyMutableContextFromRoot(context)
    for name, value in rm.hand_positions(0.3, 0.3).items():
        plant.GetJointByName(name, hand).set_angle(plant_context, value)
    # Torque on the independent joints only.
    u = np.zeros(plant.num_actuated_dofs())
    for index in plant.GetJointActuatorIndices(hand):
        actuator = plant.get_joint_actuator(index)
        assert actuator.joint().name() in rm.HAND_ACTUATED_JOINT_NAMES
        u[actuator.input_start()] = 0.2
    plant.get_actuation_input_port().FixValue(plant_context, u)
    simulator = Simulator(diagram, context)
    simulator.AdvanceTo(0.05)
    q = {
        name: plant.GetJointByName(name, hand).get_angle(plant_context)
        for name in rm.HAND_JOINT_NAMES
    }
    assert q["bh_finger_1_spread_joint"] > 0.35  # started at 0.3
    assert q["bh_finger_2_spread_joint"] == pytest.approx(q["bh_finger_1_spread_joint"], abs=1e-3)
    for k in (1, 2, 3):
        proximal = q[f"bh_finger_{k}_proximal_joint"]
        assert proximal > 0.5  # started at 0.3
        assert q[f"bh_finger_{k}_distal_joint"] == pytest.approx(proximal / 3, abs=1e-3)


def geometry_names(plant, scene_graph, instance, role: Role) -> dict[str, str]:
    """Geometry name (unscoped) -> body name, for one model instance and role."""
    inspector = scene_graph.model_inspector()
    out = {}
    for body_index in plant.GetBodyIndices(instance):
        body = plant.get_body(body_index)
        frame_id = plant.GetBodyFrameIdOrThrow(body_index)
        for g in inspector.GetGeometries(frame_id, role):
            out[inspector.GetName(g).split("::")[-1]] = body.name()
    return out


def test_geometry_roles_and_names(system) -> None:
    _, plant, scene_graph, robot = system
    pattern = re.compile(r"bh_(palm|finger_[123]_(knuckle|proximal|distal))_collision")
    hand_collisions = geometry_names(plant, scene_graph, robot.hand, Role.kProximity)
    hand_visuals = geometry_names(plant, scene_graph, robot.hand, Role.kIllustration)
    assert all(pattern.fullmatch(name) for name in hand_collisions), hand_collisions
    # Every hand body can be touched and seen; finger 3's knuckle is on the palm.
    assert set(hand_collisions.values()) == set(rm.HAND_BODY_NAMES)
    assert hand_collisions["bh_finger_3_knuckle_collision"] == rm.PALM_BODY_NAME
    for name, body in hand_collisions.items():
        assert name.startswith(body) or body == rm.PALM_BODY_NAME
        assert hand_visuals[name.replace("_collision", "_visual")] == body
    # The classifier later code uses for footprints and contact sensors.
    inspector = scene_graph.model_inspector()
    parts = {}
    for g in inspector.GetAllGeometryIds(Role.kProximity):
        part = rm.hand_collision_part(inspector.GetName(g))
        body = plant.GetBodyFromFrameId(inspector.GetFrameId(g))
        assert (part is not None) == (body.model_instance() == robot.hand)
        if part is not None:
            parts[part] = body.name()
    expected = {(0, "palm"): "bh_palm", (3, "knuckle"): "bh_palm"}
    for k in (1, 2, 3):
        for link in ("knuckle", "proximal", "distal"):
            expected.setdefault((k, link), f"bh_finger_{k}_{link}")
    assert parts == expected
    assert rm.hand_collision_part("bh280::bh_palm_visual") is None
    assert rm.hand_collision_part("left::bh280::bh_finger_2_distal_collision") == (2, "distal")
    arm_collisions = geometry_names(plant, scene_graph, robot.arm, Role.kProximity)
    arm_visuals = geometry_names(plant, scene_graph, robot.arm, Role.kIllustration)
    assert set(arm_collisions.values()) == set(rm.WAM_LINK_NAMES)
    assert {n.replace("_collision", "_visual") for n in arm_collisions} == set(arm_visuals)


def test_upper_arm_and_forearm_diameters(system) -> None:
    _, plant, scene_graph, robot = system
    inspector = scene_graph.model_inspector()
    for body_name, diameter in [("wam_link_3", 0.09), ("wam_link_4", 0.06)]:
        body = plant.GetBodyByName(body_name, robot.arm)
        radii = [
            inspector.GetShape(g).radius()
            for g in plant.GetCollisionGeometriesForBody(body)
            if type(inspector.GetShape(g)).__name__ == "Capsule"
        ]
        assert radii == [pytest.approx(diameter / 2)]


def test_no_self_collision_at_home(system) -> None:
    diagram, plant, scene_graph, robot = system
    context = diagram.CreateDefaultContext()
    plant_context = plant.GetMyMutableContextFromRoot(context)
    for spread in (0.0, np.pi / 2):
        rp.set_hand(plant, plant_context, robot, spread, 0.0)
        query = scene_graph.get_query_output_port().Eval(scene_graph.GetMyContextFromRoot(context))
        assert query.ComputePointPairPenetration() == []


def test_two_prefixed_robots() -> None:
    X_WL = RigidTransform([0.0, 0.2, 0.0])
    X_WR = RigidTransform([0.0, -0.2, 0.0])
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlantSceneGraph(builder, 1e-3)
    left = rp.add_wam_bh280(plant, X_WL, "left")
    right = rp.add_wam_bh280(plant, X_WR, "right")
    plant.Finalize()
    assert plant.GetModelInstanceName(left.arm) == "left::wam7"
    assert plant.GetModelInstanceName(right.hand) == "right::bh280"
    assert plant.num_constraints() == 8
    context = plant.CreateDefaultContext()
    p_WL = left.hand_frame.CalcPoseInWorld(context).translation()
    p_WR = right.hand_frame.CalcPoseInWorld(context).translation()
    np.testing.assert_allclose(p_WL - p_WR, [0, 0.4, 0], atol=1e-12)
