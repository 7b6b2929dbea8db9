"""Reconfigure (thesis Algorithm 2): the monotone backward search over actions and orderings.

``Reconfigure(o, G, NGR, move, avoid, r)``: for each action of the library (pushing actions before
PickUp), plan it for ``o`` with goal ``G`` and the ``avoid`` objects untouchable, then a GoTo from
its end to ``r`` (the start of the action planned before it, which executes after it) clear of the
object where the action left it; the objects their volume penetrates join ``move``. Plans are
tried best first, fewest objects added to ``move`` first (then earlier alternatives, then library
order), and planned lazily: a plan not made yet counts as adding nothing, so an action that
disturbs nothing ends the search before the kinds after it are planned (where the thesis' order
would first clear what an earlier kind's plan disturbs). When ``move``
is empty this action executes first: a GoTo from the initial arm configuration to its start
completes the plan (objects that GoTo would penetrate join ``move`` instead). Otherwise the
volume joins the NGR, ``o`` joins ``avoid``, and each object of ``move`` in turn is planned
recursively with goal ``StablePoses(i) - NGR`` and ``r`` the start of this action; the first
that succeeds gives the plan, else the next action is tried (backtracking). Each object is moved
at most once (monotone): an object in ``avoid`` is never penetrated.

The search runs twice at most: a narrow pass, where a call skips a plan that leaves the same objects
to move as one whose subtree already failed, and the alternatives after such a plan (another
direction or grasp of the same action rarely frees what the first could not; the ordering one level
up is the likelier fix), then, if that finds nothing within the budget, the whole search (Table
4.1's scene 27: 9 Reconfigure calls -> 5).

The search stops at a :class:`~drake_push.planning.rearrangement.context.Budget` (seconds and
Reconfigure calls). A failure names the object that could not be moved and the reasons of its
actions (the deepest such object of the search).
"""

from __future__ import annotations

import dataclasses as dc
import math
import time
from collections.abc import Callable

import numpy as np

from drake_push.planning.goto import HeldObject
from drake_push.planning.rearrangement.action import ActionPlan, AwayGoal, Goal, InHand, PlanningStep
from drake_push.planning.rearrangement.context import Budget, RearrangementContext
from drake_push.planning.rearrangement.goto_action import plan_goto_action
from drake_push.planning.volumes import Volume

#: An action of the library: ``(ctx, o, G, avoid, skip=k) -> ActionPlan``: its k-th valid plan
#: (k > 0: an alternative, e.g. another pushing direction), or a failure.
Action = Callable[..., ActionPlan]

#: Plans of one action kind tried per Reconfigure call (the first, then alternatives when the
#: search below the first fails).
ALTERNATIVES = 2


@dc.dataclass(frozen=True)
class ActionLibrary:
    """The actions a planner may use: ``grasp`` for a goal of "in the hand", ``movers`` (in order)
    for a pose goal or StablePoses - NGR."""

    name: str
    grasp: tuple[tuple[str, Action], ...]
    movers: tuple[tuple[str, Action], ...]

    def actions(self, goal: Goal) -> tuple[tuple[str, Action], ...]:
        return self.grasp if isinstance(goal, InHand) else self.movers


@dc.dataclass
class _Failure:
    """The deepest object the search could not move, and why."""

    object: str | None = None
    depth: int = -1
    reasons: list[str] = dc.field(default_factory=list)

    def note(self, obj: str, depth: int, reasons: list[str]) -> None:
        if depth >= self.depth:
            self.object, self.depth, self.reasons = obj, depth, list(reasons)

    def text(self) -> str:
        if self.object is None:
            return "no action planned"
        why = "; ".join(dict.fromkeys(self.reasons)) or "no action applies"
        return f"could not move {self.object}: {why}"


@dc.dataclass
class _Candidate:
    """One planned action of a Reconfigure call: the ``action``, the GoTo after it (None where no
    later action starts), the objects then left to ``move`` and, where it would execute first, the
    GoTo from the initial configuration (``first``); or no action, with the ``reason``.
    ``action_failed``: the action itself found nothing (no more plans of its kind), not its GoTos or
    the avoid invariant."""

    action: ActionPlan | None = None
    goto: ActionPlan | None = None
    move: list[str] = dc.field(default_factory=list)
    first: ActionPlan | None = None
    reason: str = ""
    action_failed: bool = False


