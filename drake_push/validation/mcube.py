"""Validation against real probe pushes of the MIT MCube pushing dataset.

Reads a directory in the layout of ``shared/data/mcube_push`` (``shapes.json``
plus ``records/*.npz``), simulates every record with our quasi-static model
(uniform pressure over the footprint, round probe of the dataset's radius,
straight tip path from ``tip_start`` to ``tip_end``, the record's mu; nothing
fitted to the records) and compares final poses with the measured ones and
with Zhou's fitted quadratic and poly4 predictions. ``limit_surface="exact"``
replaces the model's ellipsoidal limit surface by the exact one of the same
uniform pressure (``exact_probe``), to separate the ellipsoid's error from
the rest of the model's.

:func:`cross_validate` (``validate mcube --calibrate FRACTION``) instead
calibrates the model (``mechanics.calibration``) on a seeded random FRACTION
of each group's records and reports errors, ours and Zhou's, on the other
records only.
"""

from __future__ import annotations

import stat
import time
import zipfile
import zlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from drake_push.core import se2
from drake_push.core.errors import InputError
from drake_push.core.footprint import Ellipse, Footprint, Polygon
from drake_push.core.inputs import as_finite_float, check_range, excerpt, loads_json_strict, read_text
from drake_push.mechanics.calibration import MIN_PUSHES, STEP, Pushes, calibrate, predict_pushes
from drake_push.mechanics.pusher import Pusher
from drake_push.viz.calibration_plot import plot_curve

ERROR_KEYS = ("pos_err_mm", "ori_err_deg", "zhou_quadratic_pos_err_mm",
              "zhou_quadratic_ori_err_deg", "zhou_poly4_pos_err_mm", "zhou_poly4_ori_err_deg")


def footprint_from_shape(shape: dict) -> Footprint:
    """An MCube ``shapes.json`` entry as a footprint in its object frame."""
    kind = shape.get("kind")
    if kind == "ellipse":
        a, b = shape["semi_axes"]
        return Ellipse(a, b)
    if kind == "polygon":
        return Polygon(np.asarray(shape["vertices"], dtype=float))
    raise InputError(f"shapes.json: shape {shape.get('id')!r} has unknown kind {kind!r}")


@dataclass
class Group:
    """The records of one (surface, shape, speed) file."""

    surface: str
    shape: str
    speed_mm_s: int
    init_pose: np.ndarray
    final_pose: np.ndarray
    tip_start: np.ndarray
    tip_end: np.ndarray
    zhou_quadratic: np.ndarray
    zhou_poly4: np.ndarray
    mu: float


#: The arrays of a record file: name -> (shape with "n" for the record count, dtype kinds).
RECORD_ARRAYS: dict[str, tuple[tuple, str]] = {
    "init_pose": (("n", 3), "fiu"), "final_pose": (("n", 3), "fiu"),
    "tip_start": (("n", 2), "fiu"), "tip_end": (("n", 2), "fiu"),
    "zhou_quadratic_final": (("n", 3), "fiu"), "zhou_poly4_final": (("n", 3), "fiu"),
    "mu_quadratic": ((), "fiu"), "surface": ((), "U"), "shape": ((), "U"), "speed_mm_s": ((), "iu"),
}

#: Largest uncompressed array read from a record file (bytes): the real ones are under 20 kB.
MAX_ARRAY_BYTES = 64 * 1024 * 1024

#: Most records in one group file, and most vertices of one polygon outline.
MAX_RECORDS = 1_000_000
MAX_VERTICES = 10_000


def load(directory: str | Path, limit: int | None = None) -> tuple[dict, list[Group]]:
    """Shapes (id -> entry) and the record groups of ``directory``; ``limit``
    keeps the first records of each group (for quick tests).

    Every file is checked before any simulation: ``shapes.json`` is strict UTF-8 JSON (an object
    with a ``shapes`` list of ellipses and polygons of finite numbers), each ``records/*.npz`` a
    readable npz archive with the arrays of :data:`RECORD_ARRAYS` in those shapes; otherwise an
    InputError naming the file and the problem.
    """
    d = Path(directory)
    shapes_file, records = d / "shapes.json", d / "records"
    if not shapes_file.is_file() or not records.is_dir():
        raise InputError(f"{d}: not an MCube push directory (needs shapes.json and records/)")
    shapes = _load_shapes(shapes_file)
    groups = []
    for f in sorted(records.glob("*.npz")):
        groups.append(_load_group(f, shapes, limit))
    if not groups:
        raise InputError(f"{records}: no *.npz record files")
    _require_finite(groups)
    return shapes, groups


