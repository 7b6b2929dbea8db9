"""Compiled (numba) kernels of the filters' per-update work.

One filter update with 500 particles asks for a few hundred thousand small
polygon-distance and kernel evaluations; as numpy array programs they cost
~20 ms in temporaries and per-call overhead, as compiled loops ~0.1 ms:

- :func:`patch_distances` / :func:`contact_log_likelihood`: signed distance of
  the object at each pose to each sensor piece (bounding-circle culled, exact
  below a cutoff, the same arithmetic as
  :func:`drake_push.estimation.geometry.signed_distances`), reduced per patch,
  and the log-likelihood of a reading from it, fused so that no (N, S) array
  is built;
- :func:`hand_distance`: the least signed distance to a polygon set (the
  motion model's reach test, the prior's penetration test);
- :func:`dual_draw`: the manifold particle filter's kernel density estimate
  over a grid of the contact manifold, and the systematic draw from it.

numba is imported, and the kernels compiled (or loaded from numba's cache),
on the first call only: importing numba costs ~0.5 s, which CLI start-up
should not pay. ``ENABLED`` is False without numba; the callers then use
their numpy code, which the tests compare these kernels against.
"""

from __future__ import annotations

import itertools
import math

import numpy as np

from drake_push.mechanics.jit import HAVE_NUMBA, F, LazyKernels

#: Whether callers use the kernels (tests switch this off to check the numpy path).
ENABLED = HAVE_NUMBA


def compiled(fn: F) -> F | None:
    """The compiled kernel ``fn`` of this module (e.g. ``compiled(hand_distance_kernel)``), or
    None where numba cannot be used or the kernels are switched off."""
    return _KERNELS.compiled(fn) if ENABLED else None


_TINY = 1e-12


def _object_frame(x, y, th, OV, ON, OE, ov, on, oe):
    """Object vertices ov (V, 2) at pose (x, y, th) in h, its edges oe and unit outward
    normals on, from those in O (OV, OE, ON): they rotate with the object."""
    c, s = math.cos(th), math.sin(th)
    for v in range(OV.shape[0]):
        ov[v, 0] = c * OV[v, 0] - s * OV[v, 1] + x
        ov[v, 1] = s * OV[v, 0] + c * OV[v, 1] + y
        oe[v, 0] = c * OE[v, 0] - s * OE[v, 1]
        oe[v, 1] = s * OE[v, 0] + c * OE[v, 1]
        on[v, 0] = c * ON[v, 0] - s * ON[v, 1]
        on[v, 1] = s * ON[v, 0] + c * ON[v, 1]


def _seg_dist2(qx, qy, ax, ay, ex, ey, inv_len2):
    """Squared distance from q to the segment a -> a + e (inv_len2 = 1 / |e|^2)."""
    t = ((qx - ax) * ex + (qy - ay) * ey) * inv_len2
    t = min(max(t, 0.0), 1.0)
    rx, ry = qx - ax - t * ex, qy - ay - t * ey
    return rx * rx + ry * ry


def _rect_separation(x, y, c, sn, OB, p, PB):
    """Separating-axis value of two rectangles: the object (OB = centre in O (2), unit axis
    in O (2), half extents (2)) at (x, y, angle with cos c, sin sn) and polygon p (PB[p],
    the same in h). The same value as the polygon test's, with half the products."""
    ox = x + c * OB[0] - sn * OB[1]
    oy = y + sn * OB[0] + c * OB[1]
    ax, ay = c * OB[2] - sn * OB[3], sn * OB[2] + c * OB[3]  # object axis 1 in h; axis 2 = (-ay, ax)
    bx, by = PB[p, 2], PB[p, 3]  # polygon axis 1; axis 2 = (-by, bx)
    dx, dy = PB[p, 0] - ox, PB[p, 1] - oy
    ab1 = abs(ax * bx + ay * by)  # |a1 . b1| = |a2 . b2|
    ab2 = abs(ay * bx - ax * by)  # |a1 . b2| = |a2 . b1|
    ha1, ha2, hb1, hb2 = OB[4], OB[5], PB[p, 4], PB[p, 5]
    s1 = abs(dx * ax + dy * ay) - ha1 - hb1 * ab1 - hb2 * ab2
    s2 = abs(dy * ax - dx * ay) - ha2 - hb1 * ab2 - hb2 * ab1
    s3 = abs(dx * bx + dy * by) - hb1 - ha1 * ab1 - ha2 * ab2
    s4 = abs(dy * bx - dx * by) - hb2 - ha1 * ab2 - ha2 * ab1
    return max(max(s1, s2), max(s3, s4))


