"""The arm-check stage of the grasp planners: can the WAM carry out a planar hand motion?

Cheap tests first, where a failing IK costs ~0.3 s: the planar reach of the hand path's
ends from the robot base and the exact wrist-sphere test (:class:`WristReach`); then
Drake InverseKinematics along the straight hand path (:func:`push_path`) and collision
checks of the arm configurations. The push-grasp and static-grasp planners run
:func:`check_push_arm` within an :class:`ArmChecks` budget; the clutter-grasp planner
runs the same path IK from its approach pose and :func:`first_collision` (objects the
hand moves are meant to be touched, so they are left out).
"""

from __future__ import annotations

import dataclasses as dc
import itertools
import math
from typing import TYPE_CHECKING

import numpy as np

from drake_push.core.robot_facts import WAM_HOME
from drake_push.planning.result import PlanResult
from drake_push.plant.kinematics import PathResult, RobotPlanningModel, push_hand_pose

if TYPE_CHECKING:
    from drake_push.planning.grasp_candidates import HandCandidate
    from drake_push.planning.grasp_plan import Failures
    from drake_push.planning.grasp_scene import GraspScene
    from drake_push.planning.push_grasp import GraspPlanner

#: IK waypoint spacing along the push (m).
IK_STEP = 0.05
#: Failed arm IKs before giving up (a failing IK is slow: SNOPT restarts) ...
MAX_ARM_TRIES = 4
#: ... and arm checks in all (an arm in collision is found fast).
MAX_ARM_CHECKS = 12
#: Planar distance (m) from the robot base's axis beyond which a palm-vertical push pose at
#: table height is not tried by IK: on the Table 2.1 scenes every push end reached by IK lay
#: within 0.94 m, every one beyond 0.95 m failed (and failing IK is the planner's slowest path).
MAX_REACH_XY = 0.96
#: Arm checks (IK or collision) that may fail per direction before its other candidates are skipped.
ARM_CHECKS_PER_DIRECTION = 2


@dc.dataclass(kw_only=True)
class ArmCheck(PlanResult):
    """The arm's answer for one hand motion: the 3-D hand poses X_WH at the IK waypoints and
    the arm configurations q there (rad), or a failure with its ``stage`` ("ik" or
    "arm_collision") and reason."""

    stage: str = ""
    X_WH: list = dc.field(default_factory=list)
    q: np.ndarray = dc.field(default_factory=lambda: np.zeros((0, 7)))

    @classmethod
    def failed(cls, stage: str, reason: str) -> ArmCheck:
        return cls(success=False, stage=stage, reason=reason)


@dc.dataclass(frozen=True)
class WristReach:
    """A necessary condition for IK of a palm-vertical push pose, exact for the WAM: joints
    1-3 meet at the shoulder centre p_WS and joints 5-7 at the wrist centre, fixed in H
    (p_HC); the shoulder-wrist distance depends on the elbow joint alone, so a hand pose
    whose wrist centre lies outside [r_min, r_max] of the shoulder has no IK solution
    (checked in microseconds instead of a failing SNOPT search with restarts)."""

    p_WS: np.ndarray
    p_HC: np.ndarray
    r_min: float
    r_max: float
    #: slack for the IK's position tolerance (m)
    tol: float = 2e-3

    @classmethod
    def of(cls, model: RobotPlanningModel, shoulder: str = "wam_link_1", wrist: str = "wam_link_5"
           ) -> WristReach:
        plant, ctx = model.plant, model._plant_context
        S, C = (plant.GetBodyByName(n, model.robot.arm) for n in (shoulder, wrist))
        lo, hi = plant.GetPositionLowerLimits(), plant.GetPositionUpperLimits()
        elbow = model._arm_indices()[3]
        r = []
        for q4 in np.linspace(lo[elbow], hi[elbow], 400):
            q = np.zeros(7)
            q[3] = q4
            plant.SetPositions(ctx, model.full_q(q))
            p_SC = C.EvalPoseInWorld(ctx).translation() - S.EvalPoseInWorld(ctx).translation()
            r.append(np.linalg.norm(p_SC))
        X_WH = model.robot.hand_frame.CalcPoseInWorld(ctx)
        p_HC = X_WH.inverse() @ C.EvalPoseInWorld(ctx).translation()
        return cls(S.EvalPoseInWorld(ctx).translation().copy(), np.asarray(p_HC), min(r), max(r))

    def reaches(self, X_WH) -> bool:
        """Whether the hand pose X_WH (a RigidTransform, any orientation) passes the test."""
        r = np.linalg.norm(X_WH.multiply(self.p_HC) - self.p_WS)
        return bool(self.r_min - self.tol <= r <= self.r_max + self.tol)

    def reachable(self, p_W: np.ndarray, direction: np.ndarray, z: float) -> np.ndarray:
        """Whether palm-vertical push poses (:func:`push_hand_pose`) at planar positions
        p_W (..., 2), directions (...) and height z pass the test."""
        c, s = np.cos(direction), np.sin(direction)
        a, b, w = self.p_HC  # H: x left, y up, z along the push
        cx = p_W[..., 0] - s * a + c * w - self.p_WS[0]
        cy = p_W[..., 1] + c * a + s * w - self.p_WS[1]
        cz = z + b - self.p_WS[2]
        r = np.sqrt(cx ** 2 + cy ** 2 + cz ** 2)
        return (r <= self.r_max + self.tol) & (r >= self.r_min - self.tol)


