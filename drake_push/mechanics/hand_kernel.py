"""Compiled (numba) kernel of the simulator for polygon pushers (the hand).

:func:`hand_push` runs the whole push of one sample after another without
returning to Python: per substep the reach test, contact detection (pusher
circles and vertices against the object outline, object vertices or a round
object's centre against each convex pusher polygon, with the same bounding
circle and half-plane culling as ``collision.find_contacts``), the closest
``MAX_CANDIDATES`` (stable in the gap, like the numpy sort), the patch merge
(``simulate._merge_patches``), the multi-contact step of ``lcp.solve_step``
(one contact: exact block solve; the rigid two-contact carry test; two
contacts: enumeration of the 16 mode pairs; otherwise block Gauss-Seidel),
integration, jam detection, the carried-sample shortcut and the penetration
bookkeeping. The arithmetic follows the numpy path step by step.

It solves each sample on its own, which the numpy path does not quite do:
there samples are grouped per step and the group's largest contact count
picks the solver (a two-contact sample in a group with a three-contact one is
solved by Gauss-Seidel, not by enumeration) and a Gauss-Seidel chunk sweeps
until all of its samples have converged. The kernel therefore reproduces a
numpy run of each sample alone (N = 1): to rounding (<= 1e-12) where every
step is solved exactly, to ~1e-6 where Gauss-Seidel iterates (both stop at a
twist change <= 1e-4 of the step, possibly a sweep apart), and a batched
numpy run to within that batch's own spread (tests/mechanics/test_hand_kernel.py,
docs/mechanics.md). For speed, the per-step functions that take arrays are
inlined where that pays for its compile time (``inline`` of :data:`_KERNELS`: numba
reference-counts array arguments at every call)
and the cosines and sines of an angle already seen are reused (cos(-th) =
cos th exactly: no result changes). Helpers shared with the probe kernel live
in :mod:`kernels`; this module is compiled lazily after them (:data:`_KERNELS`).
"""

from __future__ import annotations

import math

import numpy as np

from drake_push.mechanics import kernels
from drake_push.mechanics.jit import LazyKernels
from drake_push.mechanics.lcp import _LEFT, _PAIRS, _SEP, _STICK

#: The mode pairs of lcp._solve_two, in its order (a compile-time constant).
_PAIR_MODES = np.array(_PAIRS, dtype=np.int64)


def hand_kernel():
    """The compiled :func:`hand_push`, or None where numba cannot be used."""
    return _KERNELS.compiled(hand_push) if kernels.ENABLED else None


def _insert(buf, cnt, cap, px, py, nx, ny, gap, sx, sy):
    """Insert a candidate into ``buf`` (cap, 7) kept sorted by gap (column 4),
    after equal gaps (a stable sort); the farthest falls off when full."""
    pos = cnt
    while pos > 0 and gap < buf[pos - 1, 4]:
        pos -= 1
    if pos >= cap:
        return cnt
    last = min(cnt, cap - 1)
    for q in range(last, pos, -1):
        for col in range(7):
            buf[q, col] = buf[q - 1, col]
    buf[pos, 0], buf[pos, 1], buf[pos, 2], buf[pos, 3] = px, py, nx, ny
    buf[pos, 4], buf[pos, 5], buf[pos, 6] = gap, sx, sy
    return min(cnt + 1, cap)


