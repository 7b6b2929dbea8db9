"""The values planner systems exchange on their abstract ports: the object estimates they read
and the plan status they write. One definition for every planner system (straight push,
push-grasp, clutter-grasp, rearrangement, object search), so that a diagram can connect any
estimator to any planner and read any planner's status the same way."""

from __future__ import annotations

import dataclasses as dc

import numpy as np

from drake_push.estimation.filters import Belief


@dc.dataclass(frozen=True)
class ObjectEstimates:
    """Current pose estimates of the scene's objects, by object name: each a :class:`Belief`
    (planar X_WO particles (N, 3) in m, m, rad, and normalised weights). An object known
    exactly is a one-particle belief; an object absent from ``beliefs`` is unknown to the
    sender (the planner keeps its last estimate). ``stamp`` counts the sender's updates, so a
    planner can tell a new estimate from a repeated one without comparing arrays."""

    beliefs: dict[str, Belief] = dc.field(default_factory=dict)
    stamp: int = 0

    @staticmethod
    def exact(poses: dict[str, np.ndarray], stamp: int = 0) -> ObjectEstimates:
        """Estimates of objects whose poses are known exactly (one particle each)."""
        return ObjectEstimates(
            {name: Belief(np.asarray(X, dtype=float).reshape(1, 3), np.ones(1)) for name, X in poses.items()},
            stamp,
        )

    def mean(self, name: str) -> np.ndarray:
        """The weighted mean planar pose of ``name`` (KeyError when it has no estimate)."""
        return self.beliefs[name].mean()


@dc.dataclass(frozen=True)
class PlanStatus:
    """What a planner system reports on its ``plan_status`` port.

    ``action``: the action being executed ("" before the first plan, "done" after the last,
    "hold" after a failure). ``ok``: False when the last planning call found no plan; then
    ``reason`` says why, and the system holds the arm where it was measured. ``replans``:
    planning calls after the first. ``finished``: the plan ran to its end (or the planner gave
    up). ``plan_s``: wall-clock seconds of every planning call so far, the first one first."""

    action: str = ""
    ok: bool = True
    reason: str = ""
    replans: int = 0
    finished: bool = False
    plan_s: tuple[float, ...] = ()
