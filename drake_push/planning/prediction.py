"""Where a push-grasp plan takes the goal object: its samples pushed along the plan by the
batched quasi-static simulator, under the capture region's worst-case parameters."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from drake_push.core import se2
from drake_push.mechanics.pusher import Pusher
from drake_push.mechanics.simulate import simulate_push, straight_path
from drake_push.planning.grasp_plan import GraspPlan
from drake_push.planning.grasp_scene import GraspScene

if TYPE_CHECKING:
    from drake_push.planning.push_grasp import GraspPlanner


def predict_motion(planner: GraspPlanner, scene: GraspScene, plan: GraspPlan, step: float = 2e-3,
                   every: float = 0.01, samples: int | None = None) -> np.ndarray:
    """The goal samples pushed along the plan by the batched quasi-static simulator
    (worst-case parameters of the capture region): (n, k, 3) X_WO every ``every`` m of push."""
    region = planner.regions[plan.preshape]
    goal = scene.goal_samples if samples is None else scene.goal_samples[:samples]
    X_h0O = se2.relative(plan.X_Wh_start, np.reshape(goal, (-1, 3)))
    pusher = Pusher(polygons=planner.object_polygons[plan.preshape])
    path = straight_path(np.zeros(3), max(plan.push_distance, 1e-3), step)
    r = simulate_push(scene.target_type.footprint(), pusher, path, X_h0O, max_step=step,
                      **region.case_model(-1))
    keep = np.unique(np.append(np.arange(0, len(path), max(1, round(every / step))), len(path) - 1))
    P = r.poses[:, keep]
    return se2.compose_unwrapped(plan.X_Wh_start, P)
