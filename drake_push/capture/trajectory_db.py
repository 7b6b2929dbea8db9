"""Precomputed object trajectories for grasping through clutter (thesis ch. 3.1.1).

For one object type, one hand preshape and one push height, the database holds
the trajectory of the object pushed *alone* by the hand along the palm normal
(+x of the planar hand frame h), for every initial pose where the object first
touches the hand: a grid of lateral offsets y (``dy``, 5 mm) and orientations
theta (``dtheta``, 10 deg, over the object's symmetry period), the object
starting ``START_GAP`` ahead of its first-contact position ``x_contact(y, theta)``.
Each trajectory covers a push of ``length`` (0.5 m) and is stored every ``ds``
(5 mm) of hand travel, once per pressure distribution (periphery and centre)
at mu_c = 0.6, in the frame h0 of the hand at the start of the push. A calibrated
object (``TrajectorySpec.calibration``) has the same two variants from its
calibration instead: the ends of its c interval (the spread that periphery and
centre pressure bracket), at its calibrated centre of friction (the centroid
for round objects and centred boxes, see :meth:`TrajectorySpec.variants`) and
the top of its mu_c interval.

Linearity of the push (nothing moves before the hand touches the object, and
the quasi-static motion depends only on the relative pose) turns this one long
push into every other: an object at (x, y, theta) in h0 first touches the hand
after a free travel ``x - x_contact(y, theta)``; from then on it follows the
tabulated trajectory shifted by that travel, and a shorter push is a prefix.
:meth:`TrajectoryDB.predict` does this for any poses and hand displacements in
one vectorised gather.

Built on the batched quasi-static simulator in chunks: a sample that moves
rigidly with the hand over a chunk (settled: a stable push) keeps that relative
pose to the end; one the hand has left beside or behind it stays where it is;
a jammed one keeps its pose and its jam distance is recorded. Stored through
the content-hashed, atomic capture cache (kind ``trajectories``), as float32.
"""

from __future__ import annotations

import dataclasses as dc
import math
import time

import numpy as np

from drake_push.capture import cache, geometry, grasp
from drake_push.capture.geometry import (
    START_GAP,
    max_x_on_lines,
    minkowski_hull,
    object_convex_parts,
    theta_period,
    x_contact,
)
from drake_push.capture.grasp import GRASP_MARGIN, GraspZone
from drake_push.capture.region import PUSH_HEIGHT, spec_key
from drake_push.core import se2
from drake_push.core.calibrated import CalibratedParameters
from drake_push.core.errors import InputError
from drake_push.core.objects import ObjectType, object_type
from drake_push.core.robot_facts import Preshape
from drake_push.mechanics import collision, contact, lcp, limit_surface, simulate
from drake_push.mechanics.pusher import Pusher
from drake_push.mechanics.simulate import simulate_push, straight_path
from drake_push.plant.hand import hand_footprint

#: Relative motion (m, rotation times the object radius included) over a chunk below
#: which a touched sample counts as settled in the hand.
SETTLE_TOL = 2e-4
#: Bump when this module's algorithm or stored layout changes.
_DB_CODE_VERSION = 1


@dc.dataclass(frozen=True)
class TrajectorySpec:
    """Everything a trajectory database depends on (its cache key)."""

    object_name: str
    spread: float = 0.0
    proximal: float = 0.5
    push_height: float = PUSH_HEIGHT  # palm centre above the support (m)
    length: float = 0.5  # hand travel after first contact (m)
    dy: float = 0.005
    dtheta: float = math.radians(10.0)
    ds: float = 0.005  # stored resolution along the push (m)
    step: float = 2.5e-3  # simulator path step (m); must divide ds
    chunk: float = 0.05  # settling test interval (m); a multiple of ds
    pressures: tuple[str, ...] = ("rim", "centre")
    mu_c: float = 0.6
    margin: float = GRASP_MARGIN  # grasp-zone margin of the grasp criterion
    #: A calibrated object's parameters (replace ``pressures`` and ``mu_c``; in the cache key).
    calibration: CalibratedParameters | None = None

    def variants(self) -> list[tuple[str, dict]]:
        """(label, ``simulate_push`` keyword arguments) of each stored variant. A calibrated
        round object or centred box keeps its centre of friction at the centroid: its table
        covers one theta period (0 or pi), over which an off-centre point would not repeat."""
        cal = self.calibration
        if cal is None:
            return [(p, {"pressure": p, "mu_c": self.mu_c}) for p in self.pressures]
        otype = object_type(self.object_name)
        centre = np.asarray(cal.centre if theta_period(otype) == 2 * math.pi else
                            otype.footprint().centroid, dtype=float)
        return [(f"calibrated c={1000 * c:.3g} mm", {"pressure": "uniform", "mu_c": cal.mu_range[1],
                                                   "c": c, "centre": centre})
                for c in (cal.c_range[1], cal.c_range[0])]

    @property
    def band(self) -> tuple[float, float]:
        """Heights relative to the palm centre that can touch the object (set from its type)."""
        return (-self.push_height, object_type(self.object_name).height - self.push_height)


