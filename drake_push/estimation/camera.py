"""Object pose estimates from a depth camera's label and depth images (for rearrangement with
feedback, thesis ch. 7): what the robot sees after each action.

Measurement. The pixels of an object's render label are back-projected through the depth
camera's pinhole model into W; of those points, the ones within :data:`TOP_BAND` of the object's
top (support height plus the type's height) are its top face, which a camera above the table sees
whole unless the arm covers it. The top face's centroid gives (x, y) (less the top parts' centroid
in O, turned by theta); its principal axis gives theta modulo pi against the top section's own
principal axis in O; the multiple of pi (and theta of a round top, whose axis says nothing) is
the one nearest the prior pose. Fewer than :data:`MIN_PIXELS` top points: not seen.

Noise model (stated, and what the planner is told): the measurement above is exact up to the
pixels (about 2 mm at 1.5 m for a 640 x 480, 45 degree camera; measured on the Fig. 7.1 scene's
rendered images: up to 6 mm in x, y and 1 mrad in theta, the far edge's mixed pixels biasing x
towards the camera); a real depth camera adds noise, which :class:`CameraNoise` models as
independent Gaussians on the estimate, ``x, y ~ N(x_true, sigma_xy)`` and
``theta ~ N(theta_true, sigma_theta)``, with the defaults :data:`SIGMA_XY` = 5 mm and
:data:`SIGMA_THETA` = 0.02 rad; the planner is told the sum of both errors' size,
:data:`BELIEF_SIGMA_XY` = 1 cm and :data:`SIGMA_THETA`. The belief handed to the planner is
``samples`` poses drawn from the same Gaussian around the (noisy) estimate.
"""

from __future__ import annotations

import dataclasses as dc
import math

import numpy as np
import shapely
from scipy.optimize import minimize

from drake_push.core import se2
from drake_push.core.objects import ObjectType

#: Points (m) below an object's top still counted as its top face.
TOP_BAND = 0.012
#: Fewest top-face points for an estimate.
MIN_PIXELS = 15
#: Fits (RMS distance of the seen top points outside the top section, m) this close count as equal.
FIT_TOL = 0.001
#: Eigenvalue ratio below which a top section has no principal axis (round or square).
ISOTROPIC_RATIO = 1.3
#: The stated noise model's defaults (m, rad) and belief size.
SIGMA_XY = 0.005
SIGMA_THETA = 0.02
SAMPLES = 10
#: The position uncertainty (m) the belief carries: the added noise and the measurement's own error.
BELIEF_SIGMA_XY = 0.01


@dc.dataclass(frozen=True)
class DepthCamera:
    """A pinhole depth camera: focal lengths and principal point (pixels), and X_WD (4 x 4), the
    pose of its frame D (Drake's convention: +z out of the lens, +x right, +y down) in W."""

    fx: float
    fy: float
    cx: float
    cy: float
    X_WD: np.ndarray

    def backproject(self, depth: np.ndarray, mask: np.ndarray) -> np.ndarray:
        """Points p_W (k, 3) of the pixels in ``mask`` (bool image) with a finite depth (m)."""
        v, u = np.nonzero(mask & np.isfinite(depth) & (depth > 0))
        z = depth[v, u].astype(float)
        p_D = np.column_stack([(u - self.cx) * z / self.fx, (v - self.cy) * z / self.fy, z])
        X = np.asarray(self.X_WD, dtype=float)
        return p_D @ X[:3, :3].T + X[:3, 3]


