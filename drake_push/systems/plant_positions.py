"""Assemble a kinematic plant's generalized positions from the robot's joints
and the objects' planar poses."""

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import BodyIndex, ModelInstanceIndex
from pydrake.systems.framework import BasicVector, Context, LeafSystem

from drake_push.core import se2


class PlantPositionsAssembler(LeafSystem):
    """Turns robot joint positions and planar object poses into the full ``q`` of
    a plant that is only used kinematically (for drawing and geometry queries).

    .. pydrake_system::

        name: PlantPositionsAssembler
        input_ports:
        - robot_positions
        - object_poses
        output_ports:
        - plant_positions
        - body_poses

    Input ``robot_positions`` (rad): the positions of the robot's model
    instances, concatenated in the order given (e.g. 7 arm joints, then the
    hand joints). Input ``object_poses``: (x, y, theta) of each object frame O
    in the world plane, stacked (m, m, rad), 3 per object in the order of
    ``object_bodies``; each object stands at its fixed support height.
    Output ``plant_positions``: the plant's generalized positions. Output
    ``body_poses``: X_WB of every body (std::vector<RigidTransform>, by BodyIndex),
    like MultibodyPlant's own port of that name.
    """

    def __init__(
        self,
        plant: MultibodyPlant,
        robot_instances: list[ModelInstanceIndex],
        object_bodies: list[str],
        object_heights: list[float],
    ) -> None:
        super().__init__()
        self._plant = plant
        self._instances = list(robot_instances)
        self._sizes = [plant.num_positions(i) for i in self._instances]
        self._bodies = [plant.GetBodyByName(name) for name in object_bodies]
        self._heights = np.asarray(object_heights, dtype=float)
        # A private context of the plant used as scratch space to map poses to q.
        self._scratch = plant.CreateDefaultContext()
        self.DeclareVectorInputPort("robot_positions", sum(self._sizes))
        self.DeclareVectorInputPort("object_poses", 3 * len(self._bodies))
        self.DeclareVectorOutputPort("plant_positions", plant.num_positions(), self._calc)
        self.DeclareAbstractOutputPort(
            "body_poses", lambda: AbstractValue.Make([RigidTransform()] * plant.num_bodies()),
            self._calc_body_poses)

    def _calc_body_poses(self, context: Context, output) -> None:
        q = self.get_output_port(0).Eval(context)
        self._plant.SetPositions(self._scratch, q)
        output.set_value([self._plant.EvalBodyPoseInWorld(self._scratch, self._plant.get_body(BodyIndex(i)))
                          for i in range(self._plant.num_bodies())])

    def _calc(self, context: Context, output: BasicVector) -> None:
        q_robot = self.get_input_port(0).Eval(context)
        offset = 0
        for instance, n in zip(self._instances, self._sizes, strict=True):
            self._plant.SetPositions(self._scratch, instance, q_robot[offset:offset + n])
            offset += n
        if self._bodies:
            poses = np.asarray(self.get_input_port(1).Eval(context)).reshape(-1, 3)
            for body, X_WO, z in zip(self._bodies, poses, self._heights, strict=True):
                self._plant.SetFreeBodyPose(self._scratch, body, se2.to_transform(X_WO, z))
        output.SetFromVector(self._plant.GetPositions(self._scratch))
