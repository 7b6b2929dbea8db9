"""Capture regions: initial object poses (in the hand frame h) that a straight
push of at most D_max turns into a grasp (thesis ch. 2.3, Fig. 2.3).

Linearity of the push: until the hand touches the object nothing moves, so an
object at (x, y, theta) in h behaves like the same object at the first-contact
position ``x_contact(y, theta)`` after the hand has travelled the free gap
x - x_contact. Only poses that start in contact are simulated, one per grid
cell (y, theta), each with the batched quasi-static simulator, and each gives
``s_star(y, theta)``: the push distance from first contact after which the
grasp criterion (:mod:`drake_push.capture.grasp`) holds for the rest of the
push (inf if never). Then, exactly up to the grid:

    minimum push distance d(x, y, theta) = x - x_contact(y, theta) + s_star(y, theta)
    captured by a push of D                <=> d <= D (<= D_max)

Queries are O(1) per sample and vectorised: the grid cell's corner nodes are
looked up and combined conservatively (smallest x_contact, largest s_star).

Unknown parameters: s_star is the largest over a grid of (pressure kind,
mu_c) (the intersection of the regions). For a cylinder, thesis appendix A
says rim pressure and the highest mu_c give a region contained in every other
one; ``params="appendix_a"`` uses that single case (a test checks it against
the intersection). A calibrated object (``RegionSpec.calibration``, from its
type's ``calibration:`` file) runs over the corners of its calibrated centre of
friction, c and mu_c intervals instead (:meth:`CalibratedParameters.cases`).
Rotationally symmetric objects get a 2-D region (one theta),
a box one over theta in [0, pi), others over [0, 2 pi).

The simulator is stepped in chunks; a sample leaves the batch once it is
settled (moving rigidly with the hand: captured, or pushed stably without
capture), jammed, or lost (beside or behind the hand, never to be touched again).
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
from drake_push.core import se2
from drake_push.core.calibrated import CalibratedParameters
from drake_push.core.errors import InputError
from drake_push.core.geometry import ccw
from drake_push.core.objects import ObjectType, object_type
from drake_push.core.robot_facts import Preshape
from drake_push.mechanics import collision, contact, lcp, limit_surface, simulate
from drake_push.mechanics.pusher import Pusher
from drake_push.mechanics.simulate import simulate_push, straight_path
from drake_push.plant.hand import hand_footprint

#: Outcome codes per grid cell (for figures and diagnostics).
OUTCOMES = ("captured", "slid_off", "jammed", "stuck", "missed", "unsettled")

CAPTURED, SLID_OFF, JAMMED, STUCK, MISSED, UNSETTLED = range(6)

D_MAX = 1.0

#: Palm-centre height above the support while pushing (m): the planners' and their regions'.
PUSH_HEIGHT = 0.06

#: Proximal flex of the preshape of ``plot capture`` and ``validate capture`` (rad).
DEFAULT_PROXIMAL = 0.5

#: Extra push (m) added to every minimum push distance: the quasi-static model and
#: Drake's contact simulation disagree by a few mm at the region's edges (measured
#: by ``drake-push validate capture``); pushing 1 cm further keeps predictions conservative.
PUSH_MARGIN = 0.01

#: Where a sample is grasped without being touched, the hand still comes this much
#: closer than the bare minimum, so that poses a little beyond the samples are grasped too.
STATIC_MARGIN = 0.01


@dc.dataclass(frozen=True)
class RegionSpec:
    """Everything a capture region depends on (its cache key)."""

    object_name: str
    spread: float
    proximal: float
    band: tuple[float, float]  # heights relative to the palm centre that can touch the object (m)
    kind: str = "push"  # "push" (grasp) or "sweep" (carried by the hand's left side)
    d_max: float = D_MAX
    dy: float = 0.005
    dtheta: float = math.radians(10.0)
    step: float = 2e-3
    chunk: float = 0.05
    margin: float = GRASP_MARGIN
    #: "appendix_a" (cylinders: rim + highest mu_c), "grid" (all pressure kinds x mu_c
    #: in {low, high}), or an explicit tuple of (pressure, mu_c) pairs.
    params: str | tuple = "grid"
    #: A calibrated object's parameters (replace ``params``): their values are in the cache key.
    calibration: CalibratedParameters | None = None


@dc.dataclass
class CaptureRegion:
    """A capture region on a (y, theta) grid in frame h (or the sweep frame, see :meth:`to_region_frame`)."""

    spec: RegionSpec
    y: np.ndarray  # (ny,) m
    theta: np.ndarray  # (nt,) rad; a single 0 for round objects
    period: float  # theta period: 0 (round), pi or 2 pi
    x_contact: np.ndarray  # (ny, nt) m; -inf where the hand misses the object
    s_star: np.ndarray  # (ny, nt) m; inf where no push up to d_max captures
    outcome: np.ndarray  # (ny, nt) int8 of OUTCOMES (for the worst parameter case)
    params: list[tuple[str, float]]  # (pressure, mu_c) per case; "calibrated" with case_c / case_centre
    #: (ny, nt, 3): over the push from first contact and every parameter case, the
    #: smallest and largest y and the largest x of O relative to the hand (m).
    envelope: np.ndarray = dc.field(default_factory=lambda: np.zeros((0, 0, 3)))
    build_s: float = 0.0
    cache_state: str = ""
    #: Calibrated cases only: each case's c (m) and centre of friction in O (m), (n_cases,), (n_cases, 2).
    case_c: np.ndarray | None = None
    case_centre: np.ndarray | None = None

    @property
    def d_max(self) -> float:
        return self.spec.d_max

    def case_model(self, k: int) -> dict:
        """The ``simulate_push`` keyword arguments (mu_c, pressure, c, centre) of case ``k``."""
        pressure, mu = self.params[k]
        if self.case_c is None:
            return {"mu_c": mu, "pressure": pressure}
        return {"mu_c": mu, "pressure": "uniform", "c": float(self.case_c[k]),
                "centre": np.asarray(self.case_centre[k], dtype=float)}

    @property
    def round(self) -> bool:
        return self.period == 0.0

    def to_region_frame(self, X_hO: np.ndarray) -> np.ndarray:
        """Object poses in h -> the frame the region is tabulated in (sweep: x along +y_h)."""
        X = np.asarray(X_hO, dtype=float).reshape(-1, 3)
        if self.spec.kind == "push":
            return X
        return np.column_stack([X[:, 1], -X[:, 0], X[:, 2] - np.pi / 2])

    @property
    def x_zone(self) -> np.ndarray:
        """(ny, nt): the largest x of O (hand at the origin) with the centre of mass in the
        grasp zone (-inf where the zone's line misses): a push grasps without touching the
        object once the hand has come that close (push regions only)."""
        if getattr(self, "_x_zone", None) is None:
            com = object_type(self.spec.object_name).center_of_mass[:2]
            zone = GraspZone.from_hand(_hand(self.spec), self.spec.margin)
            out = np.full(self.x_contact.shape, -np.inf)
            if self.spec.kind == "push" and not zone.empty:
                for j, t in enumerate(self.theta):
                    cx, cy = se2.rotate(t, com[:2])
                    out[:, j] = max_x_on_lines(zone.polygon, self.y + cy) - cx
            self._x_zone = out
        return self._x_zone

    def exact_contact(self, X_hO: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
        """For a round object's push region, each pose's exact first-contact x and exact
        largest x with the centre of mass in the grasp zone (both depend on y alone; from the
        hand and object outlines, vectorised over the poses); None for other regions, whose
        queries use the grid's corner nodes instead."""
        if not self.round or self.spec.kind != "push":
            return None
        if getattr(self, "_exact", None) is None:
            otype = object_type(self.spec.object_name)
            hulls = [minkowski_hull(np.asarray(P, dtype=float), -np.asarray(Q, dtype=float))
                     for Q in object_convex_parts(otype) for P in _hand(self.spec)]
            zone = GraspZone.from_hand(_hand(self.spec), self.spec.margin)
            com = otype.center_of_mass[:2]
            zone_chain = None if zone.empty else _right_chain(zone.polygon - com)
            self._exact = ([_right_chain(h) for h in hulls], zone_chain)
        chains, zone_chain = self._exact
        y = np.asarray(X_hO, dtype=float).reshape(-1, 3)[:, 1]
        xc = np.full(len(y), -np.inf)
        for chain in chains:
            xc = np.maximum(xc, _chain_x(chain, y))
        xz = np.full(len(y), -np.inf) if zone_chain is None else _chain_x(zone_chain, y)
        return xc, xz

    def min_push_distance(self, X_hO: np.ndarray) -> np.ndarray:
        """(N,) smallest push (sweep) distance that captures each object pose X_hO (N, 3)
        in h at the start of the push; inf where none up to D_max does (or the pose
        overlaps the hand or lies behind it).

        Two ways to capture: the hand pushes it (free gap to first contact, then s_star,
        plus PUSH_MARGIN), or, where the criterion holds from first contact on
        (s_star = 0), the hand merely comes close enough for the centre of mass to be in
        the grasp zone (a static grasp at the end of the approach).

        s_star is the largest of the cell's corner nodes (and a cell with a node the hand
        misses is out). The free gap and the zone's reach are geometry: exact per pose for
        round objects (:meth:`exact_contact`), the cell's most conservative node otherwise."""
        X = self.to_region_frame(X_hO)
        fy = (X[:, 1] - self.y[0]) / self.spec.dy
        inside = (fy >= 0) & (fy < len(self.y) - 1)
        xc = np.full(len(X), np.inf)
        ss = np.full(len(X), -np.inf)
        xz = np.full(len(X), np.inf)
        zone = self.x_zone
        for i, j in self._nodes(X):
            xc = np.minimum(xc, self.x_contact[i, j])
            ss = np.maximum(ss, self.s_star[i, j])
            xz = np.minimum(xz, zone[i, j])
        exact = self.exact_contact(X)
        xg, xz_g = (xc, xz) if exact is None else exact
        with np.errstate(invalid="ignore"):
            d = X[:, 0] - xg + ss - START_GAP + PUSH_MARGIN
        bad = ~inside | ~np.isfinite(xc) | ~np.isfinite(ss) | ~np.isfinite(xg) | (X[:, 0] < xg - 1e-9)
        d = np.where(bad, np.inf, np.maximum(d, PUSH_MARGIN))
        if self.spec.kind == "push":
            with np.errstate(invalid="ignore"):
                reach = np.maximum(X[:, 0] - xz_g + STATIC_MARGIN, 0.0)
                static = np.where((ss == 0) & np.isfinite(xz) & ~bad, reach, np.inf)
            d = np.minimum(d, static)
        return np.where(d <= self.d_max + 1e-12, d, np.inf)

    def _nodes(self, X: np.ndarray):
        fy = (X[:, 1] - self.y[0]) / self.spec.dy
        i0 = np.clip(np.floor(fy).astype(int), 0, len(self.y) - 2)
        if self.round:
            js = [np.zeros(len(X), dtype=int)]
        else:
            j0 = np.floor(np.mod(X[:, 2], self.period) / self.spec.dtheta).astype(int) % len(self.theta)
            js = [j0, (j0 + 1) % len(self.theta)]
        return [(i, j) for i in (i0, i0 + 1) for j in js]

    def envelope_of(self, X_hO: np.ndarray) -> np.ndarray:
        """(N, 3) conservative (y_min, y_max, x_max) of O relative to the hand while pushed,
        for object poses X_hO (N, 3) at the start (frame h; push regions only)."""
        X = self.to_region_frame(X_hO)
        out = np.column_stack([np.full(len(X), np.inf), np.full(len(X), -np.inf), np.full(len(X), -np.inf)])
        for i, j in self._nodes(X):
            e = self.envelope[i, j]
            out[:, 0] = np.minimum(out[:, 0], e[:, 0])
            out[:, 1] = np.maximum(out[:, 1], e[:, 1])
            out[:, 2] = np.maximum(out[:, 2], e[:, 2])
        return out

    def contains(self, X_hO: np.ndarray, distance: float | None = None) -> np.ndarray:
        """(N,) whether a push of ``distance`` (default D_max) captures each pose."""
        D = self.d_max if distance is None else float(distance)
        return self.min_push_distance(X_hO) <= D

    def to_arrays(self) -> dict[str, np.ndarray]:
        out = {"y": self.y, "theta": self.theta, "period": np.array(self.period),
               "x_contact": self.x_contact, "s_star": self.s_star, "outcome": self.outcome,
               "params_mu": np.array([m for _, m in self.params]),
               "params_pressure": np.array([p for p, _ in self.params]),
               "build_s": np.array(self.build_s), "envelope": self.envelope}
        if self.case_c is not None:
            out |= {"case_c": self.case_c, "case_centre": self.case_centre}
        return out

    @classmethod
    def from_arrays(cls, spec: RegionSpec, a: dict[str, np.ndarray], cache_state: str = "") -> CaptureRegion:
        params = [(str(p), float(m)) for p, m in zip(a["params_pressure"], a["params_mu"], strict=True)]
        return cls(spec, a["y"], a["theta"], float(a["period"]), a["x_contact"], a["s_star"],
                   a["outcome"], params, a["envelope"], float(a["build_s"]), cache_state,
                   a.get("case_c"), a.get("case_centre"))


def _right_chain(hull: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The right boundary of a convex polygon (ccw vertices) as (y, x) with y increasing:
    its largest x on each horizontal line is piecewise linear between these vertices."""
    P = ccw(np.asarray(hull, dtype=float))
    V = len(P)
    y = P[:, 1]
    tol = 1e-12
    bot = max(np.flatnonzero(y <= y.min() + tol), key=lambda i: P[i, 0])
    top = max(np.flatnonzero(y >= y.max() - tol), key=lambda i: P[i, 0])
    idx = [(bot + k) % V for k in range((top - bot) % V + 1)]
    chain = P[idx]
    return chain[:, 1], chain[:, 0]


def _chain_x(chain: tuple[np.ndarray, np.ndarray], y: np.ndarray) -> np.ndarray:
    """Largest x of the polygon of ``chain`` (:func:`_right_chain`) on lines y (-inf off it)."""
    cy, cx = chain
    if len(cy) == 1:
        return np.where(np.abs(y - cy[0]) <= 1e-12, cx[0], -np.inf)
    return np.where((y >= cy[0]) & (y <= cy[-1]), np.interp(y, cy, cx), -np.inf)


def parameter_cases(otype: ObjectType, params: str | tuple) -> list[tuple[str, float]]:
    """The (pressure kind, mu_c) cases of an uncalibrated object (see :class:`RegionSpec`)."""
    lo, hi = otype.mu_c
    if params == "appendix_a":
        if theta_period(otype) != 0.0:
            raise InputError(f"{otype.name}: the appendix-A shortcut holds for cylinders only")
        return [("rim", hi)]
    if params == "grid":
        mus = [lo, hi] if hi > lo else [lo]
        return [(p, m) for p in otype.pressure for m in mus]
    return [(str(p), float(m)) for p, m in params]


def push_models(otype: ObjectType, params: str | tuple = "grid",
                calibration: CalibratedParameters | None = None) -> list[tuple]:
    """Every case a conservative planner runs the object over, as (pressure kind, centre of
    friction in O or None, c or None, mu_c); None: the pressure kind's own. Uncalibrated:
    :func:`parameter_cases`; calibrated: the corners of its intervals
    (:meth:`CalibratedParameters.cases` over the outline's theta period), pressure "uniform"."""
    if calibration is None:
        return [(p, None, None, m) for p, m in parameter_cases(otype, params)]
    return [("uniform", centre, c, m)
            for centre, c, m in calibration.cases(theta_period(otype), otype.footprint().centroid)]


def _hand(spec: RegionSpec):
    polys = hand_footprint(Preshape(spec.spread, spec.proximal), spec.band).polygons
    if spec.kind == "sweep":  # frame s: x_s = y_h (sweep direction), y_s = -x_h
        polys = tuple(np.column_stack([p[:, 1], -p[:, 0]]) for p in polys)
    return polys


def spec_key(spec) -> dict:
    """A region or database spec as a cache key: every field, the calibration's values
    included (left out when None, so that uncalibrated keys are those of before)."""
    out = dc.asdict(spec)
    if out.get("calibration", 0) is None:
        del out["calibration"]
    return out


def cache_key(spec: RegionSpec, otype: ObjectType, hand_polygons) -> dict:
    return {
        "spec": spec_key(spec),
        "object": {"parts": [dc.asdict(p) for p in otype.parts], "pressure": otype.pressure,
                   "mu_c": otype.mu_c},
        "hand": [np.round(p, 9) for p in hand_polygons],
        "code": cache.source_digest(simulate, lcp, collision, contact, limit_surface, geometry, grasp),
        "region_code": _REGION_CODE_VERSION,
    }


#: Bump when this module's algorithm changes.
_REGION_CODE_VERSION = 2


def capture_region(spec: RegionSpec, use_cache: bool = True) -> CaptureRegion:
    """The capture region of ``spec``, from the on-disk cache or built (and cached)."""
    otype = object_type(spec.object_name)
    hand = _hand(spec)
    key = cache_key(spec, otype, hand)
    kind = "capture" if spec.kind == "push" else "sweep"
    arrays, status = cache.load_or_build(kind, key, lambda: _build(spec, otype, hand).to_arrays(), use_cache,
                                         expect=ARRAY_SHAPES)
    return CaptureRegion.from_arrays(spec, arrays, status.state)


#: The stored arrays and their shapes (ny offsets, nt angles, nc parameter cases): an entry with
#: another shape is rebuilt.
ARRAY_SHAPES = {"y": ("ny",), "theta": ("nt",), "period": (), "x_contact": ("ny", "nt"),
                "s_star": ("ny", "nt"), "outcome": ("ny", "nt"), "params_mu": ("nc",),
                "params_pressure": cache.Array(("nc",), "U"), "build_s": (), "envelope": ("ny", "nt", 3)}


def build_capture_region(spec: RegionSpec) -> CaptureRegion:
    """Build without the cache."""
    otype = object_type(spec.object_name)
    return _build(spec, otype, _hand(spec))


def _build(spec: RegionSpec, otype: ObjectType, hand_polygons) -> CaptureRegion:
    if not (0 < spec.d_max <= 5.0 and spec.dy > 0 and spec.dtheta > 0 and spec.step > 0 and spec.chunk > 0):
        raise InputError(f"capture region: bad parameters {spec}")
    start = time.perf_counter()
    period = theta_period(otype)
    footprint = otype.footprint()
    parts = object_convex_parts(otype)
    R = max(float(np.hypot(*p.T).max()) for p in parts)
    hand_y = np.vstack(hand_polygons)[:, 1]
    y_hi = hand_y.max() + R + spec.dy
    y_lo = hand_y.min() - R - spec.dy
    ny_lo, ny_hi = math.floor(y_lo / spec.dy), math.ceil(y_hi / spec.dy)
    y = np.arange(ny_lo, ny_hi + 1) * spec.dy
    theta = np.zeros(1) if period == 0 else np.arange(round(period / spec.dtheta)) * spec.dtheta
    if period and not math.isclose(len(theta) * spec.dtheta, period, rel_tol=1e-9):
        raise InputError(f"capture region: dtheta must divide the period {period:.4f} rad")
    xc = np.column_stack([x_contact(hand_polygons, parts, y, t) for t in theta])
    models = push_models(otype, spec.params, spec.calibration)
    if spec.calibration is None:
        cases = [(p, m) for p, _, _, m in models]
    else:
        cases = [("calibrated", m) for *_, m in models]
    zone = GraspZone.from_hand(hand_polygons, spec.margin) if spec.kind == "push" else None
    if spec.kind == "push":
        criterion = _grasp_criterion(zone, otype)
    else:
        criterion = _sweep_criterion(hand_polygons, otype)

    hit = np.isfinite(xc)
    Y, T = np.meshgrid(y, theta, indexing="ij")
    X0 = np.column_stack([xc[hit] + START_GAP, Y[hit], T[hit]])
    pusher = Pusher(polygons=tuple(hand_polygons), name=f"hand_{spec.kind}")
    s_star = np.full((len(cases), *xc.shape), np.inf)
    outcome = np.full((len(cases), *xc.shape), MISSED, dtype=np.int8)
    env = np.zeros((len(cases), *xc.shape, 3))
    for pressure in sorted({m[0] for m in models}):  # one batch per pressure
        idx = [k for k, m in enumerate(models) if m[0] == pressure]
        mus = np.repeat([models[k][3] for k in idx], len(X0))
        calibrated = models[idx[0]][2] is not None
        cs = np.repeat([models[k][2] for k in idx], len(X0)) if calibrated else None
        centres = np.repeat([models[k][1] for k in idx], len(X0), axis=0) if calibrated else None
        s, o, e = simulate_captures(footprint, pusher, np.tile(X0, (len(idx), 1)), mus, pressure, criterion,
                                    spec, R, period == 0, c=cs, centre=centres)
        for n, k in enumerate(idx):
            part = slice(n * len(X0), (n + 1) * len(X0))
            s_star[k][hit], outcome[k][hit], env[k][hit] = s[part], o[part], e[part]
    worst = np.argmax(np.where(np.isfinite(s_star), s_star, 1e9), axis=0)
    out = np.take_along_axis(outcome, worst[None], axis=0)[0]
    envelope = np.stack([env[..., 0].min(0), env[..., 1].max(0), env[..., 2].max(0)], -1)
    region = CaptureRegion(spec, y, theta, period, xc, s_star.max(axis=0), out, cases, envelope)
    if spec.calibration is not None:
        region.case_c = np.array([m[2] for m in models])
        region.case_centre = np.array([m[1] for m in models])
    region.build_s = time.perf_counter() - start
    return region


def _grasp_criterion(zone: GraspZone, otype: ObjectType):
    com = otype.center_of_mass[:2]

    def ok(rel: np.ndarray, n_contacts: np.ndarray) -> np.ndarray:
        return zone.grasped(rel, com)
    return ok


def _sweep_criterion(hand_polygons, otype: ObjectType):
    com = otype.center_of_mass[:2]
    ys = np.vstack(hand_polygons)[:, 1]
    lo, hi = ys.min(), ys.max()

    def ok(rel: np.ndarray, n_contacts: np.ndarray) -> np.ndarray:
        p = se2.transform_points(rel, np.asarray(com)[None, :2])[..., 0, :]
        touching = np.concatenate([n_contacts[:, :1], n_contacts], axis=1) > 0
        return touching & (p[..., 1] >= lo) & (p[..., 1] <= hi)
    return ok


def simulate_captures(footprint, pusher, X0: np.ndarray, mu: np.ndarray, pressure: str, criterion,
                      spec: RegionSpec, R: float, round_object: bool, c: np.ndarray | None = None,
                      centre: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Push every pose X0 (M, 3) (in h, hand starting at the origin) up to spec.d_max.

    ``c`` (M,): per-sample limit-surface c overriding ``pressure``'s; ``centre`` (2,) or
    per sample (M, 2): the centre of friction in O (default: ``pressure``'s). Returns s_star (M,) (push
    distance after which ``criterion`` holds to the end; inf if it does not hold at the
    end), outcome codes (M,), and the envelope (M, 3): smallest and largest y and largest
    x of O relative to the hand.
    """
    M = len(X0)

    def per_sample(value, rows):  # a per-sample centre follows the active samples
        return value[rows] if value is not None and np.ndim(value) == 2 else value

    s_star = np.full(M, np.inf)
    outcome = np.full(M, UNSETTLED, dtype=np.int8)
    since = np.full(M, np.nan)  # push distance since which the criterion has held
    X = np.asarray(X0, dtype=float).copy()
    env = np.column_stack([X[:, 1], X[:, 1], X[:, 0]])
    active = np.arange(M)
    hv = pusher.vertices
    y_lo, y_hi, x_lo = hv[:, 1].min(), hv[:, 1].max(), hv[:, 0].min()
    s = 0.0
    while active.size and s < spec.d_max - 1e-12:
        L = min(spec.chunk, spec.d_max - s)
        path = straight_path(np.array([s, 0.0, 0.0]), L, spec.step)
        r = simulate_push(footprint, pusher, path, X[active], mu_c=mu[active], pressure=pressure,
                          c=None if c is None else c[active], centre=per_sample(centre, active),
                          max_step=spec.step)
        rel = r.poses.copy()
        rel[..., 0] -= path[None, :, 0]
        ok = criterion(rel, r.n_contacts)
        e = env[active]
        env[active] = np.column_stack([np.minimum(e[:, 0], rel[..., 1].min(1)),
                                       np.maximum(e[:, 1], rel[..., 1].max(1)),
                                       np.maximum(e[:, 2], rel[..., 0].max(1))])
        # the last step where the criterion failed, within this chunk
        bad_any = (~ok).any(axis=1)
        last_bad = ok.shape[1] - 1 - np.argmax((~ok)[:, ::-1], axis=1)
        sa = since[active]
        sa = np.where(bad_any, np.where(last_bad + 1 < ok.shape[1],
                                        path[np.minimum(last_bad + 1, len(path) - 1), 0], np.nan),
                      np.where(np.isnan(sa), s, sa))
        since[active] = sa
        X[active] = r.final_poses
        d = rel[:, -1] - rel[:, 0]
        moved = np.hypot(d[:, 0], d[:, 1]) + (0.0 if round_object else np.abs(d[:, 2]) * R)
        settled = moved < 1e-3
        touched = r.n_contacts.any(axis=1)
        end = rel[:, -1]
        lost = ~touched & ((end[:, 1] - R > y_hi) | (end[:, 1] + R < y_lo) | (end[:, 0] + R < x_lo))
        jam = r.jammed
        code = np.full(active.size, -1)
        code[lost] = SLID_OFF
        code[settled & touched & ~ok[:, -1]] = STUCK
        code[settled & ok[:, -1]] = CAPTURED
        code[jam] = JAMMED
        done = code >= 0
        cap = code == CAPTURED
        s_star[active[cap]] = since[active[cap]]
        outcome[active[done]] = code[done]
        active = active[~done]
        s += L
    # still moving at D_max: captured if the criterion holds now
    end_ok = ~np.isnan(since[active])
    s_star[active[end_ok]] = since[active[end_ok]]
    outcome[active[end_ok]] = CAPTURED
    return s_star, outcome, env


def grasp_region_spec(obj: str | ObjectType, preshape: Preshape, push_height: float = PUSH_HEIGHT,
                      d_max: float = D_MAX) -> RegionSpec:
    """The spec of the capture region the grasp planners use for an object at a preshape (and so
    the one ``plot capture`` and ``validate capture`` show): the object's height band at the push
    height, the default grid, appendix A's single parameter case for round objects; the
    calibrated intervals' corners for a calibrated object (``obj``: a type name, or a type, e.g.
    a scenario object's, whose ``calibration`` may differ from the catalogue's)."""
    otype = object_type(obj) if isinstance(obj, str) else obj
    band = (-push_height, otype.height - push_height)
    params = "appendix_a" if theta_period(otype) == 0.0 else "grid"
    return RegionSpec(otype.name, preshape.spread, preshape.proximal, band, d_max=d_max, params=params,
                      calibration=otype.calibrated())


def region_for(obj: str | ObjectType, proximal: float = DEFAULT_PROXIMAL, d_max: float = D_MAX,
               push_height: float = PUSH_HEIGHT) -> CaptureRegion:
    """The capture region the planners use for an object at the preshape (0, ``proximal``)."""
    return capture_region(grasp_region_spec(obj, Preshape(0.0, proximal), push_height, d_max))


def push_needed(region: CaptureRegion, X_hO: np.ndarray, step: float = 0.005) -> float:
    """The shortest push that captures every pose of the set X_hO (N, 3) in h, over where along
    the push direction the hand starts (the set moved along x in ``step``s; inf if no start
    captures them all): what a planner facing that pose uncertainty has to push."""
    X = np.asarray(X_hO, dtype=float).reshape(-1, 3)
    best = math.inf
    for dx in np.arange(0.0, region.d_max + 0.3, step):
        d = region.min_push_distance(X + np.array([dx, 0.0, 0.0]))
        if np.isfinite(d).all():
            best = min(best, float(d.max()))
    return best


def region_area(region: CaptureRegion, distance: float) -> float:
    """Area (m^2) of the region's (x, y) slice for a push of ``distance``, averaged over its
    thetas: how much initial position uncertainty one push of that length captures."""
    areas = []
    for j in range(len(region.theta)):
        _, lo, hi = region_outline(region, distance, j)
        areas.append(float(np.sum(hi - lo)) * region.spec.dy)
    return float(np.mean(areas))


def region_outline(region, distance: float, theta_index: int = 0):
    """(y, x_lo, x_hi) columns of the region's slice at theta for a push of ``distance``."""

    xc = region.x_contact[:, theta_index]
    ss = region.s_star[:, theta_index]
    hi = xc + START_GAP - PUSH_MARGIN + distance - ss
    # where the criterion holds from first contact on, coming close enough grasps too
    hi = np.where(ss == 0, np.maximum(hi, region.x_zone[:, theta_index] - STATIC_MARGIN + distance), hi)
    ok = np.isfinite(xc) & (hi >= xc)
    return region.y[ok], xc[ok], hi[ok]