def _box_point2(qx, qy, cx, cy, ux, uy, h1, h2):
    """Squared distance from q to the rectangle at (cx, cy) with unit axis (ux, uy) (second
    axis (-uy, ux)) and half extents h1, h2; zero inside."""
    dx, dy = qx - cx, qy - cy
    e1 = max(abs(dx * ux + dy * uy) - h1, 0.0)
    e2 = max(abs(dy * ux - dx * uy) - h2, 0.0)
    return e1 * e1 + e2 * e2


def _rect_distance(x, y, c, sn, OB, p, PB):
    """Distance between two separated rectangles (as :func:`_rect_separation`): the least
    distance from a corner of either to the other, which for convex polygons is exact."""
    ox = x + c * OB[0] - sn * OB[1]
    oy = y + sn * OB[0] + c * OB[1]
    ax, ay = c * OB[2] - sn * OB[3], sn * OB[2] + c * OB[3]
    ha1, ha2 = OB[4], OB[5]
    px, py, bx, by, hb1, hb2 = PB[p, 0], PB[p, 1], PB[p, 2], PB[p, 3], PB[p, 4], PB[p, 5]
    d2 = np.inf
    for s1 in (-1.0, 1.0):
        for s2 in (-1.0, 1.0):
            qx = ox + s1 * ha1 * ax - s2 * ha2 * ay  # object corner
            qy = oy + s1 * ha1 * ay + s2 * ha2 * ax
            d2 = min(d2, _box_point2(qx, qy, px, py, bx, by, hb1, hb2))
            qx = px + s1 * hb1 * bx - s2 * hb2 * by  # polygon corner
            qy = py + s1 * hb1 * by + s2 * hb2 * bx
            d2 = min(d2, _box_point2(qx, qy, ox, oy, ax, ay, ha1, ha2))
    return math.sqrt(d2)


def _piece_distance(p, x, y, is_disk, radius, ov, on, oe, OiL, PV, PE, Pn, PiL, nK, cutoff):
    """Signed distance of the object (disk at (x, y), or polygon ov with edges oe, normals on,
    inverse squared edge lengths OiL) to polygon p (nK[p] vertices PV, edges PE, normals Pn,
    inverse squared edge lengths PiL): exact below ``cutoff``, a lower bound of at least it
    elsewhere (as geometry.pair_signed_distances)."""
    K = nK[p]
    if is_disk:
        hp = -np.inf
        for k in range(K):
            hp = max(hp, (x - PV[p, k, 0]) * Pn[p, k, 0] + (y - PV[p, k, 1]) * Pn[p, k, 1])
        if hp > 0:
            d2 = np.inf
            for k in range(K):
                d2 = min(d2, _seg_dist2(x, y, PV[p, k, 0], PV[p, k, 1], PE[p, k, 0], PE[p, k, 1], PiL[p, k]))
            hp = math.sqrt(d2)
        return hp - radius
    V = ov.shape[0]
    sep = -np.inf
    for k in range(K):  # polygon normals against object vertices
        ax, ay, nx, ny = PV[p, k, 0], PV[p, k, 1], Pn[p, k, 0], Pn[p, k, 1]
        m = np.inf
        for v in range(V):
            m = min(m, (ov[v, 0] - ax) * nx + (ov[v, 1] - ay) * ny)
        if m >= cutoff:  # one axis separating by the cutoff settles it
            return m
        sep = max(sep, m)
    for v in range(V):  # object normals against polygon vertices
        ax, ay, nx, ny = ov[v, 0], ov[v, 1], on[v, 0], on[v, 1]
        m = np.inf
        for k in range(K):
            m = min(m, (PV[p, k, 0] - ax) * nx + (PV[p, k, 1] - ay) * ny)
        if m >= cutoff:
            return m
        sep = max(sep, m)
    if sep < 0:
        return sep
    return _exact_distance(p, ov, on, oe, OiL, PV, PE, Pn, PiL, K, cutoff)


