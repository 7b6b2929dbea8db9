"""Probe pushes with the exact limit surface of a pressure distribution.

The simulator (``simulate_push``) uses the ellipsoidal approximation of the
limit surface: V ~ (f, m / c^2) at the centre of friction C. This module
pushes an object with a round probe using the support friction itself,
integrated over a pressure quadrature: each support point q slides at
u(q) = v + omega z x q and resists with force -w(q) u / |u| (Coulomb friction,
pressure weights w summing to f_max = 1). The object's displacement twist
per step makes the support friction balance the probe's contact force:

* sticking: the contact point moves with the probe; the rotation omega is the
  root of the support friction's moment about the contact point (monotone in
  omega), and the balancing force must lie in the friction cone;
* sliding: otherwise, the force lies on the cone edge and the slip s along the
  contact tangent is the root of ``f_t - sigma mu f_n`` (also monotone).

Both roots are bracketed and found by safeguarded Newton steps with the
analytic derivatives of the friction (``_friction``), warm-started from the
previous step; a slide first tries Newton on both conditions at once.
Contact geometry, paths and integration are those of the probe kernel
(``kernels._closest``, ``kernels._integrate``). This is a reference model for
validation (``drake-push validate mcube --limit-surface exact``), used where
the ellipsoid's own error matters: near pure translation its rotation rate is
(f / m) * c^-2 while the exact surface's is set by the pressure's second moment
along the motion (for a uniform disk R^2 / 4 against c^2 = 4 R^2 / 9, i.e. it
turns 16/9 times faster; docs/mechanics.md).
"""

from __future__ import annotations

import math

import numpy as np

from drake_push.core.errors import InputError
from drake_push.core.footprint import Footprint
from drake_push.mechanics import kernels
from drake_push.mechanics.collision import ObjectShape
from drake_push.mechanics.jit import LazyKernels
from drake_push.mechanics.limit_surface import Pressure, pressure_samples
from drake_push.mechanics.simulate import _per_sample

#: Longest probe step (m); longer path segments are subdivided.
MAX_STEP = 1e-3
#: Pressure quadrature points of ``probe_push_exact`` (full MCube set, mean errors
#: against 1200 points: 100 -> +0.0004 mm / +0.0002 deg; docs/mechanics.md).
DEFAULT_N_QUAD = 100
#: Bounds of the rotation parameter a, omega = scale tan(a).
_A_MAX = 0.5 * math.pi - 1e-9


def _friction(q, w, bx, by, om, rx, ry, tx, ty):
    """Support friction of the motion whose point r moves at b and which turns
    at om, with the derivatives the two roots need: (M, dM/dom, F, dF/ds,
    dF/dom, dM/ds), M the moment about r, F the force, s the motion of b along t.

    Support point q slides at u = b + om z x d (d = q - r) and resists with
    -w u / |u|; a change g of u changes that by -w (e . g) / |u| e, where
    e = z x u / |u|, with g = t for s and g = z x d for om. dM/dom =
    -sum w (e . z x d)^2 / |u| <= 0: M decreases in om."""
    M = Mo = Ms = 0.0
    Fx = Fy = Fsx = Fsy = Fox = Foy = 0.0
    for j in range(q.shape[0]):
        dx = q[j, 0] - rx
        dy = q[j, 1] - ry
        ux = bx - om * dy
        uy = by + om * dx
        nrm = math.sqrt(ux * ux + uy * uy)
        if nrm > 1e-300:
            inv = w[j] / nrm
            ex, ey = -uy / nrm, ux / nrm
            Fx -= inv * ux
            Fy -= inv * uy
            M -= inv * (dx * uy - dy * ux)
            ed = ey * dx - ex * dy  # e . z x d = d x e
            gs = (ex * tx + ey * ty) * inv
            go = ed * inv
            Fsx -= gs * ex
            Fsy -= gs * ey
            Fox -= go * ex
            Foy -= go * ey
            Ms -= gs * ed
            Mo -= go * ed
    return M, Mo, Fx, Fy, Fsx, Fsy, Fox, Foy, Ms


