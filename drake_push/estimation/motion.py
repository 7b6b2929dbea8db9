"""Motion model of a pushed object: the batched quasi-static pusher plus process noise.

Between two filter updates the hand moves from X_WH0 to X_WH1. Every particle
is pushed along that hand path by :func:`drake_push.mechanics.simulate.simulate_push`
with its own limit-surface c (drawn between the values of the object's
pressure distributions) and hand-object friction mu_c (drawn from the
object's range; a calibrated object: c and mu_c drawn in its calibrated intervals and the
centre of friction one of the corners of its calibrated interval, the capture regions' cases),
then perturbed by Gaussian noise whose variance grows with
the distance the hand travelled (model error accrues with pushing, not with
the update rate). The simulator leaves the particles the hand does not reach
where they are: a resting object does not move.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from drake_push.core import se2
from drake_push.core.errors import InputError
from drake_push.estimation.geometry import ObjectOutline
from drake_push.mechanics.pusher import Pusher
from drake_push.mechanics.simulate import simulate_push


@dataclass(frozen=True)
class ProcessNoise:
    """Gaussian pose noise per ``per_distance`` metres of hand travel (std grows with sqrt(travel)).

    It stands for what the quasi-static model leaves out (support friction
    variation, compliance); the unknown c and mu_c are already drawn per
    particle. The defaults, 1 mm and 0.02 rad per centimetre of push, keep the
    model error small, as it is where the true object follows the same model.
    floor_xy / floor_theta: noise added at every update whatever the travel
    (roughening); zero by default, because it makes the filters depend on the
    update rate and hides particle starvation.
    """

    sigma_xy: float = 0.001  # m
    sigma_theta: float = 0.02  # rad
    per_distance: float = 0.01  # m of hand travel
    floor_xy: float = 0.0  # m
    floor_theta: float = 0.0  # rad

    def std(self, travel: float) -> np.ndarray:
        """(sigma_x, sigma_y, sigma_theta) for a step in which the hand moved ``travel`` metres."""
        k = math.sqrt(max(travel, 0.0) / self.per_distance)
        xy = math.hypot(self.sigma_xy * k, self.floor_xy)
        return np.array([xy, xy, math.hypot(self.sigma_theta * k, self.floor_theta)])


@dataclass(frozen=True)
class QuasiStaticMotionModel:
    """Batched quasi-static pushing of N particles by the hand.

    footprint: the object's support footprint (:mod:`drake_push.core.footprint`).
    outline: its outline at the hand's height.
    hand_polygons: the hand's footprint polygons in h (the pusher).
    c_range, mu_range: (low, high) of the limit-surface c (m) and of mu_c.
    centres: a calibrated object's centres of friction in O, each particle pushed about one
    drawn at random (the simulator takes one centre per batch, so a finite set: the corners
    of the calibrated interval bracket its effect); None: the footprint's centroid.
    max_sweeps: LCP sweeps of the simulator (fewer is faster, less exact
    with several contacts).
    """

    footprint: object
    outline: ObjectOutline
    hand_polygons: tuple[np.ndarray, ...]
    c_range: tuple[float, float]
    mu_range: tuple[float, float]
    noise: ProcessNoise = ProcessNoise()
    max_sweeps: int = 20
    max_step: float = 0.002  # m, the simulator's internal substep
    centres: tuple[tuple[float, float], ...] | None = None

    def __post_init__(self) -> None:
        lo, hi = self.c_range
        if not (0 < lo <= hi):
            raise InputError(f"motion model: need 0 < c_low <= c_high, got {self.c_range}")
        lo, hi = self.mu_range
        if not (0 <= lo <= hi):
            raise InputError(f"motion model: need 0 <= mu_low <= mu_high, got {self.mu_range}")
        if self.centres is not None and not self.centres:
            raise InputError("motion model: centres must hold at least one centre of friction")

    @cached_property
    def pusher(self):
        return Pusher(polygons=tuple(np.asarray(p, dtype=float) for p in self.hand_polygons),
                      name="barrett_hand")

    def draw_parameters(self, n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        """(c, mu_c), each (n,), uniform over their ranges."""
        return rng.uniform(*self.c_range, size=n), rng.uniform(*self.mu_range, size=n)

    def draw_centres(self, n: int, rng: np.random.Generator) -> np.ndarray | None:
        """Centres of friction (n, 2) in O drawn among :attr:`centres`; None (and no draw,
        so an uncalibrated filter's random stream is unchanged) without them."""
        if self.centres is None:
            return None
        return np.asarray(self.centres, dtype=float)[rng.integers(len(self.centres), size=n)]

    def push(self, path: np.ndarray, X: np.ndarray, c: np.ndarray, mu: np.ndarray,
             centre: np.ndarray | None, **options) -> np.ndarray:
        """Poses (n, S + 1, 3) of X (n, 3) pushed along ``path`` with per-particle c, mu_c and
        centre of friction (n, 2) or None: one simulator batch per distinct centre. ``options``:
        ``simulate_push``'s max_step and max_sweeps (default: this model's)."""
        kw = {"max_step": self.max_step, "max_sweeps": self.max_sweeps} | options
        return simulate_push(self.footprint, self.pusher, path, X, mu_c=mu, c=c, centre=centre, **kw).poses

    def predict(self, X_WO: np.ndarray, X_WH0: np.ndarray, X_WH1: np.ndarray,
                rng: np.random.Generator) -> np.ndarray:
        """Noise-free pushed poses (N, 3) of particles X_WO (N, 3), parameters drawn per particle."""
        X = np.array(X_WO, dtype=float).reshape(-1, 3)
        if np.array_equal(X_WH0, X_WH1):
            return X
        # Every particle goes to the simulator: it leaves the ones the hand does not reach
        # where they are, more cheaply than a reach test of our own (measured).
        c, mu = self.draw_parameters(len(X), rng)
        centre = self.draw_centres(len(X), rng)
        path = np.vstack([X_WH0, X_WH1]).astype(float)
        # Contiguous, like the no-motion branch: the compiled kernels downstream would
        # otherwise be compiled a second time for a strided layout.
        X = np.ascontiguousarray(self.push(path, X, c, mu, centre)[:, -1])
        X[:, 2] = se2.wrap(X[:, 2])
        return X

    def add_noise(self, X_WO: np.ndarray, travel: float, rng: np.random.Generator) -> np.ndarray:
        """X_WO perturbed by the process noise of a step of ``travel`` metres."""
        X = rng.standard_normal(np.shape(X_WO))
        X *= self.noise.std(travel)
        X += X_WO
        X[:, 2] = se2.wrap(X[:, 2])
        return X

    def sample(self, X_WO: np.ndarray, X_WH0: np.ndarray, X_WH1: np.ndarray,
               rng: np.random.Generator) -> np.ndarray:
        """Draws from p(x_t | x_{t-1}, u_t): pushed, then perturbed."""
        travel = float(np.hypot(*(np.asarray(X_WH1)[:2] - np.asarray(X_WH0)[:2])))
        return self.add_noise(self.predict(X_WO, X_WH0, X_WH1, rng), travel, rng)