def _shapes_json(shapes_file: Path) -> dict:
    data = loads_json_strict(read_text(shapes_file, "MCube shapes.json"), str(shapes_file))
    if not isinstance(data, dict):
        raise InputError(f"{shapes_file}: expected a JSON object, got {excerpt(data)}")
    return data


def _load_shapes(shapes_file: Path) -> dict:
    data = _shapes_json(shapes_file)
    entries = data.get("shapes")
    if not isinstance(entries, list) or not entries:
        raise InputError(f"{shapes_file}: 'shapes' must be a non-empty list, got {excerpt(entries)}")
    shapes: dict = {}
    for i, entry in enumerate(entries):
        where = f"{shapes_file}: shapes[{i}]"
        if not isinstance(entry, dict):
            raise InputError(f"{where}: expected an object, got {excerpt(entry)}")
        sid = entry.get("id")
        if not isinstance(sid, str) or not sid:
            raise InputError(f"{where}.id: expected a name, got {excerpt(sid)}")
        if sid in shapes:
            raise InputError(f"{where}: duplicate id {excerpt(sid)}")
        kind = entry.get("kind")
        if kind == "ellipse":
            axes = entry.get("semi_axes")
            if not isinstance(axes, list) or len(axes) != 2:
                raise InputError(f"{where}.semi_axes: expected two numbers, got {excerpt(axes)}")
            for j, a in enumerate(axes):
                check_range(a, f"{where}.semi_axes[{j}]", 0, 1, unit="m", lo_open=True)
        elif kind == "polygon":
            verts = entry.get("vertices")
            if not isinstance(verts, list) or not 3 <= len(verts) <= MAX_VERTICES:
                raise InputError(f"{where}.vertices: expected 3 to {MAX_VERTICES} [x, y] pairs, "
                                 f"got {excerpt(verts)}")
            for j, v in enumerate(verts):
                if not isinstance(v, list) or len(v) != 2:
                    raise InputError(f"{where}.vertices[{j}]: expected [x, y], got {excerpt(v)}")
                for c in v:
                    check_range(c, f"{where}.vertices[{j}]", -1, 1, unit="m")
        else:
            raise InputError(f"{where}: shape {excerpt(sid)} has unknown kind {excerpt(kind)}")
        shapes[sid] = entry
    pusher = data.get("pusher", {})
    if not isinstance(pusher, dict):
        raise InputError(f"{shapes_file}: 'pusher' must be an object, got {excerpt(pusher)}")
    if "radius_m" in pusher:
        check_range(pusher["radius_m"], f"{shapes_file}: pusher.radius_m", 0, 0.1, unit="m", lo_open=True)
    return shapes


def _load_group(f: Path, shapes: dict, limit: int | None) -> Group:
    """One record file as a Group, every array checked (InputError naming ``f`` otherwise)."""
    try:
        info = f.stat()
    except OSError as exc:
        raise InputError(f"{f}: cannot read ({exc.strerror or exc})") from None
    if not stat.S_ISREG(info.st_mode):
        raise InputError(f"{f}: not a regular file")
    R: dict[str, np.ndarray] = {}
    try:
        loaded = np.load(f, allow_pickle=False)
        if not isinstance(loaded, np.lib.npyio.NpzFile):
            raise InputError(f"{f}: not an npz archive (a single .npy array)")
        with loaded as data:
            for name in RECORD_ARRAYS:
                if name not in data.files:
                    raise InputError(f"{f}: no array {name!r}")
                size = data.zip.getinfo(f"{name}.npy").file_size
                if size > MAX_ARRAY_BYTES:
                    raise InputError(f"{f}: array {name!r} is {size} bytes (at most {MAX_ARRAY_BYTES})")
                R[name] = data[name]
    except InputError:
        raise
    except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile, zlib.error,
            NotImplementedError) as exc:
        raise InputError(f"{f}: not a readable npz archive ({type(exc).__name__}: "
                         f"{excerpt(str(exc))})") from None
    n = len(R["init_pose"]) if R["init_pose"].ndim else 0
    for name, (shape, kinds) in RECORD_ARRAYS.items():
        a = R[name]
        want = tuple(n if s == "n" else s for s in shape)
        if a.dtype.kind not in kinds:
            raise InputError(f"{f}: array {name!r} has dtype {a.dtype}, expected "
                             f"{'text' if kinds == 'U' else 'numbers'}")
        if a.shape != want:
            raise InputError(f"{f}: array {name!r} has shape {a.shape}, expected {want}")
    check_range(n, f"{f}: number of records", 1, MAX_RECORDS)
    shape = str(R["shape"])
    if shape not in shapes:
        raise InputError(f"{f.name}: shape {excerpt(shape)} is not in shapes.json")
    speed = int(R["speed_mm_s"])
    check_range(speed, f"{f}: speed_mm_s", 1, 10_000, unit="mm/s")
    mu = as_finite_float(float(R["mu_quadratic"]), f"{f}: mu_quadratic")
    check_range(mu, f"{f}: mu_quadratic", 0, 5)
    sl = slice(None, limit)
    return Group(str(R["surface"]), shape, speed, R["init_pose"][sl], R["final_pose"][sl],
                 R["tip_start"][sl], R["tip_end"][sl], R["zhou_quadratic_final"][sl],
                 R["zhou_poly4_final"][sl], mu)