def _exact_distance(p, ov, on, oe, OiL, PV, PE, Pn, PiL, K, cutoff):
    """Distance between the separated object polygon ov and polygon p, exact below
    ``cutoff`` (at least it elsewhere): the least vertex-edge distance. A vertex's distance
    to a convex polygon is at least its largest signed distance to the polygon's edge lines,
    so only vertices that could be within the cutoff (or the best so far) are measured."""
    V = ov.shape[0]
    d2 = cutoff * cutoff
    for v in range(V):  # object vertices against polygon edges
        qx, qy = ov[v, 0], ov[v, 1]
        h = -np.inf
        for k in range(K):
            h = max(h, (qx - PV[p, k, 0]) * Pn[p, k, 0] + (qy - PV[p, k, 1]) * Pn[p, k, 1])
        if h * h >= d2:
            continue
        for k in range(K):
            d2 = min(d2, _seg_dist2(qx, qy, PV[p, k, 0], PV[p, k, 1], PE[p, k, 0], PE[p, k, 1], PiL[p, k]))
    for k in range(K):  # polygon vertices against object edges
        qx, qy = PV[p, k, 0], PV[p, k, 1]
        h = -np.inf
        for v in range(V):
            h = max(h, (qx - ov[v, 0]) * on[v, 0] + (qy - ov[v, 1]) * on[v, 1])
        if h * h >= d2:
            continue
        for v in range(V):
            d2 = min(d2, _seg_dist2(qx, qy, ov[v, 0], ov[v, 1], oe[v, 0], oe[v, 1], OiL[v]))
    return math.sqrt(d2)


def _far(x, y, c, sn, is_disk, bound, box, cx, cy, r, cutoff):
    """Whether the object at (x, y, angle with cos c, sin sn) is at least ``cutoff`` from
    everything within radius r of (cx, cy): by the object's bounding box in its own frame
    (box = x_min, x_max, y_min, y_max), or its circle for a disk. Needs cutoff >= 0."""
    dx, dy = cx - x, cy - y
    reach = cutoff + r
    if is_disk:
        reach += bound
        e2 = dx * dx + dy * dy
    else:
        lx, ly = c * dx + sn * dy, -sn * dx + c * dy
        ex = max(box[0] - lx, lx - box[1], 0.0)
        ey = max(box[2] - ly, ly - box[3], 0.0)
        e2 = ex * ex + ey * ey
    return e2 >= reach * reach


def _pose_patch_min(
    x,
    y,
    th,
    is_disk,
    radius,
    bound,
    box,
    OV,
    ON,
    OE,
    OiL,
    OB,
    ov,
    on,
    oe,
    PV,
    PE,
    Pn,
    PiL,
    nK,
    PB,
    Pc,
    Pr,
    piece_patch,
    groups,
    Gc,
    Gr,
    cutoff,
    out,
):
    """Per-patch minimum signed distance of the object at (x, y, th) into ``out`` (S,), which
    must hold cutoff on entry (pieces culled at the cutoff leave it: a lower bound of their
    distance); returns the least distance over all pieces. Pieces come in groups (contiguous
    ranges ``groups[g]:groups[g + 1]`` within radius Gr[g] of Gc[g]), culled first."""
    if not is_disk:
        _object_frame(x, y, th, OV, ON, OE, ov, on, oe)
    c, sn = math.cos(th), math.sin(th)
    least = cutoff
    for g in range(groups.shape[0] - 1):
        if _far(x, y, c, sn, is_disk, bound, box, Gc[g, 0], Gc[g, 1], Gr[g], cutoff):
            continue
        for p in range(groups[g], groups[g + 1]):
            if _far(x, y, c, sn, is_disk, bound, box, Pc[p, 0], Pc[p, 1], Pr[p], cutoff):
                continue
            d = _piece_distance(p, x, y, is_disk, radius, ov, on, oe, OiL, PV, PE, Pn, PiL, nK, cutoff)
            s = piece_patch[p]
            if d < out[s]:
                out[s] = d
            if d < least:
                least = d
    return least


