"""``drake-push bench feedback``, its push-grasp half: open loop against contact feedback
(thesis ch. 6.1) on the Table 2.1 scenes, executed in Drake's physics.

Per scene and uncertainty level: the prior belief is PARTICLES Gaussian particles of the level
around the scene's nominal target pose; ``draws`` true poses are drawn inside the modelled
uncertainty (as ``bench push-grasp`` draws its executions: the level's Gaussian truncated at 2
sigma, inside the particles' hull). Both modes plan from the same belief (the level's number of
samples of it, :func:`~drake_push.systems.planner_systems.planning_samples`):

* ``open_loop``: the conservative planner (every sample captured), executed to its end with no
  sensing;
* ``feedback``: the planner accepts a push whose capture region holds the largest fraction of
  the samples, from 1 down to ``capture_fraction``, that finds a plan
  (:func:`~drake_push.planning.push_grasp.plan_relaxed`; a row's ``plan_fraction``); the MPF,
  fed by the hand's contact sensors, updates the belief, and the planner system stops the push
  once every particle is captured, or (a plan for fewer samples) backs off and replans
  (:mod:`drake_push.validation.feedback_grasp`).

Each executed draw is one Drake simulation of the whole arm; success is the grasp criterion at
the end (:mod:`drake_push.validation.feedback_grasp`: the bottle or can between the closed
fingers, upright). A cell: ``scenes`` (scenes run), ``planned_scenes`` (with a first plan),
``succeeded_scenes`` (scenes whose every draw ended with the object in the hand),
``success_rate`` (grasped draws over the draws of planned scenes; None when none was planned),
``push_distance_mean`` (m, executed, every push of a draw), ``push_distance_paired_mean`` (the
same over the ``paired_scenes`` both modes executed: a cell's mean alone compares different
scenes where feedback plans more of them), ``execution_s_mean`` (simulated s
from the start to the end of the grasp), ``plan_s_mean`` (s, every planning call),
``first_plan_s_mean`` and ``replan_s_mean``, ``replans_mean``.
"""

from __future__ import annotations

import dataclasses as dc
import time
from pathlib import Path

import numpy as np

from drake_push.bench import push_grasp as push_grasp_bench
from drake_push.bench.push_grasp import THESIS, inside_samples, write_scene
from drake_push.bench.settings import CLUTTER, SCENES_PER_CATEGORY
from drake_push.core.errors import InputError
from drake_push.core.uncertainty import sigma_level
from drake_push.planning.grasp_candidates import N_DIRECTIONS
from drake_push.planning.push_grasp import OFFSETS, GraspPlanner
from drake_push.runner import run_cases
from drake_push.scenario.resolve import load_world
from drake_push.validation.feedback_grasp import (
    CAPTURE_FRACTION,
    PARTICLES,
    first_plan,
    prior_belief,
    run_trial,
)

#: The issue's cells: (clutter, sigma level).
CELLS = (("high", 1), ("high", 2), ("high", 3), ("none", 4), ("medium", 4))

MODES = ("open_loop", "feedback")

#: True poses per scene and cell.
DRAWS = 3

#: The issue's goals: scenes that end grasped, per cell (the thesis' PG counts, or more).
GOAL_SCENES = {("high", 1): 8, ("high", 2): 5, ("high", 3): 3, ("none", 4): 8, ("medium", 4): 3}


#: The bench's defaults: both modes search 32 directions and lateral offsets to +-7 cm in 1 cm
#: steps (the planner's own default: 16 and +-3 cm), and the feedback mode relaxes its capture
#: fraction down to 0.3. Measured on the Table 2.1 scenes (2 draws, helper run of session 9):
#: with these, high clutter sigma2 reaches 5 scenes at 1.0 (defaults: 2) and no clutter sigma4
#: 10 at 1.0 (defaults: 10); medium sigma4 7 of 10 planned at 0.85 (defaults: 9 at 0.95 over 2
#: draws, 6 at 0.875 over 4); open loop gains too (high sigma1 8 of 9, defaults 6).
SEARCH_DIRECTIONS = 32
SEARCH_OFFSETS = (0.07, 0.01)  # max, step (m)
BENCH_CAPTURE_FRACTION = 0.3


@dc.dataclass(frozen=True)
class Case(push_grasp_bench.Case):
    """One scene of a clutter category (Table 2.1's case: its levels ``sigmas`` and the search
    space of both modes), with the draws, modes and feedback settings to run on it."""

    draws: int = DRAWS
    modes: tuple[str, ...] = MODES
    capture_fraction: float = CAPTURE_FRACTION
    particles: int = PARTICLES


