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
import heapq

import numpy as np

from drake_push.planning.search.astar import DEFAULT_LIMITS, AStarLimits, astar
from drake_push.planning.search.problem import SearchProblem, revealed_per_step, set_bits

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
    # The volumes of each component (those of its objects' first occluder), found once for all.
    comp_of = np.empty(problem.n, dtype=np.int64)
    for c, comp in enumerate(comps):
        comp_of[comp] = c
    volume_comp = comp_of[problem.occluders.argmax(axis=1)]
    by_comp = np.argsort(volume_comp, kind="stable")
    bounds = np.searchsorted(volume_comp[by_comp], np.arange(len(comps) + 1))
    for c, comp in enumerate(comps):
        objs = np.array(comp)
        if not has_volume[objs].any():
            sub_order = _topological(problem, comp)
            sequences.append((np.array(sub_order), np.zeros(len(comp)), problem.times[sub_order]))
            continue
        rows = by_comp[bounds[c]:bounds[c + 1]]
        sub = problem if len(comp) == problem.n else problem.subproblem(comp, rows)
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
    by repeatedly taking the prefix of largest collective utility.

    Each sequence splits on its own into blocks (its largest-utility prefix, then that of the
    rest, ...), whose utilities do not increase along the sequence; the merge then takes the
    head blocks in order of utility, ties to the sequence listed first. With a heap of the head
    blocks that is O(B log k) for B blocks of k sequences, plus the splitting, O(L^2) for a
    sequence of length L (the components, which A* solves, are small).
    """
    blocks = [_blocks(gains, times) for _, gains, times in sequences]
    heap = [(-b[0][0], c, 0) for c, b in enumerate(blocks) if b]
    heapq.heapify(heap)
    order: list[int] = []
    while heap:
        _, c, k = heapq.heappop(heap)
        _, start, stop = blocks[c][k]
        order.extend(int(o) for o in sequences[c][0][start:stop])
        if k + 1 < len(blocks[c]):
            heapq.heappush(heap, (-blocks[c][k + 1][0], c, k + 1))
    return order


def _blocks(gains: np.ndarray, times: np.ndarray) -> list[tuple[float, int, int]]:
    """(utility, start, stop) of the successive largest-utility prefixes of one sequence (the
    longest among those within TIE_RTOL of the largest)."""
    out: list[tuple[float, int, int]] = []
    h, n = 0, len(gains)
    while h < n:
        utility = np.cumsum(gains[h:]) / np.cumsum(times[h:])
        u_max = float(utility.max())
        length = int(np.flatnonzero(utility >= u_max - TIE_RTOL * abs(u_max))[-1]) + 1
        out.append((u_max, h, h + length))
        h += length
    return out


def _topological(problem: SearchProblem, comp: list[int]) -> list[int]:
    """An accessible order of a component that reveals nothing (blockers first): each object as
    soon as its blockers are gone, lowest index first (as :func:`complete_order` would, after
    every other object), in O(m log m) for m objects and their blocker edges."""
    members = set(comp)
    waiting = {o: 0 for o in comp}
    unblocks: dict[int, list[int]] = {o: [] for o in comp}
    for o in comp:
        for b in set_bits(problem.blocked_by[o]):
            if b in members:  # a component holds its blockers; the check keeps this local
                waiting[o] += 1
                unblocks[b].append(o)
    ready = [o for o in comp if waiting[o] == 0]
    heapq.heapify(ready)
    order: list[int] = []
    while ready:
        o = heapq.heappop(ready)
        order.append(o)
        for nxt in unblocks[o]:
            waiting[nxt] -= 1
            if waiting[nxt] == 0:
                heapq.heappush(ready, nxt)
    return order
