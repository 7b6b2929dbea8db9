"""Ellipsoidal limit surface (Howe and Cutkosky; thesis ch. 2.1).

In the object frame with its origin at the centre of friction C (the pressure
centroid), the limit surface is approximated by the ellipsoid
``(fx/f_max)^2 + (fy/f_max)^2 + (m/m_max)^2 = 1``. Its normal gives the
object's twist, ``V = (vx, vy, w) ~ (fx, fy, m / c^2)`` with
``c = m_max / f_max`` = the pressure-weighted mean distance of the support
from C. ``c`` depends on the footprint and the pressure distribution only,
not on the mass or the support friction (both scale f_max and m_max alike).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from drake_push.core.errors import InputError
from drake_push.core.footprint import Footprint

#: Named pressure distributions accepted by :func:`limit_surface`.
PRESSURES = ("uniform", "rim", "centre")

Pressure = str | Callable[[np.ndarray], np.ndarray] | tuple[np.ndarray, np.ndarray]


@dataclass(frozen=True)
class LimitSurface:
    """Ellipsoidal limit surface of one object.

    c: m_max / f_max (m). p_OC: centre of friction in the object frame (2,), m.
    f_max: maximum support friction force (N) = mu_s * weight; it only scales
    forces, never motions.
    """

    c: float
    p_OC: np.ndarray
    f_max: float = 1.0

    @property
    def m_max(self) -> float:
        return self.c * self.f_max


def pressure_samples(
    footprint: Footprint, pressure: Pressure = "uniform", n: int = 2000
) -> tuple[np.ndarray, np.ndarray]:
    """Points (m, 2) in O and non-negative pressure weights (m,) summing to 1.

    ``pressure``: ``"uniform"`` over the footprint; ``"rim"`` all on the
    boundary (the largest c a footprint can have for a given centre);
    ``"centre"`` decreasing linearly from the centroid to zero at the farthest
    point (a load concentrated near the middle, e.g. a bottle with a concave
    base has the opposite, rim); a callable ``p(points) -> weights`` evaluated
    on the area quadrature; or explicit ``(points, weights)``.
    """
    if isinstance(pressure, str):
        if pressure == "uniform":
            p, w = footprint.area_quadrature(n)
        elif pressure == "rim":
            p, w = footprint.rim_quadrature(n)
        elif pressure in ("centre", "center"):
            p, w = footprint.area_quadrature(n)
            r = np.linalg.norm(p - footprint.centroid, axis=1)
            w = w * np.clip(1.0 - r / max(r.max(), 1e-300), 0.0, None)
        else:
            raise InputError(f"unknown pressure distribution {pressure!r}; use one of {PRESSURES}")
    elif callable(pressure):
        p, w = footprint.area_quadrature(n)
        w = w * np.asarray(pressure(p), dtype=float).reshape(-1)
    else:
        try:
            p, w = (np.asarray(a, dtype=float) for a in pressure)
        except (TypeError, ValueError) as exc:
            raise InputError(f"pressure must be a name, a callable or (points, weights): {exc}") \
                from exc
        if p.ndim != 2 or p.shape[1] != 2 or w.shape != (len(p),):
            raise InputError(f"pressure points must be (m, 2) and weights (m,), got {p.shape}, "
                             f"{w.shape}")
    if not np.isfinite(w).all() or not np.isfinite(p).all() or (w < 0).any():
        raise InputError("pressure weights must be finite and non-negative")
    total = w.sum()
    if total <= 0:
        raise InputError("pressure weights sum to zero")
    return p, w / total


def limit_surface(
    footprint: Footprint, pressure: Pressure = "uniform", f_max: float = 1.0, n: int = 2000
) -> LimitSurface:
    """The ellipsoidal limit surface of ``footprint`` under ``pressure``.

    ``c`` is the pressure-weighted mean distance from the pressure centroid C
    (closed forms: uniform disk 2R/3, ring or rim of a disk R, uniform square
    of side a 0.3826a).
    """
    p, w = pressure_samples(footprint, pressure, n)
    p_OC = w @ p
    c = float(w @ np.linalg.norm(p - p_OC, axis=1))
    if c <= 0:
        raise InputError("the pressure distribution is concentrated at a point (c = 0)")
    return LimitSurface(c=c, p_OC=p_OC, f_max=float(f_max))


def twist_from_wrench(w_C: np.ndarray, c: float | np.ndarray) -> np.ndarray:
    """Direction of the twist (vx, vy, omega) that wrench (fx, fy, m) at C produces:
    the ellipsoid's normal (..., 3), unnormalised (quasi-static: only its direction
    is determined; its magnitude follows the pusher)."""
    w = np.asarray(w_C, dtype=float)
    c2 = np.asarray(c, dtype=float) ** 2
    return np.stack([w[..., 0], w[..., 1], w[..., 2] / c2], axis=-1)


def wrench_from_twist(V_C: np.ndarray, c: float | np.ndarray, f_max: float = 1.0) -> np.ndarray:
    """The wrench on the limit surface (..., 3) whose normal is along twist ``V_C``."""
    V = np.asarray(V_C, dtype=float)
    c = np.asarray(c, dtype=float)
    w = np.stack([V[..., 0], V[..., 1], V[..., 2] * c**2], axis=-1)
    # Scale onto the ellipsoid (f/f_max)^2 + (m/(c f_max))^2 = 1.
    norm = np.sqrt(w[..., 0] ** 2 + w[..., 1] ** 2 + (w[..., 2] / c) ** 2)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(norm[..., None] > 0, f_max * w / norm[..., None], 0.0)
