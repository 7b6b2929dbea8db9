"""planning.grasp_motion: the approach a push-grasp's motion takes to the push's start."""

import numpy as np
from pydrake.math import RigidTransform

from drake_push.core.robot_facts import PUSH_PRESHAPE, WAM_HOME
from drake_push.planning.grasp_motion import push_grasp_motion
from drake_push.planning.grasp_plan import GraspPlan
from drake_push.plant.kinematics import PathResult


class _Model:
    """Straight paths down exist from every lift; the ones from ``colliding`` lifts (and, unless
    ``direct_free``, the plain joint move from home) collide."""

    def __init__(self, q0: np.ndarray, colliding: set[float], direct_free: bool) -> None:
        self.q0, self.colliding, self.direct_free = q0, colliding, direct_free

    def straight_path(self, X, direction, distance, **kwargs):
        return PathResult(True, np.linspace(self.q0 + distance, self.q0, 4), [])

    def path_collision_free(self, qs):
        qs = np.asarray(qs)  # home, the top of the descent (the start itself for a joint move), ...
        lift = round(float(qs[1, 0] - self.q0[0]), 6)
        if lift == 0.0:
            return self.direct_free, (None if self.direct_free else 0)
        return (lift not in self.colliding), (None if lift not in self.colliding else 1)


def _plan(q0):
    return GraspPlan(success=True, preshape=PUSH_PRESHAPE, push_distance=0.05,
                     X_WH=[RigidTransform([0.6, 0.0, 0.8])] * 2, q_arm=np.vstack([q0, q0 + 0.01]))


def test_the_approach_takes_the_first_collision_free_lift_then_the_free_joint_move():
    q0 = np.full(7, 0.3)
    closed = PUSH_PRESHAPE
    free = push_grasp_motion(_plan(q0), _Model(q0, set(), True), WAM_HOME, closed)
    assert len(free.descent) == 4 and np.isclose(free.descent[0][0] - q0[0], 0.15)  # LIFTS[0]
    lower = push_grasp_motion(_plan(q0), _Model(q0, {0.15}, True), WAM_HOME, closed)
    assert np.isclose(lower.descent[0][0] - q0[0], 0.10)
    direct = push_grasp_motion(_plan(q0), _Model(q0, {0.15, 0.1, 0.05}, True), WAM_HOME, closed)
    assert len(direct.descent) == 1  # a plain joint move: the descents all collide
    np.testing.assert_array_equal(direct.descent[0], q0)
    # nothing free: as before, the first descent that exists
    stuck = push_grasp_motion(_plan(q0), _Model(q0, {0.15, 0.1, 0.05}, False), WAM_HOME, closed)
    assert np.isclose(stuck.descent[0][0] - q0[0], 0.15)
