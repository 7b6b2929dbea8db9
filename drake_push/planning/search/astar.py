"""Exact arrangement by A* over the sets of removed objects (thesis 5.5).

A state is the bitmask S of removed objects; removing an accessible object o
costs ``T(o) * (1 - revealed(S) / V)`` (the incremental form of eq. 5.1), so
the cheapest path from the empty set to a state that reveals every volume is
an optimal arrangement; the objects left over reveal nothing more and are
appended in an accessible order.

Heuristic (admissible and consistent). From S, relax the problem as the thesis
does: forget accessibility, and hand each unrevealed volume to its remaining
occluders, split equally (a volume is found no earlier than any of its
occluders is removed, so any convex split of it gives a lower bound). Without
accessibility and joint occlusion greedy is optimal (thesis 5.4: Smith's rule,
largest utility first), so the relaxed optimum is the cost of the utility
order. That bound is weak for a jointly occluded volume, which needs *all* of
its remaining occluders gone: ``sum_v P_v * sum_{o occluding v} T(o)`` is a
second lower bound, and the heuristic is the larger of the two. Both drop by
at most the edge cost along an edge, so the first goal popped is optimal.

Each expansion evaluates its new successors: in plain Python on bitmasks for
ordinary problems (a handful of states per expansion, where numpy's call
overhead dominates), together with numpy for wide ones (their remaining-occluder
counts are one (m x n) @ (n x K) product); both give the same numbers.

Limits (:class:`AStarLimits`): the number of objects (bitmask state space
2^n), the number of states kept in memory, and the wall-clock time. Past any
of them the search stops and says which one, instead of raising or running on.
"""

from __future__ import annotations

import dataclasses as dc
import heapq
import math
import time

import numpy as np

from drake_push.planning.search.problem import SearchProblem, complete_order


@dc.dataclass(frozen=True)
class AStarLimits:
    """Where A* gives up (with a reason, never an exception).

    Attributes:
        max_objects: objects in one A* problem (the state space is 2^n subsets).
        max_states: states kept in memory (about 0.3 kB each).
        max_seconds: wall-clock planning time, seconds.
    """

    max_objects: int = 24
    max_states: int = 1_000_000
    max_seconds: float = 60.0


#: The most objects A* can take at all: states are int64 bitmasks (bit 63 is the sign), whatever
#: ``max_objects`` says; :func:`astar` gives up on more.
MAX_OBJECTS = 62


DEFAULT_LIMITS = AStarLimits()


@dc.dataclass(frozen=True)
class AStarResult:
    """A* internals (object indices, counters); :func:`~.planners.solve` returns the SearchPlan."""

    order: list[int] | None
    cost: float | None
    failure: str | None
    expanded: int
    generated: int


