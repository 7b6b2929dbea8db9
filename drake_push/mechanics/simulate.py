"""Batched quasi-static push simulation: N object poses against one pusher path.

This is the function capture regions, trajectory databases and particle
filters call. Poses are planar (x, y, theta): X_WO of the object frame O,
X_WH of the pusher frame H, both in the world plane W. Each sample may have
its own limit-surface ``c`` and pusher friction ``mu_c``; the support's
friction and the object's mass never enter (quasi-static).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from drake_push.core import se2
from drake_push.core.errors import InputError
from drake_push.core.footprint import Footprint
from drake_push.mechanics import hand_kernel, kernels
from drake_push.mechanics.collision import ObjectShape, PusherShape, find_contacts
from drake_push.mechanics.lcp import solve_step
from drake_push.mechanics.limit_surface import Pressure, limit_surface
from drake_push.mechanics.pusher import Pusher

#: Most contacts solved jointly per sample and step (the closest ones).
MAX_CONTACTS = 6
#: Candidates per sample considered before merging near-duplicates.
MAX_CANDIDATES = 16
#: Candidates closer than this fraction of the object's bounding radius, with
#: normals within NMS_COS, describe one contact patch; only the closest is kept.
NMS_FRACTION = 0.25
NMS_COS = np.cos(np.deg2rad(15.0))
#: Compiled kernels are available (numba installed); ``kernels.ENABLED`` selects them.
HAVE_KERNELS = kernels.HAVE_NUMBA


@dataclass
class PushResult:
    """Outcome of :func:`simulate_push` for N samples along a path of S + 1 poses.

    poses: (N, S + 1, 3) X_WO at each path pose (poses[:, 0] is the start).
    X_WH: (S + 1, 3) the pusher path.
    n_contacts: (N, S) int8, contacts carrying force during each path step.
    first_contact: (N,) index of the first path step in which the pusher applies
    force, -1 if none.
    jammed: (N,) bool; jam_step: (N,) path step where the pusher could not
    advance without penetrating (-1 if never). From then on a jammed sample's
    pose is held: the pusher would have to stop.
    max_penetration: (N,) deepest pusher-object overlap after any step, m.
    """

    poses: np.ndarray
    X_WH: np.ndarray
    n_contacts: np.ndarray
    first_contact: np.ndarray
    jammed: np.ndarray
    jam_step: np.ndarray
    max_penetration: np.ndarray

    @property
    def final_poses(self) -> np.ndarray:
        """(N, 3) X_WO at the end of the path."""
        return self.poses[:, -1]

    @property
    def touched(self) -> np.ndarray:
        """(N,) whether the pusher ever touched the sample."""
        return self.first_contact >= 0


def straight_path(X_WH0: np.ndarray, distance: float, step: float = 1e-3) -> np.ndarray:
    """Pusher poses (S + 1, 3) moving ``distance`` along the pusher's +x from X_WH0."""
    X0 = np.asarray(X_WH0, dtype=float).reshape(3)
    if not math.isfinite(distance) or distance < 0:
        raise InputError(f"push distance must be >= 0 m, got {distance}")
    S = max(1, math.ceil(distance / step)) if distance > 0 else 0
    s = np.linspace(0.0, distance, S + 1)
    d = np.array([math.cos(X0[2]), math.sin(X0[2])])
    return np.column_stack([X0[0] + s * d[0], X0[1] + s * d[1], np.full(S + 1, X0[2])])


def line_path(p_start: np.ndarray, p_end: np.ndarray, step: float = 1e-3,
              theta: float | None = None) -> np.ndarray:
    """Pusher poses from point p_start to p_end, facing along the motion unless ``theta``."""
    a, b = np.asarray(p_start, dtype=float), np.asarray(p_end, dtype=float)
    d = b - a
    L = float(np.hypot(*d))
    th = math.atan2(d[1], d[0]) if theta is None else float(theta)
    S = max(1, math.ceil(L / step)) if L > 0 else 0
    s = np.linspace(0.0, 1.0, S + 1)[:, None]
    return np.column_stack([a + s * d, np.full(S + 1, th)])


