"""The push-grasp search space and the first step of every candidate.

A candidate is a pushing direction, a preshape and a lateral offset of the hand's line from
the goal object's mean pose. Its hand line starts backed off along -direction until it is
START_CLEARANCE clear of every goal sample: exact first contact for round objects, the
capture-region grid cell's worst case otherwise (:func:`candidate_lines`, vectorised over
directions, offsets and samples).
"""

from __future__ import annotations

import dataclasses as dc
import math
from typing import TYPE_CHECKING

import numpy as np

from drake_push.capture.region import CaptureRegion
from drake_push.core import se2
from drake_push.core.robot_facts import Preshape
from drake_push.core.world import WorldModel
from drake_push.planning.grasp_scene import GraspScene

if TYPE_CHECKING:
    from drake_push.planning.push_grasp import GraspPlanner

#: Directions tried (over [0, 2 pi)).
N_DIRECTIONS = 16
#: Clearance between the hand and the nearest goal sample at the start (m).
START_CLEARANCE = 0.01


def candidate_directions(world: WorldModel, p_WO: np.ndarray, n: int = N_DIRECTIONS) -> np.ndarray:
    """n directions over [0, 2 pi), nearest the radial direction from the robot base first."""
    p_WB = world.X_WB.translation()
    radial = math.atan2(p_WO[1] - p_WB[1], p_WO[0] - p_WB[0])
    k = np.arange(n)
    offsets = np.where(k % 2 == 1, (k + 1) // 2, -(k // 2)) * (2 * math.pi / n)
    return se2.wrap(radial + offsets)


@dc.dataclass(frozen=True)
class HandCandidate:
    """One point of the search space: pushing direction (rad, in W), preshape, lateral offset (m)."""

    direction: float
    preshape: Preshape
    offset: float


@dc.dataclass
class CandidateLines:
    """Every candidate's hand line, per preshape index as arrays over (direction, offset):
    the start pose X_Wh0 (N, K, 3) backed off until clear of every goal sample, the goal
    samples in it X_h0O (N, K, n, 3), their conservative first-contact x (N, K, n) and
    whether every sample is ahead of the hand (N, K) (else some pass beside it)."""

    directions: np.ndarray
    offsets: np.ndarray
    X_Wh0: list[np.ndarray]
    X_h0O: list[np.ndarray]
    xc: list[np.ndarray]
    clear: list[np.ndarray]

    def order(self, n_preshapes: int) -> list[tuple[int, int, int]]:
        """(direction, preshape, offset) indices in order of preference."""
        offs = np.argsort(np.abs(self.offsets), kind="stable")
        return [(di, pi, int(oi)) for di in range(len(self.directions)) for pi in range(n_preshapes)
                for oi in offs]


def candidate_lines(planner: GraspPlanner, scene: GraspScene, directions: np.ndarray | None = None,
                    allow_beside: bool = False) -> CandidateLines:
    """Step 1 of every candidate (the hand backs off along its line until clear of every
    goal sample), vectorised over directions (default all, in order of preference),
    offsets and samples. A sample beside the hand's lane (never touched) makes a line unclear
    unless ``allow_beside`` (a planner that captures a fraction of the samples)."""
    m = scene.goal_samples[0]
    dirs = candidate_directions(planner.world, m, planner.n_directions) if directions is None \
        else np.asarray(directions, dtype=float)
    offs = np.asarray(planner.offsets, dtype=float)
    G = scene.goal_samples
    N, K, n = len(dirs), len(offs), len(G)
    c, s = np.cos(dirs)[:, None], np.sin(dirs)[:, None]
    dxy = G[None, :, :2] - m[:2]
    X = np.empty((N, K, n, 3))
    X[..., 0] = (c * dxy[..., 0] + s * dxy[..., 1])[:, None, :]
    X[..., 1] = (-s * dxy[..., 0] + c * dxy[..., 1])[:, None, :] - offs[None, :, None]
    X[..., 2] = se2.wrap(G[None, :, 2] - dirs[:, None])[:, None, :]
    u = np.stack([np.cos(dirs), np.sin(dirs)], -1)  # (N, 2)
    v = np.stack([-u[:, 1], u[:, 0]], -1)
    out = CandidateLines(dirs, offs, [], [], [], [])
    for p in planner.preshapes:
        xc = x_contact_max(planner.regions[p], X.reshape(-1, 3)).reshape(N, K, n)
        clear = np.isfinite(xc).all(axis=2) if not allow_beside else np.isfinite(xc).any(axis=2)
        back = np.where(clear, np.max(np.where(np.isfinite(xc), xc, 0.0) - X[..., 0], axis=2), 0.0)
        back = back + START_CLEARANCE
        X0 = X.copy()
        X0[..., 0] += back[..., None]
        p_W = m[:2] + offs[None, :, None] * v[:, None, :] - back[..., None] * u[:, None, :]
        out.X_Wh0.append(np.concatenate([p_W, np.broadcast_to(dirs[:, None, None], (N, K, 1))], -1))
        out.X_h0O.append(X0)
        out.xc.append(xc)
        out.clear.append(clear)
    return out


def x_contact_max(region: CaptureRegion, X_hO: np.ndarray) -> np.ndarray:
    """First-contact x of each sample for the back-off: exact for round objects, else the
    largest tabulated one over the sample's grid cell (conservative clearance); -inf
    where the sample lies beside the region's grid."""
    X = region.to_region_frame(X_hO)
    fy = (X[:, 1] - region.y[0]) / region.spec.dy
    inside = (fy >= 0) & (fy < len(region.y) - 1)
    exact = region.exact_contact(X)
    if exact is not None:
        return np.where(inside, exact[0], -np.inf)
    out = np.full(len(X), -np.inf)
    for i, j in region._nodes(X):
        out = np.maximum(out, region.x_contact[i, j])
    return np.where(inside, out, -np.inf)
