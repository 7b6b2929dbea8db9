"""One entry point for the four planners: :func:`solve` returns a :class:`SearchPlan`."""

from __future__ import annotations

import time

import numpy as np

from drake_push.core.errors import InputError
from drake_push.planning.search.astar import DEFAULT_LIMITS, AStarLimits, astar
from drake_push.planning.search.components import components_plan
from drake_push.planning.search.greedy import greedy_order, random_order
from drake_push.planning.search.problem import SearchPlan, SearchProblem, expected_time

#: Planner names, in the order ``--algorithm all`` runs them.
ALGORITHMS: tuple[str, ...] = ("random", "greedy", "astar", "cc")


def solve(
    problem: SearchProblem,
    algorithm: str,
    seed: int = 0,
    limits: AStarLimits = DEFAULT_LIMITS,
) -> SearchPlan:
    """Plan an arrangement with ``algorithm`` (one of :data:`ALGORITHMS`).

    ``seed`` drives ``random``; ``limits`` bound ``astar`` and the A* runs
    inside ``cc``. A planner that gives up returns a plan with ``success`` False and
    the ``reason``.
    """
    if algorithm not in ALGORITHMS:
        raise InputError(f"unknown algorithm {algorithm!r} (choose from {', '.join(ALGORITHMS)}, all)")
    t0 = time.perf_counter()
    stats: dict = {}
    failure = None
    order: list[int] | None
    if algorithm == "random":
        order = random_order(problem, np.random.default_rng(seed))
    elif algorithm == "greedy":
        order = greedy_order(problem)
    elif algorithm == "astar":
        res = astar(problem, limits)
        order, failure = res.order, res.failure
        stats = {"expanded": res.expanded, "generated": res.generated}
    else:
        res_cc = components_plan(problem, limits)
        order, failure = res_cc.order, res_cc.failure
        stats = {"component_sizes": res_cc.component_sizes, "expanded": res_cc.expanded}
    e = expected_time(problem, order) if order is not None else None
    elapsed = time.perf_counter() - t0
    names = tuple(problem.names[i] for i in order) if order is not None else None
    return SearchPlan(success=failure is None, reason=failure or "", planner=algorithm,
                      timings={"total": elapsed}, order=names, expected_time=e, stats=stats)
