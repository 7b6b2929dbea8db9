"""The plan-to-trajectory stage: segments, timing rules, preshape changes, the approach from above."""

import numpy as np
import pytest

from drake_push import DIAGRAMS_DIR
from drake_push.core.errors import InputError
from drake_push.core.robot_facts import PUSH_PRESHAPE, WAM_HOME, Preshape
from drake_push.plant.kinematics import PathResult, RobotPlanningModel, push_hand_pose
from drake_push.plant.motion import Approach, Motion, approach_from_above, joint_line, plan_motion
from drake_push.scenario.resolve import load_world

CLOSED = Preshape(PUSH_PRESHAPE.spread, 1.2)


@pytest.fixture(scope="module")
def model():
    return RobotPlanningModel(load_world(DIAGRAMS_DIR / "table_push.yaml"), PUSH_PRESHAPE)


def test_timing_rules_are_start_plus_offsets():
    q0, q1 = np.zeros(7), np.full(7, 0.3)
    motion = Motion.start(q0, PUSH_PRESHAPE)
    motion.joints(joint_line(q0, q1, 0.1)[1:], duration=2.0, label="transfer")
    assert motion.times == pytest.approx([0.0, 2 / 3, 4 / 3, 2.0])
    assert motion.times[-1] == 2.0  # the segment ends exactly at its duration
    motion.joints(np.array([q1, q0]), distance=0.2, speed=0.1, label="line")
    assert motion.times[-2:] == [2.0 + 1.0, 2.0 + 2.0]
    motion.joints(np.array([q1]), times=[0.5])
    assert motion.t_end == 4.5
    motion.hold(0.8, CLOSED, label="close").hold(0.7)
    assert motion.t_end == pytest.approx(6.0)
    assert motion.preshapes[-2:] == [CLOSED, CLOSED] and motion.preshapes[-3] == PUSH_PRESHAPE
    assert motion.labels[1] == "transfer" and motion.labels[-2] == "close"
    assert len(motion.times) == len(motion.q_arm) == len(motion.preshapes) == len(motion.labels)


def test_one_timing_rule_per_segment():
    motion = Motion.start(np.zeros(7), PUSH_PRESHAPE)
    with pytest.raises(InputError, match="one timing rule"):
        motion.joints(np.ones((2, 7)))
    with pytest.raises(InputError, match="one timing rule"):
        motion.joints(np.ones((2, 7)), duration=1.0, times=[0.5, 1.0])
    with pytest.raises(InputError, match="times"):
        motion.joints(np.ones((2, 7)), times=[0.5, 0.0])
    assert motion.joints(np.zeros((0, 7)), duration=1.0).times == [0.0]  # nothing to add


def test_hand_closing_is_a_change_of_preshape(model):
    q = np.full(7, 0.1)
    motion = Motion.start(q, PUSH_PRESHAPE).hold(1.0, CLOSED)
    traj = motion.trajectory(model.plant, model.robot)
    n_arm = model.plant.num_positions(model.robot.arm)
    start, mid, end = (traj.value(t).ravel() for t in (0.0, 0.5, 1.0))
    np.testing.assert_allclose(mid[:n_arm], q)  # the arm holds still while the hand closes
    np.testing.assert_allclose(mid[n_arm:], 0.5 * (start[n_arm:] + end[n_arm:]))
    assert not np.allclose(start[n_arm:], end[n_arm:])
    assert traj.rows() == n_arm + model.plant.num_positions(model.robot.hand)


def test_hand_line_is_ik_at_speed(model):
    X = push_hand_pose([0.62, 0.02, 0.79], 0.0)
    seed = model.solve_ik(X, WAM_HOME)
    assert seed.success
    motion = Motion.start(seed.q, PUSH_PRESHAPE)
    path = motion.hand_line(model, X, [1.0, 0.0, 0.0], 0.05, speed=0.1, step=0.01, label="push")
    assert path.success and len(motion.times) == len(path.q)
    assert motion.t_end == pytest.approx(0.5)
    np.testing.assert_allclose(model.hand_pose(motion.q_end).translation(), [0.67, 0.02, 0.79], atol=2e-3)


