"""What the push-grasp and static-grasp planners return, and how they explain a failure."""

from __future__ import annotations

import collections
import dataclasses as dc
import math
import time

import numpy as np

from drake_push.core.robot_facts import Preshape
from drake_push.planning.arm_check import ArmCheck, ArmChecks
from drake_push.planning.grasp_candidates import HandCandidate
from drake_push.planning.result import PlanResult

#: Stages of a candidate, in order; a failure reports the deepest one reached.
STAGES = ("capture", "hand_sweep", "object_sweep", "ik", "arm_collision", "approach")


@dc.dataclass(kw_only=True)
class GraspPlan(PlanResult):
    """A grasp plan (``planner`` "pg": push-grasp, "tsr": static grasp) or a failure that says why.

    Poses: ``X_Wh_start`` / ``X_Wh_end`` are planar hand poses (x, y, theta) of
    frame h (palm centre, x = push direction) in W; ``X_WH`` the 3-D hand poses
    at the IK waypoints, ``q_arm`` the arm configurations there (rad). ``timings``:
    "total" (wall-clock) and "cpu" (this process's CPU time: the wall time on an unloaded core).
    """

    direction: float = 0.0
    preshape: Preshape | None = None
    aperture: float = 0.0
    offset: float = 0.0
    push_distance: float = 0.0
    X_Wh_start: np.ndarray = dc.field(default_factory=lambda: np.zeros(3))
    X_Wh_end: np.ndarray = dc.field(default_factory=lambda: np.zeros(3))
    X_WH: list = dc.field(default_factory=list)
    q_arm: np.ndarray = dc.field(default_factory=lambda: np.zeros((0, 7)))
    candidates: int = 0
    arm_tries: int = 0
    failures: dict[str, int] = dc.field(default_factory=dict)
    #: predicted motion of the goal object's samples: (n, k, 3) X_WO along the push
    predicted_motion: np.ndarray | None = None
    #: the fraction of the goal samples the plan's capture region had to hold (1: all of them)
    capture_fraction: float = 1.0

    @property
    def planning_cpu_s(self) -> float:
        """CPU seconds of this process while planning."""
        return float(self.timings.get("cpu", 0.0))


def timings_since(start: float, cpu: float) -> dict[str, float]:
    """The wall-clock ("total") and CPU ("cpu") seconds since ``time.perf_counter()`` was ``start``
    and ``time.process_time()`` was ``cpu``."""
    return {"total": time.perf_counter() - start, "cpu": time.process_time() - cpu}


class Failures:
    """Failed candidates counted per stage; the reason of the best one of the deepest stage."""

    def __init__(self) -> None:
        self.counts: collections.Counter[str] = collections.Counter()
        self.deepest = -1
        self.score = math.inf
        self.example = ""

    def add(self, stage: str, reason, score: float = 0.0) -> None:
        """Count a failure; ``reason`` is a string or a callable giving it (built only when
        this failure becomes the reported example)."""
        self.counts[stage] += 1
        depth = STAGES.index(stage)
        if depth > self.deepest or (depth == self.deepest and score < self.score):
            self.deepest, self.score = depth, score
            self.example = reason() if callable(reason) else reason

    def summary(self, what: str) -> str:
        if self.deepest < 0:
            return f"no {what} candidates"
        return f"no {what} plan; deepest failure: {self.example}"

    def failed_plan(self, kind: str, what: str, n: int, arm: ArmChecks, start: float, cpu: float
                    ) -> GraspPlan:
        """The failure of a search of ``n`` candidates: why, and what it cost."""
        return GraspPlan(planner=kind, success=False, reason=self.summary(what), candidates=n,
                         arm_tries=arm.tries, failures=dict(self.counts), timings=timings_since(start, cpu))


def found_plan(kind: str, apertures: dict[Preshape, float], cand: HandCandidate, distance: float,
               X_Wh0: np.ndarray, arm_plan: ArmCheck, n: int, arm: ArmChecks, fails: Failures, start: float,
               cpu: float) -> GraspPlan:
    """The successful plan of a candidate: the hand moves ``distance`` along its direction."""
    X_Wh_end = X_Wh0.copy()
    X_Wh_end[:2] += distance * np.array([math.cos(cand.direction), math.sin(cand.direction)])
    plan = GraspPlan(planner=kind, success=True, direction=cand.direction, preshape=cand.preshape,
                     aperture=apertures[cand.preshape], offset=cand.offset, push_distance=distance,
                     X_Wh_start=X_Wh0, X_Wh_end=X_Wh_end, X_WH=arm_plan.X_WH, q_arm=arm_plan.q, candidates=n,
                     arm_tries=arm.tries, failures=dict(fails.counts))
    plan.timings = timings_since(start, cpu)
    return plan