def _rotation(q, w, rx, ry, nx, ny, dn, s, L, a):
    """The rotation om that zeroes the friction moment about the contact point r
    when r advances ``dn`` along n and ``s`` along t = (-ny, nx): safeguarded
    Newton from the guess a (om = scale tan(a)) within the bracket of a over
    (-pi/2, pi/2) (M > 0 at its low end, < 0 at its high end). Returns
    (om, a, bx, by) and ``_friction`` of that motion."""
    tx, ty = -ny, nx
    bx, by = dn * nx + s * tx, dn * ny + s * ty
    scale = (abs(dn) + abs(s) + 1e-15) / L
    lo, hi = -_A_MAX, _A_MAX
    if not (lo < a < hi):
        a = 0.0
    om = scale * math.tan(a)
    fr = _friction(q, w, bx, by, om, rx, ry, tx, ty)
    for _ in range(100):
        M, dM = fr[0], fr[1]
        if abs(M) < 1e-12:
            break
        if M > 0:
            lo = a
        else:
            hi = a
        if hi - lo < 1e-10:
            break
        a_new = 0.5 * (lo + hi)
        if dM < 0:
            a_n = math.atan((om - M / dM) / scale)
            if lo < a_n < hi:
                a_new = a_n
        a = a_new
        om = scale * math.tan(a)
        fr = _friction(q, w, bx, by, om, rx, ry, tx, ty)
    return om, a, bx, by, fr


def _step(q, w, rx, ry, nx, ny, dn, dt, mu, L, state):
    """The twist at C for one probe step: contact point r, normal n into the
    object, required normal advance dn > 0, probe tangential displacement dt.
    ``state`` (2,) carries the previous step's rotation parameter a of the
    sticking trial and its slip (per unit |dn| + |dt|, 0 if it stuck): the
    warm starts of the roots."""
    tx, ty = -ny, nx
    om, a, bx, by, fr = _rotation(q, w, rx, ry, nx, ny, dn, dt, L, state[0])
    fn = -(fr[2] * nx + fr[3] * ny)
    ft = -(fr[2] * tx + fr[3] * ty)
    state[0] = a
    if fn > 0 and abs(ft) <= mu * fn:
        return bx + om * ry, by - om * rx, om
    # Sliding: the force on the cone edge on the side it would leave; the
    # object's contact point then lags the probe along that side. The slip s
    # is the root of h(s) = f . (t - sg mu n) (contact force f = -F) in the
    # bracket (sa, sb), by safeguarded Newton: dh/ds = dh/ds|om + dh/dom dom/ds
    # with dom/ds = -(dM/ds) / (dM/dom), which also predicts the next om.
    sg = 1.0 if ft > 0 else -1.0
    kx, ky = tx - sg * mu * nx, ty - sg * mu * ny
    size = abs(dn) + abs(dt)
    sa, sb = dt, dt - sg * (20.0 * size + 1e-9)
    h = -(fr[2] * kx + fr[3] * ky)
    pos_a = h > 0
    lo_s, hi_s = min(sa, sb), max(sa, sb)
    # Both roots at once first: Newton on (M, h) in (s, om) from the previous
    # step's slip (consecutive steps differ little), one friction pass per
    # iteration. Should it stray from the bracket or stall, the nested
    # safeguarded roots below take over; either ends at the same tolerances.
    s0, om0, a0, fr0 = dt, om, a, fr
    s = dt + state[1] * size
    if state[1] != 0.0 and lo_s < s < hi_s:
        if fr[1] < 0:
            om = om - fr[8] / fr[1] * (s - dt)
    else:
        # No previous slip (first sliding step): start from the contact point
        # moving along n alone, with its own rotation.
        s = 0.0 if lo_s < 0.0 < hi_s else 0.5 * (sa + sb)
        om = _rotation(q, w, rx, ry, nx, ny, dn, s, L, a)[0]
    done = False
    for _ in range(30):
        bx, by = dn * nx + s * tx, dn * ny + s * ty
        fr = _friction(q, w, bx, by, om, rx, ry, tx, ty)
        M = fr[0]
        h = -(fr[2] * kx + fr[3] * ky)
        if abs(M) < 1e-12 and abs(h) < 1e-10:
            done = True
            break
        hs = -(fr[4] * kx + fr[5] * ky)
        ho = -(fr[6] * kx + fr[7] * ky)
        det = fr[8] * ho - fr[1] * hs
        if det == 0.0 or not math.isfinite(det):
            break
        ds = (-M * ho + fr[1] * h) / det
        dom = (-fr[8] * h + hs * M) / det
        # Damped: at most 0.2 (|dn| + |dt|) a step, and inside the bracket.
        cut = min(1.0, 0.2 * size / (abs(ds) + 1e-300))
        for _ in range(20):
            if lo_s < s + cut * ds < hi_s:
                break
            cut *= 0.5
        ds *= cut
        dom *= cut
        if not (lo_s < s + ds < hi_s):
            break
        s += ds
        om += dom
    if done:
        state[1] = (s - dt) / size
        return bx + om * ry, by - om * rx, om
    s, om, a, fr = s0, om0, a0, fr0
    h = -(fr[2] * kx + fr[3] * ky)
    guess = dt + state[1] * size
    if state[1] != 0.0 and min(sa, sb) < guess < max(sa, sb):
        om_g = om - fr[8] / fr[1] * (guess - s) if fr[1] < 0 else om
        s = guess
        a_g = math.atan(om_g * L / (abs(dn) + abs(s) + 1e-15))
        om, a, bx, by, fr = _rotation(q, w, rx, ry, nx, ny, dn, s, L, a_g)
        h = -(fr[2] * kx + fr[3] * ky)
    for _ in range(100):
        if abs(h) < 1e-10:
            break
        if s != dt:
            if (h > 0) == pos_a:
                sa = s
            else:
                sb = s
        if abs(sb - sa) < 1e-15:
            break
        s_new = 0.5 * (sa + sb)
        dh = -(fr[4] * kx + fr[5] * ky)
        dom = 0.0
        if fr[1] < 0:
            dom = -fr[8] / fr[1]
            dh -= (fr[6] * kx + fr[7] * ky) * dom
        if dh != 0.0:
            s_n = s - h / dh
            if min(sa, sb) < s_n < max(sa, sb):
                s_new = s_n
        a_g = math.atan((om + dom * (s_new - s)) * L / (abs(dn) + abs(s_new) + 1e-15))
        s = s_new
        om, a, bx, by, fr = _rotation(q, w, rx, ry, nx, ny, dn, s, L, a_g)
        h = -(fr[2] * kx + fr[3] * ky)
    state[1] = (s - dt) / size
    return bx + om * ry, by - om * rx, om


