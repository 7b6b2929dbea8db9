"""Where the pushed object goes during a push, conservatively, for the obstacle tests.

Per goal sample: a box in frame h0 (the hand at the start of the push) from the sample's
start to the hand's end, over the sample's lateral envelope tabulated with the capture
region, grown by the object's bounding radius. A sample the push never touches does not
move (:func:`pushed`), so it sweeps nothing.
"""

from __future__ import annotations

import numpy as np
import shapely

from drake_push.core import se2


def object_sweep(X_Wh0: np.ndarray, X_h0O: np.ndarray, env: np.ndarray, D: float, R: float) -> np.ndarray:
    """Conservative outline of where the pushed object's samples go during the push, in W:
    per sample the box from its start to the hand's end, over its tabulated lateral envelope
    (an array of polygons)."""
    return object_sweeps(np.asarray(X_Wh0, dtype=float)[None], np.asarray(X_h0O)[None], np.asarray(env)[None],
                         np.array([D]), R)


def object_sweeps(X_Wh0: np.ndarray, X_h0O: np.ndarray, env: np.ndarray, D: np.ndarray, R: float
                  ) -> np.ndarray:
    """:func:`object_sweep` of M candidates at once: start poses (M, 3), samples (M, n, 3),
    envelopes (M, n, 3), push distances (M,) -> (M * n,) polygons, candidate-major."""
    return shapely.polygons(object_sweep_boxes(X_Wh0, X_h0O, env, D, R).reshape(-1, 4, 2))


def object_sweep_boxes(X_Wh0: np.ndarray, X_h0O: np.ndarray, env: np.ndarray, D: np.ndarray, R: float
                       ) -> np.ndarray:
    """The corners (M, n, 4, 2) in W of :func:`object_sweeps`' boxes."""
    x0 = X_h0O[..., 0] - R
    x1 = D[:, None] + np.where(np.isfinite(env[..., 2]), env[..., 2], X_h0O[..., 0]) + R
    ylo, yhi = env[..., 0] - R, env[..., 1] + R
    cx = np.stack([x0, x1, x1, x0], -1)  # (M, n, 4)
    cy = np.stack([ylo, ylo, yhi, yhi], -1)
    return se2.transform_points(X_Wh0[:, None, :], np.stack([cx, cy], -1))


def pushed(X_h0O: np.ndarray, xc: np.ndarray, D: np.ndarray) -> np.ndarray:
    """Whether a push of D (M,) touches each sample (M, n) at all: its free gap, from its pose
    X_h0O (M, n, 3) and its conservative (largest) first-contact x ``xc`` (M, n), is below D.
    An untouched sample does not move, so it sweeps nothing."""
    return X_h0O[..., 0] - xc < D[:, None] + 1e-9
