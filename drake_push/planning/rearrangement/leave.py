"""The acceptance test of thesis ch. 7, Attempt 3: the probability that an action takes an object
out of a negative goal region, over its pose samples and the pushing model's parameter cases.

A pushing action predicts one final pose per (pose sample, parameter case): a *draw*. The
conservative planner of ch. 4 accepts the action when every draw's outline misses the NGR; the
feedback planner accepts it when the fraction of draws that miss it is at least P (after the
action the robot looks, and plans again if the object stayed). Each draw may carry several poses
(the model-error margins of a sweep): a draw leaves only when all its poses miss the NGR.
"""

from __future__ import annotations

import numpy as np

from drake_push.planning.volumes import Volume, poses_hit


def check_probability(p: float, what: str = "p_leave") -> float:
    """``p`` as a float in (0, 1], or ValueError naming ``what``."""
    p = float(p)
    if not 0.0 < p <= 1.0:
        raise ValueError(f"{what} must be in (0, 1], got {p:g}")
    return p


def leave_probability(ctx, obj: str, final: np.ndarray, n_draws: int, ngr: Volume) -> float:
    """The fraction of the ``n_draws`` draws whose poses miss ``ngr``: ``final`` (k * n_draws, 3)
    holds k poses per draw, draw-minor (draw m's poses are ``final[m::n_draws]``), as a sweep's
    final poses with their margins are laid out. ``ctx``: the scene's
    :class:`~drake_push.planning.rearrangement.context.RearrangementContext` (its voxel grid)."""
    final = np.asarray(final, dtype=float).reshape(-1, 3)
    if n_draws <= 0 or len(final) % n_draws:
        raise ValueError(f"leave_probability: {len(final)} poses are not a multiple of {n_draws} draws")
    o = ctx.world.object(obj)
    hits = poses_hit(ngr, o.type, final, o.z).reshape(-1, n_draws)
    return float(np.count_nonzero(~hits.any(axis=0))) / n_draws