def patch_distances_kernel(
    X,
    is_disk,
    radius,
    bound,
    box,
    OV,
    ON,
    OE,
    OiL,
    OB,
    PV,
    PE,
    Pn,
    PiL,
    nK,
    PB,
    Pc,
    Pr,
    piece_patch,
    groups,
    Gc,
    Gr,
    S,
    cutoff,
):
    N = X.shape[0]
    V = OV.shape[0]
    ov, on, oe = np.empty((V, 2)), np.empty((V, 2)), np.empty((V, 2))
    out = np.empty((N, S))
    for i in range(N):
        row = out[i]
        row[:] = cutoff
        _pose_patch_min(
            X[i, 0],
            X[i, 1],
            X[i, 2],
            is_disk,
            radius,
            bound,
            box,
            OV,
            ON,
            OE,
            OiL,
            OB,
            ov,
            on,
            oe,
            PV,
            PE,
            Pn,
            PiL,
            nK,
            PB,
            Pc,
            Pr,
            piece_patch,
            groups,
            Gc,
            Gr,
            cutoff,
            row,
        )
    return out


def contact_ll_kernel(
    X,
    X_WH,
    is_disk,
    radius,
    bound,
    box,
    OV,
    ON,
    OE,
    OiL,
    OB,
    PV,
    PE,
    Pn,
    PiL,
    nK,
    PB,
    Pc,
    Pr,
    region_starts,
    Rc,
    Rr,
    patch_starts,
    Sc,
    Sr,
    cutoff,
    contact_distance,
    penetration_tol,
    z,
    log_rates,
):
    """log p(z | X) (N,) for object poses X in the world with the hand at X_WH (3,) (the
    identity for poses in h): -inf where the object penetrates deeper than penetration_tol.
    log_rates must be finite (the caller passes a large negative stand-in for log 0 and maps
    the sums that contain it to -inf: -inf + inf would be NaN here).

    Culled in three levels: regions (patches region_starts[r]:region_starts[r + 1], within
    Rr[r] of Rc[r]), patches (pieces patch_starts[s]:patch_starts[s + 1], within Sr[s] of
    Sc[s]), pieces. Needs cutoff >= contact_distance > 0.
    """
    hc, hs = math.cos(X_WH[2]), math.sin(X_WH[2])
    log_fp, log_tn, log_fn, log_tp = log_rates[0], log_rates[1], log_rates[2], log_rates[3]
    S = patch_starts.shape[0] - 1
    base = 0.0  # every patch out of contact
    gain = np.empty(S)  # what a patch in contact adds to it
    for s in range(S):
        if z[s]:  # out of contact: a false positive; in contact: a true positive
            base += log_fp
            gain[s] = log_tp - log_fp
        else:  # out of contact: a true negative; in contact: a false negative
            base += log_tn
            gain[s] = log_fn - log_tn
    N = X.shape[0]
    V = OV.shape[0]
    ov, on, oe = np.empty((V, 2)), np.empty((V, 2)), np.empty((V, 2))
    ll = np.empty(N)
    for i in range(N):
        dx, dy = X[i, 0] - X_WH[0], X[i, 1] - X_WH[1]
        x, y, th = hc * dx + hs * dy, hc * dy - hs * dx, X[i, 2] - X_WH[2]
        if not is_disk:
            _object_frame(x, y, th, OV, ON, OE, ov, on, oe)
        c, sn = math.cos(th), math.sin(th)
        v = base
        pen = False
        for r in range(region_starts.shape[0] - 1):
            if _far(x, y, c, sn, is_disk, bound, box, Rc[r, 0], Rc[r, 1], Rr[r], cutoff):
                continue
            for s in range(region_starts[r], region_starts[r + 1]):
                if _far(x, y, c, sn, is_disk, bound, box, Sc[s, 0], Sc[s, 1], Sr[s], cutoff):
                    continue
                touch = False
                for p in range(patch_starts[s], patch_starts[s + 1]):
                    if _far(x, y, c, sn, is_disk, bound, box, Pc[p, 0], Pc[p, 1], Pr[p], cutoff):
                        continue
                    d = _piece_distance(
                        p, x, y, is_disk, radius, ov, on, oe, OiL, PV, PE, Pn, PiL, nK, cutoff
                    )
                    if d < -penetration_tol:
                        pen = True
                        break
                    if d < contact_distance:
                        touch = True
                if pen:
                    break
                if touch:
                    v += gain[s]
            if pen:
                break
        ll[i] = -np.inf if pen else v
    return ll


