"""One stage from a plan to the robot's timed joint trajectory.

Every executed plan (a straight push, a push-grasp, a clutter-grasp, a search
removal) is the same kind of thing: from where the arm is, a sequence of
segments, each a run of arm waypoints with the hand's preshape and a timing
rule, ending in a first-order-hold trajectory of the robot's positions
``[arm, hand]`` in plant order that the plan sources play
(:func:`drake_push.station.connect_robot_trajectory`). Segments are joint
waypoints, a straight hand motion (X_WH waypoints IK'd by
:meth:`RobotPlanningModel.straight_path`), or a hold; closing the hand is a hold
with a new preshape. :func:`approach_from_above` plans the usual way to a plan's
first waypoint: a joint move from home to a pose above it, then straight down.

Times are the segment's start plus offsets (``linspace`` over its duration or
its distance at its speed), so a plan's times do not drift with the number of
segments.
"""

from __future__ import annotations

import dataclasses as dc
from collections.abc import Sequence

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlant
from pydrake.trajectories import PiecewisePolynomial

from drake_push.core.errors import InputError
from drake_push.core.robot_facts import Preshape
from drake_push.plant.kinematics import PathResult, RobotPlanningModel
from drake_push.plant.robot import WamBh280
from drake_push.plant.trajectory import robot_trajectory

#: Heights (m) above a plan's first hand pose from which the approach comes straight
#: down, tried in order: lower ones where the arm cannot reach high enough.
LIFTS = (0.15, 0.10, 0.05)


@dc.dataclass
class Motion:
    """A robot motion under assembly: arm waypoints ``q_arm`` (rad) at increasing
    ``times`` (s), the hand's preshape at each and what each waypoint is for (``labels``,
    e.g. for collision reports). Segment methods append after the last waypoint."""

    times: list[float] = dc.field(default_factory=list)
    q_arm: list[np.ndarray] = dc.field(default_factory=list)
    preshapes: list[Preshape] = dc.field(default_factory=list)
    labels: list[str] = dc.field(default_factory=list)

    @classmethod
    def start(cls, q_arm: np.ndarray, preshape: Preshape, t: float = 0.0, label: str = "start") -> Motion:
        """A motion that begins at ``q_arm`` with the hand at ``preshape`` at time ``t``."""
        motion = cls()
        motion._append([q_arm], [t], preshape, label)
        return motion

    @property
    def t_end(self) -> float:
        return self.times[-1]

    @property
    def q_end(self) -> np.ndarray:
        return self.q_arm[-1]

    @property
    def preshape_end(self) -> Preshape:
        return self.preshapes[-1]

    def _append(self, qs, times, preshape: Preshape, label: str) -> None:
        for q, t in zip(qs, times, strict=True):
            self.times.append(float(t))
            self.q_arm.append(np.asarray(q, dtype=float))
            self.preshapes.append(preshape)
            self.labels.append(label)

    def step(self, dt: float, q_arm: np.ndarray, preshape: Preshape | None = None, label: str = "") -> Motion:
        """One waypoint ``dt`` seconds after the last."""
        self._append([q_arm], [self.t_end + dt], preshape or self.preshape_end, label)
        return self

    def hold(self, duration: float, preshape: Preshape | None = None, label: str = "") -> Motion:
        """Stay ``duration`` s; a new ``preshape`` is reached at its end (the hand closes or opens)."""
        return self.step(duration, self.q_end, preshape, label)

    def joints(self, qs: np.ndarray, *, duration: float | None = None, distance: float | None = None,
               speed: float | None = None, times: np.ndarray | None = None, preshape: Preshape | None = None,
               label: str = "") -> Motion:
        """Waypoints ``qs`` (k, 7) after the last: evenly spaced over ``duration`` s, or over
        ``distance`` (m, of the hand along a straight path) at ``speed`` (m/s), or at ``times``
        (s, after the last waypoint; a plan's own timing)."""
        qs = np.asarray(qs, dtype=float).reshape(-1, 7)
        if len(qs) == 0:
            return self
        k = len(qs)
        if sum(x is not None for x in (duration, distance if speed is not None else None, times)) != 1:
            raise InputError("Motion.joints: give one timing rule: duration, distance and speed, or times")
        if duration is not None:
            offsets = np.linspace(0.0, duration, k + 1)[1:]
        elif times is not None:
            offsets = np.asarray(times, dtype=float)
            if offsets.shape != (k,) or np.any(offsets <= 0):
                raise InputError("Motion.joints: times must be positive, one per waypoint")
        else:
            offsets = (np.linspace(0.0, distance, k + 1) / speed)[1:]
        self._append(qs, self.t_end + offsets, preshape or self.preshape_end, label)
        return self

    def hand_line(self, model: RobotPlanningModel, X_start: RigidTransform, direction, distance: float, *,
                  speed: float, step: float, preshape: Preshape | None = None, label: str = "",
                  **ik) -> PathResult:
        """A straight hand motion from ``X_start`` (already reached) ``distance`` m along
        ``direction`` at ``speed``, IK'd from the last waypoint (``ik``: more arguments to
        :meth:`RobotPlanningModel.straight_path`). Appends nothing when the IK fails."""
        ik.setdefault("q_seed", self.q_end)
        path = model.straight_path(X_start, direction, distance, step=step, **ik)
        if path.success:
            self.joints(path.q[1:], distance=distance, speed=speed, preshape=preshape, label=label)
        return path

    def trajectory(self, plant: MultibodyPlant, robot: WamBh280) -> PiecewisePolynomial:
        """The first-order-hold trajectory of ``[arm, hand]`` positions (plant order)."""
        return robot_trajectory(plant, robot, self.times, np.array(self.q_arm), self.preshapes)