def reachable(p_WB: np.ndarray, wrist: WristReach | None, p_W: np.ndarray, direction: np.ndarray,
              distance: np.ndarray, z: float | None) -> np.ndarray:
    """Whether hand paths (starts p_W (..., 2), directions (...), distances (...)) have both ends
    within MAX_REACH_XY of the robot base's axis (at p_WB (2,)) and, given the palm height z,
    within the wrist's reach."""
    u = np.stack([np.cos(direction), np.sin(direction)], -1)
    end = p_W + np.asarray(distance)[..., None] * u
    far = np.maximum(np.linalg.norm(p_W - p_WB, axis=-1), np.linalg.norm(end - p_WB, axis=-1))
    ok = far <= MAX_REACH_XY
    if wrist is not None and z is not None:
        ok &= wrist.reachable(p_W, direction, z) & wrist.reachable(end, direction, z)
    return ok


def arm_seeds(p_WB: np.ndarray, X_Wh0: np.ndarray) -> list[np.ndarray]:
    """IK seeds: the shoulder turned toward the hand's start with the elbow above the
    table (what a push over a table top needs), the home pose, then the upper arm
    rolled with the elbow bent high (pushes close to the table's edge)."""
    yaw = math.atan2(X_Wh0[1] - p_WB[1], X_Wh0[0] - p_WB[0])
    return [np.array([yaw, 0.3, 0.0, 1.6, 0.0, -0.3, 0.0]), WAM_HOME,
            np.array([yaw, -0.2, 1.8, 2.3, 0.0, 0.75, 0.0])]


def push_path(model: RobotPlanningModel, X_Wh0: np.ndarray, distance: float, z: float, step: float,
              **kwargs) -> PathResult:
    """IK along the straight hand path: the palm-vertical push pose at the planar pose X_Wh0 and
    height z, moved ``distance`` along its push direction (``kwargs`` to ``straight_path``)."""
    X_WH0 = push_hand_pose([X_Wh0[0], X_Wh0[1], z], X_Wh0[2])
    u = [math.cos(X_Wh0[2]), math.sin(X_Wh0[2]), 0.0]
    return model.straight_path(X_WH0, u, distance, step=step, **kwargs)