def _plain(a: np.ndarray) -> np.ndarray:
    """``a`` as a C-contiguous, writeable float array. A kernel argument must keep one
    layout and writeability from call to call: a strided or read-only variant would make
    numba compile another specialisation (about 15 s for the hand kernel)."""
    a = np.ascontiguousarray(a, dtype=float)
    return a if a.flags.writeable else a.copy()


def _per_sample(name: str, value, N: int, low: float, strict: bool) -> np.ndarray:
    """``value`` as an (N,) array, checked finite and >= ``low`` (> where ``strict``)."""
    if isinstance(value, float | int) and not isinstance(value, bool):
        # The common scalar case without a round of array checks (short calls).
        v = float(value)
        if not math.isfinite(v):
            raise InputError(f"{name} contains NaN or infinity")
        bad = v <= low if strict else v < low
        a = np.full(N, v)
    else:
        a = np.asarray(value, dtype=float)
        if a.ndim == 0:
            a = np.full(N, float(a))
        if a.shape != (N,):
            raise InputError(f"{name} must be a scalar or have shape ({N},), got {a.shape}")
        if not np.isfinite(a).all():
            raise InputError(f"{name} contains NaN or infinity")
        bad = bool((a <= low).any() if strict else (a < low).any())
    if bad:  # name the first offending value, not the whole array
        first = a[(a <= low) if strict else (a < low)][0]
        raise InputError(f"{name} must be {'>' if strict else '>='} {low}, got {first}")
    return _plain(a)


def _centre(footprint: Footprint, centre) -> np.ndarray:
    """A given centre of friction as a (2,) float array, checked inside the footprint."""
    p = np.asarray(centre, dtype=float)
    if p.shape != (2,) or not np.isfinite(p).all():
        raise InputError(f"centre must be a finite (2,) point in the object frame, got {centre!r}")
    if not bool(np.asarray(footprint.contains(p[None])).reshape(-1)[0]):
        raise InputError(f"centre of friction {p.tolist()} is outside the footprint")
    return p


def _per_centre(footprint: Footprint, pusher: Pusher, X_WH, X_WO, centre: np.ndarray, *, mu_c, c,
                **options) -> PushResult:
    """:func:`simulate_push` with a centre of friction per sample: one batch per distinct centre,
    the results put back in the samples' order."""
    X0 = np.asarray(X_WO, dtype=float).reshape(-1, 3)
    if centre.shape != (len(X0), 2):
        raise InputError(f"centre must be (2,) or one (2,) point per sample, got shape {centre.shape}")
    points, which = np.unique(centre, axis=0, return_inverse=True)
    which = which.reshape(-1)
    parts = []
    for j, point in enumerate(points):
        sel = which == j
        parts.append((sel, simulate_push(footprint, pusher, X_WH, X0[sel], centre=point,
                                         mu_c=mu_c if np.ndim(mu_c) == 0 else np.asarray(mu_c)[sel],
                                         c=c if c is None or np.ndim(c) == 0 else np.asarray(c)[sel],
                                         **options)))
    first = parts[0][1]
    fields = {}
    for f in ("poses", "n_contacts", "first_contact", "jammed", "jam_step", "max_penetration"):
        a = getattr(first, f)
        out = np.empty((len(X0), *a.shape[1:]), dtype=a.dtype)
        for sel, r in parts:
            out[sel] = getattr(r, f)
        fields[f] = out
    return PushResult(X_WH=first.X_WH, **fields)


