"""Executing grasp plans in the quasi-static model, from fresh pose and parameter samples
(the benchmark's success rates)."""

from __future__ import annotations

import collections
import dataclasses as dc
from typing import TYPE_CHECKING

import numpy as np

from drake_push.capture.geometry import START_GAP, object_convex_parts, theta_period, x_contact
from drake_push.capture.grasp import GraspZone
from drake_push.capture.region import RegionSpec, _grasp_criterion, simulate_captures
from drake_push.core import se2
from drake_push.core.robot_facts import Preshape
from drake_push.mechanics.limit_surface import limit_surface
from drake_push.mechanics.pusher import Pusher
from drake_push.planning.grasp_plan import GraspPlan
from drake_push.planning.grasp_scene import GraspScene
from drake_push.planning.object_sweep import object_sweep

if TYPE_CHECKING:
    from drake_push.planning.push_grasp import GraspPlanner


@dc.dataclass
class Execution:
    """Outcome of executing plans from fresh pose and parameter samples."""

    grasped: np.ndarray  # (m,) bool per fresh sample
    reasons: list[str]  # per sample: "" or why it failed

    @property
    def success_rate(self) -> float:
        return float(np.mean(self.grasped)) if len(self.grasped) else float("nan")


def execute_plans(planner: GraspPlanner, scene: GraspScene, plans: list[GraspPlan],
                  fresh: list[np.ndarray], rng: np.random.Generator, step: float = 2e-3) -> list[Execution]:
    """Run each successful plan's hand motion in the batched quasi-static simulator against
    fresh goal poses ``fresh[i]`` (m_i, 3) in W, each with its own hand-object friction
    (uniform in the object's mu_c range) and pressure kind (one of its kinds; a calibrated
    object: mu_c and c uniform in its calibrated intervals, its calibrated centre). A sample
    succeeds when the grasp criterion holds at the end of the hand's motion, the hand
    did not start on it, and its conservative sweep misses every obstacle.
    Plans of the same preshape are simulated in one batch."""
    otype = scene.target_type
    footprint = otype.footprint()
    parts = object_convex_parts(otype)
    R = footprint.bounding_radius
    c_of = {k: limit_surface(footprint, k).c for k in otype.pressure}
    cal = otype.calibrated()
    mu_range = otype.mu_c if cal is None else cal.mu_range
    results: list[Execution | None] = [None] * len(plans)
    by_preshape: dict[Preshape, list[int]] = collections.defaultdict(list)
    for i, plan in enumerate(plans):
        if plan.success:
            by_preshape[plan.preshape].append(i)
        else:
            results[i] = Execution(np.zeros(0, dtype=bool), [])
    for preshape, idx in by_preshape.items():
        polys = planner.object_polygons[preshape]
        X0, mu, c, owner, free, start_bad = [], [], [], [], [], []
        for i in idx:
            plan = plans[i]
            X_hO = se2.relative(plan.X_Wh_start, np.reshape(fresh[i], (-1, 3)))
            xc = np.array([x_contact(polys, parts, [y], t)[0] for _, y, t in X_hO])
            gap = X_hO[:, 0] - xc - START_GAP
            m = len(X_hO)
            start_bad.append(X_hO[:, 0] < xc)
            X0.append(np.column_stack([np.where(np.isfinite(xc), xc + START_GAP, X_hO[:, 0]), X_hO[:, 1:]]))
            free.append(np.where(np.isfinite(xc), gap, np.inf))
            if cal is None:
                kinds = rng.choice(otype.pressure, size=m)
                c.append(np.array([c_of[k] for k in kinds]))
            else:
                c.append(rng.uniform(*cal.c_range, size=m))
            mu.append(rng.uniform(mu_range[0], mu_range[1], size=m))
            owner.append(np.full(m, i))
        X0, mu, c, owner = np.vstack(X0), np.concatenate(mu), np.concatenate(c), np.concatenate(owner)
        free, start_bad = np.concatenate(free), np.concatenate(start_bad)
        d_max = max(plans[i].push_distance for i in idx)
        spec = RegionSpec(otype.name, preshape.spread, preshape.proximal, planner.band,
                          d_max=max(d_max, 2 * step), step=step, chunk=0.05)
        zone = GraspZone.from_hand(polys)
        s_star, _, env = simulate_captures(footprint, Pusher(polygons=polys), X0, mu, "uniform",
                                           _grasp_criterion(zone, otype), spec, R, theta_period(otype) == 0.0,
                                           c=c, centre=None if cal is None else np.asarray(cal.centre))
        for i in idx:
            sel = owner == i
            plan = plans[i]
            remaining = plan.push_distance - free[sel]
            # not touched at all: grasped iff already in the zone where the hand stops
            untouched = remaining < 0
            X_end = se2.relative(plan.X_Wh_end, np.reshape(fresh[i], (-1, 3)))
            static_ok = zone.grasped(X_end, otype.center_of_mass[:2])
            ok = np.where(untouched, static_ok, s_star[sel] <= remaining + 1e-9) & ~start_bad[sel]
            reasons = np.where(start_bad[sel], "hand starts on the object",
                               np.where(ok, "", "not grasped"))
            X_h0O = X0[sel].copy()
            X_h0O[:, 0] += np.where(np.isfinite(free[sel]), free[sel], 0.0)
            for k in np.flatnonzero(ok & ~untouched):  # an untouched sample does not move
                sweep = object_sweep(plan.X_Wh_start, X_h0O[k:k + 1], env[sel][k:k + 1],
                                     plan.push_distance, R)
                hit = scene.hits(sweep)
                if hit:
                    ok[k] = False
                    reasons[k] = f"object sweep hits {', '.join(hit)}"
            results[i] = Execution(ok, [str(r) for r in reasons])
    return results  # type: ignore[return-value]
