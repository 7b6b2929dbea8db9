"""GoTo as a rearrangement action: the arm from one configuration to another (thesis 4.2.3),
through :class:`~drake_push.planning.goto.GoToPlanner` (OMPL RRT-Connect, free first, then through
the movable objects not avoided) or the minimum-constraint-removal GoTo
(:class:`~drake_push.planning.goto_mcr.MinConstraintGoTo`: through the fewest movable objects).

A held object moves with the hand (the MCR variant does not model one: those moves use
RRT-Connect), and an object the preceding action moved is an obstacle where it was left.
"""

from __future__ import annotations

import time
from collections.abc import Sequence

import numpy as np

from drake_push.planning.goto import HeldObject
from drake_push.planning.rearrangement.action import ActionPlan, Segment, failed
from drake_push.planning.rearrangement.context import GOTO_CHECKS, GOTO_PRESHAPE, RearrangementContext

#: Joint distance (rad) below which two configurations are the same and no GoTo is planned.
SAME_Q = 1e-6


def plan_goto_action(ctx: RearrangementContext, q_from: np.ndarray, q_to: np.ndarray, avoid: Sequence[str],
                     *, held: HeldObject | None = None,
                     label: str = "transit", preshape=None, seed: int | None = None,
                     near: Sequence[str] = (), moved: dict[str, np.ndarray] | None = None,
                     reach: str | None = None) -> ActionPlan:
    """A GoTo from ``q_from`` to ``q_to`` as an :class:`ActionPlan` (``action="goto"``), its
    ``penetrated`` objects (never the held one nor the avoided ones), or a failure with a reason.
    ``near``: the avoided object of the action that starts at ``q_to`` (the path ends beside it:
    its volume may touch that object's, not its mean pose). ``moved``: the object the preceding
    action left elsewhere, name -> its pose samples there (an obstacle there, not where it was).
    ``reach``: the object of the action that starts at ``q_to``: an obstacle wherever its samples
    put it (the hull of its outlines), so that the path does not land the hand on it; its volume
    may touch the path's."""
    t0 = time.perf_counter()
    seed = ctx.seed if seed is None else seed
    preshape = GOTO_PRESHAPE if preshape is None else preshape
    avoid = [n for n in avoid if held is None or n != held.name]
    reached = {reach: ctx.samples[reach]} if reach is not None else None
    q_from, q_to = np.asarray(q_from, dtype=float), np.asarray(q_to, dtype=float)
    if np.linalg.norm(q_to - q_from) < SAME_Q:
        res = None
        path = np.array([q_from, q_to])
        volume_fn = ctx.grid.empty
        penetrated: list[str] = []
    else:
        if ctx.goto_variant == "mcr" and held is None:
            res = ctx.mcr.plan(q_from, q_to, seed=seed, avoid=avoid, time_limit=ctx.goto_time_limit,
                               near=near, moved=moved, reached=reached)
        else:
            res = ctx.goto.plan(q_from, q_to, seed=seed, avoid=avoid, time_limit=ctx.goto_time_limit,
                                max_checks=GOTO_CHECKS,
                                penetrate="if_blocked", held=held, near=near, moved=moved, reached=reached)
        if not res.success:
            return _done(ctx, failed("goto", held.name if held else None, f"GoTo: {res.reason}"), t0)
        path, volume_fn = res.path, res.full_volume
        penetrated = [n for n in res.penetrated if n not in avoid and n != reach
                      and (held is None or n != held.name)]
    action = ActionPlan(success=True, planner="goto" if res is None else res.planner, action="goto",
                        object=held.name if held else None,
                        segments=[Segment(path, preshape, label, held=held.name if held else None)],
                        volume_fn=volume_fn, penetrated=penetrated, in_hand=held is not None,
                        X_HO=held.X_HO if held else None,
                        info={"through_movable": bool(res is not None and res.through_movable)})
    return _done(ctx, action, t0)


def _done(ctx: RearrangementContext, action: ActionPlan, t0: float) -> ActionPlan:
    action.timings["total"] = time.perf_counter() - t0
    return action
