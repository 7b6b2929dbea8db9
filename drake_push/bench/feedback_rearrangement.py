"""``drake-push bench feedback`` (rearrangement part): rearrangement interleaved with feedback
(thesis ch. 7, Attempt 3) for P in :data:`PS` (1.0: the conservative planner of ch. 4).

Every run (:func:`~drake_push.validation.feedback_rearrangement.run_feedback_case`) plans with P,
executes action by action in Drake physics from a drawn truth, looks with the camera after each
action and replans when the rest of the plan no longer holds. The truth of draw d of a scene is
the same for every P. Scenes: Fig. 7.1 (``diagrams/feedback_fig7_1.yaml``, :data:`FIG_DRAWS`
draws) and a subset of the rearrangement benchmark's random set (:func:`random_subset`: its first
table scenes with at least one heavy object, where a sweep is needed and P can matter; the first
:data:`RANDOM_SCENES` executed, :data:`RANDOM_DRAWS` draws each, the next :data:`PLAN_ONLY_SCENES`
only planned).

Per P (``rows``, on the random subset): scenes, scenes ``solved`` (the first plan found, over
all of them), ``success_rate`` over the executed solved scenes' draws (the goal reached, nothing
disturbed that the plan did not allow), and over those draws the means of manipulation actions
executed, objects moved (the goal object not counted) and execution seconds (simulated robot
time); planning seconds (every planning call of a run, the contexts' construction included) over
every solved scene; ``planned_objects_moved_mean``: what the first plans of the planned-only
solved scenes move. ``fig7_1``: the fraction of
draws in which B was moved, per P, and ``feedback_moves_B_fraction`` (the smallest P) and
``conservative_moves_B_fraction`` (P = 1).
"""

from __future__ import annotations

import numpy as np

from drake_push.bench.rearrangement import RANDOM_BUDGET_S
from drake_push.runner import run_cases
from drake_push.validation.feedback_rearrangement import (
    FIG7_1,
    FIG7_1_B,
    FeedbackCase,
    run_feedback_case,
)
from drake_push.validation.rearrangement_scenes import random_set

#: The acceptance probabilities compared.
PS = (0.5, 0.7, 0.9, 1.0)
#: Draws per P on Fig. 7.1 and per random scene and P; random scenes in the subset.
FIG_DRAWS = 5
RANDOM_DRAWS = 1
RANDOM_SCENES = 4
#: Further random scenes only planned (scenes solved, objects the first plan moves).
PLAN_ONLY_SCENES = 12
#: The planning budget (s) per call on the random scenes is the rearrangement benchmark's for its
#: random set (``RANDOM_BUDGET_S``, imported); Fig. 7.1 gets the validation's (60 s).


def random_subset(n: int, pool: int = 100) -> list[int]:
    """Indices into :func:`random_set` (its first ``pool`` scenes) of the first ``n`` table scenes
    with at least one heavy (unliftable) object: where a sweep is needed, so that P can matter
    (its draws are pose samples and the pushing model's parameter cases, so even without pose
    uncertainty); on a shelf the camera above sees nothing under the boards."""
    out = [k for k, (_, p) in enumerate(random_set(pool)) if p["furniture"] == "table" and p["n_heavy"] > 0]
    return out[:n]


def _mean(vals: list[float]) -> float | None:
    return round(float(np.mean(vals)), 3) if vals else None


def summarize_p(runs: list[dict], p: float) -> dict:
    """The row of one P over ``runs`` (see the module docstring): ``scenes`` and ``solved`` over
    every scene (planned-only ones too); the execution figures over the executed solved scenes'
    draws (``executed_draws``); ``planned_objects_moved_mean`` over every solved scene's first plan."""
    mine = [r for r in runs if r["P"] == p]
    scenes = sorted({r["scene"] for r in mine})
    solved = [s for s in scenes if all(r["planned"] for r in mine if r["scene"] == s)]
    done = [r for r in mine if r["scene"] in solved and r["executed"]]
    first = {r["scene"]: r for r in mine if r["scene"] in solved and not r["executed"]}
    return {"P": p, "scenes": len(scenes), "solved": len(solved),
            "success_rate": _mean([float(r["ok"]) for r in done]),
            "actions_mean": _mean([len(r["actions"]) for r in done]),
            "objects_moved_mean": _mean([len(r["moved"]) for r in done]),
            "planning_s_mean": _mean([sum(r["plan_s"]) for r in mine if r["scene"] in solved]),
            "execution_s_mean": _mean([r["execution_s"] for r in done]),
            "replans_mean": _mean([r["replans"] for r in done]), "executed_draws": len(done),
            "planned_objects_moved_mean": _mean([len(r["planned_moved"]) for r in first.values()])}


def fig7_1_summary(runs: list[dict], ps: tuple[float, ...]) -> dict:
    """B moved per P on Fig. 7.1, and the row of each P there."""
    per = {}
    for p in ps:
        mine = [r for r in runs if r["scene"] == FIG7_1 and r["P"] == p]
        per[str(p)] = {"moves_B_fraction": _mean([float(FIG7_1_B in r["moved"]) for r in mine]),
                       **summarize_p(mine, p)}
    low = [p for p in ps if p < 1.0]
    return {"feedback_moves_B_fraction": per[str(min(low))]["moves_B_fraction"] if low else None,
            "feedback_P": min(low) if low else None,
            "conservative_moves_B_fraction": per["1.0"]["moves_B_fraction"] if 1.0 in ps else None,
            "per_P": per}


def run_feedback_rearrangement(ps: tuple[float, ...] = PS, fig_draws: int = FIG_DRAWS,
                               random_scenes: int = RANDOM_SCENES, random_draws: int = RANDOM_DRAWS,
                               plan_only_scenes: int = PLAN_ONLY_SCENES, seed: int = 0, workers: int = 1,
                               dask: str | None = None) -> dict:
    """The ``rearrangement`` part of ``bench feedback``'s JSON: ``{"rows": [...], "fig7_1": {...},
    "random_scenes": [...], "_runs": [...]}`` (``_runs``: every run, for ``--rows``). The first
    ``random_scenes`` of the subset are executed (``random_draws`` draws), the next
    ``plan_only_scenes`` only planned."""
    subset = random_subset(random_scenes + plan_only_scenes)
    cases = [FeedbackCase(FIG7_1, p, d, seed) for p in ps for d in range(fig_draws)]
    cases += [FeedbackCase(f"random/{k}", p, d, seed, RANDOM_BUDGET_S)
              for k in subset[:random_scenes] for p in ps for d in range(random_draws)]
    cases += [FeedbackCase(f"random/{k}", p, 0, seed, RANDOM_BUDGET_S, execute=False)
              for k in subset[random_scenes:] for p in ps]
    runs = list(run_cases(run_feedback_case, cases, workers=workers, dask_address=dask,
                          desc="feedback rearrangement"))
    rnd = [r for r in runs if r["scene"] != FIG7_1]
    return {"rows": [summarize_p(rnd, p) for p in ps] if rnd else [],
            "fig7_1": fig7_1_summary(runs, ps) if fig_draws > 0 else {},
            "random_scenes": [f"random/{k}" for k in subset[:random_scenes]],
            "plan_only_scenes": [f"random/{k}" for k in subset[random_scenes:]], "_runs": runs}
