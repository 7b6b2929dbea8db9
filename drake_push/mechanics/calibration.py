"""Calibration of the push model from a few real probe pushes of one object on one surface.

A push is what the MIT MCube records hold (``validation/mcube.py``): the
measured object pose before and after (``init_pose``, ``final_pose``), the
probe centre's start and end (``tip_start``, ``tip_end``, a straight path),
the probe radius and optionally the pusher friction ``mu`` the experiment
assumed. :func:`calibrate` identifies the quasi-static model's physical
parameters from such pushes:

* the centre of friction C (the pressure distribution's centroid) as an offset
  from the outline's area centroid, 2 parameters, kept inside a box inscribed in
  the outline (so C is always inside it);
* the spread of the pressure, as the ellipsoidal limit surface's
  c = m_max / f_max (between :data:`C_MIN_RATIO` times the uniform pressure's c
  and the largest distance from the centroid to the outline, where a pressure
  concentrated on the farthest points would put it);
* the pusher-object friction mu_c (in [:data:`MU_BOUNDS`], > 0).

The fit is a robust nonlinear least squares (``scipy.optimize.least_squares``,
soft-L1 loss by default) on the final-pose errors of the batched simulator
(:func:`predict_pushes`, which ``drake-push validate mcube`` also uses): per
push, the position error (x, y) and the orientation error times the outline's
radius of gyration, all in millimetres, so that a degree of rotation counts as
the displacement it gives a typical point of the object. A bootstrap over the
pushes (resampled with replacement, seeded, each refit warm-started from the
full fit) gives each parameter's percentile interval.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml
from scipy.optimize import least_squares
from shapely.geometry import LineString, Point

from drake_push.core import se2
from drake_push.core.calibrated import MU_RANGE
from drake_push.core.errors import InputError
from drake_push.core.footprint import Footprint
from drake_push.core.paths import write_text_atomically
from drake_push.mechanics.exact_probe import probe_push_exact
from drake_push.mechanics.limit_surface import limit_surface
from drake_push.mechanics.pusher import Pusher
from drake_push.mechanics.simulate import simulate_push

#: Path resolution of the simulated probe pushes, m (MCube: a quarter of it changes the
#: mean errors by under 0.005 mm and 0.002 deg).
STEP = 1e-3
#: Fewest pushes :func:`calibrate` accepts (4 parameters; fewer leaves them undetermined).
MIN_PUSHES = 5
#: Bounds of the calibrated pusher-object friction (the range a calibration file is checked against).
MU_BOUNDS = MU_RANGE
#: Smallest calibrated c, as a fraction of the uniform pressure's c.
C_MIN_RATIO = 0.2
#: The centre of friction stays inside this fraction of the largest centred box
#: inscribed in the outline.
CENTRE_BOX_FRACTION = 0.9
#: Default mu_c where the pushes give none.
DEFAULT_MU = 0.25
#: Parameters reported by :meth:`Calibration.params`, in this order.
PARAM_NAMES = ("centre_x_mm", "centre_y_mm", "c_mm", "c_ratio", "mu_c")
#: A push whose tip path passes farther than this beyond the probe radius from the
#: outline (at the initial pose) never touches the object.
TOUCH_TOLERANCE = 0.005


@dataclass(frozen=True)
class Pushes:
    """Probe pushes of one object on one surface (world frame, metres, radians).

    init_pose, final_pose: (n, 3) object poses X_WO; tip_start, tip_end: (n, 2)
    probe centre; radius: probe radius (m); mu: the pusher friction the data
    assume (None: unknown).
    """

    init_pose: np.ndarray
    final_pose: np.ndarray
    tip_start: np.ndarray
    tip_end: np.ndarray
    radius: float
    mu: float | None = None

    def __post_init__(self) -> None:
        for name, width in (("init_pose", 3), ("final_pose", 3), ("tip_start", 2), ("tip_end", 2)):
            a = np.asarray(getattr(self, name), dtype=float)
            if a.ndim != 2 or a.shape[1] != width:
                raise InputError(f"{name} must be (n, {width}), got shape {a.shape}")
            object.__setattr__(self, name, a)
        n = len(self.init_pose)
        if any(len(getattr(self, k)) != n for k in ("final_pose", "tip_start", "tip_end")):
            raise InputError("init_pose, final_pose, tip_start and tip_end need one row per push")

    def __len__(self) -> int:
        return len(self.init_pose)

    def subset(self, rows: np.ndarray) -> Pushes:
        rows = np.asarray(rows)
        return Pushes(self.init_pose[rows], self.final_pose[rows], self.tip_start[rows],
                      self.tip_end[rows], self.radius, self.mu)


def check_pushes(footprint: Footprint, pushes: Pushes, min_pushes: int = MIN_PUSHES) -> None:
    """Raise InputError (one line) for pushes that cannot be calibrated on: too few,
    NaN, lengths or angles in other units than metres and radians, a probe path that
    never reaches the object's outline."""
    n = len(pushes)
    if n < min_pushes:
        raise InputError(f"{n} pushes: calibration needs at least {min_pushes}")
    for name in ("init_pose", "final_pose", "tip_start", "tip_end"):
        a = getattr(pushes, name)
        bad = ~np.isfinite(a).all(axis=1)
        if bad.any():
            raise InputError(f"{name} of push {int(np.flatnonzero(bad)[0])} is NaN or infinite")
    if not (math.isfinite(pushes.radius) and 0 < pushes.radius < 0.5):
        raise InputError(f"probe radius must be in (0, 0.5) m, got {pushes.radius}")
    if pushes.mu is not None and not (math.isfinite(pushes.mu) and pushes.mu > 0):
        raise InputError(f"mu must be positive, got {pushes.mu}")
    for name in ("init_pose", "final_pose"):
        th = getattr(pushes, name)[:, 2]
        if (np.abs(th) > 2 * np.pi + 1e-6).any():
            i = int(np.flatnonzero(np.abs(th) > 2 * np.pi + 1e-6)[0])
            raise InputError(f"{name} angle of push {i} is {th[i]:g}: angles must be in radians")
    travel = np.hypot(*(pushes.tip_end - pushes.tip_start).T)
    R = footprint.bounding_radius
    if (travel <= 0).any():
        raise InputError(f"push {int(np.flatnonzero(travel <= 0)[0])}: the tip does not move")
    # In the initial object frame: where the probe path is relative to the outline.
    reach = R + pushes.radius
    outline = footprint.polygon
    for i in range(n):
        X = pushes.init_pose[i]
        a = se2.transform_points(se2.inverse(X), pushes.tip_start[i][None])[0]
        b = se2.transform_points(se2.inverse(X), pushes.tip_end[i][None])[0]
        if np.hypot(*a) > 20 * reach and np.hypot(*b) > 20 * reach:
            raise InputError(
                f"push {i}: the tip starts {np.hypot(*a):g} from an object of radius {R:g} m; "
                "are lengths in metres (object outline, poses and tips in one unit)?")
        gap = LineString([a, b]).distance(outline) if np.any(a != b) else Point(a).distance(outline)
        if gap > pushes.radius + TOUCH_TOLERANCE:
            raise InputError(f"push {i}: the tip path passes {1000 * (gap - pushes.radius):.1f} mm "
                             "from the object's outline and never touches it")


