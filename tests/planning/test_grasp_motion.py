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


def test_a_planner_told_where_the_arm_is_rejects_a_candidate_without_a_free_approach(monkeypatch):
    """With ``approach_from`` the arm stage also needs a collision-free approach (a lift or the
    plain joint move); without it, the candidate passes on its push alone, as before."""
    import types

    from drake_push.planning import push_grasp
    from drake_push.planning.arm_check import ArmCheck

    q0 = np.full(7, 0.3)
    path = ArmCheck(success=True, X_WH=[RigidTransform([0.6, 0.0, 0.8])] * 2, q=np.vstack([q0, q0 + 0.01]))
    monkeypatch.setattr(push_grasp, "check_push_arm", lambda *args: path)
    cand = types.SimpleNamespace(preshape=PUSH_PRESHAPE)
    scene = types.SimpleNamespace(support_z=0.7, push_height=0.05)
    X_Wh0 = np.array([0.6, 0.0, 0.0])

    def check(model, approach_from):
        me = types.SimpleNamespace(models={PUSH_PRESHAPE: model},
                                   world=types.SimpleNamespace(X_WB=RigidTransform()))
        return push_grasp.GraspPlanner.arm_check(me, cand, X_Wh0, 0.05, scene, approach_from=approach_from)

    blocked = _Model(q0, {0.15, 0.1, 0.05}, False)  # every lift and the joint move collide
    assert check(blocked, None).success
    refused = check(blocked, WAM_HOME)
    assert not refused.success and refused.stage == "approach" and "approach" in refused.reason
    assert check(_Model(q0, {0.15, 0.1, 0.05}, True), WAM_HOME).success  # the joint move is free
    from drake_push.planning.grasp_plan import Failures
    fails = Failures()
    fails.add("arm_collision", "arm collision")
    fails.add(refused.stage, refused.reason)  # the deepest stage: after the push's own arm checks
    assert fails.summary("push-grasp").endswith(refused.reason)