def exact_probe_push(path, X0, q, w, ocx, ocy, radius, obj_a, obj_b, is_circle, R_obj, mu,
                     margin, poses):
    """Push every sample along the probe-centre ``path`` (S + 1, 2) in the world;
    fills ``poses`` (N, S + 1, 3). q (m, 2) pressure points relative to C, w (m,)
    weights; obj_a, obj_b the outline segments (or a round object of radius
    R_obj); mu (N,)."""
    N = X0.shape[0]
    S = path.shape[0] - 1
    state = np.zeros(2)
    for i in range(N):
        state[0] = state[1] = 0.0
        x, y, th = X0[i, 0], X0[i, 1], X0[i, 2]
        poses[i, 0, 0], poses[i, 0, 1], poses[i, 0, 2] = x, y, th
        for k in range(S):
            c, s = math.cos(th), math.sin(th)
            px, py = path[k, 0] - x, path[k, 1] - y
            qx, qy = c * px + s * py, -s * px + c * py  # probe centre in O
            ex, ey = path[k + 1, 0] - path[k, 0], path[k + 1, 1] - path[k, 1]
            dx, dy = c * ex + s * ey, -s * ex + c * ey  # its displacement in O
            found, cx, cy, nx, ny, gap, _, _ = kernels._closest(
                qx, qy, radius, R_obj, obj_a, obj_b, is_circle, R_obj, margin)
            if found:
                dn = dx * nx + dy * ny - gap
                if dn > 0:
                    dt = -dx * ny + dy * nx
                    vx, vy, om = _step(q, w, cx - ocx, cy - ocy, nx, ny, dn, dt, mu[i], R_obj,
                                       state)
                    x, y, th = kernels._integrate(x, y, th, vx, vy, om, ocx, ocy)
            poses[i, k + 1, 0], poses[i, k + 1, 1], poses[i, k + 1, 2] = x, y, th