def simulate_push(
    footprint: Footprint,
    pusher: Pusher,
    X_WH: np.ndarray,
    X_WO: np.ndarray,
    *,
    mu_c: float | np.ndarray = 0.5,
    c: float | np.ndarray | None = None,
    pressure: Pressure = "uniform",
    centre: np.ndarray | None = None,
    max_step: float = 1e-3,
    margin: float | None = None,
    max_sweeps: int = 800,
) -> PushResult:
    """Push N objects, one per initial pose, with ``pusher`` along the path ``X_WH``.

    footprint: the object's support footprint (frame O). pusher: its shape (frame H).
    X_WH: (S + 1, 3) pusher poses; segments longer than ``max_step`` (m, pusher
    points' largest displacement) are subdivided internally. X_WO: (N, 3) or
    (3,) initial object poses. mu_c: pusher-object friction, scalar or (N,).
    c: limit surface m_max / f_max (m), scalar or (N,); default from
    ``pressure`` over the footprint. The centre of friction C is the pressure
    centroid of ``pressure`` unless ``centre`` (2,) or per sample (N, 2) gives it
    in O (a calibrated pressure centre, ``mechanics.calibration``); it must lie
    inside the footprint. The compiled kernels take one centre, so per-sample
    centres run one batch per distinct centre.
    """
    if centre is not None and np.ndim(centre) == 2:
        return _per_centre(footprint, pusher, X_WH, X_WO, np.asarray(centre, dtype=float), mu_c=mu_c, c=c,
                           pressure=pressure, max_step=max_step, margin=margin, max_sweeps=max_sweeps)
    X_WH = _plain(X_WH)
    if X_WH.ndim != 2 or X_WH.shape[1] != 3 or len(X_WH) < 1:
        raise InputError(f"X_WH must be a (S + 1, 3) pusher path, got shape {X_WH.shape}")
    X0 = np.asarray(X_WO, dtype=float)
    X0 = _plain(X0.reshape(1, 3) if X0.shape == (3,) else X0)
    if X0.ndim != 2 or X0.shape[1] != 3:
        raise InputError(f"X_WO must be (N, 3) or (3,), got shape {np.shape(X_WO)}")
    if not (np.isfinite(X_WH).all() and np.isfinite(X0).all()):
        raise InputError("poses contain NaN or infinity")
    if not (max_step > 0):
        raise InputError(f"max_step must be positive, got {max_step}")
    N, S = len(X0), len(X_WH) - 1
    mu = _per_sample("mu_c (friction coefficient mu)", mu_c, N, 0.0, strict=False)
    ls = _limit_surface(footprint, pressure)
    cs = _per_sample("limit surface c", ls.c if c is None else c, N, 0.0, strict=True)
    p_OC = np.asarray(ls.p_OC, dtype=float) if centre is None else _centre(footprint, centre)
    prep = _prepare(footprint, pusher)
    shape, pshape = prep.shape, prep.pshape
    R_push, R_obj = prep.R_push, shape.bounding_radius

    # Substeps: no pusher point moves more than max_step per internal step.
    seg = X_WH[1:] - X_WH[:-1]
    seg[:, 2] = se2.wrap(seg[:, 2])  # the short way round
    move = np.hypot(seg[:, 0], seg[:, 1]) + np.abs(seg[:, 2]) * R_push
    move_max = float(move.max(initial=0.0))
    n_sub = max(1, math.ceil(move_max / max_step - 1e-9))
    h = move_max / n_sub
    margin = 2.0 * h + 1e-4 if margin is None else float(margin)

    poses = np.empty((N, S + 1, 3))
    poses[:, 0] = X0
    n_contacts = np.zeros((N, S), dtype=np.int8)
    first = np.full(N, -1)
    jammed = np.zeros(N, dtype=bool)
    jam_step = np.full(N, -1)
    max_pen = np.zeros(N)
    # Distance from O to the pusher origin beyond which nothing can touch.
    reach = R_push + R_obj + margin + h
    nms_dist = NMS_FRACTION * R_obj
    outputs = (poses, n_contacts, first, jammed, jam_step, max_pen)

    if kernels.ENABLED:
        if prep.probe is not None:
            # A probe: at most one contact per sample and step, solved in a compiled loop.
            probe_push = kernels.probe_kernel()
            if probe_push is not None:
                probe_push(X_WH, seg, n_sub, X0, mu, cs, p_OC, prep.probe, shape.a, shape.b,
                           shape.is_circle, R_obj, margin, reach, *outputs)
                return PushResult(poses, X_WH, *outputs[1:])
        else:
            # Any other pusher: the whole multi-contact push of each sample compiled.
            push = hand_kernel.hand_kernel()
            if push is not None:
                geom = np.array([p_OC[0], p_OC[1], margin, reach, nms_dist, NMS_COS, R_obj,
                                 prep.R0])
                push(X_WH, seg, n_sub, X0, mu, cs, geom, prep.points, shape.a, shape.b,
                     shape.is_circle, prep.object_points, prep.polygons, prep.bounds,
                     np.array([MAX_CANDIDATES, MAX_CONTACTS, max_sweeps], dtype=np.int64),
                     *outputs)
                return PushResult(poses, X_WH, *outputs[1:])

    X = X0.copy()
    # Samples carried rigidly (sticking at two contacts) in the previous substep.
    # The quasi-static solution depends only on the relative configuration and
    # the pusher's motion in its own frame, so while that motion repeats (a
    # straight path) a carried sample stays carried: move it with the pusher
    # and skip its contact problem.
    carried = np.zeros(N, dtype=bool)
    carried_load = np.zeros(N, dtype=np.int8)
    # Substep start and end poses a, b, the pusher's motion in its own frame
    # and in the world, all at once rather than a few numpy calls per substep.
    frac = np.arange(n_sub + 1) / n_sub
    A_sub = X_WH[:-1, None, :] + seg[:, None, :] * frac[None, :-1, None]  # (S, n_sub, 3)
    B_sub = X_WH[:-1, None, :] + seg[:, None, :] * frac[None, 1:, None]
    delta = se2.compose_unwrapped(se2.inverse_unwrapped(A_sub), B_sub).reshape(-1, 3)
    # Whether each substep repeats the previous one's relative motion.
    repeat = np.zeros(len(delta), dtype=bool)
    repeat[1:] = np.all(np.abs(delta[1:] - delta[:-1]) <= 1e-12, axis=1)
    repeat = repeat.reshape(S, n_sub)
    carry_motion = se2.compose_unwrapped(B_sub, se2.inverse_unwrapped(A_sub))
    for k in range(S):
        for j in range(n_sub):
            a, b = A_sub[k, j], B_sub[k, j]
            if not repeat[k, j]:
                carried[:] = False
            if carried.any():
                ci = np.flatnonzero(carried)
                X[ci] = se2.compose_unwrapped(np.broadcast_to(carry_motion[k, j], (ci.size, 3)), X[ci])
                n_contacts[ci, k] = np.maximum(n_contacts[ci, k], carried_load[ci])
            near = np.flatnonzero(~jammed & ~carried
                                  & (np.hypot(X[:, 0] - a[0], X[:, 1] - a[1]) < reach))
            if near.size == 0:
                continue
            X_OW = se2.inverse_unwrapped(X[near])
            X_OH0 = se2.compose_unwrapped(X_OW, a)
            cts = find_contacts(shape, pshape, X_OH0, margin)
            if cts.sample.size == 0:
                continue
            if k > 0 or j > 0:  # overlap left by the previous step, not the initial one
                pen = np.zeros(near.size)
                np.maximum.at(pen, cts.sample, -cts.gap)
                max_pen[near] = np.maximum(max_pen[near], pen)
            X_rel = se2.compose_unwrapped(se2.compose_unwrapped(X_OW, b), se2.inverse_unwrapped(X_OH0))
            step = _solve_contacts(cts, X_rel, near, mu, cs, p_OC, max_sweeps, nms_dist)
            idx, V, loaded, jam, rigid = step
            carried[idx] = rigid & ~jam
            carried_load[idx] = loaded
            if jam.any():
                jammed[idx[jam]] = True
                jam_step[idx[jam]] = k
            ok = ~jam
            idx_ok = idx[ok]
            X[idx_ok] = _integrate(X[idx_ok], V[ok], p_OC)
            n_contacts[idx_ok, k] = np.maximum(n_contacts[idx_ok, k], loaded[ok])
            newly = (first[idx_ok] < 0) & (loaded[ok] > 0)
            first[idx_ok[newly]] = k
        poses[:, k + 1] = X
    if S > 0:  # overlap left after the last step
        X_OH = se2.compose_unwrapped(se2.inverse_unwrapped(X), X_WH[-1])
        cts = find_contacts(shape, pshape, X_OH, 0.0)
        np.maximum.at(max_pen, cts.sample, -cts.gap)
    return PushResult(poses, X_WH, n_contacts, first, jammed, jam_step, max_pen)


