"""Plan sources besides Drake's TrajectorySource (which plays the robot's timed joint trajectory from
:mod:`drake_push.plant.motion`): predicted object poses along a trajectory."""

from __future__ import annotations

from pydrake.systems.framework import BasicVector, Context, LeafSystem
from pydrake.trajectories import PiecewisePolynomial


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