def contact_ll_rect_kernel(
    X,
    X_WH,
    is_disk,
    radius,
    bound,
    box,
    OV,
    ON,
    OE,
    OiL,
    OB,
    PV,
    PE,
    Pn,
    PiL,
    nK,
    PB,
    Pc,
    Pr,
    region_starts,
    Rc,
    Rr,
    patch_starts,
    Sc,
    Sr,
    cutoff,
    contact_distance,
    penetration_tol,
    z,
    log_rates,
):
    """contact_ll_kernel for a rectangular object: rectangular pieces take the rectangle
    tests (:func:`_rect_separation`, :func:`_rect_distance`) in the culling loop, the other
    pieces the polygon test in a second loop. (One loop with both tests in it measured
    three times slower: the polygon code in the hot loop costs even where it does not run.)"""
    hc, hs = math.cos(X_WH[2]), math.sin(X_WH[2])
    log_fp, log_tn, log_fn, log_tp = log_rates[0], log_rates[1], log_rates[2], log_rates[3]
    S = patch_starts.shape[0] - 1
    base = 0.0
    gain = np.empty(S)
    for s in range(S):
        if z[s]:
            base += log_fp
            gain[s] = log_tp - log_fp
        else:
            base += log_tn
            gain[s] = log_fn - log_tn
    odd = np.flatnonzero(PB[:, 6] == 0.0)
    N = X.shape[0]
    V = OV.shape[0]
    ov, on, oe = np.empty((V, 2)), np.empty((V, 2)), np.empty((V, 2))
    hit = np.zeros(S, dtype=np.bool_)
    hits = np.empty(S, dtype=np.int64)
    ll = np.empty(N)
    for i in range(N):
        dx, dy = X[i, 0] - X_WH[0], X[i, 1] - X_WH[1]
        x, y, th = hc * dx + hs * dy, hc * dy - hs * dx, X[i, 2] - X_WH[2]
        c, sn = math.cos(th), math.sin(th)
        v = base
        n_hits = 0
        pen = False
        for r in range(region_starts.shape[0] - 1):
            if _far(x, y, c, sn, False, bound, box, Rc[r, 0], Rc[r, 1], Rr[r], cutoff):
                continue
            for s in range(region_starts[r], region_starts[r + 1]):
                if _far(x, y, c, sn, False, bound, box, Sc[s, 0], Sc[s, 1], Sr[s], cutoff):
                    continue
                for p in range(patch_starts[s], patch_starts[s + 1]):
                    if PB[p, 6] == 0.0 or _far(
                        x, y, c, sn, False, bound, box, Pc[p, 0], Pc[p, 1], Pr[p], cutoff
                    ):
                        continue
                    d = _rect_separation(x, y, c, sn, OB, p, PB)
                    if d < -penetration_tol:
                        pen = True
                        break
                    if d >= 0.0 and d < contact_distance:
                        d = _rect_distance(x, y, c, sn, OB, p, PB)
                    if d < contact_distance and not hit[s]:
                        hit[s] = True
                        hits[n_hits] = s
                        n_hits += 1
                        v += gain[s]
                if pen:
                    break
            if pen:
                break
        framed = False
        for a in range(odd.shape[0]):
            if pen:
                break
            p = odd[a]
            if _far(x, y, c, sn, False, bound, box, Pc[p, 0], Pc[p, 1], Pr[p], cutoff):
                continue
            if not framed:
                _object_frame(x, y, th, OV, ON, OE, ov, on, oe)
                framed = True
            d = _piece_distance(p, x, y, False, 0.0, ov, on, oe, OiL, PV, PE, Pn, PiL, nK, cutoff)
            if d < -penetration_tol:
                pen = True
                break
            s = np.searchsorted(patch_starts, p, side="right") - 1
            if d < contact_distance and not hit[s]:
                hit[s] = True
                hits[n_hits] = s
                n_hits += 1
                v += gain[s]
        for a in range(n_hits):
            hit[hits[a]] = False
        ll[i] = -np.inf if pen else v
    return ll


def noise_kernel(pushed, inverse, eps, std):
    """The motion model's noise: X[i] = pushed[inverse[i]] + eps[i] * std, angle wrapped."""
    N = inverse.shape[0]
    X = np.empty((N, 3))
    for i in range(N):
        j = inverse[i]
        X[i, 0] = pushed[j, 0] + eps[i, 0] * std[0]
        X[i, 1] = pushed[j, 1] + eps[i, 1] * std[1]
        X[i, 2] = (pushed[j, 2] + eps[i, 2] * std[2] + math.pi) % (2 * math.pi) - math.pi
    return X


