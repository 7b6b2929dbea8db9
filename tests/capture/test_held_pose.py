"""Where closing the BarrettHand leaves a grasped object (capture/grasp.py ``held_poses``),
checked against Drake's contact simulation: the hand, palm vertical at the grasp height, moves
straight in past an upright object on the table, closes as PickUp commands it
(``closed_preshape``: GRIP_SQUEEZE past the object's width) and lifts it."""

from __future__ import annotations

import dataclasses as dc

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from drake_push import DIAGRAMS_DIR
from drake_push.capture.grasp import held_in_world
from drake_push.core import se2
from drake_push.core.robot_facts import WAM_HOME, Preshape
from drake_push.planning.rearrangement.action import ActionPlan, RearrangementPlan, Segment
from drake_push.planning.rearrangement.grasp import GRIP_SQUEEZE
from drake_push.planning.rearrangement.playback import rearrangement_motion
from drake_push.plant.hand import preshape_for_aperture
from drake_push.plant.kinematics import RobotPlanningModel, push_hand_pose
from drake_push.plant.robot import set_hand
from drake_push.scenario.resolve import build_world, load_world
from drake_push.station import add_station, connect_robot_trajectory

#: Palm centre above the object's base (m), the hand's end on the table (x, y in W), its travel in.
HEIGHT, END, TRAVEL = 0.06, (0.76, 0.0), 0.12
FAST = dict(joint_speed=2.0, hand_speed=0.3, push_speed=0.1, grip_s=1.0)


def _world(type_name: str):
    w = load_world(DIAGRAMS_DIR / "table_push.yaml")
    obj = dc.replace(w.scenario.objects[0], name="o", type=type_name)
    return build_world(dc.replace(w.scenario, objects=[obj], camera=None), "held.yaml")


def _closed(otype) -> Preshape:
    touch = preshape_for_aperture(max(2 * float(otype.footprint().bounding_radius), 0.06), 0.0)
    return Preshape(0.0, touch.proximal + GRIP_SQUEEZE)


def _simulate(type_name: str, proximal: float, X_hO: np.ndarray) -> np.ndarray:
    """The object's planar pose in h (x_h depth, y_h lateral, yaw) after the close and a lift."""
    world = _world(type_name)
    o = world.object("o")
    opened, closed = Preshape(0.0, proximal), _closed(o.type)
    model = RobotPlanningModel(world, opened, include_objects=False)
    z = o.z + HEIGHT
    qs, seed = [], WAM_HOME
    for x, dz in [(END[0] - TRAVEL, 0.1), *[(x, 0.0) for x in np.linspace(END[0] - TRAVEL, END[0], 6)],
                  (END[0], 0.08)]:
        r = model.solve_ik(push_hand_pose([x, END[1], z + dz], 0.0), q_seed=seed)
        assert r.success, r.reason
        qs.append(r.q)
        seed = r.q
    goto = ActionPlan(success=True, action="goto", segments=[
        Segment(np.vstack([WAM_HOME, qs[0]]), opened, "transit"),
        Segment(np.vstack(qs[:2]), opened, "approach")])
    grasp = ActionPlan(success=True, action="push_grasp", object="o", in_hand=True, segments=[
        Segment(np.vstack(qs[1:-1]), opened, "approach"), Segment(qs[-2][None], closed, "close", held="o"),
        Segment(np.vstack(qs[-2:]), closed, "lift", held="o")])
    plan = RearrangementPlan(success=True, planner="pushing", goal_object="o", steps=[goto, grasp],
                             moved=["o"])
    motion, _ = rearrangement_motion(plan, hand_pose=model.hand_pose, **FAST)
    motion.hold(0.5, label="hold")
    builder = DiagramBuilder()
    station = add_station(builder, world, None, mode="physics")
    plant, robot = station.plant, station.robot
    connect_robot_trajectory(builder, station, motion.trajectory(plant, robot))
    simulator = Simulator(builder.Build())
    pc = plant.GetMyMutableContextFromRoot(simulator.get_mutable_context())
    plant.SetPositions(pc, robot.arm, motion.q_arm[0])
    set_hand(plant, pc, robot, opened.spread, opened.proximal)
    X_Wh = np.array([END[0], END[1], 0.0])  # the hand at the end of its way in, pushing along +x
    plant.SetFreeBodyPose(pc, plant.GetBodyByName("o"), se2.to_transform(se2.compose(X_Wh, X_hO), o.z))
    simulator.AdvanceTo(motion.t_end)
    X_WO = plant.GetBodyByName("o").EvalPoseInWorld(pc)
    assert X_WO.translation()[2] - o.z > 0.05, "the object was not lifted"
    X_WH = robot.hand_frame.CalcPoseInWorld(pc)
    p_HO = X_WH.inverse() @ X_WO.translation()
    R = X_WO.rotation().matrix()
    return np.array([p_HO[2], p_HO[0], float(np.arctan2(R[1, 0], R[0, 0]))])  # H's z is h's x, H's x h's y


def _model(type_name: str, X_hO: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(drawn, other end) in h: the hand at the planar origin."""
    otype = _world(type_name).object("o").type
    drawn, other = held_in_world(otype, np.zeros(3), X_hO[None], _closed(otype),
                                 (-HEIGHT, otype.height - HEIGHT))
    return drawn[0], other[0]


@pytest.mark.parametrize("type_name, proximal, X_hO", [
    ("salt_shaker", 0.8, [0.065, 0.036, 0.0]),   # random scene 12's PickUp: drawn 44 mm in Drake
    ("soda_can", 0.5, [0.062, -0.03, 0.0]),
    ("juice_bottle", 0.5, [0.074, 0.03, 0.0]),
    ("poptart_box", 0.5, [0.063, 0.03, 0.1]),
])
def test_the_close_draws_the_object_against_the_palm_and_centres_it(type_name, proximal, X_hO):
    X_hO = np.asarray(X_hO, dtype=float)
    sim = _simulate(type_name, proximal, X_hO)
    drawn, _ = _model(type_name, X_hO)
    assert abs(sim[0] - drawn[0]) < 0.008, (sim, drawn)      # depth: against the palm
    assert abs(sim[1] - drawn[1]) < 0.012, (sim, drawn)      # lateral: centred, up to the friction
    assert np.hypot(*(sim[:2] - X_hO[:2])) > 0.02            # where the push left it is not the hold


def test_a_flat_face_across_the_hand_may_stop_short_of_the_palm():
    """A battery pack, its 5 cm face across the hand, jams on the proximal links 18 mm short of
    the palm: outside the drawn pose, within the extremes' span."""
    X_hO = np.array([0.059, 0.0, 0.0])
    sim = _simulate("battery_pack", 0.5, X_hO)
    drawn, other = _model("battery_pack", X_hO)
    assert sim[0] - drawn[0] > 0.01
    assert drawn[0] - 0.003 <= sim[0] <= other[0] + 0.003