def _candidates(hx, hy, c, s, pts, obj_a, obj_b, is_circle, R_obj, obj_pts, R0, poly, pbound,
                margin, buf):
    """Contact candidates of one pose X_OH = (hx, hy, theta), c, s = cos, sin theta,
    as collision.find_contacts: the closest ``len(buf)`` in ``buf`` (rows px,
    py, nx, ny, gap, srcx, srcy). Returns (count kept, count found, smallest gap)."""
    cap = buf.shape[0]
    cnt = 0
    found = 0
    gmin = np.inf
    # 1. Pusher circles (and, for a polygon object, vertices) against the outline.
    for q in range(pts.shape[0]):
        qx = c * pts[q, 0] - s * pts[q, 1] + hx
        qy = s * pts[q, 0] + c * pts[q, 1] + hy
        lim = R_obj + pts[q, 2] + margin  # _closest's own culling, before the call
        if not (qx * qx + qy * qy < lim * lim):
            continue
        ok, px, py, nx, ny, gap, srx, sry = kernels._closest(
            qx, qy, pts[q, 2], R_obj, obj_a, obj_b, is_circle, R_obj, margin)
        if ok:
            found += 1
            gmin = min(gmin, gap)
            cnt = _insert(buf, cnt, cap, px, py, nx, ny, gap, srx, sry)
    # 2. Object vertices (or a round object's centre) against each pusher polygon, in H.
    P, K = poly.shape[0], poly.shape[1]
    lim = margin + R0
    for j in range(obj_pts.shape[0]):
        ux = obj_pts[j, 0] - hx
        uy = obj_pts[j, 1] - hy
        qx = c * ux + s * uy
        qy = -s * ux + c * uy
        for k in range(P):
            # Bounding circle (a lower bound with slack: not a decision of its own).
            bx, by, br = qx - pbound[k, 0], qy - pbound[k, 1], pbound[k, 2] + lim
            if br <= 0 or bx * bx + by * by >= br * br:
                continue
            hmax = -np.inf
            for e in range(K):
                if poly[k, e, 7] > 0:
                    hmax = max(hmax, (qx - poly[k, e, 0]) * poly[k, e, 5]
                               + (qy - poly[k, e, 1]) * poly[k, e, 6])
            if not (hmax < lim):
                continue
            best = np.inf
            eb = 0
            tb = 0.0
            for e in range(K):
                if poly[k, e, 7] > 0:
                    dx = qx - poly[k, e, 0]
                    dy = qy - poly[k, e, 1]
                    ex, ey = poly[k, e, 2], poly[k, e, 3]
                    t = min(max((dx * ex + dy * ey) / poly[k, e, 4], 0.0), 1.0)
                    rx, ry = dx - t * ex, dy - t * ey
                    d2 = rx * rx + ry * ry
                    if d2 < best:
                        best, eb, tb = d2, e, t
            cx = poly[k, eb, 0] + tb * poly[k, eb, 2]
            cy = poly[k, eb, 1] + tb * poly[k, eb, 3]
            d = math.sqrt(best)
            inside = hmax <= 0
            # The force on the object point, from the pusher boundary to the point.
            if d > 1e-9:
                sgn = 1.0 if inside else -1.0
                nhx, nhy = sgn * (cx - qx) / d, sgn * (cy - qy) / d
            else:
                nhx, nhy = poly[k, eb, 5], poly[k, eb, 6]
            gap = (-d if inside else d) - R0
            if not (gap < margin):
                continue
            nx = c * nhx - s * nhy
            ny = s * nhx + c * nhy
            sx = c * cx - s * cy + hx
            sy = s * cx + c * cy + hy
            found += 1
            gmin = min(gmin, gap)
            cnt = _insert(buf, cnt, cap, obj_pts[j, 0] - R0 * nx, obj_pts[j, 1] - R0 * ny,
                          nx, ny, gap, sx, sy)
    return cnt, found, gmin


def _merge(buf, cnt, ocx, ocy, nms_dist, nms_cos, con):
    """simulate._merge_patches for one sample: drop every candidate near an
    earlier one with a similar normal; the first ``len(con)`` survivors go to
    ``con`` (rows rx, ry relative to C, nx, ny, gap, srcx, srcy). Returns their count."""
    K = np.int64(0)  # not Literal[int](0): callees taking K would compile twice
    for q in range(cnt):
        rqx, rqy = buf[q, 0] - ocx, buf[q, 1] - ocy
        dup = False
        for i in range(q):
            dx = (buf[i, 0] - ocx) - rqx
            dy = (buf[i, 1] - ocy) - rqy
            if (math.sqrt(dx * dx + dy * dy) < nms_dist
                    and buf[i, 2] * buf[q, 2] + buf[i, 3] * buf[q, 3] > nms_cos):
                dup = True
                break
        if not dup and con.shape[0] > K:
            con[K, 0], con[K, 1] = rqx, rqy
            for col in range(2, 7):
                con[K, col] = buf[q, col]
            K += 1
    return K


