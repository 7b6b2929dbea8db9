"""The object and furniture library: one definition serves the plant and the planners.

Object types (``models/objects.yaml``) are unions of vertical prisms; furniture
types (``models/furniture.yaml``) are unions of boxes with named support
surfaces. From those files this module derives everything else: SDFormat
models for the MultibodyPlant, planar footprints (shapely polygons, and the
mechanics' footprint types for limit-surface computations), heights, masses
and inertias, and the planning parameters (pressure-distribution kinds,
hand-object friction range, graspable / liftable flags).
"""

import dataclasses as dc
import math
from functools import cache
from pathlib import Path

import numpy as np
import shapely
from pydrake.common.yaml import yaml_load_typed
from shapely.geometry import Polygon as ShapelyPolygon
from shapely.geometry.base import BaseGeometry

from drake_push import MODELS_DIR
from drake_push.core import footprint as fp
from drake_push.core.calibrated import CalibratedParameters, load_calibrated
from drake_push.core.errors import InputError

PRESSURE_KINDS = ("uniform", "rim", "centre")

#: Polygon resolution of cylinders in planar footprints (vertices per circle).
CIRCLE_VERTICES = 64


@dc.dataclass
class ObjectPart:
    """A vertical prism of an object, in the object frame O."""

    kind: str = "box"  # "box" or "cylinder"
    size: list[float] = dc.field(default_factory=list)  # [size_x, size_y] or [radius]
    xy: list[float] = dc.field(default_factory=lambda: [0.0, 0.0])
    z: list[float] = dc.field(default_factory=lambda: [0.0, 0.1])  # [bottom, top]

    @property
    def height(self) -> float:
        return self.z[1] - self.z[0]

    @property
    def volume(self) -> float:
        return self.section_area * self.height

    @property
    def section_area(self) -> float:
        if self.kind == "cylinder":
            return math.pi * self.size[0] ** 2
        return self.size[0] * self.size[1]

    def section(self) -> BaseGeometry:
        """The part's horizontal section in O (exact for boxes, a fine polygon for cylinders)."""
        x, y = self.xy
        if self.kind == "cylinder":
            return shapely.Point(x, y).buffer(self.size[0], quad_segs=CIRCLE_VERTICES // 4)
        hx, hy = self.size[0] / 2, self.size[1] / 2
        return shapely.box(x - hx, y - hy, x + hx, y + hy)

    def inertia_about_center(self, mass: float) -> np.ndarray:
        """Principal moments (Ixx, Iyy, Izz) of the solid part about its centroid."""
        h = self.height
        if self.kind == "cylinder":
            r = self.size[0]
            ixx = mass * (3 * r**2 + h**2) / 12
            return np.array([ixx, ixx, mass * r**2 / 2])
        sx, sy = self.size
        return mass / 12 * np.array([sy**2 + h**2, sx**2 + h**2, sx**2 + sy**2])


@dc.dataclass
class ObjectType:
    """A movable object type and its planning parameters."""

    parts: list[ObjectPart] = dc.field(default_factory=list)
    mass: float = 0.0
    pressure: list[str] = dc.field(default_factory=lambda: ["uniform"])
    mu_c: list[float] = dc.field(default_factory=lambda: [0.3, 0.6])
    mu_support: float = 0.4
    graspable: bool = True
    liftable: bool = True
    rgba: list[float] = dc.field(default_factory=lambda: [0.5, 0.5, 0.5, 1.0])
    #: A ``drake-push calibrate pushes`` file (relative to the catalogue's folder): its centre of
    #: friction, c and mu_c intervals replace ``pressure`` and ``mu_c`` in the planners.
    calibration: str | None = None
    name: str = ""  # filled from the catalogue key

    def calibrated(self) -> CalibratedParameters | None:
        """The calibrated parameters of :attr:`calibration` (None: uncalibrated)."""
        if self.calibration is None:
            return None
        return load_calibrated(self.calibration, self.name, self.footprint())

    def with_calibration(self, path: str | Path, where: str = "calibration") -> "ObjectType":
        """A copy of this type calibrated by the file ``path`` (checked now: InputError)."""
        load_calibrated(path, self.name, self.footprint(), where)
        return dc.replace(self, calibration=str(Path(path).resolve()))

    @property
    def height(self) -> float:
        return max(p.z[1] for p in self.parts)

    def section(self, z: float | None = None) -> BaseGeometry:
        """Planar shape in O cut at height ``z`` above the support (None: the whole outline)."""
        parts = [p for p in self.parts if z is None or p.z[0] <= z <= p.z[1]]
        if not parts:
            return ShapelyPolygon()
        return shapely.union_all([p.section() for p in parts])

    def support_section(self) -> BaseGeometry:
        """Where the object touches its support: the parts that reach down to z = 0."""
        return shapely.union_all([p.section() for p in self.parts if p.z[0] <= 1e-9])

    def footprint(self):
        """The support footprint as a :mod:`drake_push.core.footprint` shape.

        A single cylinder or box keeps its exact type (closed forms apply);
        anything else becomes a polygon (or a region of several patches) of the
        support section.
        """
        base = [p for p in self.parts if p.z[0] <= 1e-9]
        if len(base) == 1 and base[0].xy == [0.0, 0.0]:
            part = base[0]
            if part.kind == "cylinder":
                return fp.Circle(part.size[0])
            return fp.Rectangle(*part.size)
        geom = self.support_section()
        if geom.geom_type == "Polygon" and not geom.interiors:
            return fp.Polygon(np.asarray(geom.exterior.coords)[:-1])
        return fp.MeshSection(geometry=geom)  # several disjoint contact patches

    @property
    def center_of_mass(self) -> np.ndarray:
        """p_OCm, from the parts' volumes (uniform density)."""
        vols = np.array([p.volume for p in self.parts])
        centres = np.array([[*p.xy, 0.5 * (p.z[0] + p.z[1])] for p in self.parts])
        return vols @ centres / vols.sum()

    def inertia(self) -> np.ndarray:
        """Rotational inertia about the centre of mass, in O (3x3, kg m^2)."""
        vols = np.array([p.volume for p in self.parts])
        masses = self.mass * vols / vols.sum()
        com = self.center_of_mass
        inertia = np.zeros((3, 3))
        for part, m in zip(self.parts, masses, strict=True):
            d = np.array([*part.xy, 0.5 * (part.z[0] + part.z[1])]) - com
            inertia += np.diag(part.inertia_about_center(m)) + m * (d @ d * np.eye(3) - np.outer(d, d))
        return inertia


def is_round(obj_type: ObjectType) -> bool:
    """Whether the object is one cylinder about its z axis (its yaw changes nothing)."""
    return (len(obj_type.parts) == 1 and obj_type.parts[0].kind == "cylinder"
            and list(obj_type.parts[0].xy) == [0.0, 0.0])


@dc.dataclass
class FurnitureBox:
    name: str = ""
    size: list[float] = dc.field(default_factory=list)
    center: list[float] = dc.field(default_factory=list)


@dc.dataclass
class SupportSurface:
    """A horizontal rectangle in the furniture frame F that objects can stand on."""

    name: str = ""
    z: float = 0.0
    region: list[float] = dc.field(default_factory=list)  # [x_min, x_max, y_min, y_max]
    clearance: float = 1.0

    def polygon(self) -> ShapelyPolygon:
        x0, x1, y0, y1 = self.region
        return shapely.box(x0, y0, x1, y1)


@dc.dataclass
class FurnitureType:
    boxes: list[FurnitureBox] = dc.field(default_factory=list)
    supports: list[SupportSurface] = dc.field(default_factory=list)
    rgba: list[float] = dc.field(default_factory=lambda: [0.6, 0.6, 0.6, 1.0])
    name: str = ""

    def support(self, name: str) -> SupportSurface:
        for s in self.supports:
            if s.name == name:
                return s
        known = ", ".join(s.name for s in self.supports)
        raise InputError(f"furniture type {self.name!r} has no support {name!r} (has: {known})")


@dc.dataclass
class _ObjectCatalog:
    object_types: dict[str, ObjectType] = dc.field(default_factory=dict)


@dc.dataclass
class _FurnitureCatalog:
    furniture_types: dict[str, FurnitureType] = dc.field(default_factory=dict)


def _load(schema, path: Path):
    return yaml_load_typed(schema=schema, filename=str(path))


@cache
def object_types(path: Path = MODELS_DIR / "objects.yaml") -> dict[str, ObjectType]:
    """Every object type of the library, by name (validated on load)."""
    types = _load(_ObjectCatalog, path).object_types
    for name, t in types.items():
        t.name = name
        where = f"{path.name}: object_types.{name}"
        _validate_object_type(t, where)
        if t.calibration is not None:
            types[name] = t.with_calibration(Path(path).parent / t.calibration, f"{where}.calibration")
    return types


@cache
def furniture_types(path: Path = MODELS_DIR / "furniture.yaml") -> dict[str, FurnitureType]:
    """Every furniture type of the library, by name (validated on load)."""
    types = _load(_FurnitureCatalog, path).furniture_types
    for name, t in types.items():
        t.name = name
        where = f"{path.name}: furniture_types.{name}"
        for i, box in enumerate(t.boxes):
            _check_sizes(box.size, 3, f"{where}.boxes[{i}].size")
            _check_finite(box.center, 3, f"{where}.boxes[{i}].center")
        for i, s in enumerate(t.supports):
            x0, x1, y0, y1 = _check_finite(s.region, 4, f"{where}.supports[{i}].region")
            if not (x1 > x0 and y1 > y0 and s.clearance > 0):
                raise InputError(f"{where}.supports[{i}]: empty region or clearance <= 0")
    return types


def object_type(name: str) -> ObjectType:
    """The object type called ``name``; a one-line error listing the known ones otherwise."""
    types = object_types()
    if name not in types:
        raise InputError(f"unknown object type {name!r} (known: {', '.join(sorted(types))})")
    return types[name]


def furniture_type(name: str) -> FurnitureType:
    types = furniture_types()
    if name not in types:
        raise InputError(f"unknown furniture type {name!r} (known: {', '.join(sorted(types))})")
    return types[name]


def _check_finite(values, n: int, where: str) -> list[float]:
    if len(values) != n:
        raise InputError(f"{where}: expected {n} numbers, got {len(values)}")
    if not all(math.isfinite(v) for v in values):
        raise InputError(f"{where}: not finite ({values})")
    return list(values)


def _check_sizes(values, n: int, where: str) -> list[float]:
    _check_finite(values, n, where)
    if any(v <= 0 for v in values):
        raise InputError(f"{where}: sizes must be > 0, got {values}")
    return list(values)


def _validate_object_type(t: ObjectType, where: str) -> None:
    if not t.parts:
        raise InputError(f"{where}: no parts")
    for i, p in enumerate(t.parts):
        if p.kind not in ("box", "cylinder"):
            raise InputError(f"{where}.parts[{i}].kind: {p.kind!r} is not box or cylinder")
        _check_sizes(p.size, 2 if p.kind == "box" else 1, f"{where}.parts[{i}].size")
        _check_finite(p.xy, 2, f"{where}.parts[{i}].xy")
        z0, z1 = _check_finite(p.z, 2, f"{where}.parts[{i}].z")
        if not (0 <= z0 < z1):
            raise InputError(f"{where}.parts[{i}].z: need 0 <= bottom < top, got {p.z}")
    if not any(p.z[0] == 0 for p in t.parts):
        raise InputError(f"{where}: no part stands on the support (z bottom = 0)")
    if not (math.isfinite(t.mass) and t.mass > 0):
        raise InputError(f"{where}.mass: must be > 0, got {t.mass}")
    bad = [k for k in t.pressure if k not in PRESSURE_KINDS]
    if not t.pressure or bad:
        raise InputError(f"{where}.pressure: kinds must be among {PRESSURE_KINDS}, got {t.pressure}")
    lo, hi = _check_finite(t.mu_c, 2, f"{where}.mu_c")
    if not 0 <= lo <= hi:
        raise InputError(f"{where}.mu_c: need 0 <= low <= high, got {t.mu_c}")
    if not (math.isfinite(t.mu_support) and t.mu_support >= 0):
        raise InputError(f"{where}.mu_support: must be >= 0, got {t.mu_support}")


def _rgba(rgba) -> str:
    return " ".join(f"{v:g}" for v in rgba)


def _geometry_xml(kind: str, size) -> str:
    if kind == "sphere":
        return f"<sphere><radius>{size[0]:g}</radius></sphere>"
    if kind == "cylinder":
        r, length = size
        return f"<cylinder><radius>{r:g}</radius><length>{length:g}</length></cylinder>"
    return f"<box><size>{' '.join(f'{v:g}' for v in size)}</size></box>"


@dc.dataclass(frozen=True)
class SdfShape:
    """One primitive of a rigid body: ``kind`` box (size x, y, z), cylinder (radius, length) or
    sphere (radius); ``visual`` False for collision-only geometry."""

    name: str
    kind: str
    size: tuple[float, ...]
    center: tuple[float, float, float] = (0.0, 0.0, 0.0)
    visual: bool = True


#: Support feet (physics mode): small spheres (m) on the rim of an object's base, reaching FOOT_DROP
#: below it. A box or can on a table under Drake's point contact otherwise touches at one point,
#: has no torsional friction and creeps in yaw while it rests (0.6 deg in the first second, 4 deg
#: by the third, measured in the station); on its feet its support friction is spread over the
#: rim, the "rim" pressure of the planners' limit-surface cases.
FOOT_RADIUS = 0.002
FOOT_DROP = 0.0005
#: Feet around a round base.
FOOT_COUNT_ROUND = 8


def support_feet(t: "ObjectType") -> list[SdfShape]:
    """The feet of ``t``'s base: the corners of every box part and FOOT_COUNT_ROUND points on the
    rim of every cylinder part that stand on the base plane, inset by the foot's radius."""
    z0 = min(p.z[0] for p in t.parts)
    zc = z0 + FOOT_RADIUS - FOOT_DROP
    feet = []
    for i, p in enumerate(t.parts):
        if p.z[0] > z0 + 1e-6:
            continue
        x, y = p.xy
        if p.kind == "cylinder":
            r = p.size[0] - FOOT_RADIUS
            angles = 2 * math.pi * np.arange(FOOT_COUNT_ROUND) / FOOT_COUNT_ROUND
            pts = [(x + r * math.cos(a), y + r * math.sin(a)) for a in angles]
        else:
            hx, hy = p.size[0] / 2 - FOOT_RADIUS, p.size[1] / 2 - FOOT_RADIUS
            pts = [(x + sx * hx, y + sy * hy) for sx in (-1, 1) for sy in (-1, 1)]
        feet += [SdfShape(f"foot_{i}_{k}", "sphere", (FOOT_RADIUS,), (px, py, zc), visual=False)
                 for k, (px, py) in enumerate(pts)]
    return feet


def single_body_sdf(
    model_name: str,
    shapes: list[SdfShape],
    rgba,
    mu: float | None = None,
    mass: float = 1.0,
    com=(0.0, 0.0, 0.0),
    inertia: np.ndarray | None = None,
) -> str:
    """An SDFormat model with one body ``<model_name>`` (its frame = the model frame) made of
    ``shapes``, each a collision (friction ``mu`` if given) and a matching visual."""
    inertia = np.eye(3) * 0.01 * mass if inertia is None else inertia
    friction = "" if mu is None else (
        "<drake:proximity_properties>"
        f"<drake:mu_dynamic>{mu:g}</drake:mu_dynamic><drake:mu_static>{mu:g}</drake:mu_static>"
        "</drake:proximity_properties>"
    )
    parts = []
    for shape in shapes:
        pose = " ".join(f"{v:g}" for v in shape.center) + " 0 0 0"
        geometry = f"<pose>{pose}</pose><geometry>{_geometry_xml(shape.kind, shape.size)}</geometry>"
        parts.append(f'<collision name="{shape.name}">{geometry}{friction}</collision>')
        if shape.visual:
            parts.append(f'<visual name="{shape.name}">{geometry}<material><diffuse>{_rgba(rgba)}</diffuse>'
                         "</material></visual>")
    I_O = inertia  # about the centre of mass, in the body frame
    return f"""<?xml version="1.0"?>
<sdf version="1.9" xmlns:drake="http://drake.mit.edu">
<model name="{model_name}">
<link name="{model_name}">
<inertial><pose>{com[0]:g} {com[1]:g} {com[2]:g} 0 0 0</pose><mass>{mass:g}</mass>
<inertia><ixx>{I_O[0, 0]:.6g}</ixx><iyy>{I_O[1, 1]:.6g}</iyy><izz>{I_O[2, 2]:.6g}</izz>
<ixy>{I_O[0, 1]:.6g}</ixy><ixz>{I_O[0, 2]:.6g}</ixz><iyz>{I_O[1, 2]:.6g}</iyz></inertia>
</inertial>
{"".join(parts)}
</link>
</model>
</sdf>
"""


def object_sdf(t: ObjectType, model_name: str, feet: bool = False) -> str:
    """An SDFormat model of one object: a single body ``<model_name>`` with one
    collision and one visual primitive per part, its frame = the object frame O; with ``feet``
    also the collision-only :func:`support_feet` (physics mode)."""
    shapes = [
        SdfShape(f"part_{i}", p.kind,
                 (p.size[0], p.height) if p.kind == "cylinder" else (*p.size, p.height),
                 (p.xy[0], p.xy[1], 0.5 * (p.z[0] + p.z[1])))
        for i, p in enumerate(t.parts)
    ]
    if feet:
        shapes += support_feet(t)
    return single_body_sdf(model_name, shapes, t.rgba, t.mu_support, t.mass, t.center_of_mass, t.inertia())


def furniture_sdf(t: FurnitureType, model_name: str, mu: float = 0.4) -> str:
    """An SDFormat model of a furniture piece: one body of boxes, frame = F (to be welded)."""
    shapes = [SdfShape(b.name, "box", tuple(b.size), tuple(b.center)) for b in t.boxes]
    return single_body_sdf(model_name, shapes, t.rgba, mu, mass=10.0)
