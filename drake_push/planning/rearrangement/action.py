"""What a rearrangement action is (thesis eq. 4.1): ``(tau, nu) <- a(o, G, avoidVol)``.

``tau`` is the arm's trajectory, a list of :class:`Segment` (joint waypoints with the hand's preshape
and what the hand does to which object); ``nu`` the evolution of the manipulated object's
uncertainty region, as pose samples per step (``nu[-1]``: where the object ends, inside ``G``).
Every action returns an :class:`ActionPlan`: on success its segments, ``nu``, its volume
(Volume(robot, tau) + Volume(o, nu)) and the movable objects that volume penetrates; on failure a
reason. Goals (:data:`Goal`): the object in the hand (:class:`InHand`), a planar pose region on a
support (:class:`PoseGoal`), or anywhere stable outside a negative goal region
(:class:`AwayGoal`: ``StablePoses(o) - NGR``).
"""

from __future__ import annotations

import dataclasses as dc
import math
from collections.abc import Callable

import numpy as np
from pydrake.math import RigidTransform

from drake_push.core.errors import InputError
from drake_push.core.robot_facts import Preshape
from drake_push.planning.result import PlanResult
from drake_push.planning.volumes import Volume

#: Action kinds (the names benchmarks report planning time under).
ACTION_KINDS = ("push_grasp", "static_grasp", "sweep", "pickup", "goto")

#: Segment labels, in the order they typically occur.
SEGMENT_LABELS = ("transit", "approach", "push", "sweep", "close", "lift", "transfer", "place", "open",
                  "retreat")


#: How far (m) the palm-vertical hand reaches below its palm centre, and the clearance (m) above
#: an object's top that the hand retreats to after it let go of it, before a GoTo: the voxel
#: volumes over-approximate by a few cm, and a GoTo starting beside the object would overlap it.
HAND_BELOW_PALM = 0.06
RETREAT_CLEARANCE = 0.05

#: The shortest retreat (m).
MIN_RETREAT = 0.10


def retreat_height(object_height: float, palm_height: float, clearance: float = math.inf) -> float:
    """How far (m) the hand goes straight up from a palm height (m, above the support) beside an
    object of ``object_height`` (m) so that it ends above the object's top, at most to where the
    hand still fits under the support's ``clearance`` (m: a shelf above); at least
    :data:`MIN_RETREAT` where that fits."""
    want = max(MIN_RETREAT, object_height + HAND_BELOW_PALM + RETREAT_CLEARANCE - palm_height)
    return max(0.0, min(want, headroom(palm_height, clearance)))


def headroom(palm_height: float, clearance: float) -> float:
    """How far (m) the hand can rise from a palm height (m, above the support) and still fit,
    with the retreat clearance, under the support's ``clearance`` (m: a shelf above)."""
    return clearance - HAND_BELOW_PALM - RETREAT_CLEARANCE - palm_height


@dc.dataclass(frozen=True)
class Segment:
    """One piece of tau: arm waypoints ``q`` (n, 7) rad, played as a piecewise-linear joint path
    with the hand at ``preshape`` (for ``"close"`` and ``"open"``, q is (1, 7) and the preshape is
    the one reached at the segment's end). ``pushed``: the object the hand pushes in it (it moves
    as the quasi-static model predicts); ``held``: the object in the hand (it moves with the hand).
    ``speed``: the hand's nominal speed (m/s) or, for joint moves, rad/s of the joint path."""

    q: np.ndarray
    preshape: Preshape
    label: str
    pushed: str | None = None
    held: str | None = None

    def __post_init__(self) -> None:
        q = np.atleast_2d(np.asarray(self.q, dtype=float))
        if q.ndim != 2 or q.shape[1] != 7 or len(q) == 0 or not np.all(np.isfinite(q)):
            raise InputError(f"segment {self.label!r}: q must be (n, 7) finite joint angles")
        if self.label not in SEGMENT_LABELS:
            raise InputError(f"segment label {self.label!r} not one of {SEGMENT_LABELS}")
        object.__setattr__(self, "q", q)