def _det3(a00, a01, a02, a10, a11, a12, a20, a21, a22):
    return (a00 * (a11 * a22 - a12 * a21) - a01 * (a10 * a22 - a12 * a20)
            + a02 * (a10 * a21 - a11 * a20))


def _try_rigid(K, J, bn, gap, mu, c, vr0, vr1, vr2, fn, ft, G, M, C, f0, z):
    """lcp._try_rigid for one sample: sticking at exactly two touching contacts.
    J (K, 6) rows (Jn, Jt). Writes fn, ft and returns True where the cones allow
    it; G (3, 4), M, C (3, 3), f0, z (4,) are work space."""
    h = 0.0
    for k in range(K):
        h = max(h, abs(bn[k]))
    h += 1e-12
    ia, ib, nt = -1, -1, 0
    for k in range(K):
        if abs(gap[k]) <= 1e-2 * h + 1e-9:
            if nt == 0:
                ia = k
            elif nt == 1:
                ib = k
            nt += 1
        elif J[k, 0] * vr0 + J[k, 1] * vr1 + J[k, 2] * vr2 + bn[k] < 0:
            return False
    if nt != 2:
        return False
    for r in range(3):
        G[r, 0], G[r, 1] = J[ia, r], J[ia, 3 + r]
        G[r, 2], G[r, 3] = J[ib, r], J[ib, 3 + r]
    w0, w1, w2 = vr0, vr1, vr2 * c**2
    for r in range(3):
        for q in range(3):
            acc = 0.0
            for col in range(4):
                acc += G[r, col] * G[q, col]
            M[r, q] = acc
    # Cofactors; A^-1 = cof^T / det.
    for i in range(3):
        r0, r1 = (1, 2) if i == 0 else ((0, 2) if i == 1 else (0, 1))
        for j in range(3):
            c0, c1 = (1, 2) if j == 0 else ((0, 2) if j == 1 else (0, 1))
            sgn = 1.0 if (i + j) % 2 == 0 else -1.0
            C[i, j] = sgn * (M[r0, c0] * M[r1, c1] - M[r0, c1] * M[r1, c0])
    det = M[0, 0] * C[0, 0] + M[0, 1] * C[0, 1] + M[0, 2] * C[0, 2]
    tr = M[0, 0] + M[1, 1] + M[2, 2]
    if not (det > 1e-12 * tr**3):
        return False
    y0 = (C[0, 0] * w0 + C[1, 0] * w1 + C[2, 0] * w2) / det
    y1 = (C[0, 1] * w0 + C[1, 1] * w1 + C[2, 1] * w2) / det
    y2 = (C[0, 2] * w0 + C[1, 2] * w1 + C[2, 2] * w2) / det
    for col in range(4):
        f0[col] = G[0, col] * y0 + G[1, col] * y1 + G[2, col] * y2
    # Null vector of G: signed 3x3 minors.
    nz = 0.0
    for j in range(4):
        a, b, d = (1, 2, 3) if j == 0 else ((0, 2, 3) if j == 1 else ((0, 1, 3) if j == 2
                                                                       else (0, 1, 2)))
        m = _det3(G[0, a], G[0, b], G[0, d], G[1, a], G[1, b], G[1, d],
                  G[2, a], G[2, b], G[2, d])
        z[j] = m if j % 2 == 0 else -m
        nz += z[j] * z[j]
    nz = max(math.sqrt(nz), 1e-300)
    for j in range(4):
        z[j] /= nz
    # Conditions A + alpha B >= 0: fn >= 0, mu fn - ft >= 0, mu fn + ft >= 0 per contact.
    lo, hi = -np.inf, np.inf
    eps = 1e-9 * max(max(abs(f0[0]), abs(f0[1])), max(abs(f0[2]), abs(f0[3])))
    for p in range(2):
        n_, t_ = 2 * p, 2 * p + 1
        for q in range(3):
            if q == 0:
                A, B = f0[n_], z[n_]
            elif q == 1:
                A, B = mu * f0[n_] - f0[t_], mu * z[n_] - z[t_]
            else:
                A, B = mu * f0[n_] + f0[t_], mu * z[n_] + z[t_]
            if B > 0:
                lo = max(lo, -A / B)
            elif B < 0:
                hi = min(hi, -A / B)
            elif not (-eps <= A):
                return False
    if not (lo <= hi + eps) or not (math.isfinite(lo) or math.isfinite(hi)):
        return False
    if math.isfinite(lo) and math.isfinite(hi):
        alpha = 0.5 * (lo + hi)
    elif math.isfinite(lo):
        alpha = lo
    else:
        alpha = hi
    fa0, fa1 = f0[0] + alpha * z[0], f0[1] + alpha * z[1]
    fa2, fa3 = f0[2] + alpha * z[2], f0[3] + alpha * z[3]
    if not (fa0 > 0 or fa2 > 0):
        return False
    fn[ia], ft[ia], fn[ib], ft[ib] = fa0, fa1, fa2, fa3
    return True


