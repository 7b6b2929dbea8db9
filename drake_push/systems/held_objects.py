"""Objects that ride along with the hand while grasped (kinematic pick-and-place).

Two small systems for the kinematic station:

* :class:`HeldObjects` keeps every object's 3-D pose X_WO. While the
  ``grasped`` input names an object, that object follows the hand rigidly
  (X_WO = X_WH X_HO, with X_HO frozen when the grasp starts); when the grasp
  ends the object stays where the hand left it. It outputs the planar poses the
  station's ``object_poses`` input takes, and the full poses.
* :class:`ObjectPositionsOverride` writes those full poses into the plant's
  generalized positions. The station's ``object_poses`` input is planar, with
  every object at its start support's height, which cannot show an object
  lifted or set down on another surface; this system sits between the station's
  position assembler and the geometry poses to show it.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from pydrake.common.eigen_geometry import Quaternion
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import BasicVector, Context, DiscreteValues, LeafSystem

from drake_push.core.errors import InputError

#: Value of the ``grasped`` input when the hand holds nothing.
NOTHING = -1


def pose_to_vector(X: RigidTransform) -> np.ndarray:
    """[qw, qx, qy, qz, x, y, z]: the layout of a free body's generalized positions."""
    return np.concatenate([X.rotation().ToQuaternion().wxyz(), X.translation()])


def vector_to_pose(v: np.ndarray) -> RigidTransform:
    """The inverse of :func:`pose_to_vector` (the quaternion normalised)."""
    q = np.asarray(v[:4], dtype=float)
    return RigidTransform(Quaternion(q / np.linalg.norm(q)), v[4:7])


def planar_poses(vectors: np.ndarray) -> np.ndarray:
    """(n, 3) planar poses (x, y, yaw) of free-body position vectors (n, 7)."""
    out = np.zeros((len(vectors), 3))
    for i, v in enumerate(vectors):
        X = vector_to_pose(v)
        out[i] = (*X.translation()[:2], RollPitchYaw(X.rotation()).yaw_angle())
    return out


