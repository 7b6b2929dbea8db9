"""Decisions of a push-grasp under contact feedback (thesis ch. 6.1, Fig. 6.1), and the
precondition test of the planner systems: pure computation, no Drake systems.

A push-grasp planned for a wide belief needs a long push D; once the fingertips feel the
object the belief shrinks and the push it needs from where the hand is, d', is shorter. During
the push, :meth:`FeedbackPush.check` takes the current belief (world-frame particles and
weights), puts every particle in the hand frame h at the hand's current place on the line, and
asks the plan's capture region (precomputed once per plan; one vectorised query, microseconds)
for each particle's minimum push distance from there:

* every particle (weight fraction at least ``stop_fraction``) captured by the rest of the
  planned push (``tolerance`` m more allowed): the push's end moves to the largest such distance
  (never beyond the planned end, and it never moves out again), and the push stops when the
  hand reaches it ("stop");
* the captured weight below ``replan_fraction`` (or, at the push's planned end, below
  ``stop_fraction``): the belief has left what the remaining push can capture, so the hand
  backs off and the planner plans again from the belief ("replan");
* otherwise the push goes on to its current end ("push").

Distances are along the push line from its start (m); poses planar (x, y, theta: m, m, rad).
"""

from __future__ import annotations

import dataclasses as dc
import math

import numpy as np

from drake_push.capture.region import CaptureRegion
from drake_push.core import se2
from drake_push.core.errors import InputError

#: Push fraction checks: "push" on, "stop" here (every sample captured), "replan" (back off).
PUSH, STOP, REPLAN = "push", "stop", "replan"


@dc.dataclass(frozen=True)
class PushCheck:
    """One feedback check: the action, the belief's weight the remaining push captures, the push
    (m, from the hand's current place) that captures all of it (nan when nothing is captured),
    and the push's end along its line (m from its start) after the check."""

    action: str
    captured: float
    needed: float
    end: float


@dc.dataclass(frozen=True)
class FeedbackPush:
    """A push-grasp under way: its capture region, the hand's start pose X_Wh0 (the push along
    its theta), the planned distance D (m), and the fractions that stop or abandon it.
    ``end`` is the push's current end (m along the line, at most D). A particle's needed push
    is asked of the region from ``lag`` m back along the line, less ``lag``."""

    region: CaptureRegion
    X_Wh0: np.ndarray
    distance: float
    stop_fraction: float = 1.0
    replan_fraction: float = 0.5
    end: float = math.nan
    #: m a particle may sit inside the hand and still count as touching it: an estimate is an
    #: update old while the hand moves on, and contact is read within the sensors' distance.
    lag: float = 0.0
    #: m a particle's needed push may exceed the remaining push and still count as captured by
    #: it (for the replan and stop decisions; the stop point itself is the needed push): e.g. the
    #: region's PUSH_MARGIN, the safety push its distances add beyond what the model needs.
    tolerance: float = 0.0

    def __post_init__(self) -> None:
        if not 0.0 <= self.replan_fraction <= self.stop_fraction <= 1.0:
            raise InputError("feedback push: need 0 <= replan_fraction <= stop_fraction <= 1, got "
                             f"{self.replan_fraction} and {self.stop_fraction}")
        if not math.isfinite(self.end):
            object.__setattr__(self, "end", float(self.distance))

    def hand_pose(self, s: float) -> np.ndarray:
        """Planar hand pose X_Wh after ``s`` m of the push."""
        X = np.asarray(self.X_Wh0, dtype=float).copy()
        X[:2] += s * np.array([math.cos(X[2]), math.sin(X[2])])
        return X

    def needed(self, s: float, particles: np.ndarray) -> np.ndarray:
        """(N,) the push (m) from ``s`` m along the line that captures each particle X_WO (N, 3)
        (inf where no push up to the region's D_max does)."""
        X_hO = se2.relative(self.hand_pose(s - self.lag), np.asarray(particles, dtype=float).reshape(-1, 3))
        return np.maximum(self.region.min_push_distance(X_hO) - self.lag, 0.0)

    def check(self, s: float, particles: np.ndarray, weights: np.ndarray | None = None
              ) -> tuple[PushCheck, FeedbackPush]:
        """The decision after ``s`` m of the push for the belief (particles (N, 3), weights (N,),
        uniform when None), and the push with its end moved in where every sample is captured."""
        d = self.needed(s, particles)
        w = np.full(len(d), 1.0 / len(d)) if weights is None else np.asarray(weights, dtype=float)
        w = w / w.sum()
        inside = d <= self.distance - s + self.tolerance + 1e-9  # what the rest of the push captures
        captured = float(w[inside].sum())
        needed = float(d[inside].max()) if inside.any() else math.nan
        end = self.end
        if inside.any() and captured >= self.stop_fraction - 1e-9:
            end = min(end, s + needed)
        at_end = s >= self.distance - 1e-9
        if captured < self.replan_fraction - 1e-12 or (at_end and captured < self.stop_fraction - 1e-9):
            action = REPLAN
        elif s >= end - 1e-9:
            action = STOP
        else:
            action = PUSH
        return PushCheck(action, captured, needed, end), dc.replace(self, end=end)


def captured_fraction(region: CaptureRegion, X_Wh0: np.ndarray, distance: float, particles: np.ndarray,
                      weights: np.ndarray | None = None) -> float:
    """The weight of a belief that a push of ``distance`` m from X_Wh0 captures."""
    d = FeedbackPush(region, X_Wh0, distance).needed(0.0, particles)
    w = np.full(len(d), 1.0) if weights is None else np.asarray(weights, dtype=float)
    w = w / w.sum()
    return float(w[d <= distance + 1e-9].sum())


def moved_beyond(planned: np.ndarray, estimate: np.ndarray, tol_xy: float, tol_theta: float) -> bool:
    """Whether an estimated pose X_WO left a plan's precondition: farther than ``tol_xy`` (m) or
    turned more than ``tol_theta`` (rad) from the pose the plan was made for."""
    planned, estimate = np.asarray(planned, dtype=float), np.asarray(estimate, dtype=float)
    return bool(np.hypot(*(estimate[:2] - planned[:2])) > tol_xy
                or abs(float(se2.wrap(estimate[2] - planned[2]))) > tol_theta)