def predict_pushes(footprint: Footprint, pushes: Pushes, *, mu_c: float, c: float | None = None,
                   centre: np.ndarray | None = None, limit_surface: str = "ellipsoid",
                   step: float = STEP) -> np.ndarray:
    """Predicted final object poses (n, 3) of every push.

    Each push is expressed in its own push frame P (origin at tip_start, +x along
    the tip motion), so that all share one straight probe path and one batched
    simulation; each final pose is read at its own tip travel. ``c`` and ``centre``
    (the centre of friction in O) default to the uniform pressure's; the exact limit
    surface (``limit_surface="exact"``) takes neither.
    """
    d = pushes.tip_end - pushes.tip_start
    L = np.hypot(d[:, 0], d[:, 1])
    th = np.arctan2(d[:, 1], d[:, 0])
    X_WP = np.column_stack([pushes.tip_start, th])
    # X_PO = X_WP^-1 X_WO, its angle left unwrapped as measured minus th.
    X_PO = np.column_stack([se2.rotate(-th, pushes.init_pose[:, :2] - pushes.tip_start),
                            pushes.init_pose[:, 2] - th])
    n_steps = max(1, int(np.ceil(L.max() / step)))
    path = np.column_stack([np.arange(n_steps + 1) * step, np.zeros(n_steps + 1),
                            np.zeros(n_steps + 1)])
    if limit_surface == "exact":
        if c is not None or centre is not None:
            raise InputError("the exact limit surface takes the uniform pressure; no c or centre")
        poses = probe_push_exact(footprint, pushes.radius, path[:, :2], X_PO, mu_c=mu_c)
    else:
        poses = simulate_push(footprint, Pusher.probe(pushes.radius), path, X_PO, mu_c=mu_c, c=c,
                              centre=centre, pressure="uniform", max_step=step).poses
    # Pose at each push's own travel, linearly between the two bracketing steps.
    u = L / step
    i0 = np.minimum(np.floor(u).astype(int), n_steps - 1)
    w = (u - i0)[:, None]
    rows = np.arange(len(L))
    P = (1 - w) * poses[rows, i0] + w * poses[rows, i0 + 1]
    return se2.compose_unwrapped(X_WP, P)  # X_WO


