"""Connected-components planner (thesis Algorithm 3).

Objects interact only through accessibility (a blocker and what it blocks) and
joint occlusion (the occluders of one volume). In the graph with those edges,
objects of different connected components never change each other's revealed
volume or accessibility, so:

1. split the objects into connected components;
2. plan each component alone with A* (exact, small state spaces);
3. merge the component sequences: repeatedly take, over all components, the
   prefix of a remaining sequence with the largest collective utility
   ``sum V / sum T`` (volume revealed by the prefix per second spent on it),
   append it and drop it from its sequence. Tie-break: among prefixes of one
   sequence with the same utility the longest; between components the one
   listed first (smallest object index). Equal-utility blocks can be swapped
   without changing eq. 5.1, so the tie-break changes the order, not E.

This is the series-parallel merge of scheduling theory (Sidney): every
maximal-utility prefix of a component is a block of an optimal schedule, so
the merge is optimal whenever the component orders are.
"""

from __future__ import annotations

import dataclasses as dc

import numpy as np

from drake_push.planning.search.astar import DEFAULT_LIMITS, AStarLimits, astar
from drake_push.planning.search.problem import SearchProblem, complete_order, revealed_per_step

#: Relative tolerance for ties in collective utility.
TIE_RTOL = 1e-9


@dc.dataclass(frozen=True)
class ComponentsResult:
    """Algorithm 3 internals (object indices, component sizes); :func:`~.planners.solve`
    returns the SearchPlan."""

    order: list[int] | None
    failure: str | None
    component_sizes: list[int]
    expanded: int


def components_plan(problem: SearchProblem, limits: AStarLimits = DEFAULT_LIMITS) -> ComponentsResult:
    """Arrangement (object indices) by Algorithm 3, or a failure naming the component."""
    comps = problem.components()
    sizes = [len(c) for c in comps]
    has_volume = problem.occluders.any(axis=0)  # objects that occlude something
    sequences: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []  # (objects, gains, times)
    expanded = 0
    for comp in comps:
        objs = np.array(comp)
        if not has_volume[objs].any():
            sub_order = _topological(problem, comp)
            sequences.append((np.array(sub_order), np.zeros(len(comp)), problem.times[sub_order]))
            continue
        sub = problem if len(comp) == problem.n else problem.subproblem(comp)
        res = astar(sub, limits)
        expanded += res.expanded
        if res.order is None:
            names = ", ".join(sub.names)
            return ComponentsResult(None, f"component {{{names}}}: {res.failure}", sizes, expanded)
        gains = revealed_per_step(sub, res.order) * sub.total_volume
        sequences.append((objs[res.order], gains, sub.times[res.order]))
    return ComponentsResult(merge_by_utility(sequences), None, sizes, expanded)


def merge_by_utility(sequences: list[tuple[np.ndarray, np.ndarray, np.ndarray]]) -> list[int]:
    """Merge fixed sequences (objects, revealed volume per step, time per step)
    by repeatedly taking the prefix of largest collective utility."""
    heads = [0] * len(sequences)
    total = sum(len(s[0]) for s in sequences)
    order: list[int] = []
    while len(order) < total:
        best_c, best_len, best_u = -1, 0, -np.inf
        for c, (objs, gains, times) in enumerate(sequences):
            h = heads[c]
            if h == len(objs):
                continue
            utility = np.cumsum(gains[h:]) / np.cumsum(times[h:])
            u_max = utility.max()
            length = int(np.flatnonzero(utility >= u_max - TIE_RTOL * abs(u_max))[-1]) + 1
            if u_max > best_u + TIE_RTOL * abs(best_u) or best_c < 0:
                best_c, best_len, best_u = c, length, u_max
        objs = sequences[best_c][0]
        order.extend(int(o) for o in objs[heads[best_c]:heads[best_c] + best_len])
        heads[best_c] += best_len
    return order


def _topological(problem: SearchProblem, comp: list[int]) -> list[int]:
    """An accessible order of a component that reveals nothing (blockers first)."""
    outside = 0
    for o in range(problem.n):
        if o not in comp:
            outside |= 1 << o
    full = complete_order(problem, [o for o in range(problem.n) if outside >> o & 1])
    return full[problem.n - len(comp):]