def hand_distance_kernel(
    X, is_disk, radius, bound, box, OV, ON, OE, OiL, OB, PV, PE, Pn, PiL, nK, PB, Pc, Pr, cutoff
):
    """(N,) least signed distance to the polygons: exact below cutoff, at least cutoff elsewhere."""
    N = X.shape[0]
    V = OV.shape[0]
    ov, on, oe = np.empty((V, 2)), np.empty((V, 2)), np.empty((V, 2))
    out = np.empty(N)
    for i in range(N):
        x, y, th = X[i, 0], X[i, 1], X[i, 2]
        if not is_disk:
            _object_frame(x, y, th, OV, ON, OE, ov, on, oe)
        c, sn = math.cos(th), math.sin(th)
        least = cutoff
        for p in range(PV.shape[0]):
            if not _far(x, y, c, sn, is_disk, bound, box, Pc[p, 0], Pc[p, 1], Pr[p], cutoff):
                d = _piece_distance(p, x, y, is_disk, radius, ov, on, oe, OiL, PV, PE, Pn, PiL, nK, cutoff)
                least = min(least, d)
        out[i] = least
    return out


def dual_kernel(
    prior,
    prior_w,
    h,
    cut,
    n_theta,
    theta_step,
    x0,
    y0,
    cell,
    nx,
    ny,
    cell_starts,
    cell_x,
    cell_y,
    cell_order,
    pattern_ll,
    pattern_index,
    n,
    u0,
    dens,
):
    """The dual proposal on the contact manifold: for every manifold sample within ``cut``
    kernel standard deviations ``h`` (3,) of a propagated particle, the kernel density
    estimate sum_i w_i exp(-q_i / 2) times the likelihood of the sample's pattern; then n
    draws from those weights by systematic resampling (uniform offset u0).

    The samples come sorted by cell (orientation index, x cell, y cell): their positions
    cell_x, cell_y and manifold indices cell_order, in that order, so that a row of cells
    is one contiguous run. Returns (drawn manifold indices (n,), duplicates next to each
    other; number of candidates). ``dens`` (M,) is zero on entry and on return (work array).
    """
    M = cell_order.shape[0]
    touched = np.empty(M, dtype=np.int64)
    n_touched = 0
    cut2 = cut * cut
    ihx, ihy, iht = 1.0 / h[0], 1.0 / h[1], 1.0 / h[2]
    dt = math.ceil(cut * h[2] / theta_step)
    for i in range(prior.shape[0]):
        px, py, pt = prior[i, 0], prior[i, 1], prior[i, 2]
        w = prior_w[i]
        if w <= 0.0:
            continue
        tc = math.floor((pt + math.pi) / theta_step + 0.5)
        # A window wider than the circle would visit orientation slices twice.
        span = min(2 * dt + 1, n_theta)
        for a in range(tc - dt, tc - dt + span):
            ti = a % n_theta
            dth = (-math.pi + ti * theta_step) - pt
            dth = (dth + math.pi) % (2 * math.pi) - math.pi
            qt = (dth * iht) ** 2
            if qt >= cut2:
                continue
            # What the orientation leaves of the cut-off shrinks this slice's box of cells.
            r = math.sqrt(cut2 - qt)
            ix0 = max(math.floor((px - r * h[0] - x0) / cell), 0)
            ix1 = min(math.floor((px + r * h[0] - x0) / cell), nx - 1)
            iy0 = max(math.floor((py - r * h[1] - y0) / cell), 0)
            iy1 = min(math.floor((py + r * h[1] - y0) / cell), ny - 1)
            if ix0 > ix1 or iy0 > iy1:  # the box lies off the grid (and would index past it)
                continue
            for ix in range(ix0, ix1 + 1):
                base = (ti * nx + ix) * ny
                for k in range(cell_starts[base + iy0], cell_starts[base + iy1 + 1]):
                    dx = (cell_x[k] - px) * ihx
                    q = dx * dx + qt
                    if q >= cut2:
                        continue
                    dy = (cell_y[k] - py) * ihy
                    q += dy * dy
                    if q < cut2:
                        if dens[k] == 0.0:
                            touched[n_touched] = k
                            n_touched += 1
                        dens[k] += w * math.exp(-0.5 * q)
    drawn = np.empty(n, dtype=np.int64)
    if n_touched == 0:
        return drawn, 0
    cand = np.sort(touched[:n_touched])
    logw = np.empty(n_touched)
    top = -np.inf
    for a in range(n_touched):
        k = cand[a]
        logw[a] = math.log(max(dens[k], 1e-300)) + pattern_ll[pattern_index[cell_order[k]]]
        top = max(top, logw[a])
        dens[k] = 0.0
    if not top > -np.inf:
        return drawn, 0
    cum = np.empty(n_touched)
    total = 0.0
    for a in range(n_touched):
        total += math.exp(logw[a] - top)
        cum[a] = total
    a = 0
    for k in range(n):
        u = (u0 + k) / n * total
        while a < n_touched - 1 and cum[a] < u:
            a += 1
        drawn[k] = cell_order[cand[a]]
    return drawn, n_touched


