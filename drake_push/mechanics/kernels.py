"""Compiled (numba) kernels of the simulator, and the scalar helpers they share.

Two kernels run a whole push one sample at a time without returning to
Python: :func:`probe_push` here for single-circle pushers (a probe touches an
object at one contact at most, so every step is one exact 2x2 block solve)
and ``hand_kernel.hand_push`` for everything else (polygons: palms, the
BarrettHand). The numpy path (``simulate.simulate_push`` ->
``collision.find_contacts`` -> ``lcp.solve_step`` -> ``simulate._integrate``)
stays the reference and the fallback; it spends ~1-2 ms of per-call overhead
per step, which compiling pieces of it alone did not remove
(docs/mechanics.md). :func:`probe_push` does the same arithmetic in the same
order and is bit-identical to the numpy path (tests/mechanics/test_regression.py).

The helpers below (SE(2) product and inverse, the one-contact block solve,
the exact SE(2) integration, a circle against the object outline) are the
one copy both kernels use (:data:`HELPERS`, compiled lazily by
:class:`drake_push.mechanics.jit.LazyKernels` before any kernel that calls
them): numba is imported only by the first push that uses a kernel.
``HAVE_NUMBA`` is False where numba is not installed, and ``ENABLED`` (tests
switch it off) selects the numpy path.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from drake_push.mechanics.jit import HAVE_NUMBA, LazyKernels

#: Whether callers use the kernels (tests switch this off to check the numpy path).
ENABLED = HAVE_NUMBA
#: The code that kernel modules compiled against :data:`HELPERS` freeze in: these
#: helpers and lcp.py's mode constants (their caches are emptied when it changes).
HELPER_FILES = (Path(__file__), Path(__file__).parent / "lcp.py")


def probe_kernel():
    """The compiled :func:`probe_push`, or None where numba cannot be used."""
    return _PROBE.compiled(probe_push) if ENABLED else None


_TINY = 1e-12


def _closest(qx, qy, r, R, a, b, is_circle, bound, margin):
    """One pusher circle (centre q in O, radius r) against the object outline:
    (found, px, py, nx, ny, gap, srcx, srcy), as collision.find_contacts part 1."""
    # Culling by the bounding circle (with slack: it decides nothing itself),
    # squared: hypot costs as much as the rest of a far point's test.
    lim = bound + r + margin
    if not (qx * qx + qy * qy < lim * lim):
        return False, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    if is_circle:
        d = math.hypot(qx, qy)
        if d > _TINY:
            nx, ny = -qx / d, -qy / d
        else:
            nx, ny = 1.0, 0.0
        gap = d - r - R
        px, py = -R * nx, -R * ny
    else:
        best = np.inf
        kb = 0
        tb = 0.0
        crossings = 0
        for s in range(a.shape[0]):
            ex = b[s, 0] - a[s, 0]
            ey = b[s, 1] - a[s, 1]
            L2 = max(ex * ex + ey * ey, _TINY)
            dx = qx - a[s, 0]
            dy = qy - a[s, 1]
            t = min(max((dx * ex + dy * ey) / L2, 0.0), 1.0)
            rx, ry = dx - t * ex, dy - t * ey
            d2 = rx * rx + ry * ry
            if d2 < best:
                best, kb, tb = d2, s, t
            ay, by = a[s, 1], b[s, 1]
            if (ay > qy) != (by > qy):
                xint = a[s, 0] + (qy - ay) * (b[s, 0] - a[s, 0]) / (by - ay)
                if qx < xint:
                    crossings += 1
        ex = b[kb, 0] - a[kb, 0]
        ey = b[kb, 1] - a[kb, 1]
        L2 = max(ex * ex + ey * ey, _TINY)
        px, py = a[kb, 0] + tb * ex, a[kb, 1] + tb * ey
        d = math.sqrt(best)
        Lk = math.sqrt(L2)
        inside = crossings % 2 == 1
        if d > 1e-9:
            sgn = -1.0 if inside else 1.0
            nx, ny = sgn * (px - qx) / d, sgn * (py - qy) / d
        else:
            nx, ny = -ey / Lk, ex / Lk
        gap = (-d if inside else d) - r
    if not (gap < margin):
        return False, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    return True, px, py, nx, ny, gap, qx + r * nx, qy + r * ny


def _inv(x, y, th):
    c, s = math.cos(th), math.sin(th)
    return -(c * x + s * y), s * x - c * y, -th


def _mul(ax, ay, at, bx, by, bt):
    return _mul_cs(ax, ay, at, math.cos(at), math.sin(at), bx, by, bt)


def _mul_cs(ax, ay, at, c, s, bx, by, bt):
    """The SE(2) product A B given c, s = cos(at), sin(at) (kernels reuse them)."""
    return ax + c * bx - s * by, ay + s * bx + c * by, at + bt


def _block(u0n, u0t, Wnn, Wnt, Wtt, mu):
    """One contact's exact 2x2 Signorini-Coulomb solve, as lcp._block: the
    impulses (fn, ft) given the contact's gap and slip u0 without its own impulse."""
    det = Wnn * Wtt - Wnt * Wnt
    fn = (-Wtt * u0n + Wnt * u0t) / det
    ft = (-Wnn * u0t + Wnt * u0n) / det
    stick = (fn > 0) and (abs(ft) <= mu * fn)
    side = 1.0 if ft >= 0 else -1.0
    denom = Wnn + side * mu * Wnt
    fs = -u0n / denom if denom > 0 else 0.0
    if not stick:
        fn, ft = fs, side * mu * fs
    if u0n >= 0:
        return 0.0, 0.0
    return fn, ft