#: Limit-surface models ``validate`` can use.
LIMIT_SURFACES = ("ellipsoid", "exact")


def pushes_of(g: Group, radius: float) -> Pushes:
    """A group's records as calibration / prediction input."""
    return Pushes(g.init_pose, g.final_pose, g.tip_start, g.tip_end, radius, g.mu)


def simulate_group(footprint: Footprint, pusher: Pusher, g: Group,
                   limit_surface: str = "ellipsoid") -> np.ndarray:
    """Predicted final object poses (n, 3) for every record of a group (uniform
    pressure, the record's mu; ``calibration.predict_pushes``)."""
    radius = float(pusher.circles[0, 2])
    return predict_pushes(footprint, pushes_of(g, radius), mu_c=g.mu,
                          limit_surface=limit_surface, step=STEP)


def _errors(pred: np.ndarray, truth: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    pos = 1000.0 * np.hypot(*(pred[:, :2] - truth[:, :2]).T)
    ori = np.degrees(np.abs(se2.wrap(pred[:, 2] - truth[:, 2])))
    return pos, ori


def validate(directory: str | Path, limit: int | None = None,
             limit_surface: str = "ellipsoid") -> dict:
    """The ``drake-push validate mcube`` result (see the issue for its keys);
    ``limit_surface`` one of LIMIT_SURFACES."""
    if limit_surface not in LIMIT_SURFACES:
        raise InputError(f"limit surface must be one of {LIMIT_SURFACES}, got {limit_surface!r}")
    t0 = time.perf_counter()
    shapes, groups = load(directory, limit)
    radius = _probe_radius(directory)
    probe = Pusher.probe(radius)
    rows, per_record = [], []
    for g in groups:
        pred = simulate_group(footprint_from_shape(shapes[g.shape]), probe, g, limit_surface)
        errs = [*_errors(pred, g.final_pose), *_errors(g.zhou_quadratic, g.final_pose),
                *_errors(g.zhou_poly4, g.final_pose)]
        per_record.append(np.column_stack(errs))
        row = {"surface": g.surface, "shape": g.shape, "speed_mm_s": g.speed_mm_s,
               "n": len(pred)}
        row.update({k: float(e.mean()) for k, e in zip(ERROR_KEYS, errs, strict=True)})
        rows.append(row)
    allrec = np.vstack(per_record)
    overall = {"surface": "all", "shape": "all", "speed_mm_s": "all", "n": len(allrec)}
    overall.update({k: float(allrec[:, i].mean()) for i, k in enumerate(ERROR_KEYS)})
    return {"groups": rows, "overall": overall, "limit_surface": limit_surface,
            "seconds": time.perf_counter() - t0}


#: The training fractions of the error-vs-fraction curve (``--plot``).
CURVE_FRACTIONS = (0.02, 0.05, 0.1, 0.2, 0.5)
#: Bootstrap replicates per group of ``validate mcube --calibrate``.
CV_BOOTSTRAP = 30


def split(n: int, fraction: float, seed: int, group_index: int) -> tuple[np.ndarray, np.ndarray]:
    """Sorted train and test rows of a group of n records: a random ``fraction``
    (at least MIN_PUSHES, at most n - 1) trains; seeded per (seed, group)."""
    k = int(min(max(round(fraction * n), MIN_PUSHES), n - 1))
    perm = np.random.default_rng((seed, group_index)).permutation(n)
    return np.sort(perm[:k]), np.sort(perm[k:])


def _row(g: Group, n: int, errs: list[np.ndarray]) -> dict:
    row = {"surface": g.surface, "shape": g.shape, "speed_mm_s": g.speed_mm_s, "n": n}
    row.update({k: float(e.mean()) for k, e in zip(ERROR_KEYS, errs, strict=True)})
    return row


def _overall(per_record: list[np.ndarray]) -> dict:
    allrec = np.vstack(per_record)
    overall = {"surface": "all", "shape": "all", "speed_mm_s": "all", "n": len(allrec)}
    overall.update({k: float(allrec[:, i].mean()) for i, k in enumerate(ERROR_KEYS)})
    return overall


def _cross_validate(shapes: dict, groups: list[Group], radius: float, fraction: float, seed: int,
                    bootstrap: int) -> dict:
    rows, per_record, params = [], [], []
    n_train = n_test = 0
    t_cal = 0.0
    for i, g in enumerate(groups):
        if len(g.init_pose) <= MIN_PUSHES:
            raise InputError(f"{g.surface}_{g.shape}_v{g.speed_mm_s}: {len(g.init_pose)} records; "
                             f"calibration needs more than {MIN_PUSHES}")
        fp = footprint_from_shape(shapes[g.shape])
        pushes = pushes_of(g, radius)
        train, test = split(len(pushes), fraction, seed, i)
        t0 = time.perf_counter()
        cal = calibrate(fp, pushes.subset(train), bootstrap=bootstrap, seed=seed)
        t_cal += time.perf_counter() - t0
        pred = predict_pushes(fp, pushes.subset(test), **cal.model())
        truth = g.final_pose[test]
        errs = [*_errors(pred, truth), *_errors(g.zhou_quadratic[test], truth),
                *_errors(g.zhou_poly4[test], truth)]
        per_record.append(np.column_stack(errs))
        rows.append(_row(g, len(test), errs))
        entry = {"surface": g.surface, "shape": g.shape, "speed_mm_s": g.speed_mm_s,
                 "train_records": len(train)}
        entry.update({p["name"]: {"value": p["value"], "low": p["low"], "high": p["high"]}
                      for p in cal.params()})
        entry["train_errors"] = cal.train_errors
        params.append(entry)
        n_train += len(train)
        n_test += len(test)
    return {"groups": rows, "overall": _overall(per_record),
            "calibration": {"fraction": fraction, "seed": seed, "bootstrap": bootstrap,
                            "interval_level": 0.95, "train_records": n_train,
                            "test_records": n_test, "seconds": t_cal, "params": params}}


def cross_validate(directory: str | Path, fraction: float, seed: int = 0, limit: int | None = None,
                   bootstrap: int = CV_BOOTSTRAP, plot: str | Path | None = None) -> dict:
    """The ``drake-push validate mcube DIR --calibrate FRACTION`` result: the keys of
    :func:`validate` over the test records of every group, plus ``calibration``
    (fraction, train / test record counts, calibration seconds, per-group
    parameters with their bootstrap intervals). ``plot``: also compute the test
    errors at every CURVE_FRACTIONS (without bootstrap) and draw them there
    (``curve`` in the result)."""
    if not (isinstance(fraction, float | int) and 0 < fraction < 1):
        raise InputError(f"--calibrate FRACTION must be in (0, 1), got {fraction}")
    if bootstrap < 0:
        raise InputError(f"bootstrap must be >= 0, got {bootstrap}")
    t0 = time.perf_counter()
    shapes, groups = load(directory, limit)
    radius = _probe_radius(directory)
    out = _cross_validate(shapes, groups, radius, float(fraction), seed, bootstrap)
    out["limit_surface"] = "ellipsoid"
    if plot:
        curve = []
        for f in CURVE_FRACTIONS:
            o = _cross_validate(shapes, groups, radius, f, seed, 0)["overall"]
            curve.append({"fraction": f, **{k: o[k] for k in ("n", *ERROR_KEYS)}})
        out["curve"] = curve
        out["figure"] = plot_curve(curve, plot)
    out["seconds"] = time.perf_counter() - t0
    return out


def _probe_radius(directory: str | Path) -> float:
    """The probe radius of ``shapes.json`` (checked by :func:`load`; 4.75 mm if absent)."""
    return float(_shapes_json(Path(directory) / "shapes.json").get("pusher", {}).get("radius_m", 0.00475))


def _require_finite(groups: list[Group]) -> None:
    """InputError naming the first group and array that holds a NaN or an infinity."""
    for g in groups:
        for field in ("init_pose", "final_pose", "tip_start", "tip_end", "zhou_quadratic", "zhou_poly4"):
            values = np.asarray(getattr(g, field), dtype=float)
            if not np.isfinite(values).all():
                row = int(np.flatnonzero(~np.isfinite(values).reshape(len(values), -1).all(axis=1))[0])
                raise InputError(f"{g.surface}/{g.shape}/{g.speed_mm_s} mm/s: {field}[{row}] is not finite")
        if not np.isfinite(g.mu):
            raise InputError(f"{g.surface}/{g.shape}/{g.speed_mm_s} mm/s: mu is not finite")