def pose_errors(pred: np.ndarray, truth: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Final position errors (mm) and orientation errors (deg, modulo 2 pi), (n,) each."""
    pos = 1000.0 * np.hypot(*(pred[:, :2] - truth[:, :2]).T)
    ori = np.degrees(np.abs(se2.wrap(pred[:, 2] - truth[:, 2])))
    return pos, ori


@dataclass(frozen=True)
class _Space:
    """The map between physical parameters and the optimiser's scaled vector
    z = (ox / hx, oy / hy, ln(c / c0), ln(mu_c))."""

    centroid: np.ndarray
    half_box: np.ndarray  # (2,) half sides of the centred box C stays in
    c0: float
    c_max: float
    gyration: float

    @classmethod
    def of(cls, footprint: Footprint) -> _Space:
        centroid = np.asarray(footprint.centroid, dtype=float)
        c0 = limit_surface(footprint, "uniform").c
        p, w = footprint.area_quadrature(2000)
        gyration = float(np.sqrt(w @ np.sum((p - centroid) ** 2, axis=1) / w.sum()))
        ring = np.vstack(footprint.rings())
        c_max = float(np.hypot(*(ring - centroid).T).max())
        return cls(centroid, _inscribed_half_box(footprint, centroid) * CENTRE_BOX_FRACTION,
                   c0, c_max, gyration)

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        lo = np.array([-1.0, -1.0, math.log(C_MIN_RATIO), math.log(MU_BOUNDS[0])])
        hi = np.array([1.0, 1.0, math.log(self.c_max / self.c0), math.log(MU_BOUNDS[1])])
        return lo, hi

    def physical(self, z: np.ndarray) -> tuple[np.ndarray, float, float]:
        """(centre in O, c, mu_c) of z."""
        return (self.centroid + self.half_box * z[:2], self.c0 * math.exp(z[2]),
                math.exp(z[3]))

    def scaled(self, offset: np.ndarray, c: float, mu: float) -> np.ndarray:
        return np.array([offset[0] / self.half_box[0], offset[1] / self.half_box[1],
                         math.log(c / self.c0), math.log(mu)])


def _inscribed_half_box(footprint: Footprint, centroid: np.ndarray) -> np.ndarray:
    """Half sides of the largest box with the bounding box's proportions, centred at
    the centroid, inside the outline (bisection on its scale)."""
    ring = np.vstack(footprint.rings())
    half = np.maximum(np.abs(ring - centroid).max(axis=0), 1e-9)
    corners = np.array([[1, 1], [-1, 1], [-1, -1], [1, -1]], dtype=float)
    edges = np.linspace(0, 1, 9)[:-1, None]
    lo, hi = 0.0, 1.0
    for _ in range(30):
        s = 0.5 * (lo + hi)
        box = centroid + s * half * corners
        pts = np.vstack([box[k] + edges * (box[(k + 1) % 4] - box[k]) for k in range(4)])
        lo, hi = (s, hi) if np.asarray(footprint.contains(pts)).all() else (lo, s)
    return lo * half


@dataclass
class Calibration:
    """The calibrated parameters of one object on one surface.

    centre: centre of friction C in the object frame (m); offset: C minus the
    outline's centroid (m); c: limit surface m_max / f_max (m); c_uniform: the
    uniform pressure's c; mu_c: pusher-object friction. intervals: parameter
    name (:data:`PARAM_NAMES`) -> (low, high), the bootstrap's central
    ``level`` percentile interval. n_pushes, bootstrap (replicates), seconds,
    train errors (mean mm / deg) before (uniform pressure, the given or default
    mu) and after.
    """

    centre: np.ndarray
    offset: np.ndarray
    c: float
    c_uniform: float
    mu_c: float
    intervals: dict[str, tuple[float, float]] = field(default_factory=dict)
    level: float = 0.95
    n_pushes: int = 0
    bootstrap: int = 0
    seconds: float = 0.0
    train_errors: dict[str, float] = field(default_factory=dict)

    def values(self) -> dict[str, float]:
        """Each parameter of :data:`PARAM_NAMES` (mm for lengths)."""
        return {"centre_x_mm": 1000 * float(self.offset[0]),
                "centre_y_mm": 1000 * float(self.offset[1]), "c_mm": 1000 * self.c,
                "c_ratio": self.c / self.c_uniform, "mu_c": self.mu_c}

    def params(self) -> list[dict]:
        """One dict per parameter: name, value, low, high (the interval)."""
        out = []
        for name, v in self.values().items():
            lo, hi = self.intervals.get(name, (math.nan, math.nan))
            out.append({"name": name, "value": v, "low": lo, "high": hi})
        return out

    def model(self) -> dict:
        """The keyword arguments of :func:`predict_pushes` (and ``simulate_push``)."""
        return {"mu_c": self.mu_c, "c": self.c, "centre": self.centre}

    def to_dict(self) -> dict:
        """A plain (YAML / JSON-ready) description; centre_* are offsets from the
        outline's area centroid, in the object frame."""
        values = self.values()
        return {"parameters": {k: round(v, 6) for k, v in values.items()},
                "intervals": {k: [round(float(a), 6), round(float(b), 6)]
                              for k, (a, b) in self.intervals.items()},
                "interval_level": self.level, "centre_m": [float(x) for x in self.centre],
                "c_m": float(self.c), "c_uniform_m": float(self.c_uniform),
                "n_pushes": self.n_pushes, "bootstrap": self.bootstrap,
                "train_errors": {k: round(float(v), 4) for k, v in self.train_errors.items()}}


def _calibration(space: _Space, z: np.ndarray) -> Calibration:
    centre, c, mu = space.physical(z)
    return Calibration(centre=centre, offset=centre - space.centroid, c=c, c_uniform=space.c0,
                       mu_c=mu)


def _fit(footprint: Footprint, pushes: Pushes, space: _Space, z0: np.ndarray, loss: str,
         f_scale: float, max_nfev: int, fit_mu: bool) -> np.ndarray:
    lo, hi = space.bounds()
    free = np.array([True, True, True, fit_mu])
    z_fixed = z0.copy()

    def residuals(zf: np.ndarray) -> np.ndarray:
        z = z_fixed.copy()
        z[free] = zf
        centre, c, mu = space.physical(z)
        pred = predict_pushes(footprint, pushes, mu_c=mu, c=c, centre=centre)
        d = pred - pushes.final_pose
        return 1000.0 * np.concatenate([d[:, 0], d[:, 1],
                                        space.gyration * se2.wrap(d[:, 2])])

    start = np.clip(z0[free], lo[free] + 1e-9, hi[free] - 1e-9)
    sol = least_squares(residuals, start, bounds=(lo[free], hi[free]), loss=loss,
                        f_scale=f_scale, diff_step=1e-2, x_scale=1.0, max_nfev=max_nfev,
                        xtol=1e-4, ftol=1e-4)
    z = z_fixed.copy()
    z[free] = sol.x
    return z


def calibrate(footprint: Footprint, pushes: Pushes, *, bootstrap: int = 20, seed: int = 0,
              loss: str = "soft_l1", f_scale: float = 1.0, fit_mu: bool = True,
              level: float = 0.95, max_nfev: int = 60, check: bool = True) -> Calibration:
    """Fit centre of friction, c and mu_c to ``pushes`` (see the module docstring).

    bootstrap: replicates for the intervals (0: none); seed: their resampling;
    loss, f_scale: ``least_squares``' robust loss and its scale (mm); fit_mu:
    False keeps ``pushes.mu`` (or :data:`DEFAULT_MU`); max_nfev: simulator
    calls per fit (replicates get half).
    """
    t0 = time.perf_counter()
    if check:
        check_pushes(footprint, pushes)
    if loss not in ("linear", "soft_l1", "huber", "cauchy", "arctan"):
        raise InputError(f"unknown loss {loss!r}")
    space = _Space.of(footprint)
    mu0 = pushes.mu if pushes.mu is not None else DEFAULT_MU
    z0 = space.scaled(np.zeros(2), space.c0, float(np.clip(mu0, *MU_BOUNDS)))
    z = _fit(footprint, pushes, space, z0, loss, f_scale, max_nfev, fit_mu)
    zs = []
    rng = np.random.default_rng(seed)
    for _ in range(bootstrap):
        rows = rng.integers(0, len(pushes), len(pushes))
        zs.append(_fit(footprint, pushes.subset(rows), space, z, loss, f_scale,
                       max(10, max_nfev // 2), fit_mu))
    cal = _calibration(space, z)
    cal.level, cal.n_pushes, cal.bootstrap = level, len(pushes), bootstrap
    if zs:
        reps = [_calibration(space, zb).values() for zb in zs]
        q = 50 * (1 - level), 50 * (1 + level)
        for name in PARAM_NAMES:
            v = np.array([r[name] for r in reps])
            cal.intervals[name] = (float(np.percentile(v, q[0])), float(np.percentile(v, q[1])))
    before = pose_errors(predict_pushes(footprint, pushes, mu_c=mu0), pushes.final_pose)
    after = pose_errors(predict_pushes(footprint, pushes, **cal.model()), pushes.final_pose)
    cal.train_errors = {"pos_err_mm_default": float(before[0].mean()),
                        "ori_err_deg_default": float(before[1].mean()),
                        "pos_err_mm": float(after[0].mean()), "ori_err_deg": float(after[1].mean())}
    cal.seconds = time.perf_counter() - t0
    return cal


#: CSV columns of a push file (one row per push; metres, radians), in this order; ``radius``
#: and ``mu`` may be omitted (then given on the command line / unknown).
CSV_COLUMNS = ("init_x", "init_y", "init_theta", "final_x", "final_y", "final_theta",
               "tip_start_x", "tip_start_y", "tip_end_x", "tip_end_y", "radius", "mu")
_REQUIRED = CSV_COLUMNS[:10]


def load_pushes(path: str | Path, radius: float | None = None) -> Pushes:
    """Read a push file (see ``docs/calibration.md``).

    NPZ: arrays ``init_pose`` (n, 3), ``final_pose`` (n, 3), ``tip_start`` (n, 2),
    ``tip_end`` (n, 2), optional scalars ``radius`` (probe radius) and ``mu``.
    CSV: a header row naming at least the first ten :data:`CSV_COLUMNS`, then one row
    per push; optional ``radius`` and ``mu`` columns must hold one value for all rows.
    ``radius`` overrides the file's probe radius. Lengths in metres, angles in radians.
    """
    p = Path(path)
    if not p.is_file():
        raise InputError(f"{p}: no such file")
    file_radius = file_mu = None
    if p.suffix.lower() == ".npz":
        try:
            data = np.load(p)
        except (OSError, ValueError) as exc:
            raise InputError(f"{p}: not a readable NPZ file ({exc})") from exc
        missing = [k for k in ("init_pose", "final_pose", "tip_start", "tip_end") if k not in data]
        if missing:
            raise InputError(f"{p}: missing arrays {', '.join(missing)}")
        arrays = {k: np.asarray(data[k], dtype=float)
                  for k in ("init_pose", "final_pose", "tip_start", "tip_end")}
        file_radius = _one_value(p, data, "radius")
        file_mu = _one_value(p, data, "mu")
    elif p.suffix.lower() == ".csv":
        lines = [ln for ln in p.read_text().splitlines() if ln.strip() and not ln.startswith("#")]
        if not lines:
            raise InputError(f"{p}: empty")
        header = [h.strip() for h in lines[0].split(",")]
        missing = [c for c in _REQUIRED if c not in header]
        if missing:
            raise InputError(f"{p}: header lacks columns {', '.join(missing)} "
                             f"(expected {', '.join(CSV_COLUMNS)})")
        try:
            table = np.array([[float(v) for v in ln.split(",")] for ln in lines[1:]], dtype=float)
        except ValueError as exc:
            raise InputError(f"{p}: a value is not a number ({exc})") from exc
        if table.ndim != 2 or table.shape[1] != len(header):
            raise InputError(f"{p}: every row needs {len(header)} values")
        col = {h: table[:, i] for i, h in enumerate(header)}
        arrays = {"init_pose": np.column_stack([col["init_x"], col["init_y"], col["init_theta"]]),
                  "final_pose": np.column_stack([col["final_x"], col["final_y"],
                                                 col["final_theta"]]),
                  "tip_start": np.column_stack([col["tip_start_x"], col["tip_start_y"]]),
                  "tip_end": np.column_stack([col["tip_end_x"], col["tip_end_y"]])}
        file_radius = _one_value(p, col, "radius")
        file_mu = _one_value(p, col, "mu")
    else:
        raise InputError(f"{p}: push files are .npz or .csv")
    r = radius if radius is not None else file_radius
    if r is None:
        raise InputError(f"{p}: no probe radius in the file; give --radius")
    return Pushes(arrays["init_pose"], arrays["final_pose"], arrays["tip_start"],
                  arrays["tip_end"], float(r), file_mu)


def _one_value(path: Path, data, key: str) -> float | None:
    if key not in data:
        return None
    v = np.asarray(data[key], dtype=float).reshape(-1)
    if v.size == 0:
        return None
    if not np.isfinite(v).all():
        raise InputError(f"{path}: {key} is NaN or infinite")
    if np.ptp(v) > 1e-12 * max(1.0, float(np.abs(v).max())):
        raise InputError(f"{path}: {key} differs between pushes; one object and probe per file")
    return float(v[0])


def save_pushes_csv(path: str | Path, pushes: Pushes) -> None:
    """Write ``pushes`` in the CSV push format (with radius and mu columns where known)."""
    cols = [pushes.init_pose, pushes.final_pose, pushes.tip_start, pushes.tip_end,
            np.full((len(pushes), 1), pushes.radius)]
    names = list(CSV_COLUMNS[:11])
    if pushes.mu is not None:
        cols.append(np.full((len(pushes), 1), pushes.mu))
        names.append("mu")
    table = np.hstack(cols)
    rows = [",".join(names)] + [",".join(f"{v:.9g}" for v in row) for row in table]
    Path(path).write_text("\n".join(rows) + "\n")


def calibration_document(cal: Calibration, object_name: str, source: str) -> dict:
    """What ``drake-push calibrate pushes`` writes (YAML): the object type, the push
    file, the model, the parameters and their intervals (:meth:`Calibration.to_dict`)."""
    return {"object": object_name, "source": source, "model": "ellipsoidal limit surface",
            "units": "lengths in mm unless *_m (m); centre_* relative to the outline's area "
                     "centroid in the object frame", **cal.to_dict()}


def save_calibration(path: str | Path, document: dict) -> Path:
    """Write ``document`` as YAML, atomically (nothing but a regular file is replaced); the path."""
    return write_text_atomically(path, yaml.safe_dump(document, sort_keys=False))


def load_calibration(path: str | Path) -> Calibration:
    """A calibration written by :func:`save_calibration`."""
    p = Path(path)
    try:
        doc = yaml.safe_load(p.read_text())
        centre = np.asarray(doc["centre_m"], dtype=float)
        par = doc["parameters"]
        c_uniform = float(doc["c_uniform_m"])
        cal = Calibration(centre=centre,
                          offset=np.array([par["centre_x_mm"], par["centre_y_mm"]]) / 1000.0,
                          c=float(doc["c_m"]), c_uniform=c_uniform, mu_c=float(par["mu_c"]),
                          intervals={k: (float(a), float(b)) for k, (a, b)
                                     in doc.get("intervals", {}).items()},
                          level=float(doc.get("interval_level", 0.95)),
                          n_pushes=int(doc.get("n_pushes", 0)),
                          bootstrap=int(doc.get("bootstrap", 0)))
    except (OSError, yaml.YAMLError, KeyError, TypeError, ValueError) as exc:
        raise InputError(f"{p}: not a calibration file ({exc})") from exc
    if centre.shape != (2,) or not (cal.c > 0 and cal.mu_c > 0):
        raise InputError(f"{p}: calibration parameters out of range")
    return cal


def synthetic_pushes(footprint: Footprint, n: int, *, offset=(0.0, 0.0), c_ratio: float = 1.0,
                     mu_c: float = 0.25, radius: float = 0.00475, travel: float = 0.05,
                     noise_mm: float = 0.0, noise_deg: float = 0.0, seed: int = 0) -> Pushes:
    """``n`` probe pushes of ``footprint`` simulated by our own model with the given centre
    offset (m), c (as a ratio to the uniform pressure's) and mu_c, plus Gaussian noise on
    the final poses: MCube-like pushes (start 0.5 mm off the outline, along the inward
    normal turned by up to 60 deg) for tests and examples."""
    rng = np.random.default_rng(seed)
    ring = np.vstack(footprint.rings()[:1])
    a, b = ring, np.roll(ring, -1, axis=0)
    edge = b - a
    length = np.hypot(*edge.T)
    k = rng.choice(len(a), size=n, p=length / length.sum())
    p = a[k] + rng.uniform(0, 1, (n, 1)) * edge[k]
    normal = np.column_stack([edge[k, 1], -edge[k, 0]]) / length[k, None]
    centroid = np.asarray(footprint.centroid, dtype=float)
    flip = np.einsum("ij,ij->i", normal, p - centroid) < 0
    normal[flip] *= -1  # outward
    t = rng.uniform(-np.pi / 3, np.pi / 3, n)
    d = se2.rotate(t, -normal)
    init = np.column_stack([rng.uniform(-0.2, 0.2, (n, 2)), rng.uniform(-np.pi, np.pi, n)])
    start_O = p + (radius + 5e-4) * normal
    start = se2.transform_points(init, start_O[:, None, :])[:, 0]
    end = start + travel * se2.rotate(init[:, 2], d)
    pushes = Pushes(init, init.copy(), start, end, radius, mu_c)
    c0 = limit_surface(footprint, "uniform").c
    final = predict_pushes(footprint, pushes, mu_c=mu_c, c=c0 * c_ratio,
                           centre=centroid + np.asarray(offset, dtype=float))
    final[:, :2] += rng.normal(0, noise_mm / 1000.0, (n, 2))
    final[:, 2] = se2.wrap(final[:, 2] + rng.normal(0, np.radians(noise_deg), n))
    return Pushes(init, final, start, end, radius, mu_c)
