"""Observation model of binary contact sensors (thesis ch. 6).

A sensor patch is in contact when the object is within ``contact_distance``
of it. Each reading is wrong with the false-positive rate (reads contact, no
contact) or the false-negative rate (misses a contact), independently per
patch, so

    p(z | x) = prod_s p(z_s | c_s(x)),  c_s(x) = [d_s(x) < contact_distance].

States where the object penetrates the hand deeper than ``penetration_tol``
are infeasible: probability zero whatever the reading.

Rates of zero are perfect sensors: a state then explains a reading exactly or
has probability zero (log-likelihood -inf). That is the sharpest contact
manifold, the case in which a conventional particle filter starves: when no
particle explains a reading, it has nothing to weight them by.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from drake_push.core import se2
from drake_push.core.errors import InputError
from drake_push.estimation import kernels
from drake_push.estimation.geometry import ObjectOutline, PolygonSet, signed_distances
from drake_push.estimation.sensors import SensorLayout

_IDENTITY = np.zeros(3)

#: Stands for log(0) inside sums: finite, so that 0 * log(0) stays 0 and a sum
#: with an impossible term stays far below any sum of possible ones (a few
#: hundred patches, each at least log(5e-324) = -745), then becomes -inf.
_IMPOSSIBLE = -1e9


@dataclass(frozen=True)
class SensorNoise:
    """Per-patch, per-reading error probabilities of the simulated sensors."""

    false_positive: float = 0.0
    false_negative: float = 0.0

    def __post_init__(self) -> None:
        for name in ("false_positive", "false_negative"):
            v = getattr(self, name)
            if not (np.isfinite(v) and 0.0 <= v < 0.5):
                raise InputError(f"sensor {name.replace('_', '-')} rate must be in [0, 0.5), got {v}")


@dataclass(frozen=True)
class ContactObservationModel:
    """p(z | X_HO) for an object outline and a sensor layout, vectorised over poses.

    hand: every hand polygon (sensors and knuckles) in h, for penetration.
    noise: the error rates the model assumes (zero: perfect sensors, see the module docstring).
    """

    layout: SensorLayout
    outline: ObjectOutline
    hand: PolygonSet
    contact_distance: float = 0.002  # m
    noise: SensorNoise = field(default_factory=SensorNoise)
    penetration_tol: float = 0.002  # m

    def __post_init__(self) -> None:
        if not (np.isfinite(self.contact_distance) and self.contact_distance > 0):
            raise InputError(f"contact distance must be > 0 m, got {self.contact_distance}")

    @property
    def size(self) -> int:
        return self.layout.size

    @cached_property
    def _arrays(self) -> tuple:
        """The outline, sensor pieces and hand as the compiled kernels' arguments."""
        pieces = self.layout.piece_set
        region = self.layout.region_index()
        patch_starts, patch_c, patch_r = kernels.piece_groups(pieces, self.layout.piece_patch)
        region_starts = np.flatnonzero(np.r_[True, region[1:] != region[:-1], True]).astype(np.int64)
        piece_region = region[self.layout.piece_patch]
        region_groups = kernels.piece_groups(pieces, piece_region)
        _, region_c, region_r = region_groups
        return (kernels.outline_arrays(self.outline), kernels.polygon_arrays(pieces),
                (np.ascontiguousarray(self.layout.piece_patch, dtype=np.int64), *region_groups),
                kernels.polygon_arrays(self.hand),
                (region_starts, region_c, region_r, patch_starts, patch_c, patch_r))

    def patch_distances(self, X_HO: np.ndarray) -> np.ndarray:
        """(N, S) signed distances to the patches: exact below 2 x the contact distance,
        otherwise a lower bound of at least that."""
        cutoff = 2 * self.contact_distance
        kernel = kernels.compiled(kernels.patch_distances_kernel)
        if kernel is not None:
            outline, pieces, patch, _, _ = self._arrays
            X = np.ascontiguousarray(X_HO, dtype=float).reshape(-1, 3)
            return kernel(X, *outline, *pieces, *patch, self.size, cutoff)
        d = signed_distances(self.outline, X_HO, self.layout.piece_set, cutoff)
        return self.layout.patch_minimum(d)

    def contacts(self, X_HO: np.ndarray) -> np.ndarray:
        """(N, S) noise-free readings at poses X_HO (N, 3)."""
        return self.patch_distances(X_HO) < self.contact_distance

    def hand_distance(self, X_HO: np.ndarray, cutoff: float = 0.01) -> np.ndarray:
        """(N,) signed distance from the object to the whole hand (exact below ``cutoff``)."""
        kernel = kernels.compiled(kernels.hand_distance_kernel)
        if kernel is not None:
            outline, _, _, hand, _ = self._arrays
            X = np.ascontiguousarray(X_HO, dtype=float).reshape(-1, 3)
            return kernel(X, *outline, *hand, float(cutoff))
        return signed_distances(self.outline, X_HO, self.hand, cutoff).min(axis=1)

    @cached_property
    def log_rates(self) -> np.ndarray:
        """log of (false positive, true negative, false negative, true positive) rates
        (-inf for a rate of zero)."""
        fp, fn = self.noise.false_positive, self.noise.false_negative
        with np.errstate(divide="ignore"):
            return np.array([np.log(fp), np.log1p(-fp), np.log(fn), np.log1p(-fn)])

    @cached_property
    def _sum_log_rates(self) -> np.ndarray:
        """log_rates with log(0) as the finite :data:`_IMPOSSIBLE`, for sums of counted terms."""
        return np.maximum(self.log_rates, _IMPOSSIBLE)

    @staticmethod
    def _impossible_to_inf(ll: np.ndarray) -> np.ndarray:
        """Sums over ``_sum_log_rates`` that include an impossible term -> -inf."""
        return np.where(ll < 0.5 * _IMPOSSIBLE, -np.inf, ll)

    def best_log_likelihood(self, z: np.ndarray) -> float:
        """log p(z | c = z): the likelihood of a state that explains the reading exactly."""
        _, log_tn, _, log_tp = self.log_rates
        n = int(np.count_nonzero(z))
        return float(n * log_tp + (len(z) - n) * log_tn)

    def log_likelihood_of_counts(self, n_tp: np.ndarray, n_fn: np.ndarray, n_fp: np.ndarray | float,
                                 n_tn: np.ndarray) -> np.ndarray:
        """log p(z | c) from the counts of the four (reading, truth) combinations (arrays)."""
        log_fp, log_tn, log_fn, log_tp = self._sum_log_rates
        return self._impossible_to_inf(n_tp * log_tp + n_fn * log_fn + n_fp * log_fp + n_tn * log_tn)

    def log_likelihood_of_contacts(self, z: np.ndarray, contacts: np.ndarray) -> np.ndarray:
        """log p(z | c) for readings z (S,) and noise-free contact patterns c (M, S)."""
        z = np.asarray(z, dtype=bool)
        c = np.asarray(contacts, dtype=bool)
        return self.log_likelihood_of_counts((c & z).sum(-1), (c & ~z).sum(-1), (~c & z).sum(-1),
                                             (~c & ~z).sum(-1))

    def log_likelihood(self, z: np.ndarray, X_HO: np.ndarray) -> np.ndarray:
        """log p(z | X_HO) (N,), -inf where the object penetrates the hand."""
        return self.log_likelihood_at(z, _IDENTITY, X_HO)

    def noisy_log_likelihood_at(self, z: np.ndarray, X_WH: np.ndarray, pushed: np.ndarray,
                                inverse: np.ndarray, eps: np.ndarray, std: np.ndarray
                                ) -> tuple[np.ndarray, np.ndarray]:
        """(X_WO, log p(z | X_WO)) for X_WO = pushed[inverse] + eps * std (angles wrapped): the
        filters' noisy propagated particles and their likelihood."""
        z = np.asarray(z, dtype=bool)
        kernel = kernels.compiled(kernels.noise_kernel)
        if kernel is None:
            X = pushed[inverse] + eps * std
            X[:, 2] = se2.wrap(X[:, 2])
            return X, self.log_likelihood_at(z, X_WH, X)
        X = kernel(pushed, np.ascontiguousarray(inverse, dtype=np.int64), eps,
                              np.asarray(std, dtype=float))
        return X, self.log_likelihood_at(z, X_WH, X)

    def log_likelihood_at(self, z: np.ndarray, X_WH: np.ndarray, X_WO: np.ndarray) -> np.ndarray:
        """log p(z | X_WO) (N,) with the hand at X_WH, -inf where the object penetrates the hand."""
        X = np.asarray(X_WO, dtype=float).reshape(-1, 3)
        z = np.asarray(z, dtype=bool)
        if z.shape != (self.size,):
            raise InputError(f"contact reading must have {self.size} entries, got shape {z.shape}")
        outline, pieces, _, _, levels = self._arrays
        # A rectangular object (a box) has its own kernel: see kernels.contact_ll_rect_kernel.
        kernel = kernels.compiled(kernels.contact_ll_rect_kernel if outline[-1][6] != 0.0
                                  else kernels.contact_ll_kernel)
        if kernel is not None:
            ll = kernel(np.ascontiguousarray(X), np.asarray(X_WH, dtype=float), *outline, *pieces,
                        *levels, self.contact_distance, self.contact_distance, self.penetration_tol, z,
                        self._sum_log_rates)
            return self._impossible_to_inf(ll)
        if X_WH is not _IDENTITY:
            X = se2.relative(X_WH, X)
        d = self.patch_distances(X)
        ll = self.log_likelihood_of_contacts(z, d < self.contact_distance)
        # The patches tile the whole hand (knuckles are part of the palm region), so the
        # deepest patch overlap is the hand's.
        return np.where(d.min(axis=1) < -self.penetration_tol, -np.inf, ll)

    def read(self, X_HO: np.ndarray, rng: np.random.Generator,
             noise: SensorNoise | None = None) -> np.ndarray:
        """A simulated reading (S,) bool of the true pose X_HO (3,), with ``noise`` (default none)."""
        c = self.contacts(np.asarray(X_HO, dtype=float).reshape(1, 3))[0]
        if noise is None:
            return c
        flip = rng.random(c.shape) < np.where(c, noise.false_negative, noise.false_positive)
        return c ^ flip
