"""Joint trajectories of the whole robot (arm and hand) for the plan sources."""

from collections.abc import Sequence

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.trajectories import PiecewisePolynomial

from drake_push.core.errors import InputError
from drake_push.core.robot_facts import HAND_PROXIMAL_JOINT_NAMES, HAND_SPREAD_JOINT_NAMES, Preshape
from drake_push.plant.robot import WamBh280, set_hand


def robot_trajectory(
    plant: MultibodyPlant,
    robot: WamBh280,
    times: Sequence[float],
    q_arm: np.ndarray,
    preshapes: Sequence[Preshape],
) -> PiecewisePolynomial:
    """A first-order-hold trajectory of the robot's positions ``[arm, hand]`` (plant order),
    e.g. for a :class:`pydrake.systems.primitives.TrajectorySource` feeding the
    station's ``robot_positions`` input. Hand closing is a change of preshape."""
    times = np.asarray(times, dtype=float)
    q_arm = np.asarray(q_arm, dtype=float)
    if len(times) != len(q_arm) or len(times) != len(preshapes):
        raise InputError("robot_trajectory: times, q_arm and preshapes need the same length")
    if np.any(np.diff(times) <= 0):
        raise InputError("robot_trajectory: times must increase")
    context = plant.CreateDefaultContext()
    columns = []
    for q, pre in zip(q_arm, preshapes, strict=True):
        set_hand(plant, context, robot, pre.spread, pre.proximal)
        columns.append(np.concatenate([q, plant.GetPositions(context, robot.hand)]))
    if len(times) == 1:
        return PiecewisePolynomial(np.array(columns[0]).reshape(-1, 1))
    return PiecewisePolynomial.FirstOrderHold(times, np.array(columns).T)


def desired_state_selector(plant: MultibodyPlant, instance, offset: int, n_total: int) -> np.ndarray:
    """Matrix taking [q; v] of the robot vector (``n_total`` positions, this instance's
    starting at ``offset``) to the instance's desired state [q_act; v_act] in actuator order."""
    actuators = sorted(plant.GetJointActuatorIndices(instance), key=int)
    start = min(plant.get_joint(j).position_start() for j in plant.GetJointIndices(instance)
                if plant.get_joint(j).num_positions() > 0)
    rows = len(actuators)
    S = np.zeros((2 * rows, 2 * n_total))
    for r, a in enumerate(actuators):
        joint = plant.get_joint_actuator(a).joint()
        k = offset + joint.position_start() - start
        S[r, k] = 1.0
        S[rows + r, n_total + k] = 1.0
    return S


def preshape_selector(plant: MultibodyPlant, robot: WamBh280, offset: int, n_total: int) -> np.ndarray:
    """Matrix (2, ``n_total``) taking the robot vector (``n_total`` positions, the hand's starting at
    ``offset``, plant order) to the hand's preshape: spread, then proximal flex (rad) of finger 1
    (what :class:`~drake_push.systems.rearrangement_source.RearrangedObjects` takes)."""
    start = min(plant.get_joint(j).position_start() for j in plant.GetJointIndices(robot.hand)
                if plant.get_joint(j).num_positions() > 0)
    S = np.zeros((2, n_total))
    for row, name in enumerate((HAND_SPREAD_JOINT_NAMES[0], HAND_PROXIMAL_JOINT_NAMES[0])):
        S[row, offset + plant.GetJointByName(name, robot.hand).position_start() - start] = 1.0
    return S