def _merge_patches(r, n, src, gap, active, dist):
    """Drop candidates that duplicate a closer one of the same patch (near, with
    a similar normal): neighbouring vertices of a curved outline pressed by a
    flat face would otherwise form a nearly redundant, slowly converging LCP."""
    d = np.linalg.norm(r[:, :, None] - r[:, None, :], axis=-1)
    cos = np.einsum("gid,gjd->gij", n, n)
    K = r.shape[1]
    earlier = np.tri(K, k=-1, dtype=bool).T  # [i, j]: i sorts before j (smaller gap)
    dup = (d < dist) & (cos > NMS_COS) & earlier & active[:, :, None]
    active = active & ~dup.any(axis=1)
    # Re-pack the survivors first and keep at most MAX_CONTACTS.
    order = np.argsort(~active, axis=1, kind="stable")[:, :MAX_CONTACTS]
    K = int(min(MAX_CONTACTS, active.sum(axis=1).max()))
    order = order[:, :K]
    take = lambda a: np.take_along_axis(a, order[..., None] if a.ndim == 3 else order, 1)  # noqa: E731
    return take(r), take(n), take(src), take(gap), take(active), K


def _solve_contacts(cts, X_rel, near, mu, cs, p_OC, max_sweeps, nms_dist):
    """Group candidates per sample (closest MAX_CONTACTS), solve each group's LCP;
    one-contact samples need a single exact block solve, the rest iterate."""
    order = np.lexsort((cts.gap, cts.sample))
    smp = cts.sample[order]
    uniq, start, count = np.unique(smp, return_index=True, return_counts=True)
    rank = np.arange(len(smp)) - np.repeat(start, count)
    keep = rank < MAX_CANDIDATES
    order, smp, rank = order[keep], smp[keep], rank[keep]
    count = np.minimum(count, MAX_CANDIDATES)
    row = np.searchsorted(uniq, smp)
    idx_all, V_all, loaded_all, jam_all, rigid_all = [], [], [], [], []
    for group in (count == 1, count > 1):
        if not group.any():
            continue
        rows = np.flatnonzero(group)
        K = int(count[rows].max())
        remap = np.full(len(uniq), -1)
        remap[rows] = np.arange(len(rows))
        sel = remap[row] >= 0
        gi, gk, go = remap[row[sel]], rank[sel], order[sel]
        G = len(rows)
        r = np.zeros((G, K, 2))
        n = np.zeros((G, K, 2))
        n[..., 0] = 1.0
        src = np.zeros((G, K, 2))
        gap = np.zeros((G, K))
        active = np.zeros((G, K), dtype=bool)
        r[gi, gk] = cts.p[go] - p_OC
        n[gi, gk] = cts.n[go]
        src[gi, gk] = cts.src[go]
        gap[gi, gk] = cts.gap[go]
        active[gi, gk] = True
        if K > 1:
            r, n, src, gap, active, K = _merge_patches(r, n, src, gap, active, nms_dist)
        local = uniq[rows]  # indices into ``near``
        Xr = X_rel[local]
        # The source points' motion under the relative motion X_rel (in O).
        dp = se2.transform_points(Xr, src) - src
        dpx, dpy = dp[..., 0], dp[..., 1]
        bn = gap - (n[..., 0] * dpx + n[..., 1] * dpy)
        bt = -(-n[..., 1] * dpx + n[..., 0] * dpy)
        idx = near[local]
        # The object carried rigidly by the pusher, as a twist at C in O.
        V_rigid = np.column_stack([se2.transform_points(Xr, p_OC[None])[:, 0] - p_OC, Xr[:, 2]])
        sol = solve_step(r, n, bn, bt, active, mu[idx], cs[idx], max_sweeps,
                         V_rigid=V_rigid, gap=gap)
        idx_all.append(idx)
        V_all.append(sol.V)
        # A rigid carry touches at two contacts; how the impulse is shared between
        # them is not unique (one may carry none), so count both.
        loaded_all.append(np.where(sol.rigid, 2, (sol.fn > 0).sum(axis=1)).astype(np.int8))
        jam_all.append(sol.residual > _jam_tol(Xr))
        rigid_all.append(sol.rigid)
    return (np.concatenate(idx_all), np.concatenate(V_all), np.concatenate(loaded_all),
            np.concatenate(jam_all), np.concatenate(rigid_all))