def run_scene(case: Case) -> list[dict]:
    """Every mode and draw of one scene at its levels: one row per draw (or one per mode that
    found no first plan)."""
    world = load_world(case.path)
    full = GraspPlanner(world, "target", n_directions=case.n_directions, offsets=case.offsets)
    pose = world.object("target").pose
    rows = []
    for sigma in case.sigmas:
        level = sigma_level(sigma)
        rng = np.random.default_rng([case.seed, CLUTTER.index(case.clutter), case.index, sigma])
        prior = prior_belief(pose, level.sigma_xy, level.sigma_theta, case.particles, rng)
        truths = inside_samples(level, pose, prior.particles, case.draws, rng)
        for mode in case.modes:
            fraction = 1.0 if mode == "open_loop" else case.capture_fraction
            plan = first_plan(full, world, "target", prior, fraction, n_samples=level.samples, seed=case.seed)
            base = {"clutter": case.clutter, "scene": case.index, "sigma": sigma, "mode": mode}
            if not plan.success:
                rows.append({**base, "draw": None, "planned": False, "grasped": False, "reason": plan.reason,
                             "plan_s": [plan.planning_s]})
                continue
            planner = full if mode == "open_loop" else GraspPlanner(  # the filter's preshape only
                world, "target", proximals=(plan.preshape.proximal,), n_directions=case.n_directions,
                offsets=case.offsets, models={plan.preshape: full.models[plan.preshape]})
            for k, truth in enumerate(truths):
                trial = run_trial(world, "target", planner, prior, truth, feedback=mode == "feedback",
                                  capture_fraction=fraction, seed=case.seed + k, plan_seed=case.seed,
                                  n_samples=level.samples)
                rows.append({**base, "draw": k, "planned": trial.planned, "grasped": trial.grasped,
                             "reason": trial.reason, "planned_push": plan.push_distance,
                             "plan_fraction": plan.capture_fraction,
                             "push_distance": trial.push_distance, "execution_s": trial.execution_s,
                             "plan_s": list(trial.plan_s), "replans": trial.replans, "wall_s": trial.wall_s,
                             "true_pose": [float(v) for v in truth], "final_pose": trial.final_pose})
    return rows


def _mean(values) -> float | None:
    values = [v for v in values if v is not None]
    return float(np.mean(values)) if values else None


def summarise(rows: list[dict]) -> list[dict]:
    """One cell per (clutter, sigma, mode) present in ``rows`` (see the module docstring)."""
    cells = []
    keys = sorted({(r["clutter"], r["sigma"], r["mode"]) for r in rows},
                  key=lambda k: (CLUTTER.index(k[0]), k[1], MODES.index(k[2])))
    for clutter, sigma, mode in keys:
        sel = [r for r in rows if (r["clutter"], r["sigma"], r["mode"]) == (clutter, sigma, mode)]
        scenes = sorted({r["scene"] for r in sel})
        executed = [r for r in sel if r["draw"] is not None]
        planned = sorted({r["scene"] for r in executed})
        succeeded = [s for s in planned if all(r["grasped"] for r in executed if r["scene"] == s)]
        calls = [t for r in sel for t in r["plan_s"]]
        both = set.intersection(*({r["scene"] for r in rows if r["draw"] is not None
                                   and (r["clutter"], r["sigma"], r["mode"]) == (clutter, sigma, m)}
                                  for m in MODES))
        cells.append({
            "clutter": clutter, "sigma": sigma, "mode": mode, "scenes": len(scenes),
            "planned_scenes": len(planned), "succeeded_scenes": len(succeeded),
            "success_rate": _mean([float(r["grasped"]) for r in executed]),
            "push_distance_mean": _mean([r["push_distance"] for r in executed]),
            "planned_push_mean": _mean([r["planned_push"] for r in executed]),
            "push_distance_paired_mean": _mean([r["push_distance"] for r in executed if r["scene"] in both]),
            "paired_scenes": len(both),
            "execution_s_mean": _mean([r["execution_s"] for r in executed]),
            "plan_s_mean": _mean(calls),
            "first_plan_s_mean": _mean([r["plan_s"][0] for r in sel if r["plan_s"]]),
            "replan_s_mean": _mean([t for r in sel for t in r["plan_s"][1:]]),
            "replans_mean": _mean([r["replans"] for r in executed]),
            "draws": len(executed), "thesis_pg_scenes": THESIS[(clutter, sigma)][1],
            "goal_scenes": GOAL_SCENES.get((clutter, sigma)),
        })
    return cells