@dc.dataclass
class TrajectoryDB:
    """Trajectories of one object pushed alone by the hand, on a (y, theta) grid of first contacts.

    Arrays (P pressure variants, ny x nt grid, M = cells the hand can touch, K samples along the push):

    * ``x_contact`` (ny, nt): x of O in h at first contact (-inf: the hand passes beside);
    * ``x_back`` (ny, nt): smallest x of O in h at which it still overlaps the hand (+inf: never);
    * ``row`` (ny, nt) int: row of the cell in the trajectory arrays (-1 where missed);
    * ``poses`` (P, M, K, 3) float32: X_h0O after s_k = k ds of hand travel from the tabulated start
      (x_contact + START_GAP, y, theta);
    * ``grasp_s`` (P, M): travel from the tabulated start after which the grasp criterion holds to
      the end (inf: never within ``length``); ``jam_s`` (P, M): travel at which the hand jams (inf: never).
    """

    spec: TrajectorySpec
    y: np.ndarray
    theta: np.ndarray
    period: float
    x_contact: np.ndarray
    x_back: np.ndarray
    row: np.ndarray
    poses: np.ndarray
    grasp_s: np.ndarray
    jam_s: np.ndarray
    build_s: float = 0.0
    cache_state: str = ""
    file_bytes: int = 0

    @property
    def pressures(self) -> tuple[str, ...]:
        """The variants' labels (pressure kinds; for a calibrated object, its c values)."""
        return tuple(label for label, _ in self.spec.variants())

    @property
    def s(self) -> np.ndarray:
        """(K,) hand travel of the stored samples (m)."""
        return np.arange(self.poses.shape[2]) * self.spec.ds

    @property
    def nbytes(self) -> int:
        return int(sum(a.nbytes for a in self.to_arrays().values()))

    # --- lookups --------------------------------------------------------------------------------
    def _fy(self, X: np.ndarray) -> np.ndarray:
        return (X[:, 1] - self.y[0]) / self.spec.dy

    def _ft(self, X: np.ndarray) -> np.ndarray:
        if self.period == 0.0:
            return np.zeros(len(X))
        return np.mod(X[:, 2], self.period) / self.spec.dtheta

    def nearest(self, X_hO: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Nearest grid node (i, j) of each pose (N, 3) in h, and whether it lies on the grid."""
        X = np.asarray(X_hO, dtype=float).reshape(-1, 3)
        i = np.rint(self._fy(X)).astype(int)
        on = (i >= 0) & (i < len(self.y))
        i = np.clip(i, 0, len(self.y) - 1)
        j = np.rint(self._ft(X)).astype(int) % len(self.theta)
        return i, j, on

    def contact_interval(self, X_hO: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Conservative (x_back, x_contact) of each pose (N, 3) over its grid cell's corners:
        the object overlaps the hand when x_back < x < x_contact. Off the grid: (inf, -inf)."""
        X = np.asarray(X_hO, dtype=float).reshape(-1, 3)
        fy = self._fy(X)
        inside = (fy > -1) & (fy < len(self.y))
        i0 = np.floor(fy).astype(int)
        ii = [np.clip(i0, 0, len(self.y) - 1), np.clip(i0 + 1, 0, len(self.y) - 1)]
        if self.period == 0.0:
            jj = [np.zeros(len(X), dtype=int)]
        else:
            j0 = np.floor(self._ft(X)).astype(int) % len(self.theta)
            jj = [j0, (j0 + 1) % len(self.theta)]
        front = np.full(len(X), -np.inf)
        back = np.full(len(X), np.inf)
        for i in ii:
            for j in jj:
                front = np.maximum(front, self.x_contact[i, j])
                back = np.minimum(back, self.x_back[i, j])
        return np.where(inside, back, np.inf), np.where(inside, front, -np.inf)

    def _shift(self, X: np.ndarray):
        """Per pose: node row (-1: untouched), x shift from the tabulated start, residual (dy, dtheta)."""
        i, j, on = self.nearest(X)
        row = np.where(on, self.row[i, j], -1)
        xc = self.x_contact[i, j]
        shift = np.where(row >= 0, X[:, 0] - (xc + START_GAP), 0.0)
        resid_y = X[:, 1] - self.y[i]
        resid_t = X[:, 2] - self.theta[j]
        return row, shift, resid_y, resid_t

    def predict(self, X_hO: np.ndarray, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Poses (P, N, T, 3) in h0 of objects starting at X_hO (N, 3) after hand travel s (T,),
        per pressure variant, and a (P, N) flag: the push went past the tabulated length."""
        X = np.asarray(X_hO, dtype=float).reshape(-1, 3)
        s = np.asarray(s, dtype=float).reshape(-1)
        row, shift, ry, rt = self._shift(X)
        P, _, K, _ = self.poses.shape
        sigma = s[None, :] - shift[:, None]  # (N, T) travel since the tabulated start
        touched = (row >= 0)[:, None] & (sigma > 0)
        beyond = ((row >= 0) & (sigma[:, -1] > self.s[-1] + 1e-9)) if len(s) else np.zeros(len(X), bool)
        k = np.clip(sigma / self.spec.ds, 0.0, K - 1.0)
        k0 = np.minimum(np.floor(k).astype(int), K - 2)
        f = (k - k0)[None, :, :, None]
        r = np.maximum(row, 0)[:, None]
        a = self.poses[:, r, k0].astype(float)  # (P, N, T, 3)
        b = self.poses[:, r, k0 + 1].astype(float)
        traj = a + f * (b - a) + np.stack([shift, ry, rt], -1)[None, :, None, :]
        out = np.where(touched[None, :, :, None], traj, X[None, :, None, :])
        return out, np.broadcast_to(beyond, (P, len(X)))

    def grasp_distance(self, X_hO: np.ndarray) -> np.ndarray:
        """(P, N) hand travel from the pose X_hO (N, 3) after which the object is grasped
        (inf: never within the database, or the hand misses it)."""
        row, shift, _, _ = self._shift(np.asarray(X_hO, dtype=float).reshape(-1, 3))
        g = self.grasp_s[:, np.maximum(row, 0)] + shift[None, :]
        return np.where(row[None, :] >= 0, g, np.inf)

    def jam_distance(self, X_hO: np.ndarray) -> np.ndarray:
        """(P, N) hand travel from X_hO at which the hand jams on the object (inf: never)."""
        row, shift, _, _ = self._shift(np.asarray(X_hO, dtype=float).reshape(-1, 3))
        g = self.jam_s[:, np.maximum(row, 0)] + shift[None, :]
        return np.where(row[None, :] >= 0, g, np.inf)

    # --- storage --------------------------------------------------------------------------------
    def to_arrays(self) -> dict[str, np.ndarray]:
        return {"y": self.y, "theta": self.theta, "period": np.array(self.period),
                "x_contact": self.x_contact, "x_back": self.x_back, "row": self.row.astype(np.int32),
                "poses": self.poses, "grasp_s": self.grasp_s.astype(np.float32),
                "jam_s": self.jam_s.astype(np.float32), "build_s": np.array(self.build_s)}

    @classmethod
    def from_arrays(cls, spec: TrajectorySpec, a: dict[str, np.ndarray], cache_state: str = "",
                    file_bytes: int = 0) -> TrajectoryDB:
        return cls(spec, a["y"], a["theta"], float(a["period"]), a["x_contact"], a["x_back"],
                   a["row"].astype(int), a["poses"], a["grasp_s"].astype(float), a["jam_s"].astype(float),
                   float(a["build_s"]), cache_state, file_bytes)


# --- building --------------------------------------------------------------------------------------

def hand_polygons(spec: TrajectorySpec):
    return hand_footprint(Preshape(spec.spread, spec.proximal), spec.band).polygons


def contact_extent(hand, parts, y: np.ndarray, theta: float) -> tuple[np.ndarray, np.ndarray]:
    """(x_back, x_contact) over lines y: the range of x of O in h where the object overlaps
    the hand (the hull of every hand-part / object-part Minkowski sum on the line)."""
    front = x_contact(hand, parts, y, theta)
    back = np.full(len(y), np.inf)
    flip = np.array([-1.0, 1.0])
    for Q in parts:
        negQ = -se2.rotate(theta, np.asarray(Q, dtype=float))
        for P in hand:
            hull = minkowski_hull(np.asarray(P, dtype=float), negQ) * flip
            back = np.minimum(back, -max_x_on_lines(hull, y))
    return back, front


def cache_key(spec: TrajectorySpec, otype: ObjectType, hand) -> dict:
    return {
        "spec": spec_key(spec),
        "object": {"parts": [dc.asdict(p) for p in otype.parts]},
        "hand": [np.round(p, 9) for p in hand],
        "code": cache.source_digest(simulate, lcp, collision, contact, limit_surface, geometry, grasp),
        "db_code": _DB_CODE_VERSION,
    }


#: The stored arrays and their number of dimensions (a cache entry without them is rebuilt).
ARRAY_DIMS = {"y": 1, "theta": 1, "period": 0, "x_contact": 2, "x_back": 2, "row": 2, "poses": 4,
              "grasp_s": 2, "jam_s": 2, "build_s": 0}


def trajectory_db(spec: TrajectorySpec, use_cache: bool = True) -> TrajectoryDB:
    """The database of ``spec``, from the on-disk cache or built (and cached)."""
    otype = object_type(spec.object_name)
    hand = hand_polygons(spec)
    key = cache_key(spec, otype, hand)
    arrays, status = cache.load_or_build("trajectories", key,
                                         lambda: _build(spec, otype, hand).to_arrays(), use_cache,
                                         expect=ARRAY_DIMS)
    path = status.path
    size = path.stat().st_size if use_cache and path.exists() else 0
    return TrajectoryDB.from_arrays(spec, arrays, status.state, size)


def build_trajectory_db(spec: TrajectorySpec) -> TrajectoryDB:
    """Build without the cache."""
    otype = object_type(spec.object_name)
    return _build(spec, otype, hand_polygons(spec))


def _check(spec: TrajectorySpec) -> None:
    ok = (0 < spec.length <= 2.0 and spec.dy > 0 and spec.dtheta > 0 and spec.ds > 0 and spec.step > 0
          and spec.chunk > 0 and spec.mu_c >= 0 and spec.pressures)
    n_step, n_chunk = spec.ds / spec.step, spec.chunk / spec.ds
    ok = ok and abs(n_step - round(n_step)) < 1e-9 and abs(n_chunk - round(n_chunk)) < 1e-9
    ok = ok and abs(spec.length / spec.ds - round(spec.length / spec.ds)) < 1e-9
    if not ok:
        raise InputError(f"trajectory database: bad parameters {spec} (step must divide ds, ds the "
                         "chunk and the length)")


def _build(spec: TrajectorySpec, otype: ObjectType, hand) -> TrajectoryDB:
    _check(spec)
    start = time.perf_counter()
    period = theta_period(otype)
    parts = object_convex_parts(otype)
    R = max(float(np.hypot(*p.T).max()) for p in parts)
    hand_y = np.vstack(hand)[:, 1]
    lo = math.floor((hand_y.min() - R - spec.dy) / spec.dy)
    hi = math.ceil((hand_y.max() + R + spec.dy) / spec.dy)
    y = np.arange(lo, hi + 1) * spec.dy
    theta = np.zeros(1) if period == 0 else np.arange(round(period / spec.dtheta)) * spec.dtheta
    if period and not math.isclose(len(theta) * spec.dtheta, period, rel_tol=1e-9):
        raise InputError(f"trajectory database: dtheta must divide the period {period:.4f} rad")
    ext = [contact_extent(hand, parts, y, t) for t in theta]
    x_back = np.column_stack([e[0] for e in ext])
    xc = np.column_stack([e[1] for e in ext])
    hit = np.isfinite(xc)
    row = np.full(xc.shape, -1)
    row[hit] = np.arange(int(hit.sum()))
    Y, T = np.meshgrid(y, theta, indexing="ij")
    X0 = np.column_stack([xc[hit] + START_GAP, Y[hit], T[hit]])
    pusher = Pusher(polygons=tuple(hand), name="hand")
    zone = GraspZone.from_hand(hand, spec.margin)
    com = otype.center_of_mass[:2]
    K = round(spec.length / spec.ds) + 1
    variants = spec.variants()
    poses = np.zeros((len(variants), len(X0), K, 3), dtype=np.float32)
    grasp_s = np.full((len(variants), len(X0)), np.inf)
    jam_s = np.full((len(variants), len(X0)), np.inf)
    s = np.arange(K) * spec.ds
    for p, (_, model) in enumerate(variants):
        traj, jam = simulate_alone(otype, pusher, X0, model, spec, R)
        poses[p] = traj
        jam_s[p] = jam
        rel = traj.copy()
        rel[..., 0] -= s[None, :]
        ok = zone.grasped(rel, com)
        bad = ~ok
        last_bad = K - 1 - np.argmax(bad[:, ::-1], axis=1)
        gs = np.where(bad.any(axis=1), np.where(last_bad + 1 < K, s[np.minimum(last_bad + 1, K - 1)], np.inf),
                      0.0)
        grasp_s[p] = np.where(np.isfinite(jam), np.inf, gs)
    db = TrajectoryDB(spec, y, theta, period, xc, x_back, row, poses, grasp_s, jam_s)
    db.build_s = time.perf_counter() - start
    return db


def simulate_alone(otype: ObjectType, pusher, X0: np.ndarray, model: dict, spec: TrajectorySpec,
                   R: float) -> tuple[np.ndarray, np.ndarray]:
    """Push every pose X0 (M, 3) in h (hand starting at the origin) for ``spec.length`` with
    the variant ``model`` (``simulate_push`` keywords: pressure, mu_c, maybe c and centre);
    poses (M, K, 3) every ``spec.ds`` and the jam travel (M,)."""
    footprint = otype.footprint()
    M = len(X0)
    K = round(spec.length / spec.ds) + 1
    per_chunk = round(spec.chunk / spec.ds)
    every = round(spec.ds / spec.step)
    out = np.zeros((M, K, 3))
    out[:, 0] = X0
    X = np.asarray(X0, dtype=float).copy()
    jam_s = np.full(M, np.inf)
    hv = pusher.vertices
    y_lo, y_hi, x_lo = hv[:, 1].min(), hv[:, 1].max(), hv[:, 0].min()
    active = np.arange(M)
    k = 0  # stored sample index of the chunk start
    while active.size and k < K - 1:
        n = min(per_chunk, K - 1 - k)
        s0 = k * spec.ds
        path = straight_path(np.array([s0, 0.0, 0.0]), n * spec.ds, spec.step)
        r = simulate_push(footprint, pusher, path, X[active], max_step=spec.step, **model)
        stored = r.poses[:, ::every]  # (A, n + 1, 3)
        out[active, k + 1:k + n + 1] = stored[:, 1:]
        X[active] = r.final_poses
        rel0 = r.poses[:, 0] - np.array([s0, 0.0, 0.0])
        rel1 = r.final_poses - np.array([s0 + n * spec.ds, 0.0, 0.0])
        d = rel1 - rel0
        moved = np.hypot(d[:, 0], d[:, 1]) + np.abs(d[:, 2]) * R
        touched = r.n_contacts.any(axis=1)
        settled = touched & (moved < SETTLE_TOL) & ~r.jammed
        lost = ~touched & ~r.jammed & ((rel1[:, 1] - R > y_hi) | (rel1[:, 1] + R < y_lo)
                                       | (rel1[:, 0] + R < x_lo))
        jam = r.jammed
        jam_s[active[jam]] = s0 + r.jam_step[jam] * spec.step
        rest = np.arange(k + n + 1, K)
        if rest.size:
            a = active[settled]  # rigidly carried: same relative pose to the end
            out[a[:, None], rest[None, :]] = rel1[settled][:, None, :] + \
                np.stack([rest * spec.ds, 0 * rest, 0 * rest], -1)[None]
            a = active[lost | jam]  # left behind or stopped: stays where it is
            out[a[:, None], rest[None, :]] = X[a][:, None, :]
        active = active[~(settled | lost | jam)]
        k += n
    return out.astype(np.float32), jam_s
