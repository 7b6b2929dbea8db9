"""Object search by manipulation (thesis ch. 5).

* :mod:`.problem`: the abstract problem (removal times, accessibility, jointly
  occluded volumes), its JSON form, and the expected time of eq. 5.1;
* :mod:`.greedy`, :mod:`.astar`, :mod:`.components`: the random, greedy, A*
  and connected-components planners, behind :func:`.planners.solve`, which returns
  a :class:`.problem.SearchPlan` (a :class:`drake_push.planning.result.PlanResult`);
* :mod:`.geometry`: real scenes (objects on a table, a pinhole camera) turned
  into the abstract problem by ray casting and straight reaches;
* ``drake-push search solve`` and ``search scene`` live in :mod:`drake_push.cli.search`.
"""

from drake_push.planning.search.astar import AStarLimits
from drake_push.planning.search.planners import ALGORITHMS, solve
from drake_push.planning.search.problem import (
    SearchPlan,
    SearchProblem,
    expected_time,
    expected_times,
)

__all__ = ["ALGORITHMS", "AStarLimits", "SearchPlan", "SearchProblem", "expected_time",
           "expected_times", "solve"]