def weigh_kernel(prior_w, ll, best):
    """Posterior weights prior_w * exp(ll), normalised; with the effective sample size, the
    prior mass of the particles within 1 of the best log-likelihood ``best`` (those that
    explain the reading), and the largest ll. All-infeasible (ll all -inf): the prior."""
    N = ll.shape[0]
    top = -np.inf
    explained = 0.0
    for i in range(N):
        top = max(top, ll[i])
        if ll[i] >= best - 1.0:
            explained += prior_w[i]
    w = np.empty(N)
    if not top > -np.inf:
        w[:] = prior_w
    else:
        for i in range(N):
            w[i] = prior_w[i] * math.exp(ll[i] - top)
    total = w.sum()
    sq = 0.0
    for i in range(N):
        w[i] /= total
        sq += w[i] * w[i]
    return w, 1.0 / sq, explained, top


def systematic_kernel(weights, n, u0):
    """n indices drawn by systematic resampling (offset u0 in [0, 1)), sorted."""
    out = np.empty(n, dtype=np.int64)
    total = weights.sum()
    a = 0
    c = weights[0]
    last = weights.shape[0] - 1
    for k in range(n):
        u = (u0 + k) / n * total
        while c < u and a < last:
            a += 1
            c += weights[a]
        out[k] = a
    return out


def frame_kernel(X_WA, X, to_a):
    """Poses X (N, 3) moved into frame A (X_AB = X_WA^-1 X_WB, to_a) or out of it
    (X_WB = X_WA X_AB), angles wrapped: se2.relative / se2.compose for one pose and many."""
    c, s = math.cos(X_WA[2]), math.sin(X_WA[2])
    out = np.empty(X.shape)
    for i in range(X.shape[0]):
        if to_a:
            dx, dy = X[i, 0] - X_WA[0], X[i, 1] - X_WA[1]
            out[i, 0] = c * dx + s * dy
            out[i, 1] = c * dy - s * dx
            th = X[i, 2] - X_WA[2]
        else:
            out[i, 0] = c * X[i, 0] - s * X[i, 1] + X_WA[0]
            out[i, 1] = s * X[i, 0] + c * X[i, 1] + X_WA[1]
            th = X[i, 2] + X_WA[2]
        out[i, 2] = (th + math.pi) % (2 * math.pi) - math.pi
    return out


def runs_kernel(X, w):
    """Runs of equal consecutive rows of X (N, 3): (first row of each run (U,), run index of
    each row (N,), summed w per run (U,))."""
    N = X.shape[0]
    inverse = np.empty(N, dtype=np.int64)
    starts = np.empty(N, dtype=np.int64)
    sums = np.empty(N)
    u = -1
    for i in range(N):
        if i == 0 or X[i, 0] != X[i - 1, 0] or X[i, 1] != X[i - 1, 1] or X[i, 2] != X[i - 1, 2]:
            u += 1
            starts[u] = i
            sums[u] = 0.0
        inverse[i] = u
        sums[u] += w[i]
    return starts[: u + 1].copy(), inverse, sums[: u + 1].copy()


def piece_groups(polygons, group_of: np.ndarray) -> tuple:
    """(starts (G + 1,), centres (G, 2), radii (G,)) of contiguous groups of a polygon set's
    polygons (``group_of`` (P,) sorted): each group's bounding circle, for a two-level cull."""
    group_of = np.asarray(group_of)
    starts = np.flatnonzero(np.r_[True, group_of[1:] != group_of[:-1], True]).astype(np.int64)
    centres, radii = [], []
    for a, b in itertools.pairwise(starts):
        v = polygons.vertices[a:b].reshape(-1, 2)
        c = 0.5 * (v.min(axis=0) + v.max(axis=0))
        centres.append(c)
        radii.append(np.hypot(*(v - c).T).max())
    return starts, np.array(centres), np.array(radii)