@dc.dataclass(frozen=True)
class CameraNoise:
    """The observation noise model (see the module docstring): Gaussian, per estimate."""

    sigma_xy: float = SIGMA_XY
    sigma_theta: float = SIGMA_THETA
    samples: int = SAMPLES
    #: The belief's position spread (m): at least the added noise's.
    belief_sigma_xy: float = BELIEF_SIGMA_XY

    def __post_init__(self) -> None:
        if self.sigma_xy < 0 or self.sigma_theta < 0 or self.samples < 1:
            raise ValueError("camera noise: sigmas must be >= 0 and samples >= 1")

    def corrupt(self, X: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """The estimate ``X`` (x, y, theta) with the model's noise added."""
        out = np.asarray(X, dtype=float) + rng.standard_normal(3) * [self.sigma_xy, self.sigma_xy,
                                                                     self.sigma_theta]
        out[2] = float(se2.wrap(out[2]))
        return out

    def belief(self, X: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """``samples`` poses (n, 3) around ``X``, the first ``X`` itself (the planners' convention:
        sample 0 is the mean)."""
        n = self.samples
        out = np.repeat(np.asarray(X, dtype=float)[None], n, axis=0)
        sxy = max(self.sigma_xy, self.belief_sigma_xy)
        out[1:] += rng.standard_normal((n - 1, 3)) * [sxy, sxy, self.sigma_theta]
        out[:, 2] = se2.wrap(out[:, 2])
        return out


def _top_parts_frame(otype: ObjectType, n: int = 24) -> tuple[np.ndarray, float | None]:
    """The top section's centroid c_O (2,) and principal-axis angle in O (None if isotropic)."""
    top = max(p.z[1] for p in otype.parts)
    sections = [p.section() for p in otype.parts if p.z[1] >= top - TOP_BAND]
    pts = []
    for s in sections:
        x0, y0, x1, y1 = s.bounds
        gx, gy = np.meshgrid(np.linspace(x0, x1, n), np.linspace(y0, y1, n))
        g = np.column_stack([gx.ravel(), gy.ravel()])
        pts.append(g[shapely.contains_xy(s.buffer(1e-9), g[:, 0], g[:, 1])])
    pts = np.concatenate(pts)
    return pts.mean(axis=0), _axis(pts)


def _axis(pts: np.ndarray) -> float | None:
    """The principal-axis angle of planar points (rad, mod pi), None when their spread is isotropic."""
    if len(pts) < 3:
        return None
    w, v = np.linalg.eigh(np.cov((pts - pts.mean(axis=0)).T))
    if w[1] < ISOTROPIC_RATIO * max(w[0], 1e-12):
        return None
    return math.atan2(v[1, 1], v[0, 1])


def estimate_pose(points_W: np.ndarray, otype: ObjectType, support_z: float, prior: np.ndarray
                  ) -> np.ndarray | None:
    """The planar pose X_WO (x, y, theta) of an object of type ``otype`` standing on a support at
    ``support_z`` from its back-projected points (see the module docstring), or None when too few
    of its top face are seen. ``prior``: the last pose believed (resolves theta's ambiguity, and
    which part a partly hidden top face shows)."""
    pts = np.asarray(points_W, dtype=float).reshape(-1, 3)
    top = pts[pts[:, 2] >= support_z + otype.height - TOP_BAND]
    if len(top) < MIN_PIXELS:
        return None
    c_O, beta = _top_parts_frame(otype)
    alpha = _axis(top[:, :2])
    prior = np.asarray(prior, dtype=float)
    theta = float(prior[2])
    if alpha is not None and beta is not None:
        base = alpha - beta  # theta modulo pi: the multiple of pi nearest the prior
        theta = base + math.pi * round((prior[2] - base) / math.pi)
    theta = float(se2.wrap(theta))
    c, s = math.cos(theta), math.sin(theta)
    p = top[:, :2].mean(axis=0) - np.array([c * c_O[0] - s * c_O[1], s * c_O[0] + c * c_O[1]])
    return _fit_top(top[:, :2], otype, np.array([p[0], p[1], theta]), prior,
                    turn=alpha is not None and beta is not None)


def _fit_top(top_W: np.ndarray, otype: ObjectType, estimate: np.ndarray, prior: np.ndarray,
             turn: bool) -> np.ndarray:
    """The centroid ``estimate`` if the top section placed there holds the seen top points
    ``top_W`` (k, 2) (RMS distance outside it within :data:`FIT_TOL`), else the pose that holds them
    best, refined from the estimate and from the ``prior`` (theta too if ``turn``), of fits equally
    good the nearest the prior. The centroid is right only when the whole top face is seen: with a
    dumbbell's plate hidden, the centroid of the other put it 11 cm along its bar, where the fit
    from the prior finds the plates' places."""
    section = _top_section(otype)
    if math.sqrt(_outside_cost(estimate, top_W, section)) <= FIT_TOL:
        return estimate
    fits = []
    for start in (estimate, prior if turn else np.array([prior[0], prior[1], estimate[2]])):
        x0 = start if turn else start[:2]

        def cost(x, th=float(start[2])):
            return _outside_cost(x if turn else np.array([x[0], x[1], th]), top_W, section)

        r = minimize(cost, x0, method="Nelder-Mead", options={"xatol": 1e-4, "fatol": 1e-10, "maxiter": 400})
        x = np.array([r.x[0], r.x[1], float(se2.wrap(r.x[2])) if turn else float(start[2])])
        fits.append((math.sqrt(max(float(r.fun), 0.0)), x))
    best = min(f for f, _ in fits)
    good = [x for f, x in fits if f <= best + FIT_TOL]
    return min(good, key=lambda x: float(np.hypot(*(x[:2] - prior[:2]))))


def _outside_cost(pose: np.ndarray, top_W: np.ndarray, section) -> float:
    """Mean squared distance (m^2) of the points from the top section placed at ``pose``."""
    c, s = math.cos(pose[2]), math.sin(pose[2])
    d = top_W - pose[:2]
    p_O = np.column_stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]])
    return float(np.mean(shapely.distance(section, shapely.points(p_O)) ** 2))


def _top_section(otype: ObjectType) -> shapely.Geometry:
    """The union of the type's top parts' sections (in O), the face a camera above sees."""
    top = max(p.z[1] for p in otype.parts)
    g = shapely.union_all([p.section() for p in otype.parts if p.z[1] >= top - TOP_BAND])
    shapely.prepare(g)
    return g


def estimate_poses(labels: np.ndarray, depth: np.ndarray, camera: DepthCamera,
                   objects: dict[str, tuple[int, ObjectType, float, np.ndarray]]
                   ) -> dict[str, np.ndarray]:
    """Pose estimates of the ``objects`` (name -> (render label, type, support height, prior
    pose)) seen in the label and depth images; the unseen are left out."""
    labels = np.asarray(labels).reshape(np.shape(depth)[:2])
    depth = np.asarray(depth, dtype=float).reshape(labels.shape)
    out = {}
    for name, (label, otype, z, prior) in objects.items():
        X = estimate_pose(camera.backproject(depth, labels == label), otype, z, prior)
        if X is not None:
            out[name] = X
    return out
