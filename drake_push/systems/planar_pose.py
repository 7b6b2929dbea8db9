"""The planar pose of one geometry frame, read from the SceneGraph (e.g. to log an object's true pose)."""

from __future__ import annotations

from pydrake.common.value import AbstractValue
from pydrake.geometry import FrameId, QueryObject
from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import BasicVector, Context, LeafSystem

from drake_push.core import se2
from drake_push.core.robot_facts import HAND_FRAME_NAME


class FramePlanarPose(LeafSystem):
    """The planar pose X_WF (x, y, theta) of a geometry frame F in the world plane.

    .. pydrake_system::

        name: FramePlanarPose
        input_ports:
        - query_object
        output_ports:
        - X_WF

    Input ``query_object``: the SceneGraph's QueryObject. Output ``X_WF``: the
    planar pose (x, y, theta; m, m, rad) of frame ``frame_id``: its origin's x, y
    and the heading in the plane of its axis ``axis`` (0: x, as for an object
    frame O; 2: z, as for the hand frame H, whose +z is the push direction), as
    :func:`drake_push.core.se2.from_transform`; with ``X_GF``, of a frame F fixed
    at that pose in the geometry frame G instead. A direct-feedthrough output with
    no state: the estimator demo logs an object's true pose with it, and
    :meth:`hand` makes the hand's planar pose X_Wh, the input of a
    ``QuasiStaticPusher`` or an estimator, without another system's port.
    """

    def __init__(self, frame_id: FrameId, axis: int = 0, X_GF: RigidTransform | None = None) -> None:
        super().__init__()
        self._frame = frame_id
        self._axis = int(axis)
        self._X_GF = X_GF
        self._query = self.DeclareAbstractInputPort("query_object", AbstractValue.Make(QueryObject()))
        self.DeclareVectorOutputPort("X_WF", BasicVector(3), self._calc)

    @classmethod
    def hand(cls, plant: MultibodyPlant) -> FramePlanarPose:
        """The planar pose X_Wh of the BarrettHand's frame h (the palm centre, x along the push:
        the hand frame H's +z) in ``plant``, the pose the planners and the pusher model use."""
        hand = plant.GetModelInstanceByName("bh280")
        palm = plant.GetBodyByName("bh_palm", hand)
        X_PalmH = plant.GetFrameByName(HAND_FRAME_NAME, hand).GetFixedPoseInBodyFrame()
        return cls(plant.GetBodyFrameIdOrThrow(palm.index()), axis=2, X_GF=X_PalmH)

    def _calc(self, context: Context, output: BasicVector) -> None:
        X_WF = self._query.Eval(context).GetPoseInWorld(self._frame)
        if self._X_GF is not None:
            X_WF = X_WF @ self._X_GF
        output.SetFromVector(se2.from_transform(X_WF, axis=self._axis))