@dc.dataclass
class Approach:
    """The way from home to a plan's first waypoint: ``transfer`` (joint space, home to the
    pose above it) then ``descent`` (straight down, ending at the first waypoint exactly)."""

    success: bool
    reason: str
    transfer: np.ndarray  # (n, 7) rad, from q_home
    descent: np.ndarray  # (k, 7) rad, from above to the first waypoint's q
    lift: float = 0.0  # m, height of the descent (0: none, a plain joint move)

    @property
    def q(self) -> np.ndarray:
        """Every configuration from home up to, not including, the first waypoint."""
        return np.vstack([self.transfer, self.descent[1:-1]])


def joint_line(q0: np.ndarray, q1: np.ndarray, max_step: float | None) -> np.ndarray:
    """``q0`` to ``q1`` in a straight joint-space line, no joint moving more than ``max_step``
    (rad) between waypoints (None: the two ends only)."""
    q0, q1 = np.asarray(q0, float), np.asarray(q1, float)
    n = 2 if max_step is None else max(2, int(np.ceil(np.max(np.abs(q1 - q0)) / max_step)) + 1)
    return np.linspace(q0, q1, n)


def approach_from_above(model: RobotPlanningModel, q_home: np.ndarray, X_start: RigidTransform,
                        q_start: np.ndarray, lifts: Sequence[float] = LIFTS, step: float = 0.025,
                        max_joint_step: float = 0.25, transfer_step: float | None = None,
                        check: bool = False, fallback: bool = False) -> Approach:
    """Home -> a pose ``lift`` above ``X_start`` (joint space) -> straight down to ``q_start``
    (the plan's first configuration, at ``X_start``), trying ``lifts`` in order. ``fallback``:
    where no descent is found, a plain joint move to ``q_start`` instead of a failure.
    ``check``: the whole approach must be collision free. ``transfer_step``: see :func:`joint_line`."""
    q_start = np.asarray(q_start, float)
    reason = "no lift"
    descent, lift = None, 0.0
    for lift in lifts:
        X_above = RigidTransform(X_start.rotation(), X_start.translation() + np.array([0.0, 0.0, lift]))
        down = model.straight_path(X_above, [0.0, 0.0, -1.0], lift, step=step, q_seed=q_start,
                                   max_joint_step=max_joint_step)
        if down.success and not _joins(down.q[-1], q_start, max_joint_step):
            # The path down found another arm posture (e.g. the wrist turned over) at the bottom:
            # joining it to q_start would swing the arm through the scene in one step. Plan it
            # upwards from q_start instead, so that it ends on the plan's own posture.
            up = model.straight_path(X_start, [0.0, 0.0, 1.0], lift, step=step, q_seed=q_start,
                                     max_joint_step=max_joint_step)
            down = dc.replace(up, q=up.q[::-1]) if up.success and _joins(up.q[0], q_start, max_joint_step) \
                else dc.replace(down, success=False, reason="the descent ends on another arm posture than "
                                "the plan's first configuration")
        if down.success:
            descent = np.vstack([down.q[:-1], q_start[None]])  # joins the plan's first q exactly
            break
        reason = f"approach from above: {down.reason}"
    if descent is None:
        if not fallback:
            return Approach(False, reason, np.zeros((0, 7)), np.zeros((0, 7)))
        descent, lift = q_start[None], 0.0
    transfer = joint_line(q_home, descent[0], transfer_step)
    if check:
        ok, bad = model.path_collision_free(np.vstack([transfer, descent]))
        if not ok:
            return Approach(False, f"approach collides (segment {bad} of the move from home)",
                            transfer, descent, lift)
    return Approach(True, "", transfer, descent, lift)


