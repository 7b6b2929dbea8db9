"""``drake-push bench rearrangement``: thesis ch. 4 (Table 4.1, Figs. 4.1, 4.6-4.8) and a random set.

Per scene one :class:`~drake_push.planning.rearrangement.context.RearrangementContext` is built
(setup: arm models, collision checker, capture regions, uncertainty volumes; reported apart, as the
thesis precomputes) and every planner plans on it: **pushing** and **pick_and_place** with the
go-through-anything GoTo, and **pushing_mcr** (pushing with the minimum-constraint-removal GoTo)
on the random set. Planning seconds are wall-clock per plan, split by action kind as Table 4.1
(GoTo, PickUp, Sweep, PushGrasp; a PickUp's own grasp and GoTo count as PickUp).

(a) Table 4.1: :func:`~drake_push.validation.rearrangement_scenes.table_4_1_seeds`, 3 runs each
(run r seeds the planners with r); means over the scenes and runs where *both* planners found a
plan, as the thesis reports. (b) The figure scenes ``diagrams/rearrange_fig4_*.yaml``. (c) The
random set (:func:`~drake_push.validation.rearrangement_scenes.random_set`): per planner, scenes
solved, planning seconds median and 90th percentile over the solved scenes, objects moved; and
``goto_common``: the two GoTo variants' objects moved on the scenes both solve, and how many of those
scenes' plans hold a GoTo that went through movable objects (only there can the variants differ).
"""

from __future__ import annotations

import dataclasses as dc
import time

import numpy as np

from drake_push import DIAGRAMS_DIR
from drake_push.planning.rearrangement.action import RearrangementPlan
from drake_push.planning.rearrangement.context import RearrangementContext
from drake_push.planning.rearrangement.planners import plan_rearrangement
from drake_push.planning.rearrangement.playback import execution_seconds
from drake_push.runner import run_cases
from drake_push.scenario.rearrangement import rearrangement_task
from drake_push.scenario.resolve import load_world
from drake_push.validation.rearrangement_scenes import random_rearrangement_world, random_set, table_4_1_seeds

#: Thesis Table 4.1: mean planning seconds per planner, total and per action kind.
THESIS_TABLE = {"pushing": {"total_s": 25.86, "goto_s": 10.92, "pickup_s": 6.76, "sweep_s": 6.08,
                            "pushgrasp_s": 1.92},
                "pick_and_place": {"total_s": 12.52, "goto_s": 6.54, "pickup_s": 5.98}}

#: The figure scenes: name -> (scenario file, the thesis' result).
FIGURES = {"fig4_1": "rearrange_fig4_1.yaml", "fig4_6": "rearrange_fig4_6.yaml",
           "fig4_7": "rearrange_fig4_7.yaml", "fig4_8": "rearrange_fig4_8.yaml"}

#: Runs per Table 4.1 scene.
RUNS = 3

#: Planning budget per plan (s, Reconfigure calls); the random set's is shorter (its goal is on the
#: solved scenes' times; a failing scene costs the whole budget).
BUDGET_S, BUDGET_NODES = 20.0, 60
RANDOM_BUDGET_S = 10.0

#: Planner variants: name -> (planner, GoTo variant).
VARIANTS = {"pushing": ("pushing", "rrt"), "pick_and_place": ("pick_and_place", "rrt"),
            "pushing_mcr": ("pushing", "mcr")}


@dc.dataclass(frozen=True)
class Case:
    """One scene to plan: ``kind`` "table", "figure" or "random"; ``key`` its seed or figure name."""

    kind: str
    key: str | int
    run: int = 0
    variants: tuple[str, ...] = ("pushing", "pick_and_place")
    params: tuple = ()


