"""A calibrated object's push parameters as the planners use them: values and intervals.

``drake-push calibrate pushes`` (``mechanics.calibration``) writes a YAML file;
an object type (``calibration: path.yaml`` in ``models/objects.yaml``) or a
scenario object refers to it. This module reads and checks that file (bounded
read, one-line errors naming the file and the field) into a frozen, hashable
:class:`CalibratedParameters`: its values, not the file's path, go into the
cache keys of the capture regions and trajectory databases built from it, so a
new calibration rebuilds them. It lives in ``core`` because object types are
loaded here; the fit itself is in ``mechanics``.

Conservative planners run over :meth:`CalibratedParameters.cases`: the corners
of the intervals, the centre's interval first made symmetric under the
outline's own symmetry so that a region tabulated over one period of theta
stays valid over all of them.
"""

from __future__ import annotations

import dataclasses as dc
import math
from pathlib import Path

import numpy as np
import yaml

from drake_push.core.errors import InputError
from drake_push.core.footprint import Footprint
from drake_push.core.inputs import as_finite_float, excerpt, read_text

#: Range of a calibrated pusher-object friction (the fit's bounds).
MU_RANGE = (0.02, 1.5)
#: Largest calibration file read (bytes).
MAX_BYTES = 64 * 1024
#: Directions of the centre's offset for a round object (whose region has one theta).
ROUND_DIRECTIONS = 8

_PARAMS = ("centre_x_mm", "centre_y_mm", "c_mm", "mu_c")

#: One parameter case: (centre of friction in O (m), c (m), mu_c).
type Case = tuple[tuple[float, float], float, float]


@dc.dataclass(frozen=True)
class CalibratedParameters:
    """Point values and intervals (SI units, object frame O) of one calibrated object.

    centre: the centre of friction C in O (m); c: the limit surface's m_max / f_max
    (m); mu_c: pusher-object friction. The intervals contain the point values.
    """

    centre: tuple[float, float]
    c: float
    mu_c: float
    centre_x: tuple[float, float]
    centre_y: tuple[float, float]
    c_range: tuple[float, float]
    mu_range: tuple[float, float]

    def cases(self, period: float, centroid=(0.0, 0.0)) -> tuple[Case, ...]:
        """Parameter cases (centre, c, mu_c) a conservative planner runs over: every corner
        of the (centre, c, mu_c) intervals. ``period`` is the outline's theta period: for
        pi (a centred box) the centre box is mirrored through the centroid (closed under
        the half turn), for 0 (a round object) it becomes :data:`ROUND_DIRECTIONS` offsets
        at its farthest corner's distance (closed under those rotations)."""
        g = np.asarray(centroid, dtype=float)
        corners = np.array([[x, y] for x in self.centre_x for y in self.centre_y]) - g
        if period == 0.0:
            r = float(np.hypot(*corners.T).max())
            a = 2 * np.pi * np.arange(ROUND_DIRECTIONS) / ROUND_DIRECTIONS
            offsets = np.column_stack([r * np.cos(a), r * np.sin(a)]) if r > 0 else np.zeros((1, 2))
        elif math.isclose(period, math.pi):
            h = np.abs(corners).max(axis=0)
            offsets = np.array([[sx * h[0], sy * h[1]] for sx in (-1, 1) for sy in (-1, 1)])
        else:
            offsets = corners
        offsets = np.unique(np.round(offsets, 12), axis=0)
        return tuple((tuple(float(v) for v in g + o), c, mu) for o in offsets
                     for c in sorted(set(self.c_range)) for mu in sorted(set(self.mu_range)))


def load_calibrated(path: str | Path, object_name: str, footprint: Footprint,
                    where: str = "calibration") -> CalibratedParameters:
    """Read and check the calibration file of object type ``object_name`` (outline
    ``footprint``): InputError (one line, naming ``where`` and the file) on a missing
    or malformed file, another object's calibration, or values out of range."""
    p = Path(path)
    try:
        text = read_text(p, "calibration", MAX_BYTES)
    except InputError as exc:
        raise InputError(f"{where}: {exc}") from None
    at = f"{where}: {p.name}"
    try:
        doc = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        line = f" at line {mark.line + 1}" if mark else ""
        raise InputError(f"{at}: not valid YAML{line}") from None
    if not isinstance(doc, dict):
        raise InputError(f"{at}: not a calibration (expected a mapping written by "
                         "'drake-push calibrate pushes')")
    if doc.get("object") != object_name:
        raise InputError(f"{at}: calibrates object {excerpt(doc.get('object'))}, not {object_name!r}")
    par, ivs = doc.get("parameters"), doc.get("intervals", {})
    if not isinstance(par, dict) or not isinstance(ivs, dict):
        raise InputError(f"{at}: parameters and intervals must be mappings")
    values, ranges = {}, {}
    for name in _PARAMS:
        if name not in par:
            raise InputError(f"{at}: parameters.{name} is missing")
        v = as_finite_float(par[name], f"{at}: parameters.{name}")
        iv = ivs.get(name, [v, v])
        if not (isinstance(iv, list) and len(iv) == 2):
            raise InputError(f"{at}: intervals.{name} must be [low, high]")
        lo, hi = (as_finite_float(x, f"{at}: intervals.{name}") for x in iv)
        if lo > hi:
            raise InputError(f"{at}: intervals.{name}: low {lo:g} > high {hi:g}")
        values[name], ranges[name] = v, (min(lo, v), max(hi, v))  # the interval holds the value
    g = np.asarray(footprint.centroid, dtype=float)
    mm = 1e-3
    centre_x = tuple(g[0] + mm * np.array(ranges["centre_x_mm"]))
    centre_y = tuple(g[1] + mm * np.array(ranges["centre_y_mm"]))
    box = np.array([[x, y] for x in centre_x for y in centre_y])
    if not np.asarray(footprint.contains(box)).all():
        raise InputError(f"{at}: the centre of friction's interval leaves the object's outline")
    reach = float(max(np.hypot(*(r - g).T).max() for r in footprint.rings()))
    c_lo, c_hi = (mm * v for v in ranges["c_mm"])
    if not c_lo > 0 or c_hi > reach * (1 + 1e-6):
        raise InputError(f"{at}: c_mm must be in (0, {1000 * reach:.4g}] mm for this outline, got "
                         f"[{1000 * c_lo:g}, {1000 * c_hi:g}]")
    mu_lo, mu_hi = ranges["mu_c"]
    if mu_lo < MU_RANGE[0] or mu_hi > MU_RANGE[1]:
        raise InputError(f"{at}: mu_c must be in [{MU_RANGE[0]:g}, {MU_RANGE[1]:g}], got "
                         f"[{mu_lo:g}, {mu_hi:g}]")
    return CalibratedParameters(
        centre=(float(g[0] + mm * values["centre_x_mm"]), float(g[1] + mm * values["centre_y_mm"])),
        c=mm * values["c_mm"], mu_c=values["mu_c"],
        centre_x=(float(centre_x[0]), float(centre_x[1])),
        centre_y=(float(centre_y[0]), float(centre_y[1])),
        c_range=(float(c_lo), float(c_hi)), mu_range=(float(mu_lo), float(mu_hi)))
