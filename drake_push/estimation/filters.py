"""The conventional particle filter and the manifold particle filter (thesis ch. 6, Algorithm 4).

State: the object's planar pose X_WO. Control: the hand's motion X_WH0 -> X_WH1.
Observation: binary contact readings z of the hand's sensor patches.

Conventional filter (SIR): propagate every particle by the motion model,
weight by p(z | x), resample. With sharp contact sensors the states that
explain a contact reading form a thin contact manifold; propagated particles
almost never land on it, so the weights collapse (particle starvation).

Manifold particle filter: the observation picks the manifold (thesis eq.
6.4): a reading with any contact puts the state on the contact manifold,
none in free space. On the contact manifold it samples from the dual
proposal, i.e. draws states from the observation model restricted to the
manifold (precomputed contact poses, :mod:`drake_push.estimation.manifold`)
and weights each by the motion-propagated belief, estimated with a kernel
density estimate over the previous particles pushed by the motion model. In
free space it runs the conventional update, whose weights reject in-contact
states. Then it resamples.

The kernel of the density estimate is the motion model's process noise
(Gaussian), widened to at least the manifold sampling resolution: with that
kernel the estimate is exactly the density of noise-perturbed propagated
particles. In an update without motion (contact at t = 0, or a hand at rest)
there is no transition noise, and the kernel of the manifold's sampling resolution is
far narrower than the spacing of particles drawn from a broad prior: each
particle would light up only the manifold samples next to it. There the
kernel is at least Silverman's rule-of-thumb bandwidth of the particles
(:func:`silverman_bandwidth`). It is cut off at 3 standard deviations (97% of a 3-D Gaussian's
mass; 4 cost 60% more time for no measured change) and evaluated only at the
manifold samples within that reach, found on a grid of the manifold
(:class:`drake_push.estimation.manifold.ManifoldGrid`), in a compiled loop
(:mod:`drake_push.estimation.kernels`), so it costs O(N x samples in reach),
not O(N^2).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from drake_push.core import se2
from drake_push.core.errors import InputError
from drake_push.estimation import kernels
from drake_push.estimation.manifold import ContactManifold
from drake_push.estimation.motion import QuasiStaticMotionModel
from drake_push.estimation.observation import ContactObservationModel


@dataclass
class Belief:
    """Weighted particles: X_WO (N, 3) and normalised weights (N,)."""

    particles: np.ndarray
    weights: np.ndarray

    def mean(self) -> np.ndarray:
        """Weighted mean pose (x, y, circular mean of theta)."""
        w = self.weights
        th = np.arctan2(w @ np.sin(self.particles[:, 2]), w @ np.cos(self.particles[:, 2]))
        return np.array([w @ self.particles[:, 0], w @ self.particles[:, 1], th])

    def error(self, X_WO_true: np.ndarray) -> float:
        """Position error of the weighted mean pose (m): the estimate's error."""
        m = self.mean()
        return float(np.hypot(m[0] - X_WO_true[0], m[1] - X_WO_true[1]))

    def rmse(self, X_WO_true: np.ndarray) -> float:
        """Root of the weighted mean squared position error of the particles (m): the
        estimate's error and the cloud's spread together (never below :meth:`error`), so a
        collapsed cloud (an impoverished, overconfident filter) scores closer to its error
        than a well-spread one."""
        d = self.particles[:, :2] - np.asarray(X_WO_true, dtype=float)[:2]
        return float(np.sqrt(self.weights @ np.sum(d * d, axis=1)))

    def rmse_theta(self, X_WO_true: np.ndarray, symmetry: int = 1) -> float:
        """Weighted RMS orientation error (rad), modulo the object's ``symmetry`` (2 for a box)."""
        period = 2 * np.pi / symmetry
        d = (self.particles[:, 2] - X_WO_true[2] + period / 2) % period - period / 2
        return float(np.sqrt(self.weights @ (d * d)))


@dataclass
class UpdateInfo:
    """What one update did: contact in the reading; dual proposal used (MPF on a contact
    manifold); effective sample size before resampling; starved (no particle explained
    the reading); wall time (s); distinct particles simulated."""

    contact: bool
    dual: bool
    ess: float
    starved: bool
    seconds: float
    simulated: int
    n_dual: int = 0  # particles drawn from the dual proposal