@dc.dataclass
class SearchResult:
    """The successful branch (execution order: (action, GoTo to the next) pairs, the first with the
    GoTo from the initial configuration prepended) or None, with the failure."""

    steps: list[ActionPlan] | None
    planning_steps: list[PlanningStep]
    failure: _Failure
    stopped: str | None = None


class Reconfigure:
    """One search: the context, the action library and the budget (see the module docstring)."""

    def __init__(self, ctx: RearrangementContext, library: ActionLibrary, budget: Budget) -> None:
        self.ctx, self.library, self.budget = ctx, library, budget
        self.failure = _Failure()
        self.stopped: str | None = None
        self.narrow = False

    def run(self, obj: str, goal: Goal) -> SearchResult:
        # A narrow pass first, then (if it fails within the budget) the whole search; the context's
        # memo keeps the first pass's action plans for the second.
        self.narrow = True
        found = self._reconfigure(obj, goal, None, [], [], None, 0)
        if found is None and not self.stopped:
            self.narrow = False
            found = self._reconfigure(obj, goal, None, [], [], None, 0)
        if found is None:
            return SearchResult(None, [], self.failure, self.stopped)
        steps, planning = found
        return SearchResult(steps, planning[::-1], self.failure, self.stopped)

    def _reconfigure(self, o: str, G: Goal, ngr: Volume | None, move: list[str], avoid: list[str],
                     r: np.ndarray | None, depth: int, r_object: str | None = None):
        self.budget.used_nodes += 1
        reasons: list[str] = []
        entries = list(self.library.actions(G))
        planned: dict[tuple[int, int], _Candidate] = {}

        def candidate(j: int, k: int) -> _Candidate:
            if (j, k) not in planned:
                kind, fn = entries[j]
                planned[j, k] = self._candidate(kind, fn, k, o, G, move, avoid, r, r_object)
            return planned[j, k]

        # Best first over (objects added to move, alternative, library order), planning lazily: a
        # plan not made yet ranks as adding nothing, so an action that disturbs nothing ends the
        # search without planning the kinds after it. (Ranking alternatives as adding what their
        # kind's previous plan adds saved little time and moved more objects: Table 4.1's
        # scene 81, 3 objects for 2.)
        pending = set(move)
        dead: dict[int, int] = {}  # entry -> the first alternative its kind has no plan for
        tried: set[tuple[int, int]] = set()
        failed_moves: set[frozenset[str]] = set()  # what the failed subtrees had to move
        barren: set[tuple[int, int]] = set()  # plans whose subtree failed or would repeat one that did
        while not self.stopped and not self._out_of_budget(reasons):
            best = None
            for j in range(len(entries)):
                for k in range(dead.get(j, ALTERNATIVES)):
                    if (j, k) in tried:
                        continue
                    c = planned.get((j, k))
                    if c is not None and c.action is None:
                        continue
                    if c is None and self.narrow and (j, k - 1) in barren:
                        break  # narrow: its kind's last plan led to a dead end; so would this
                    key = (0 if c is None else len(set(c.move) - pending), k, j)
                    if best is None or key < best:
                        best = key
                    if c is None:
                        break  # its later alternatives rank after this unplanned one
            if best is None:
                break
            _, k, j = best
            fresh = (j, k) not in planned
            c = candidate(j, k)
            if c.action is None:
                if c.action_failed:
                    dead[j] = k  # below any alternative already known to have no plan
                if fresh and (k == 0 or not c.action_failed):
                    reasons.append(c.reason)
                continue
            if fresh and set(c.move) - pending:
                continue  # planned now: it ranks again among the others with what it adds
            tried.add((j, k))
            kind = entries[j][0]
            a, g, move_next = c.action, c.goto, c.move
            if self.narrow and frozenset(move_next) in failed_moves:
                barren.add((j, k))
                continue  # another plan leaving the same objects to move: the whole search's
            step = PlanningStep(object=o, goal=G, ngr=ngr, action=a, goto=g, depth=depth)
            here = [a] if g is None else [a, g]
            if c.first is not None and not move_next:
                return [c.first, *here], [step]
            vol = a.full_volume() if g is None else a.full_volume().union(g.full_volume())
            ngr_next = vol if ngr is None else ngr.union(vol)
            avoid_next = [*avoid, o]
            for i in self._order(move_next):
                sub = self._reconfigure(i, AwayGoal(ngr_next), ngr_next, [n for n in move_next if n != i],
                                        avoid_next, a.q_start, depth + 1, o)
                if sub is not None:
                    steps, planning = sub
                    return [*steps, *here], [*planning, step]
                if self.stopped:
                    break
            reasons.append(f"{kind}: could not clear {', '.join(move_next)} out of its way")
            failed_moves.add(frozenset(move_next))
            barren.add((j, k))
            if self.stopped:
                break
        self.failure.note(o, depth, reasons)
        return None

    def _out_of_budget(self, reasons: list[str]) -> bool:
        """Whether the budget is spent (then the search stops, saying so in ``reasons``)."""
        stop = self.budget.exhausted()
        if stop:
            self.stopped = stop
            reasons.append(stop)
        return bool(stop)

    def _candidate(self, kind: str, action_fn: Action, k: int, o: str, G: Goal, move: list[str],
                   avoid: list[str], r: np.ndarray | None, r_object: str | None) -> _Candidate:
        """The k-th plan of one action kind for ``o`` and, when a later action starts at ``r``, the
        GoTo there (lines 4-8 of Algorithm 2), with the objects left to move; or why not."""
        ctx = self.ctx
        a = self._timed(kind, action_fn, ctx, o, G, avoid, skip=k)
        if not a.success:
            return _Candidate(reason=f"{kind}: {a.reason}", action_failed=True)
        g = None
        if r is not None:  # line 7: GoTo to the start of the next action, clear of o where it is left
            # o where the action left it is an obstacle of the GoTo's collision checks: a box
            # covering every final sample's outline (as simulated: without a sweep's margin for
            # the model's error, which the NGR keeps), not voxels, which would overlap the hand
            # that has just let go of it
            held = HeldObject(o, a.X_HO) if a.in_hand else None
            final = a.info.get("final_simulated", a.final_samples)
            left = None if a.in_hand or not len(final) else {o: final}
            g = self._timed("goto", plan_goto_action, ctx, a.q_end, r, avoid, held=held,
                            near=[r_object] if r_object else [], moved=left, reach=r_object)
            if not g.success:
                return _Candidate(reason=f"{kind}: {g.reason}")
        move_next = list(dict.fromkeys([*move, *a.penetrated, *(g.penetrated if g else [])]))
        move_next = [n for n in move_next if n != o]
        if any(n in avoid for n in move_next):  # the actions check avoidVol; this is the invariant
            return _Candidate(reason=f"{kind}: penetrates an object already planned ({', '.join(move_next)})")
        first = None
        if not move_next:  # this action would execute first: the GoTo from the initial configuration
            first = self._timed("goto", plan_goto_action, ctx, ctx.q_home, a.q_start, avoid, reach=o)
            if not first.success:
                return _Candidate(reason=f"{kind}: from the initial configuration: {first.reason}")
            move_next = [n for n in first.penetrated if n != o]  # reaching o itself is fine
            if any(n in avoid for n in move_next):
                return _Candidate(reason=f"{kind}: the way from the initial configuration is blocked by "
                                         f"{', '.join(move_next)}")
        return _Candidate(action=a, goto=g, move=move_next, first=first)

    def _timed(self, kind: str, fn, *args, **kwargs) -> ActionPlan:
        """``fn(*args, **kwargs)``, its wall-clock seconds added to the context's ``kind`` (the
        kinds are disjoint: a PickUp's own grasp and GoTo count as PickUp, as in thesis Table 4.1)."""
        t0 = time.perf_counter()
        try:
            return fn(*args, **kwargs)
        finally:
            self.ctx.timed(kind, time.perf_counter() - t0)

    def _order(self, names: list[str]) -> list[str]:
        """The order in which the objects to move are tried as the one moved just before: farthest
        from the robot first (the nearer ones are then in the way of its action and are moved
        before it)."""
        p_WB = self.ctx.world.X_WB.translation()[:2]
        return sorted(names, key=lambda n: -math.dist(self.ctx.world.object(n).pose[:2], p_WB))
