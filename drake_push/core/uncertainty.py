"""Object pose uncertainty: distributions over SE(2), represented by samples.

A pose is (x, y, theta) of the object frame O in the world plane (m, m, rad).
Every distribution draws reproducible samples from a seed (or a numpy
Generator). The thesis' four uncertainty levels (ch. 2.5, Table 2.1) are
:data:`SIGMA_LEVELS`: sigma1 none (n = 1), sigma2 (0.005 m, 0.034 rad, n = 30),
sigma3 (0.02 m, 0.175 rad, n = 50), sigma4 (0.06 m, 0.785 rad, n = 50).

``truncate`` (in standard deviations) restricts a Gaussian to the box
|dx|, |dy| <= k sigma_xy, |dtheta| <= k sigma_theta: the "inside the modelled
uncertainty" region that executions are drawn from when a planner's promise
is checked against the samples it planned with.
"""

from __future__ import annotations

import dataclasses as dc
import math
from collections.abc import Sequence

import numpy as np

from drake_push.core import se2
from drake_push.core.errors import InputError


def _rng(seed: int | np.random.Generator | None) -> np.random.Generator:
    return seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)


def _mean3(mean: Sequence[float]) -> np.ndarray:
    m = np.asarray(mean, dtype=float).reshape(-1)
    if m.shape != (3,) or not np.isfinite(m).all():
        raise InputError(f"pose distribution: mean must be 3 finite numbers (x, y, theta), got {mean}")
    return m


@dc.dataclass(frozen=True)
class Gaussian:
    """Independent normal noise on x, y (sigma_xy, m) and theta (sigma_theta, rad) around ``mean``.

    The first sample is the mean itself when ``include_mean``: a planner that
    handles the samples then also handles the nominal pose.
    """

    mean: tuple[float, float, float]
    sigma_xy: float = 0.0
    sigma_theta: float = 0.0
    truncate: float | None = None
    include_mean: bool = False

    def __post_init__(self) -> None:
        object.__setattr__(self, "mean", tuple(_mean3(self.mean)))
        if not (math.isfinite(self.sigma_xy) and math.isfinite(self.sigma_theta)) \
                or self.sigma_xy < 0 or self.sigma_theta < 0:
            raise InputError(f"Gaussian pose: sigmas must be finite and >= 0, got "
                             f"{self.sigma_xy}, {self.sigma_theta}")
        if self.truncate is not None and not self.truncate > 0:
            raise InputError(f"Gaussian pose: truncate must be > 0 standard deviations, got {self.truncate}")

    @property
    def sigmas(self) -> np.ndarray:
        return np.array([self.sigma_xy, self.sigma_xy, self.sigma_theta])

    def sample(self, n: int, seed: int | np.random.Generator | None = 0) -> np.ndarray:
        """(n, 3) poses."""
        n = _count(n)
        rng = _rng(seed)
        z = rng.standard_normal((n, 3))
        if self.truncate is not None:  # redraw the coordinates outside the box (exact truncation)
            k = self.truncate
            bad = np.abs(z) > k
            while bad.any():
                z[bad] = rng.standard_normal(int(bad.sum()))
                bad = np.abs(z) > k
        out = np.asarray(self.mean) + z * self.sigmas
        if self.include_mean:
            out[0] = self.mean
        out[:, 2] = se2.wrap(out[:, 2])
        return out

    def contains(self, poses: np.ndarray, k: float) -> np.ndarray:
        """(N,) whether each pose is within k standard deviations per coordinate (zero sigmas: exact)."""
        d = np.asarray(poses, dtype=float).reshape(-1, 3) - np.asarray(self.mean)
        d[:, 2] = se2.wrap(d[:, 2])
        lim = k * self.sigmas + 1e-12
        return np.all(np.abs(d) <= lim, axis=1)