@dataclass
class _Conventional:
    """The conventional proposal's weighted particles, and what the MPF reuses of it."""

    belief: Belief
    ess: float
    starved: bool
    simulated: int
    pushed: np.ndarray  # noise-free propagated distinct particles (U, 3)
    pushed_weights: np.ndarray  # their prior weights, summed over duplicates (U,)
    log_likelihood: np.ndarray  # (N,) of the noisy propagated particles
    explained: float  # prior mass of the particles that explain the reading


def systematic_resample(weights: np.ndarray, n: int, rng: np.random.Generator) -> np.ndarray:
    """Indices (n,) drawn by systematic resampling (low variance, O(n)), sorted."""
    kernel = kernels.compiled(kernels.systematic_kernel)
    if kernel is not None:
        return kernel(np.ascontiguousarray(weights, dtype=float), int(n), float(rng.random()))
    c = np.cumsum(weights)
    c[-1] = 1.0
    return np.searchsorted(c, (rng.random() + np.arange(n)) / n)


def _relative(X_WA: np.ndarray, X_WB: np.ndarray) -> np.ndarray:
    """se2.relative of one pose and many, compiled where numba is."""
    kernel = kernels.compiled(kernels.frame_kernel)
    return se2.relative(X_WA, X_WB) if kernel is None else kernel(X_WA, X_WB, True)


def _compose(X_AB: np.ndarray, X_BC: np.ndarray) -> np.ndarray:
    """se2.compose of one pose and many, compiled where numba is."""
    kernel = kernels.compiled(kernels.frame_kernel)
    return se2.compose(X_AB, X_BC) if kernel is None else kernel(X_AB, X_BC, False)


def _weigh(prior_w: np.ndarray, ll: np.ndarray, best: float) -> tuple[np.ndarray, float, float, float]:
    """(posterior weights, effective sample size, prior mass within 1 of the best
    log-likelihood ``best``, largest ll); the prior where every particle is infeasible."""
    kernel = kernels.compiled(kernels.weigh_kernel)
    if kernel is not None:
        return kernel(prior_w, ll, best)
    w = _normalise(np.log(prior_w) + ll)
    if w is None:
        w = prior_w
    return w, 1.0 / float(np.sum(w * w)), float(prior_w @ (ll >= best - 1.0)), float(ll.max())