def _lu_solve4(A, rhs, x):
    """Solve A x = rhs (4 x 4, partial pivoting; A and rhs are overwritten);
    returns det(A)."""
    det = 1.0
    for col in range(4):
        p = col
        for r in range(col + 1, 4):
            if abs(A[r, col]) > abs(A[p, col]):
                p = r
        if p != col:
            det = -det
            for q in range(4):
                A[col, q], A[p, q] = A[p, q], A[col, q]
            rhs[col], rhs[p] = rhs[p], rhs[col]
        piv = A[col, col]
        det *= piv
        if piv == 0.0:
            return 0.0
        for r in range(col + 1, 4):
            f = A[r, col] / piv
            for q in range(col, 4):
                A[r, q] -= f * A[col, q]
            rhs[r] -= f * rhs[col]
    for r in range(3, -1, -1):
        acc = rhs[r]
        for q in range(r + 1, 4):
            acc -= A[r, q] * x[q]
        x[r] = acc / A[r, r]
    return det


def _solve_two(J, bn, bt, mu, c, fn, ft, V, Jm, W, A, b, rhs, x, u):
    """lcp._solve_two for one sample: the first consistent mode pair of the 16
    (separate, stick, slide either way at each contact). Writes fn, ft, V and
    returns True where one exists; Jm (4, 3), W, A (4, 4), b, rhs, x, u (4,)
    are work space."""
    a2 = 1.0 / c**2
    for i in range(2):
        for d in range(3):
            Jm[2 * i, d] = J[i, d]
            Jm[2 * i + 1, d] = J[i, 3 + d]
    for i in range(4):
        for k in range(4):
            W[i, k] = Jm[i, 0] * Jm[k, 0] + Jm[i, 1] * Jm[k, 1] + (Jm[i, 2] * a2) * Jm[k, 2]
    b[0], b[1], b[2], b[3] = bn[0], bt[0], bn[1], bt[1]
    h = max(max(abs(b[0]), abs(b[1])), max(abs(b[2]), abs(b[3]))) + 1e-12
    tol = 1e-7 * h + 1e-12
    for p in range(_PAIR_MODES.shape[0]):
        m0, m1 = _PAIR_MODES[p, 0], _PAIR_MODES[p, 1]
        if m0 == _SEP and m1 == _SEP:
            x[:] = 0.0  # A = I: nothing to solve
        elif m0 == _SEP or m1 == _SEP:
            # One contact touches (rows rn, rt); the separating one's rows are the
            # identity and its impulses zero, so A is block triangular and the
            # 4 x 4 solve reduces to the touching contact's 2 x 2 block.
            i = 1 if m0 == _SEP else 0
            m = m1 if m0 == _SEP else m0
            rn, rt = 2 * i, 2 * i + 1
            scale = 2.0
            for q in range(4):
                scale += W[rn, q] * W[rn, q]
            b00, b01 = W[rn, rn], W[rn, rt]
            if m == _STICK:
                b10, b11 = W[rt, rn], W[rt, rt]
                for q in range(4):
                    scale += W[rt, q] * W[rt, q]
                r1 = -b[rt]
            else:
                b10, b11 = (-mu if m == _LEFT else mu), 1.0
                scale += b10 * b10 + 1.0
                r1 = 0.0
            r0 = -b[rn]
            det = b00 * b11 - b01 * b10
            if not (abs(det) > 1e-12 * (scale**2 + 1e-300)):
                continue
            x[:] = 0.0
            x[rn] = (r0 * b11 - b01 * r1) / det
            x[rt] = (b00 * r1 - b10 * r0) / det
        else:
            A[:] = 0.0
            rhs[:] = 0.0
            for i in range(2):
                m = _PAIR_MODES[p, i]
                rn, rt = 2 * i, 2 * i + 1
                for q in range(4):
                    A[rn, q] = W[rn, q]
                rhs[rn] = -b[rn]
                if m == _STICK:
                    for q in range(4):
                        A[rt, q] = W[rt, q]
                    rhs[rt] = -b[rt]
                else:
                    s = 1.0 if m == _LEFT else -1.0
                    A[rt, rt] = 1.0
                    A[rt, rn] = -s * mu
            scale = 0.0
            for i in range(4):
                for k in range(4):
                    scale += A[i, k] * A[i, k]
            scale = scale**2 + 1e-300
            det = _lu_solve4(A, rhs, x)
            if not (abs(det) > 1e-12 * scale):
                continue
        for i in range(4):
            u[i] = W[i, 0] * x[0] + W[i, 1] * x[1] + W[i, 2] * x[2] + W[i, 3] * x[3] + b[i]
        ok = True
        for i in range(2):
            m = _PAIR_MODES[p, i]
            rn, rt = 2 * i, 2 * i + 1
            if m == _SEP:
                ok = ok and u[rn] >= -tol
            else:
                ok = ok and x[rn] >= -tol
                if m == _STICK:
                    ok = ok and abs(x[rt]) <= mu * x[rn] + tol
                else:
                    s = 1.0 if m == _LEFT else -1.0
                    ok = ok and -s * u[rt] >= -tol
        if ok:
            fn[0], ft[0], fn[1], ft[1] = x[0], x[1], x[2], x[3]
            for d in range(3):
                acc = Jm[0, d] * x[0] + Jm[1, d] * x[1] + Jm[2, d] * x[2] + Jm[3, d] * x[3]
                V[d] = acc * a2 if d == 2 else acc
            return True
    return False