def plan_row(plan: RearrangementPlan) -> dict:
    """What the benchmark keeps of a plan."""
    t = plan.timings
    others = [o for o in plan.moved if o != plan.goal_object]
    row = {"found": plan.success, "planning_s": plan.planning_s, "reason": plan.reason,
           "goto_s": t.get("goto_s", 0.0), "pickup_s": t.get("pickup_s", 0.0),
           "sweep_s": t.get("sweep_s", 0.0),
           "pushgrasp_s": t.get("push_grasp_s", 0.0) + t.get("static_grasp_s", 0.0),
           "actions": len(plan.actions), "objects_moved": len(others), "moved": others,
           "nodes": plan.nodes, "setup_s": plan.setup_s,
           "execution_s": execution_seconds(plan) if plan.success else None,
           "action_kinds": [a.action for a in plan.actions],
           # GoTos of the plan that found no free path and went through movable objects: only
           # there can the two GoTo variants move different objects
           "gotos_through_movable": sum(bool(s.info.get("through_movable")) for s in plan.steps or []
                                        if s.action == "goto")}
    if not plan.success:
        row["failed_object"] = plan.failed_object
    return row


def _world(case: Case):
    if case.kind == "figure":
        return load_world(DIAGRAMS_DIR / FIGURES[str(case.key)])
    return random_rearrangement_world(int(case.key), **dict(case.params))


def run_case(case: Case) -> dict:
    """Every variant of ``case.variants`` on one scene (one shared context)."""
    world = _world(case)
    goal_object, goal, _, _ = rearrangement_task(world)
    t0 = time.perf_counter()
    ctx = RearrangementContext(world, seed=case.run)
    out = {"kind": case.kind, "key": case.key, "run": case.run, "params": dict(case.params),
           "setup_s": time.perf_counter() - t0, "goal_object": goal_object,
           "objects": len(world.objects), "planners": {}}
    for name in case.variants:
        planner, goto = VARIANTS[name]
        budget = RANDOM_BUDGET_S if case.kind == "random" else BUDGET_S
        plan = plan_rearrangement(world, goal_object, goal, planner=planner, goto=goto, seed=case.run,
                                  budget_s=budget, budget_nodes=BUDGET_NODES, ctx=ctx)
        out["planners"][name] = plan_row(plan)
    return out


def _mean(rows: list[dict], key: str) -> float | None:
    vals = [r[key] for r in rows if r.get(key) is not None]
    return float(np.mean(vals)) if vals else None


def table_4_1(rows: list[dict]) -> dict:
    """Means over the Table 4.1 scenes and runs where both planners found a plan."""
    both = [r for r in rows if all(r["planners"][p]["found"] for p in ("pushing", "pick_and_place"))]
    out = {"scenes": len({r["key"] for r in rows}), "runs": len(rows), "both_found": len(both)}
    for p in ("pushing", "pick_and_place"):
        stats = [r["planners"][p] for r in both]
        out[p] = {k: _mean(stats, src) for k, src in
                  (("total_s", "planning_s"), ("goto_s", "goto_s"), ("pickup_s", "pickup_s"),
                   ("sweep_s", "sweep_s"), ("pushgrasp_s", "pushgrasp_s"), ("actions", "actions"),
                   ("objects_moved", "objects_moved"), ("execution_s", "execution_s"))}
        out[p]["found"] = sum(r["planners"][p]["found"] for r in rows)
    return out


def figures(rows: list[dict]) -> dict:
    return {r["key"]: {p: {"found": s["found"], "objects_moved": s["objects_moved"] if s["found"] else None,
                           "planning_s": s["planning_s"], "reason": s["reason"]}
                       for p, s in r["planners"].items()} for r in rows}


def random_summary(rows: list[dict]) -> dict:
    out = {"scenes": len(rows), "planners": {}}
    for p in VARIANTS:
        stats = [r["planners"][p] for r in rows if p in r["planners"]]
        solved = [s for s in stats if s["found"]]
        secs = [s["planning_s"] for s in solved]
        out["planners"][p] = {
            "solved": len(solved),
            "planning_s_median": float(np.median(secs)) if secs else None,
            "planning_s_p90": float(np.percentile(secs, 90)) if secs else None,
            "objects_moved_mean": _mean(solved, "objects_moved"),
        }
    # the GoTo variants compared on the same scenes: those both solve
    both = [r for r in rows if all(p in r["planners"] and r["planners"][p]["found"]
                                   for p in ("pushing", "pushing_mcr"))]
    if both:
        out["goto_common"] = {"scenes": len(both), **{
            p: _mean([r["planners"][p] for r in both], "objects_moved") for p in ("pushing", "pushing_mcr")},
            "plans_through_movable": {
                p: sum(r["planners"][p].get("gotos_through_movable", 0) > 0 for r in both)
                for p in ("pushing", "pushing_mcr")}}
    return out


