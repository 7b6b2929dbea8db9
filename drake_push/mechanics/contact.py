"""One point contact between a pusher and an object on its limit surface.

Conventions (all arrays broadcast over leading dimensions): ``r = p_CP`` is
the contact point relative to the centre of friction C, in the object frame;
``n`` is the unit contact normal along which the pusher presses on the object
(pointing into the object); ``v_p`` is the pusher's velocity at the contact
point; ``mu`` the pusher-object friction coefficient; ``c`` the limit
surface's m_max / f_max. Forces are expressed in the object frame.

The ellipsoidal limit surface makes the object twist linear in the contact
force: ``V = A J^T f`` with ``A = diag(1, 1, 1/c^2)`` and the contact Jacobian
``J = [[1, 0, -r_y], [0, 1, r_x]]`` (point velocity = J V). So the object's
contact-point velocity is ``M f`` with ``M = J A J^T``, SPD.
"""

from __future__ import annotations

import numpy as np

from drake_push.core.errors import InputError

#: Contact modes returned by :func:`push_twist`.
SEPARATE, STICK, SLIDE_LEFT, SLIDE_RIGHT = 0, 1, 2, 3


def _perp(v: np.ndarray) -> np.ndarray:
    """Rotate (..., 2) vectors by +90 degrees."""
    return np.stack([-v[..., 1], v[..., 0]], axis=-1)


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def check_mu(mu: float | np.ndarray) -> np.ndarray:
    mu = np.asarray(mu, dtype=float)
    if not np.isfinite(mu).all() or (mu < 0).any():
        raise InputError(f"friction coefficient mu must be finite and >= 0, got {mu}")
    return mu


def friction_cone(n: np.ndarray, mu: float | np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unit edges (left, right) of the friction cone about normal ``n``:
    left = n rotated counter-clockwise by atan(mu), right = clockwise."""
    n = np.asarray(n, dtype=float)
    mu = check_mu(mu)[..., None]
    t = _perp(n)
    s = np.sqrt(1.0 + mu**2)
    return (n + mu * t) / s, (n - mu * t) / s


def contact_jacobian(r: np.ndarray) -> np.ndarray:
    """J (..., 2, 3) mapping the object twist (vx, vy, omega) at C to the velocity of point r."""
    r = np.asarray(r, dtype=float)
    J = np.zeros((*r.shape[:-1], 2, 3))
    J[..., 0, 0] = 1.0
    J[..., 1, 1] = 1.0
    J[..., 0, 2] = -r[..., 1]
    J[..., 1, 2] = r[..., 0]
    return J


def twist_from_force(r: np.ndarray, f: np.ndarray, c: float | np.ndarray) -> np.ndarray:
    """Object twist (..., 3) produced by force f at point r (unnormalised)."""
    f = np.asarray(f, dtype=float)
    c2 = np.asarray(c, dtype=float) ** 2
    return np.stack([f[..., 0], f[..., 1], _cross(np.asarray(r, dtype=float), f) / c2], axis=-1)


def point_velocity(r: np.ndarray, V: np.ndarray) -> np.ndarray:
    """Velocity (..., 2) of object point r under twist V."""
    V = np.asarray(V, dtype=float)
    return V[..., :2] + V[..., 2:3] * _perp(np.asarray(r, dtype=float))


def motion_cone(
    r: np.ndarray, n: np.ndarray, mu: float | np.ndarray, c: float | np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Unit contact-point velocities (left, right) of the object produced by the
    two friction-cone edges: the edges of the motion cone."""
    fl, fr = friction_cone(n, mu)
    vl = point_velocity(r, twist_from_force(r, fl, c))
    vr = point_velocity(r, twist_from_force(r, fr, c))
    return (vl / np.linalg.norm(vl, axis=-1, keepdims=True),
            vr / np.linalg.norm(vr, axis=-1, keepdims=True))


def push_twist(
    r: np.ndarray, n: np.ndarray, v_p: np.ndarray, mu: float | np.ndarray, c: float | np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Object twist, contact mode and force for a single point push.

    Returns ``V`` (..., 3) at C with the object's normal velocity at the
    contact equal to the pusher's, ``mode`` (...) in {SEPARATE, STICK,
    SLIDE_LEFT, SLIDE_RIGHT} and the force ``f`` (..., 2) in units where
    V = A J^T f. SLIDE_LEFT: ``v_p`` lies left of the motion cone, the pusher
    slips left along the object and the force lies on the left cone edge.
    """
    r, n, v_p = (np.asarray(a, dtype=float) for a in (r, n, v_p))
    mu = check_mu(mu)
    c = np.asarray(c, dtype=float)
    r, n, v_p = np.broadcast_arrays(r, n, v_p)
    t = _perp(n)
    vn, vt = np.sum(v_p * n, -1), np.sum(v_p * t, -1)
    # M = J A J^T in the (n, t) basis.
    rn, rt = np.sum(r * n, -1), np.sum(r * t, -1)
    c2 = c**2
    Wnn = 1.0 + rt**2 / c2
    Wtt = 1.0 + rn**2 / c2
    Wnt = -rn * rt / c2
    det = Wnn * Wtt - Wnt**2
    # Sticking: M f = v_p.
    fn = (Wtt * vn - Wnt * vt) / det
    ft = (Wnn * vt - Wnt * vn) / det
    mu_b = np.broadcast_to(mu, fn.shape)
    stick = np.abs(ft) <= mu_b * fn
    side = np.where(ft > 0, 1.0, -1.0)  # leaving by the left edge <=> force on the left edge
    # Sliding: f = fn (n + side mu t) with the normal velocity matched.
    denom = Wnn + side * mu_b * Wnt
    with np.errstate(divide="ignore", invalid="ignore"):
        fn_s = np.where(denom > 0, vn / denom, 0.0)
    fn = np.where(stick, fn, fn_s)
    ft = np.where(stick, ft, side * mu_b * fn_s)
    mode = np.where(stick, STICK, np.where(side > 0, SLIDE_LEFT, SLIDE_RIGHT))
    sep = vn <= 0
    fn = np.where(sep, 0.0, fn)
    ft = np.where(sep, 0.0, ft)
    mode = np.where(sep, SEPARATE, mode)
    f = fn[..., None] * n + ft[..., None] * t
    return twist_from_force(r, f, c), mode, f


def voting_theorem(
    r: np.ndarray, n: np.ndarray, v_p: np.ndarray, mu: float | np.ndarray
) -> np.ndarray:
    """Mason's voting theorem: the sense of rotation (+1 counter-clockwise, -1
    clockwise, 0 none) of an object pushed at ``r`` (relative to the centre of
    friction) with normal ``n`` by a pusher moving along ``v_p``.

    The two friction-cone edges and the push direction each vote with the
    sign of their moment about C; the two edges decide when they agree, the
    push direction breaks a tie.
    """
    fl, fr = friction_cone(n, mu)
    r = np.asarray(r, dtype=float)
    votes = [np.sign(_cross(r, e)) for e in (fl, fr, np.asarray(v_p, dtype=float))]
    total = votes[0] + votes[1] + votes[2]
    return np.sign(total).astype(int)
