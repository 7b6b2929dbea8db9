"""The planar pose of one geometry frame, read from the SceneGraph (e.g. to log an object's true pose)."""

from __future__ import annotations

from pydrake.common.value import AbstractValue
from pydrake.geometry import FrameId, QueryObject
from pydrake.systems.framework import BasicVector, Context, LeafSystem

from drake_push.core import se2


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
    :func:`drake_push.core.se2.from_transform`. A direct-feedthrough output with
    no state: the estimator demo logs an object's true pose with it.
    """

    def __init__(self, frame_id: FrameId, axis: int = 0) -> None:
        super().__init__()
        self._frame = frame_id
        self._axis = int(axis)
        self._query = self.DeclareAbstractInputPort("query_object", AbstractValue.Make(QueryObject()))
        self.DeclareVectorOutputPort("X_WF", BasicVector(3), self._calc)

    def _calc(self, context: Context, output: BasicVector) -> None:
        X_WF = self._query.Eval(context).GetPoseInWorld(self._frame)
        output.SetFromVector(se2.from_transform(X_WF, axis=self._axis))
