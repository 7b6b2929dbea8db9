"""A whole rearrangement plan as one timed robot motion and a timeline of what the hand does.

:func:`rearrangement_motion` turns :attr:`RearrangementPlan.steps` (each a list of
:class:`~drake_push.planning.rearrangement.action.Segment`) into one
:class:`~drake_push.plant.motion.Motion` and a :class:`Timeline`: when each action runs, when
each object is pushed (its ``push``/``sweep`` segments) and when it is held (from the end of the
``close`` that grasps it to the start of the ``open`` that releases it, so that grasps start and
end while the hand is still). The diagram's plan source and the replay read the timeline; the
motion becomes the robot's trajectory.

Timing: each waypoint step takes the longer of its largest joint change at ``joint_speed``
(rad/s) and, when ``hand_pose`` (forward kinematics) is given, its hand travel at the hand
speed: ``push_speed`` (m/s) in ``push`` and ``sweep`` segments (slow, near quasi-static), else
``hand_speed``. ``close``/``open`` segments are holds of ``grip_s`` s that reach the new preshape.

Layer 3 (pure): imports ``core``, ``plant`` and this package; never ``pydrake.systems``.
"""

from __future__ import annotations

import dataclasses as dc
from collections.abc import Callable

import numpy as np
from pydrake.math import RigidTransform

from drake_push.core.errors import InputError
from drake_push.core.robot_facts import Preshape
from drake_push.planning.rearrangement.action import ActionPlan, RearrangementPlan, Segment
from drake_push.plant.motion import Motion

#: Nominal speeds: joints (rad/s), the hand in free straight moves and while pushing (m/s).
JOINT_SPEED, HAND_SPEED, PUSH_SPEED = 0.6, 0.12, 0.05

#: Seconds to close or open the fingers, and the shortest waypoint step.
GRIP_S, MIN_DT = 1.0, 0.02

#: Labels of segments in which the hand pushes (timed at the push speed).
PUSH_LABELS = ("push", "sweep")

#: Labels of segments checked at their own preshape along the whole path (an action's approach, a
#: GoTo's transit): the hand reaches that preshape in place before it moves.
PRESHAPE_FIRST = ("approach", "transit")


@dc.dataclass(frozen=True)
class Interval:
    """``object`` is pushed or held from ``t0`` to ``t1`` (s), during action ``step`` (an index
    into ``plan.steps``; for a hold, the action that grasped it)."""

    object: str
    t0: float
    t1: float
    step: int

    def contains(self, t: float) -> bool:
        return self.t0 <= t < self.t1


@dc.dataclass(frozen=True)
class TimedSegment:
    """One segment of the plan placed in time: action ``step``, segment ``index`` in it."""

    step: int
    index: int
    label: str
    t0: float
    t1: float
    preshape: Preshape
    pushed: str | None
    held: str | None


@dc.dataclass
class Timeline:
    """When things happen in a played plan (times in s from the motion's start)."""

    segments: list[TimedSegment]
    #: Per action of ``plan.steps``: (t0, t1).
    steps: list[tuple[float, float]]
    #: Per action: a caption, e.g. "step 2/4: sweep large_box".
    captions: list[str]
    pushes: list[Interval]
    holds: list[Interval]
    t_end: float

    def pushed_at(self, t: float) -> str | None:
        """The object being pushed at time ``t`` (None: none)."""
        return next((i.object for i in self.pushes if i.contains(t)), None)

    def held_at(self, t: float) -> str | None:
        """The object in the hand at time ``t`` (None: none)."""
        return next((i.object for i in self.holds if i.contains(t)), None)

    def step_at(self, t: float) -> int:
        """The index of the action running at ``t`` (the last one after the end; -1 if none)."""
        for k, (t0, t1) in enumerate(self.steps):
            if t0 <= t < t1:
                return k
        return len(self.steps) - 1 if self.steps and t >= self.steps[-1][1] else -1

    def preshape_at(self, t: float) -> Preshape:
        """The preshape of the segment running at ``t`` (the last one's after the end)."""
        for seg in self.segments:
            if seg.t0 <= t < seg.t1:
                return seg.preshape
        return self.segments[-1].preshape if self.segments else Preshape()


def caption(k: int, n: int, action: ActionPlan) -> str:
    """How the replay names action ``k`` of ``n``: "step 2/4: sweep large_box"."""
    what = f"{action.action} {action.object}" if action.object else action.action
    return f"step {k + 1}/{n}: {what}"


def _step_durations(qs: np.ndarray, seg: Segment, joint_speed: float, hand_speed: float,
                    push_speed: float, hand_pose: Callable[[np.ndarray], RigidTransform] | None
                    ) -> np.ndarray:
    """Seconds of each waypoint step of ``qs`` ((k + 1, 7), the first already reached)."""
    dt = np.max(np.abs(np.diff(qs, axis=0)), axis=1) / joint_speed
    if hand_pose is not None:
        p = np.array([hand_pose(q).translation() for q in qs])
        speed = push_speed if seg.label in PUSH_LABELS else hand_speed
        dt = np.maximum(dt, np.linalg.norm(np.diff(p, axis=0), axis=1) / speed)
    return np.maximum(dt, MIN_DT)