def test_approach_from_above_ends_at_the_first_waypoint(model):
    X = push_hand_pose([0.665, 0.02, 0.79], 0.0)  # the start of table_push.yaml's push
    first = model.straight_path(X, [1.0, 0.0, 0.0], 0.0)
    assert first.success
    q0 = first.q[0]
    approach = approach_from_above(model, WAM_HOME, X, q0, lifts=(0.15,), step=0.02,
                                   transfer_step=0.05, check=True)
    assert approach.success, approach.reason
    np.testing.assert_array_equal(approach.transfer[0], WAM_HOME)
    np.testing.assert_array_equal(approach.descent[-1], q0)
    assert np.max(np.abs(np.diff(approach.transfer, axis=0))) <= 0.05 + 1e-12
    top = model.hand_pose(approach.descent[0]).translation()
    np.testing.assert_allclose(top, X.translation() + np.array([0, 0, 0.15]), atol=2e-3)
    # evenly over one duration, or the transfer and then the descent
    one = plan_motion(approach, PUSH_PRESHAPE, 2.0)
    assert one.t_end == 2.0 and len(one.times) == len(approach.transfer) + len(approach.descent) - 1
    two = plan_motion(approach, PUSH_PRESHAPE, 2.0, 1.0)
    assert two.times[len(approach.transfer) - 1] == 2.0 and two.t_end == 3.0
    np.testing.assert_array_equal(two.q_end, q0)


def test_approach_falls_back_to_a_joint_move():
    class NoDescent:  # a model whose straight paths all fail
        def straight_path(self, *args, **kwargs):
            return PathResult(False, np.zeros((0, 7)), [], "unreachable", 0)

    q = np.full(7, 0.2)
    failed = approach_from_above(NoDescent(), WAM_HOME, push_hand_pose([0.6, 0, 0.85], 0.0), q)
    assert not failed.success and "approach from above: unreachable" in failed.reason
    plain = approach_from_above(NoDescent(), WAM_HOME, push_hand_pose([0.6, 0, 0.85], 0.0), q,
                                fallback=True)
    assert plain.success and plain.lift == 0.0 and len(plain.transfer) == 2
    motion = plan_motion(plain, PUSH_PRESHAPE, 2.0, 1.0)
    assert motion.times == [0.0, 3.0]  # the joint move takes the descent's time too
    assert isinstance(plain, Approach)


def test_a_descent_ending_on_another_posture_is_planned_upwards_from_the_plan():
    """A path down whose bottom is another arm posture than the plan's first configuration (a
    wrist turned over: joining it would swing the arm in one step) is replaced by the path up
    from that configuration; where neither joins, a lower lift is tried."""
    q = np.full(7, 0.2)
    flipped = q + np.array([0, 0, 0, 0, 3.0, 3.0, 0])

    class Model:  # down: ends flipped; up: starts at q, unless ``up_ok`` is False
        def __init__(self, up_ok: bool) -> None:
            self.up_ok, self.calls = up_ok, []

        def straight_path(self, X, direction, distance, **kwargs):
            self.calls.append((float(direction[2]), distance))
            path = np.linspace(q, q + 0.1, 4)  # up: from the plan's configuration
            if direction[2] < 0:  # down: every step small, the last one on the other posture
                return PathResult(True, np.linspace(flipped + 0.1, flipped, 4), [])
            if not self.up_ok and distance > 0.06:
                return PathResult(False, path[:1], [], "joint jump", 1)
            return PathResult(True, path, [])

    X = push_hand_pose([0.6, 0, 0.85], 0.0)
    up = Model(True)
    approach = approach_from_above(up, WAM_HOME, X, q, lifts=(0.15, 0.05), max_joint_step=0.3)
    assert approach.success and approach.lift == 0.15 and up.calls == [(-1.0, 0.15), (1.0, 0.15)]
    np.testing.assert_array_equal(approach.descent[-1], q)
    assert np.max(np.abs(np.diff(approach.descent, axis=0))) <= 0.3  # no jump at the bottom
    np.testing.assert_allclose(approach.descent[0], q + 0.1)  # the top of the path up
    low = Model(False)
    approach = approach_from_above(low, WAM_HOME, X, q, lifts=(0.15, 0.05), max_joint_step=0.3)
    assert approach.success and approach.lift == 0.05
    none = approach_from_above(Model(False), WAM_HOME, X, q, lifts=(0.15,), max_joint_step=0.3)
    assert not none.success and "another arm posture" in none.reason