@dc.dataclass(kw_only=True)
class ActionPlan(PlanResult):
    """A planned action or a failure with its ``reason``.

    ``action``: one of :data:`ACTION_KINDS`; ``object``: the manipulated object (None for GoTo);
    ``segments``: tau; ``nu``: (k, n, 3) planar pose samples X_WO of the object at k steps of the
    action (the first: its uncertainty samples at the start; empty for GoTo); ``in_hand``: the
    object ends in the hand (then ``X_HO``, its pose in the hand frame H, is set); ``volume``:
    Volume(robot, tau) + Volume(o, nu) (None where not computed yet: :meth:`full_volume`);
    ``penetrated``: the movable objects (besides ``object``) it may disturb.
    """

    action: str = ""
    object: str | None = None
    segments: list[Segment] = dc.field(default_factory=list)
    nu: np.ndarray = dc.field(default_factory=lambda: np.zeros((0, 0, 3)))
    in_hand: bool = False
    X_HO: RigidTransform | None = None
    volume: Volume | None = None
    #: Builds ``volume`` on first use (:meth:`full_volume`): only a plan that recurses needs it for
    #: the NGR, and many planned actions are never used (measured: most of the robot-volume time).
    volume_fn: Callable[[], Volume] | None = dc.field(default=None, repr=False, compare=False)
    penetrated: list[str] = dc.field(default_factory=list)
    #: Free-form facts for replays and reports (push distance, direction, placement support, ...).
    info: dict = dc.field(default_factory=dict)

    def full_volume(self) -> Volume | None:
        """Volume(robot, tau) + Volume(o, nu), built now if it was left to :attr:`volume_fn`."""
        if self.volume is None and self.volume_fn is not None:
            self.volume, self.volume_fn = self.volume_fn(), None
        return self.volume

    @property
    def q_start(self) -> np.ndarray:
        return self.segments[0].q[0]

    @property
    def q_end(self) -> np.ndarray:
        return self.segments[-1].q[-1]

    @property
    def final_samples(self) -> np.ndarray:
        """nu[-1]: the object's pose samples at the end (n, 3) (empty when none)."""
        return self.nu[-1] if len(self.nu) else np.zeros((0, 3))

    @property
    def joint_path(self) -> np.ndarray:
        """Every arm waypoint of tau in order (m, 7), repeated ends dropped."""
        qs = [self.segments[0].q[:1]] if self.segments else []
        for seg in self.segments:
            qs.append(seg.q if not len(qs) or not np.allclose(seg.q[0], qs[-1][-1]) else seg.q[1:])
        return np.concatenate(qs) if qs else np.zeros((0, 7))


def failed(action: str, obj: str | None, reason: str, timings: dict[str, float] | None = None
           ) -> ActionPlan:
    """An action's failure with its reason."""
    return ActionPlan(success=False, reason=reason, planner=action, action=action, object=obj,
                      timings=dict(timings or {}))


# ---------------------------------------------------------------------------------------------
# goals


@dc.dataclass(frozen=True)
class InHand:
    """G: the object held in the hand at the end of the action."""

    def describe(self) -> str:
        return "in the hand"


@dc.dataclass(frozen=True)
class PoseGoal:
    """G: planar poses on ``support`` ("FURNITURE/SUPPORT") within ``tol_xy`` (m) of (x, y) and,
    unless the object is round (``tol_theta`` = pi), within ``tol_theta`` (rad) of theta."""

    pose: tuple[float, float, float]
    support: str
    tol_xy: float = 0.03
    tol_theta: float = math.pi

    def contains(self, samples: np.ndarray) -> bool:
        s = np.atleast_2d(samples)
        d = np.hypot(s[:, 0] - self.pose[0], s[:, 1] - self.pose[1])
        dth = np.abs((s[:, 2] - self.pose[2] + np.pi) % (2 * np.pi) - np.pi)
        return bool(np.all(d <= self.tol_xy + 1e-9) and np.all(dth <= self.tol_theta + 1e-9))

    def describe(self) -> str:
        x, y, _ = self.pose
        return f"within {self.tol_xy * 100:.0f} cm of ({x:.2f}, {y:.2f}) on {self.support}"


@dc.dataclass(frozen=True)
class AwayGoal:
    """G = StablePoses(o) - NGR: any stable pose on a support of the scene whose object volume
    misses ``ngr`` (and the other objects, which the actions check through FindPenetrated)."""

    ngr: Volume

    def describe(self) -> str:
        return "out of the negative goal region"


Goal = InHand | PoseGoal | AwayGoal


# ---------------------------------------------------------------------------------------------
# a whole plan


@dc.dataclass(kw_only=True)
class PlanningStep:
    """One Reconfigure call that planned an action (for replays and the tutorial's timeline):
    the object, the goal it was given, the NGR it was given (None at the first step) and the
    action (with its GoTo to the next action) it chose."""

    object: str
    goal: Goal
    ngr: Volume | None
    action: ActionPlan
    goto: ActionPlan | None
    depth: int


@dc.dataclass(kw_only=True)
class RearrangementPlan(PlanResult):
    """A rearrangement plan (``planner``: "pushing" or "pick_and_place") or a failure saying which
    object could not be moved and why.

    ``steps``: the actions in execution order, GoTos included, from the initial arm
    configuration (the first step starts there); ``moved``: the objects moved, in execution order
    (the goal object last); ``planning_steps``: the Reconfigure calls of the successful branch in
    planning order (the goal object's first), with the NGR each was given; ``nodes``: Reconfigure
    calls made in all; ``setup_s``: the context's construction (models, checker, volumes), not in
    ``timings["total"]``; ``timings`` also holds planning seconds per action kind."""

    goal_object: str = ""
    goal: Goal | None = None
    steps: list[ActionPlan] = dc.field(default_factory=list)
    moved: list[str] = dc.field(default_factory=list)
    planning_steps: list[PlanningStep] = dc.field(default_factory=list)
    nodes: int = 0
    setup_s: float = 0.0
    #: On failure: the object that could not be moved (None if the failure is not about one).
    failed_object: str | None = None

    @property
    def actions(self) -> list[ActionPlan]:
        """The manipulation actions (GoTos left out), in execution order."""
        return [s for s in self.steps if s.action != "goto"]