def goals(rows_random: list[dict], figs: dict, table: dict) -> dict:
    """The issue's goals, each True/False (None where not measured)."""
    def solved(r, p):
        return r["planners"][p]["found"]

    hard = [r for r in rows_random
            if r["params"].get("n_heavy", 0) > 0 or r["params"].get("uncertainty") == "2cm"]
    push_covers = all(solved(r, "pushing") or not solved(r, "pick_and_place") for r in rows_random)
    more_hard = sum(solved(r, "pushing") for r in hard) > sum(solved(r, "pick_and_place") for r in hard)
    rnd = random_summary(rows_random)["planners"] if rows_random else {}
    mcr, rrt = rnd.get("pushing_mcr", {}), rnd.get("pushing", {})
    both_moved = [(r["planners"]["pushing"]["objects_moved"], r["planners"]["pushing_mcr"]["objects_moved"])
                  for r in rows_random if "pushing_mcr" in r["planners"]
                  and solved(r, "pushing") and solved(r, "pushing_mcr")]
    out = {
        "table_pushing_total_le_1s": None if table["pushing"]["total_s"] is None
        else table["pushing"]["total_s"] <= 1.0,
        "table_pick_and_place_total_le_0_5s": None if table["pick_and_place"]["total_s"] is None
        else table["pick_and_place"]["total_s"] <= 0.5,
        "random_p90_le_3s": None if not rnd else all(
            v["planning_s_p90"] is not None and v["planning_s_p90"] <= 3.0 for v in rnd.values()),
        "pushing_solves_every_pick_and_place_scene": push_covers if rows_random else None,
        "pushing_solves_more_hard_scenes": more_hard if rows_random else None,
        "fig4_7_as_thesis": _as_thesis(figs.get("fig4_7")),
        "fig4_8_as_thesis": _as_thesis(figs.get("fig4_8")),
        "mcr_moves_fewer_objects": None if not both_moved else
        float(np.mean([b for _, b in both_moved])) < float(np.mean([a for a, _ in both_moved])),
        "mcr_solves_at_least_as_many": None if not mcr else mcr["solved"] >= rrt["solved"],
    }
    return out


def _as_thesis(fig: dict | None) -> bool | None:
    if fig is None:
        return None
    return bool(fig["pushing"]["found"] and not fig["pick_and_place"]["found"])


def run_bench(*, random_scenes: int = 100, seed0: int = 0, runs: int = RUNS, workers: int = 1,
              dask: str | None = None, parts: tuple[str, ...] = ("table", "figures", "random")) -> dict:
    """The benchmark's JSON (see the module docstring) and per-scene rows under ``"rows"``."""
    cases: list[Case] = []
    if "table" in parts:
        cases += [Case("table", s, r) for s in table_4_1_seeds() for r in range(runs)]
    if "figures" in parts:
        cases += [Case("figure", name) for name in FIGURES]
    if "random" in parts:
        cases += [Case("random", s, 0, tuple(VARIANTS), tuple(sorted(p.items())))
                  for s, p in random_set(random_scenes, seed0)]
    rows = run_cases(run_case, cases, workers, dask, desc="rearrangement")
    by = {k: [r for r in rows if r["kind"] == k] for k in ("table", "figure", "random")}
    table = table_4_1(by["table"]) if by["table"] else {}
    figs = figures(by["figure"])
    out = {"table_4_1": table, "figures": figs}
    if by["random"]:
        out["random"] = random_summary(by["random"])
    if table:
        out["goals"] = goals(by["random"], figs, table)
    out["rows"] = rows
    return out