def checks(cells: list[dict]) -> dict[str, bool]:
    """The issue's goals on the cells present: the scene counts with success >= 0.95 (feedback),
    and a shorter mean executed push with feedback than open loop at sigma2 to sigma4."""
    by = {(c["clutter"], c["sigma"], c["mode"]): c for c in cells}
    out = {}
    for (clutter, sigma), goal in GOAL_SCENES.items():
        c = by.get((clutter, sigma, "feedback"))
        if c is not None:
            out[f"{clutter}_sigma{sigma}_feedback_ge_{goal}_scenes_success_ge_0.95"] = bool(
                c["succeeded_scenes"] >= goal and (c["success_rate"] or 0.0) >= 0.95)
    for (clutter, sigma, mode), c in by.items():
        o = by.get((clutter, sigma, "open_loop"))
        if mode == "feedback" and sigma >= 2 and o is not None and None not in (
                c["push_distance_mean"], o["push_distance_mean"]):
            shorter = c["push_distance_mean"] < o["push_distance_mean"]
            out[f"{clutter}_sigma{sigma}_feedback_push_shorter"] = shorter
            if None not in (c["push_distance_paired_mean"], o["push_distance_paired_mean"]):
                out[f"{clutter}_sigma{sigma}_feedback_push_shorter_same_scenes"] = bool(
                    c["push_distance_paired_mean"] < o["push_distance_paired_mean"])
    return out


def parse_cells(texts: list[str] | None) -> tuple[tuple[str, int], ...]:
    """``CLUTTER:SIGMA`` strings (e.g. ``high:2``) as cells; None: the issue's CELLS."""
    if not texts:
        return CELLS
    out = []
    for text in texts:
        clutter, _, sigma = text.partition(":")
        if clutter not in CLUTTER or sigma not in ("1", "2", "3", "4"):
            raise InputError(f"--cells: {text!r} is not CLUTTER:SIGMA with CLUTTER in {', '.join(CLUTTER)} "
                             "and SIGMA in 1-4")
        out.append((clutter, int(sigma)))
    return tuple(dict.fromkeys(out))


def run_bench(scenes: int = SCENES_PER_CATEGORY, seed: int = 0,
              scenes_dir: str | Path = "out/push_grasp_scenes", workers: int = 1, dask: str | None = None,
              cells: tuple[tuple[str, int], ...] = CELLS,
              draws: int = DRAWS, capture_fraction: float = BENCH_CAPTURE_FRACTION, first_scene: int = 0,
              n_directions: int | None = SEARCH_DIRECTIONS,
              offsets: tuple[float, ...] | None = push_grasp_bench.search_offsets(*SEARCH_OFFSETS)) -> dict:
    """The push-grasp half of the feedback benchmark: ``{"cells": [...], "checks": {...}, ...}``.
    ``n_directions`` and ``offsets``: the search space of both modes (as ``bench push-grasp``'s
    ``--directions`` / ``--offsets``; default :data:`SEARCH_DIRECTIONS`, :data:`SEARCH_OFFSETS`;
    None: the planner's own)."""
    if not 0.0 < capture_fraction <= 1.0:
        raise InputError(f"--capture-fraction must be in (0, 1], got {capture_fraction}")
    start = time.perf_counter()
    directory = Path(scenes_dir)
    cases = []
    for clutter in CLUTTER:
        sigmas = tuple(s for c, s in cells if c == clutter)
        if sigmas:
            cases += [Case(clutter, i, seed, str(write_scene(clutter, i, directory, seed)), sigmas=sigmas,
                           draws=draws, capture_fraction=capture_fraction, n_directions=n_directions,
                           offsets=offsets)
                      for i in range(first_scene, first_scene + scenes)]
    results = run_cases(run_scene, cases, workers=workers, dask_address=dask,
                        desc="feedback push-grasp scenes")
    rows = [r for scene_rows in results for r in scene_rows]
    cells_out = summarise(rows)
    return {"cells": cells_out, "checks": checks(cells_out), "capture_fraction": capture_fraction,
            "draws": draws, "particles": PARTICLES, "seed": seed, "scenes_dir": str(directory),
            "search": {"directions": n_directions or N_DIRECTIONS, "offsets": list(offsets or OFFSETS)},
            "wall_s": time.perf_counter() - start, "rows": rows}