@dc.dataclass(frozen=True)
class UniformBox:
    """Uniform over the box |dx| <= half_extents[0], |dy| <= half_extents[1], |dtheta| <= half_extents[2]."""

    mean: tuple[float, float, float]
    half_extents: tuple[float, float, float]

    def __post_init__(self) -> None:
        object.__setattr__(self, "mean", tuple(_mean3(self.mean)))
        h = np.asarray(self.half_extents, dtype=float).reshape(-1)
        if h.shape != (3,) or not np.isfinite(h).all() or (h < 0).any():
            raise InputError(f"uniform box: half_extents must be 3 finite numbers >= 0, got {h}")
        object.__setattr__(self, "half_extents", tuple(h))

    def sample(self, n: int, seed: int | np.random.Generator | None = 0) -> np.ndarray:
        n = _count(n)
        h = np.asarray(self.half_extents)
        out = np.asarray(self.mean) + _rng(seed).uniform(-1.0, 1.0, (n, 3)) * h
        out[:, 2] = se2.wrap(out[:, 2])
        return out


@dc.dataclass(frozen=True)
class Mixture:
    """A multi-modal belief: component i drawn with probability weights[i] (normalised)."""

    components: tuple
    weights: tuple[float, ...]

    def __post_init__(self) -> None:
        w = np.asarray(self.weights, dtype=float)
        if len(self.components) == 0 or w.shape != (len(self.components),) \
                or not np.isfinite(w).all() or (w < 0).any() or w.sum() <= 0:
            raise InputError("mixture: need one finite weight >= 0 per component, not all zero")
        object.__setattr__(self, "components", tuple(self.components))
        object.__setattr__(self, "weights", tuple(w / w.sum()))

    def sample(self, n: int, seed: int | np.random.Generator | None = 0) -> np.ndarray:
        n = _count(n)
        rng = _rng(seed)
        which = rng.choice(len(self.components), size=n, p=np.asarray(self.weights))
        out = np.empty((n, 3))
        for i, comp in enumerate(self.components):
            idx = np.flatnonzero(which == i)
            if idx.size:
                out[idx] = comp.sample(idx.size, rng)
        return out


def _count(n: int) -> int:
    if isinstance(n, bool) or int(n) != n or n < 1:
        raise InputError(f"number of samples must be a positive integer, got {n}")
    return int(n)


@dc.dataclass(frozen=True)
class SigmaLevel:
    """One of the thesis' uncertainty levels."""

    index: int
    sigma_xy: float  # m
    sigma_theta: float  # rad
    samples: int

    def distribution(self, mean: Sequence[float], truncate: float | None = None,
                     include_mean: bool = True) -> Gaussian:
        return Gaussian(tuple(mean), self.sigma_xy, self.sigma_theta, truncate, include_mean)


#: Thesis Table 2.1's levels sigma1..sigma4.
SIGMA_LEVELS: dict[int, SigmaLevel] = {
    1: SigmaLevel(1, 0.0, 0.0, 1),
    2: SigmaLevel(2, 0.005, 0.034, 30),
    3: SigmaLevel(3, 0.02, 0.175, 50),
    4: SigmaLevel(4, 0.06, 0.785, 50),
}


def sigma_level(index: int) -> SigmaLevel:
    if index not in SIGMA_LEVELS:
        raise InputError(f"uncertainty level must be one of {sorted(SIGMA_LEVELS)}, got {index}")
    return SIGMA_LEVELS[index]


def object_samples(obj, seed: int | np.random.Generator | None = 0, include_mean: bool = True) -> np.ndarray:
    """Pose samples (n, 3) of a :class:`drake_push.core.world.WorldObject` from its scenario uncertainty
    (the pose itself when it has none)."""
    if obj.sigma_xy == 0 and obj.sigma_theta == 0:
        return np.asarray(obj.pose, dtype=float).reshape(1, 3)
    dist = Gaussian(tuple(obj.pose), obj.sigma_xy, obj.sigma_theta, include_mean=include_mean)
    return dist.sample(obj.samples, seed)