def probe_push_exact(
    footprint: Footprint,
    radius: float,
    p_WP: np.ndarray,
    X_WO: np.ndarray,
    *,
    mu_c: float | np.ndarray = 0.5,
    pressure: Pressure = "uniform",
    n_quad: int = DEFAULT_N_QUAD,
) -> np.ndarray:
    """Object poses (N, S + 1, 3) pushed by a round probe of ``radius`` whose
    centre follows ``p_WP`` (S + 1, 2), with the exact limit surface of
    ``pressure`` (about ``n_quad`` quadrature points; DEFAULT_N_QUAD is
    converged on MCube). Segments longer than 1 mm are subdivided, as in simulate_push."""
    kernel = _KERNELS.compiled(exact_probe_push) if kernels.ENABLED else None
    if kernel is None:
        raise InputError("the exact limit surface needs numba (pip install numba)")
    if not (math.isfinite(radius) and radius > 0):
        raise InputError(f"probe radius must be positive, got {radius}")
    path = np.ascontiguousarray(p_WP, dtype=float)
    X0 = np.ascontiguousarray(np.atleast_2d(np.asarray(X_WO, dtype=float)))
    if path.ndim != 2 or path.shape[1] != 2 or len(path) < 1 or X0.ndim != 2 or X0.shape[1] != 3:
        raise InputError(f"p_WP must be (S + 1, 2) and X_WO (N, 3), got {path.shape} and {X0.shape}")
    if not (np.isfinite(path).all() and np.isfinite(X0).all()):
        raise InputError("poses contain NaN or infinity")
    if isinstance(n_quad, bool) or not isinstance(n_quad, int | np.integer) or n_quad < 1:
        raise InputError(f"n_quad must be a positive integer, got {n_quad!r}")
    mu = _per_sample("mu_c (friction coefficient mu)", mu_c, len(X0), 0.0, strict=False)
    # Steps of at most 1 mm, as in simulate_push: longer segments are subdivided and the
    # poses returned at the given path points only.
    seg = np.hypot(*np.diff(path, axis=0).T) if len(path) > 1 else np.zeros(0)
    n_sub = np.maximum(np.ceil(seg / MAX_STEP - 1e-9), 1).astype(int)
    keep = np.concatenate([[0], np.cumsum(n_sub)])
    if (n_sub > 1).any():
        path = np.ascontiguousarray(np.vstack(
            [path[:1]] + [path[k] + np.outer(np.arange(1, m + 1) / m, path[k + 1] - path[k])
                          for k, m in enumerate(n_sub)]))
    pts, wts = pressure_samples(footprint, pressure, n_quad)
    p_OC = wts @ pts
    shape = ObjectShape.from_footprint(footprint)
    step = float(np.hypot(*np.diff(path, axis=0).T).max(initial=0.0))
    poses = np.empty((len(X0), len(path), 3))
    kernel(path, X0, np.ascontiguousarray(pts - p_OC), np.ascontiguousarray(wts),
            float(p_OC[0]), float(p_OC[1]), float(radius), shape.a, shape.b, shape.is_circle,
            float(shape.bounding_radius), mu, 2.0 * step + 1e-4, poses)
    return poses if len(keep) == len(poses[0]) else np.ascontiguousarray(poses[:, keep])


#: Compiled on first use after the shared helpers, its cache emptied when they change. None
#: inlined: each call passes arrays (a reference count each) but then runs a loop over the
#: quadrature, and inlining _rotation's and _friction's several call sites tripled the first
#: compile (5 -> 16 s) for no measurable speed.
_KERNELS = LazyKernels(globals(), (_friction, _rotation, _step, exact_probe_push),
                       after=(kernels.HELPERS,), guard=kernels.HELPER_FILES)