def _integrate(x, y, th, vx, vy, vw, ocx, ocy):
    """Move the pose (x, y, th) by the twist V given at C = (ocx, ocy) in frame O
    (exact SE(2)), as simulate._integrate."""
    x2, y2, th2, _, _ = _integrate_cs(x, y, th, math.cos(th), math.sin(th), vx, vy, vw, ocx, ocy)
    return x2, y2, th2


def _integrate_cs(x, y, th, c0, s0, vx, vy, vw, ocx, ocy):
    """:func:`_integrate` given c0, s0 = cos(th), sin(th); also returns the new
    pose's cosine and sine."""
    if abs(vw) < 1e-9:
        sa = 1.0 - vw * vw / 6
        ca = vw / 2
    else:
        sa = math.sin(vw) / vw
        ca = (1.0 - math.cos(vw)) / vw
    ddx = sa * vx - ca * vy
    ddy = ca * vx + sa * vy
    pcx = x + c0 * ocx - s0 * ocy + c0 * ddx - s0 * ddy
    pcy = y + s0 * ocx + c0 * ocy + s0 * ddx + c0 * ddy
    th2 = th + vw
    c3, s3 = math.cos(th2), math.sin(th2)
    return pcx - (c3 * ocx - s3 * ocy), pcy - (s3 * ocx + c3 * ocy), th2, c3, s3