class _Evaluator:
    """Remaining probability, goal flag and heuristic of batches of states."""

    def __init__(self, problem: SearchProblem) -> None:
        self.T = problem.times
        self.P = problem.probabilities
        self.M = problem.occluders.astype(np.float64)  # (K, n)
        self.MT = np.ascontiguousarray(self.M.T)  # (n, K)
        self.inv_T = 1.0 / self.T
        self.bits = np.int64(1) << np.arange(problem.n, dtype=np.int64)

    def __call__(self, states: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        keep = ((states[:, None] & self.bits[None, :]) == 0).astype(np.float64)  # (m, n) in place
        counts = keep @ self.MT  # (m, K) remaining occluders of each volume
        unrevealed = counts > 0
        pu = unrevealed * self.P  # (m, K)
        p_rem = pu.sum(axis=1)
        # Relaxation 1: split each volume over its remaining occluders, Smith's rule.
        # Removed objects get W = 0 and T = 0, so where they sort does not matter.
        W = ((pu / np.maximum(counts, 1.0)) @ self.M) * keep  # (m, n)
        Tk = self.T * keep
        order = np.argsort(-(W * self.inv_T), axis=1)
        rows = np.arange(len(states))[:, None]
        Ts, Ws = Tk[rows, order], W[rows, order]
        h_split = np.einsum("ij,ij->i", Ws, np.cumsum(Ts, axis=1))
        # Relaxation 2: a volume waits for all of its remaining occluders.
        h_joint = np.einsum("ij,ij->i", pu, Tk @ self.MT)
        done = ~unrevealed.any(axis=1)
        return p_rem, np.maximum(h_split, h_joint), done

    def many(self, states: list[int]) -> list[tuple[float, float, bool]]:
        p, h, d = self(np.array(states, dtype=np.int64))
        return list(zip(p.tolist(), h.tolist(), d.tolist(), strict=True))


class _ScalarEvaluator:
    """The same three quantities as :class:`_Evaluator`, one state at a time in
    plain Python: for the few states a typical expansion creates, cheaper than
    numpy's per-call overhead."""

    def __init__(self, problem: SearchProblem) -> None:
        self.T = problem.times.tolist()
        self.inv_T = [1.0 / t for t in self.T]
        self.n = problem.n
        self.volumes = [(mask, p, [int(o) for o in np.flatnonzero(row)])
                        for mask, p, row in zip(problem.occluder_masks,
                                                problem.probabilities.tolist(),
                                                problem.occluders, strict=True)]

    def many(self, states: list[int]) -> list[tuple[float, float, bool]]:
        return [self.one(s) for s in states]

    def one(self, s: int) -> tuple[float, float, bool]:
        T = self.T
        W = [0.0] * self.n
        p_rem = h_joint = 0.0
        for mask, p, occ in self.volumes:
            rem = mask & ~s
            if not rem:
                continue
            p_rem += p
            share = p / rem.bit_count()
            t_sum = 0.0
            for o in occ:
                if not s >> o & 1:
                    W[o] += share
                    t_sum += T[o]
            h_joint += p * t_sum
        h_split = t = 0.0
        for _, o in sorted(((w * self.inv_T[o], o) for o, w in enumerate(W) if w > 0.0),
                           reverse=True):
            t += T[o]
            h_split += W[o] * t
        return p_rem, max(h_split, h_joint), p_rem == 0.0


def astar(problem: SearchProblem, limits: AStarLimits = DEFAULT_LIMITS) -> AStarResult:
    """Optimal arrangement (object indices) and its expected time, or a failure."""
    n = problem.n
    max_objects = min(limits.max_objects, MAX_OBJECTS)
    if n > max_objects:
        return AStarResult(None, None, f"A* limit: {n} objects > max_objects={max_objects}"
                           f" (the state space has 2^{n} subsets)", 0, 0)
    t0 = time.perf_counter()
    # numpy pays off only on wide problems; most expansions add two or three states
    evaluate = _Evaluator(problem) if problem.occluders.size > 4096 else _ScalarEvaluator(problem)
    blocked = problem.blocked_by
    T = problem.times.tolist()
    # info[state] = (remaining probability, heuristic, goal?)
    info: dict[int, tuple[float, float, bool]] = {0: evaluate.many([0])[0]}
    g: dict[int, float] = {0: 0.0}
    parent: dict[int, tuple[int, int]] = {0: (-1, -1)}
    closed: set[int] = set()
    heap: list[tuple[float, float, int, int]] = [(info[0][1], 0.0, 0, 0)]
    counter = 1
    expanded = 0
    while heap:
        _, neg_g, _, s = heapq.heappop(heap)
        if s in closed or -neg_g > g[s]:
            continue
        closed.add(s)
        p_s, _, done = info[s]
        if done:
            cost = g[s]
            prefix = []
            while s:
                s, o = parent[s]
                prefix.append(o)
            prefix.reverse()
            return AStarResult(complete_order(problem, prefix), cost, None, expanded, len(g))
        expanded += 1
        if expanded % 256 == 0 and time.perf_counter() - t0 > limits.max_seconds:
            return AStarResult(None, None, f"A* limit: planning time > max_seconds="
                               f"{limits.max_seconds:g} s after {expanded} expansions",
                               expanded, len(g))
        succ = [o for o in range(n) if not s >> o & 1 and blocked[o] & ~s == 0]
        states = [s | 1 << o for o in succ]
        fresh = [x for x in states if x not in info]
        if fresh:
            info.update(zip(fresh, evaluate.many(fresh), strict=True))
        g_s = g[s]
        for o, x in zip(succ, states, strict=True):
            if x in closed:
                continue
            gx = g_s + T[o] * p_s
            if gx < g.get(x, math.inf):
                g[x] = gx
                parent[x] = (s, o)
                heapq.heappush(heap, (gx + info[x][1], -gx, counter, x))
                counter += 1
        if len(g) > limits.max_states:
            return AStarResult(None, None, f"A* limit: more than max_states={limits.max_states}"
                               f" states in memory after {expanded} expansions", expanded, len(g))
    return AStarResult(None, None, "A*: no accessible arrangement reveals every volume",
                       expanded, len(g))