def check_push_arm(model: RobotPlanningModel, X_Wh0: np.ndarray, distance: float, z: float,
                   seeds: list[np.ndarray], step: float = IK_STEP) -> ArmCheck:
    """IK along the straight hand path and arm collision checks, from each seed until one passes."""
    failure = ("ik", "IK: no seed")
    X_WH1 = push_hand_pose([X_Wh0[0] + distance * math.cos(X_Wh0[2]),
                            X_Wh0[1] + distance * math.sin(X_Wh0[2]), z], X_Wh0[2])
    for seed in seeds:
        # Reachability of the end first: unreachable ends are common at the workspace's
        # edge, and walking the whole path to find out is slow.
        end = model.solve_ik(X_WH1, seed, restarts=4)
        if not end.success:
            failure = ("ik", f"IK: end pose unreachable: {end.reason}")
            continue
        # A joint may legitimately turn ~0.5 rad over a 5 cm step near the workspace edge.
        path = push_path(model, X_Wh0, distance, z, step, q_seed=seed, max_joint_step=0.12 * step / 0.01)
        if not path.success:
            failure = ("ik", f"IK: {path.reason}")
            continue
        free, seg = model.path_collision_free(path.q)
        if free:
            return ArmCheck(success=True, X_WH=path.X_WH, q=path.q)
        bodies = model.colliding_bodies(path.q[min(seg + 1, len(path.q) - 1)]) or \
            model.colliding_bodies(path.q[seg])
        what = ", ".join(f"{a}-{b}" for a, b in bodies[:3]) or "swept edge"
        failure = ("arm_collision", f"arm collision ({what})")
    return ArmCheck.failed(*failure)


def first_collision(model: RobotPlanningModel, qs: np.ndarray, robot_bodies: set[str], ignore: set[str]
                    ) -> tuple[str, str] | None:
    """The first robot-scene body pair in collision at the configurations qs (K, 7) and the
    midpoints between them, leaving out the bodies ``ignore`` (those the hand is meant to touch)."""
    dense = [qs[0]] + [q for a, b in itertools.pairwise(qs) for q in (0.5 * (a + b), b)]
    for q in dense:
        for a, b in model.colliding_bodies(q):
            if (a in robot_bodies) == (b in robot_bodies):
                continue  # the robot's own links (filtered) or the scene alone
            other = b if a in robot_bodies else a
            if other in ignore:
                continue
            return a, b
    return None


class ArmChecks:
    """The arm-check stage of a push-grasp or static-grasp search: the reach prefilter, then IK
    and collision checks within a budget (failed IKs, and checks in all)."""

    def __init__(self, planner: GraspPlanner, max_ik_failures: int, approach_from: np.ndarray | None = None
                 ) -> None:
        self.planner, self.max_ik_failures = planner, max_ik_failures
        self.approach_from = approach_from  # the arm's configuration the approach starts from, if known
        self.tries = self.ik_failures = 0

    def reach(self, X_Wh0: np.ndarray, distance: np.ndarray, scene: GraspScene) -> np.ndarray:
        """The reach prefilter of many hand paths at once (starts X_Wh0 (..., 3), distances (...)),
        as :meth:`check` applies it to one; NaN distances are out of reach."""
        X0 = np.asarray(X_Wh0, dtype=float)
        d = np.asarray(distance, dtype=float)
        z = scene.support_z + scene.push_height
        ok = self.planner.reachable(X0[..., :2], X0[..., 2], np.nan_to_num(d), z)
        return ok & np.isfinite(d)

    def check(self, cand: HandCandidate, X_Wh0: np.ndarray, distance: float, scene: GraspScene,
              fails: Failures, what: str, in_reach: bool) -> ArmCheck | None:
        """The arm's plan when it can carry out the hand motion, else None (failure recorded).
        ``in_reach``: the reach prefilter's answer for this path (:meth:`reach`, batched)."""
        if not in_reach:
            fails.add("ik", f"{what} beyond the arm's reach")
            return None
        if self.ik_failures >= self.max_ik_failures or self.tries >= MAX_ARM_CHECKS:
            fails.add("ik", f"arm checks stopped after {self.tries} tries ({self.ik_failures} IK failures)")
            return None
        self.tries += 1
        arm = self.planner.arm_check(cand, X_Wh0, distance, scene, approach_from=self.approach_from)
        if not arm.success:
            self.ik_failures += arm.stage == "ik"
            fails.add(arm.stage, arm.reason)
            return None
        return arm