def _gauss_seidel(K, J, AJ, Wb, bn, bt, mu, c, max_sweeps, fn, ft, V):
    """lcp._sweeps for one sample from zero impulses, until its twist settles
    (lcp.solve_step's test) or ``max_sweeps``."""
    scale = 0.0
    for k in range(K):
        scale = max(scale, abs(bn[k]) + abs(bt[k]))
    scale = scale * 1e-4 + 1e-12
    for k in range(K):
        fn[k] = 0.0
        ft[k] = 0.0
    V[0], V[1], V[2] = 0.0, 0.0, 0.0
    for _ in range(max_sweeps):
        p0, p1, p2 = V[0], V[1], V[2]
        for k in range(K):
            o0 = V[0] - fn[k] * AJ[k, 0] - ft[k] * AJ[k, 3]
            o1 = V[1] - fn[k] * AJ[k, 1] - ft[k] * AJ[k, 4]
            o2 = V[2] - fn[k] * AJ[k, 2] - ft[k] * AJ[k, 5]
            u0n = J[k, 0] * o0 + J[k, 1] * o1 + J[k, 2] * o2 + bn[k]
            u0t = J[k, 3] * o0 + J[k, 4] * o1 + J[k, 5] * o2 + bt[k]
            f_n, f_t = kernels._block(u0n, u0t, Wb[k, 0], Wb[k, 1], Wb[k, 2], mu)
            fn[k], ft[k] = f_n, f_t
            V[0] = o0 + f_n * AJ[k, 0] + f_t * AJ[k, 3]
            V[1] = o1 + f_n * AJ[k, 1] + f_t * AJ[k, 4]
            V[2] = o2 + f_n * AJ[k, 2] + f_t * AJ[k, 5]
        dV = max(max(abs(V[0] - p0), abs(V[1] - p1)), abs(V[2] - p2) * c)
        pen = -np.inf
        for k in range(K):
            pen = max(pen, -(J[k, 0] * V[0] + J[k, 1] * V[1] + J[k, 2] * V[2] + bn[k]))
        if dV <= scale and pen <= 10 * scale:
            return


