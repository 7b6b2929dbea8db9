"""The static-grasp baseline: an uncertainty task space region (thesis 2.5.2).

A static grasp does not push: the hand moves in along its approach direction
to a pose where closing the fingers grasps the object wherever it is among
the goal samples. Over the push-grasp planner's search space (direction,
aperture, lateral offset) plus the depth of the hand along its approach, a
pose is accepted when

* every goal sample's centre of mass is in the grasp zone of the hand
  (the grasp criterion of :mod:`drake_push.capture.grasp`, with no push), and
  no goal sample overlaps the hand (the hand stops before touching any);
* the hand's approach sweep misses every obstacle sample and the immovable geometry;
* the arm reaches the approach path by IK and is collision-free (as for the push-grasp).
"""

from __future__ import annotations

import collections
import time

import numpy as np

from drake_push.capture.grasp import GraspZone
from drake_push.planning.arm_check import ARM_CHECKS_PER_DIRECTION, MAX_ARM_TRIES, ArmChecks
from drake_push.planning.grasp_candidates import candidate_lines
from drake_push.planning.grasp_plan import Failures, GraspPlan, found_plan
from drake_push.planning.grasp_scene import GraspScene
from drake_push.planning.push_grasp import GraspPlanner
from drake_push.planning.swept_hand import HitLog, polygon_hits, record_hits

#: Hand depths tried behind the deepest collision-free one (m) (also by the clutter planners' static grasp).
DEPTH_BACKOFFS = (0.0, 0.01, 0.02)
#: The hand stops this far before touching the nearest goal sample (m) (also in clutter).
STATIC_CLEARANCE = 0.002


def plan_static_grasp(planner: GraspPlanner, scene: GraspScene, max_arm_tries: int = MAX_ARM_TRIES,
                      directions: np.ndarray | None = None) -> GraspPlan:
    """The uncertainty-TSR baseline over ``planner``'s search space (``directions``, rad, in order
    of preference: instead of the planner's own); a failure says why.

    The zone and sweep tests run for every candidate at once; the arm checks walk the
    candidates that passed them in the push-grasp planner's order of preference."""
    start, cpu = time.perf_counter(), time.process_time()
    fails = Failures()
    arm = ArmChecks(planner, max_arm_tries)
    com = scene.target_type.center_of_mass[:2]
    lines = candidate_lines(planner, scene, directions)
    depth, code, hits = [], [], []
    for pi, p in enumerate(planner.preshapes):
        zone = GraspZone.from_hand(planner.object_polygons[p])
        X0, clear = lines.X_h0O[pi], lines.clear[pi]
        # Deepest hand advance that touches no goal sample (first contact depends on y, theta only).
        with np.errstate(invalid="ignore"):
            a_max = np.min(X0[..., 0] - lines.xc[pi], axis=2) - STATIC_CLEARANCE
        found = np.full(a_max.shape, np.nan)
        for b in DEPTH_BACKOFFS:
            a = a_max - b
            todo = clear & np.isnan(found) & (a >= 0)
            if not todo.any():
                continue
            shifted = X0.copy()
            shifted[..., 0] -= np.where(todo, a, 0.0)[..., None]
            ok = todo & zone.grasped(shifted, com).all(axis=2)
            found = np.where(ok, a, found)
        stage = np.where(clear, np.where(np.isfinite(found), 2, 1), 0)
        h = HitLog(scene.obstacle_names)
        sel = np.argwhere(stage == 2)
        if len(sel) and scene._tree is not None:
            rows = (sel[:, 0], sel[:, 1])
            groups = planner.swept[p].world(lines.X_Wh0[pi][rows], found[rows])
            hit = record_hits(scene, polygon_hits(scene, groups), len(sel), h, sel)
            stage[sel[hit, 0], sel[hit, 1]] = 3
        depth.append(found)
        code.append(stage)
        hits.append(h)
    per_direction: collections.Counter[int] = collections.Counter()
    n = 0
    reach = [arm.reach(lines.X_Wh0[pi], depth[pi], scene) for pi in range(len(planner.preshapes))]
    for di, pi, oi in lines.order(len(planner.preshapes)):
        n += 1
        stage = code[pi][di, oi]
        if stage == 0:
            fails.add("capture", "goal samples beside the hand (outside the grasp zone)",
                      len(scene.goal_samples))
            continue
        if stage == 1:
            fails.add("capture", "goal samples do not fit in the hand's grasp zone at once")
            continue
        if stage == 3:
            fails.add("hand_sweep", lambda h=hits[pi], k=(di, oi): f"hand sweep hits {', '.join(h.get(k))}")
            continue
        if per_direction[di] >= ARM_CHECKS_PER_DIRECTION:
            fails.add("ik", "arm checks of this direction already failed")
            continue
        cand = planner.candidate(lines, di, pi, oi)
        X_Wh0, a = lines.X_Wh0[pi][di, oi], float(depth[pi][di, oi])
        tries = arm.tries
        arm_plan = arm.check(cand, X_Wh0, a, scene, fails, "grasp pose", bool(reach[pi][di, oi]))
        if arm_plan is None:
            # Only real arm checks count against the direction's budget, not the cheap
            # reach rejection that runs before any IK.
            per_direction[di] += arm.tries > tries
            continue
        return found_plan("tsr", planner.apertures, cand, a, X_Wh0, arm_plan, n, arm, fails, start, cpu)
    return fails.failed_plan("tsr", "static-grasp", n, arm, start, cpu)