def _jam_tol(X_rel: np.ndarray) -> np.ndarray:
    # A jam leaves the linearised constraints violated by a sizeable part of the step.
    return 0.05 * np.hypot(X_rel[:, 0], X_rel[:, 1]) + 1e-6


@dataclass(frozen=True)
class _Prepared:
    """A (footprint, pusher) pair prepared for the simulator, numpy and compiled.

    probe: (3,) the circle of a one-circle pusher without polygons (the probe
    kernel), else None. points (Q, 3): pusher circles, then (for a polygon
    object) its vertices as zero-radius circles, queried against the outline.
    object_points (V, 2): the outline vertices (a round object's centre)
    queried against the polygons, R0 the round object's radius (else 0).
    polygons (P, K, 8): per padded edge ax, ay, ex, ey, L2, nx, ny, valid;
    bounds (P, 3) their bounding circles.
    """

    shape: ObjectShape
    pshape: PusherShape
    R_push: float
    probe: np.ndarray | None
    points: np.ndarray
    object_points: np.ndarray
    R0: float
    polygons: np.ndarray
    bounds: np.ndarray


@lru_cache(maxsize=64)
def _prepare(footprint: Footprint, pusher: Pusher) -> _Prepared:
    # Keyed on the objects themselves (a Pusher, a Polygon footprint: by
    # identity): a particle filter calls simulate_push for one short step
    # at every update, for which this preparation would dominate.
    shape = ObjectShape.from_footprint(footprint)
    ps = PusherShape.from_pusher(pusher)
    probe = None
    if len(pusher.polygons) == 0 and len(pusher.circles) == 1:
        probe = np.ascontiguousarray(pusher.circles[0], dtype=float)
    pts = [ps.circles]
    if not shape.is_circle and len(ps.vertices):
        pts.append(np.column_stack([ps.vertices, np.zeros(len(ps.vertices))]))
    points = np.ascontiguousarray(np.vstack(pts), dtype=float).reshape(-1, 3)
    obj_pts = np.zeros((1, 2)) if shape.is_circle else np.ascontiguousarray(shape.a, dtype=float)
    polys = np.ascontiguousarray(np.stack(
        [ps.ax, ps.ay, ps.ex, ps.ey, ps.L2, ps.nx, ps.ny, ps.valid.astype(float)], -1))
    bounds = np.ascontiguousarray(np.column_stack([ps.cx, ps.cy, ps.cr]), dtype=float)
    for a in (points, obj_pts, polys, bounds, shape.a, shape.b):
        a.setflags(write=False)
    return _Prepared(shape, ps, pusher.bounding_radius, probe, points, obj_pts,
                     float(shape.radius) if shape.is_circle else 0.0, polys, bounds)