def _solve(K, con, Xr0, Xr1, Xr2, mu, c, ocx, ocy, max_sweeps, J, AJ, Wb, bn, bt, gap, fn, ft,
           V, w3, w4):
    """lcp.solve_step (with simulate._solve_contacts' set-up) for one sample's K
    contacts ``con``; V gets the twist at C. Returns (contacts loaded, jammed,
    rigid). w3 (3, 10), w4 (4, 19): work space of the two-contact solvers."""
    a2 = 1.0 / c**2
    cr, sr = math.cos(Xr2), math.sin(Xr2)
    for k in range(K):
        rx, ry, nx, ny = con[k, 0], con[k, 1], con[k, 2], con[k, 3]
        srx, sry = con[k, 5], con[k, 6]
        dpx = cr * srx - sr * sry + Xr0 - srx
        dpy = sr * srx + cr * sry + Xr1 - sry
        gap[k] = con[k, 4]
        bn[k] = gap[k] - (nx * dpx + ny * dpy)
        bt[k] = -(-ny * dpx + nx * dpy)
        tx, ty = -ny, nx
        J[k, 0], J[k, 1], J[k, 2] = nx, ny, rx * ny - ry * nx
        J[k, 3], J[k, 4], J[k, 5] = tx, ty, rx * ty - ry * tx
        AJ[k, 0], AJ[k, 1], AJ[k, 2] = nx, ny, a2 * J[k, 2]
        AJ[k, 3], AJ[k, 4], AJ[k, 5] = tx, ty, a2 * J[k, 5]
        Wb[k, 0] = nx * nx + ny * ny + J[k, 2] * AJ[k, 2]
        Wb[k, 1] = nx * tx + ny * ty + J[k, 2] * AJ[k, 5]
        Wb[k, 2] = tx * tx + ty * ty + J[k, 5] * AJ[k, 5]
        fn[k] = 0.0
        ft[k] = 0.0
    rigid = False
    if K == 1:
        f_n, f_t = kernels._block(bn[0], bt[0], Wb[0, 0], Wb[0, 1], Wb[0, 2], mu)
        fn[0], ft[0] = f_n, f_t
        V[0] = f_n * AJ[0, 0] + f_t * AJ[0, 3]
        V[1] = f_n * AJ[0, 1] + f_t * AJ[0, 4]
        V[2] = f_n * AJ[0, 2] + f_t * AJ[0, 5]
    else:
        # The object carried rigidly by the pusher, as a twist at C in O.
        vr0 = cr * ocx - sr * ocy + Xr0 - ocx
        vr1 = sr * ocx + cr * ocy + Xr1 - ocy
        if _try_rigid(K, J, bn, gap, mu, c, vr0, vr1, Xr2, fn, ft, w3[:, 0:4], w3[:, 4:7],
                      w3[:, 7:10], w4[:, 0], w4[:, 1]):
            rigid = True
            V[0], V[1], V[2] = vr0, vr1, Xr2
        elif not (K == 2 and _solve_two(J, bn, bt, mu, c, fn, ft, V, w4[:, 2:5], w4[:, 5:9],
                                        w4[:, 9:13], w4[:, 13], w4[:, 14], w4[:, 15],
                                        w4[:, 16])):
            _gauss_seidel(K, J, AJ, Wb, bn, bt, mu, c, max_sweeps, fn, ft, V)
    residual = 0.0
    loaded = 0
    for k in range(K):
        un = J[k, 0] * V[0] + J[k, 1] * V[1] + J[k, 2] * V[2] + bn[k]
        residual = max(residual, -un)
        if fn[k] > 0:
            loaded += 1
    if rigid:
        loaded = 2  # how a rigid carry shares the impulse is not unique: count both
    jam = residual > 0.05 * math.hypot(Xr0, Xr1) + 1e-6
    return loaded, jam, rigid