def rearrangement_motion(plan: RearrangementPlan, t0: float = 0.0, *, joint_speed: float = JOINT_SPEED,
                         hand_speed: float = HAND_SPEED, push_speed: float = PUSH_SPEED,
                         grip_s: float = GRIP_S,
                         hand_pose: Callable[[np.ndarray], RigidTransform] | None = None
                         ) -> tuple[Motion, Timeline]:
    """The plan's segments, in order, as one Motion starting at ``t0`` (s), and its timeline.

    ``hand_pose``: X_WH of an arm configuration (e.g. :meth:`RobotPlanningModel.hand_pose`), to
    time straight hand motions by their length; without it every step is timed by its joints.
    Raises InputError for a plan with no segments or non-positive speeds."""
    if not (joint_speed > 0 and hand_speed > 0 and push_speed > 0 and grip_s > 0):
        raise InputError("rearrangement_motion: speeds and grip_s must be positive")
    steps = plan.steps
    first = next((a.segments[0] for a in steps if a.segments), None)
    if first is None:
        raise InputError("rearrangement_motion: the plan has no segments to play")
    motion = Motion.start(first.q[0], first.preshape, t=t0, label=first.label)
    timed: list[TimedSegment] = []
    spans: list[tuple[float, float]] = []
    grasped: str | None = None  # the object in the hand, and since when
    grasp_since, grasp_step = 0.0, -1
    holds: list[Interval] = []
    for k, action in enumerate(steps):
        a_t0 = motion.t_end
        for i, seg in enumerate(action.segments):
            s_t0 = motion.t_end
            qs = np.vstack([motion.q_end[None], seg.q])
            if np.allclose(qs[1], qs[0]):
                qs = np.delete(qs, 1, axis=0)
            if seg.label in PRESHAPE_FIRST and seg.preshape != motion.preshape_end:
                # the hand takes the segment's preshape where it is, before it moves on: a GoTo or
                # an approach is checked at its own preshape only, and fingers changing along it
                # reach where nothing was checked (the GoTo's curled fingers, carried down an
                # approach, land on the object; fingers closing from a placement's release along
                # the next GoTo tipped the object just placed)
                motion.hold(grip_s, seg.preshape, label="preshape")
            if len(qs) > 1:  # a move to (or along) the segment's waypoints
                dts = _step_durations(qs, seg, joint_speed, hand_speed, push_speed, hand_pose)
                motion.joints(qs[1:], times=np.cumsum(dts), preshape=seg.preshape if seg.label not in
                              ("close", "open") else motion.preshape_end, label=seg.label)
            if seg.label == "open" and grasped is not None:
                holds.append(Interval(grasped, grasp_since, motion.t_end, grasp_step))
                grasped = None
            if seg.label in ("close", "open"):
                motion.hold(grip_s, seg.preshape, label=seg.label)
            if seg.label == "close":
                obj = seg.held or next((s.held for s in action.segments[i + 1:] if s.held), None) \
                    or (action.object if action.in_hand or action.action == "pickup" else None)
                if obj is not None and obj != grasped:
                    if grasped is not None:
                        holds.append(Interval(grasped, grasp_since, motion.t_end, grasp_step))
                    grasped, grasp_since, grasp_step = obj, motion.t_end, k
            elif seg.held is not None and seg.held != grasped and seg.label != "open":
                # in the hand without a close (the plan starts holding it)
                if grasped is not None:
                    holds.append(Interval(grasped, grasp_since, s_t0, grasp_step))
                grasped, grasp_since, grasp_step = seg.held, s_t0, k
            timed.append(TimedSegment(k, i, seg.label, s_t0, motion.t_end, seg.preshape, seg.pushed,
                                      seg.held))
        spans.append((a_t0, motion.t_end))
    if grasped is not None:
        holds.append(Interval(grasped, grasp_since, np.inf, grasp_step))
    pushes: list[Interval] = []
    for seg in timed:
        if seg.pushed is None or seg.t1 <= seg.t0:
            continue
        last = pushes[-1] if pushes else None
        if last is not None and last.object == seg.pushed and np.isclose(last.t1, seg.t0):
            pushes[-1] = dc.replace(last, t1=seg.t1)
        else:
            pushes.append(Interval(seg.pushed, seg.t0, seg.t1, seg.step))
    captions = [caption(k, len(steps), a) for k, a in enumerate(steps)]
    return motion, Timeline(timed, spans, captions, pushes, holds, motion.t_end)


def execution_seconds(plan: RearrangementPlan) -> float:
    """The plan's duration (s) at the nominal speeds, joints timed alone (no forward kinematics)."""
    _, timeline = rearrangement_motion(plan)
    return float(timeline.t_end)