def silverman_bandwidth(X: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """Silverman's rule-of-thumb kernel std (x, y, theta) for weighted poses X (N, 3).

    Per coordinate the weighted std (angles about their circular mean) times
    (4 / ((d + 2) n))^(1 / (d + 4)), for d = 3 and n the effective sample size 1 / sum(w^2)
    of the normalised weights (the filter passes distinct particles with their summed
    weights, so resampled duplicates count once).
    """
    w = np.asarray(weights, dtype=float)
    w = w / w.sum()
    X = np.asarray(X, dtype=float)
    mean_xy = w @ X[:, :2]
    d_th = se2.wrap(X[:, 2] - np.arctan2(w @ np.sin(X[:, 2]), w @ np.cos(X[:, 2])))
    var = np.append(w @ (X[:, :2] - mean_xy) ** 2, w @ d_th ** 2)
    return np.sqrt(var) * (4.0 / (5.0 * (1.0 / float(w @ w)))) ** (1.0 / 7.0)


def _normalise(logw: np.ndarray) -> np.ndarray | None:
    if not np.isfinite(logw).any():
        return None
    w = np.exp(logw - logw[np.isfinite(logw)].max())
    return w / w.sum()


class ParticleFilter:
    """The conventional (SIR) particle filter with the quasi-static motion model."""

    name = "pf"

    def __init__(self, motion: QuasiStaticMotionModel, observation: ContactObservationModel,
                 n_particles: int = 500) -> None:
        if n_particles < 1:
            raise InputError(f"particle filter: need at least 1 particle, got {n_particles}")
        self.motion = motion
        self.observation = observation
        self.n = int(n_particles)

    def initial_belief(self, X_WO_mean: np.ndarray, sigma: np.ndarray, X_WH: np.ndarray,
                       rng: np.random.Generator) -> Belief:
        """Gaussian particles around ``X_WO_mean`` with std ``sigma`` (3,), without the
        ones that penetrate the hand at X_WH (infeasible states)."""
        mean, sigma = np.asarray(X_WO_mean, dtype=float), np.asarray(sigma, dtype=float)
        out = np.zeros((0, 3))
        batch = 2 * self.n
        for _ in range(40):
            X = mean + rng.normal(size=(batch, 3)) * sigma
            X[:, 2] = se2.wrap(X[:, 2])
            d = self.observation.hand_distance(se2.relative(X_WH, X))
            keep = X[d >= -self.observation.penetration_tol]
            out = np.vstack([out, keep])
            if len(out) >= self.n:
                break
            # A mean deep in the hand leaves few feasible draws: draw more at once.
            batch = min(50 * self.n, 4 * batch)
        if len(out) < self.n:
            raise InputError("initial belief: almost every sample penetrates the hand")
        return Belief(out[: self.n], np.full(self.n, 1.0 / self.n))

    def _propagate(self, belief: Belief, X_WH0, X_WH1, rng) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Noise-free pushed particles, simulating each distinct particle once: resampling
        leaves duplicates next to each other (sorted indices), and they share one parameter
        draw. Returns (pushed distinct (U, 3), their summed weights (U,), inverse (N,))."""
        X = belief.particles
        kernel = kernels.compiled(kernels.runs_kernel)
        if kernel is not None:
            starts, inverse, w = kernel(X, belief.weights)
        else:
            new = np.empty(len(X), dtype=bool)
            new[0] = True
            a, b = X[1:], X[:-1]
            new[1:] = (a[:, 0] != b[:, 0]) | (a[:, 1] != b[:, 1]) | (a[:, 2] != b[:, 2])
            starts = np.flatnonzero(new)
            inverse = np.cumsum(new) - 1
            w = np.add.reduceat(belief.weights, starts)
        return self.motion.predict(X[starts], X_WH0, X_WH1, rng), w, inverse

    def _conventional(self, belief, X_WH0, X_WH1, z, rng) -> _Conventional:
        pushed, w_unique, inverse = self._propagate(belief, X_WH0, X_WH1, rng)
        travel = float(np.hypot(X_WH1[0] - X_WH0[0], X_WH1[1] - X_WH0[1]))
        # The motion model's noise (motion.add_noise's draws), applied with the likelihood.
        eps = rng.standard_normal((len(inverse), 3))
        X, ll = self.observation.noisy_log_likelihood_at(z, X_WH1, pushed, inverse, eps,
                                                         self.motion.noise.std(travel))
        best = self.observation.best_log_likelihood(z)
        w, ess, explained, top = _weigh(belief.weights, ll, best)
        # Starved: no particle explains the reading without at least one sensor error.
        return _Conventional(Belief(X, w), ess, bool(top < best - 1.0), len(pushed), pushed, w_unique, ll,
                             explained)

    def update(self, belief: Belief, X_WH0: np.ndarray, X_WH1: np.ndarray, z: np.ndarray,
               rng: np.random.Generator) -> tuple[Belief, UpdateInfo]:
        """One filter step: the hand moved X_WH0 -> X_WH1, then the sensors read z."""
        start = time.perf_counter()
        z = np.asarray(z, dtype=bool)
        X_WH0, X_WH1 = np.asarray(X_WH0, dtype=float), np.asarray(X_WH1, dtype=float)
        c = self._conventional(belief, X_WH0, X_WH1, z, rng)
        b = self._resample(c.belief, rng)
        return b, UpdateInfo(bool(z.any()), False, c.ess, c.starved, time.perf_counter() - start, c.simulated)

    def _resample(self, belief: Belief, rng) -> Belief:
        idx = systematic_resample(belief.weights, self.n, rng)
        return Belief(belief.particles[idx], np.full(self.n, 1.0 / self.n))


class ManifoldParticleFilter(ParticleFilter):
    """The manifold particle filter (thesis Algorithm 4).

    manifold: precomputed contact poses for the observation model's object and hand.
    dual_fraction: the least share of particles drawn from the dual proposal on a contact
    manifold. The rest come from the conventional proposal, as in mixture Monte Carlo
    localisation: both weighted sets estimate the same posterior, so any mix is valid. The
    filter draws as many dual particles as the share of the propagated belief that does not
    explain the reading (all of them when it is starved); by default no more, because a
    dual particle lies on the manifold's orientation grid and is smoothed by the kernel,
    which where the conventional particles explain the reading only blurs them (measured
    with ``bench mpf --prior-level 2`` at 100 Hz, on the same 200 runs: a floor of 0.5 put
    the MPF 0.34 mm behind the PF, no floor 0.23 mm).
    min_bandwidth: smallest kernel std (x, y, theta) of the density estimate; at
    least the manifold's sampling resolution so that the estimate is smooth there.
    The kernel is the process noise widened to ``min_bandwidth``, and at least Silverman's
    bandwidth of the particles in an update without motion (see the module docstring).
    """

    name = "mpf"

    def __init__(self, motion: QuasiStaticMotionModel, observation: ContactObservationModel,
                 manifold: ContactManifold, n_particles: int = 500,
                 min_bandwidth: tuple[float, float, float] | None = None,
                 dual_fraction: float = 0.0) -> None:
        super().__init__(motion, observation, n_particles)
        if not 0.0 <= dual_fraction <= 1.0:
            raise InputError(f"dual fraction must be in [0, 1], got {dual_fraction}")
        self.dual_fraction = float(dual_fraction)
        self.manifold = manifold
        if min_bandwidth is None:
            min_bandwidth = (manifold.spacing, manifold.spacing, 0.5 * manifold.theta_step)
        self.min_bandwidth = np.asarray(min_bandwidth, dtype=float)
        self._pattern_ll: dict[bytes, np.ndarray] = {}

    def update(self, belief: Belief, X_WH0: np.ndarray, X_WH1: np.ndarray, z: np.ndarray,
               rng: np.random.Generator) -> tuple[Belief, UpdateInfo]:
        start = time.perf_counter()
        z = np.asarray(z, dtype=bool)
        if z.shape != (self.observation.size,):
            raise InputError(f"contact reading must have {self.observation.size} entries, got {z.shape}")
        X_WH0, X_WH1 = np.asarray(X_WH0, dtype=float), np.asarray(X_WH1, dtype=float)
        c = self._conventional(belief, X_WH0, X_WH1, z, rng)
        if not z.any():  # free space: the conventional update
            b = self._resample(c.belief, rng)
            return b, UpdateInfo(False, False, c.ess, c.starved, time.perf_counter() - start, c.simulated)
        # Contact manifold. How much of the propagated belief explains the reading decides how
        # many particles the dual proposal must supply.
        conv, ll, simulated = c.belief, c.log_likelihood, c.simulated
        travel = float(np.hypot(X_WH1[0] - X_WH0[0], X_WH1[1] - X_WH0[1]))
        n_dual = min(max(round(self.n * (1.0 - c.explained)), math.ceil(self.dual_fraction * self.n)), self.n)
        if n_dual == 0:  # the propagated belief explains the reading: the conventional update
            b = self._resample(conv, rng)
            return b, UpdateInfo(True, False, c.ess, c.starved, time.perf_counter() - start, simulated)
        prior_H = _relative(X_WH1, c.pushed)
        h = np.hypot(self.motion.noise.std(travel), self.min_bandwidth)
        if travel == 0.0:  # no motion, no transition noise to smooth with
            h = np.maximum(h, silverman_bandwidth(prior_H, c.pushed_weights))
        X = self._dual(z, n_dual, prior_H, c.pushed_weights, h, rng)
        if X is None:
            # No contact state near the propagated belief: the contact manifold carries no
            # posterior mass there (a false positive in free space, say). If any propagated
            # particle has a finite likelihood the conventional update is the posterior (with
            # a sensor error). Otherwise none explains the reading (infeasible, or perfect
            # sensors that rule them all out): we trust the reading and draw from the whole
            # manifold, and where no contact explains it either we keep the propagated belief.
            X = None if np.isfinite(ll).any() else self.manifold.sample(z, self.n, self.observation, rng)
            if X is None:
                b = self._resample(conv, rng)
                return b, UpdateInfo(True, False, c.ess, c.starved, time.perf_counter() - start, simulated)
            n_dual = self.n
            starved = True
        else:
            starved = False
        X = _compose(X_WH1, X)
        if n_dual < self.n:
            X = np.vstack([X, conv.particles[systematic_resample(conv.weights, self.n - n_dual, rng)]])
        ess = float(n_dual + (self.n - n_dual) / (self.n * float(np.sum(conv.weights ** 2))))
        return (Belief(X, np.full(self.n, 1.0 / self.n)),
                UpdateInfo(True, True, ess, starved, time.perf_counter() - start, simulated, n_dual))

    #: Kernel cut-off of the density estimate, standard deviations.
    cut = 3.0

    def _dual(self, z: np.ndarray, n: int, prior_H: np.ndarray, prior_w: np.ndarray, h: np.ndarray,
              rng: np.random.Generator) -> np.ndarray | None:
        """n contact poses X_HO from the dual proposal, resampled by their importance weight.

        Drawing states from p(z | x) on the manifold and weighting them by the density
        estimate of the propagated belief converges, as the draws grow, to drawing
        manifold samples in proportion to p(z | x) * density(x). The precomputed samples
        within the kernels' reach of the propagated particles are few, so we weight all
        of them (no proposal variance) and draw from that (systematically: the draws come
        out sorted, duplicates next to each other). None when no manifold sample is within
        reach of the propagated belief. prior_H: the distinct propagated particles in h,
        prior_w their weights.
        """
        m = self.manifold
        kernel = kernels.compiled(kernels.dual_kernel)
        if kernel is None:
            return self._dual_numpy(z, n, prior_H, prior_w, h, rng)
        g = m.grid
        key = z.tobytes()
        pattern_ll = self._pattern_ll.get(key)
        if pattern_ll is None:  # readings repeat from update to update
            if len(self._pattern_ll) > 256:
                self._pattern_ll.clear()
            pattern_ll = self._pattern_ll[key] = m.pattern_log_likelihoods(z, self.observation)
        drawn, n_cand = kernel(
            np.ascontiguousarray(prior_H), np.ascontiguousarray(prior_w, dtype=float), h, self.cut,
            g.n_theta, g.theta_step, g.x0, g.y0, g.cell, g.nx, g.ny, g.cell_starts, g.cell_x, g.cell_y,
            g.cell_order, pattern_ll, m.pattern_index, int(n), float(rng.random()), g.dens)
        return m.poses[drawn] if n_cand else None

    def _dual_numpy(self, z, n, prior_H, prior_w, h, rng) -> np.ndarray | None:
        """:meth:`_dual` without numba: a k-d tree neighbour search."""
        m = self.manifold
        cut = self.cut
        radius = cut * float(np.max(h / m.scale))
        prior_tree = cKDTree(prior_H / m.scale)
        pairs = prior_tree.sparse_distance_matrix(m.tree, radius, output_type="ndarray")
        if len(pairs) == 0:
            return None
        i, j = pairs["i"], m.tree_ids()[pairs["j"]]
        d = m.poses[j] - prior_H[i]
        d[:, 2] = se2.wrap(d[:, 2])
        q = np.sum((d / h) ** 2, axis=1)
        keep = q < cut * cut
        cand, inv = np.unique(j[keep], return_inverse=True)
        density = np.bincount(inv.reshape(-1), weights=prior_w[i[keep]] * np.exp(-0.5 * q[keep]),
                              minlength=len(cand))
        logw = np.log(np.maximum(density, 1e-300)) + self.observation.log_likelihood_of_contacts(
            z, m.patterns[m.pattern_index[cand]])
        w = _normalise(logw)
        if w is None or len(cand) == 0:
            return None
        return m.poses[cand[systematic_resample(w, n, rng)]]


def kernel_density(X: np.ndarray, centres: np.ndarray, weights: np.ndarray, bandwidth: np.ndarray,
                   chunk: int = 256) -> np.ndarray:
    """Sum_j w_j N(X_i; centres_j, diag(bandwidth^2)) on SE(2) (angles wrapped), up to a constant.

    Kernels are cut off beyond 4 standard deviations. (N,) for X (N, 3).
    """
    X = np.asarray(X, dtype=float)
    inv = 1.0 / np.asarray(bandwidth, dtype=float)
    out = np.empty(len(X))
    for a in range(0, len(X), chunk):
        d = X[a:a + chunk, None, :] - centres[None, :, :]
        d[..., 2] = se2.wrap(d[..., 2])
        q = np.sum((d * inv) ** 2, axis=-1)
        k = np.where(q < 16.0, np.exp(-0.5 * q), 0.0)
        out[a:a + chunk] = k @ weights
    return out
