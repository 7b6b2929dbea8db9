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

import json
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from drake_push.core import se2
from drake_push.core.errors import InputError
from drake_push.core.footprint import Ellipse, Footprint, Polygon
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


def load(directory: str | Path, limit: int | None = None) -> tuple[dict, list[Group]]:
    """Shapes (id -> entry) and the record groups of ``directory``; ``limit``
    keeps the first records of each group (for quick tests)."""
    d = Path(directory)
    shapes_file, records = d / "shapes.json", d / "records"
    if not shapes_file.is_file() or not records.is_dir():
        raise InputError(f"{d}: not an MCube push directory (needs shapes.json and records/)")
    shapes = {s["id"]: s for s in json.loads(shapes_file.read_text())["shapes"]}
    groups = []
    for f in sorted(records.glob("*.npz")):
        R = np.load(f)
        sl = slice(None, limit)
        shape = str(R["shape"])
        if shape not in shapes:
            raise InputError(f"{f.name}: shape {shape!r} is not in shapes.json")
        groups.append(Group(str(R["surface"]), shape, int(R["speed_mm_s"]), R["init_pose"][sl],
                            R["final_pose"][sl], R["tip_start"][sl], R["tip_end"][sl],
                            R["zhou_quadratic_final"][sl], R["zhou_poly4_final"][sl],
                            float(R["mu_quadratic"])))
    if not groups:
        raise InputError(f"{records}: no *.npz record files")
    _require_finite(groups)
    return shapes, groups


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
    return float(json.loads((Path(directory) / "shapes.json").read_text())
                 .get("pusher", {}).get("radius_m", 0.00475))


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