@lru_cache(maxsize=64)
def _cached_limit_surface(footprint: Footprint, pressure: str):
    return limit_surface(footprint, pressure)


def _limit_surface(footprint: Footprint, pressure: Pressure):
    # Short pushes (a LeafSystem update, a capture-region chunk) would otherwise
    # spend most of their time on the pressure quadrature.
    if isinstance(pressure, str):
        return _cached_limit_surface(footprint, pressure)
    return limit_surface(footprint, pressure)


def _integrate(X: np.ndarray, V: np.ndarray, p_OC: np.ndarray) -> np.ndarray:
    """Move object poses X (M, 3) by the twist V (M, 3) given at C in frame O (exact SE(2))."""
    w = V[:, 2]
    small = np.abs(w) < 1e-9
    ws = np.where(small, 1.0, w)
    sa = np.where(small, 1.0 - w**2 / 6, np.sin(w) / ws)
    ca = np.where(small, w / 2, (1.0 - np.cos(w)) / ws)
    dx = sa * V[:, 0] - ca * V[:, 1]
    dy = ca * V[:, 0] + sa * V[:, 1]
    c, s = np.cos(X[:, 2]), np.sin(X[:, 2])
    pcx = X[:, 0] + c * p_OC[0] - s * p_OC[1] + c * dx - s * dy
    pcy = X[:, 1] + s * p_OC[0] + c * p_OC[1] + s * dx + c * dy
    th = X[:, 2] + w
    c2, s2 = np.cos(th), np.sin(th)
    return np.column_stack([pcx - (c2 * p_OC[0] - s2 * p_OC[1]),
                            pcy - (s2 * p_OC[0] + c2 * p_OC[1]), th])