def checked_approach(model: RobotPlanningModel, q_from: np.ndarray, X_start: RigidTransform,
                     q_start: np.ndarray, lifts: Sequence[float] = LIFTS) -> Approach | None:
    """The first collision-free approach of :func:`approach_from_above` from ``q_from``: from the
    highest of ``lifts`` the arm can come straight down from, else a plain joint move to
    ``q_start``; None where every one collides (with the model's scene: furniture, and the
    obstacles where the model has them). None clutter sigma4 scene 7: the only descent (5 cm)
    drove the elbow into the table's edge, where it stuck for the whole push; the joint move from
    home is free."""
    for one in [*((lift,) for lift in lifts), ()]:
        approach = approach_from_above(model, q_from, X_start, q_start, lifts=one, step=0.025,
                                       max_joint_step=0.3, check=True, fallback=not one)
        if approach.success:
            return approach
    return None


def _joins(q: np.ndarray, q_start: np.ndarray, max_joint_step: float) -> bool:
    """Whether ``q`` is within one path step (``max_joint_step`` rad per joint) of ``q_start``."""
    return bool(np.max(np.abs(np.asarray(q, float) - q_start)) <= max_joint_step)


def plan_motion(approach: Approach, preshape: Preshape, duration: float,
                descend_duration: float | None = None, label: str = "approach") -> Motion:
    """The motion of ``approach`` with the hand at ``preshape``: every waypoint evenly over
    ``duration`` s, or the transfer over ``duration`` and the descent over ``descend_duration``."""
    motion = Motion.start(approach.transfer[0], preshape, label=label)
    if descend_duration is None:
        return motion.joints(np.vstack([approach.transfer[1:], approach.descent[1:]]), duration=duration,
                             label=label)
    motion.joints(approach.transfer[1:], duration=duration, label=label)
    if len(approach.descent) > 1:
        motion.joints(approach.descent[1:], duration=descend_duration, label=label)
    else:  # no descent: the joint move takes its time too
        motion.times[-1] += descend_duration
    return motion


def path_length(X_WH: Sequence[RigidTransform]) -> float:
    """Distance (m) from the first hand pose to the last."""
    return float(np.linalg.norm(X_WH[-1].translation() - X_WH[0].translation())) if X_WH else 0.0

