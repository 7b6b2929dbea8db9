"""What every planner returns: a plan, or a failure that says why.

Planners do not raise for an ordinary "no solution". They return a result
with ``success`` False and a ``reason`` naming the stage and the cause (no
capture, IK failed, the hand's sweep hits an obstacle, an A* limit). Each
planner's result type subclasses :class:`PlanResult` and adds the plan's
parts (hand poses and arm configurations and the push distance of a grasp;
the order of removals of a search plan). Bad input is another matter: it
raises :class:`~drake_push.core.errors.InputError`.
"""

from __future__ import annotations

import dataclasses as dc


@dc.dataclass(kw_only=True)
class PlanResult:
    """The fields every planner's result has.

    ``timings`` holds wall-clock seconds by stage (``"total"`` for the whole
    call); benchmarks read planning time from it.
    """

    success: bool
    reason: str = ""
    planner: str = ""
    timings: dict[str, float] = dc.field(default_factory=dict)

    @property
    def planning_s(self) -> float:
        """Wall-clock seconds of the whole planning call (0 where it was not timed)."""
        return float(self.timings.get("total", 0.0))
