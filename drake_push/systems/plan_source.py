"""A plan source: the WAM joint trajectory of a grasp plan and the hand's closing."""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector, Context, LeafSystem
from pydrake.trajectories import PiecewisePolynomial

from drake_push.core.errors import InputError
from drake_push.core.robot_facts import hand_positions


class GraspPlanSource(LeafSystem):
    """Plays a grasp plan: arm joint positions along a trajectory, then the hand closes.

    .. pydrake_system::

        name: GraspPlanSource
        output_ports:
        - robot_positions
        - arm_positions
        - hand_closure

    ``arm_trajectory``: a PiecewisePolynomial of the 7 WAM joint positions (rad)
    over time (s). The hand holds ``preshape`` (spread, proximal in rad) until
    ``close_start``, then its proximal flex moves linearly to ``closed_proximal``
    by ``close_end`` (the fingers wrap the object; the distal joints follow by
    their 1/3 coupling).

    Output ``robot_positions``: arm then hand joint positions in the plant's
    order (what the kinematic station's ``robot_positions`` input takes), rad.
    Output ``arm_positions``: the 7 arm joint positions, rad. Output
    ``hand_closure``: 0 while the hand holds its preshape, rising to 1 when closed.
    """

    def __init__(self, plant, robot, arm_trajectory: PiecewisePolynomial, preshape, close_start: float,
                 close_end: float, closed_proximal: float) -> None:
        super().__init__()
        if arm_trajectory.rows() != 7 or arm_trajectory.cols() != 1:
            raise InputError("GraspPlanSource: the arm trajectory must be 7 x 1")
        if not close_end > close_start:
            raise InputError("GraspPlanSource: close_end must be after close_start")
        self._traj = arm_trajectory
        self._spread, self._open, self._closed = preshape.spread, preshape.proximal, closed_proximal
        self._t0, self._t1 = close_start, close_end
        hand = robot.hand
        self._plant, self._hand = plant, hand
        self._scratch = plant.CreateDefaultContext()
        self._joints = {name: plant.GetJointByName(name, hand)
                        for name in hand_positions(preshape.spread, preshape.proximal)}
        self._n_hand = plant.num_positions(hand)
        self.DeclareVectorOutputPort("robot_positions", 7 + self._n_hand, self._calc_robot)
        self.DeclareVectorOutputPort("arm_positions", 7, self._calc_arm)
        self.DeclareVectorOutputPort("hand_closure", 1, self._calc_closure)

    def closure(self, t: float) -> float:
        return float(np.clip((t - self._t0) / (self._t1 - self._t0), 0.0, 1.0))

    def hand_q(self, t: float) -> np.ndarray:
        proximal = self._open + self.closure(t) * (self._closed - self._open)
        for name, q in hand_positions(self._spread, proximal).items():
            self._joints[name].set_angle(self._scratch, q)
        return self._plant.GetPositions(self._scratch, self._hand)

    def _calc_robot(self, context: Context, output: BasicVector) -> None:
        t = context.get_time()
        output.SetFromVector(np.concatenate([self._traj.value(t).ravel(), self.hand_q(t)]))

    def _calc_arm(self, context: Context, output: BasicVector) -> None:
        output.SetFromVector(self._traj.value(context.get_time()).ravel())

    def _calc_closure(self, context: Context, output: BasicVector) -> None:
        output.SetFromVector([self.closure(context.get_time())])


class PlanarPoseSource(LeafSystem):
    """Stacked planar object poses along a trajectory (e.g. a predicted push).

    .. pydrake_system::

        name: PlanarPoseSource
        output_ports:
        - object_poses

    ``trajectory``: a PiecewisePolynomial of (x, y, theta) per object, stacked
    (m, m, rad), held at its end values after its end time.
    Output ``object_poses``: the stacked poses at the current time.
    """

    def __init__(self, trajectory: PiecewisePolynomial) -> None:
        super().__init__()
        self._traj = trajectory
        self.DeclareVectorOutputPort("object_poses", trajectory.rows(), self._calc)

    def _calc(self, context: Context, output: BasicVector) -> None:
        t = min(max(context.get_time(), self._traj.start_time()), self._traj.end_time())
        output.SetFromVector(self._traj.value(t).ravel())