class HeldObjects(LeafSystem):
    """Object poses for a kinematic diagram in which the hand picks objects up.

    .. pydrake_system::

        name: HeldObjects
        input_ports:
        - robot_positions
        - grasped
        output_ports:
        - object_poses
        - object_positions

    Input ``robot_positions`` (rad): the robot's positions, arm then hand, as the
    station's ``robot_positions`` input takes them; the hand pose X_WH comes
    from them by forward kinematics of ``plant``. Input ``grasped`` (size 1):
    the index (in ``object_names``) of the object in the hand, or -1.

    State (discrete, updated every ``period`` s and on forced updates): per object [qw, qx, qy, qz,
    x, y, z] of X_WO (7 N), then X_HO of the held object (7) and the held
    index (1). An update that sees ``grasped`` change releases the old object
    where the hand is now and grasps the new one where it stands, so a grasp
    should start and end while the hand is still.

    Output ``object_poses`` (3 N): x, y (m) and yaw (rad) of each O in W, for the
    station's ``object_poses`` input. Output ``object_positions`` (7 N): X_WO in
    the plant's free-body position layout (quaternion then metres), the held
    object at the current hand pose.
    """

    def __init__(self, plant: MultibodyPlant, robot, object_names: Sequence[str],
                 X_WO_initial: Sequence[RigidTransform], period: float = 0.01) -> None:
        super().__init__()
        if len(object_names) != len(X_WO_initial):
            raise InputError("HeldObjects: one initial pose per object")
        if not period > 0:
            raise InputError(f"HeldObjects: period must be > 0, got {period}")
        self._plant = plant
        self._robot = robot
        self._n = len(object_names)
        self._n_robot = plant.num_positions(robot.arm) + plant.num_positions(robot.hand)
        self._scratch = plant.CreateDefaultContext()
        initial = np.concatenate([*(pose_to_vector(X) for X in X_WO_initial),
                                  pose_to_vector(RigidTransform()), [NOTHING]])
        self._state = self.DeclareDiscreteState(initial)
        self.DeclareVectorInputPort("robot_positions", self._n_robot)
        self.DeclareVectorInputPort("grasped", 1)
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)
        self.DeclareForcedDiscreteUpdateEvent(self._update)
        self.DeclareVectorOutputPort("object_poses", 3 * self._n, self._calc_planar)
        self.DeclareVectorOutputPort("object_positions", 7 * self._n, self._calc_positions)

    def _X_WH(self, context: Context) -> RigidTransform:
        q = self.get_input_port(0).Eval(context)
        n_arm = self._plant.num_positions(self._robot.arm)
        self._plant.SetPositions(self._scratch, self._robot.arm, q[:n_arm])
        self._plant.SetPositions(self._scratch, self._robot.hand, q[n_arm:])
        return self._robot.hand_frame.CalcPoseInWorld(self._scratch)

    def _poses(self, context: Context) -> np.ndarray:
        """(N, 7) current X_WO vectors, the held object at the current hand pose."""
        x = context.get_discrete_state(self._state).get_value()
        poses = x[:7 * self._n].reshape(self._n, 7).copy()
        held = round(float(x[-1]))
        if held != NOTHING:
            poses[held] = pose_to_vector(self._X_WH(context) @ vector_to_pose(x[7 * self._n:-1]))
        return poses

    def _update(self, context: Context, discrete_state: DiscreteValues) -> None:
        x = context.get_discrete_state(self._state).get_value()
        held = round(float(x[-1]))
        wanted = round(float(self.get_input_port(1).Eval(context)[0]))
        if wanted == held:
            return
        if wanted != NOTHING and not 0 <= wanted < self._n:
            raise InputError(f"HeldObjects: grasped = {wanted}, not an object index (0..{self._n - 1})")
        poses = self._poses(context)  # releases the old object where the hand is now
        X_HO = RigidTransform()
        if wanted != NOTHING:
            X_HO = self._X_WH(context).inverse() @ vector_to_pose(poses[wanted])
        discrete_state.set_value(self._state, np.concatenate([poses.ravel(), pose_to_vector(X_HO),
                                                              [wanted]]))

    def _calc_planar(self, context: Context, output: BasicVector) -> None:
        poses = self._poses(context)
        output.SetFromVector(planar_poses(poses).ravel())

    def _calc_positions(self, context: Context, output: BasicVector) -> None:
        output.SetFromVector(self._poses(context).ravel())


class ObjectPositionsOverride(LeafSystem):
    """Replaces the objects' free-body positions in a plant's ``q``.

    .. pydrake_system::

        name: ObjectPositionsOverride
        input_ports:
        - plant_positions
        - object_positions
        output_ports:
        - plant_positions

    Input ``plant_positions``: the plant's generalized positions (rad for joints;
    quaternion then m for free bodies). Input
    ``object_positions`` (7 N): [qw, qx, qy, qz, x, y, z] per object of
    ``object_names`` (free bodies). Output ``plant_positions``: the input with
    those objects' positions replaced.
    """

    def __init__(self, plant: MultibodyPlant, object_names: Sequence[str]) -> None:
        super().__init__()
        starts = []
        for name in object_names:
            body = plant.GetBodyByName(name)
            if not body.is_floating_base_body():
                raise InputError(f"ObjectPositionsOverride: {name!r} is not a free body")
            starts.append(body.floating_positions_start())
        self._index = (np.asarray(starts, dtype=int)[:, None] + np.arange(7)).ravel()
        n_q = plant.num_positions()
        self.DeclareVectorInputPort("plant_positions", n_q)
        self.DeclareVectorInputPort("object_positions", 7 * len(starts))
        self.DeclareVectorOutputPort("plant_positions", n_q, self._calc)

    def _calc(self, context: Context, output: BasicVector) -> None:
        q = np.array(self.get_input_port(0).Eval(context), dtype=float)
        q[self._index] = self.get_input_port(1).Eval(context)
        output.SetFromVector(q)