def hand_push(X_WH, seg, n_sub, X0, mu, cs, geom, pts, obj_a, obj_b, is_circle, obj_pts, poly,
              pbound, sizes, poses, n_contacts, first, jammed, jam_step, max_pen):
    """Simulate every sample against a pusher with polygons; fills the outputs in place.

    X_WH (S + 1, 3) path, seg (S, 3) its wrapped segments, n_sub substeps per
    segment; X0 (N, 3); mu, cs (N,). geom: (p_OC x, p_OC y, margin, reach,
    NMS distance, NMS cosine, object bounding radius (its radius if round),
    R0 = the round object's radius or 0). pts (Q, 3): pusher points queried
    against the outline (x, y, radius in H). obj_a, obj_b (E, 2): outline
    segments. obj_pts (V, 2): object points queried against the polygons (O).
    poly (P, K, 8): per polygon edge ax, ay, ex, ey, L2, nx, ny, valid; pbound
    (P, 3) bounding circles. sizes: (candidates kept, contacts solved, most
    Gauss-Seidel sweeps). Outputs as in simulate.PushResult.
    """
    N = X0.shape[0]
    S = X_WH.shape[0] - 1
    T = S * n_sub
    ocx, ocy, margin, reach = geom[0], geom[1], geom[2], geom[3]
    nms_dist, nms_cos, R_obj, R0 = geom[4], geom[5], geom[6], geom[7]
    # Substep start and end poses a, b, whether
    # each repeats the previous relative motion, and the world motion that
    # carries a rigidly held object.
    sub = np.empty((T, 6))
    carry = np.empty((T, 5))
    repeat = np.zeros(T, dtype=np.bool_)
    prev = np.empty(3)
    for k in range(S):
        for j in range(n_sub):
            t = k * n_sub + j
            f0 = j / n_sub
            f1 = (j + 1) / n_sub
            for d in range(3):
                sub[t, d] = X_WH[k, d] + seg[k, d] * f0
                sub[t, 3 + d] = X_WH[k, d] + seg[k, d] * f1
            ix, iy, it = kernels._inv(sub[t, 0], sub[t, 1], sub[t, 2])
            dx, dy, dt = kernels._mul(ix, iy, it, sub[t, 3], sub[t, 4], sub[t, 5])
            if t > 0:
                repeat[t] = (abs(dx - prev[0]) <= 1e-12 and abs(dy - prev[1]) <= 1e-12
                             and abs(dt - prev[2]) <= 1e-12)
            prev[0], prev[1], prev[2] = dx, dy, dt
            carry[t, 0], carry[t, 1], carry[t, 2] = kernels._mul(
                sub[t, 3], sub[t, 4], sub[t, 5], ix, iy, it)
            carry[t, 3], carry[t, 4] = math.cos(carry[t, 2]), math.sin(carry[t, 2])
    max_sweeps = sizes[2]
    buf = np.empty((sizes[0], 7))
    C = sizes[1]
    con = np.empty((C, 7))
    J = np.empty((C, 6))
    AJ = np.empty((C, 6))
    Wb = np.empty((C, 3))
    bn = np.empty(C)
    bt = np.empty(C)
    gp = np.empty(C)
    fn = np.empty(C)
    ft = np.empty(C)
    V = np.empty(3)
    w3 = np.empty((3, 10))
    w4 = np.empty((4, 19))
    reach2 = reach * reach
    for i in range(N):
        x, y, th = X0[i, 0], X0[i, 1], X0[i, 2]
        poses[i, 0, 0], poses[i, 0, 1], poses[i, 0, 2] = x, y, th
        # cos and sin of th, kept from the integration (cos(-th), sin(-th) are
        # exactly cos th, -sin th, so reusing them changes no result).
        c0, s0 = math.cos(th), math.sin(th)
        fresh = True
        carried = False
        carried_load = 0
        for k in range(S):
            for j in range(n_sub):
                t = k * n_sub + j
                if not repeat[t]:
                    carried = False
                if carried:
                    x, y, th = kernels._mul_cs(carry[t, 0], carry[t, 1], carry[t, 2],
                                               carry[t, 3], carry[t, 4], x, y, th)
                    fresh = False
                    if carried_load > n_contacts[i, k]:
                        n_contacts[i, k] = carried_load
                    continue
                # Reach: a bound with slack, so the squared test decides nothing itself.
                ddx, ddy = x - sub[t, 0], y - sub[t, 1]
                if jammed[i] or not (ddx * ddx + ddy * ddy < reach2):
                    continue
                if not fresh:
                    c0, s0 = math.cos(th), math.sin(th)
                    fresh = True
                # X_OW = X_WO^-1 (angle -th), X_OH0 = X_OW a.
                ox, oy, ot = -(c0 * x + s0 * y), s0 * x - c0 * y, -th
                hx, hy, ht = kernels._mul_cs(ox, oy, ot, c0, -s0, sub[t, 0], sub[t, 1],
                                             sub[t, 2])
                ch, sh = math.cos(ht), math.sin(ht)
                cnt, found, gmin = _candidates(hx, hy, ch, sh, pts, obj_a, obj_b, is_circle,
                                               R_obj, obj_pts, R0, poly, pbound, margin, buf)
                if found == 0:
                    continue
                if t > 0:  # overlap left by the previous step, not the initial one
                    pen = max(0.0, -gmin)
                    if pen > max_pen[i]:
                        max_pen[i] = pen
                K = _merge(buf, cnt, ocx, ocy, nms_dist, nms_cos, con)
                # X_rel = X_OW b X_OH0^-1: the pusher's motion in O.
                ux, uy, ut = kernels._mul_cs(ox, oy, ot, c0, -s0, sub[t, 3], sub[t, 4],
                                             sub[t, 5])
                ix, iy, it = -(ch * hx + sh * hy), sh * hx - ch * hy, -ht
                r0, r1, r2 = kernels._mul(ux, uy, ut, ix, iy, it)
                loaded, jam, rigid = _solve(K, con, r0, r1, r2, mu[i], cs[i], ocx, ocy,
                                            max_sweeps, J, AJ, Wb, bn, bt, gp, fn, ft, V, w3, w4)
                carried = rigid and not jam
                carried_load = loaded
                if jam:
                    jammed[i] = True
                    jam_step[i] = k
                    continue
                x, y, th, c0, s0 = kernels._integrate_cs(x, y, th, c0, s0, V[0], V[1], V[2],
                                                         ocx, ocy)
                if loaded > n_contacts[i, k]:
                    n_contacts[i, k] = loaded
                if first[i] < 0 and loaded > 0:
                    first[i] = k
            poses[i, k + 1, 0], poses[i, k + 1, 1], poses[i, k + 1, 2] = x, y, th
        if S > 0:  # overlap left after the last step
            ox, oy, ot = kernels._inv(x, y, th)
            hx, hy, ht = kernels._mul(ox, oy, ot, X_WH[S, 0], X_WH[S, 1], X_WH[S, 2])
            cnt, found, gmin = _candidates(hx, hy, math.cos(ht), math.sin(ht), pts, obj_a,
                                           obj_b, is_circle, R_obj, obj_pts, R0, poly, pbound,
                                           0.0, buf)
            if found > 0 and -gmin > max_pen[i]:
                max_pen[i] = -gmin


#: Compiled on first use after the shared helpers, its cache emptied when they change.
#: Inlined: those called once or more per sample-step with arrays. Not _candidates: it
#: has two call sites, and inlining both made the first compile 23 s instead of 14 s for
#: 4% more pose-steps/s (docs/mechanics.md).
_KERNELS = LazyKernels(
    globals(), (_insert, _candidates, _merge, _det3, _try_rigid, _lu_solve4, _solve_two, _gauss_seidel,
                _solve, hand_push),
    inline=(_insert, _merge, _solve), after=(kernels.HELPERS,), guard=kernels.HELPER_FILES)