def polygon_arrays(polygons) -> tuple:
    """The kernels' arrays of a :class:`~drake_push.estimation.geometry.PolygonSet`: vertices
    (P, K, 2) without padding (the first nK[p] of each), edges to the next vertex, outward
    unit normals and inverse squared edge lengths (P, K), nK (P,), rectangles (P, 7) (see
    :func:`_rectangle`), bounding centres and radii."""
    P, K = polygons.vertices.shape[:2]
    PV, PE, Pn = np.zeros((P, K, 2)), np.zeros((P, K, 2)), np.zeros((P, K, 2))
    PiL, nK = np.zeros((P, K)), np.zeros(P, dtype=np.int64)
    for p in range(P):
        v = polygons.polygon(p)
        n = len(v)
        e = np.roll(v, -1, axis=0) - v
        L2 = np.sum(e * e, axis=1)
        PV[p, :n], PE[p, :n], PiL[p, :n], nK[p] = v, e, 1.0 / L2, n
        Pn[p, :n] = np.column_stack([e[:, 1], -e[:, 0]]) / np.sqrt(L2)[:, None]
    PB = np.array([_rectangle(PV[p, : nK[p]]) for p in range(P)]).reshape(P, 7)
    return (
        PV,
        PE,
        Pn,
        PiL,
        nK,
        PB,
        np.ascontiguousarray(polygons.centers),
        np.ascontiguousarray(polygons.radii),
    )


def _rectangle(v: np.ndarray) -> np.ndarray:
    """(centre (2), unit axis (2), half extents (2), 1) of a rectangle given by its
    vertices (4, 2), or zeros for any other polygon."""
    if len(v) != 4:
        return np.zeros(7)
    e = np.roll(v, -1, axis=0) - v
    L = np.hypot(e[:, 0], e[:, 1])
    u = e[0] / L[0]
    if (
        abs(np.dot(e[0], e[1])) > 1e-9 * L[0] * L[1]
        or not np.allclose(e[0], -e[2], atol=1e-12)
        or not np.allclose(e[1], -e[3], atol=1e-12)
    ):
        return np.zeros(7)
    return np.array([*v.mean(axis=0), *u, 0.5 * L[0], 0.5 * L[1], 1.0])


def outline_arrays(outline) -> tuple:
    """(is_disk, radius, bounding radius, bounding box in O (4,), vertices (V, 2), unit outward
    edge normals (V, 2), edges (V, 2), inverse squared edge lengths (V,), rectangle (7,), see
    :func:`_rectangle`) of an outline (placeholders for a disk)."""
    if outline.is_disk:
        r = float(outline.radius)
        z = np.zeros((1, 2))
        return True, r, r, np.array([-r, r, -r, r]), z, z, z, np.ones(1), np.zeros(7)
    v = np.ascontiguousarray(outline.vertices)
    box = np.array([v[:, 0].min(), v[:, 0].max(), v[:, 1].min(), v[:, 1].max()])
    e = np.roll(v, -1, axis=0) - v
    L2 = np.sum(e * e, axis=1)
    n = np.column_stack([e[:, 1], -e[:, 0]]) / np.sqrt(L2)[:, None]
    return (
        False,
        0.0,
        float(outline.bounding_radius),
        box,
        v,
        n,
        np.ascontiguousarray(e),
        1.0 / L2,
        _rectangle(v),
    )


#: Callees first: callers resolve them at compile time. The helpers (underscored) inline: a
#: call passing arrays costs reference counting on each of them, which measured more than the
#: arithmetic of a polygon pair.
_HELPERS = (_object_frame, _seg_dist2, _rect_separation, _box_point2, _rect_distance, _exact_distance,
            _piece_distance, _far, _pose_patch_min)
_KERNELS = LazyKernels(
    globals(), (*_HELPERS, patch_distances_kernel, contact_ll_kernel, contact_ll_rect_kernel,
                noise_kernel, hand_distance_kernel, dual_kernel, weigh_kernel, systematic_kernel,
                frame_kernel, runs_kernel),
    inline=_HELPERS)