def probe_push(X_WH, seg, n_sub, X0, mu, cs, p_OC, circle, obj_a, obj_b, is_circle, R_obj,
               margin, reach, poses, n_contacts, first, jammed, jam_step, max_pen):
    """Simulate every sample against a one-circle pusher; fills the outputs in place.

    X_WH (S + 1, 3) path, seg (S, 3) its wrapped segments, n_sub substeps per
    segment; X0 (N, 3); mu, cs (N,); p_OC (2,); circle (3,) = (x, y, r) in H;
    obj_a, obj_b (E, 2) outline segments (unused for a round object of radius
    R_obj); outputs as in simulate.PushResult.
    """
    N = X0.shape[0]
    S = X_WH.shape[0] - 1
    cx0, cy0, rr = circle[0], circle[1], circle[2]
    ocx, ocy = p_OC[0], p_OC[1]
    for i in range(N):
        x, y, th = X0[i, 0], X0[i, 1], X0[i, 2]
        poses[i, 0, 0], poses[i, 0, 1], poses[i, 0, 2] = x, y, th
        c2 = 1.0 / cs[i] ** 2
        for k in range(S):
            for j in range(n_sub):
                f0 = j / n_sub
                f1 = (j + 1) / n_sub
                ax_ = X_WH[k, 0] + seg[k, 0] * f0
                ay_ = X_WH[k, 1] + seg[k, 1] * f0
                at_ = X_WH[k, 2] + seg[k, 2] * f0
                bx_ = X_WH[k, 0] + seg[k, 0] * f1
                by_ = X_WH[k, 1] + seg[k, 1] * f1
                bt_ = X_WH[k, 2] + seg[k, 2] * f1
                if jammed[i] or not (math.hypot(x - ax_, y - ay_) < reach):
                    continue
                ox, oy, ot = _inv(x, y, th)
                hx, hy, ht = _mul(ox, oy, ot, ax_, ay_, at_)  # X_OH0
                c, s = math.cos(ht), math.sin(ht)
                qx = c * cx0 - s * cy0 + hx
                qy = s * cx0 + c * cy0 + hy
                found, px, py, nx, ny, gap, srx, sry = _closest(
                    qx, qy, rr, R_obj, obj_a, obj_b, is_circle, R_obj, margin)
                if not found:
                    continue
                if k > 0 or j > 0:
                    pen = max(0.0, -gap)
                    if pen > max_pen[i]:
                        max_pen[i] = pen
                # X_rel = X_OW b X_OH0^-1
                ux, uy, ut = _mul(ox, oy, ot, bx_, by_, bt_)
                ix, iy, it = _inv(hx, hy, ht)
                rx_, ry_, rt_ = _mul(ux, uy, ut, ix, iy, it)
                cr, sr = math.cos(rt_), math.sin(rt_)
                dpx = cr * srx - sr * sry + rx_ - srx
                dpy = sr * srx + cr * sry + ry_ - sry
                bn = gap - (nx * dpx + ny * dpy)
                bt = -(-ny * dpx + nx * dpy)
                r0, r1 = px - ocx, py - ocy
                tx, ty = -ny, nx
                jn2 = r0 * ny - r1 * nx
                jt2 = r0 * ty - r1 * tx
                Wnn = nx * nx + ny * ny + jn2 * (c2 * jn2)
                Wnt = nx * tx + ny * ty + jn2 * (c2 * jt2)
                Wtt = tx * tx + ty * ty + jt2 * (c2 * jt2)
                # lcp._block with u0 = b (one contact, zero initial impulse).
                fn, ft = _block(bn, bt, Wnn, Wnt, Wtt, mu[i])
                vx = fn * nx + ft * tx
                vy = fn * ny + ft * ty
                vw = fn * (c2 * jn2) + ft * (c2 * jt2)
                un = nx * vx + ny * vy + jn2 * vw + bn
                residual = max(-un, 0.0)
                if residual > 0.05 * math.hypot(rx_, ry_) + 1e-6:
                    jammed[i] = True
                    jam_step[i] = k
                    continue
                x, y, th = _integrate(x, y, th, vx, vy, vw, ocx, ocy)
                loaded = 1 if fn > 0 else 0
                if loaded > n_contacts[i, k]:
                    n_contacts[i, k] = loaded
                if first[i] < 0 and loaded > 0:
                    first[i] = k
            poses[i, k + 1, 0], poses[i, k + 1, 1], poses[i, k + 1, 2] = x, y, th
        if S > 0:  # overlap left after the last step
            ox, oy, ot = _inv(x, y, th)
            hx, hy, ht = _mul(ox, oy, ot, X_WH[S, 0], X_WH[S, 1], X_WH[S, 2])
            c, s = math.cos(ht), math.sin(ht)
            qx = c * cx0 - s * cy0 + hx
            qy = s * cx0 + c * cy0 + hy
            found, px, py, nx, ny, gap, srx, sry = _closest(
                qx, qy, rr, R_obj, obj_a, obj_b, is_circle, R_obj, 0.0)
            if found and -gap > max_pen[i]:
                max_pen[i] = -gap



#: Scalar helpers shared by every kernel (this module's and hand_kernel's, exact_probe's),
#: callees first. _closest takes arrays and is inlined (see jit.LazyKernels).
HELPERS = LazyKernels(globals(), (_closest, _inv, _mul_cs, _mul, _block, _integrate_cs, _integrate),
                      inline=(_closest,))
_PROBE = LazyKernels(globals(), (probe_push,), after=(HELPERS,))
